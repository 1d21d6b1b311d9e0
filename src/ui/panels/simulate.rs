//! Simulate mode: the forward simulation under slider PD control, run on a worker thread in
//! real time, driving the 3D view. It holds the pose shown (or follows the loaded trajectory
//! from its start); a button per leg steps that slider's set-point, and the tracking error
//! h − h_ref of every leg is shown live, as numbers and as a rolling plot, so the user watches
//! the other two legs react (the crosstalk of `plot crosstalk`, docs/simulation.md).

use std::collections::VecDeque;

use eframe::egui;
use egui_plot::{AxisHints, Legend, Line, Plot, PlotPoints};

use super::{WARNING, leg_colour};
use crate::ui::plot_axes::{nice_marks, tick_label};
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
    /// The step's rise time (ms): 0 steps the set-point at once, more moves it along the
    /// minimum-jerk profile (where decoupled control's feedforward acts).
    pub rise_ms: f64,
    pub speed: f64,
    pub load_n: f64,
    /// Which controller drives the sliders.
    pub controller: SimController,
    /// Computed torque's model error: its platform (the payload) this many per cent heavier
    /// than the plant's, mass and inertia (0: the exact model).
    pub payload_error_pct: f64,
}

/// The controllers of simulate mode (docs/crosstalk.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SimController {
    /// Slider PD with the reference's inverse dynamics as feedforward.
    #[default]
    Pd,
    /// Computed torque with the controller's model (the gains matched to PD's).
    ComputedTorque,
    /// Slider PD with the controller's model's off-diagonal inertia fed forward.
    Decoupled,
}

impl SimController {
    pub const ALL: [SimController; 3] = [
        SimController::Pd,
        SimController::Decoupled,
        SimController::ComputedTorque,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SimController::Pd => "PD",
            SimController::ComputedTorque => "computed torque",
            SimController::Decoupled => "decoupled",
        }
    }

    /// Whether it has a model of its own (the payload error applies).
    pub fn has_model(self) -> bool {
        self != SimController::Pd
    }
}

/// The mechanism with its platform `percent` % heavier, mass and inertia: computed torque's
/// model with a payload error.
pub fn payload_model(
    mech: &prsviz_core::model::Mechanism,
    percent: f64,
) -> prsviz_core::model::Mechanism {
    let mut m = mech.clone();
    let factor = 1.0 + percent / 100.0;
    m.platform.mass_kg *= factor;
    m.platform.inertia_kgm2 *= factor;
    m.name = format!("{} (payload {percent:+}%)", mech.name);
    m
}

/// The peaks since a leg's step: each other leg's largest departure from where it stood at the
/// step, and the stepped leg's overshoot beyond its new set-point (m). The window's own X, read
/// off its 1 ms samples (`prsviz crosstalk` locates peaks between samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepWatch {
    pub leg: usize,
    pub delta_m: f64,
    origin_m: [f64; 3],
    pub peaks_m: [f64; 3],
}

impl StepWatch {
    fn new(leg: usize, delta_m: f64, heights_m: [f64; 3]) -> Self {
        Self {
            leg,
            delta_m,
            origin_m: heights_m,
            peaks_m: [0.0; 3],
        }
    }

    fn add(&mut self, heights_m: [f64; 3]) {
        for (j, (h, origin)) in heights_m.iter().zip(self.origin_m).enumerate() {
            let d = h - origin;
            let v = if j == self.leg {
                (d - self.delta_m) * self.delta_m.signum()
            } else {
                d.abs()
            };
            self.peaks_m[j] = self.peaks_m[j].max(v);
        }
    }
}

impl Default for SimulateSettings {
    /// Gains that hold the paper's mechanism well damped (a transient of tens of milliseconds,
    /// hence the 0.05 slow motion), a 1 mm step, no load.
    fn default() -> Self {
        Self {
            kp_n_per_m: 2000.0,
            kd_ns_per_m: 4.0,
            step_mm: 1.0,
            rise_ms: 0.0,
            speed: 0.05,
            load_n: 0.0,
            controller: SimController::Pd,
            payload_error_pct: 0.0,
        }
    }
}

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
    /// The crosstalk of the last step, as it happens.
    watch: Option<StepWatch>,
    /// Wakes the window with each batch of samples.
    waker: crate::ui::workers::Waker,
    /// The panel's settings (gains, controller, speed, load, step), remembered between runs.
    settings: SimulateSettings,
}

/// The rolling plot's span in wall-clock seconds (its simulated span is this times the speed).
const HISTORY_WALL_SECS: f64 = 4.0;

impl SimulatePanel {
    pub fn new(waker: crate::ui::workers::Waker, settings: SimulateSettings) -> Self {
        Self {
            waker,
            settings,
            ..Self::default()
        }
    }

    /// The panel's settings (what the window remembers of it).
    pub fn settings(&self) -> &SimulateSettings {
        &self.settings
    }

