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
//!   located between the samples where its rate changes sign, by Newton's method on the quintic
//!   Hermite interpolant of (e, ė, ë), and its value read by integrating from the sample before
//!   to that time (not read off the samples: 1 ms samples read 16.8 µm where the peak is 16.9);
//! - [`linear::LinearLoop`]: the closed loop linearised at the pose, in closed form through the
//!   matrix exponential (fast enough for maps).
//!
//! Both run until the slowest mode of the linearised loop has decayed to
//! [`CrosstalkSettings::decay_fraction`] of its start (bounded by
//! [`CrosstalkSettings::max_duration_secs`]); as S → 0 they agree (docs/crosstalk.md).

pub mod linear;
pub mod map;
pub mod study;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::model::kinematics::PoseError;
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use crate::simulate::plan::{ControlKind, Spelling};
use crate::simulate::{
    Actuation, Control, Feedforward, Offsets, PdGains, Reference, SetpointStep, SimulationError,
    SimulationOptions, Simulator, State,
};

pub use linear::{LinearLoop, geometric_stiffness};

/// The most samples one step response takes (memory and time bound: a transient this long
/// against its fastest period is refused by [`LinearLoop::timing`]'s spacing floor instead).
pub const MAX_SAMPLES: usize = 20_000;

/// The most radians of the loop's fastest pole a simulated step response may span (|λ|max ×
/// its duration): the integrator's steps grow with it (about one per radian at its
/// tolerances). The paper's loop at home spans about 30 radians at the default gains and 2.5e4
/// at K_p = 1e9 N/m (its `crosstalk` 6 s in the debug build on a loaded machine); beyond 5e4
/// (K_p about 4e9: 1e10 spans 8.1e4, 1e12, the range's end, 8.1e5 and took minutes) a
/// simulation is refused.
pub const MAX_STIFFNESS_RADIANS: f64 = 5.0e4;

/// How long a step response runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrosstalkSettings {
    /// The run ends when the slowest mode's envelope e^{−σt} has fallen to this fraction.
    /// Default 1e-3: every later peak is below 0.1 % of the first excursion of that mode, far
    /// under the peaks X holds, and the paper's design at K_p = 2000 N/m, K_d = 4 N·s/m settles
    /// in about 50 ms.
    pub decay_fraction: f64,
    /// The longest run after the move (s). Default 10 s: a loop slower than that (K_d near 0)
    /// has no transient worth the name, and is refused with its decay rate.
    pub max_duration_secs: f64,
    /// How the set-point moves: at once (0, the default: a step, the disturbance at its
    /// largest and the same for every controller that feeds no acceleration forward), or along
    /// the minimum-jerk profile over this many seconds (at most
    /// [`CrosstalkSettings::max_duration_secs`]), which is where feedforward of the reference
    /// accelerations (decoupled control, computed torque) can act.
    pub rise_secs: f64,
}

impl Default for CrosstalkSettings {
    fn default() -> Self {
        Self {
            decay_fraction: 1e-3,
            max_duration_secs: 10.0,
            rise_secs: 0.0,
        }
    }
}

impl CrosstalkSettings {
    /// The same settings with the set-point moved over `rise_secs`.
    pub fn with_rise(self, rise_secs: f64) -> Self {
        Self { rise_secs, ..self }
    }
}

/// Why a crosstalk matrix cannot be computed at a pose.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CrosstalkError {
    #[error("the pose is not reachable: {0}")]
    Pose(PoseError),
    #[error(
        "J is singular at the pose, or the pose lies beyond its singularity (det J = {det_j:.3e} m²)"
    )]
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
    #[error(
        "the loop is too stiff to simulate: its fastest pole is at {} /s (a time scale of {} s) \
         over a {} s response, about {} radians for the integrator to follow (at most {}); \
         lower K_p, or use the linearised X",
        crate::human::Num(*.fastest_per_s),
        crate::human::Num(1.0 / *.fastest_per_s),
        crate::human::Num(*.duration_secs),
        crate::human::Num(*.fastest_per_s * *.duration_secs),
        crate::human::Num(MAX_STIFFNESS_RADIANS)
    )]
    TooStiff {
        fastest_per_s: f64,
        duration_secs: f64,
    },
    #[error("the step must be finite and not zero, got {} m", crate::human::Num(*.step_m))]
    Step { step_m: f64 },
    #[error(
        "the rise time must be finite, not negative and at most {} s, got {} s",
        crate::human::Num(*.max_secs),
        crate::human::Num(*.rise_secs)
    )]
    Rise { rise_secs: f64, max_secs: f64 },
    #[error("the simulation failed")]
    Simulation(#[from] SimulationError),
    /// A signal asked the work to stop ([`crate::interrupt`]).
    #[error("interrupted")]
    Interrupted,
}

