//! What the coupling does to a controlled robot: the crosstalk matrix of slider PD at a pose.
//!
//! At a pose held at rest under PD control of every slider (with the static forces as
//! feedforward, as `simulate --control pd` holds a pose), step one leg's set-point by S at t = 0
//! and watch all three legs. Row i of the crosstalk matrix X is leg i stepped: `X[i][j]` (j ≠ i)
//! is the peak of |h_j − h_ref,j| over the transient, the disturbance of a leg whose set-point
//! never moved; `X[i][i]` is leg i's peak overshoot beyond its new set-point (0 when it never
//! passes it). Two routes give X:
//!
//! - [`nonlinear`]: the forward simulation (`simulate`'s model and integrator), each peak
//!   located on the integrator's continuous solution: between the samples where its rate
//!   changes sign, by root-finding on the rate with the simulation re-integrated from the
//!   sample before (not read off the samples: 1 ms samples read 16.8 µm where the peak is 16.9);
//! - [`linear::LinearLoop`]: the closed loop linearised at the pose, in closed form through the
//!   matrix exponential (fast enough for maps).
//!
//! Both run until the slowest mode of the linearised loop has decayed to
//! [`CrosstalkSettings::decay_fraction`] of its start (bounded by
//! [`CrosstalkSettings::max_duration_secs`]); as S → 0 they agree (docs/crosstalk.md).

pub mod linear;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::model::kinematics::PoseError;
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use crate::simulate::{
    Actuation, Control, Feedforward, PdGains, Reference, SetpointStep, SimulationError,
    SimulationOptions, Simulator, State,
};

pub use linear::{LinearLoop, geometric_stiffness};

/// The most samples one step response takes (memory and time bound: a transient this long
/// against its fastest period is refused by [`LinearLoop::timing`]'s spacing floor instead).
pub const MAX_SAMPLES: usize = 20_000;

/// How long a step response runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrosstalkSettings {
    /// The run ends when the slowest mode's envelope e^{−σt} has fallen to this fraction.
    /// Default 1e-3: every later peak is below 0.1 % of the first excursion of that mode, far
    /// under the peaks X holds, and the paper's design at K_p = 2000 N/m, K_d = 4 N·s/m settles
    /// in about 50 ms.
    pub decay_fraction: f64,
    /// The longest run (s). Default 10 s: a loop slower than that (K_d near 0) has no
    /// transient worth the name, and is refused with its decay rate.
    pub max_duration_secs: f64,
}

impl Default for CrosstalkSettings {
    fn default() -> Self {
        Self {
            decay_fraction: 1e-3,
            max_duration_secs: 10.0,
        }
    }
}

/// Why a crosstalk matrix cannot be computed at a pose.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CrosstalkError {
    #[error("the pose is not reachable: {0}")]
    Pose(PoseError),
    #[error("J is singular at the pose (det J = {det_j:.3e} m²)")]
    Singular { det_j: f64 },
    #[error("the mass matrix M is not positive definite (a massless design?)")]
    MassNotDefinite,
    #[error(
        "the closed loop is not stable at this pose (slowest decay rate {slowest_decay_per_s:.3e} /s): \
         raise K_d, or K_p above the stiffness gravity takes away"
    )]
    Unstable { slowest_decay_per_s: f64 },
    #[error(
        "the transient would last {duration_secs:.3} s (slowest decay {slowest_decay_per_s:.3e} /s), \
         more than {max_secs} s: raise K_d"
    )]
    TooSlow {
        duration_secs: f64,
        max_secs: f64,
        slowest_decay_per_s: f64,
    },
    #[error("the step must be finite and not zero, got {step_m} m")]
    Step { step_m: f64 },
    #[error("the simulation failed: {0}")]
    Simulation(#[from] SimulationError),
}

/// A step response sampled: time, the error e = h − h_ref of each leg, and its rate.
pub(crate) struct Trace {
    times: Vec<f64>,
    errors: Vec<Vector3<f64>>,
    rates: Vec<Vector3<f64>>,
}

impl Trace {
    pub(crate) fn with_capacity(n: usize) -> Self {
        Self {
            times: Vec::with_capacity(n),
            errors: Vec::with_capacity(n),
            rates: Vec::with_capacity(n),
        }
    }

    pub(crate) fn push(&mut self, t: f64, error: Vector3<f64>, rate: Vector3<f64>) {
        self.times.push(t);
        self.errors.push(error);
        self.rates.push(rate);
    }

