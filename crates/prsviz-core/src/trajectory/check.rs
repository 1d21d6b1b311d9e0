//! Validation of a trajectory before use: sample it densely and report every interval of t where
//! it is not finite, leaves the workspace, makes J singular or near-singular, crosses to the far
//! side of a singularity of J, or breaks diagonal dominance (M_i ≤ 0).

use std::fmt;

use rayon::prelude::*;

use super::Trajectory;
use crate::human::Num;
use crate::model::coupling::JointMass;
use crate::model::{AnalysisError, AnalysisOptions, Kinematics, Mechanism, PoseError, Warning};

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
        )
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
}

impl CheckReport {
    pub fn errors(&self) -> impl Iterator<Item = &Interval> {
        self.intervals.iter().filter(|i| i.kind.is_error())
    }

    pub fn warnings(&self) -> impl Iterator<Item = &Interval> {
        self.intervals.iter().filter(|i| !i.kind.is_error())
    }

    pub fn is_usable(&self) -> bool {
        self.errors().next().is_none()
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

fn problems_at(
    mech: &Mechanism,
    traj: &dyn Trajectory,
    t: f64,
    options: &AnalysisOptions,
) -> Vec<(ProblemKind, String)> {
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
        return vec![(ProblemKind::NonFinite, bad.join("; "))];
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
                        )
                    })
                })
                .collect();
        }
        Err(e @ PoseError::OutsideTiltDomain { .. }) => {
            return vec![(ProblemKind::OutsideTiltDomain, e.to_string())];
        }
        Err(e @ PoseError::NonFinite { .. }) => {
            return vec![(ProblemKind::NonFinite, e.to_string())];
        }
    };
    match JointMass::of(mech, &kin, options) {
        Err(e @ AnalysisError::SingularJacobian { .. }) => {
            vec![(ProblemKind::SingularJacobian, e.to_string())]
        }
        Err(e) => vec![(ProblemKind::NonFinite, e.to_string())],
        Ok(jm) => jm
            .coupling
            .warnings()
            .map(|w| {
                let kind = match w {
                    Warning::BeyondSingularity { .. } => ProblemKind::BeyondSingularity,
                    Warning::NearSingular { .. } => ProblemKind::NearSingular,
                    Warning::DominanceFails { leg, .. } => ProblemKind::DominanceFails { leg },
                };
                (kind, w.detail())
            })
            .collect(),
    }
}

/// Samples `traj` at `options.samples` times and reports every problem interval.
pub fn check(mech: &Mechanism, traj: &dyn Trajectory, options: &CheckOptions) -> CheckReport {
    let times = traj.sample_times(options.samples);
    let per_sample: Vec<Vec<(ProblemKind, String)>> = times
        .par_iter()
        .map(|&t| problems_at(mech, traj, t, &options.analysis))
        .collect();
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
        for (kind, message) in problems {
            let iv = open.entry(kind).or_insert_with(|| Interval {
                kind,
                t_start_secs: t,
                t_end_secs: t,
                samples: 0,
                first: message,
            });
            iv.t_end_secs = t;
            iv.samples += 1;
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
    }
}

/// A trajectory that the mechanism cannot follow: its message lists every problem found (the
/// Python package raises it as a `PoseError`).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UnusableTrajectory(String);

/// Validates a trajectory for `mech` before use, densely (at least [`CheckOptions`]' default
/// samples, or every one that will be used): an error lists every bad interval; a usable
/// trajectory gives back its warnings (near-singular, M_i ≤ 0), each line naming the
/// trajectory, for the front end to show (the command line prints them, Python warns).
pub fn validate(
    mech: &Mechanism,
    traj: &dyn Trajectory,
    samples: usize,
) -> Result<Vec<String>, UnusableTrajectory> {
    let options = CheckOptions {
        samples: samples.max(CheckOptions::default().samples),
        ..CheckOptions::default()
    };
    let report = check(mech, traj, &options);
    if !report.is_usable() {
        let mut msg = format!(
            "trajectory `{}` cannot be used with mechanism `{}`; nothing was written",
            traj.name(),
            mech.name
        );
        for i in report.errors() {
            msg.push_str(&format!("\n  {i}"));
        }
        return Err(UnusableTrajectory(msg));
    }
    Ok(report
        .warnings()
        .map(|w| format!("trajectory `{}`: {w}", traj.name()))
        .collect())
}
