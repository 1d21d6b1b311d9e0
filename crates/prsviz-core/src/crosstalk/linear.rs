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

use nalgebra::{Complex, Matrix3, Matrix6, Matrix6x3, SMatrix, SVector, Vector3, Vector6};

use super::{CrosstalkError, CrosstalkSettings, Reading, Trace};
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

/// B: the set-points' heights, rates and accelerations drive the state, columns 0–2, 3–5 and
/// 6–8 (legs 1, 2, 3 each).
pub type InputMatrix = SMatrix<f64, 6, 9>;

/// The closed loop linearised at a held pose: ẋ = A x + B (δh_ref, δḣ_ref, δḧ_ref) for
/// x = (δq, δq̇), its poles, and (for slider PD, built analytically by [`LinearLoop::at`]) the
/// matrices it is made of.
#[derive(Clone, Debug)]
pub struct LinearLoop {
    pub pose: Pose,
    /// J at the pose.
    pub jacobian: Matrix3<f64>,
    /// A.
    pub state_matrix: Matrix6<f64>,
    /// B: how the set-points drive the state ([`InputMatrix`]).
    pub input_matrix: InputMatrix,
    /// The eigenvalues of A (1/s): the closed loop's poles.
    pub poles: [Complex<f64>; 6],
    /// The parts of slider PD's loop (module docs); `None` for a loop linearised numerically.
    pub parts: Option<PdParts>,
}

/// The matrices of slider PD's linearised loop, in q-coordinates.
#[derive(Clone, Copy, Debug)]
pub struct PdParts {
    /// M at the pose.
    pub mass_matrix: Matrix3<f64>,
    /// M_g = J⁻ᵀ M J⁻¹.
    pub joint_mass: Matrix3<f64>,
    /// K_geo.
    pub geometric_stiffness: Matrix3<f64>,
    /// Jᵀ K_p J + K_geo.
    pub stiffness: Matrix3<f64>,
    /// Jᵀ K_d J.
    pub damping: Matrix3<f64>,
}

