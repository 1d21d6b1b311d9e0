//! Validation of a trajectory before use: sample it densely and report every interval of t where
//! it is not finite, leaves the workspace, makes J singular or near-singular, crosses to the far
//! side of a singularity of J, or breaks diagonal dominance (M_i ≤ 0); and, for a mechanism
//! whose file sets a built machine's limits (docs/real-machine.md), where a joint is beyond its
//! range or a drive needs more force (the inverse dynamics along the motion), speed (ḣ) or
//! acceleration (ḧ) than it has, each with its worst value.

use std::fmt;

use rayon::prelude::*;

use super::Trajectory;
use crate::human::Num;
use crate::model::coupling::JointMass;
use nalgebra::Vector3;

use crate::model::{
    AnalysisError, AnalysisOptions, JointViolation, Kinematics, Limit, Mechanism, PoseError,
    RealLimits, Warning, inverse_dynamics,
};

/// Settings of [`check`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckOptions {
    /// Samples over [0, duration], both ends included. Default 2001.
    pub samples: usize,
    pub analysis: AnalysisOptions,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            samples: 2001,
            analysis: AnalysisOptions::default(),
        }
    }
}

/// What is wrong at a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ProblemKind {
    /// q0, q̇0 or q̈0 is NaN or infinite.
    NonFinite,
    /// cos α + cos β ≤ 0.
    OutsideTiltDomain,
    /// Leg i (1-based) cannot reach.
    Unreachable { leg: usize },
    /// det J = 0.
    SingularJacobian,
    /// det J has the opposite sign to home's: the motion passes through a singularity of J.
    BeyondSingularity,
    /// |det J| below the near-singular threshold.
    NearSingular,
    /// M_i ≤ 0 for leg i (1-based).
    DominanceFails { leg: usize },
    /// Leg i's (1-based) ball joint beyond its cone.
    SphericalLimit { leg: usize },
    /// Leg i's revolute joint beyond its range.
    RevoluteLimit { leg: usize },
    /// Two parts closer than `shapes.clearance_m` allows (docs/real-machine.md).
    Interference {
        pair: crate::model::interference::Pair,
    },
    /// Leg i's drive needs more force than `force_max_n` (the inverse dynamics' τ_i).
    DriveForce { leg: usize },
    /// Leg i's slider moves faster than `speed_max_mps` (|ḣ_i|).
    DriveSpeed { leg: usize },
    /// Leg i's slider accelerates more than `acceleration_max_mps2` (|ḧ_i|).
    DriveAcceleration { leg: usize },
}

impl ProblemKind {
    /// Errors make the trajectory unusable; the others make its ICI meaningless there.
    pub fn is_error(&self) -> bool {
        !matches!(
            self,
            ProblemKind::NearSingular | ProblemKind::DominanceFails { .. }
        )
    }
}

impl fmt::Display for ProblemKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProblemKind::NonFinite => write!(f, "not finite (NaN or infinity)"),
            ProblemKind::OutsideTiltDomain => write!(f, "outside the tilt domain"),
            ProblemKind::Unreachable { leg } => write!(f, "leg {leg} unreachable"),
            ProblemKind::SingularJacobian => write!(f, "J singular"),
            ProblemKind::BeyondSingularity => write!(f, "beyond a singularity of J"),
            ProblemKind::NearSingular => write!(f, "J near-singular"),
            ProblemKind::DominanceFails { leg } => {
                write!(f, "M_{leg} ≤ 0 (not diagonally dominant)")
            }
            ProblemKind::SphericalLimit { leg } => {
                write!(f, "leg {leg}'s spherical joint beyond its cone")
            }
            ProblemKind::RevoluteLimit { leg } => {
                write!(f, "leg {leg}'s revolute joint beyond its range")
            }
            ProblemKind::Interference { pair } => {
                let (a, b) = pair.parts();
                write!(f, "{a} meets {b}")
            }
            ProblemKind::DriveForce { leg } => write!(f, "leg {leg}'s drive beyond its force"),
            ProblemKind::DriveSpeed { leg } => write!(f, "leg {leg}'s slider beyond its speed"),
            ProblemKind::DriveAcceleration { leg } => {
                write!(f, "leg {leg}'s slider beyond its acceleration")
            }
        }
    }
}

