//! The live model every panel works on: the mechanism and its source, the pose, the trajectory
//! and its playback, design A, the log, and the per-pose [`PoseView`]. Every change goes through
//! a method here, which keeps the view model in step with the pose; each fact is held here
//! once (what of it the next run remembers is [`Memory`]).

use prsviz_core::export::ExportRecord;
use prsviz_core::model::coupling::is_beyond_singularity;
use prsviz_core::model::{
    AnalysisOptions, Kinematics, Mechanism, Pose, PoseClass, RailEnds, RealLimits,
};
use prsviz_core::trajectory::{self, Trajectory, TrajectoryFile};

use super::view_model::PoseView;

/// A trajectory in the window, with its rows for the live plots.
pub struct LoadedTrajectory {
    pub file: TrajectoryFile,
    /// Samples over [0, duration] for the plots (the file's `samples`, within 2 to 4001).
    pub rows: Vec<ExportRecord>,
    /// The runs of samples where the ICI is not meaningful (M_i ≤ 0, J near-singular or beyond
    /// its singularity), as [t_start, t_end] in seconds.
    pub invalid_intervals: Vec<(f64, f64)>,
    /// A measured run's own values, when the trajectory is one's motion: then `rows` are at
    /// the run's (thinned) sample times, one per sample of `measured`, and their τ is the
    /// drives' (friction overcome, as `replay`'s τ_model).
    pub measured: Option<std::sync::Arc<crate::ui::measured::MeasuredSeries>>,
}

/// The runs of `rows` where the ICI is not meaningful.
fn invalid_intervals(mech: &Mechanism, rows: &[ExportRecord]) -> Vec<(f64, f64)> {
    let options = AnalysisOptions::default();
    // Every row is of a pose the legs reach (the rows of a checked trajectory).
    let invalid = |r: &ExportRecord| {
        !PoseClass::of(
            mech,
            &options,
            true,
            RailEnds::Ignored,
            r.det_j,
            [r.m1, r.m2, r.m3],
        )
        .is_usable()
    };
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<f64> = None;
    let mut last_t = 0.0;
    for r in rows {
        match (invalid(r), open) {
            (true, None) => open = Some(r.t),
            (false, Some(start)) => {
                runs.push((start, last_t));
                open = None;
            }
            _ => {}
        }
        last_t = r.t;
    }
    if let Some(start) = open {
        runs.push((start, last_t));
    }
    runs
}

/// Where a mechanism comes from, so that it loads again by the same route.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum MechanismSource {
    Preset(String),
    File(String),
    /// A design edited in the window: its mechanism file's text, and what it was edited from
    /// (a preset or a file, what "reset" goes back to).
    Design {
        base: Box<MechanismSource>,
        toml: String,
    },
}

impl MechanismSource {
    /// Loads it; the error says why, in one line.
    pub fn load(&self) -> Result<Mechanism, String> {
        match self {
            MechanismSource::Preset(name) => Mechanism::preset(name),
            MechanismSource::File(path) => Mechanism::from_file(std::path::Path::new(path)),
            MechanismSource::Design { toml, .. } => Mechanism::from_toml_str(toml, "the design"),
        }
        .map_err(|e| e.to_string())
    }

    /// How the selector names it.
    pub fn label(&self) -> String {
        match self {
            MechanismSource::Preset(name) => name.clone(),
            MechanismSource::File(path) => crate::ui::format::file_name(path),
            MechanismSource::Design { base, .. } => format!("design from {}", base.label()),
        }
    }

    /// The preset or file this one is (or was edited from).
    pub fn base(&self) -> &MechanismSource {
        match self {
            MechanismSource::Design { base, .. } => base.base(),
            other => other,
        }
    }
}