/// The state of a step response at one time, as the peaks need it: the error e = h − h_ref of
/// each leg, its rate and its acceleration (the linearised loop's exactly; the simulation's
/// from its interpolant between samples).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reading {
    pub error: Vector3<f64>,
    pub rate: Vector3<f64>,
    pub acceleration: Vector3<f64>,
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

    /// The row of X for `leg` stepped by `step_m`; `at(t)` reads the response at any time of
    /// the run, for the peaks between samples; `exact(t)`, where given, reads the error at a
    /// peak's time more exactly than `at` (which then only locates it).
    pub(crate) fn row(
        &self,
        leg: usize,
        step_m: f64,
        at: &mut dyn FnMut(f64) -> Reading,
        exact: &mut Option<&mut dyn FnMut(f64) -> Vector3<f64>>,
    ) -> [f64; 3] {
        std::array::from_fn(|j| {
            if j == leg {
                // Overshoot: how far past the new set-point, in the step's direction.
                self.largest(j, step_m.signum(), at, exact).max(0.0)
            } else {
                self.largest(j, 1.0, at, exact)
                    .max(self.largest(j, -1.0, at, exact))
            }
        })
    }

    /// The largest `sign · e_j(t)` over the run: the samples', and each local maximum between
    /// two samples where the rate turns from rising to falling, refined.
    fn largest(
        &self,
        j: usize,
        sign: f64,
        at: &mut dyn FnMut(f64) -> Reading,
        exact: &mut Option<&mut dyn FnMut(f64) -> Vector3<f64>>,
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
            let (t, reading) = peak(self.times[k], self.times[k + 1], r0, r1, j, sign, at);
            let value = sign
                * match exact {
                    Some(f) => f(t)[j],
                    None => reading.error[j],
                };
            if value.is_finite() {
                best = best.max(value);
            }
        }
        best
    }
}

/// The time and reading where `sign · ė_j` falls through zero in [lo, hi] (from `rate_lo` > 0
/// to `rate_hi` ≤ 0), to rounding: Newton's method on the rate (two or three probes), and
/// Illinois regula falsi (superlinear) for a step Newton would take out of the bracket.
fn peak(
    lo: f64,
    hi: f64,
    rate_lo: f64,
    rate_hi: f64,
    j: usize,
    sign: f64,
    at: &mut dyn FnMut(f64) -> Reading,
) -> (f64, Reading) {
    let (mut a, mut b, mut fa, mut fb) = (lo, hi, rate_lo, rate_hi);
    let mut t = if fb == 0.0 {
        b
    } else {
        (a * fb - b * fa) / (fb - fa)
    };
    let mut side = 0;
    let mut reading = at(t);
    for _ in 0..80 {
        let f = sign * reading.rate[j];
        if !f.is_finite() || f == 0.0 {
            break;
        }
        if f > 0.0 {
            a = t;
            fa = f;
        } else {
            b = t;
            fb = f;
        }
        let newton = Some(t - f / (sign * reading.acceleration[j]))
            .filter(|n| n.is_finite() && *n > a && *n < b);
        let next = match newton {
            Some(n) => n,
            None => {
                // Illinois: halve the stale end's value when the same end moves twice.
                if f > 0.0 {
                    if side == -1 {
                        fb *= 0.5;
                    }
                    side = -1;
                } else {
                    if side == 1 {
                        fa *= 0.5;
                    }
                    side = 1;
                }
                (a * fb - b * fa) / (fb - fa)
            }
        };
        if !(next.is_finite() && next > a && next < b)
            || (next - t).abs() <= 4.0 * f64::EPSILON * t.abs().max(f64::MIN_POSITIVE)
        {
            break;
        }
        t = next;
        reading = at(t);
    }
    (t, reading)
}

/// Which controller holds the pose and follows the set-points.
#[derive(Clone, Debug, PartialEq)]
pub enum Controller {
    /// Slider PD with the static forces as feedforward (the plant's own).
    Pd,
    /// Computed torque ([`Control::ComputedTorque`]) with the controller's model, its outer
    /// gains matched to PD's ([`crate::simulate::AccelerationGains::matching`], with the
    /// model's M_g at the held pose).
    ComputedTorque { model: Box<Mechanism> },
    /// Slider PD with the model's off-diagonal inertia fed forward
    /// ([`Control::Decoupled`]), PD's gains.
    Decoupled { model: Box<Mechanism> },
}

