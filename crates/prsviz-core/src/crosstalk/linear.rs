//! The closed loop linearised about a held pose, and its step responses in closed form.
//!
//! About a pose q* at rest, held by slider PD with the static forces τ* = J⁻ᵀ G as feedforward
//! (what `simulate --control pd` feeds forward at a held pose), small motions δq obey
//!
//! ```text
//! M δq̈ + Jᵀ K_d J δq̇ + (Jᵀ K_p J + K_geo) δq = Jᵀ K_p δh_ref,   K_geo = ∂G/∂q − Σ_i τ*_i H_i
//! ```
//!
//! with M, J, G at q*, H_i = ∂²h_i/∂q² and K_p, K_d diagonal. The velocity terms contribute no
//! damping at rest (C(q, q̇) q̇ is quadratic in q̇, so its derivative in q̇ vanishes at q̇ = 0),
//! and K_geo is the stiffness of gravity and of the constant feedforward as the geometry moves
//! (the Hessian of the potential less the feedforward's). In slider travel (δh = J δq) the
//! same equation is M_g δḧ + K_d δḣ + (K_p + J⁻ᵀ K_geo J⁻¹) δh = K_p δh_ref.
//!
//! A step δh_ref = S e_i at t = 0 from rest has the exact solution
//! x(t) = (I − e^{At}) x_∞ of the state x = (δq, δq̇), with x_∞ its new equilibrium: the
//! response is sampled exactly by powers of e^{A Δt} (a matrix exponential), and each peak is
//! located between samples by root-finding on its rate with e^{Aτ} itself, so a peak is exact
//! to rounding, not to the sample spacing.

use nalgebra::{Complex, Matrix3, Matrix6, Vector3, Vector6};

use super::{CrosstalkError, CrosstalkSettings, Trace};
use crate::model::kinematics::{Kinematics, SecondOrder};
use crate::model::{Mechanism, Pose, dynamics, invert_jacobian};
use crate::simulate::PdGains;

/// The geometric stiffness K_geo = ∂G/∂q − Σ_i τ_i H_i at a pose, for constant actuator forces
/// τ (N): the derivative of the generalised force G − Jᵀτ that gravity and τ leave unbalanced.
/// Analytic, from the second-order kinematics (tested against central differences).
pub fn geometric_stiffness(
    mech: &Mechanism,
    kin: &Kinematics,
    second: &SecondOrder,
    forces_n: &Vector3<f64>,
) -> Matrix3<f64> {
    let g = &mech.gravity_mps2;
    let jw = &kin.platform_angular_jacobian;
    let om = [jw.column(0).into_owned(), jw.column(1).into_owned()];
    // ∂²(T ρ)/∂q_j∂q_k for a vector ρ fixed in the platform (j, k ∈ {α, β}).
    let rotated = |v: &Vector3<f64>, j: usize, k: usize| {
        second.omega_partials[j][k].cross(v) + om[j].cross(&om[k].cross(v))
    };
    // The Hessian of g·(platform centre) and of g·P_i: only the (α, β) block is non-zero (p_z is
    // z itself and the parasitic x, y depend on the tilt only).
    let tilt_block = |f: &dyn Fn(usize, usize) -> f64| {
        let (aa, ab, bb) = (f(0, 0), f(0, 1), f(1, 1));
        Matrix3::new(aa, ab, 0.0, ab, bb, 0.0, 0.0, 0.0, 0.0)
    };
    // Σ m ∇²(g·p) over the bodies, and Σ τ_i H_i.
    let platform = tilt_block(&|j, k| g.dot(&second.platform_hessian[j][k]));
    let mut gravity_work = platform * mech.platform.mass_kg;
    let mut forces_part = Matrix3::zeros();
    for (i, leg) in kin.legs.iter().enumerate() {
        let rho = &leg.platform_offset_m;
        let point =
            tilt_block(&|j, k| g.dot(&(second.platform_hessian[j][k] + rotated(rho, j, k))));
        let slider = second.slider_hessians[i] * g.dot(&leg.rail_direction);
        // The link's centre of mass is midway between B_i (on the slider) and P_i.
        gravity_work += (point + slider) * (0.5 * mech.link.mass_kg);
        gravity_work += slider * mech.slider_mass_kg;
        forces_part += second.slider_hessians[i] * forces_n[i];
    }
    // G = ∂V/∂q with V = −Σ m g·p, so ∂G/∂q = −Σ m ∇²(g·p); ∂(Jᵀτ)/∂q = Σ τ_i H_i.
    -gravity_work - forces_part
}

