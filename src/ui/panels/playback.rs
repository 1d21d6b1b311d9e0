//! The trajectory: a built-in or a file, with play, pause, loop, speed and the time slider.

use eframe::egui;

use crate::trajectory::{self, Trajectory};
use crate::ui::session::Session;

/// What the playback panel asks the window to do beyond the session.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlaybackAction {
    Screenshot,
}

/// The trajectory selector, its file field and the playback controls.
#[derive(Default)]
pub struct PlaybackPanel {
    input: String,
}

impl PlaybackPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) -> Option<PlaybackAction> {
        ui.horizontal(|ui| {
            let current = session
                .trajectory()
                .map_or("none".to_owned(), |t| t.file.name().to_owned());
            let mut chosen = None;
            egui::ComboBox::from_label("trajectory")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for b in trajectory::builtins() {
                        if ui
                            .selectable_label(false, &b.name)
                            .on_hover_text(&b.description)
                            .clicked()
                        {
                            chosen = Some(b.name.clone());
                        }
                    }
                });
            if let Some(name) = chosen {
                session.load_trajectory(&name);
                self.input = name;
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.input).hint_text("trajectory.toml"));
            if ui.button("load").clicked() {
                session.load_trajectory(&self.input.clone());
            }
        });
        let d = session.trajectory()?.file.duration_secs();
        ui.horizontal(|ui| {
            let playing = session.is_playing();
            if ui
                .button(if playing { "pause" } else { "▶ play" })
                .clicked()
            {
                session.set_playing(!playing);
            }
            ui.checkbox(&mut session.state.looping, "loop");
            ui.add(
                egui::Slider::new(&mut session.state.speed, 0.1..=4.0)
                    .text("speed")
                    .logarithmic(true),
            );
        });
        let mut t = session.time_secs();
        if ui
            .add(egui::Slider::new(&mut t, 0.0..=d).text("t (s)"))
            .changed()
        {
            session.seek(t);
        }
        let mut action = None;
        ui.horizontal(|ui| {
            if ui.button("screenshot (S)").clicked() {
                action = Some(PlaybackAction::Screenshot);
            }
            ui.label("space: play/pause · ←/→: scrub · R: reset view");
        });
        action
    }

    /// Shows `source` in the file field (the trajectory the window opened with).
    pub fn show_source(&mut self, source: &str) {
        self.input = source.to_owned();
    }
}
