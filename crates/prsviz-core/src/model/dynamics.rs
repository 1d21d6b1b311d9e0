//! Inverse dynamics by virtual work (the paper's eqs. 24–28): M q̈0 + C q̇0 + G = Jᵀ τ + Q_e.
//!
//! Every body contributes through its Jacobians: a body with centre-of-mass Jacobian J_v and
//! angular Jacobian J_ω adds J_vᵀ m (a − g) + J_ωᵀ (I ε + ω × I ω) to Jᵀ τ. With a = J_v q̈0 +
//! J̇_v q̇0 this splits into M = Σ m J_vᵀ J_v + J_ωᵀ I J_ω, C = Σ m J_vᵀ J̇_v + J_ωᵀ (I J̇_ω +
//! \[ω\]× I J_ω) and G = −Σ m J_vᵀ g. The platform's inertia is taken in its own frame; a link turns
//! about its revolute axis t_i alone, so only its moment about that axis enters, with no
//! gyroscopic term; sliders are point masses on their rails (moving along e_i, which leans
//! when the rails do: docs/inclined-rails.md).

use nalgebra::{Matrix3, Vector3};

use super::kinematics::{Biases, JacobianRates, Kinematics, Motion, PoseError, SecondOrder};
use super::mechanism::Mechanism;
use super::{Pose, invert_jacobian};

/// An external force and moment on the platform, at its centre, in the base frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force_n: Vector3<f64>,
    pub moment_nm: Vector3<f64>,
}

impl Wrench {
    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.force_n
            .iter()
            .chain(self.moment_nm.iter())
            .all(|v| v.is_finite())
    }
}

/// JᵀJ for a body that moves with ż one to one: J = [a, b, e_z] (its z column is e_z).
#[inline]
fn translating_gram(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let ab = a.dot(b);
    #[rustfmt::skip]
    let m = Matrix3::new(
        a.norm_squared(), ab,               a.z,
        ab,               b.norm_squared(), b.z,
        a.z,              b.z,              1.0,
    );
    m
}

/// The mass matrix M(q0) of eq. 28: Σ over bodies of m J_vᵀ J_v + J_ωᵀ I J_ω.
///
/// The platform's Jacobians have a known z column (e_z, and zero for the angular one), so only
/// its α and β columns are multiplied out. With vertical rails the link centres move with ż one
/// to one too; inclined rails turn the links as z changes, so their Gram is formed whole.
#[inline]
pub fn mass_matrix(mech: &Mechanism, kin: &Kinematics) -> Matrix3<f64> {
    let col = |m: &Matrix3<f64>, c: usize| m.column(c).into_owned();
    let jv = &kin.platform_linear_jacobian;
    let t = &kin.platform.world_from_platform;
    let ip = &mech.platform.inertia_kgm2;
    let wa = t.tr_mul(&col(&kin.platform_angular_jacobian, 0));
    let wb = t.tr_mul(&col(&kin.platform_angular_jacobian, 1));
    let (iwa, iwb) = (ip * wa, ip * wb);
    let wab = wa.dot(&iwb);
    #[rustfmt::skip]
    let rotation = Matrix3::new(
        wa.dot(&iwa), wab,          0.0,
        wab,          wb.dot(&iwb), 0.0,
        0.0,          0.0,          0.0,
    );
    let mut m = translating_gram(&col(jv, 0), &col(jv, 1)) * mech.platform.mass_kg + rotation;
    let (ml, il, mb) = (
        mech.link.mass_kg,
        mech.link_inertia_about_revolute_axis_kgm2(),
        mech.slider_mass_kg,
    );
    let vertical = mech.geometry.rails_vertical();
    for leg in &kin.legs {
        let jc = leg.link_com_jacobian();
        // W_i = t_i wᵀ, so W_iᵀ W_i = w wᵀ.
        let w = &leg.link_turn_row;
        let j = &leg.slider_jacobian;
        let link_gram = if vertical {
            translating_gram(&col(&jc, 0), &col(&jc, 1))
        } else {
            jc.tr_mul(&jc)
        };
        m += link_gram * ml + (w * w.transpose()) * il + (j * j.transpose()) * mb;
    }
    m
}

