//! Motions q0(t) with their exact first and second time derivatives: trajectory files
//! (expressions in t or keyframes), the built-in set embedded from `assets/trajectories/`, and
//! the validation that samples a trajectory densely before it is used.

pub mod check;
pub mod expr;
pub mod file;
pub mod keyframes;

use std::path::Path;
use std::sync::OnceLock;

use nalgebra::Vector3;

pub use file::{TrajectoryFile, TrajectoryFileError};

use crate::model::Pose;

/// One sample of a trajectory: q0, q̇0 and q̈0 at time t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    pub t_secs: f64,
    pub pose: Pose,
    pub q_dot: Vector3<f64>,
    pub q_ddot: Vector3<f64>,
}

impl TrajectorySample {
    /// Whether every coordinate and derivative is finite.
    pub fn is_finite(&self) -> bool {
        self.pose.to_vector().iter().all(|x| x.is_finite())
            && self.q_dot.iter().all(|x| x.is_finite())
            && self.q_ddot.iter().all(|x| x.is_finite())
    }
}

/// How many samples a trajectory's export, plot or window rows take when neither the command
/// nor the file says: 301, a sample every 1/300 of the run, so that a 10 s trajectory at the
/// paper's speeds draws smooth curves (every built-in trajectory gives its own `samples`).
pub const DEFAULT_SAMPLES: u64 = 301;

/// A motion of the platform over [0, duration].
pub trait Trajectory: Send + Sync {
    fn name(&self) -> &str;
    fn description(&self) -> &str;
    fn duration_secs(&self) -> f64;
    /// q0, q̇0 and q̈0 at `t_secs`, exactly (no finite differences).
    fn sample(&self, t_secs: f64) -> TrajectorySample;
    /// A suggested number of samples for export, if the trajectory has one.
    fn samples_hint(&self) -> Option<u64> {
        None
    }

    /// The file's `samples`, else [`DEFAULT_SAMPLES`].
    fn samples_or_default(&self) -> u64 {
        self.samples_hint().unwrap_or(DEFAULT_SAMPLES)
    }

    /// `count` sample times over [0, duration], both ends included.
    fn sample_times(&self, count: usize) -> Vec<f64> {
        let d = self.duration_secs();
        match count {
            0 => Vec::new(),
            1 => vec![0.0],
            n => (0..n).map(|k| d * k as f64 / (n - 1) as f64).collect(),
        }
    }
}

/// The built-in trajectory files, `(name, TOML)`, embedded so the binary works from any folder.
pub const BUILTIN_FILES: &[(&str, &str)] = &[
    (
        "paper-eq23",
        include_str!("../../../../assets/trajectories/paper-eq23.toml"),
    ),
    (
        "paper-eq29",
        include_str!("../../../../assets/trajectories/paper-eq29.toml"),
    ),
    (
        "tilt-circle",
        include_str!("../../../../assets/trajectories/tilt-circle.toml"),
    ),
    (
        "heave-and-tilt",
        include_str!("../../../../assets/trajectories/heave-and-tilt.toml"),
    ),
    (
        "edge-sweep",
        include_str!("../../../../assets/trajectories/edge-sweep.toml"),
    ),
    (
        "figure-eight",
        include_str!("../../../../assets/trajectories/figure-eight.toml"),
    ),
];

/// Whether `name` is a built-in trajectory's name (which [`resolve`] takes before any file).
pub fn is_builtin(name: &str) -> bool {
    BUILTIN_FILES.iter().any(|(n, _)| *n == name)
}

/// The built-in trajectories, parsed once. One that does not parse (a defect of the build,
/// which the tests catch) is an error that names it and says why, never silently left out.
pub fn builtins() -> Result<&'static [TrajectoryFile], TrajectoryError> {
    static PARSED: OnceLock<Result<Vec<TrajectoryFile>, String>> = OnceLock::new();
    PARSED
        .get_or_init(|| {
            BUILTIN_FILES
                .iter()
                .map(|(name, text)| {
                    TrajectoryFile::from_toml_str(text, &format!("built-in `{name}`"))
                        .map_err(|e| e.to_string())
                })
                .collect()
        })
        .as_deref()
        .map_err(|message| TrajectoryError::BrokenBuiltin(message.clone()))
}

/// Names of the built-in trajectories, comma-separated.
pub fn builtin_names() -> String {
    BUILTIN_FILES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a trajectory could not be found or loaded.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    #[error("unknown trajectory `{name}`; built-in trajectories: {known} (or give a .toml file)")]
    Unknown { name: String, known: String },
    #[error(transparent)]
    File(#[from] TrajectoryFileError),
    /// A built-in trajectory that does not parse: the build is broken.
    #[error("a built-in trajectory is broken (a defect of this build): {0}")]
    BrokenBuiltin(String),
}

/// A built-in trajectory by name.
pub fn builtin(name: &str) -> Result<&'static TrajectoryFile, TrajectoryError> {
    builtins()?
        .iter()
        .find(|b| b.name == name)
        .ok_or_else(|| TrajectoryError::Unknown {
            name: name.to_owned(),
            known: builtin_names(),
        })
}

/// A trajectory by built-in name or file path: a name that is a built-in wins; anything that
/// looks like a path (has a `/` or ends in `.toml`) or exists as a file is loaded.
pub fn resolve(name_or_path: &str) -> Result<TrajectoryFile, TrajectoryError> {
    match builtin(name_or_path) {
        Ok(b) => return Ok(b.clone()),
        Err(e @ TrajectoryError::BrokenBuiltin(_)) => return Err(e),
        Err(_) => {}
    }
    let path = Path::new(name_or_path);
    if name_or_path.contains('/') || name_or_path.ends_with(".toml") || path.is_file() {
        return Ok(TrajectoryFile::from_file(path)?);
    }
    Err(TrajectoryError::Unknown {
        name: name_or_path.to_owned(),
        known: builtin_names(),
    })
}
