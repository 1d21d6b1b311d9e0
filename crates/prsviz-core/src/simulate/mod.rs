//! Forward dynamics: the mechanism's motion under given actuator forces, integrated in time.
//!
//! The state is (q0, q̇0) with q0 = (α, β, z), the independent coordinates of the virtual-work
//! model (`model::dynamics`), so every state is on the constraint manifold by construction: the
//! parasitic x, y, γ, the sliders and the links follow from q0 in closed form. The equation is
//! eq. 28 solved for q̈0:
//!
//! ```text
//! M(q0) q̈0 = Jᵀ (τ + f) + Q_e − C(q0, q̇0) q̇0 − G(q0)
//! ```
//!
//! with f the sliders' friction on their rails ([`crate::model::mechanism::SliderFriction`]:
//! smoothed Coulomb and viscous; none unless the mechanism file gives it).
//!
//! It is integrated by `ode_solvers`' DOP853 (Hairer's explicit Runge–Kutta pair of order 8(5,3) with
//! step-size control): the right-hand side is smooth and non-stiff at the sizes of this
//! mechanism, and tolerances near rounding (1e-10 relative) are met in few steps. The forces τ
//! come from an [`Actuation`]: open loop from the inverse dynamics of a reference trajectory, a
//! PD controller on the slider travels (with steps on its set-points), or none.
//!
//! A state where a leg cannot reach, or where J is singular, or (for a built machine whose file
//! sets them, docs/real-machine.md) a joint is beyond its range or parts meet, stops the run
//! with a [`SimulationError`] that names the time and the reason; what was computed before is
//! kept. A drive with a `force_max_n` gives at most that force: the actuation's is clamped, and
//! each sample says which drives are saturated.
//!
//! ```
//! use prsviz_core::model::Mechanism;
//! use prsviz_core::simulate::{Actuation, Control, Reference, Simulator};
//! let traj = prsviz_core::trajectory::resolve("paper-eq23")?;
//! let actuation = Actuation {
//!     reference: Reference::Trajectory(Box::new(traj)),
//!     control: Control::OpenLoop,
//! };
//! let mut sim = Simulator::from_reference(Mechanism::paper(), actuation, None, Default::default())?;
//! let (samples, stopped) = sim.run(1.0, 101);
//! assert!(stopped.is_none() && samples.len() == 101);
//! // In its first second the open-loop motion is still on the trajectory (docs/simulation.md).
//! assert!(samples[100].tracking_error_m().amax() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod actuation;
pub mod plan;

use std::cell::Cell;

use nalgebra::Vector3;
use ode_solvers::{Dop853, OutputType, SVector, System};

/// The integrator's state: q0, q̇0 and the time itself (see [`Rhs`]).
type Vector7 = SVector<f64, 7>;

pub use actuation::{
    AccelerationGains, Actuation, Control, Feedforward, Offset, Offsets, PdGains, Reference,
    SetpointStep, minimum_jerk, same_kinematics, time_secs,
};

use crate::model::coupling;
use crate::model::dynamics::{self, Wrench};
use crate::model::kinematics::{Kinematics, PoseError};
use crate::model::{DynamicsError, Mechanism, Pose};

/// Settings of the integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationOptions {
    /// DOP853's relative tolerance on every state component per step. Default 1e-10: the
    /// open-loop round trip over `paper-eq23`, interval by interval, stays within 1e-16 m of the
    /// reference (the tests' bound is 1e-12), at a cost measured in docs/simulation.md
    /// ("Speed").
    pub relative_tolerance: f64,
    /// The absolute tolerance (rad, m, rad/s, m/s alike). Default 1e-12.
    pub absolute_tolerance: f64,
    /// The run stops when |det J| falls below this fraction of |det J at home| (or changes sign):
    /// the actuators lose control of a direction there and M_g = J⁻ᵀ M J⁻¹ diverges. Default 1e-6.
    pub singular_det_ratio: f64,
    /// The run stops when a leg's link comes within this of perpendicular to its rail, as the
    /// cosine of the angle between them, |l_i·e_i| / l: J_i ∝ 1 / (l_i·e_i) is unbounded there
    /// (the edge of the leg's reach), the slider would have to move ever faster, and the
    /// integrator's steps shrink towards it without end. Default 1e-3 (within 0.06° of
    /// perpendicular; J_i a thousand times its size with the link along the rail).
    pub reach_edge_cos: f64,
    /// Steps allowed between two output samples before the run gives up. Default 100 000.
    pub max_steps_per_sample: u32,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-10,
            absolute_tolerance: 1e-12,
            singular_det_ratio: 1e-6,
            reach_edge_cos: 1e-3,
            max_steps_per_sample: 100_000,
        }
    }
}