impl Controller {
    /// The name the command line and the JSON give it.
    pub fn name(&self) -> &'static str {
        match self {
            Controller::Pd => "pd",
            Controller::ComputedTorque { .. } => "computed-torque",
            Controller::Decoupled { .. } => "decoupled",
        }
    }

    /// The controller a front end asked for: `kind` with the model `model` (the plant's own
    /// when none is given), checked against the plant `plant`; messages name the parameters
    /// as `spelling` writes them.
    pub fn resolve(
        kind: ControlKind,
        plant: &Mechanism,
        model: Option<Mechanism>,
        spelling: Spelling,
    ) -> anyhow::Result<Self> {
        if let Some(m) = &model
            && !kind.has_model()
        {
            anyhow::bail!(
                "{} `{}` is for {} or {}",
                spelling.name("controller_mechanism"),
                m.name,
                spelling.given("control", "computed-torque", true),
                spelling.given("control", "decoupled", true)
            );
        }
        let model = model.unwrap_or_else(|| plant.clone());
        if !crate::simulate::same_kinematics(plant, &model) {
            anyhow::bail!(
                "{} `{}`: its geometry and gravity must be the plant's (`{}`); the \
                 controller's model may differ in masses and inertias only",
                spelling.name("controller_mechanism"),
                model.name,
                plant.name
            );
        }
        let model = Box::new(model);
        Ok(match kind {
            ControlKind::Pd => Controller::Pd,
            ControlKind::ComputedTorque => Controller::ComputedTorque { model },
            ControlKind::Decoupled => Controller::Decoupled { model },
            other => anyhow::bail!(
                "{}: crosstalk holds the pose with `pd`, `computed-torque` or `decoupled`",
                spelling.given("control", crate::choice::Choice::name(other), true)
            ),
        })
    }

    /// The controller's model of the mechanism, where it has one of its own.
    pub fn model(&self) -> Option<&Mechanism> {
        match self {
            Controller::Pd => None,
            Controller::ComputedTorque { model } | Controller::Decoupled { model } => Some(model),
        }
    }

    /// The control that holds `held` with `gains`, with `steps`.
    pub fn control(
        &self,
        held: Pose,
        gains: &PdGains,
        steps: Vec<SetpointStep>,
    ) -> Result<Control, CrosstalkError> {
        Ok(match self {
            Controller::Pd => Control::Pd {
                gains: *gains,
                feedforward: Feedforward::Reference,
                steps,
            },
            Controller::ComputedTorque { model } => {
                let m_g = StaticAnalysis::at(model, held, &AnalysisOptions::default())
                    .map_err(analysis_error)?
                    .joint_mass;
                Control::ComputedTorque {
                    gains: crate::simulate::AccelerationGains::matching(gains, &m_g),
                    steps,
                    model: model.clone(),
                }
            }
            Controller::Decoupled { model } => Control::Decoupled {
                gains: *gains,
                steps,
                model: model.clone(),
            },
        })
    }
}

fn analysis_error(e: crate::model::AnalysisError) -> CrosstalkError {
    match e {
        crate::model::AnalysisError::Pose(p) => CrosstalkError::Pose(p),
        crate::model::AnalysisError::SingularJacobian { det_j } => {
            CrosstalkError::Singular { det_j }
        }
    }
}

/// q̈ of the plant at (pose, q̇) under `actuation` with the set-points offset by `offsets`.
fn acceleration(
    mech: &Mechanism,
    actuation: &Actuation,
    pose: Pose,
    q_dot: Vector3<f64>,
    offsets: &Offsets,
) -> Result<Vector3<f64>, CrosstalkError> {
    let sim = Simulator::new(
        mech.clone(),
        actuation.clone(),
        State { pose, q_dot },
        None,
        SimulationOptions::default(),
    )?;
    Ok(sim.acceleration_with(offsets)?)
}