impl LinearLoop {
    /// Linearises the PD loop with static feedforward at `pose`, analytically (module docs).
    pub fn at(mech: &Mechanism, pose: Pose, gains: &PdGains) -> Result<Self, CrosstalkError> {
        let kin = Kinematics::at(mech, pose).map_err(CrosstalkError::Pose)?;
        let j = kin.jacobian;
        let det_j = j.determinant();
        // Beyond the singularity (det J of the other sign from home) the mechanism is on
        // another branch, which it cannot reach under control: no crosstalk there.
        if crate::model::coupling::is_beyond_singularity(det_j, mech) {
            return Err(CrosstalkError::Singular { det_j });
        }
        let j_inv = invert_jacobian(&j).ok_or(CrosstalkError::Singular { det_j })?;
        let m = dynamics::mass_matrix(mech, &kin);
        let g = dynamics::gravity_vector(mech, &kin);
        let tau = j_inv.tr_mul(&g);
        let second = kin.second_order(mech);
        let k_geo = geometric_stiffness(mech, &kin, &second, &tau);
        let kp = Matrix3::from_diagonal(&Vector3::from(gains.kp_n_per_m));
        // The sliders' viscous friction damps like K_d. Their Coulomb friction is left out:
        // at rest its smoothed slope F_c / v_s would read as a damping thousands of times
        // K_d, and a linearised dead band is no model of one.
        let b = mech.slider_friction.viscous_n_s_per_m;
        let kd = Matrix3::from_diagonal(&Vector3::from(gains.kd_ns_per_m.map(|k| k + b)));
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
        // The set-points' heights through K_p, their rates through K_d (the controller's
        // alone: friction acts on the slider's own rate); no acceleration is fed forward.
        let mut b = InputMatrix::zeros();
        b.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(m_inv * j.transpose() * kp));
        let kd_controller = Matrix3::from_diagonal(&Vector3::from(gains.kd_ns_per_m));
        b.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(m_inv * j.transpose() * kd_controller));
        Ok(Self {
            parts: Some(PdParts {
                mass_matrix: m,
                joint_mass: j_inv.tr_mul(&(m * j_inv)),
                geometric_stiffness: k_geo,
                stiffness,
                damping,
            }),
            ..Self::from_state_space(pose, j, a, b)
        })
    }

    /// A loop given by its state-space matrices (`parts` none).
    pub fn from_state_space(
        pose: Pose,
        jacobian: Matrix3<f64>,
        state_matrix: Matrix6<f64>,
        input_matrix: InputMatrix,
    ) -> Self {
        let eig = state_matrix.complex_eigenvalues();
        Self {
            pose,
            jacobian,
            state_matrix,
            input_matrix,
            poles: std::array::from_fn(|k| eig[k]),
            parts: None,
        }
    }

    /// The new equilibria of unit set-point steps, column i for leg i: x_∞ = −A⁻¹ B_h.
    pub fn equilibria(&self) -> Result<Matrix6x3<f64>, CrosstalkError> {
        let b_h: Matrix6x3<f64> = self.input_matrix.fixed_columns::<3>(0).into_owned();
        self.state_matrix
            .lu()
            .solve(&(-b_h))
            .ok_or(CrosstalkError::Unstable {
                slowest_decay_per_s: 0.0,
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

    /// Whether a simulation of this loop over `duration_secs` is within
    /// [`super::MAX_STIFFNESS_RADIANS`] of its fastest pole.
    pub fn simulable(&self, duration_secs: f64) -> Result<(), CrosstalkError> {
        let fastest = self.poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        if fastest * duration_secs > super::MAX_STIFFNESS_RADIANS {
            return Err(CrosstalkError::TooStiff {
                fastest_per_s: fastest,
                duration_secs,
            });
        }
        Ok(())
    }

    /// How long a step response runs, and its sample spacing: until the slowest mode's
    /// envelope has decayed to `settings.decay_fraction` (bounded by
    /// `settings.max_duration_secs`), sampled at least 24 times per fastest period, 64 times in
    /// all, and at most 0.5/|λ| apart for the fastest pole (so that e^{Aτ} within one spacing is
    /// a short Taylor series); never more than [`super::MAX_SAMPLES`] samples.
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
        let fastest = self.poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let mut dt = duration / 64.0;
        if omega > 0.0 {
            dt = dt.min(std::f64::consts::TAU / omega / 24.0);
        }
        if fastest > 0.0 {
            dt = dt.min(0.5 / fastest);
        }
        let dt = dt.max(duration / super::MAX_SAMPLES as f64);
        Ok((duration, dt))
    }

    /// The crosstalk matrix X (m): row i is leg i's set-point moved by `step_m` from rest, at
    /// once or along the minimum-jerk profile over `settings.rise_secs`.
    ///
    /// After the move, with d = x − x_∞ (x_∞ the new equilibrium, −A⁻¹ B_h S e_i),
    /// d(t + Δt) = e^{A Δt} d(t), marched for all three legs at once; between samples
    /// d(t_k + τ) = e^{Aτ} d(t_k), summed as its Taylor series (‖Aτ‖ ≤ about ½ by the
    /// spacing). During a move the profile is a polynomial in u = t/T, generated exactly by
    /// the nilpotent system ẇ = N w on w = (1, u, …, u⁵), so the loop and its input together
    /// are one autonomous linear system of twelve states, sampled and probed the same way.
    pub fn crosstalk(
        &self,
        step_m: f64,
        settings: &CrosstalkSettings,
    ) -> Result<Matrix3<f64>, CrosstalkError> {
        let (duration, dt) = self.timing(settings)?;
        let rise_secs = settings.rise_secs;
        let a = self.state_matrix;
        let j = self.jacobian;
        let x_inf = self.equilibria()? * step_m;
        let phi = (a * dt).exp();
        let steps = (duration / dt).ceil() as usize;
        let moving = rise_secs > 0.0;
        let mut x = Matrix3::zeros();
        for leg in 0..3 {
            let mut reference = Vector3::zeros();
            reference[leg] = step_m;
            // The error e = J δq − δh_ref (the new set-point) and its rate J δq̇, of a state.
            let output = |x: &Vector6<f64>| {
                (
                    j * x.fixed_rows::<3>(0) - reference,
                    j * x.fixed_rows::<3>(3),
                )
            };
            let mut trace = Trace::with_capacity(steps + 1);
            // The move, when there is one: z = (x, w) from (0, e₀).
            let during = if moving {
                let f = self.moving(leg, step_m, rise_secs);
                let n = ((rise_secs / dt).ceil() as usize).clamp(10, super::MAX_SAMPLES);
                let dt1 = rise_secs / n as f64;
                let phi1 = (f * dt1).exp();
                let mut z = SVector::<f64, 12>::zeros();
                z[6] = 1.0;
                let mut at_samples = Vec::with_capacity(n + 1);
                for k in 0..=n {
                    if k < n {
                        let (e, rate) = output(&z.fixed_rows::<6>(0).into_owned());
                        trace.push(k as f64 * dt1, e, rate);
                    }
                    at_samples.push(z);
                    z = phi1 * z;
                }
                Some((f, dt1, at_samples))
            } else {
                None
            };
            let t0 = if moving { rise_secs } else { 0.0 };
            // After it: d from the state the move ends in.
            let x_end = match &during {
                Some((_, _, z)) => z[z.len() - 1].fixed_rows::<6>(0).into_owned(),
                None => Vector6::zeros(),
            };
            let inf = x_inf.column(leg).into_owned();
            let mut d = x_end - inf;
            let mut after = Vec::with_capacity(steps + 1);
            for k in 0..=steps {
                let (e, rate) = output(&(inf + d));
                trace.push(t0 + k as f64 * dt, e, rate);
                after.push(d);
                d = phi * d;
            }
            let mut at = |t: f64| match &during {
                Some((f, dt1, z)) if t < t0 => {
                    let k = ((t / dt1).floor() as usize).min(z.len() - 2);
                    let zt = exp_times(f, t - k as f64 * dt1, &z[k]);
                    let (error, rate) = output(&zt.fixed_rows::<6>(0).into_owned());
                    Reading {
                        error,
                        rate,
                        acceleration: j * (f * zt).fixed_rows::<3>(3),
                    }
                }
                _ => {
                    let k = (((t - t0) / dt).floor().max(0.0) as usize).min(steps);
                    let d = exp_times(&a, t - t0 - k as f64 * dt, &after[k]);
                    let (error, rate) = output(&(inf + d));
                    Reading {
                        error,
                        rate,
                        acceleration: j * (a * d).fixed_rows::<3>(3),
                    }
                }
            };
            let row = trace.row(leg, step_m, &mut at, &mut None);
            for (c, v) in row.iter().enumerate() {
                x[(leg, c)] = *v;
            }
        }
        Ok(x)
    }

    /// The loop and leg `leg`'s minimum-jerk move of `step_m` over `rise_secs` as one
    /// autonomous system ż = F z, z = (x, w), w = (1, u, …, u⁵), u = t / T.
    fn moving(&self, leg: usize, step_m: f64, rise_secs: f64) -> SMatrix<f64, 12, 12> {
        let t = rise_secs;
        // h = S (10u³ − 15u⁴ + 6u⁵), ḣ = S (30u² − 60u³ + 30u⁴) / T,
        // ḧ = S (60u − 180u² + 120u³) / T², as coefficients of w.
        let heights = [0.0, 0.0, 0.0, 10.0, -15.0, 6.0];
        let rates = [0.0, 0.0, 30.0, -60.0, 30.0, 0.0].map(|c| c / t);
        let accelerations = [0.0, 60.0, -180.0, 120.0, 0.0, 0.0].map(|c| c / (t * t));
        let b = &self.input_matrix;
        let mut f = SMatrix::<f64, 12, 12>::zeros();
        f.fixed_view_mut::<6, 6>(0, 0).copy_from(&self.state_matrix);
        for k in 0..6 {
            let drive = b.column(leg) * heights[k]
                + b.column(3 + leg) * rates[k]
                + b.column(6 + leg) * accelerations[k];
            f.fixed_view_mut::<6, 1>(0, 6 + k)
                .copy_from(&(drive * step_m));
            if k > 0 {
                // d(u^k)/dt = k u^(k−1) / T.
                f[(6 + k, 6 + k - 1)] = k as f64 / t;
            }
        }
        f
    }
}

/// e^{Aτ} v by its Taylor series, for ‖Aτ‖ of order one or less: terms until one no longer
/// changes the sum (at most 40).
fn exp_times<const D: usize>(
    a: &SMatrix<f64, D, D>,
    tau: f64,
    v: &SVector<f64, D>,
) -> SVector<f64, D> {
    let mut term = *v;
    let mut sum = *v;
    for n in 1..=40 {
        term = a * term * (tau / n as f64);
        sum += term;
        if term.amax() <= 1e-17 * sum.amax() {
            break;
        }
    }
    sum
}