/// The longest span integrated in one go ([`SimulationOptions::max_steps_per_sample`] applies
/// to each): a second.
pub const CHUNK_SECS: f64 = 1.0;

/// Why a simulation stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimulationError {
    #[error("at t = {t_secs:.6} s the mechanism leaves its workspace: {error}")]
    LeftWorkspace { t_secs: f64, error: PoseError },
    #[error(
        "at t = {t_secs:.6} s J becomes singular (det J = {det_j:.3e} m², {ratio:.1e} of its home \
         value): the actuators lose control of the platform there"
    )]
    Singular { t_secs: f64, det_j: f64, ratio: f64 },
    #[error(
        "at t = {t_secs:.6} s J becomes unbounded: leg {leg}'s link is {angle_deg:.3}° from its \
         rail, nearly perpendicular to it (the edge of its reach), and the slider would have to \
         move ever faster"
    )]
    ReachEdge {
        t_secs: f64,
        /// 1-based.
        leg: usize,
        angle_deg: f64,
    },
    #[error("at t = {t_secs:.6} s the mechanism reaches a limit of the machine: {limit}")]
    MachineLimit {
        t_secs: f64,
        /// Where it stopped: "leg 2's spherical joint at its 30° cone", "link 1 meets the
        /// platform" ([`crate::model::Limit::stop`]).
        limit: String,
    },
    #[error("at t = {t_secs:.6} s the reference motion has no actuator forces: {error}")]
    Reference { t_secs: f64, error: DynamicsError },
    #[error("at t = {t_secs:.6} s the integrator gave up: {message}")]
    Integrator { t_secs: f64, message: String },
    #[error("the initial state is not usable: {0}")]
    Initial(String),
    /// A signal asked the command to stop ([`crate::interrupt`]); the integrator notices at its
    /// next evaluation.
    #[error("interrupted at t = {t_secs:.6} s")]
    Interrupted { t_secs: f64 },
}

impl SimulationError {
    /// When the run stopped.
    pub fn t_secs(&self) -> Option<f64> {
        match self {
            Self::LeftWorkspace { t_secs, .. }
            | Self::Singular { t_secs, .. }
            | Self::ReachEdge { t_secs, .. }
            | Self::MachineLimit { t_secs, .. }
            | Self::Reference { t_secs, .. }
            | Self::Integrator { t_secs, .. }
            | Self::Interrupted { t_secs } => Some(*t_secs),
            Self::Initial(_) => None,
        }
    }
}

/// The state of the mechanism: q0 and q̇0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub pose: Pose,
    pub q_dot: Vector3<f64>,
}

/// One output sample of a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationSample {
    pub t_secs: f64,
    pub pose: Pose,
    pub q_dot: Vector3<f64>,
    pub q_ddot: Vector3<f64>,
    /// The actuator forces applied (N along each rail): the actuation's, clamped to the drives'
    /// `force_max_n` where the mechanism file sets one.
    pub forces_n: Vector3<f64>,
    /// Whether each drive is saturated: the actuation asked for more than `force_max_n`, and
    /// got that limit (never, without one).
    pub saturated: [bool; 3],
    /// Slider travel h and its rate.
    pub heights_m: Vector3<f64>,
    pub rates_mps: Vector3<f64>,
    /// The reference travel (set-points for PD, the trajectory's h otherwise) and its rate.
    pub reference_heights_m: Vector3<f64>,
    pub reference_rates_mps: Vector3<f64>,
    /// Kinetic plus potential energy T + V (J).
    pub energy_j: f64,
}

impl SimulationSample {
    /// h − h_ref of each slider (m).
    pub fn tracking_error_m(&self) -> Vector3<f64> {
        self.heights_m - self.reference_heights_m
    }
}

/// What the right-hand side computes at one state that a sample reports (small: it is
/// returned at every evaluation, and the kinematics it comes from is a kilobyte).
struct Evaluation {
    q_ddot: Vector3<f64>,
    forces_n: Vector3<f64>,
    saturated: [bool; 3],
    heights_m: Vector3<f64>,
    rates_mps: Vector3<f64>,
    reference_heights_m: Vector3<f64>,
    reference_rates_mps: Vector3<f64>,
    /// T + V, when asked for.
    energy_j: Option<f64>,
}