    /// The row of X for `leg` stepped by `step_m`; `at(t)` gives (e, ė) at any time of the
    /// run, for the peaks between samples.
    pub(crate) fn row(
        &self,
        leg: usize,
        step_m: f64,
        at: &mut dyn FnMut(f64) -> (Vector3<f64>, Vector3<f64>),
    ) -> [f64; 3] {
        std::array::from_fn(|j| {
            if j == leg {
                // Overshoot: how far past the new set-point, in the step's direction.
                self.largest(j, step_m.signum(), at).max(0.0)
            } else {
                self.largest(j, 1.0, at).max(self.largest(j, -1.0, at))
            }
        })
    }

    /// The largest `sign · e_j(t)` over the run: the samples', and each local maximum between
    /// two samples where the rate turns from rising to falling, refined.
    fn largest(
        &self,
        j: usize,
        sign: f64,
        at: &mut dyn FnMut(f64) -> (Vector3<f64>, Vector3<f64>),
    ) -> f64 {
        let v = |k: usize| sign * self.errors[k][j];
        let r = |k: usize| sign * self.rates[k][j];
        let n = self.times.len();
        let sampled = (0..n).map(v).fold(f64::NEG_INFINITY, f64::max);
        let mut best = sampled;
        for k in 0..n.saturating_sub(1) {
            let (r0, r1) = (r(k), r(k + 1));
            // Only maxima that can matter: within 10 % of the largest sample (a sampled peak
            // is within a few per cent of the true one at 24 samples a period).
            if !(r0 > 0.0 && r1 <= 0.0) || v(k).max(v(k + 1)) < sampled - 0.1 * sampled.abs() {
                continue;
            }
            let t = refine(
                self.times[k],
                self.times[k + 1],
                &mut |t| sign * at(t).1[j],
                r0,
                r1,
            );
            let value = sign * at(t).0[j];
            if value.is_finite() {
                best = best.max(value);
            }
        }
        best
    }
}

/// The root of `rate` in [lo, hi], where it falls from `rate_lo` > 0 to `rate_hi` ≤ 0: Illinois
/// regula falsi (superlinear, and it never leaves the bracket), to rounding.
fn refine(lo: f64, hi: f64, rate: &mut dyn FnMut(f64) -> f64, rate_lo: f64, rate_hi: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (lo, hi, rate_lo, rate_hi);
    if fb == 0.0 {
        return b;
    }
    let mut side = 0;
    for _ in 0..80 {
        let c = (a * fb - b * fa) / (fb - fa);
        if !(c.is_finite() && c > a && c < b) {
            break;
        }
        let fc = rate(c);
        if !fc.is_finite() {
            break;
        }
        if fc == 0.0 {
            return c;
        }
        if fc > 0.0 {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if b - a <= 4.0 * f64::EPSILON * b.abs() {
            break;
        }
    }
    if fa.abs() < fb.abs() { a } else { b }
}

/// One row of X from the forward simulation: `leg` stepped by `step_m` at t = 0 from rest at
/// `pose`, run for `duration_secs` with samples every `dt_secs` (the linearised loop's
/// [`LinearLoop::timing`]).
pub fn nonlinear_row(
    mech: &Mechanism,
    pose: Pose,
    gains: &PdGains,
    leg: usize,
    step_m: f64,
    (duration_secs, dt_secs): (f64, f64),
) -> Result<[f64; 3], CrosstalkError> {
    let actuation = Actuation {
        reference: Reference::Hold(pose),
        control: Control::Pd {
            gains: *gains,
            feedforward: Feedforward::Reference,
            steps: vec![SetpointStep {
                leg,
                delta_m: step_m,
                at_secs: 0.0,
            }],
        },
    };
    let rest = State {
        pose,
        q_dot: Vector3::zeros(),
    };
    let mut sim = Simulator::new(
        mech.clone(),
        actuation,
        rest,
        None,
        SimulationOptions::default(),
    )?;
    let steps = (duration_secs / dt_secs).ceil() as usize;
    let mut trace = Trace::with_capacity(steps + 1);
    // The simulation at every sample, to re-integrate from for the peaks between samples.
    let mut at_samples = Vec::with_capacity(steps + 1);
    let reading = |s: &crate::simulate::SimulationSample| {
        (
            s.heights_m - s.reference_heights_m,
            s.rates_mps - s.reference_rates_mps,
        )
    };
    for k in 0..=steps {
        let t = k as f64 * dt_secs;
        sim.advance_to(t)?;
        let (e, rate) = reading(&sim.sample()?);
        trace.push(t, e, rate);
        at_samples.push(sim.clone());
    }
    let failure = std::cell::Cell::new(None);
    let mut at = |t: f64| {
        let k = ((t / dt_secs).floor() as usize).min(steps);
        let mut s = at_samples[k].clone();
        match s.advance_to(t).and_then(|()| s.sample()) {
            Ok(sample) => reading(&sample),
            Err(e) => {
                failure.set(Some(e));
                (Vector3::repeat(f64::NAN), Vector3::repeat(f64::NAN))
            }
        }
    };
    let row = trace.row(leg, step_m, &mut at);
    match failure.take() {
        Some(e) => Err(e.into()),
        None => Ok(row),
    }
}

/// X from the forward simulation (row i: leg i stepped by `step_m`).
pub fn nonlinear(
    mech: &Mechanism,
    lin: &LinearLoop,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
) -> Result<Matrix3<f64>, CrosstalkError> {
    let timing = lin.timing(settings)?;
    let mut x = Matrix3::zeros();
    for leg in 0..3 {
        let row = nonlinear_row(mech, lin.pose, gains, leg, step_m, timing)?;
        for (c, v) in row.iter().enumerate() {
            x[(leg, c)] = *v;
        }
    }
    Ok(x)
}

/// κ_ij = |M_g(i,j)| / M_g(j,j): the pairwise coupling of leg j to leg i's motion, the inertia
/// force on j per unit of j's own inertia when i accelerates (1 on the diagonal).
pub fn kappa(joint_mass: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| joint_mass[(i, j)].abs() / joint_mass[(j, j)])
}