/// What the session remembers between runs (a part of [`super::state::State`]): read once
/// when the window opens, made from the live session when it saves. Each fact is the session's
/// own field while the window runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Memory {
    /// The pose the user asked for last; `None` is the mechanism's home pose.
    pub pose: Option<Pose>,
    /// Playback speed, a multiple of real time (0.1 to 4).
    pub speed: f64,
    /// Whether playback starts again at the end.
    pub looping: bool,
    /// The trajectory shown: a built-in name or a file's path.
    pub trajectory: Option<String>,
    /// The mechanism shown; `None` is the default preset.
    pub mechanism: Option<MechanismSource>,
    /// Mechanism files loaded before: they stay in the selector.
    pub mechanism_files: Vec<String>,
    /// Trajectory files (and measured runs) loaded before: they stay in the selector.
    pub trajectory_files: Vec<String>,
    /// The design pinned as A (its mechanism file's text).
    pub design_a: Option<String>,
}

impl Default for Memory {
    fn default() -> Self {
        Self {
            pose: None,
            speed: 1.0,
            looping: true,
            trajectory: None,
            mechanism: None,
            mechanism_files: Vec::new(),
            trajectory_files: Vec::new(),
            design_a: None,
        }
    }
}

/// The window's live model.
pub struct Session {
    mech: Mechanism,
    /// Where the mechanism came from (what loads it again); `None`: the default preset.
    mech_source: Option<MechanismSource>,
    /// Mechanism files loaded this run and before: they stay in the selector.
    mechanism_files: Vec<String>,
    /// Trajectory files and measured runs loaded this run and before (the selector's).
    trajectory_files: Vec<String>,
    /// Counts mechanism changes.
    mech_version: u64,
    /// The mechanism's limits (its joints' ranges, its drives' force), made once per
    /// mechanism; `None` where its file sets none.
    real: Option<RealLimits>,
    /// Counts changes of the model a refusal is about (the mechanism, the trajectory): a
    /// refusal's notification goes when it changes ([`crate::ui::log::Entry::about`]).
    changes: u64,
    pose: Pose,
    /// Why the last move stopped where it did.
    limit: Option<String>,
    traj: Option<LoadedTrajectory>,
    /// What loads the trajectory (or the one suspended) again: a built-in's name or a path.
    traj_source: Option<String>,
    /// Playback speed, a multiple of real time (0.1 to 4), and whether it starts again at the end.
    speed: f64,
    looping: bool,
    /// A trajectory a design edit made unusable: kept (not dropped) with its rows of the last
    /// design that fitted it (the plots show them, greyed) and the reason, and taken back as
    /// soon as a design allows it again. Its source stays `traj_source`.
    suspended: Option<(LoadedTrajectory, String)>,
    /// Whether the user moved the pose by hand while a trajectory is loaded (or suspended):
    /// then the pose is the user's, not the trajectory's, and a design edit keeps it; a seek,
    /// a step or playback makes it the trajectory's again.
    by_hand: bool,
    /// The pose the user asked for last, kept across design edits: shown whenever the design
    /// allows it (else the home pose is shown, and this stays). `None`: the home pose, whatever
    /// the design's home is.
    requested: Option<Pose>,
    t_secs: f64,
    playing: bool,
    /// Whether a simulation drives the pose (the simulate panel): the pose, playback and design
    /// controls are locked meanwhile.
    driven: bool,
    /// Whether the last simulated pose moved visibly (the view keeps its full resolution while
    /// a simulation rests).
    driven_moving: bool,
    /// The notifications of this run (shown over the view, kept in the Log pane).
    pub log: crate::ui::log::Log,
    view: PoseView,
    /// The pose when the view's generation last changed (what the 3D view last drew).
    drawn_pose: Pose,
    /// The design pinned as A, and a count of its changes (for caches: its map, its indices).
    /// Shared, so the 3D view hands it to each frame it composes without copying it.
    design_a: Option<std::sync::Arc<Mechanism>>,
    a_version: u64,
    /// The measured run whose motion the trajectory is, kept across design edits (its rows are
    /// computed again on each design).
    measured: Option<std::sync::Arc<crate::ui::measured::MeasuredSeries>>,
}