/// What the integrator's callbacks share: the model and a record of the last failure.
struct Context<'a> {
    mech: &'a Mechanism,
    actuation: &'a Actuation,
    wrench: Option<Wrench>,
    disturbance: Option<Wrench>,
    options: SimulationOptions,
    /// Set-point offsets in force now (steps and moves already complete).
    offsets_m: [f64; 3],
    /// Set-point moves under way.
    moving: &'a [SetpointStep],
    /// Offsets that replace the steps' and moves' ([`Simulator::acceleration_with`]).
    offsets_override: Option<actuation::Offsets>,
    /// A held reference, made once (borrowed: its kinematics is a kilobyte, and a context is
    /// made for every sample).
    held: Option<&'a actuation::HeldReference>,
    /// det J at home ([`Mechanism::home_det_j`]), the scale of the singularity check, made once.
    home_det_j: f64,
    /// 1 / (reach_edge_cos · l): the bound on 1 / |l_i·e_i| of the reach-edge check, made once.
    reach_edge_per_m: f64,
    /// A built machine's joint ranges and parts, where its file sets them: a state beyond them
    /// stops the run (docs/real-machine.md). Made once.
    real: Option<&'a crate::model::RealLimits>,
    /// The last failure met by an evaluation of a finite state.
    failure: Cell<Option<SimulationError>>,
    /// The last accepted step's size, to start the next interval with.
    last_step: Cell<f64>,
    last_x: Cell<f64>,
    evaluations: Cell<u64>,
    /// Accepted steps (counted by `solout`, which a failed run also calls).
    accepted: Cell<u64>,
}

impl Context<'_> {
    /// The model at `state`, with its energy when `energy` (a sample's; the integrator needs
    /// only q̈).
    fn evaluate(&self, t: f64, state: &State, energy: bool) -> Result<Evaluation, SimulationError> {
        self.evaluations.set(self.evaluations.get() + 1);
        let mech = self.mech;
        // Borrowed out of the result, not moved out of it (a kilobyte copied per evaluation).
        let at = Kinematics::at(mech, state.pose);
        let kin = match &at {
            Ok(kin) => kin,
            Err(error) => {
                return Err(SimulationError::LeftWorkspace {
                    t_secs: t,
                    error: *error,
                });
            }
        };
        let det_j = kin.det_j();
        let home = self.home_det_j;
        let ratio = (det_j / home).abs();
        if coupling::is_beyond(det_j, home) || ratio < self.options.singular_det_ratio {
            return Err(SimulationError::Singular {
                t_secs: t,
                det_j,
                ratio,
            });
        }
        // |l_i·e_i| / l < reach_edge_cos, as 1 / |l_i·e_i| (stored) against a bound made once.
        if let Some(i) = kin
            .legs
            .iter()
            .position(|leg| leg.inverse_link_along_rail.abs() > self.reach_edge_per_m)
        {
            let cos = (kin.legs[i].inverse_link_along_rail * mech.geometry.link_length_m)
                .recip()
                .abs();
            return Err(SimulationError::ReachEdge {
                t_secs: t,
                leg: i + 1,
                angle_deg: cos.acos().to_degrees(),
            });
        }
        // A joint beyond its range, or parts that meet: the machine stops there, as at the
        // edge of a leg's reach (the drives' force is clamped below, not a stop).
        if let Some(real) = self.real {
            let limits = real.at(mech, kin, None);
            if let Some(l) = limits.binding() {
                return Err(SimulationError::MachineLimit {
                    t_secs: t,
                    limit: l.stop(),
                });
            }
        }
        let m = dynamics::mass_matrix(mech, kin);
        // C q̇0 + G in one pass over the bodies.
        let c_and_g = dynamics::velocity_and_gravity_force(mech, kin, &state.q_dot);
        let q_e = [self.wrench, self.disturbance]
            .iter()
            .flatten()
            .map(|w| dynamics::external_force(kin, w))
            .sum::<Vector3<f64>>();
        let drive = self.actuation.forces(
            mech,
            t,
            kin,
            &state.q_dot,
            self.wrench.as_ref(),
            &self
                .offsets_override
                .unwrap_or_else(|| actuation::Offsets::at(&self.offsets_m, self.moving, t)),
            self.held,
        )?;
        // A drive gives at most its force: what the actuation asks beyond it is clamped.
        let (applied, saturated) = match mech.drives.force_max_n {
            Some(limit) => (
                drive.forces_n.map(|f| f.clamp(-limit, limit)),
                std::array::from_fn(|i| drive.forces_n[i].abs() > limit),
            ),
            None => (drive.forces_n, [false; 3]),
        };
        // Each slider's friction on its rail acts where the actuator does.
        let friction = &mech.slider_friction;
        let on_rails = if friction.is_none() {
            applied
        } else {
            applied + friction.forces_n(&(kin.jacobian * state.q_dot))
        };
        let rhs = kin.jacobian.tr_mul(&on_rails) + q_e - c_and_g;
        // M is symmetric positive definite wherever the mechanism has mass, and 3 × 3: its
        // closed-form inverse (cofactors over det M, nine independent divisions) is cheaper
        // than a Cholesky factor and its solve (three square roots, and divisions each waiting
        // on the one before).
        let q_ddot = m
            .try_inverse()
            .map(|inverse| inverse * rhs)
            .ok_or_else(|| SimulationError::Integrator {
                t_secs: t,
                message: "the mass matrix M is singular (a massless design?)".into(),
            })?;
        Ok(Evaluation {
            q_ddot,
            forces_n: applied,
            saturated,
            heights_m: kin.slider_heights_m(),
            rates_mps: kin.jacobian * state.q_dot,
            reference_heights_m: drive.reference_heights_m,
            reference_rates_mps: drive.reference_rates_mps,
            energy_j: energy.then(|| {
                dynamics::kinetic_energy_j(&m, &state.q_dot)
                    + dynamics::potential_energy_j(mech, kin)
            }),
        })
    }
}