/// The crosstalk at one pose by both routes, with the indices that might predict it: what
/// `prsviz crosstalk --json` prints (its keys are the JSON's).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrosstalkReport {
    pub pose: PoseKeys,
    pub gains: GainKeys,
    pub step_m: f64,
    /// X from the forward simulation (m; row = the stepped leg).
    pub nonlinear_m: [[f64; 3]; 3],
    /// X from the linearised closed loop (m).
    pub linear_m: [[f64; 3]; 3],
    pub ici: [f64; 3],
    pub delta: [f64; 3],
    pub kappa: [[f64; 3]; 3],
    /// How long each step response ran (s), and the envelope fraction it ran to.
    pub duration_secs: f64,
    pub decay_fraction: f64,
    /// The linearised loop's poles (1/s), as [re, im].
    pub poles_per_s: [[f64; 2]; 6],
}

/// A pose as the JSON names it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PoseKeys {
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub z_m: f64,
}

/// PD gains as the JSON names them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GainKeys {
    pub kp_n_per_m: [f64; 3],
    pub kd_ns_per_m: [f64; 3],
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

impl CrosstalkReport {
    /// Both matrices at `pose` for `gains` and a step of `step_m`.
    pub fn at(
        mech: &Mechanism,
        pose: Pose,
        gains: &PdGains,
        step_m: f64,
        settings: &CrosstalkSettings,
    ) -> Result<Self, CrosstalkError> {
        if !(step_m.is_finite() && step_m != 0.0) {
            return Err(CrosstalkError::Step { step_m });
        }
        let analysis =
            StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).map_err(|e| match e {
                crate::model::AnalysisError::Pose(p) => CrosstalkError::Pose(p),
                crate::model::AnalysisError::SingularJacobian { det_j } => {
                    CrosstalkError::Singular { det_j }
                }
            })?;
        let lin = LinearLoop::at(mech, pose, gains)?;
        let (duration_secs, _) = lin.timing(settings)?;
        let linear = lin.crosstalk(step_m, settings)?;
        let nonlinear = nonlinear(mech, &lin, gains, step_m, settings)?;
        Ok(Self {
            pose: PoseKeys {
                alpha_rad: pose.alpha_rad,
                beta_rad: pose.beta_rad,
                z_m: pose.z_m,
            },
            gains: GainKeys {
                kp_n_per_m: gains.kp_n_per_m,
                kd_ns_per_m: gains.kd_ns_per_m,
            },
            step_m,
            nonlinear_m: rows(&nonlinear),
            linear_m: rows(&linear),
            ici: analysis.coupling.ici,
            delta: analysis.coupling.delta,
            kappa: rows(&kappa(&analysis.joint_mass)),
            duration_secs,
            decay_fraction: settings.decay_fraction,
            poles_per_s: lin.poles.map(|p| [p.re, p.im]),
        })
    }
}

#[cfg(test)]
mod tests;
