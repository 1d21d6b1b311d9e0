//! The per-pose view model: everything the window shows about the current pose, computed once
//! when the pose, the mechanism or the trajectory time changes. The readouts, the 3D view, its
//! overlay and the screenshot all read it; nothing else analyses the pose.

use nalgebra::Vector3;

use prsviz_core::model::{
    AnalysisError, AnalysisOptions, Kinematics, Mechanism, Pose, PoseError, PoseLimits, RealLimits,
    StaticAnalysis, inverse_dynamics,
};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

/// What is known about one pose.
pub struct PoseView {
    pub pose: Pose,
    /// The kinematics; an error where the pose cannot be reached.
    pub kinematics: Result<Kinematics, PoseError>,
    /// The static analysis; `None` where the pose is unreachable or J singular.
    pub analysis: Option<StaticAnalysis>,
    /// The forces along the trajectory at this time (its q̇0, q̈0), when one drives the pose.
    pub dynamic_forces_n: Option<Vector3<f64>>,
    /// Why the ICI is not meaningful here, and every limit of the built machine the pose
    /// breaks, phrased once for every reader.
    pub warnings: Vec<String>,
    /// The joints' angles and the limits broken, where the mechanism's file sets limits
    /// (docs/real-machine.md).
    pub limits: Option<PoseLimits>,
    /// The trajectory's time, when one drives the pose.
    pub time_secs: Option<f64>,
    /// Counts recomputations: a reader that caches (the 3D view) redraws when it changes.
    pub generation: u64,
}

impl PoseView {
    /// Analyses `pose`; with a trajectory and its time, also the dynamic forces there; with
    /// the mechanism's limits (`real`, made once per mechanism by the session), the joints.
    pub fn of(
        mech: &Mechanism,
        real: Option<&RealLimits>,
        pose: Pose,
        trajectory: Option<(&TrajectoryFile, f64)>,
        generation: u64,
    ) -> Self {
        let options = AnalysisOptions::default();
        let kinematics = Kinematics::at(mech, pose);
        let analysis = kinematics
            .as_ref()
            .ok()
            .and_then(|k| StaticAnalysis::from_kinematics(mech, *k, &options).ok());
        let mut warnings = match (&kinematics, &analysis) {
            (Err(e), _) => vec![format!("the pose is unreachable: {e}")],
            (Ok(_), None) => vec![
                AnalysisError::SingularJacobian {
                    det_j: kinematics.as_ref().map_or(0.0, |k| k.det_j()),
                }
                .to_string(),
            ],
            (Ok(_), Some(a)) => a.coupling.warnings().map(|w| w.to_string()).collect(),
        };
        let limits = real.and_then(|real| {
            let k = kinematics.as_ref().ok()?;
            Some(real.at(mech, k, analysis.as_ref().map(|a| &a.joint_gravity)))
        });
        if let Some(l) = &limits {
            warnings.extend(l.violations.iter().map(|v| v.to_string()));
        }
        // Only at the trajectory's own pose: a pose typed while it is loaded is not on it, and
        // its forces would be another pose's.
        let dynamic_forces_n = trajectory.and_then(|(t, time)| {
            let s = t.sample(time);
            (s.pose == pose).then_some(())?;
            inverse_dynamics(mech, s.pose, &s.q_dot, &s.q_ddot, None)
                .ok()
                .map(|d| d.forces_n)
        });
        Self {
            pose,
            kinematics,
            analysis,
            dynamic_forces_n,
            warnings,
            limits,
            time_secs: trajectory.map(|(_, t)| t),
            generation,
        }
    }
}