/// Whether the time `t_break` is reached at `t`: at or before it, or after it by no more than
/// rounding (1e-12 s at times of order a second). A move that began at one sample time and
/// ends at another ends a rounding error away from it (0.121 + 0.02 is 0.14100000000000001):
/// integrating over that sliver would be a step-size underflow, not a simulation.
fn reached(t_break: f64, t: f64) -> bool {
    t_break <= t + 1e-12 * t.abs().max(1.0)
}

fn to_state(y: &Vector7) -> State {
    State {
        pose: Pose::new(y[0], y[1], y[2]),
        q_dot: Vector3::new(y[3], y[4], y[5]),
    }
}

fn from_state(s: &State, t_secs: f64) -> Vector7 {
    Vector7::from([
        s.pose.alpha_rad,
        s.pose.beta_rad,
        s.pose.z_m,
        s.q_dot.x,
        s.q_dot.y,
        s.q_dot.z,
        t_secs,
    ])
}

/// The integrator's view of the model. A state that cannot be evaluated gets NaN derivatives:
/// DOP853 then rejects the step and shrinks it, so a run that truly leaves the workspace ends
/// in a step-size underflow at the crossing, and the failure recorded there is reported.
///
/// Time is carried as a seventh state component (ṫ = 1) and read from the state, not from the
/// integrator's stage time, which makes the system autonomous: ode_solvers 0.6.2's DOP853
/// tableau has c₁₂ = 0 where Hairer's method evaluates stage 12 at x + h, so a right-hand side
/// that reads the stage time (open-loop τ(t), a moving reference) loses the method's order and
/// the step size collapses (about 5 µs instead of milliseconds over `paper-eq23`). With t in the
/// state every stage sees the time consistent with its state, and the order is restored.
struct Rhs<'c, 'a>(&'c Context<'a>);

impl System<f64, Vector7> for Rhs<'_, '_> {
    fn system(&self, _stage_t: f64, y: &Vector7, dy: &mut Vector7) {
        let s = to_state(y);
        let t = y[6];
        if crate::interrupt::requested() {
            // NaN stops the integrator at once; the cause is the signal, at the time it was
            // first seen (the stages after see the NaN state, and its NaN time).
            let first = self.0.failure.take();
            self.0
                .failure
                .set(first.or(Some(SimulationError::Interrupted { t_secs: t })));
            *dy = Vector7::repeat(f64::NAN);
            return;
        }
        match self.0.evaluate(t, &s, false) {
            Ok(e) => {
                *dy = Vector7::from([
                    s.q_dot.x, s.q_dot.y, s.q_dot.z, e.q_ddot.x, e.q_ddot.y, e.q_ddot.z, 1.0,
                ]);
            }
            Err(err) => {
                // A state already poisoned by NaN says nothing new; keep the real cause.
                if y.iter().all(|v| v.is_finite()) {
                    self.0.failure.set(Some(err));
                }
                *dy = Vector7::repeat(f64::NAN);
            }
        }
    }

    fn solout(&mut self, x: f64, _y: &Vector7, _dy: &Vector7) -> bool {
        self.0.accepted.set(self.0.accepted.get() + 1);
        let step = x - self.0.last_x.get();
        if step > 0.0 {
            self.0.last_step.set(step);
        }
        self.0.last_x.set(x);
        false
    }
}

