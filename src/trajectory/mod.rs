//! Motions q0(t) with their exact first and second time derivatives.

use nalgebra::Vector3;

use crate::model::Pose;

/// One sample of a trajectory: q0, q̇0 and q̈0 at time t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrajectorySample {
    pub t_secs: f64,
    pub pose: Pose,
    pub q_dot: Vector3<f64>,
    pub q_ddot: Vector3<f64>,
}

/// A motion of the platform over [0, duration].
pub trait Trajectory: Send + Sync {
    fn name(&self) -> &str;
    fn description(&self) -> &str;
    fn duration_secs(&self) -> f64;
    /// q0, q̇0 and q̈0 at `t_secs`, exactly (no finite differences).
    fn sample(&self, t_secs: f64) -> TrajectorySample;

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

/// A coordinate as a function of t returning (value, first, second derivative).
type Coordinate = fn(f64) -> (f64, f64, f64);

/// A trajectory written in Rust, one closed form per coordinate.
pub struct Builtin {
    pub name: &'static str,
    pub description: &'static str,
    pub duration_secs: f64,
    alpha: Coordinate,
    beta: Coordinate,
    z: Coordinate,
}

impl Trajectory for Builtin {
    fn name(&self) -> &str {
        self.name
    }
    fn description(&self) -> &str {
        self.description
    }
    fn duration_secs(&self) -> f64 {
        self.duration_secs
    }
    fn sample(&self, t: f64) -> TrajectorySample {
        let (a, ad, add) = (self.alpha)(t);
        let (b, bd, bdd) = (self.beta)(t);
        let (z, zd, zdd) = (self.z)(t);
        TrajectorySample {
            t_secs: t,
            pose: Pose::new(a, b, z),
            q_dot: Vector3::new(ad, bd, zd),
            q_ddot: Vector3::new(add, bdd, zdd),
        }
    }
}

/// The paper's heave law z = 0.084846 + 0.005 t³ (eqs. 23 and 29).
fn paper_heave(t: f64) -> (f64, f64, f64) {
    (0.084846 + 0.005 * t.powi(3), 0.015 * t * t, 0.03 * t)
}

fn zero(_: f64) -> (f64, f64, f64) {
    (0.0, 0.0, 0.0)
}

/// The built-in trajectories.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "paper-eq23",
        description: "The paper's eq. 23: α = πt/90, β = 0, z = 0.084846 + 0.005t³, t ∈ [0, 3] s",
        duration_secs: 3.0,
        alpha: |t| {
            let k = std::f64::consts::PI / 90.0;
            (k * t, k, 0.0)
        },
        beta: zero,
        z: paper_heave,
    },
    Builtin {
        name: "paper-eq29",
        description: "The paper's eq. 29: α = β = 0, z = 0.084846 + 0.005t³, t ∈ [0, 3] s",
        duration_secs: 3.0,
        alpha: zero,
        beta: zero,
        z: paper_heave,
    },
];

/// Names of the built-in trajectories, comma-separated.
pub fn builtin_names() -> String {
    BUILTINS
        .iter()
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a trajectory could not be found.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    #[error("unknown trajectory `{name}`; built-in trajectories: {known}")]
    Unknown { name: String, known: String },
}

/// A built-in trajectory by name.
pub fn builtin(name: &str) -> Result<&'static Builtin, TrajectoryError> {
    BUILTINS
        .iter()
        .find(|b| b.name == name)
        .ok_or_else(|| TrajectoryError::Unknown {
            name: name.to_owned(),
            known: builtin_names(),
        })
}
