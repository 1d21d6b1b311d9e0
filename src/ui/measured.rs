//! A measured run in the window: replayed on the model (`prsviz_core::measured::replay`, as
//! `prsviz replay` does), its motion loaded into the timeline like a trajectory, and what it
//! measured kept beside the model's values for the plots (docs/measured-data.md).
//!
//! The replay runs on a worker thread when the window loads a run, so a long run never holds a
//! frame; `view --replay` replays before the window opens, where an error is the command's.

use std::path::Path;
use std::sync::Arc;

use prsviz_core::measured::replay::{Motion, ReplayOptions, replay};
use prsviz_core::measured::{ColumnMap, MeasuredRun};
use prsviz_core::model::Mechanism;
use prsviz_core::trajectory::TrajectoryFile;

/// The most samples of a run the window keeps for its plots: the run is thinned to every k-th
/// sample beyond this (the plots draw at most a few hundred points a line; the hover readout
/// names the samples kept). The same bound as a trajectory's plotted samples.
pub const MAX_PLOTTED_SAMPLES: usize = 4001;

/// What a run measured, at its (thinned) samples, times from its first sample as in its
/// trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredSeries {
    /// The run's file, as given.
    pub origin: String,
    pub times_s: Vec<f64>,
    /// The travels as measured.
    pub heights_m: Vec<[f64; 3]>,
    /// τ_measured, where the run has forces.
    pub forces_n: Option<Vec<[f64; 3]>>,
    /// h_ref, where the run has commanded travels.
    pub commanded_m: Option<Vec<[f64; 3]>>,
    /// The samples of the whole run (before thinning).
    pub samples: usize,
}

/// A run ready for the session: its measured motion as a trajectory, and its series.
pub struct LoadedRun {
    pub trajectory: TrajectoryFile,
    pub series: Arc<MeasuredSeries>,
    /// Where its column map came from, if it has one (for the log).
    pub column_map: Option<String>,
}

/// Reads, replays and thins the run at `data` for `mech`, its columns by `columns` or else
/// the map beside it (`run.columns.toml`), else prsviz's own names. Every error names the file
/// and, where it has one, the line and column.
pub fn load(mech: &Mechanism, data: &Path, columns: Option<&Path>) -> Result<LoadedRun, String> {
    let (map, columns) = ColumnMap::for_run(Some(data), columns).map_err(|e| e.to_string())?;
    let origin = data.display().to_string();
    let run = MeasuredRun::read_file(data, &map, mech).map_err(|e| e.to_string())?;
    let replayed = replay(mech, &run, &ReplayOptions::default()).map_err(|e| e.to_string())?;
    let name = data.file_stem().map_or_else(
        || "measured".to_owned(),
        |f| f.to_string_lossy().into_owned(),
    );
    let trajectory = replayed
        .to_trajectory(mech, Motion::Measured, &name, &origin)
        .map_err(|e| e.to_string())?;
    let rows = &replayed.rows;
    let t0 = rows.first().map_or(0.0, |r| r.motion.t);
    let stride = rows.len().div_ceil(MAX_PLOTTED_SAMPLES).max(1);
    // Every stride-th sample, and the last.
    let kept: Vec<_> = rows
        .iter()
        .step_by(stride)
        .chain(
            (rows.len().saturating_sub(1) % stride != 0)
                .then(|| rows.last())
                .flatten(),
        )
        .collect();
    let leg = |v: nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let series = MeasuredSeries {
        origin,
        times_s: kept.iter().map(|r| r.motion.t - t0).collect(),
        heights_m: kept.iter().map(|r| leg(r.measured_heights_m)).collect(),
        forces_n: run.forces_n.as_ref().map(|_| {
            kept.iter()
                .filter_map(|r| r.measured_forces_n.map(leg))
                .collect()
        }),
        commanded_m: run
            .commanded_m
            .as_ref()
            .map(|_| kept.iter().filter_map(|r| r.commanded_m.map(leg)).collect()),
        samples: rows.len(),
    };
    Ok(LoadedRun {
        trajectory,
        series: Arc::new(series),
        column_map: columns.map(|p| p.display().to_string()),
    })
}

/// Whether a path the trajectory field is given names a measured run (a CSV) rather than a
/// trajectory file.
pub fn is_run(source: &str) -> bool {
    Path::new(source.trim())
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// A run being replayed on a worker thread.
pub struct Pending {
    pub source: String,
    /// The design it is replayed on (a design edit meanwhile starts it again).
    pub mechanism_version: u64,
    rx: std::sync::mpsc::Receiver<Result<LoadedRun, String>>,
}

impl Pending {
    /// Starts replaying `source` for `mech`; the window is woken when it is done.
    pub fn start(
        mech: Mechanism,
        mechanism_version: u64,
        source: String,
        waker: crate::ui::workers::Waker,
    ) -> Self {
        let (tx, rx) = std::sync::mpsc::channel();
        let path = source.clone();
        crate::ui::workers::spawn_computation("replay", move || {
            let outcome = load(&mech, Path::new(&path), None);
            if tx.send(outcome).is_ok() {
                waker.wake();
            }
        });
        Self {
            source,
            mechanism_version,
            rx,
        }
    }

    /// The outcome, once the worker is done.
    pub fn try_take(&self) -> Option<Result<LoadedRun, String>> {
        match self.rx.try_recv() {
            Ok(outcome) => Some(outcome),
            Err(std::sync::mpsc::TryRecvError::Empty) => None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                Some(Err("the replay stopped before it finished".into()))
            }
        }
    }
}