/// Where `actuation` holds the plant at rest, near `start`: Newton's method on q̈(q, 0) = 0
/// (central differences for its Jacobian), to |q̈| ≤ 1e-11. Slider PD with the plant's own
/// feedforward holds the pose itself; a controller with a wrong model of gravity holds another.
pub fn equilibrium(
    mech: &Mechanism,
    actuation: &Actuation,
    start: Pose,
) -> Result<Pose, CrosstalkError> {
    let mut q = start.to_vector();
    let zero = Vector3::zeros();
    let none = Offsets::default();
    for _ in 0..20 {
        let f = acceleration(mech, actuation, Pose::from_vector(&q), zero, &none)?;
        if f.amax() <= 1e-11 {
            break;
        }
        let h = 1e-7;
        let mut jac = Matrix3::zeros();
        for c in 0..3 {
            let mut dq = Vector3::zeros();
            dq[c] = h;
            let up = acceleration(mech, actuation, Pose::from_vector(&(q + dq)), zero, &none)?;
            let down = acceleration(mech, actuation, Pose::from_vector(&(q - dq)), zero, &none)?;
            jac.set_column(c, &((up - down) / (2.0 * h)));
        }
        let step = jac.lu().solve(&f).ok_or(CrosstalkError::Unstable {
            slowest_decay_per_s: 0.0,
        })?;
        q -= step;
    }
    Ok(Pose::from_vector(&q))
}

/// The closed loop of `actuation` linearised numerically at the rest state `pose` (central
/// differences of the forward dynamics in q, q̇ and the set-points' heights, rates and
/// accelerations): any controller's [`LinearLoop`], without its [`linear::PdParts`].
pub fn linearise(
    mech: &Mechanism,
    actuation: &Actuation,
    pose: Pose,
) -> Result<LinearLoop, CrosstalkError> {
    // Coulomb friction is left out, as in [`LinearLoop::at`]: differenced at rest its smoothed
    // slope would read as an enormous damping.
    let mut smooth = mech.clone();
    smooth.slider_friction.coulomb_n = 0.0;
    let mech = &smooth;
    let q = pose.to_vector();
    let zero = Vector3::zeros();
    let none = Offsets::default();
    let mut a = nalgebra::Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
    let mut b = linear::InputMatrix::zeros();
    let unit = |c: usize, h: f64| {
        let mut v = Vector3::zeros();
        v[c] = h;
        v
    };
    // The difference quotient of q̈ along a change made by `at(+h)` and `at(−h)`.
    let central = |at: &dyn Fn(f64) -> Result<Vector3<f64>, CrosstalkError>, h: f64| {
        Ok::<_, CrosstalkError>((at(h)? - at(-h)?) / (2.0 * h))
    };
    for c in 0..3 {
        // Steps of 1e-7 (rad, m, m/s²·s² scaled alike) and 1e-6 (rad/s, m/s): truncation
        // ~1e-14, rounding ~1e-9 of entries of order K_p / M.
        let (hq, hv, hu) = (1e-7, 1e-6, 1e-7);
        let dq = central(
            &|h| {
                acceleration(
                    mech,
                    actuation,
                    Pose::from_vector(&(q + unit(c, h))),
                    zero,
                    &none,
                )
            },
            hq,
        )?;
        let dv = central(
            &|h| acceleration(mech, actuation, pose, unit(c, h), &none),
            hv,
        )?;
        let offset = |field: usize, h: f64| {
            let mut o = Offsets::default();
            match field {
                0 => o.heights_m = unit(c, h),
                1 => o.rates_mps = unit(c, h),
                _ => o.accelerations_mps2 = unit(c, h),
            }
            acceleration(mech, actuation, pose, zero, &o)
        };
        a.fixed_view_mut::<3, 1>(3, c).copy_from(&dq);
        a.fixed_view_mut::<3, 1>(3, 3 + c).copy_from(&dv);
        for field in 0..3 {
            let h = [hu, hv, hu][field];
            let du = central(&|h| offset(field, h), h)?;
            b.fixed_view_mut::<3, 1>(3, 3 * field + c).copy_from(&du);
        }
    }
    let kin = crate::model::Kinematics::at(mech, pose).map_err(CrosstalkError::Pose)?;
    Ok(LinearLoop::from_state_space(pose, kin.jacobian, a, b))
}

