//! Simulate mode: the forward simulation under slider PD control, run on a worker thread in
//! real time, driving the 3D view. It holds the pose shown (or follows the loaded trajectory
//! from its start); a button per leg steps that slider's set-point, and the tracking error
//! h − h_ref of every leg is shown live, as numbers and as a rolling plot, so the user watches
//! the other two legs react (the crosstalk of `plot crosstalk`, docs/simulation.md).

use std::collections::VecDeque;

use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints};

use super::{WARNING, leg_colour};
use crate::ui::session::Session;
use crate::ui::workers::simulation::{Command, Job, Report, start};
use prsviz_core::simulate::{
    Actuation, Control, Feedforward, PdGains, Reference, SimulationSample,
};

/// Simulate mode's settings, remembered between runs: the sliders' PD gains (N/m, N·s/m), the
/// set-point step (mm), the speed (simulated seconds per wall second, slow motion below 1), and
/// a load on the platform's centre (N, downward) that the feedforward does not know of.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SimulateSettings {
    pub kp_n_per_m: f64,
    pub kd_ns_per_m: f64,
    pub step_mm: f64,
    pub speed: f64,
    pub load_n: f64,
}

impl Default for SimulateSettings {
    /// Gains that hold the paper's mechanism well damped (a transient of tens of milliseconds,
    /// hence the 0.05 slow motion), a 1 mm step, no load.
    fn default() -> Self {
        Self {
            kp_n_per_m: 2000.0,
            kd_ns_per_m: 4.0,
            step_mm: 1.0,
            speed: 0.05,
            load_n: 0.0,
        }
    }
}

/// What the help overlay says of simulate mode.
pub const SIMULATION_HELP: &str = "The Simulate tab integrates the mechanism forward in \
time under PD control of every slider (K_p, K_d), in slow motion by default. A leg's button \
steps its set-point: the other two legs move although theirs stay, by about their ICI (the \
crosstalk). A load on the platform, set at any time, makes the sliders sag until the loops \
hold it. The pose controls are locked while it runs.";

/// The simulate section.
#[derive(Default)]
pub struct SimulatePanel {
    job: Option<Job>,
    latest: Option<SimulationSample>,
    /// (t, tracking error of each leg in µm) over the last [`HISTORY_WALL_SECS`] of wall time.
    history: VecDeque<(f64, [f64; 3])>,
    /// The set-point offsets sent so far (m).
    offsets_m: [f64; 3],
    /// Why the last run ended.
    ended: Option<String>,
}

/// The rolling plot's span in wall-clock seconds (its simulated span is this times the speed).
const HISTORY_WALL_SECS: f64 = 4.0;

impl SimulatePanel {
    /// Whether a simulation is running.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// The last sample shown.
    pub fn latest(&self) -> Option<&SimulationSample> {
        self.latest.as_ref()
    }

    /// The set-point offsets applied so far (m).
    pub fn offsets_m(&self) -> [f64; 3] {
        self.offsets_m
    }

    /// The tracking errors shown in the rolling plot: (t, µm per leg).
    pub fn history(&self) -> impl Iterator<Item = &(f64, [f64; 3])> {
        self.history.iter()
    }

