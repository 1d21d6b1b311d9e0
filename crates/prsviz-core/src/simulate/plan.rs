//! A simulation as a front end asks for it: the command line's `simulate` and the Python
//! package's `simulate` share everything but the parsing. Each makes a [`SimulateRequest`],
//! [`SimulationPlan::new`] checks it against the mechanism (one set of checks for both, whose
//! messages name each parameter as the front end spells it, [`Spelling`]), and
//! [`SimulationPlan::run`] gives the rows and, when the run stopped early, why.

use anyhow::{Context, Result, bail};

use super::{
    Actuation, Control, Feedforward, PdGains, Reference, SetpointStep, SimulationOptions, Simulator,
};
use crate::choice::Choice;
use crate::export::SimulationRecord;
use crate::human::Num;
use crate::limits;
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis, Wrench};
use crate::trajectory::{Trajectory, TrajectoryFile};

/// How a simulation drives the sliders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlKind {
    OpenLoop,
    Pd,
    ComputedTorque,
    Decoupled,
    None,
}

impl ControlKind {
    /// Whether it feeds back the sliders' travel (PD gains and set-point steps apply).
    pub fn is_feedback(self) -> bool {
        matches!(self, Self::Pd | Self::ComputedTorque | Self::Decoupled)
    }

    /// Whether it has a model of the mechanism of its own (`controller_mechanism` applies).
    pub fn has_model(self) -> bool {
        matches!(self, Self::ComputedTorque | Self::Decoupled)
    }
}

impl Choice for ControlKind {
    const ALL: &'static [Self] = &[
        Self::OpenLoop,
        Self::Pd,
        Self::ComputedTorque,
        Self::Decoupled,
        Self::None,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::OpenLoop => "open-loop",
            Self::Pd => "pd",
            Self::ComputedTorque => "computed-torque",
            Self::Decoupled => "decoupled",
            Self::None => "none",
        }
    }

    fn help(self) -> &'static str {
        match self {
            Self::OpenLoop => {
                "τ(t) from the inverse dynamics of the trajectory, whatever the motion does"
            }
            Self::Pd => {
                "A PD controller on each slider's travel: τ = τ_ff + K_p (h_ref − h) + K_d (ḣ_ref − ḣ)"
            }
            Self::ComputedTorque => {
                "Computed torque with the controller's model: τ = M_g (ḧ_ref + K_d ė + K_p e) + C_g ḣ + G_g, its gains K_p / M_g,ii and K_d / M_g,ii"
            }
            Self::Decoupled => {
                "PD on each slider plus the controller's model's off-diagonal inertia times the other set-points' accelerations, and its static forces"
            }
            Self::None => "τ = 0",
        }
    }
}

/// What a PD controller adds to its feedback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedforwardKind {
    Reference,
    Gravity,
    None,
}

impl Choice for FeedforwardKind {
    const ALL: &'static [Self] = &[Self::Reference, Self::Gravity, Self::None];

    fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Gravity => "gravity",
            Self::None => "none",
        }
    }

    fn help(self) -> &'static str {
        match self {
            Self::Reference => {
                "The inverse-dynamics forces of the reference (the static forces at a held pose)"
            }
            Self::Gravity => "Gravity compensation G_g at the measured pose",
            Self::None => "None: gravity sags each slider by about G_g,i / K_p,i",
        }
    }
}

/// How a front end spells a request's parameters in the plan's messages: the command line's
/// options (`--kp 2000`, `--control pd`) or the Python function's parameters (`kp=2000`,
/// `control="pd"`). The library names no front end's flags itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spelling {
    Options,
    Parameters,
}

impl Spelling {
    /// The parameter `name` (`"kp"`, `"steps"`) as the front end writes it.
    pub fn name(self, name: &str) -> String {
        match self {
            // The command line repeats `--step` for each step; Python takes a list, `steps`.
            Self::Options => match name {
                "steps" => "--step".to_string(),
                _ => format!("--{}", name.replace('_', "-")),
            },
            Self::Parameters => name.to_string(),
        }
    }

    /// The parameter `name` given `value` (a word or a placeholder such as `K`), as written.
    pub fn given(self, name: &str, value: &str, quoted: bool) -> String {
        match (self, quoted) {
            (Self::Options, _) => format!("{} {value}", self.name(name)),
            (Self::Parameters, true) => format!("{name}={value:?}"),
            (Self::Parameters, false) => format!("{name}={value}"),
        }
    }
}