/// The gravity term G(q0) of eq. 28 (generalised force of −m g on every body; a slider at
/// A_i + h_i e_i feels g·e_i along its rail).
#[inline]
pub fn gravity_vector(mech: &Mechanism, kin: &Kinematics) -> Vector3<f64> {
    let g = &mech.gravity_mps2;
    let mut link_com_sum = Vector3::zeros();
    let mut slider_sum = Vector3::zeros();
    for leg in &kin.legs {
        link_com_sum += leg.link_com_generalised(g);
        slider_sum += leg.slider_jacobian * g.dot(&leg.rail_direction);
    }
    -(kin.platform_linear_jacobian.tr_mul(g) * mech.platform.mass_kg
        + link_com_sum * mech.link.mass_kg
        + slider_sum * mech.slider_mass_kg)
}

/// The velocity-product matrix C(q0, q̇0) of eq. 28, with C q̇0 the centripetal and Coriolis force.
#[inline]
pub fn coriolis_matrix(
    mech: &Mechanism,
    kin: &Kinematics,
    rates: &JacobianRates,
    q_dot: &Vector3<f64>,
) -> Matrix3<f64> {
    let t = &kin.platform.world_from_platform;
    let ip = &mech.platform.inertia_kgm2;
    let jw_body = t.tr_mul(&kin.platform_angular_jacobian);
    let jw_body_dot = t.tr_mul(&rates.platform_angular);
    let omega_body = jw_body * q_dot;
    let mut c = kin.platform_linear_jacobian.tr_mul(&rates.platform_linear) * mech.platform.mass_kg
        + jw_body.tr_mul(&(ip * jw_body_dot + omega_body.cross_matrix() * ip * jw_body));
    let (ml, il, mb) = (
        mech.link.mass_kg,
        mech.link_inertia_about_revolute_axis_kgm2(),
        mech.slider_mass_kg,
    );
    for (i, (leg, r)) in kin.legs.iter().zip(rates.legs.iter()).enumerate() {
        let j_row = kin.jacobian.row(i).transpose();
        c += leg.link_com_jacobian().tr_mul(&r.link_com) * ml
            + leg.link_angular_jacobian().tr_mul(&r.link_angular) * il
            + j_row * r.slider.transpose() * mb;
    }
    c
}

/// C(q0, q̇0) q̇0, the centripetal and Coriolis force, from the bodies' velocity-product
/// accelerations: Σ m J_vᵀ a_bias + J_ωᵀ (I ε_bias + ω × I ω). Equal to
/// `coriolis_matrix(..) * q̇0` without forming any J̇.
#[inline]
pub fn coriolis_force(
    mech: &Mechanism,
    kin: &Kinematics,
    biases: &Biases,
    q_dot: &Vector3<f64>,
) -> Vector3<f64> {
    let t = &kin.platform.world_from_platform;
    let ip = &mech.platform.inertia_kgm2;
    // I ε + ω × I ω in the platform's frame, then back in the base's.
    let jw = &kin.platform_angular_jacobian;
    let omega_body = t.tr_mul(&(jw * q_dot));
    let torque_body =
        ip * t.tr_mul(&biases.platform_angular) + omega_body.cross(&(ip * omega_body));
    let mut c = kin.platform_linear_jacobian.tr_mul(&biases.platform_linear)
        * mech.platform.mass_kg
        + jw.tr_mul(&(t * torque_body));
    let (ml, il, mb) = (
        mech.link.mass_kg,
        mech.link_inertia_about_revolute_axis_kgm2(),
        mech.slider_mass_kg,
    );
    for (leg, b) in kin.legs.iter().zip(biases.legs.iter()) {
        // W_iᵀ ε = w (t_i·ε).
        c += leg.link_com_generalised(&b.link_com) * ml
            + leg.link_turn_row * (leg.revolute_axis.dot(&b.link_angular) * il)
            + leg.slider_jacobian * (b.slider * mb);
    }
    c
}

/// C(q0, q̇0) q̇0 + G(q0) in one pass over the bodies: gravity enters as an acceleration −g of
/// the base, added to the velocity-product acceleration of every body that translates
/// (G = −Σ m J_vᵀ g; a slider's is −g·e_i along its rail). Equal to `coriolis_force(..) +
/// gravity_vector(..)` (a test); the simulation's right-hand side needs only the sum.
#[inline]
pub fn velocity_and_gravity_force(
    mech: &Mechanism,
    kin: &Kinematics,
    q_dot: &Vector3<f64>,
) -> Vector3<f64> {
    let g = &mech.gravity_mps2;
    let mut b = kin.biases_direct(mech, q_dot);
    b.platform_linear -= g;
    for (leg, lb) in kin.legs.iter().zip(b.legs.iter_mut()) {
        lb.link_com -= g;
        lb.slider -= g.dot(&leg.rail_direction);
    }
    coriolis_force(mech, kin, &b, q_dot)
}