/// A run of consecutive samples with the same problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Interval {
    pub kind: ProblemKind,
    pub t_start_secs: f64,
    pub t_end_secs: f64,
    pub samples: usize,
    /// The detailed message at the first sample of the run.
    pub first: String,
    /// For a limit of the built machine: the sample beyond its limit by the most, its time and
    /// message (the worst value). `None` for the other kinds.
    pub worst: Option<(f64, String)>,
    /// How far beyond its limit the worst sample is, in the limit's own measure (for the
    /// comparison; NaN for the kinds without a limit).
    pub worst_excess: f64,
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} for t ∈ [{}, {}] s ({} sample{}); first at t = {} s: {}",
            self.kind,
            Num(self.t_start_secs),
            Num(self.t_end_secs),
            self.samples,
            if self.samples == 1 { "" } else { "s" },
            Num(self.t_start_secs),
            self.first
        )?;
        if let Some((t, message)) = &self.worst {
            write!(f, "; worst at t = {} s: {message}", Num(*t))?;
        }
        Ok(())
    }
}

/// The outcome of [`check`].
#[derive(Clone, Debug, PartialEq)]
pub struct CheckReport {
    pub trajectory: String,
    pub samples: usize,
    pub duration_secs: f64,
    /// Sorted by kind, then time.
    pub intervals: Vec<Interval>,
    /// A signal stopped the check ([`crate::interrupt`]): the samples after it were not
    /// looked at, so the report is not usable, whatever its intervals say.
    pub interrupted: bool,
}

impl CheckReport {
    pub fn errors(&self) -> impl Iterator<Item = &Interval> {
        self.intervals.iter().filter(|i| i.kind.is_error())
    }

    pub fn warnings(&self) -> impl Iterator<Item = &Interval> {
        self.intervals.iter().filter(|i| !i.kind.is_error())
    }

    pub fn is_usable(&self) -> bool {
        !self.interrupted && self.errors().next().is_none()
    }

    /// The earliest error, for one-line messages.
    pub fn first_error(&self) -> Option<&Interval> {
        self.errors()
            .min_by(|a, b| a.t_start_secs.total_cmp(&b.t_start_secs))
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "trajectory `{}`: {} samples over [0, {}] s",
            self.trajectory,
            self.samples,
            Num(self.duration_secs)
        )?;
        if self.interrupted {
            return writeln!(f, "interrupted: not every sample was checked");
        }
        if self.intervals.is_empty() {
            return writeln!(
                f,
                "ok: every sample is reachable, J is regular and M_i > 0 for every leg"
            );
        }
        for i in self.errors() {
            writeln!(f, "error:   {i}")?;
        }
        for i in self.warnings() {
            writeln!(f, "warning: {i}")?;
        }
        Ok(())
    }
}

/// A problem at one sample: its kind, its message, and for a built machine's limit how far
/// beyond it the sample is (NaN otherwise).
type Problem = (ProblemKind, String, f64);