/// One row of X from the forward simulation: `leg`'s set-point moved by `step_m` at t = 0
/// (over `rise_secs`, a step when 0), from rest at `start` (where the controller holds the
/// plant; the held pose itself for PD), with the pose `held` as the controller's reference;
/// run for `rise_secs` and then `duration_secs`, with samples every `dt_secs`
/// ([`LinearLoop::timing`]). Each leg's departure is measured from where it stood at t = 0.
#[allow(clippy::too_many_arguments)]
pub fn nonlinear_row(
    mech: &Mechanism,
    controller: &Controller,
    held: Pose,
    start: Pose,
    gains: &PdGains,
    leg: usize,
    step_m: f64,
    rise_secs: f64,
    (duration_secs, dt_secs): (f64, f64),
) -> Result<[f64; 3], CrosstalkError> {
    let duration_secs = rise_secs + duration_secs;
    let control = controller.control(
        held,
        gains,
        vec![SetpointStep {
            leg,
            delta_m: step_m,
            at_secs: 0.0,
            rise_secs,
        }],
    )?;
    let actuation = Actuation {
        reference: Reference::Hold(held),
        control,
    };
    let rest = State {
        pose: start,
        q_dot: Vector3::zeros(),
    };
    let mut sim = Simulator::new(
        mech.clone(),
        actuation,
        rest,
        None,
        SimulationOptions::default(),
    )?;
    let pristine = sim.clone();
    let mut origin = sim.sample()?.heights_m;
    origin[leg] += step_m;
    let steps = (duration_secs / dt_secs).ceil() as usize;
    let (samples, stop) = sim.run(steps as f64 * dt_secs, steps + 1);
    if let Some(e) = stop {
        return Err(e.into());
    }
    // Each sample's error, its rate and its acceleration ḧ = J q̈ + q̇ᵀ H q̇ (the reference is
    // held: the slider's own), for the quintic Hermite interpolant between samples.
    let mut trace = Trace::with_capacity(steps + 1);
    let mut ends = Vec::with_capacity(steps + 1);
    for s in &samples {
        let kin = crate::model::Kinematics::at(mech, s.pose).map_err(CrosstalkError::Pose)?;
        let biases = kin.biases_direct(mech, &s.q_dot);
        let acceleration = kin.jacobian * s.q_ddot + Vector3::from_fn(|i, _| biases.legs[i].slider);
        let e = s.heights_m - origin;
        trace.push(s.t_secs, e, s.rates_mps);
        ends.push([e, s.rates_mps, acceleration]);
    }
    // Between samples the peaks are located on the quintic Hermite interpolant of (e, ė, ë)
    // at both ends (of order 6: at 24 samples a period its error is about 1e-8 of the
    // swing), and each peak's value is read exactly by integrating from the sample before it.
    let last = ends.len().saturating_sub(2);
    let mut at = |t: f64| {
        let k = ((t / dt_secs).floor().max(0.0) as usize).min(last);
        let (t0, t1) = (samples[k].t_secs, samples[k + 1].t_secs);
        let [error, rate, acceleration] =
            quintic_hermite(t1 - t0, &ends[k], &ends[k + 1], (t - t0) / (t1 - t0));
        Reading {
            error,
            rate,
            acceleration,
        }
    };
    let failure = std::cell::Cell::new(None);
    let mut read = |t: f64| {
        let k = ((t / dt_secs).floor().max(0.0) as usize).min(last);
        let s = &samples[k];
        let mut again = pristine.resumed_at(
            s.t_secs,
            State {
                pose: s.pose,
                q_dot: s.q_dot,
            },
        );
        match again.advance_to(t).and_then(|()| again.sample()) {
            Ok(sample) => sample.heights_m - origin,
            Err(e) => {
                failure.set(Some(e));
                Vector3::repeat(f64::NAN)
            }
        }
    };
    let exact: &mut dyn FnMut(f64) -> Vector3<f64> = &mut read;
    let row = trace.row(leg, step_m, &mut at, &mut Some(exact));
    match failure.take() {
        Some(e) => Err(e.into()),
        None => Ok(row),
    }
}

/// The quintic Hermite interpolant on a span of `h` seconds between `a` and `b`, each
/// (value, rate, acceleration), at u ∈ [0, 1] of the span: its value, rate and acceleration.
fn quintic_hermite(
    h: f64,
    a: &[Vector3<f64>; 3],
    b: &[Vector3<f64>; 3],
    u: f64,
) -> [Vector3<f64>; 3] {
    let [p0, v0, a0] = a;
    let [p1, v1, a1] = b;
    let (d, hv0, hv1, h2a0, h2a1) = (p1 - p0, v0 * h, v1 * h, a0 * (h * h), a1 * (h * h));
    // p(u) = Σ c_k u^k, matching value, rate and acceleration at u = 0 and u = 1.
    let c = [
        *p0,
        hv0,
        h2a0 * 0.5,
        d * 10.0 - hv0 * 6.0 - hv1 * 4.0 - h2a0 * 1.5 + h2a1 * 0.5,
        d * -15.0 + hv0 * 8.0 + hv1 * 7.0 + h2a0 * 1.5 - h2a1,
        d * 6.0 - hv0 * 3.0 - hv1 * 3.0 - h2a0 * 0.5 + h2a1 * 0.5,
    ];
    let mut value = c[5];
    let mut rate = c[5] * 5.0;
    let mut acceleration = c[5] * 20.0;
    for k in (0..5).rev() {
        value = value * u + c[k];
        if k >= 1 {
            rate = rate * u + c[k] * k as f64;
        }
        if k >= 2 {
            acceleration = acceleration * u + c[k] * (k * (k - 1)) as f64;
        }
    }
    [value, rate / h, acceleration / (h * h)]
}

