//! The trajectory: none, a built-in or a file (loaded by path, reloaded after an edit), in the
//! inspector; play, pause, loop, speed and time in the full-width [`TimelinePanel`] at the bottom of
//! the window, with the intervals where the ICI means nothing marked on it. A load runs `check`:
//! an unusable trajectory is refused with the reason beside the field, and a usable one's
//! warnings are listed.

use eframe::egui;

use crate::ui::format::{file_name, short};

use super::{WARNING, file_field};
use crate::ui::session::Session;
use prsviz_core::trajectory::{self, Trajectory};

/// The trajectory selector and its file field (the inspector's Trajectory section).
#[derive(Default)]
pub struct PlaybackPanel {
    input: String,
    /// Why the last load failed (nothing was loaded).
    error: Option<String>,
    /// The loaded trajectory's warnings from `check`: a short form and the whole.
    warnings: Vec<(String, String)>,
    /// A measured run being replayed (the field's `.csv`), taken when it is done.
    pending: Option<crate::ui::measured::Pending>,
    /// Wakes the window when a replay is done.
    waker: crate::ui::workers::Waker,
}

impl PlaybackPanel {
    pub fn new(waker: crate::ui::workers::Waker) -> Self {
        Self {
            waker,
            ..Self::default()
        }
    }

    /// Shows `source` in the file field and records the outcome of loading it (at start-up).
    pub fn loaded(
        &mut self,
        session: &mut Session,
        source: &str,
        outcome: Result<Vec<String>, String>,
    ) {
        if !trajectory::is_builtin(source) {
            self.input = source.to_owned();
        }
        self.record(session, outcome);
    }

    /// What the file field shows: the file loaded (or suspended), or nothing for a built-in
    /// or none (the selector names it).
    fn loaded_path(session: &Session) -> String {
        session
            .trajectory_source()
            .filter(|s| !trajectory::is_builtin(s))
            .unwrap_or_default()
            .to_owned()
    }

    /// Loads a built-in, a trajectory file, or a measured run (a `.csv`: replayed on a
    /// worker, taken by [`PlaybackPanel::poll`] when done; the trajectory loaded meanwhile
    /// stays).
    pub fn load(&mut self, session: &mut Session, source: String) {
        if crate::ui::measured::is_run(&source) {
            self.input = source.clone();
            self.error = None;
            self.pending = Some(crate::ui::measured::Pending::start(
                session.mechanism().clone(),
                session.mechanism_version(),
                source,
                self.waker.clone(),
            ));
            return;
        }
        self.pending = None;
        let outcome = session.load_trajectory(&source);
        // The field shows what is loaded: the file's path, or nothing for a built-in (the
        // selector names it). A file that failed to load stays in the field, to fix; a
        // built-in that was refused leaves the field showing what is still loaded.
        if outcome.is_ok() || trajectory::is_builtin(&source) {
            self.input = Self::loaded_path(session);
        }
        self.record(session, outcome);
    }

    /// Takes a measured run whose replay is done (every frame: the inspector's tab need not be
    /// shown). A design edit while it replays starts it again on the new design.
    pub fn poll(&mut self, session: &mut Session) {
        let Some(pending) = &self.pending else { return };
        if pending.mechanism_version != session.mechanism_version() {
            let source = pending.source.clone();
            self.load(session, source);
            return;
        }
        let Some(outcome) = pending.try_take() else {
            return;
        };
        let source = pending.source.clone();
        self.pending = None;
        let outcome = outcome
            .and_then(|run| session.set_run(run, source.clone()))
            .map_err(|e| format!("the run {source} was not loaded: {e}"));
        self.record(session, outcome);
    }

    /// Whether a measured run is being replayed (for tests).
    pub fn replaying(&self) -> bool {
        self.pending.is_some()
    }

    /// Records a load's outcome: its warnings, or the refusal, told as every refusal is
    /// (beside the field, over the view, and whole in the Log).
    fn record(&mut self, session: &mut Session, outcome: Result<Vec<String>, String>) {
        match outcome {
            Ok(w) => {
                self.error = None;
                self.warnings = w
                    .into_iter()
                    .map(|long| {
                        let short = long.split("; first at").next().unwrap_or(&long).to_owned();
                        (short, long)
                    })
                    .collect();
            }
            Err(e) => self.refuse(session, format!("{e}; nothing was loaded")),
        }
    }