/// The problems of the sample at `t`; `real`: the mechanism's joint limits, `drives`: whether
/// its drives are limited (both `None`/false: the ideal machine's checks only).
fn problems_at(
    mech: &Mechanism,
    traj: &dyn Trajectory,
    t: f64,
    options: &AnalysisOptions,
    real: Option<&RealLimits>,
    drives: bool,
) -> Vec<Problem> {
    let nan = f64::NAN;
    let s = traj.sample(t);
    if !s.is_finite() {
        let q = s.pose.to_vector();
        let names = ["alpha", "beta", "z"];
        let bad: Vec<String> = (0..3)
            .filter(|&c| !(q[c].is_finite() && s.q_dot[c].is_finite() && s.q_ddot[c].is_finite()))
            .map(|c| {
                format!(
                    "{} = {}, d/dt = {}, d²/dt² = {}",
                    names[c],
                    Num(q[c]),
                    Num(s.q_dot[c]),
                    Num(s.q_ddot[c])
                )
            })
            .collect();
        return vec![(ProblemKind::NonFinite, bad.join("; "), nan)];
    }
    let kin = match Kinematics::at(mech, s.pose) {
        Ok(k) => k,
        Err(PoseError::Unreachable { legs }) => {
            return legs
                .iter()
                .enumerate()
                .filter_map(|(i, l)| {
                    l.map(|l| {
                        (
                            ProblemKind::Unreachable { leg: i + 1 },
                            format!("leg {} cannot reach: {l}", i + 1),
                            nan,
                        )
                    })
                })
                .collect();
        }
        Err(e @ PoseError::OutsideTiltDomain { .. }) => {
            return vec![(ProblemKind::OutsideTiltDomain, e.to_string(), nan)];
        }
        Err(e @ PoseError::NonFinite { .. }) => {
            return vec![(ProblemKind::NonFinite, e.to_string(), nan)];
        }
    };
    let mut out: Vec<Problem> = match JointMass::of(mech, &kin, options) {
        Err(e @ AnalysisError::SingularJacobian { .. }) => {
            return vec![(ProblemKind::SingularJacobian, e.to_string(), nan)];
        }
        Err(e) => return vec![(ProblemKind::NonFinite, e.to_string(), nan)],
        Ok(jm) => jm
            .coupling
            .warnings()
            .map(|w| {
                let kind = match w {
                    Warning::BeyondSingularity { .. } => ProblemKind::BeyondSingularity,
                    Warning::NearSingular { .. } => ProblemKind::NearSingular,
                    Warning::DominanceFails { leg, .. } => ProblemKind::DominanceFails { leg },
                };
                (kind, w.detail(), nan)
            })
            .collect(),
    };
    if real.is_some() || drives {
        out.extend(limit_problems(mech, real, &kin, &s));
    }
    out
}

/// The built machine's limits a sample breaks (`kin` its pose's, J regular): each joint beyond
/// its range, each pair of parts that meet (by how far closer than allowed, m), and each drive beyond its force (the inverse dynamics' τ along the motion), speed
/// (ḣ) or acceleration (ḧ), with how far beyond.
fn limit_problems(
    mech: &Mechanism,
    real: Option<&RealLimits>,
    kin: &Kinematics,
    s: &super::TrajectorySample,
) -> Vec<Problem> {
    let mut out = Vec::new();
    let joints = real.map_or_else(Vec::new, |r| r.at(mech, kin, None).violations);
    for v in joints {
        let kind = match v {
            Limit::Joint(JointViolation::Spherical { leg, .. }) => {
                ProblemKind::SphericalLimit { leg: leg + 1 }
            }
            Limit::Joint(JointViolation::Revolute { leg, .. }) => {
                ProblemKind::RevoluteLimit { leg: leg + 1 }
            }
            Limit::Interference { pair, .. } => ProblemKind::Interference { pair },
            Limit::Force { .. } => continue,
        };
        out.push((kind, v.to_string(), v.excess()));
    }
    let d = &mech.drives;
    if d.is_none() {
        return out;
    }
    let Ok(dynamics) = inverse_dynamics(mech, s.pose, &s.q_dot, &s.q_ddot, None) else {
        return out;
    };
    // Each drive limit: its value, the sliders' values, unit, verb, and the kind for a leg.
    type Rate = (
        Option<f64>,
        Vector3<f64>,
        &'static str,
        &'static str,
        fn(usize) -> ProblemKind,
    );
    let rates: [Rate; 3] = [
        (d.force_max_n, dynamics.forces_n, "N", "needs", |leg| {
            ProblemKind::DriveForce { leg }
        }),
        (
            d.speed_max_mps,
            dynamics.motion.slider_velocities_mps(),
            "m/s",
            "moves at",
            |leg| ProblemKind::DriveSpeed { leg },
        ),
        (
            d.acceleration_max_mps2,
            dynamics.motion.slider_accelerations_mps2(),
            "m/s²",
            "accelerates at",
            |leg| ProblemKind::DriveAcceleration { leg },
        ),
    ];
    for (limit, values, unit, verb, kind) in rates {
        let Some(limit) = limit else { continue };
        for leg in 0..3 {
            let v = values[leg].abs();
            if v > limit {
                out.push((
                    kind(leg + 1),
                    format!(
                        "leg {}'s drive {verb} {} {unit}, beyond its {} {unit}",
                        leg + 1,
                        Num(v),
                        Num(limit)
                    ),
                    v / limit,
                ));
            }
        }
    }
    out
}

