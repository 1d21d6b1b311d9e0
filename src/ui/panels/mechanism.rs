//! The mechanism: a preset, or a file.

use eframe::egui;

use crate::model::Mechanism;
use crate::model::mechanism::PRESETS;
use crate::ui::session::Session;

/// The mechanism selector and file field.
#[derive(Default)]
pub struct MechanismPanel {
    path: String,
}

impl MechanismPanel {
    pub fn ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        ui.horizontal(|ui| {
            let mut chosen = None;
            let current = session.mechanism().name.clone();
            egui::ComboBox::from_label("mechanism")
                .selected_text(current.clone())
                .show_ui(ui, |ui| {
                    for (name, _) in PRESETS {
                        if ui.selectable_label(current == *name, *name).clicked() {
                            chosen = Some(*name);
                        }
                    }
                });
            if let Some(name) = chosen
                && let Ok(m) = Mechanism::preset(name)
            {
                session.set_mechanism(m);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.path).hint_text("mechanism.toml"));
            if ui.button("load").clicked() {
                match Mechanism::from_file(std::path::Path::new(&self.path)) {
                    Ok(m) => session.set_mechanism(m),
                    Err(e) => session.status = e.to_string(),
                }
            }
        });
    }
}