impl Session {
    /// The live model of `mech`, with what the last run remembered (`memory`): its pose where
    /// `mech` reaches it, its playback settings, its design A, its mechanism files. The
    /// remembered mechanism and trajectory are the app's to load (they may fail, and say so).
    pub fn new(mech: Mechanism, memory: Memory) -> Self {
        let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        let pose = memory
            .pose
            .filter(|p| Kinematics::at(&mech, *p).is_ok())
            .unwrap_or(home);
        let real = RealLimits::of(&mech);
        let view = PoseView::of(&mech, real.as_ref(), pose, None, 0);
        // A remembered A that no longer loads is forgotten, not an error.
        let design_a = memory
            .design_a
            .as_deref()
            .and_then(|t| Mechanism::from_toml_str(t, "the design pinned as A").ok())
            .map(std::sync::Arc::new);
        Self {
            mech,
            mech_source: None,
            mechanism_files: memory.mechanism_files,
            trajectory_files: memory.trajectory_files,
            mech_version: 0,
            real,
            changes: 0,
            pose,
            limit: None,
            traj: None,
            traj_source: None,
            // A remembered speed outside the slider's range (a damaged file) is brought into it.
            speed: if memory.speed.is_finite() {
                memory.speed.clamp(0.1, 4.0)
            } else {
                1.0
            },
            looping: memory.looping,
            suspended: None,
            by_hand: false,
            requested: (pose != home).then_some(pose),
            t_secs: 0.0,
            playing: false,
            driven: false,
            driven_moving: false,
            log: Default::default(),
            drawn_pose: view.pose,
            view,
            design_a,
            a_version: 0,
            measured: None,
        }
    }

    /// The design pinned as A, if any.
    pub fn design_a(&self) -> Option<&Mechanism> {
        self.design_a.as_deref()
    }

    /// The design pinned as A, shared (what the 3D view draws as its ghost).
    pub fn design_a_shared(&self) -> Option<std::sync::Arc<Mechanism>> {
        self.design_a.clone()
    }

    /// Changes whenever A is pinned or unpinned.
    pub fn design_a_version(&self) -> u64 {
        self.a_version
    }

    /// Pins `mech` as A (remembered between runs), or forgets A with `None`.
    pub fn set_design_a(&mut self, mech: Option<Mechanism>) {
        self.design_a = mech.map(std::sync::Arc::new);
        self.a_version += 1;
    }

    /// What the session remembers for the next run ([`Memory`]).
    pub fn memory(&self) -> Memory {
        Memory {
            pose: self.requested,
            speed: self.speed,
            looping: self.looping,
            trajectory: self.traj_source.clone(),
            mechanism: self.mech_source.clone(),
            mechanism_files: self.mechanism_files.clone(),
            trajectory_files: self.trajectory_files.clone(),
            design_a: self.design_a.as_deref().map(Mechanism::to_toml),
        }
    }

    /// Where the mechanism came from (what loads it again); `None`: the default preset.
    pub fn mechanism_source(&self) -> Option<&MechanismSource> {
        self.mech_source.as_ref()
    }

    /// The mechanism files loaded this run and before (the selector lists them).
    pub fn mechanism_files(&self) -> &[String] {
        &self.mechanism_files
    }

    /// The trajectory files and measured runs loaded this run and before (the selector lists
    /// them).
    pub fn trajectory_files(&self) -> &[String] {
        &self.trajectory_files
    }

    /// What loads the trajectory shown (or the one a design suspended) again: a built-in's
    /// name or a file's path.
    pub fn trajectory_source(&self) -> Option<&str> {
        self.traj_source.as_deref()
    }

