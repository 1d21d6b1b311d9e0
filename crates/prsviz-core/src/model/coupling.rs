//! Joint-space dynamics (the paper's eqs. 30–33) and the inertia coupling index (eqs. 34–35).

use nalgebra::{Matrix3, Vector3};

use super::dynamics::{self, InverseDynamics};
use super::kinematics::{Kinematics, PoseError};
use super::mechanism::Mechanism;
use super::{Pose, invert_jacobian};

/// Settings of the static analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// J counts as near-singular when |det J| < `min_det_ratio` · |det J at home|
    /// ([`Mechanism::home_det_j`]; (3√3/2) r² for vertical rails).
    /// Default 1e-3: det J has then fallen a thousandfold, and M_g = J⁻ᵀ M J⁻¹ is dominated
    /// by the inverse.
    pub min_det_ratio: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            min_det_ratio: 1e-3,
        }
    }
}

/// δ_i, ICI_i and M_i of one joint-space mass matrix, with the paper's validity conditions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// δ_i = Σ_{j≠i} |M_g(i,j)| / |M_g(i,i)|.
    pub delta: [f64; 3],
    /// ICI_i = 1 − exp(−δ_i).
    pub ici: [f64; 3],
    /// M_i = |M_g(i,i)| − Σ_{j≠i} |M_g(i,j)| (kg); the paper requires M_i > 0 (eq. 35).
    pub dominance_kg: [f64; 3],
    pub det_j: f64,
    /// |det J| below the threshold of [`AnalysisOptions::min_det_ratio`].
    pub near_singular: bool,
    /// det J has the opposite sign to its value at home: the pose lies beyond a singularity of
    /// J, which the mechanism cannot cross under control (at det J = 0 the platform moves with
    /// the actuators locked).
    pub beyond_singularity: bool,
}

impl Coupling {
    #[inline]
    pub fn from_joint_mass(
        mg: &Matrix3<f64>,
        det_j: f64,
        mech: &Mechanism,
        options: &AnalysisOptions,
    ) -> Self {
        let mut delta = [0.0; 3];
        let mut ici = [0.0; 3];
        let mut dominance_kg = [0.0; 3];
        for i in 0..3 {
            let diag = mg[(i, i)].abs();
            let off = mg[(i, (i + 1) % 3)].abs() + mg[(i, (i + 2) % 3)].abs();
            delta[i] = off / diag;
            ici[i] = -(-delta[i]).exp_m1();
            dominance_kg[i] = diag - off;
        }
        Self {
            delta,
            ici,
            dominance_kg,
            det_j,
            near_singular: options.is_near_singular(det_j, mech),
            beyond_singularity: is_beyond_singularity(det_j, mech),
        }
    }

    /// Whether leg i (0-based) fails diagonal dominance, M_i ≤ 0.
    pub fn dominance_fails(&self, leg: usize) -> bool {
        self.dominance_kg[leg] <= 0.0
    }

    /// Whether the index is meaningful here: J well away from singular, on home's side of its
    /// singularity, and M_i > 0 for all legs.
    pub fn is_valid(&self) -> bool {
        self.class().is_usable()
    }

    /// The pose's class (rail ends aside: a pose analysed here has legs that reach).
    pub fn class(&self) -> super::PoseClass {
        super::PoseClass::from_conditions(
            true,
            super::RailEnds::Ignored,
            self.beyond_singularity,
            self.near_singular,
            self.dominance_kg,
        )
    }

    /// Why the index is not meaningful here, if it is not: near-singular J first, then each leg
    /// whose M_i ≤ 0. Every caller (the pose table, frames, the window, `check`) shows these.
    pub fn warnings(&self) -> impl Iterator<Item = Warning> + '_ {
        let beyond = self
            .beyond_singularity
            .then_some(Warning::BeyondSingularity { det_j: self.det_j });
        let singular = self
            .near_singular
            .then_some(Warning::NearSingular { det_j: self.det_j });
        beyond
            .into_iter()
            .chain(singular)
            .chain((0..3).filter_map(|i| {
                self.dominance_fails(i).then_some(Warning::DominanceFails {
                    leg: i + 1,
                    dominance_kg: self.dominance_kg[i],
                })
            }))
    }
}

/// Why the coupling index is not meaningful at a pose: the one phrasing of the paper's validity
/// conditions (docs/corrections.md, "Quantities").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Warning {
    /// det J has the opposite sign to home's: a singularity of J lies between.
    BeyondSingularity { det_j: f64 },
    /// |det J| below [`AnalysisOptions::min_det_ratio`] of its home value.
    NearSingular { det_j: f64 },
    /// M_leg ≤ 0 (leg 1-based): M_g is not diagonally dominant in that row.
    DominanceFails { leg: usize, dominance_kg: f64 },
}

impl Warning {
    /// The value behind the warning alone (`M_1 = -0.19061 kg`, `M_2 = -0.00018 kg`: M_i as
    /// the window's table writes it, [`crate::human::fit`] with 5 decimals in 8 characters),
    /// for reports that name the condition already.
    pub fn detail(&self) -> String {
        match *self {
            Warning::NearSingular { det_j } | Warning::BeyondSingularity { det_j } => {
                format!("det J = {det_j:.3e} m²")
            }
            Warning::DominanceFails { leg, dominance_kg } => {
                format!("M_{leg} = {} kg", crate::human::fit(dominance_kg, 5, 8))
            }
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Warning::BeyondSingularity { det_j } => write!(
                f,
                "beyond a singularity of J (det J = {det_j:.3e} m² has the opposite sign to \
                 home's): the mechanism cannot get here from home under control"
            ),
            Warning::NearSingular { det_j } => write!(
                f,
                "J is near-singular (det J = {det_j:.3e} m²): the ICI is not meaningful"
            ),
            Warning::DominanceFails { leg, dominance_kg } => write!(
                f,
                "leg {leg}: M_{leg} = {} kg ≤ 0, M_g is not diagonally dominant: ICI_{leg} is \
                 not meaningful",
                crate::human::fit(dominance_kg, 5, 8)
            ),
        }
    }
}