/// Samples `traj` at `options.samples` times and reports every problem interval.
pub fn check(mech: &Mechanism, traj: &dyn Trajectory, options: &CheckOptions) -> CheckReport {
    let times = traj.sample_times(options.samples);
    // A built machine's limits, made once (none: nothing more is checked).
    let real = RealLimits::of(mech);
    let drives = !mech.drives.is_none();
    let per_sample: Vec<Vec<Problem>> = times
        .par_iter()
        // After a signal the rest is skipped (within a sample's time, ~10 µs) and the report
        // says it was interrupted.
        .map(|&t| {
            if crate::interrupt::requested() {
                Vec::new()
            } else {
                problems_at(mech, traj, t, &options.analysis, real.as_ref(), drives)
            }
        })
        .collect();
    let interrupted = crate::interrupt::requested();
    let mut open: std::collections::BTreeMap<ProblemKind, Interval> = Default::default();
    let mut intervals = Vec::new();
    for (&t, problems) in times.iter().zip(per_sample) {
        let kinds: Vec<ProblemKind> = problems.iter().map(|p| p.0).collect();
        // Close the runs that did not continue to this sample.
        let ended: Vec<ProblemKind> = open
            .keys()
            .filter(|kind| !kinds.contains(kind))
            .copied()
            .collect();
        for kind in ended {
            if let Some(iv) = open.remove(&kind) {
                intervals.push(iv);
            }
        }
        for (kind, message, excess) in problems {
            let iv = open.entry(kind).or_insert_with(|| Interval {
                kind,
                t_start_secs: t,
                t_end_secs: t,
                samples: 0,
                first: message.clone(),
                worst: None,
                worst_excess: f64::NAN,
            });
            iv.t_end_secs = t;
            iv.samples += 1;
            // The worst sample of a limit's run (a NaN excess: a kind without a limit).
            if excess.is_finite() && (iv.worst_excess.is_nan() || excess > iv.worst_excess) {
                iv.worst = Some((t, message));
                iv.worst_excess = excess;
            }
        }
    }
    intervals.extend(open.into_values());
    intervals.sort_by(|a, b| {
        a.kind
            .cmp(&b.kind)
            .then(a.t_start_secs.total_cmp(&b.t_start_secs))
    });
    CheckReport {
        trajectory: traj.name().to_owned(),
        samples: times.len(),
        duration_secs: traj.duration_secs(),
        intervals,
        interrupted,
    }
}

/// A trajectory that the mechanism cannot follow: its message lists every problem found (the
/// Python package raises it as a `PoseError`).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UnusableTrajectory(String);

/// Why [`validate`] refused a trajectory: it cannot be used, or a signal stopped the check.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Unusable(#[from] UnusableTrajectory),
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
}

/// Validates a trajectory for `mech` before use, densely (at least [`CheckOptions`]' default
/// samples, or every one that will be used): an error lists every bad interval; a usable
/// trajectory gives back its warnings (near-singular, M_i ≤ 0), each line naming the
/// trajectory, for the front end to show (the command line prints them, Python warns).
pub fn validate(
    mech: &Mechanism,
    traj: &dyn Trajectory,
    samples: usize,
) -> Result<Vec<String>, ValidateError> {
    let options = CheckOptions {
        samples: samples.max(CheckOptions::default().samples),
        ..CheckOptions::default()
    };
    let report = check(mech, traj, &options);
    if report.interrupted {
        return Err(crate::interrupt::Interrupted::new("while checking the trajectory").into());
    }
    if !report.is_usable() {
        let mut msg = format!(
            "trajectory `{}` cannot be used with mechanism `{}`; nothing was written",
            traj.name(),
            mech.name
        );
        for i in report.errors() {
            msg.push_str(&format!("\n  {i}"));
        }
        return Err(UnusableTrajectory(msg).into());
    }
    Ok(report
        .warnings()
        .map(|w| format!("trajectory `{}`: {w}", traj.name()))
        .collect())
}