/// What `simulate` is asked, each value as given (the command line's options, or the Python
/// call's arguments); [`SimulationPlan::new`] checks them, alone and together.
#[derive(Clone, Debug)]
pub struct SimulateRequest {
    /// The reference motion; without it `pose` is held.
    pub trajectory: Option<TrajectoryFile>,
    /// The held pose (used without a trajectory).
    pub pose: Pose,
    /// Default: open loop with a trajectory; without one it must be given.
    pub control: Option<ControlKind>,
    pub kp_n_per_m: Option<[f64; 3]>,
    pub kd_ns_per_m: Option<[f64; 3]>,
    pub feedforward: FeedforwardKind,
    pub steps: Vec<SetpointStep>,
    /// Default: the trajectory's duration, or 0.5 s at a held pose.
    pub duration_secs: Option<f64>,
    /// Rows over [0, duration], both ends included. Default: the trajectory's `samples` (when the
    /// whole trajectory is simulated), else one row per millisecond.
    pub samples: Option<u64>,
    pub wrench: Option<Wrench>,
    /// Computed torque's model of the mechanism (default: the plant's own, exact).
    pub controller: Option<Mechanism>,
}

/// A checked simulation: the mechanism, what drives it, for how long and how many rows.
pub struct SimulationPlan {
    mech: Mechanism,
    warnings: Vec<String>,
    actuation: Actuation,
    wrench: Option<Wrench>,
    duration_secs: f64,
    samples: usize,
}

/// What a run gave: its rows, and why it stopped when it stopped before the end.
pub struct SimulationOutcome {
    pub records: Vec<SimulationRecord>,
    /// The cause of an early stop (a leg out of reach, a rail's end, a singular J), with the
    /// time and the leg; `None` when the whole duration was simulated.
    pub stop: Option<String>,
    /// The open loop's stop message adds why open loop departs (it has no feedback).
    pub open_loop: bool,
    pub wall_secs: f64,
    pub steps: u64,
    pub evaluations: u64,
}

impl SimulationOutcome {
    /// The time of the last row (s).
    pub fn simulated_secs(&self) -> f64 {
        self.records.last().map_or(0.0, |r| r.motion.t)
    }

    /// The largest |h − h_ref| over every row and slider (m).
    pub fn largest_error_m(&self) -> f64 {
        self.records
            .iter()
            .map(|r| {
                let t = &r.tracking;
                t.err1.abs().max(t.err2.abs()).max(t.err3.abs())
            })
            .fold(0.0, f64::max)
    }

    /// The message of an early stop, `None` when the run went to its end: the cause, where
    /// the rows before it are (`rows_are`, e.g. "are in out.csv"), and for the open loop why
    /// it departs.
    pub fn stop_message(&self, rows_are: &str) -> Option<String> {
        let cause = self.stop.as_ref()?;
        if self.records.is_empty() {
            return Some(format!("the simulation stopped at once: {cause}"));
        }
        let why = if self.open_loop {
            " (open loop has no feedback, and with its forces held the mechanism is unstable: \
             rounding grows by e^(λt), λ ≈ 16/s for the paper's design; `--control pd` follows \
             the trajectory, docs/simulation.md)"
        } else {
            ""
        };
        Some(format!(
            "the simulation stopped: {cause}; the {} rows before it (t = 0 to {} s) {rows_are}{why}",
            self.records.len(),
            Num(self.simulated_secs()),
        ))
    }
}

/// PD gains as given (`name` is the option or parameter, `--kp` or `--kd`): finite, not
/// negative, at most `max` (the physical bound of [`limits::physical`]).
pub fn check_gains(name: &str, gains: Option<[f64; 3]>, max: f64) -> Result<()> {
    if let Some(k) = gains
        && !k.iter().all(|k| k.is_finite() && *k >= 0.0)
    {
        bail!(
            "{name} {}, {}, {}: every gain must be a finite number, not negative",
            Num(k[0]),
            Num(k[1]),
            Num(k[2])
        );
    }
    if let Some(k) = gains
        && !k.iter().all(|k| *k <= max)
    {
        bail!(
            "{name} {}, {}, {}: every gain must be at most {}",
            Num(k[0]),
            Num(k[1]),
            Num(k[2]),
            Num(max)
        );
    }
    Ok(())
}

