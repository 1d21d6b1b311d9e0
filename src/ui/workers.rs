//! Every worker thread of the window, in one place: the workspace map's sweep (also the A/B
//! maps'), its crosstalk map, the forward simulation of simulate mode, the replay of a measured
//! run, and the writing of window pictures. Each hands its result back through a channel and
//! wakes the window when it is done ([`Waker`]: the window never polls, and never waits: a panel
//! takes what has arrived at its next frame). A job is cancelled by its flag (maps) or by
//! dropping it (a simulation's channels close).
//!
//! Each computation runs in a rayon pool of its own ([`spawn_computation`]), never in the
//! global one: rayon runs a pool's queued work first come first served, so a job in the global
//! pool waited behind every task of another job already there. A crosstalk map (0.1 s in a
//! release build, 24 s in the tests' debug build) held the ICI map of a design edit back for
//! its whole length, and two windows in one process (the tests) held each other's maps. With a
//! pool each, the operating system time-slices the jobs: a map computed beside another takes at
//! most as long as the two together, and never waits for the other to end.

use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

use eframe::egui;

/// How a worker tells the window it has sent something: it asks egui for a frame (an idle
/// window draws none otherwise, and nothing polls) and rings a doorbell that a test can block
/// on ([`Waker::wait_past`]), so tests wait for results, never for a count of frames or a
/// sleep. One per window, cloned into every job.
#[derive(Clone, Default)]
pub struct Waker {
    /// The window's context; `None` for a window without one (the app detached, in tests).
    ctx: Option<egui::Context>,
    /// How many times a worker has woken the window, and the condition a waiter sleeps on.
    rings: Arc<(Mutex<u64>, Condvar)>,
}

impl Waker {
    pub fn new(ctx: Option<egui::Context>) -> Self {
        Self {
            ctx,
            rings: Arc::default(),
        }
    }

    /// A worker has sent something: ask for a frame, ring the doorbell.
    pub fn wake(&self) {
        let (count, bell) = &*self.rings;
        // A poisoned lock only means a waiter panicked: the count is still a count.
        *count.lock().unwrap_or_else(|p| p.into_inner()) += 1;
        bell.notify_all();
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }

    /// How many times workers have woken the window so far.
    pub fn rings(&self) -> u64 {
        *self.rings.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Blocks until the window has been woken more than `seen` times, or `deadline` passes;
    /// whether it was woken.
    pub fn wait_past(&self, seen: u64, deadline: Instant) -> bool {
        let (count, bell) = &*self.rings;
        let mut n = count.lock().unwrap_or_else(|p| p.into_inner());
        while *n <= seen {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            n = bell
                .wait_timeout(n, left)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        true
    }
}

/// Runs `work` on a thread of its own, inside a rayon pool of its own with a thread per core
/// (the module's doc says why not the global pool). Should the pool not start (no thread could
/// be made), `work` runs on the global one, slower to share but still right.
pub fn spawn_computation(name: &str, work: impl FnOnce() + Send + 'static) {
    let name = name.to_owned();
    std::thread::spawn(move || {
        let pool = rayon::ThreadPoolBuilder::new()
            .thread_name(move |k| format!("{name} {k}"))
            .build();
        match pool {
            Ok(pool) => pool.install(work),
            Err(_) => work(),
        }
    });
}

/// The sweep of a workspace map (±60° in α and β at one z), for the map pane and the A/B pane.
pub mod map {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, mpsc};

    use prsviz_core::map::CellClass;
    use prsviz_core::model::{AnalysisOptions, Mechanism, RealLimits};
    use prsviz_core::sweep::{self, Axis, TiltCell};

    use super::{Waker, spawn_computation};
    use crate::ui::map_grid::{MAP_CELLS, MAP_HALF_DEG};

    /// A map's cells and what each shows (its class by the model's rule, a built machine's
    /// limits included).
    pub type Cells = (Vec<TiltCell>, Vec<CellClass>);

    /// A map being computed: its result, and the flag that cancels it.
    pub struct Job {
        rx: mpsc::Receiver<Cells>,
        cancel: Arc<AtomicBool>,
        /// The mechanism version it is of.
        pub version: u64,
    }

    impl Job {
        /// The cells and their classes, once the worker has sent them.
        pub fn try_take(&self) -> Option<Cells> {
            self.rx.try_recv().ok()
        }

        /// Stops the worker at its next row; it then sends nothing.
        pub fn cancel(&self) {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }

    /// The sweep over ±60° at height `z_m` on a worker thread; it sends nothing if cancelled. When
    /// it is done it wakes the window, which otherwise would not draw again (an idle window
    /// draws no frames, and nothing polls).
    pub fn start(mech: Mechanism, z_m: f64, version: u64, waker: Waker) -> Job {
        let (tx, rx) = mpsc::channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        spawn_computation("workspace map", move || {
            let axis = Axis {
                start: -MAP_HALF_DEG.to_radians(),
                stop: MAP_HALF_DEG.to_radians(),
                count: MAP_CELLS,
            };
            let mut cells = Vec::new();
            let done = sweep::analyse_tilts_into(
                &mech,
                &axis,
                &axis,
                z_m,
                &AnalysisOptions::default(),
                &mut cells,
                &flag,
            );
            if !done {
                return;
            }
            // The classes here too, not on the window's thread: with a built machine's limits
            // each cell's joints and forces are computed (docs/real-machine.md).
            let real = RealLimits::of(&mech);
            use rayon::prelude::*;
            let classes = cells
                .par_iter()
                .map(|c| CellClass::of_real(c, &mech, real.as_ref()))
                .collect();
            if !flag.load(Ordering::Relaxed) && tx.send((cells, classes)).is_ok() {
                waker.wake();
            }
        });
        Job {
            rx,
            cancel,
            version,
        }
    }
}

/// The workspace map's linearised crosstalk, on a worker thread (docs/crosstalk.md).
pub mod crosstalk_map {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, mpsc};

    use prsviz_core::crosstalk::{CrosstalkSettings, map};
    use prsviz_core::model::Mechanism;
    use prsviz_core::simulate::PdGains;

    use super::{Waker, spawn_computation};
    use crate::ui::map_grid::{CROSSTALK_CELLS, MAP_HALF_DEG};

    /// A crosstalk map being computed, and what it is of.
    pub struct Job {
        rx: mpsc::Receiver<Vec<Option<f64>>>,
        cancel: Arc<AtomicBool>,
        /// The mechanism version, z and gains it is of.
        pub key: (u64, u64, [u64; 2]),
    }

    impl Job {
        /// The largest off-diagonal X of each cell (m; α outer), once the worker has sent them.
        pub fn try_take(&self) -> Option<Vec<Option<f64>>> {
            self.rx.try_recv().ok()
        }

        /// Stops the worker before its next row; it then sends nothing.
        pub fn cancel(&self) {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }

    impl Drop for Job {
        /// A map no longer wanted stops computing: it would hold cores the next one needs.
        fn drop(&mut self) {
            self.cancel();
        }
    }

    /// The map over ±60° on [`CROSSTALK_CELLS`] × [`CROSSTALK_CELLS`] at height `z_m` (every
    /// core, about 0.1 s in a release build); it wakes the window when done. A job cancelled or
    /// dropped stops at its next row and sends nothing.
    pub fn start(
        mech: Mechanism,
        z_m: f64,
        gains: PdGains,
        key: (u64, u64, [u64; 2]),
        waker: Waker,
    ) -> Job {
        let (tx, rx) = mpsc::channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&cancel);
        spawn_computation("crosstalk map", move || {
            let n = CROSSTALK_CELLS;
            let tilts: Vec<f64> = (0..n)
                .map(|k| {
                    (-MAP_HALF_DEG + 2.0 * MAP_HALF_DEG * k as f64 / (n - 1) as f64).to_radians()
                })
                .collect();
            let cells = match map::linear_map_cancellable(
                &mech,
                &tilts,
                &tilts,
                z_m,
                &gains,
                1e-3,
                &CrosstalkSettings::default(),
                &flag,
            ) {
                Ok(Some(cells)) => cells.iter().map(map::MapCell::largest_m).collect(),
                Ok(None) => return,
                // The step is the constant above, never refused: no cell has a value.
                Err(_) => vec![None; n * n],
            };
            if tx.send(cells).is_ok() {
                waker.wake();
            }
        });
        Job { rx, cancel, key }
    }
}

/// Simulate mode's forward simulation, in real time (or slow motion) on its own thread.
pub mod simulation {
    use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};
    use std::time::{Duration, Instant};

    use prsviz_core::model::{Mechanism, Wrench};
    use prsviz_core::simulate::{Actuation, SimulationOptions, SimulationSample, Simulator};

    use super::Waker;

    /// What the window asks of a running simulation.
    pub enum Command {
        /// Moves a set-point over `rise_secs` (at once when 0).
        Step {
            leg: usize,
            delta_m: f64,
            rise_secs: f64,
        },
        /// Simulated seconds per wall second.
        Speed(f64),
        /// The load on the platform from now on (N, downward).
        Load(f64),
    }

    /// A downward force of `load_n` on the platform's centre.
    fn load_wrench(load_n: f64) -> Option<Wrench> {
        (load_n != 0.0).then(|| Wrench {
            force_n: nalgebra::Vector3::new(0.0, 0.0, -load_n),
            moment_nm: nalgebra::Vector3::zeros(),
        })
    }

    /// What a running simulation reports.
    pub enum Report {
        /// The samples of one turn, [`SAMPLE_SECS`] of simulated time apart.
        Samples(Vec<SimulationSample>),
        /// It ended: at the trajectory's end (`None`) or with the reason it stopped.
        Ended(Option<String>),
    }