    fn refuse(&mut self, session: &mut Session, why: String) {
        session.refuse("trajectory", why.clone());
        self.error = Some(why);
    }

    fn draw(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        // Named by what loads it, as the mechanism's selector does: a built-in by its name, a
        // file by its file name and the trajectory's (a file's trajectory may share a
        // built-in's name; it is still the file).
        let source = session.trajectory_source().map(str::to_owned);
        let shown = session.shown_trajectory();
        let current = match (&source, shown) {
            (_, None) => "none".to_owned(),
            (Some(s), Some(_)) if trajectory::is_builtin(s) => s.clone(),
            (Some(path), Some((t, _))) => {
                short(&format!("{} — {}", file_name(path), t.file.name()))
            }
            (None, Some((t, _))) => t.file.name().to_owned(),
        } + if matches!(shown, Some((_, Some(_)))) {
            " (paused)"
        } else {
            ""
        };
        let mut chosen: Option<Option<String>> = None;
        egui::ComboBox::from_label("trajectory")
            .selected_text(current)
            .width(ui.available_width() - 86.0)
            .show_ui(ui, |ui| {
                if ui
                    .selectable_label(shown.is_none(), "none")
                    .on_hover_text("No trajectory: the pose is set by hand")
                    .clicked()
                {
                    chosen = Some(None);
                }
                // A broken built-in (a build defect) lists none and says why.
                let builtins = trajectory::builtins().unwrap_or_else(|e| {
                    ui.colored_label(super::WARNING, e.to_string());
                    &[]
                });
                for b in builtins {
                    if ui
                        .selectable_label(source.as_deref() == Some(&b.name), &b.name)
                        .on_hover_text(&b.description)
                        .clicked()
                    {
                        chosen = Some(Some(b.name.clone()));
                    }
                }
                // The files loaded this run and before, by file name (the path on hover).
                for path in session.trajectory_files() {
                    if ui
                        .selectable_label(source.as_deref() == Some(path), file_name(path))
                        .on_hover_text(path)
                        .clicked()
                    {
                        chosen = Some(Some(path.clone()));
                    }
                }
            });
        let field = file_field(
            ui,
            &mut self.input,
            "trajectory.toml or run.csv",
            "trajectory file or measured run",
        );
        if field.load {
            // The field names a file, always: a file called `tilt-circle` is that file, not the
            // built-in of that name (which the selector offers). It is kept by its absolute
            // path, which loads the same file again in the next run, from any folder.
            let typed = self.input.trim();
            let path = std::path::absolute(typed).unwrap_or_else(|_| typed.into());
            chosen = Some(Some(path.display().to_string()));
        }
        if field.reload {
            match session.trajectory_source().map(str::to_owned) {
                Some(source) => chosen = Some(Some(source)),
                None => self.refuse(session, "no trajectory is loaded: nothing to reload".into()),
            }
        }
        match chosen {
            Some(None) => {
                session.clear_trajectory();
                self.pending = None;
                self.input.clear();
                self.error = None;
                self.warnings.clear();
            }
            Some(Some(source)) => self.load(session, source),
            None => {}
        }
        // Two lines always, whatever they hold, so that nothing below moves when a message
        // comes or goes: why a load failed, or why the design does not fit the trajectory, or
        // the check's warnings (each line cut to the width; the whole on hover, and in the log).
        let mut lines: Vec<(String, String)> = Vec::new();
        if let Some(p) = &self.pending {
            lines.push((
                format!("replaying {} …", p.source),
                "The run is replayed on the model (forward kinematics, smoothing, the model's \
                 forces) on a worker; the window stays live, and the run loads when it is done"
                    .into(),
            ));
        }
        if let Some(e) = &self.error {
            lines.push((format!("⚠ {e}"), e.clone()));
        }
        if let Some((file, why)) = session.suspended_trajectory() {
            lines.push((
                format!("⚠ paused: `{}` does not fit this design", file.name()),
                format!(
                    "{why}\n\nThe trajectory is kept: it plays again as soon as the design \
                     fits it (undo the edit, or pick another design)."
                ),
            ));
        }
        for (short, long) in &self.warnings {
            lines.push((
                format!("⚠ {short}"),
                format!(
                    "{long}\n\nFrom `prsviz check`: the motion is usable, but the ICI means \
                     nothing over this interval"
                ),
            ));
        }
        let more = lines.len().saturating_sub(2);
        for k in 0..2 {
            match lines.get(k) {
                Some((short, long)) => {
                    let short = if k == 1 && more > 0 {
                        format!("{short} (and {more} more: hover)")
                    } else {
                        short.clone()
                    };
                    let all: Vec<&str> = lines.iter().map(|(_, l)| l.as_str()).collect();
                    ui.add(
                        egui::Label::new(egui::RichText::new(short).color(WARNING))
                            .truncate()
                            .show_tooltip_when_elided(false),
                    )
                    .on_hover_text(if k == 1 && more > 0 {
                        all[1..].join("\n\n")
                    } else {
                        long.clone()
                    });
                }
                None => {
                    ui.label(" ");
                }
            }
        }
    }
}