/// A simulation that advances in time: the command line runs it to the end, the window a
/// frame's worth at a time.
#[derive(Clone)]
pub struct Simulator {
    mech: Mechanism,
    actuation: Actuation,
    wrench: Option<Wrench>,
    /// A wrench the controller does not know of ([`Simulator::set_disturbance`]).
    disturbance: Option<Wrench>,
    options: SimulationOptions,
    t_secs: f64,
    state: State,
    offsets_m: [f64; 3],
    /// Steps not yet reached, in time order.
    pending: Vec<SetpointStep>,
    /// Moves begun and not yet complete.
    moving: Vec<SetpointStep>,
    last_step: f64,
    evaluations: u64,
    steps: u64,
    /// The sample of the current state, made by the last interval's end check.
    cached: Option<SimulationSample>,
    /// A held reference's kinematics and forces (the same at every evaluation).
    held: Option<actuation::HeldReference>,
    /// The joint ranges and parts of a built machine, where its file sets them.
    real: Option<crate::model::RealLimits>,
}

impl Simulator {
    /// A simulation from `initial` at t = 0 (the reference's initial state by default:
    /// [`Simulator::from_reference`]).
    pub fn new(
        mech: Mechanism,
        actuation: Actuation,
        initial: State,
        wrench: Option<Wrench>,
        options: SimulationOptions,
    ) -> Result<Self, SimulationError> {
        let mut pending = actuation.steps().to_vec();
        pending.sort_by(|a, b| a.at_secs.total_cmp(&b.at_secs));
        let held = actuation
            .held(&mech, wrench.as_ref())
            .map_err(|e| SimulationError::Initial(format!("the held pose: {e}")))?;
        // Only what stops a run: a drive's force limit clamps instead.
        let real = crate::model::RealLimits::of(&mech)
            .filter(|_| !mech.joints.is_none() || mech.shapes.is_some());
        let sim = Self {
            held,
            real,
            mech,
            actuation,
            wrench,
            disturbance: None,
            options,
            t_secs: 0.0,
            state: initial,
            offsets_m: [0.0; 3],
            pending,
            moving: Vec::new(),
            last_step: 0.0,
            evaluations: 0,
            steps: 0,
            cached: None,
        };
        sim.sample()
            .map_err(|e| SimulationError::Initial(e.to_string()))?;
        Ok(sim)
    }

    /// The same simulation started at `t_secs` instead of 0 (the reference is read at that time
    /// on); steps before it are dropped.
    pub fn starting_at(mut self, t_secs: f64) -> Self {
        self.t_secs = t_secs;
        self.cached = None;
        self.pending.retain(|s| s.at_secs >= t_secs);
        self
    }

    /// This simulation, not yet run, resumed at `t_secs` in `state`: the steps and moves due by
    /// then taken as a run would have them (a move under way keeps its own start), the rest
    /// pending. For re-integrating one stretch of a run from a sample of it.
    pub fn resumed_at(&self, t_secs: f64, state: State) -> Self {
        let mut sim = self.clone();
        sim.t_secs = t_secs;
        sim.state = state;
        sim.cached = None;
        sim.take_due_steps();
        sim
    }

    /// Starts where the actuation's reference starts, at its velocity.
    pub fn from_reference(
        mech: Mechanism,
        actuation: Actuation,
        wrench: Option<Wrench>,
        options: SimulationOptions,
    ) -> Result<Self, SimulationError> {
        let s = actuation.reference().sample(0.0);
        let initial = State {
            pose: s.pose,
            q_dot: s.q_dot,
        };
        Self::new(mech, actuation, initial, wrench, options)
    }