/// The generalised force Q_e = J_vᵀ f_e + J_ωᵀ n_e of an external wrench on the platform.
#[inline]
pub fn external_force(kin: &Kinematics, wrench: &Wrench) -> Vector3<f64> {
    kin.platform_linear_jacobian.tr_mul(&wrench.force_n)
        + kin.platform_angular_jacobian.tr_mul(&wrench.moment_nm)
}

/// Kinetic energy ½ q̇0ᵀ M q̇0.
pub fn kinetic_energy_j(mass_matrix: &Matrix3<f64>, q_dot: &Vector3<f64>) -> f64 {
    0.5 * q_dot.dot(&(mass_matrix * q_dot))
}

/// Potential energy −Σ m g·c of every body's centre of mass c (zero at the base origin).
pub fn potential_energy_j(mech: &Mechanism, kin: &Kinematics) -> f64 {
    let g = &mech.gravity_mps2;
    let mut link = 0.0;
    let mut slider = 0.0;
    for leg in &kin.legs {
        link += g.dot(&((leg.platform_point_m + leg.slider_m) * 0.5));
        slider += g.dot(&leg.slider_m);
    }
    -(mech.platform.mass_kg * g.dot(&kin.platform.position_m)
        + mech.link.mass_kg * link
        + mech.slider_mass_kg * slider)
}

/// Everything the inverse dynamics computes at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseDynamics {
    pub kinematics: Kinematics,
    pub second_order: SecondOrder,
    /// J̇ q̇0 of every body.
    pub biases: Biases,
    pub motion: Motion,
    pub q_dot: Vector3<f64>,
    pub q_ddot: Vector3<f64>,
    pub mass_matrix: Matrix3<f64>,
    /// C q̇0 (the matrix C itself: [`InverseDynamics::coriolis_matrix`]).
    pub coriolis_force: Vector3<f64>,
    pub gravity: Vector3<f64>,
    pub external: Vector3<f64>,
    /// Actuator forces τ along the rails (eq. 28 solved for τ).
    pub forces_n: Vector3<f64>,
}

impl InverseDynamics {
    /// J̇ of every body along q̇0.
    pub fn jacobian_rates(&self) -> JacobianRates {
        self.kinematics
            .jacobian_rates(&self.second_order, &self.q_dot)
    }

    /// The matrix C of eq. 28 at this motion (C q̇0 = [`InverseDynamics::coriolis_force`]).
    pub fn coriolis_matrix(&self, mech: &Mechanism) -> Matrix3<f64> {
        coriolis_matrix(mech, &self.kinematics, &self.jacobian_rates(), &self.q_dot)
    }
}

/// Why the inverse dynamics has no answer.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    #[error(transparent)]
    Pose(#[from] PoseError),
    #[error("J is singular (det J = {det_j:e}): the actuator forces are undetermined")]
    SingularJacobian { det_j: f64 },
}

/// τ for a motion (q0, q̇0, q̈0) and an optional external wrench on the platform.
#[inline]
pub fn inverse_dynamics(
    mech: &Mechanism,
    pose: Pose,
    q_dot: &Vector3<f64>,
    q_ddot: &Vector3<f64>,
    wrench: Option<&Wrench>,
) -> Result<InverseDynamics, DynamicsError> {
    let kinematics = Kinematics::at(mech, pose)?;
    let second_order = kinematics.second_order(mech);
    let biases = kinematics.biases(&second_order, q_dot);
    let motion = kinematics.motion(&biases, q_dot, q_ddot);
    let mass_matrix = mass_matrix(mech, &kinematics);
    let coriolis_force = coriolis_force(mech, &kinematics, &biases, q_dot);
    let gravity = gravity_vector(mech, &kinematics);
    let external = wrench.map_or_else(Vector3::zeros, |w| external_force(&kinematics, w));
    let generalised = mass_matrix * q_ddot + coriolis_force + gravity - external;
    let j_inv = invert_jacobian(&kinematics.jacobian).ok_or(DynamicsError::SingularJacobian {
        det_j: kinematics.det_j(),
    })?;
    Ok(InverseDynamics {
        forces_n: j_inv.tr_mul(&generalised),
        kinematics,
        second_order,
        biases,
        motion,
        q_dot: *q_dot,
        q_ddot: *q_ddot,
        mass_matrix,
        coriolis_force,
        gravity,
        external,
    })
}