/// The timeline's height: fixed, so that the panes above never move as it changes.
pub const TIMELINE_HEIGHT: f32 = 34.0;

/// The full-width timeline (as Rerun's time panel): play/pause, loop, speed, and the time
/// slider across the window's width, with the intervals where the ICI means nothing (M_i ≤ 0,
/// J near-singular or beyond its singularity) marked under its track. Disabled, at the same
/// place and size, without a trajectory or while a simulation drives the pose.
pub struct TimelinePanel;

impl crate::ui::context::Panel for TimelinePanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        timeline(ui, cx.session);
    }
}

fn timeline(ui: &mut egui::Ui, session: &mut Session) {
    // A trajectory a design paused keeps its place, length and marks, greyed.
    let shown = session.shown_trajectory();
    let duration = shown.map(|(t, _)| t.file.duration_secs());
    let intervals: Vec<(f64, f64)> = shown
        .map(|(t, _)| t.invalid_intervals.clone())
        .unwrap_or_default();
    let usable = session.trajectory().is_some() && !session.is_driven();
    ui.add_enabled_ui(usable, |ui| {
        ui.horizontal_centered(|ui| {
            let playing = session.is_playing();
            if ui
                .add_sized(
                    [72.0, 22.0],
                    egui::Button::new(if playing { "‖ pause" } else { "▶ play" }),
                )
                .on_hover_text("Play or pause (space)")
                .clicked()
            {
                session.set_playing(!playing);
            }
            let mut looping = session.looping();
            if ui.checkbox(&mut looping, "loop").changed() {
                session.set_looping(looping);
            }
            ui.spacing_mut().slider_width = 70.0;
            let mut speed = session.speed();
            if ui
                .add(
                    egui::Slider::new(&mut speed, 0.1..=4.0)
                        .clamping(egui::SliderClamping::Edits)
                        .text("speed")
                        .logarithmic(true)
                        .fixed_decimals(2),
                )
                .changed()
            {
                session.set_speed(speed);
            }
            ui.separator();
            let d = duration.unwrap_or(1.0);
            // The time's number field keeps a fixed width: the slider takes the rest.
            ui.spacing_mut().slider_width = (ui.available_width() - 130.0).max(80.0);
            let mut t = session.time_secs();
            let slider = ui
                .add(
                    egui::Slider::new(&mut t, 0.0..=d)
                        .clamping(egui::SliderClamping::Edits)
                        .text("t (s)")
                        .fixed_decimals(3),
                )
                .on_hover_text(
                    "Scrub (← and → step by a hundredth). Marked in the warning colour: where \
                     the ICI means nothing (M_i ≤ 0, or J near-singular or beyond its \
                     singularity), as `prsviz check` warns",
                );
            if slider.changed() {
                session.seek(t);
            }
            // The slider's track is its rectangle less the handle's radius at each end.
            let rect = slider.rect;
            let track_w = ui.spacing().slider_width;
            let r = rect.height() / 2.5;
            let (x0, x1) = (rect.left() + r, rect.left() + track_w - r);
            for (a, b) in intervals {
                let xa = x0 + (x1 - x0) * (a / d).clamp(0.0, 1.0) as f32;
                let xb = x0 + (x1 - x0) * (b / d).clamp(0.0, 1.0) as f32;
                let mark = egui::Rect::from_min_max(
                    egui::pos2(xa, rect.bottom() - 3.0),
                    egui::pos2(xb.max(xa + 2.0), rect.bottom()),
                );
                let colour = if usable {
                    WARNING
                } else {
                    WARNING.gamma_multiply(0.45)
                };
                ui.painter().rect_filled(mark, 0.0, colour);
            }
        });
    });
}

impl crate::ui::context::Panel for PlaybackPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        self.draw(ui, cx.session);
    }
}