    /// Playback speed, a multiple of real time.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Sets the playback speed, within 0.1 to 4 times real time.
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(0.1, 4.0);
        }
    }

    /// Whether playback starts again at the end.
    pub fn looping(&self) -> bool {
        self.looping
    }

    pub fn set_looping(&mut self, looping: bool) {
        self.looping = looping;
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

    /// Whether a simulation drives the pose.
    pub fn is_driven(&self) -> bool {
        self.driven
    }

    /// Whether the pose is animated (playback or a simulation): the view drops to its moving
    /// resolution.
    pub fn is_moving(&self) -> bool {
        self.is_playing() || (self.driven && self.driven_moving)
    }

    /// Whether the user may not move the pose or edit the design now.
    pub fn pose_locked(&self) -> bool {
        self.is_playing() || self.driven
    }

    /// A simulation starts (true) or stops (false) driving the pose.
    pub fn set_driven(&mut self, driven: bool) {
        self.driven = driven;
        self.driven_moving = false;
        if driven {
            self.playing = false;
        }
    }

    /// Shows a pose the simulation computed (always reachable: the simulation stops before a
    /// leg cannot reach or J is singular).
    pub fn show_driven(&mut self, pose: Pose) {
        let moved = (pose.to_vector() - self.pose.to_vector()).amax();
        // A micrometre (or microradian): what a pixel of the view can show.
        self.driven_moving = self.driven && moved > 1e-6;
        if self.driven && moved > 0.0 {
            self.pose = pose;
            self.limit = None;
            // The readouts follow every sample, but the 3D view redraws (on a new generation)
            // only once the pose is a micrometre from what it drew: at rest a simulation moves
            // by rounding at every sample, and a full-quality redraw on a software rasteriser
            // is the costliest frame there is (docs/visualiser.md, simulate mode).
            let visible = (pose.to_vector() - self.drawn_pose.to_vector()).amax() > 1e-6;
            self.refresh_view_as(visible);
        }
    }

    fn refresh_view(&mut self) {
        self.refresh_view_as(true);
    }

    /// Recomputes the view of the pose; `visible`: as a new generation (readers that cache
    /// redraw), else under the same one.
    fn refresh_view_as(&mut self, visible: bool) {
        let generation = self.view.generation + u64::from(visible);
        if visible {
            self.drawn_pose = self.pose;
        }
        let traj = self.traj.as_ref().map(|t| (&t.file, self.t_secs));
        self.view = PoseView::of(&self.mech, self.real.as_ref(), self.pose, traj, generation);
    }

    /// Takes a new mechanism (a preset or a file) at its home pose; the trajectory, if any, is
    /// checked again: if it no longer fits it is kept, marked unusable with the reason
    /// ([`Session::suspended_trajectory`]), and taken back when a design allows it.
    pub fn set_mechanism(&mut self, mech: Mechanism, source: Option<MechanismSource>) {
        self.requested = None;
        self.take_mechanism(mech, source);
    }

    fn take_mechanism(&mut self, mech: Mechanism, source: Option<MechanismSource>) {
        // The pose the user set by hand stays the user's across the change (where the new
        // design reaches it), whether or not a trajectory is loaded.
        let by_hand = self.by_hand || (self.traj.is_none() && self.suspended.is_none());
        self.pose = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        self.real = RealLimits::of(&mech);
        self.mech = mech;
        self.mech_version += 1;
        self.changes += 1;
        self.limit = None;
        if let Some(MechanismSource::File(path)) = &source
            && !self.mechanism_files.contains(path)
        {
            self.mechanism_files.push(path.clone());
        }
        self.mech_source = source;
        let pending = match (self.traj.take(), self.suspended.take()) {
            (Some(t), _) => Some((t, true)),
            (None, Some((t, _))) => Some((t, false)),
            (None, None) => None,
        };
        if let Some((loaded, was_usable)) = pending {
            let name = loaded.file.name().to_owned();
            let t = self.t_secs;
            let source = self.traj_source.clone();
            match self.check_trajectory(&loaded.file, self.measured.as_deref()) {
                Ok((_, rows)) => {
                    self.install_trajectory(loaded.file, rows, source);
                    // Back where it was in time, paused.
                    self.t_secs = t.min(self.traj.as_ref().map_or(0.0, |t| t.file.duration_secs()));
                    self.apply_time();
                    if !was_usable {
                        self.notify(format!("trajectory `{name}` fits this design again"));
                    }
                }
                Err(e) => {
                    if was_usable {
                        self.warn(format!(
                            "trajectory `{name}` does not fit this design and is paused, kept \
                             until a design fits it: {e}"
                        ));
                    }
                    self.suspended = Some((loaded, e));
                    self.t_secs = t;
                    self.playing = false;
                }
            }
        }
        if by_hand {
            let home = self.home();
            self.pose = self
                .requested
                .filter(|asked| self.obstacle(*asked).is_none())
                .unwrap_or(home);
            self.by_hand = self.traj.is_some() || self.suspended.is_some();
        }
        self.refresh_view();
    }

    /// The trajectory kept while the design does not fit it, and why.
    pub fn suspended_trajectory(&self) -> Option<(&TrajectoryFile, &str)> {
        self.suspended
            .as_ref()
            .map(|(t, why)| (&t.file, why.as_str()))
    }

    /// The trajectory the timeline and the plots show: the one loaded, or the one a design
    /// suspended with its rows of the last design that fitted it and why it is paused.
    pub fn shown_trajectory(&self) -> Option<(&LoadedTrajectory, Option<&str>)> {
        match (&self.traj, &self.suspended) {
            (Some(t), _) => Some((t, None)),
            (None, Some((t, why))) => Some((t, Some(why.as_str()))),
            (None, None) => None,
        }
    }

    /// Whether the pose was set by hand while a trajectory is loaded (it is not the
    /// trajectory's at its time, and a design edit keeps it).
    pub fn pose_by_hand(&self) -> bool {
        self.by_hand
    }

    /// Takes an edited design (already validated). The pose the user asked for is shown where
    /// the new design can hold it, else the design's home pose (and the asked pose comes back
    /// when a later design holds it again); a pose at home stays at home as the home height
    /// follows the design. The trajectory stays where it fits, else is kept paused and marked
    /// (see [`Session::set_mechanism`]). A design equal to the preset or file it was edited
    /// from is that preset or file again, not an edit.
    pub fn set_design(&mut self, mech: Mechanism) {
        let base = self
            .mech_source
            .as_ref()
            .map(|s| s.base().clone())
            .unwrap_or_else(|| {
                MechanismSource::Preset(prsviz_core::model::mechanism::DEFAULT_PRESET.into())
            });
        // The base's numbers again (its name aside, and to the rounding of a home height
        // recomputed along the way): the base itself, exactly.
        let (mech, source) = match base.load() {
            Ok(b) if mech.same_design(&b, 1e-12) => (b, base),
            _ => {
                let toml = mech.to_toml();
                (
                    mech,
                    MechanismSource::Design {
                        base: Box::new(base),
                        toml,
                    },
                )
            }
        };
        self.take_mechanism(mech, Some(source));
    }

    /// Loads a mechanism by its source; on an error nothing changes.
    pub fn load_mechanism(&mut self, source: MechanismSource) -> Result<(), String> {
        let mech = source.load()?;
        let told = match &source {
            MechanismSource::File(path) => format!("mechanism `{}` from {path}", mech.name),
            other => format!("mechanism `{}` ({})", mech.name, other.label()),
        };
        self.set_mechanism(mech, Some(source));
        self.notify(told);
        Ok(())
    }

    /// Loads a built-in trajectory or a file. On an error nothing changes, and the error says
    /// why; on success, the warnings of its check (M_i ≤ 0, near-singular intervals).
    pub fn load_trajectory(&mut self, name_or_path: &str) -> Result<Vec<String>, String> {
        let t = trajectory::resolve(name_or_path.trim()).map_err(|e| e.to_string())?;
        self.set_trajectory(t, Some(name_or_path.trim().to_owned()))
    }

    /// Takes a trajectory after validating it against the mechanism; `source` is what loads it
    /// again (its name or path), remembered between runs. Returns the check's warnings, or the
    /// error that kept it out.
    pub fn set_trajectory(
        &mut self,
        traj: TrajectoryFile,
        source: Option<String>,
    ) -> Result<Vec<String>, String> {
        let (warnings, rows) = self.check_trajectory(&traj, None)?;
        self.suspended = None;
        self.measured = None;
        self.notify(format!(
            "trajectory `{}`: {}",
            traj.name(),
            traj.description()
        ));
        self.install_trajectory(traj, rows, source);
        Ok(warnings)
    }

    /// Takes a measured run (its motion checked as a trajectory is); `source` is its file,
    /// remembered between runs. Returns the check's warnings, or the error that kept it out.
    pub fn set_run(
        &mut self,
        run: crate::ui::measured::LoadedRun,
        source: String,
    ) -> Result<Vec<String>, String> {
        let (warnings, rows) = self.check_trajectory(&run.trajectory, Some(&run.series))?;
        self.suspended = None;
        self.notify(format!(
            "measured run {}: {} samples over {:.3} s{}",
            run.series.origin,
            run.series.samples,
            run.trajectory.duration_secs(),
            run.column_map
                .as_deref()
                .map(|m| format!(", columns from {m}"))
                .unwrap_or_default()
        ));
        self.measured = Some(run.series);
        self.install_trajectory(run.trajectory, rows, Some(source));
        Ok(warnings)
    }

    /// The check of `traj` against the mechanism, and its rows for the plots: its warnings and
    /// rows, or why it cannot be used. The rows of a measured run's motion (`series`) are at the
    /// run's (thinned) samples, τ the drives' (friction overcome, as `replay`'s τ_model).
    fn check_trajectory(
        &self,
        traj: &TrajectoryFile,
        series: Option<&crate::ui::measured::MeasuredSeries>,
    ) -> Result<(Vec<String>, Vec<ExportRecord>), String> {
        let warnings = self.check_usable(traj)?;
        let rows = match series {
            Some(series) => self.rows_at(traj, &series.times_s, true)?,
            None => {
                let samples = traj.samples_or_default().clamp(2, 4001) as usize;
                self.rows_at(traj, &traj.sample_times(samples), false)?
            }
        };
        Ok((warnings, rows))
    }

    /// The check's warnings, or why `traj` cannot be used.
    fn check_usable(&self, traj: &TrajectoryFile) -> Result<Vec<String>, String> {
        let report = trajectory::check::check(&self.mech, traj, &Default::default());
        if !report.is_usable() {
            return Err(report.first_error().map_or_else(
                || "trajectory not usable".into(),
                |i| format!("`{}`: {i}", traj.name()),
            ));
        }
        Ok(report.warnings().map(|w| w.to_string()).collect())
    }

    /// The rows of `traj` at `times_s`, each pose analysed; with `drives`, τ is the drives'.
    /// A sample the model cannot take (one the check let through) refuses the whole load with
    /// its time and reason: a plot with silent gaps would misstate the motion.
    fn rows_at(
        &self,
        traj: &TrajectoryFile,
        times_s: &[f64],
        drives: bool,
    ) -> Result<Vec<ExportRecord>, String> {
        times_s
            .iter()
            .map(|&t| {
                let mut r = ExportRecord::at(&self.mech, traj, t)
                    .map_err(|e| format!("`{}` at t = {t} s: {e}", traj.name()))?;
                if drives {
                    [r.tau1, r.tau2, r.tau3] =
                        prsviz_core::measured::replay::model_forces_n(&self.mech, &r).into();
                }
                Ok(r)
            })
            .collect()
    }

    /// Takes a checked trajectory and its rows, at its start, paused.
    fn install_trajectory(
        &mut self,
        traj: TrajectoryFile,
        rows: Vec<ExportRecord>,
        source: Option<String>,
    ) {
        let invalid_intervals = invalid_intervals(&self.mech, &rows);
        if let Some(path) = &source
            && !trajectory::is_builtin(path)
            && !self.trajectory_files.contains(path)
        {
            self.trajectory_files.push(path.clone());
        }
        self.traj_source = source;
        self.by_hand = false;
        self.changes += 1;
        self.t_secs = 0.0;
        self.traj = Some(LoadedTrajectory {
            file: traj,
            rows,
            invalid_intervals,
            measured: self.measured.clone(),
        });
        self.playing = false;
        self.apply_time();
    }

    /// A result to tell the user (a notification over the view, kept in the log).
    pub fn notify(&mut self, text: impl Into<String>) {
        self.log.push(crate::ui::log::Level::Info, text);
    }

    /// A problem to tell the user, in the warning colour.
    pub fn warn(&mut self, text: impl Into<String>) {
        self.log.push(crate::ui::log::Level::Warning, text);
    }

    /// A refusal (an input that changed nothing), told the one way every refusal is: in the
    /// warning colour over the view and whole in the Log. `kind` names what was refused (a
    /// design field, the trajectory): refusals of one kind in a row (a drag beyond the range,
    /// at every frame) are one entry, counted; its notification goes once the model changes.
    pub fn refuse(&mut self, kind: &str, text: impl Into<String>) {
        self.log
            .push_about(crate::ui::log::Level::Warning, kind, self.changes, text);
    }

    /// Counts the changes of the model that make a refusal's notification stale.
    pub fn changes(&self) -> u64 {
        self.changes
    }

    /// Drops the trajectory; the pose stays where it was.
    pub fn clear_trajectory(&mut self) {
        self.traj = None;
        self.measured = None;
        self.suspended = None;
        self.playing = false;
        self.traj_source = None;
        self.by_hand = false;
        self.changes += 1;
        self.refresh_view();
    }

    fn apply_time(&mut self) {
        if let Some(t) = &self.traj {
            self.pose = t.file.sample(self.t_secs).pose;
            self.limit = None;
            self.by_hand = false;
        }
        self.refresh_view();
    }

    /// Jumps to time t (clamped to the trajectory) and pauses (not while a simulation drives
    /// the pose).
    pub fn seek(&mut self, t_secs: f64) {
        if self.driven {
            return;
        }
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

    /// Plays or pauses. Play at the end of a run that does not loop starts again from 0.
    pub fn set_playing(&mut self, playing: bool) {
        let Some(t) = self.traj.as_ref().filter(|_| !self.driven) else {
            self.playing = false;
            return;
        };
        if playing && !self.playing && self.t_secs >= t.file.duration_secs() {
            self.t_secs = 0.0;
            self.apply_time();
        }
        self.playing = playing;
    }

    /// Advances playback by `dt_secs` of wall time; whether it moved.
    pub fn advance(&mut self, dt_secs: f64) -> bool {
        if !self.is_playing() {
            return false;
        }
        let Some(t) = &self.traj else { return false };
        let d = t.file.duration_secs();
        self.t_secs += dt_secs * self.speed;
        if self.t_secs > d {
            if self.looping {
                self.t_secs %= d;
            } else {
                self.t_secs = d;
                self.playing = false;
            }
        }
        self.apply_time();
        true
    }

    /// Why the pose cannot be moved to: a leg cannot reach, or det J has changed sign from
    /// home (the pose lies beyond a singularity of J). `None` where it can.
    fn obstacle(&self, pose: Pose) -> Option<String> {
        match Kinematics::at(&self.mech, pose) {
            Err(e) => Some(match e.first_leg() {
                Some((leg, why)) => format!("stopped at the edge: leg {leg} limits it ({why})"),
                None => format!("stopped at the edge: {e}"),
            }),
            Ok(k) if is_beyond_singularity(k.det_j(), &self.mech) => Some(
                "stopped at a singularity of J: det J = 0 here and changes sign beyond, where \
                 the platform would move with the actuators locked"
                    .into(),
            ),
            // A built machine's limits (docs/real-machine.md): its joints' ranges and its
            // drives' force at rest; the one that binds names the stop.
            Ok(k) => {
                let real = self.real.as_ref()?;
                real.at_pose(&self.mech, &k)
                    .binding()
                    .map(|l| format!("stopped at a limit of the machine: {}", l.stop()))
            }
        }
    }

    /// Moves to `target`; where it is unreachable or beyond a singularity of J, stops at the
    /// edge (bisection between the current pose and the asked one) and says why. The message
    /// stays until the pose changes again, however it was set (slider, typed value, map).
    pub fn move_to(&mut self, target: Pose) {
        let unchanged = (target.to_vector() - self.pose.to_vector()).amax() < 1e-12;
        if unchanged {
            return;
        }
        match self.obstacle(target) {
            None => {
                self.pose = target;
                self.limit = None;
            }
            Some(why) => {
                let (mut good, mut bad) = (self.pose.to_vector(), target.to_vector());
                for _ in 0..48 {
                    let mid = (good + bad) * 0.5;
                    if self.obstacle(Pose::from_vector(&mid)).is_none() {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                let moved = (good - self.pose.to_vector()).amax() >= 1e-12;
                self.pose = Pose::from_vector(&good);
                // The reason is the edge's (what stops the pose just beyond where it stopped),
                // not the target's: dragged to −60° or typed −39°, α stops at the singularity
                // of J at −38.6° and says so either way.
                let why = self.obstacle(Pose::from_vector(&bad)).unwrap_or(why);
                // Pressing on at the edge keeps the message; moving to a new edge renews it.
                if moved || self.limit.is_none() {
                    self.limit = Some(why);
                }
            }
        }
        // What the user asked for, to keep across design edits (home: whatever home becomes).
        self.requested = (self.pose != self.home()).then_some(self.pose);
        self.by_hand = self.traj.is_some() || self.suspended.is_some();
        self.refresh_view();
    }

    /// The mechanism's home pose.
    pub fn home(&self) -> Pose {
        Pose::new(0.0, 0.0, self.mech.geometry.home_z_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A driven pose (simulate mode) updates the pose and readouts at every sample, but the view's
    /// generation, on which the 3D view redraws, only once the pose is a micrometre from what
    /// was drawn: drifts of rounding at rest do not redraw.
    #[test]
    fn a_driven_pose_redraws_only_when_it_moves_visibly() {
        let mut s = Session::new(Mechanism::paper(), Memory::default());
        s.set_driven(true);
        let home = s.pose();
        let g = s.view().generation;
        let nudged = |dz: f64| Pose::new(home.alpha_rad, home.beta_rad, home.z_m + dz);
        s.show_driven(nudged(4e-7));
        assert_eq!(s.pose(), nudged(4e-7), "the pose follows the sample");
        assert_eq!(s.view().pose, nudged(4e-7), "and so do the readouts");
        assert_eq!(s.view().generation, g, "no redraw for 0.4 µm");
        s.show_driven(nudged(8e-7));
        assert_eq!(s.view().generation, g, "0.8 µm from the drawn pose");
        // 1.2 µm from what was drawn (though 0.4 µm from the last sample): redrawn.
        s.show_driven(nudged(1.2e-6));
        assert_eq!(s.view().generation, g + 1);
        s.show_driven(nudged(1.6e-6));
        assert_eq!(s.view().generation, g + 1);
    }
}