/// X from the forward simulation (row i: leg i stepped by `step_m`), from rest at `lin.pose`
/// (the equilibrium) with `held` the controller's reference.
pub fn nonlinear(
    mech: &Mechanism,
    controller: &Controller,
    held: Pose,
    lin: &LinearLoop,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
) -> Result<Matrix3<f64>, CrosstalkError> {
    let timing = lin.timing(settings)?;
    lin.simulable(timing.0 + settings.rise_secs)?;
    let mut x = Matrix3::zeros();
    for leg in 0..3 {
        let row = nonlinear_row(
            mech,
            controller,
            held,
            lin.pose,
            gains,
            leg,
            step_m,
            settings.rise_secs,
            timing,
        )?;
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
    /// The pose held (the controller's reference).
    pub pose: PoseKeys,
    /// `pd` or `computed-torque`, and the controller's model's name (computed torque).
    pub control: &'static str,
    pub controller_mechanism: Option<String>,
    /// Where the controller holds the plant at rest before the step: `pose` itself, unless
    /// the controller's model of gravity is wrong.
    pub start_pose: PoseKeys,
    pub gains: GainKeys,
    pub step_m: f64,
    /// The set-point's rise time (s): 0 for a step, else a minimum-jerk move over it.
    pub rise_secs: f64,
    /// X from the forward simulation (m; row = the stepped leg).
    pub nonlinear_m: [[f64; 3]; 3],
    /// X from the linearised closed loop (m).
    pub linear_m: [[f64; 3]; 3],
    pub ici: [f64; 3],
    pub delta: [f64; 3],
    pub kappa: [[f64; 3]; 3],
    /// How long each step response ran after the move (s), and the envelope fraction it ran
    /// to.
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
    /// Both matrices at `pose` for `gains` and a step of `step_m`, under `controller`.
    pub fn at(
        mech: &Mechanism,
        pose: Pose,
        controller: &Controller,
        gains: &PdGains,
        step_m: f64,
        settings: &CrosstalkSettings,
    ) -> Result<Self, CrosstalkError> {
        if !(step_m.is_finite() && step_m != 0.0) {
            return Err(CrosstalkError::Step { step_m });
        }
        let rise_secs = settings.rise_secs;
        if !(rise_secs.is_finite() && (0.0..=settings.max_duration_secs).contains(&rise_secs)) {
            return Err(CrosstalkError::Rise {
                rise_secs,
                max_secs: settings.max_duration_secs,
            });
        }
        let analysis =
            StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).map_err(analysis_error)?;
        let (lin, start) = match controller {
            // Analytic, and the pose is its own equilibrium.
            Controller::Pd => (LinearLoop::at(mech, pose, gains)?, pose),
            _ => {
                let actuation = Actuation {
                    reference: Reference::Hold(pose),
                    control: controller.control(pose, gains, Vec::new())?,
                };
                let start = equilibrium(mech, &actuation, pose)?;
                (linearise(mech, &actuation, start)?, start)
            }
        };
        let (duration_secs, _) = lin.timing(settings)?;
        let linear = lin.crosstalk(step_m, settings)?;
        let nonlinear = nonlinear(mech, controller, pose, &lin, gains, step_m, settings)?;
        Ok(Self {
            pose: PoseKeys {
                alpha_rad: pose.alpha_rad,
                beta_rad: pose.beta_rad,
                z_m: pose.z_m,
            },
            control: controller.name(),
            controller_mechanism: controller.model().map(|m| m.name.clone()),
            start_pose: PoseKeys {
                alpha_rad: start.alpha_rad,
                beta_rad: start.beta_rad,
                z_m: start.z_m,
            },
            gains: GainKeys {
                kp_n_per_m: gains.kp_n_per_m,
                kd_ns_per_m: gains.kd_ns_per_m,
            },
            step_m,
            rise_secs,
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