    pub fn t_secs(&self) -> f64 {
        self.t_secs
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Right-hand-side evaluations and accepted steps so far.
    pub fn work(&self) -> (u64, u64) {
        (self.evaluations, self.steps)
    }

    /// Adds `delta_m` to one slider's set-point from now on (the window's step buttons).
    pub fn step_now(&mut self, leg: usize, delta_m: f64) {
        if leg < 3 && delta_m.is_finite() {
            self.offsets_m[leg] += delta_m;
            // The forces at this instant change with the set-point.
            self.cached = None;
        }
    }

    /// A wrench on the platform from now on that the controller does not know of (the
    /// window's load): unlike the wrench given at the start, which a reference feedforward
    /// balances, it is left to the feedback. Non-finite components are refused (kept as was).
    pub fn set_disturbance(&mut self, disturbance: Option<Wrench>) {
        if disturbance.is_none_or(|w| w.is_finite()) {
            self.disturbance = disturbance;
            // The accelerations at this instant change with the load.
            self.cached = None;
        }
    }

    /// Moves one slider's set-point by `delta_m` from now on, over `rise_secs` along the
    /// minimum-jerk profile (at once when it is 0: [`Simulator::step_now`]). A move that is
    /// not finite, or of a leg that is not 0, 1 or 2, is ignored.
    pub fn move_now(&mut self, leg: usize, delta_m: f64, rise_secs: f64) {
        if !(rise_secs.is_finite() && rise_secs > 0.0) {
            self.step_now(leg, delta_m);
        } else if leg < 3 && delta_m.is_finite() {
            // Its offset, rate and acceleration start at zero: the forces now are unchanged.
            self.moving.push(SetpointStep {
                leg,
                delta_m,
                at_secs: self.t_secs,
                rise_secs,
            });
        }
    }

    /// Whether a set-point move is under way.
    pub fn is_moving(&self) -> bool {
        !self.moving.is_empty()
    }

    /// Applies every pending step due by now, and folds the moves complete by now into the
    /// offsets.
    fn take_due_steps(&mut self) {
        while self
            .pending
            .first()
            .is_some_and(|s| s.at_secs <= self.t_secs)
        {
            let s = self.pending.remove(0);
            if s.rise_secs > 0.0 && s.rise_secs.is_finite() {
                // Its own start (the integration stops there, so it is now, unless a run
                // resumed later: [`Simulator::resumed_at`]).
                self.moving.push(s);
            } else {
                self.step_now(s.leg, s.delta_m);
            }
        }
        let t = self.t_secs;
        let (done, going): (Vec<SetpointStep>, Vec<SetpointStep>) =
            std::mem::take(&mut self.moving)
                .into_iter()
                .partition(|m| reached(m.end_secs(), t));
        for m in &done {
            // Complete: its offset is δh with zero rate and acceleration, as the profile ends.
            self.offsets_m[m.leg] += m.delta_m;
        }
        self.moving = going;
    }

    /// The next time the forces change their law: a pending step or a move's end.
    fn next_break_secs(&self) -> Option<f64> {
        let step = self.pending.first().map(|s| s.at_secs);
        let end = self
            .moving
            .iter()
            .map(SetpointStep::end_secs)
            .fold(None, |a: Option<f64>, e| Some(a.map_or(e, |a| a.min(e))));
        match (step, end) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    fn context(&self) -> Context<'_> {
        Context {
            mech: &self.mech,
            actuation: &self.actuation,
            wrench: self.wrench,
            disturbance: self.disturbance,
            options: self.options,
            offsets_m: self.offsets_m,
            moving: &self.moving,
            offsets_override: None,
            held: self.held.as_ref(),
            home_det_j: self.mech.home_det_j(),
            reach_edge_per_m: (self.options.reach_edge_cos * self.mech.geometry.link_length_m)
                .recip(),
            real: self.real.as_ref(),
            failure: Cell::new(None),
            last_step: Cell::new(self.last_step),
            last_x: Cell::new(self.t_secs),
            evaluations: Cell::new(0),
            accepted: Cell::new(0),
        }
    }

    /// The output sample of the current state (the one the last interval's end check made,
    /// unless a step changed the forces since).
    pub fn sample(&self) -> Result<SimulationSample, SimulationError> {
        match self.cached {
            Some(s) => Ok(s),
            None => self.sample_of(self.t_secs, &self.state),
        }
    }

    /// q̈ now with the set-points offset by `offsets` (heights, rates and accelerations) in
    /// place of the steps and moves: the closed loop's response to its inputs, for
    /// linearising it ([`crate::crosstalk::linearise`]).
    pub fn acceleration_with(
        &self,
        offsets: &actuation::Offsets,
    ) -> Result<Vector3<f64>, SimulationError> {
        let ctx = Context {
            offsets_override: Some(*offsets),
            ..self.context()
        };
        Ok(ctx.evaluate(self.t_secs, &self.state, false)?.q_ddot)
    }

    fn sample_of(&self, t_secs: f64, state: &State) -> Result<SimulationSample, SimulationError> {
        let e = self.context().evaluate(t_secs, state, true)?;
        Ok(SimulationSample {
            t_secs,
            pose: state.pose,
            q_dot: state.q_dot,
            q_ddot: e.q_ddot,
            forces_n: e.forces_n,
            saturated: e.saturated,
            heights_m: e.heights_m,
            rates_mps: e.rates_mps,
            reference_heights_m: e.reference_heights_m,
            reference_rates_mps: e.reference_rates_mps,
            // Asked for above, so always there.
            energy_j: e.energy_j.unwrap_or(f64::NAN),
        })
    }

    /// Integrates to `t_end_secs`, stopping at every set-point step on the way (a force jump is
    /// a new initial-value problem, not something to step across) and at every move's end (its
    /// jerk jumps there). On failure the state stays at the last good time before it.
    pub fn advance_to(&mut self, t_end_secs: f64) -> Result<(), SimulationError> {
        while self.t_secs < t_end_secs {
            self.take_due_steps();
            let target = match self.next_break_secs() {
                Some(b) if b < t_end_secs && !reached(b, self.t_secs) => b,
                _ => t_end_secs,
            };
            self.integrate(target)?;
        }
        // A step due exactly now takes effect before the sample at this time is read.
        self.take_due_steps();
        Ok(())
    }

    /// DOP853 from now to `t_end` (dense output every `dx` when asked for), with the options'
    /// tolerances, starting with the last accepted step's size, on the right-hand side `ctx`.
    fn solver<'c, 'a>(
        &self,
        ctx: &'c Context<'a>,
        t_end: f64,
        dx: f64,
        output: OutputType,
    ) -> Dop853<f64, Vector7, Rhs<'c, 'a>> {
        let span = t_end - self.t_secs;
        let h0 = if self.last_step > 0.0 {
            self.last_step.min(span)
        } else {
            0.0
        };
        Dop853::from_param(
            Rhs(ctx),
            self.t_secs,
            t_end,
            dx,
            from_state(&self.state, self.t_secs),
            self.options.relative_tolerance,
            self.options.absolute_tolerance,
            0.9,
            0.0,
            0.333,
            6.0,
            span,
            h0,
            self.options.max_steps_per_sample,
            1000,
            output,
        )
    }

    /// Integrates to `target`. A span longer than [`CHUNK_SECS`] is integrated in chunks that
    /// end on whole multiples of it on the run's clock, so that the steps allowed grow with the
    /// span: how many rows a user asks for does not decide whether a run succeeds
    /// (`samples = 2` over an hour took the hour in one segment of at most 100 000 steps), and
    /// rows that fall on chunk ends do not change the path. Spans up to a chunk, every run with
    /// rows closer than a second, integrate as before.
    fn integrate(&mut self, target: f64) -> Result<(), SimulationError> {
        if target - self.t_secs <= CHUNK_SECS {
            return self.integrate_span(target);
        }
        loop {
            let next = ((self.t_secs / CHUNK_SECS).floor() + 1.0) * CHUNK_SECS;
            if next >= target || reached(target, next) {
                return self.integrate_span(target);
            }
            self.integrate_span(next)?;
        }
    }

    fn integrate_span(&mut self, target: f64) -> Result<(), SimulationError> {
        if reached(target, self.t_secs) {
            // A sliver of rounding (a break just before the sample asked for): the state
            // does not move in it, and DOP853 cannot step it.
            self.t_secs = target;
            self.cached = None;
            return Ok(());
        }
        let span = target - self.t_secs;
        let y0 = from_state(&self.state, self.t_secs);
        let (result, y_end, evaluations, failure, last_step, last_x) = {
            let ctx = self.context();
            let mut solver = self.solver(&ctx, target, span, OutputType::Sparse);
            let result = solver.integrate();
            let y_end = solver.y_out().last().copied().unwrap_or(y0);
            (
                result,
                y_end,
                ctx.evaluations.get(),
                ctx.failure.take(),
                ctx.last_step.get(),
                ctx.last_x.get(),
            )
        };
        self.evaluations += evaluations;
        match result {
            Ok(stats) => {
                self.steps += u64::from(stats.accepted_steps);
                let state = to_state(&y_end);
                // The end state must itself be usable (DOP853 evaluated it, but a failure there
                // does not stop it); its sample is kept for `sample`.
                self.cached = Some(self.sample_of(target, &state)?);
                self.state = state;
                self.t_secs = target;
                if last_step > 0.0 {
                    self.last_step = last_step;
                }
                Ok(())
            }
            Err(e) => Err(failure.unwrap_or(SimulationError::Integrator {
                t_secs: last_x,
                // In the model's words, not the solver's ("Stopped at x = …").
                message: match e {
                    ode_solvers::dop_shared::IntegrationError::MaxNumStepReached {
                        n_step, ..
                    } => format!(
                        "it took more than {n_step} steps without reaching t = {} s: the motion \
                         is too fast or too stiff there for the tolerances (a gain too high, or \
                         a pose near a singularity)",
                        crate::human::Num(target)
                    ),
                    ode_solvers::dop_shared::IntegrationError::StepSizeUnderflow { .. } => {
                        "its step became too small for the time to resolve".to_owned()
                    }
                    ode_solvers::dop_shared::IntegrationError::StiffnessDetected { .. } => {
                        "the motion became stiff (a time scale far below the rows' spacing)"
                            .to_owned()
                    }
                },
            })),
        }
    }

    /// Runs for `duration_secs` from where it stands (t = 0 unless [`Simulator::starting_at`]
    /// moved the start) and returns `samples` equally spaced samples, both ends included, with
    /// the error that stopped it early, if any (the samples then end before it).
    ///
    /// Between two breaks (set-point steps, moves' ends) the samples are read off DOP853's
    /// dense output (its interpolant of order 7, which the integrator's error control keeps
    /// as accurate as its steps) in one integration, not by stopping at each: at 1 ms samples
    /// and steps of about 5 ms that is three times fewer evaluations (docs/simulation.md).
    /// The samples are those of stopping at each to 1e-12 m (a test). Where the dense run
    /// fails it is run again sample by sample, so that a failure is met and reported exactly
    /// as by [`Simulator::advance_to`].
    pub fn run(
        &mut self,
        duration_secs: f64,
        samples: usize,
    ) -> (Vec<SimulationSample>, Option<SimulationError>) {
        let mut out = Vec::with_capacity(samples);
        let t0 = self.t_secs;
        let times: Vec<f64> = match samples {
            0 => Vec::new(),
            1 => vec![t0],
            n => (0..n)
                .map(|k| t0 + duration_secs * k as f64 / (n - 1) as f64)
                .collect(),
        };
        let mut k = 0;
        // After a dense run that failed, the rest goes sample by sample (it would fail again).
        let mut dense_ok = true;
        while k < times.len() {
            let t = times[k];
            if let Err(e) = self.advance_to(t) {
                return (out, Some(e));
            }
            match self.sample() {
                Ok(s) => out.push(s),
                Err(e) => return (out, Some(e)),
            }
            // The samples after this one that come before the next break, densely (a sample
            // at a break is read after the break, by `advance_to`).
            // The reference's end counts as a break: the integrator is not to look past it.
            let limit = self.next_break_secs().unwrap_or(f64::INFINITY).min(
                self.actuation
                    .reference()
                    .duration_secs()
                    .unwrap_or(f64::INFINITY),
            );
            let last = times[k..]
                .iter()
                .rposition(|&u| !reached(limit, u))
                .map_or(k, |m| k + m);
            if dense_ok && last > k + 1 {
                let dx = times[k + 1] - times[k];
                if let Some((states, complete)) = self.dense(times[last], dx, last - k, limit) {
                    let read = states.len();
                    for (j, state) in states.into_iter().enumerate() {
                        let tj = times[k + 1 + j];
                        match self.sample_of(tj, &state) {
                            Ok(s) => {
                                out.push(s);
                                self.state = state;
                                self.t_secs = tj;
                                self.cached = Some(s);
                            }
                            Err(e) => return (out, Some(e)),
                        }
                    }
                    // A run that failed gave the samples before its failure; the next ones
                    // are met one by one, and the failure where a stop at each meets it.
                    dense_ok = complete;
                    k += 1 + read;
                    continue;
                }
            }
            k += 1;
        }
        (out, None)
    }

    /// The states at `count` times dx apart after now, the last at `t_last` (before the break
    /// `limit`), by one integration with dense output, and whether it reached them all: a run
    /// that failed gives the states before the failure (each read in an accepted step), or its
    /// output off the grid none. `None` (nothing tried) where the span is too short.
    ///
    /// The integration runs on past `t_last` by half a spacing (or half the way to the break):
    /// ode_solvers 0.6.2 adds the end point x_end to a dense output by extrapolating the step
    /// before the last one wherever a grid point falls within rounding of x_end (9e-6 m off at
    /// the end of a tracking run, a test), so x_end is kept off the grid.
    fn dense(
        &mut self,
        t_last: f64,
        dx: f64,
        count: usize,
        limit: f64,
    ) -> Option<(Vec<State>, bool)> {
        let past = (0.5 * dx).min(0.5 * (limit - t_last));
        if !(dx > 0.0 && t_last > self.t_secs && past > 1e-9 * dx) {
            return None;
        }
        let t_end = t_last + past;
        let ctx = self.context();
        let mut solver = self.solver(&ctx, t_end, dx, OutputType::Dense);
        let result = solver.integrate();
        let evaluations = ctx.evaluations.get();
        let accepted = ctx.accepted.get();
        let last_step = ctx.last_step.get();
        let (xs, ys) = (solver.x_out(), solver.y_out());
        // The grid asked for: the start and `count` points dx apart, the last at t_last. The
        // output's longest prefix on it is good; all of it when the run succeeded.
        let near = |a: f64, b: f64| reached(a, b) && reached(b, a);
        let good = xs
            .iter()
            .enumerate()
            .take(count + 1)
            .take_while(|(j, x)| near(**x, self.t_secs + *j as f64 * dx))
            .count();
        let complete = result.is_ok() && xs.len() == count + 1 && good == count + 1;
        let states = ys.iter().take(good).skip(1).map(to_state).collect();
        self.evaluations += evaluations;
        self.steps += accepted;
        if last_step > 0.0 {
            self.last_step = last_step;
        }
        Some((states, complete))
    }
}

#[cfg(test)]
mod tests;