    /// The panel's settings, to change as its controls do (for tests).
    pub fn settings_mut(&mut self) -> &mut SimulateSettings {
        &mut self.settings
    }

    /// The slider PD gains the panel's settings give every leg (the crosstalk map's too).
    pub fn gains(&self) -> PdGains {
        PdGains {
            kp_n_per_m: [self.settings.kp_n_per_m; 3],
            kd_ns_per_m: [self.settings.kd_ns_per_m; 3],
        }
    }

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
    pub fn start(&mut self, session: &mut Session) {
        let reference = match session.trajectory() {
            Some(t) => Reference::Trajectory(Box::new(t.file.clone())),
            None => Reference::Hold(session.pose()),
        };
        let gains = self.gains();
        let control = match self.settings.controller {
            SimController::Pd => Control::Pd {
                gains,
                feedforward: Feedforward::Reference,
                steps: Vec::new(),
            },
            SimController::ComputedTorque => {
                let model = payload_model(session.mechanism(), self.settings.payload_error_pct);
                let start = reference.sample(0.0).pose;
                let Ok(a) = prsviz_core::model::StaticAnalysis::at(
                    &model,
                    start,
                    &prsviz_core::model::AnalysisOptions::default(),
                ) else {
                    self.ended = Some("computed torque: the start pose has no M_g".into());
                    return;
                };
                Control::ComputedTorque {
                    gains: prsviz_core::simulate::AccelerationGains::matching(
                        &gains,
                        &a.joint_mass,
                    ),
                    steps: Vec::new(),
                    model: Box::new(model),
                }
            }
            SimController::Decoupled => Control::Decoupled {
                gains,
                steps: Vec::new(),
                model: Box::new(payload_model(
                    session.mechanism(),
                    self.settings.payload_error_pct,
                )),
            },
        };
        let actuation = Actuation { reference, control };
        session.set_playing(false);
        session.set_driven(true);
        self.history.clear();
        self.latest = None;
        self.offsets_m = [0.0; 3];
        self.ended = None;
        self.watch = None;
        self.job = Some(start(
            session.mechanism().clone(),
            actuation,
            self.settings.speed,
            self.settings.load_n,
            session.mechanism_version(),
            self.waker.clone(),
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

    pub fn step(&mut self, leg: usize, delta_m: f64, rise_secs: f64) {
        if let Some(job) = &self.job
            && job
                .commands
                .send(Command::Step {
                    leg,
                    delta_m,
                    rise_secs,
                })
                .is_ok()
        {
            self.offsets_m[leg] += delta_m;
            if let Some(s) = &self.latest {
                let h = s.heights_m;
                self.watch = Some(StepWatch::new(leg, delta_m, [h.x, h.y, h.z]));
            }
        }
    }

    /// The crosstalk of the last step so far.
    pub fn watch(&self) -> Option<&StepWatch> {
        self.watch.as_ref()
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
                        if let Some(w) = &mut self.watch {
                            let h = s.heights_m;
                            w.add([h.x, h.y, h.z]);
                        }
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
            let span = HISTORY_WALL_SECS * self.settings.speed;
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

    fn draw(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let running = self.running();
        let what = match session.trajectory() {
            Some(t) => format!(
                "Simulate the mechanism forward in time, every slider controlled, following \
                 `{}` from its start (the pose controls are locked while it runs)",
                t.file.name
            ),
            None => "Simulate the mechanism forward in time, every slider controlled, holding \
                     the pose shown (the pose controls are locked while it runs)"
                .into(),
        };
        ui.add_enabled_ui(!running, |ui| {
            ui.horizontal(|ui| {
                ui.label("control");
                for c in SimController::ALL {
                    ui.selectable_value(&mut self.settings.controller, c, c.name())
                        .on_hover_text(match c {
                            SimController::Pd => {
                                "Slider PD with the reference's inverse dynamics as feedforward"
                            }
                            SimController::ComputedTorque => {
                                "τ = M_g (ḧ_ref + K_d ė + K_p e) + C_g ḣ + G_g with the \
                                 controller's model, its gains K_p / M_g,ii and K_d / M_g,ii: \
                                 no crosstalk with the exact model"
                            }
                            SimController::Decoupled => {
                                "Slider PD plus the model's off-diagonal inertia times the \
                                 other set-points' accelerations: it acts on a move with a \
                                 rise time (a step has no acceleration to feed forward)"
                            }
                        });
                }
            });
            // One row always (disabled for PD), so that nothing below moves.
            ui.add_enabled_ui(self.settings.controller.has_model(), |ui| {
                ui.horizontal(|ui| {
                    ui.label("model's payload error");
                    ui.add(
                        egui::DragValue::new(&mut self.settings.payload_error_pct)
                            .range(-50.0..=50.0)
                            .speed(0.1)
                            .suffix(" %"),
                    )
                    .on_hover_text(
                        "The controller's model of the platform this much heavier than \
                             the real one (mass and inertia): computed torque's crosstalk \
                             grows with it",
                    );
                });
            });
            // Both gains on one row: at 1024 × 640 the tab's last row stays in view.
            ui.horizontal(|ui| {
                ui.label("K_p (N/m)");
                ui.add(
                    egui::DragValue::new(&mut self.settings.kp_n_per_m)
                        .range(1.0..=1e7)
                        .speed(10.0),
                )
                .on_hover_text("Proportional gain of each slider's position loop");
                ui.label("K_d (N·s/m)");
                ui.add(
                    egui::DragValue::new(&mut self.settings.kd_ns_per_m)
                        .range(0.0..=1e5)
                        .speed(0.1),
                )
                .on_hover_text("Derivative gain: damping of each slider's loop");
            });
        });
        ui.horizontal(|ui| {
            ui.label("speed");
            let changed = ui
                .add(
                    egui::Slider::new(&mut self.settings.speed, 0.01..=1.0)
                        .logarithmic(true)
                        .suffix(" × real time"),
                )
                .on_hover_text(
                    "Simulated seconds per second: a drive's transient lasts tens of \
                     milliseconds, slow motion lets you watch it",
                )
                .changed();
            if changed && let Some(job) = &self.job {
                let _ = job.commands.send(Command::Speed(self.settings.speed));
            }
        });
        ui.horizontal(|ui| {
            ui.label("load");
            let changed = ui
                .add(
                    egui::DragValue::new(&mut self.settings.load_n)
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
                self.set_load(self.settings.load_n);
            }
            // The step's rise time lives on this row: at 1024 × 640 the step row is full.
            ui.label("step rise");
            ui.add(
                egui::DragValue::new(&mut self.settings.rise_ms)
                    .range(0.0..=1000.0)
                    .speed(0.5)
                    .suffix(" ms"),
            )
            .on_hover_text(
                "The rise time of each step below: 0 steps the set-point at once; more moves \
                 it along the minimum-jerk profile, smooth at both ends (where decoupled \
                 control's feedforward acts)",
            );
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
                .on_hover_text(what.as_str())
                .clicked()
            {
                self.start(session);
            }
            if let Some(s) = &self.latest {
                ui.label(format!("t = {:.2} s", s.t_secs));
            }
            // What the run holds or follows, in view beside the button: the loaded
            // trajectory from its start, else the pose shown (whole on hover).
            let reference = match session.trajectory() {
                Some(t) => format!("follows `{}`", t.file.name),
                None => "holds the pose".to_owned(),
            };
            ui.add(
                egui::Label::new(egui::RichText::new(reference).weak())
                    .truncate()
                    .show_tooltip_when_elided(false),
            )
            .on_hover_text(what.as_str());
        });
        ui.add_enabled_ui(running, |ui| {
            ui.horizontal(|ui| {
                ui.label("step");
                ui.add(
                    egui::DragValue::new(&mut self.settings.step_mm)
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
                        self.step(
                            leg,
                            self.settings.step_mm * 1e-3,
                            self.settings.rise_ms * 1e-3,
                        );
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
                            self.step(leg, back, self.settings.rise_ms * 1e-3);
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
            // The crosstalk of the last step: one line always (nothing below moves).
            ui.label(match &self.watch {
                Some(w) => {
                    let cell = |j: usize| {
                        let v = prsviz_core::human::fit(w.peaks_m[j] * 1e6, 1, 7);
                        if j == w.leg { format!("[{v}]") } else { v }
                    };
                    format!(
                        "leg {}'s step: peaks {} · {} · {} µm (legs 1 · 2 · 3; [overshoot])",
                        w.leg + 1,
                        cell(0),
                        cell(1),
                        cell(2)
                    )
                }
                None => "step a leg to see its crosstalk".to_owned(),
            })
            .on_hover_text(
                "Since the last step: each other leg's largest departure from where it stood, \
                 and the stepped leg's overshoot beyond its new set-point, read off the \
                 simulation's 1 ms samples (prsviz crosstalk finds the peaks between samples)",
            );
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
            // The trajectory plots' axes: steps of 1, 2 or 5 × 10^k, labelled with the decimals
            // they need (egui_plot's own left ±0.5 µm with the one label `0`).
            Plot::new("simulate tracking error")
                .height(ui.available_height().max(120.0))
                .legend(Legend::default())
                .custom_x_axes(vec![
                    AxisHints::new_x()
                        .label("t (s)")
                        .formatter(tick_label)
                        .label_spacing(36.0..=44.0),
                ])
                .custom_y_axes(vec![
                    AxisHints::new_y()
                        .label("h − h_ref (µm)")
                        .formatter(tick_label),
                ])
                .x_grid_spacer(|i| nice_marks(i, 5.5))
                .y_grid_spacer(|i| nice_marks(i, 3.75))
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

impl crate::ui::context::Panel for SimulatePanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        self.draw(ui, cx.session);
    }
}