    /// The rolling plot's y half-range (µm), symmetric about zero, and the leg left off it,
    /// when one leg's swing is more than three times the largest of the others' (a stepped
    /// slider): then the others set the scale, with 40 % room; otherwise every leg fits with
    /// 15 % room. (Left to fit itself, the plot hugged a settled sag of −166.67 µm so closely
    /// that its one tick label read −166.66666667.)
    fn plot_scale(&self) -> (f64, Option<usize>) {
        let mut peak = [0.0f64; 3];
        for (_, e) in &self.history {
            for leg in 0..3 {
                peak[leg] = peak[leg].max(e[leg].abs());
            }
        }
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| peak[b].total_cmp(&peak[a]));
        let (top, second) = (peak[order[0]], peak[order[1]]);
        if second > 0.0 && top > 3.0 * second {
            ((1.4 * second).max(0.5), Some(order[0]))
        } else {
            ((1.15 * top).max(0.5), None)
        }
    }

    /// Why the last run ended, if it has.
    pub fn ended(&self) -> Option<&str> {
        self.ended.as_deref()
    }

    /// Starts a run at what the session shows: the pose held, or its trajectory from the start.
    pub fn start(&mut self, session: &mut Session, ctx: &egui::Context) {
        let reference = match session.trajectory() {
            Some(t) => Reference::Trajectory(Box::new(t.file.clone())),
            None => Reference::Hold(session.pose()),
        };
        let gains = PdGains {
            kp_n_per_m: [session.state.simulate.kp_n_per_m; 3],
            kd_ns_per_m: [session.state.simulate.kd_ns_per_m; 3],
        };
        let actuation = Actuation {
            reference,
            control: Control::Pd {
                gains,
                feedforward: Feedforward::Reference,
                steps: Vec::new(),
            },
        };
        session.set_playing(false);
        session.set_driven(true);
        self.history.clear();
        self.latest = None;
        self.offsets_m = [0.0; 3];
        self.ended = None;
        self.job = Some(start(
            session.mechanism().clone(),
            actuation,
            session.state.simulate.speed,
            session.state.simulate.load_n,
            session.mechanism_version(),
            ctx.clone(),
        ));
    }

    /// Stops the run; the pose stays where the simulation left it.
    pub fn stop(&mut self, session: &mut Session) {
        self.job = None;
        session.set_driven(false);
    }

    /// Steps one slider's set-point by the panel's step.
    /// Sets the load of a running simulation (the next run starts with the session's).
    pub fn set_load(&mut self, load_n: f64) {
        if let Some(job) = &self.job {
            let _ = job.commands.send(Command::Load(load_n));
        }
    }

    pub fn step(&mut self, leg: usize, delta_m: f64) {
        if let Some(job) = &self.job
            && job.commands.send(Command::Step { leg, delta_m }).is_ok()
        {
            self.offsets_m[leg] += delta_m;
        }
    }

    /// Takes what the worker reported and shows its latest pose; call every frame.
    pub fn poll(&mut self, session: &mut Session) {
        let Some(job) = &self.job else { return };
        if job.version != session.mechanism_version() {
            self.ended = Some("stopped: the mechanism changed".into());
            self.stop(session);
            return;
        }
        let mut ended = None;
        while let Ok(report) = job.reports.try_recv() {
            match report {
                Report::Samples(batch) => {
                    for s in batch {
                        let e = s.tracking_error_m();
                        self.history
                            .push_back((s.t_secs, [e.x * 1e6, e.y * 1e6, e.z * 1e6]));
                        self.latest = Some(s);
                    }
                }
                Report::Ended(why) => {
                    ended = Some(why.unwrap_or_else(|| "the trajectory ended".into()));
                }
            }
        }
        if let Some(t) = self.latest.as_ref().map(|s| s.t_secs) {
            let span = HISTORY_WALL_SECS * session.state.simulate.speed;
            while self.history.front().is_some_and(|(t0, _)| *t0 < t - span) {
                self.history.pop_front();
            }
        }
        if let Some(s) = &self.latest {
            session.show_driven(s.pose);
        }
        if let Some(why) = ended {
            self.ended = Some(why);
            self.stop(session);
        }
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let running = self.running();
        ui.label(match session.trajectory() {
            Some(t) => format!(
                "PD on every slider, following `{}` from its start.",
                t.file.name
            ),
            None => "PD on every slider, holding the pose shown.".into(),
        });
        ui.add_enabled_ui(!running, |ui| {
            egui::Grid::new("pd gains").num_columns(2).show(ui, |ui| {
                ui.label("K_p (N/m)");
                ui.add(
                    egui::DragValue::new(&mut session.state.simulate.kp_n_per_m)
                        .range(1.0..=1e7)
                        .speed(10.0),
                )
                .on_hover_text("Proportional gain of each slider's position loop");
                ui.end_row();
                ui.label("K_d (N·s/m)");
                ui.add(
                    egui::DragValue::new(&mut session.state.simulate.kd_ns_per_m)
                        .range(0.0..=1e5)
                        .speed(0.1),
                )
                .on_hover_text("Derivative gain: damping of each slider's loop");
                ui.end_row();
            });
        });
        ui.horizontal(|ui| {
            ui.label("speed");
            let changed = ui
                .add(
                    egui::Slider::new(&mut session.state.simulate.speed, 0.01..=1.0)
                        .logarithmic(true)
                        .suffix(" × real time"),
                )
                .on_hover_text(
                    "Simulated seconds per second: a drive's transient lasts tens of \
                     milliseconds, slow motion lets you watch it",
                )
                .changed();
            if changed && let Some(job) = &self.job {
                let _ = job
                    .commands
                    .send(Command::Speed(session.state.simulate.speed));
            }
        });
        ui.horizontal(|ui| {
            ui.label("load");
            let changed = ui
                .add(
                    egui::DragValue::new(&mut session.state.simulate.load_n)
                        .range(-50.0..=50.0)
                        .speed(0.01)
                        .suffix(" N"),
                )
                .on_hover_text(
                    "A downward force on the platform's centre (a payload), applied at once, \
                     also while it runs; the feedforward does not know of it, so the sliders \
                     sag until the PD loops hold it",
                )
                .changed();
            if changed {
                self.set_load(session.state.simulate.load_n);
            }
        });
        ui.horizontal(|ui| {
            if running {
                if ui
                    .button("■ stop")
                    .on_hover_text("Stop the simulation; the pose stays where it is")
                    .clicked()
                {
                    self.stop(session);
                }
            } else if ui
                .button("▶ simulate")
                .on_hover_text(
                    "Simulate the mechanism forward in time under PD control (the pose \
                     controls are locked while it runs)",
                )
                .clicked()
            {
                self.start(session, ui.ctx());
            }
            if let Some(s) = &self.latest {
                ui.label(format!("t = {:.2} s", s.t_secs));
            }
        });
        ui.add_enabled_ui(running, |ui| {
            ui.horizontal(|ui| {
                ui.label("step");
                ui.add(
                    egui::DragValue::new(&mut session.state.simulate.step_mm)
                        .range(-20.0..=20.0)
                        .speed(0.05)
                        .suffix(" mm"),
                );
                for leg in 0..3 {
                    if ui
                        .add(egui::Button::new(
                            egui::RichText::new(format!("leg {}", leg + 1)).color(leg_colour(leg)),
                        ))
                        .on_hover_text(format!(
                            "Step slider {}'s set-point by the step; watch the others react",
                            leg + 1
                        ))
                        .clicked()
                    {
                        self.step(leg, session.state.simulate.step_mm * 1e-3);
                    }
                }
                if ui
                    .button("reset")
                    .on_hover_text("Every set-point back to the reference")
                    .clicked()
                {
                    for leg in 0..3 {
                        let back = -self.offsets_m[leg];
                        if back != 0.0 {
                            self.step(leg, back);
                        }
                    }
                }
            });
        });
        if let Some(why) = &self.ended {
            ui.colored_label(WARNING, why);
        }
    }

    /// The Simulation pane: each slider's tracking error now, and over the run, as a plot that
    /// fills the pane.
    pub fn tracking_ui(&mut self, ui: &mut egui::Ui) {
        if self.latest.is_none() {
            ui.label(match &self.ended {
                Some(why) => why.as_str(),
                None => {
                    "Start a simulation in the inspector (Simulation): the sliders' \
                         tracking error under PD control shows here."
                }
            });
            return;
        }
        if let Some(s) = &self.latest {
            let e = s.tracking_error_m();
            ui.horizontal(|ui| {
                ui.label("h − h_ref");
                for leg in 0..3 {
                    // One decimal, a sign, and never −0.0.
                    let um = format!("{:+.1}", e[leg] * 1e6);
                    let um = if um == "-0.0" { "+0.0".to_owned() } else { um };
                    ui.colored_label(leg_colour(leg), format!("{um} µm"));
                }
            });
            let lines: Vec<Line> = (0..3)
                .map(|leg| {
                    let points: PlotPoints =
                        self.history.iter().map(|(t, e)| [*t, e[leg]]).collect();
                    Line::new(format!("leg {}", leg + 1), points).color(leg_colour(leg))
                })
                .collect();
            // A stepped slider swings by the whole step, tens of times what the others do: its
            // line then runs off the scale, which is set by the others' (the crosstalk).
            let (scale, off_scale) = self.plot_scale();
            // A line always, empty or not, so that the plot never jumps.
            ui.label(
                egui::RichText::new(off_scale.map_or_else(
                    || " ".to_owned(),
                    |leg| {
                        format!(
                            "leg {}'s own step runs off the scale, set by the other two",
                            leg + 1
                        )
                    },
                ))
                .weak(),
            );
            Plot::new("simulate tracking error")
                .height(ui.available_height().max(120.0))
                .legend(Legend::default())
                .y_axis_label("h − h_ref (µm)")
                .x_axis_label("t (s)")
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .show(ui, |plot| {
                    plot.set_plot_bounds_y(-scale..=scale);
                    for line in lines {
                        plot.line(line);
                    }
                });
        }
    }
}