/// Whether det J lies on the other side of a singularity from home: its sign differs from that
/// at the home pose ([`Mechanism::home_det_j`]: (3√3/2) r² > 0 with vertical rails,
/// docs/corrections.md; in closed form for inclined ones, docs/inclined-rails.md).
#[inline]
pub fn is_beyond_singularity(det_j: f64, mech: &Mechanism) -> bool {
    is_beyond(det_j, mech.home_det_j())
}

/// [`is_beyond_singularity`] with det J at home given (made once by a caller that checks often).
#[inline]
pub fn is_beyond(det_j: f64, home_det_j: f64) -> bool {
    det_j * home_det_j < 0.0
}

/// Why a pose cannot be analysed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Pose(#[from] PoseError),
    #[error("J is singular (det J = {det_j:e}): M_g = J⁻ᵀ M J⁻¹ does not exist")]
    SingularJacobian { det_j: f64 },
}

/// The static analysis of one pose: kinematics, M, G, the joint-space M_g and G_g, and coupling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticAnalysis {
    pub kinematics: Kinematics,
    pub mass_matrix: Matrix3<f64>,
    pub gravity: Vector3<f64>,
    pub jacobian_inverse: Matrix3<f64>,
    /// M_g = J⁻ᵀ M J⁻¹ (eq. 31).
    pub joint_mass: Matrix3<f64>,
    /// G_g = J⁻ᵀ G; at rest this is the force each actuator holds.
    pub joint_gravity: Vector3<f64>,
    pub coupling: Coupling,
}

impl StaticAnalysis {
    #[inline]
    pub fn at(
        mech: &Mechanism,
        pose: Pose,
        options: &AnalysisOptions,
    ) -> Result<Self, AnalysisError> {
        Self::from_kinematics(mech, Kinematics::at(mech, pose)?, options)
    }

    #[inline]
    pub fn from_kinematics(
        mech: &Mechanism,
        kinematics: Kinematics,
        options: &AnalysisOptions,
    ) -> Result<Self, AnalysisError> {
        let JointMass {
            mass_matrix,
            jacobian_inverse,
            joint_mass,
            coupling,
        } = JointMass::of(mech, &kinematics, options)?;
        let gravity = dynamics::gravity_vector(mech, &kinematics);
        Ok(Self {
            coupling,
            joint_gravity: jacobian_inverse.tr_mul(&gravity),
            kinematics,
            mass_matrix,
            gravity,
            jacobian_inverse,
            joint_mass,
        })
    }
}

/// M, J⁻¹, M_g and the coupling: the part of the static analysis a sweep needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointMass {
    pub mass_matrix: Matrix3<f64>,
    pub jacobian_inverse: Matrix3<f64>,
    pub joint_mass: Matrix3<f64>,
    pub coupling: Coupling,
}

impl JointMass {
    #[inline]
    pub fn of(
        mech: &Mechanism,
        kinematics: &Kinematics,
        options: &AnalysisOptions,
    ) -> Result<Self, AnalysisError> {
        Self::with_mass_matrix(
            mech,
            kinematics,
            dynamics::mass_matrix(mech, kinematics),
            options,
        )
    }

    /// As [`JointMass::of`] with M already computed (the inverse dynamics has it).
    #[inline]
    pub fn with_mass_matrix(
        mech: &Mechanism,
        kinematics: &Kinematics,
        mass_matrix: Matrix3<f64>,
        options: &AnalysisOptions,
    ) -> Result<Self, AnalysisError> {
        let det_j = kinematics.det_j();
        let jacobian_inverse = invert_jacobian(&kinematics.jacobian)
            .ok_or(AnalysisError::SingularJacobian { det_j })?;
        let joint_mass = jacobian_inverse.tr_mul(&(mass_matrix * jacobian_inverse));
        Ok(Self {
            coupling: Coupling::from_joint_mass(&joint_mass, det_j, mech, options),
            mass_matrix,
            jacobian_inverse,
            joint_mass,
        })
    }
}

/// The joint-space dynamics of eq. 33: M_g ḧ + C_g ḣ + G_g = τ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpaceDynamics {
    pub joint_mass: Matrix3<f64>,
    /// C_g = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹, where J̇ q̇0 = q̇0ᵀ H q̇0 (eq. 32).
    pub joint_coriolis: Matrix3<f64>,
    pub joint_gravity: Vector3<f64>,
}

impl JointSpaceDynamics {
    pub fn from_inverse_dynamics(
        mech: &Mechanism,
        d: &InverseDynamics,
    ) -> Result<Self, AnalysisError> {
        let j = &d.kinematics.jacobian;
        let j_inv = invert_jacobian(j).ok_or(AnalysisError::SingularJacobian {
            det_j: j.determinant(),
        })?;
        let j_dot = d.jacobian_rates().jacobian_dot();
        let m = &d.mass_matrix;
        Ok(Self {
            joint_mass: j_inv.tr_mul(&(m * j_inv)),
            joint_coriolis: j_inv.tr_mul(&((d.coriolis_matrix(mech) - m * j_inv * j_dot) * j_inv)),
            joint_gravity: j_inv.tr_mul(&d.gravity),
        })
    }
}