impl SimulationPlan {
    /// Checks `request` against `mech`; messages name its parameters as `spelling` says.
    pub fn new(mech: Mechanism, request: SimulateRequest, spelling: Spelling) -> Result<Self> {
        let name = |p: &str| spelling.name(p);
        let SimulateRequest {
            trajectory,
            pose,
            control,
            kp_n_per_m,
            kd_ns_per_m,
            feedforward,
            steps,
            duration_secs,
            samples,
            wrench,
            controller,
        } = request;
        let control = match (control, &trajectory) {
            (Some(c), _) => c,
            (None, Some(_)) => ControlKind::OpenLoop,
            (None, None) => bail!(
                "simulate needs {} (open loop or PD tracking), or {} or {} to hold the pose \
                 {}/{}/{}",
                name("trajectory"),
                spelling.given("control", "pd", true),
                spelling.given("control", "none", true),
                name("alpha"),
                name("beta"),
                name("z")
            ),
        };
        let reference = match &trajectory {
            Some(t) => Reference::Trajectory(Box::new(t.clone())),
            None if control == ControlKind::OpenLoop => {
                bail!(
                    "{} needs {}: its forces come from a motion",
                    spelling.given("control", "open-loop", true),
                    name("trajectory")
                )
            }
            None => {
                StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).with_context(
                    || {
                        format!(
                            "the held pose α = {} rad, β = {} rad, z = {} m is not usable",
                            Num(pose.alpha_rad),
                            Num(pose.beta_rad),
                            Num(pose.z_m)
                        )
                    },
                )?;
                Reference::Hold(pose)
            }
        };
        if let Some(d) = duration_secs
            && !(d.is_finite() && d > 0.0)
        {
            bail!(
                "{} {} s: must be a positive number of seconds",
                name("duration"),
                Num(d)
            );
        }
        let whole = duration_secs;
        let duration_secs = match (duration_secs, &trajectory) {
            (Some(d), Some(t)) if d > t.duration_secs() * (1.0 + 1e-12) => bail!(
                "{} {} s is longer than trajectory `{}` ({} s)",
                name("duration"),
                Num(d),
                t.name(),
                Num(t.duration_secs())
            ),
            (Some(d), _) => d,
            (None, Some(t)) => t.duration_secs(),
            (None, None) => 0.5,
        };
        if duration_secs > limits::MAX_SIMULATED_SECS {
            bail!(
                "{} {} s: at most {} s can be simulated",
                name("duration"),
                Num(duration_secs),
                Num(limits::MAX_SIMULATED_SECS)
            );
        }
        let samples = limits::check(
            "simulate rows",
            samples
                .or(trajectory
                    .as_ref()
                    .filter(|t| whole.is_none() || whole == Some(t.duration_secs()))
                    .and_then(|t| t.samples_hint()))
                .unwrap_or_else(|| (duration_secs * 1000.0).round() as u64 + 1),
            limits::MAX_EXPORT_ROWS,
        )? as usize;
        if samples < 2 {
            bail!("simulate rows: {samples} asked, at least 2 (the start and the end)");
        }
        let warnings = match &trajectory {
            Some(t) => crate::trajectory::check::validate(&mech, t, samples)?,
            None => Vec::new(),
        };
        if let Some(w) = &wrench
            && !w.is_finite()
        {
            bail!("{}: every component must be finite", name("wrench"));
        }
        if !control.is_feedback()
            && (kp_n_per_m.is_some() || kd_ns_per_m.is_some() || !steps.is_empty())
        {
            bail!(
                "{}, {} and {} are for {}, {} or {}",
                name("kp"),
                name("kd"),
                name("steps"),
                spelling.given("control", "pd", true),
                spelling.given("control", "computed-torque", true),
                spelling.given("control", "decoupled", true)
            );
        }
        if let Some(model) = &controller {
            if !control.has_model() {
                bail!(
                    "{} is for {} or {}",
                    name("controller_mechanism"),
                    spelling.given("control", "computed-torque", true),
                    spelling.given("control", "decoupled", true)
                );
            }
            if !super::same_kinematics(&mech, model) {
                bail!(
                    "{} `{}`: its geometry and gravity must be the plant's (`{}`); the \
                     controller's model may differ in masses and inertias only",
                    name("controller_mechanism"),
                    model.name,
                    mech.name
                );
            }
        }
        check_gains(
            &name("kp"),
            kp_n_per_m,
            limits::physical::MAX_STIFFNESS_N_PER_M,
        )?;
        check_gains(
            &name("kd"),
            kd_ns_per_m,
            limits::physical::MAX_DAMPING_NS_PER_M,
        )?;
        for s in &steps {
            let usable = s.leg <= 2
                && s.delta_m.is_finite()
                && s.at_secs.is_finite()
                && s.at_secs >= 0.0
                && s.rise_secs.is_finite()
                && s.rise_secs >= 0.0;
            if !usable {
                bail!(
                    "{} {}={} m@{} s~{} s: the leg must be 1, 2 or 3, the step finite and the \
                     time and rise time finite and not negative",
                    name("steps"),
                    s.leg + 1,
                    Num(s.delta_m),
                    Num(s.at_secs),
                    Num(s.rise_secs)
                );
            }
            if s.at_secs > duration_secs {
                bail!(
                    "{} {}={} m@{} s comes after the end of the run ({} s)",
                    name("steps"),
                    s.leg + 1,
                    Num(s.delta_m),
                    Num(s.at_secs),
                    Num(duration_secs)
                );
            }
        }
        let control = match control {
            ControlKind::OpenLoop => Control::OpenLoop,
            ControlKind::None => Control::Zero,
            ControlKind::ComputedTorque => {
                let (Some(kp), Some(kd)) = (kp_n_per_m, kd_ns_per_m) else {
                    bail!(
                        "{} needs {} (N/m) and {} (N·s/m), one value or three: its outer \
                         loop's gains are these over each leg's M_g,ii",
                        spelling.given("control", "computed-torque", true),
                        spelling.given("kp", "K", false),
                        spelling.given("kd", "D", false)
                    );
                };
                let model = controller.unwrap_or_else(|| mech.clone());
                let start = reference.sample(0.0).pose;
                let m_g = StaticAnalysis::at(&model, start, &AnalysisOptions::default())
                    .with_context(|| {
                        format!("the controller's model `{}` at the start", model.name)
                    })?
                    .joint_mass;
                let gains = PdGains {
                    kp_n_per_m: kp,
                    kd_ns_per_m: kd,
                };
                Control::ComputedTorque {
                    gains: super::AccelerationGains::matching(&gains, &m_g),
                    steps,
                    model: Box::new(model),
                }
            }
            ControlKind::Decoupled => {
                let (Some(kp), Some(kd)) = (kp_n_per_m, kd_ns_per_m) else {
                    bail!(
                        "{} needs {} (N/m) and {} (N·s/m), one value or three",
                        spelling.given("control", "decoupled", true),
                        spelling.given("kp", "K", false),
                        spelling.given("kd", "D", false)
                    );
                };
                Control::Decoupled {
                    gains: PdGains {
                        kp_n_per_m: kp,
                        kd_ns_per_m: kd,
                    },
                    steps,
                    model: Box::new(controller.unwrap_or_else(|| mech.clone())),
                }
            }
            ControlKind::Pd => {
                let (Some(kp), Some(kd)) = (kp_n_per_m, kd_ns_per_m) else {
                    bail!(
                        "{} needs {} (N/m) and {} (N·s/m), one value or three",
                        spelling.given("control", "pd", true),
                        spelling.given("kp", "K", false),
                        spelling.given("kd", "D", false)
                    );
                };
                Control::Pd {
                    gains: PdGains {
                        kp_n_per_m: kp,
                        kd_ns_per_m: kd,
                    },
                    feedforward: match feedforward {
                        FeedforwardKind::Reference => Feedforward::Reference,
                        FeedforwardKind::Gravity => Feedforward::Gravity,
                        FeedforwardKind::None => Feedforward::None,
                    },
                    steps,
                }
            }
        };
        Ok(Self {
            mech,
            warnings,
            actuation: Actuation { reference, control },
            wrench,
            duration_secs,
            samples,
        })
    }

    /// What the trajectory's check warns of (it is usable, but near a singularity or where some
    /// M_i ≤ 0), each line naming the trajectory; for the front end to show.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Simulates, and makes the rows. An early stop is not an error here: the rows before it
    /// come back with its cause.
    pub fn run(self) -> Result<SimulationOutcome> {
        let Self {
            mech,
            warnings: _,
            actuation,
            wrench,
            duration_secs,
            samples,
        } = self;
        let open_loop = matches!(actuation.control, Control::OpenLoop);
        let started = std::time::Instant::now();
        let mut sim = Simulator::from_reference(
            mech.clone(),
            actuation,
            wrench,
            SimulationOptions::default(),
        )?;
        let (rows, stop) = sim.run(duration_secs, samples);
        let wall_secs = started.elapsed().as_secs_f64();
        let records = rows
            .iter()
            .map(|s| SimulationRecord::of(&mech, s))
            .collect::<Result<_>>()?;
        let (evaluations, steps) = sim.work();
        Ok(SimulationOutcome {
            records,
            stop: stop.map(|e| e.to_string()),
            open_loop,
            wall_secs,
            steps,
            evaluations,
        })
    }
}