    /// The longest simulated time one turn of the worker integrates: if the machine falls behind
    /// real time, the simulation slows down instead of catching up in a burst.
    const MAX_TURN_SECS: f64 = 0.05;

    /// The simulated time between two samples reported, whatever the frame rate: the tracking-error
    /// plot resolves the crosstalk's transient (tens of milliseconds) even when frames are slow.
    pub const SAMPLE_SECS: f64 = 1e-3;

    /// A simulation on its thread. Dropping it stops the thread (its channels close).
    pub struct Job {
        pub commands: Sender<Command>,
        pub reports: Receiver<Report>,
        /// The mechanism version it simulates.
        pub version: u64,
    }

    pub fn start(
        mech: Mechanism,
        actuation: Actuation,
        speed: f64,
        load_n: f64,
        version: u64,
        waker: Waker,
    ) -> Job {
        let (commands, command_rx) = mpsc::channel::<Command>();
        let (report_tx, reports) = mpsc::channel::<Report>();
        let duration = actuation.reference.duration_secs();
        std::thread::spawn(move || {
            let mut sim = match Simulator::from_reference(
                mech,
                actuation,
                None,
                SimulationOptions::default(),
            ) {
                Ok(s) => s,
                Err(e) => {
                    let _ = report_tx.send(Report::Ended(Some(e.to_string())));
                    waker.wake();
                    return;
                }
            };
            sim.set_disturbance(load_wrench(load_n));
            let mut last = Instant::now();
            let mut speed = speed;
            let t0 = sim.t_secs();
            // The simulated time reached so far by the wall clock (the simulation itself stops at
            // the last sample before it); the next sample is number `k`, at t0 + k·SAMPLE_SECS.
            let mut clock = t0;
            let mut k: u64 = 0;
            loop {
                loop {
                    match command_rx.try_recv() {
                        Ok(Command::Step {
                            leg,
                            delta_m,
                            rise_secs,
                        }) => sim.move_now(leg, delta_m, rise_secs),
                        Ok(Command::Speed(s)) => speed = s,
                        Ok(Command::Load(n)) => sim.set_disturbance(load_wrench(n)),
                        Err(TryRecvError::Empty) => break,
                        Err(TryRecvError::Disconnected) => return,
                    }
                }
                let now = Instant::now();
                let wall = now.duration_since(last).as_secs_f64();
                last = now;
                clock += (wall * speed).min(MAX_TURN_SECS);
                let end = duration.is_some_and(|d| clock >= d);
                if let Some(d) = duration {
                    clock = clock.min(d);
                }
                // The samples due by the clock, and at the trajectory's end the end itself.
                let mut due = Vec::new();
                while t0 + k as f64 * SAMPLE_SECS <= clock {
                    due.push(t0 + k as f64 * SAMPLE_SECS);
                    k += 1;
                }
                if end && due.last() != Some(&clock) {
                    due.push(clock);
                }
                let mut batch = Vec::with_capacity(due.len());
                let mut failed = None;
                for t in due {
                    match sim.advance_to(t).and_then(|()| sim.sample()) {
                        Ok(s) => batch.push(s),
                        Err(e) => {
                            failed = Some(e);
                            break;
                        }
                    }
                }
                let sent = if batch.is_empty() {
                    Ok(())
                } else {
                    report_tx.send(Report::Samples(batch))
                };
                if let Some(e) = failed {
                    let _ = report_tx.send(Report::Ended(Some(e.to_string())));
                    waker.wake();
                    return;
                }
                waker.wake();
                if sent.is_err() {
                    return;
                }
                if end {
                    let _ = report_tx.send(Report::Ended(None));
                    waker.wake();
                    return;
                }
                std::thread::sleep(Duration::from_millis(4));
            }
        });
        Job {
            commands,
            reports,
            version,
        }
    }
}

/// Window pictures (`S`), written off the UI thread.
pub mod pictures {
    use std::path::PathBuf;
    use std::sync::mpsc::Sender;

    use eframe::egui;
    use prsviz_render::frames;

    use super::Waker;

    /// Writes `image` (a screenshot egui delivered) as a PNG at `path` on a thread of its own,
    /// and sends the sentence to tell the user; wakes the window when it is sent.
    pub fn write_window(
        image: std::sync::Arc<egui::ColorImage>,
        path: PathBuf,
        tx: Sender<Result<String, String>>,
        waker: Waker,
    ) {
        std::thread::spawn(move || {
            let [w, h] = image.size;
            let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
            let frame = frames::Frame {
                width: w as u32,
                height: h as u32,
                rgba,
            };
            let _ = tx.send(match frames::write_png(&frame, &path) {
                Ok(()) => Ok(format!("window saved to {}", path.display())),
                Err(e) => Err(format!("the window picture failed: {e:#}")),
            });
            waker.wake();
        });
    }
}
