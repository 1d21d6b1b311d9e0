//! The live model every panel works on: the mechanism, the pose, the trajectory and its playback,
//! with the remembered [`State`] and the per-pose [`PoseView`]. Every change goes through a
//! method here, which keeps the view model in step with the pose.

use crate::export::ExportRecord;
use crate::model::{Kinematics, Mechanism, Pose};
use crate::trajectory::{self, Trajectory, TrajectoryFile};

use super::state::State;
use super::view_model::PoseView;

/// A trajectory in the window, with its rows for the live plots.
pub struct LoadedTrajectory {
    pub file: TrajectoryFile,
    /// Samples over [0, duration] for the plots (the file's `samples`, within 2 to 4001).
    pub rows: Vec<ExportRecord>,
}

/// The window's live model.
pub struct Session {
    pub state: State,
    mech: Mechanism,
    /// Counts mechanism changes.
    mech_version: u64,
    pose: Pose,
    /// Why the last move stopped where it did.
    limit: Option<String>,
    traj: Option<LoadedTrajectory>,
    t_secs: f64,
    playing: bool,
    /// The last message for the status line.
    pub status: String,
    view: PoseView,
}

impl Session {
    pub fn new(mech: Mechanism, state: State) -> Self {
        let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        let pose = state
            .pose
            .filter(|p| Kinematics::at(&mech, *p).is_ok())
            .unwrap_or(home);
        let view = PoseView::of(&mech, pose, None, 0);
        Self {
            state,
            mech,
            mech_version: 0,
            pose,
            limit: None,
            traj: None,
            t_secs: 0.0,
            playing: false,
            status: String::new(),
            view,
        }
    }

    pub fn mechanism(&self) -> &Mechanism {
        &self.mech
    }

    /// Changes with every mechanism change (for caches such as the workspace map).
    pub fn mechanism_version(&self) -> u64 {
        self.mech_version
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    pub fn view(&self) -> &PoseView {
        &self.view
    }

    pub fn limit(&self) -> Option<&str> {
        self.limit.as_deref()
    }

    pub fn trajectory(&self) -> Option<&LoadedTrajectory> {
        self.traj.as_ref()
    }

    pub fn time_secs(&self) -> f64 {
        self.t_secs
    }

    /// Whether a trajectory is playing (the pose controls are locked then).
    pub fn is_playing(&self) -> bool {
        self.playing && self.traj.is_some()
    }

    fn refresh_view(&mut self) {
        let generation = self.view.generation + 1;
        let traj = self.traj.as_ref().map(|t| (&t.file, self.t_secs));
        self.view = PoseView::of(&self.mech, self.pose, traj, generation);
        if self.traj.is_none() {
            self.state.pose = Some(self.pose);
        }
    }

    /// Takes a new mechanism at its home pose; the trajectory, if any, is checked again.
    pub fn set_mechanism(&mut self, mech: Mechanism) {
        self.pose = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        self.mech = mech;
        self.mech_version += 1;
        self.limit = None;
        if let Some(t) = self.traj.take() {
            self.set_trajectory(t.file, self.state.trajectory.clone());
        }
        self.refresh_view();
    }

    /// Loads a built-in trajectory or a file; an error goes to the status line.
    pub fn load_trajectory(&mut self, name_or_path: &str) {
        match trajectory::resolve(name_or_path) {
            Ok(t) => self.set_trajectory(t, Some(name_or_path.to_owned())),
            Err(e) => self.status = format!("{e}"),
        }
    }

    /// Takes a trajectory after validating it against the mechanism; `source` is what loads it
    /// again (its name or path), remembered between runs.
    pub fn set_trajectory(&mut self, traj: TrajectoryFile, source: Option<String>) {
        let report = trajectory::check::check(&self.mech, &traj, &Default::default());
        if !report.is_usable() {
            self.status = report.first_error().map_or_else(
                || "trajectory not usable".into(),
                |i| format!("`{}`: {i}", traj.name()),
            );
            return;
        }
        let samples = traj.samples_hint().unwrap_or(301).clamp(2, 4001) as usize;
        let rows = traj
            .sample_times(samples)
            .iter()
            .filter_map(|&t| ExportRecord::at(&self.mech, &traj, t).ok())
            .collect();
        self.status = format!("trajectory `{}`: {}", traj.name(), traj.description());
        self.state.trajectory = source;
        self.t_secs = 0.0;
        self.traj = Some(LoadedTrajectory { file: traj, rows });
        self.apply_time();
    }

    /// Drops the trajectory; the pose stays where it was.
    pub fn clear_trajectory(&mut self) {
        self.traj = None;
        self.playing = false;
        self.state.trajectory = None;
        self.refresh_view();
    }

    fn apply_time(&mut self) {
        if let Some(t) = &self.traj {
            self.pose = t.file.sample(self.t_secs).pose;
            self.limit = None;
        }
        self.refresh_view();
    }

    /// Jumps to time t (clamped to the trajectory) and pauses.
    pub fn seek(&mut self, t_secs: f64) {
        if let Some(t) = &self.traj {
            self.t_secs = t_secs.clamp(0.0, t.file.duration_secs());
            self.playing = false;
            self.apply_time();
        }
    }

    /// One hundredth of the trajectory forwards (`+1`) or backwards (`-1`), paused.
    pub fn step(&mut self, direction: f64) {
        if let Some(t) = &self.traj {
            let d = t.file.duration_secs();
            self.seek(self.t_secs + direction * d / 100.0);
        }
    }

    pub fn set_playing(&mut self, playing: bool) {
        self.playing = playing && self.traj.is_some();
    }

    /// Advances playback by `dt_secs` of wall time; whether it moved.
    pub fn advance(&mut self, dt_secs: f64) -> bool {
        if !self.is_playing() {
            return false;
        }
        let Some(t) = &self.traj else { return false };
        let d = t.file.duration_secs();
        self.t_secs += dt_secs * self.state.speed;
        if self.t_secs > d {
            if self.state.looping {
                self.t_secs %= d;
            } else {
                self.t_secs = d;
                self.playing = false;
            }
        }
        self.apply_time();
        true
    }

    /// Moves to `target`; where it is unreachable, stops at the edge (bisection between the
    /// last good pose and the asked one) and says which leg limits it.
    pub fn move_to(&mut self, target: Pose) {
        match Kinematics::at(&self.mech, target) {
            Ok(_) => {
                self.pose = target;
                self.limit = None;
            }
            Err(e) => {
                let (mut good, mut bad) = (self.pose.to_vector(), target.to_vector());
                for _ in 0..40 {
                    let mid = (good + bad) * 0.5;
                    if Kinematics::at(&self.mech, Pose::from_vector(&mid)).is_ok() {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                self.pose = Pose::from_vector(&good);
                self.limit = Some(match e.first_leg() {
                    Some((leg, why)) => format!("stopped at the edge: leg {leg} limits it ({why})"),
                    None => format!("stopped at the edge: {e}"),
                });
            }
        }
        self.refresh_view();
    }

    /// The mechanism's home pose.
    pub fn home(&self) -> Pose {
        Pose::new(0.0, 0.0, self.mech.geometry.home_z_m)
    }
}