/// The closed loop linearised at a held pose (module docs): its matrices in q-coordinates, the
/// 6 × 6 state matrix and its eigenvalues.
#[derive(Clone, Debug)]
pub struct LinearLoop {
    pub pose: Pose,
    /// M, J at the pose.
    pub mass_matrix: Matrix3<f64>,
    pub jacobian: Matrix3<f64>,
    /// M_g = J⁻ᵀ M J⁻¹.
    pub joint_mass: Matrix3<f64>,
    /// K_geo (N·m/rad and N mixed, q-coordinates).
    pub geometric_stiffness: Matrix3<f64>,
    /// Jᵀ K_p J + K_geo.
    pub stiffness: Matrix3<f64>,
    /// Jᵀ K_d J.
    pub damping: Matrix3<f64>,
    /// Jᵀ K_p: the set-points' input.
    pub input: Matrix3<f64>,
    /// ẋ = A x + b for x = (δq, δq̇).
    pub state_matrix: Matrix6<f64>,
    /// The eigenvalues of A (1/s): the closed loop's poles.
    pub poles: [Complex<f64>; 6],
}

impl LinearLoop {
    /// Linearises the PD loop with static feedforward at `pose`.
    pub fn at(mech: &Mechanism, pose: Pose, gains: &PdGains) -> Result<Self, CrosstalkError> {
        let kin = Kinematics::at(mech, pose).map_err(CrosstalkError::Pose)?;
        let j = kin.jacobian;
        let j_inv = invert_jacobian(&j).ok_or(CrosstalkError::Singular {
            det_j: j.determinant(),
        })?;
        let m = dynamics::mass_matrix(mech, &kin);
        let g = dynamics::gravity_vector(mech, &kin);
        let tau = j_inv.tr_mul(&g);
        let second = kin.second_order(mech);
        let k_geo = geometric_stiffness(mech, &kin, &second, &tau);
        let kp = Matrix3::from_diagonal(&Vector3::from(gains.kp_n_per_m));
        let kd = Matrix3::from_diagonal(&Vector3::from(gains.kd_ns_per_m));
        let stiffness = j.tr_mul(&(kp * j)) + k_geo;
        let damping = j.tr_mul(&(kd * j));
        let m_inv = m
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(CrosstalkError::MassNotDefinite)?;
        let mut a = Matrix6::zeros();
        a.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
        a.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-m_inv * stiffness));
        a.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(-m_inv * damping));
        let eig = a.complex_eigenvalues();
        let poles = std::array::from_fn(|k| eig[k]);
        Ok(Self {
            pose,
            mass_matrix: m,
            jacobian: j,
            joint_mass: j_inv.tr_mul(&(m * j_inv)),
            geometric_stiffness: k_geo,
            stiffness,
            damping,
            input: j.transpose() * kp,
            state_matrix: a,
            poles,
        })
    }

    /// The slowest decay rate σ = min −Re λ over the poles (1/s); not positive when the loop
    /// is not asymptotically stable.
    pub fn slowest_decay_per_s(&self) -> f64 {
        self.poles
            .iter()
            .map(|p| -p.re)
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest |Im λ| (rad/s): the fastest oscillation.
    pub fn fastest_oscillation_rad_s(&self) -> f64 {
        self.poles.iter().map(|p| p.im.abs()).fold(0.0, f64::max)
    }

    /// How long a step response runs, and its sample spacing: until the slowest mode's
    /// envelope has decayed to `settings.decay_fraction` (bounded by
    /// `settings.max_duration_secs`), sampled at least 24 times per fastest period and 64
    /// times in all.
    pub fn timing(&self, settings: &CrosstalkSettings) -> Result<(f64, f64), CrosstalkError> {
        let sigma = self.slowest_decay_per_s();
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CrosstalkError::Unstable {
                slowest_decay_per_s: sigma,
            });
        }
        let duration = settings.decay_fraction.recip().ln() / sigma;
        if duration > settings.max_duration_secs {
            return Err(CrosstalkError::TooSlow {
                duration_secs: duration,
                max_secs: settings.max_duration_secs,
                slowest_decay_per_s: sigma,
            });
        }
        let omega = self.fastest_oscillation_rad_s();
        let mut dt = duration / 64.0;
        if omega > 0.0 {
            dt = dt.min(std::f64::consts::TAU / omega / 24.0);
        }
        let dt = dt.max(duration / super::MAX_SAMPLES as f64);
        Ok((duration, dt))
    }

    /// The new equilibrium after δh_ref = `step_m` e_leg: x_∞ = (K⁻¹ Jᵀ K_p δh_ref, 0).
    fn equilibrium(&self, leg: usize, step_m: f64) -> Result<Vector6<f64>, CrosstalkError> {
        let mut u = Vector3::zeros();
        u[leg] = step_m;
        let dq = self
            .stiffness
            .lu()
            .solve(&(self.input * u))
            .ok_or(CrosstalkError::Unstable {
                slowest_decay_per_s: 0.0,
            })?;
        let mut x = Vector6::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&dq);
        Ok(x)
    }

    /// One row of the crosstalk matrix: leg `leg` stepped by `step_m` from rest.
    pub fn crosstalk_row(
        &self,
        leg: usize,
        step_m: f64,
        settings: &CrosstalkSettings,
    ) -> Result<[f64; 3], CrosstalkError> {
        let (duration, dt) = self.timing(settings)?;
        let x_inf = self.equilibrium(leg, step_m)?;
        let a = self.state_matrix;
        let j = self.jacobian;
        let mut reference = Vector3::zeros();
        reference[leg] = step_m;
        // The output e = J δq − δh_ref and its rate J δq̇ at the state x.
        let output = |x: &Vector6<f64>| {
            let dq = x.fixed_rows::<3>(0).into_owned();
            let dq_dot = x.fixed_rows::<3>(3).into_owned();
            (j * dq - reference, j * dq_dot)
        };
        let phi = (a * dt).exp();
        let steps = (duration / dt).ceil() as usize;
        // x(t) = x_∞ + e^{At}(x(0) − x_∞), x(0) = 0: the deviation d = x − x_∞ evolves by e^{A Δt}.
        let mut d = -x_inf;
        let mut trace = Trace::with_capacity(steps + 1);
        for k in 0..=steps {
            let (e, rate) = output(&(x_inf + d));
            trace.push(k as f64 * dt, e, rate);
            d = phi * d;
        }
        let start = -x_inf;
        let at = |t: f64| output(&(x_inf + (a * t).exp() * start));
        Ok(trace.row(leg, step_m, &mut |t| at(t)))
    }

    /// The crosstalk matrix X (m): row i is leg i stepped by `step_m`.
    pub fn crosstalk(
        &self,
        step_m: f64,
        settings: &CrosstalkSettings,
    ) -> Result<Matrix3<f64>, CrosstalkError> {
        let mut x = Matrix3::zeros();
        for leg in 0..3 {
            let row = self.crosstalk_row(leg, step_m, settings)?;
            for (c, v) in row.iter().enumerate() {
                x[(leg, c)] = *v;
            }
        }
        Ok(x)
    }
}
