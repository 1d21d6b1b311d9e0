//! The mechanism: a preset or a file, chosen in one selector; files load by path, reload after
//! an edit, join the selector and are remembered.

use eframe::egui;

use crate::ui::format::short;

use super::{WARNING, file_field};
use crate::ui::session::{MechanismSource, Session};
use prsviz_core::model::mechanism::PRESETS;

/// The mechanism selector and file field, with the last load's error beside them.
#[derive(Default)]
pub struct MechanismPanel {
    path: String,
    error: Option<String>,
}

impl MechanismPanel {
    /// Shows `path` in the file field (the file the window opened with).
    pub fn show_path(&mut self, path: &str) {
        self.path = path.to_owned();
    }

    /// Records the outcome of a load the window made (at start-up): a refusal is told as
    /// every refusal is (beside the field, over the view and in the Log).
    pub fn loaded(&mut self, session: &mut Session, outcome: Result<(), String>) {
        self.error = None;
        if let Err(e) = outcome {
            self.refuse(session, e);
        }
    }

    /// A load refused: the reason beside the field, and in the Log whole.
    fn refuse(&mut self, session: &mut Session, why: String) {
        session.refuse("mechanism", why.clone());
        self.error = Some(why);
    }

    fn draw(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        let current = session
            .mechanism_source()
            .cloned()
            .unwrap_or_else(|| MechanismSource::Preset(PRESETS[0].0.into()));
        let mut chosen = None;
        egui::ComboBox::from_label("mechanism")
            .selected_text(match &current {
                MechanismSource::Preset(name) => name.clone(),
                MechanismSource::Design { .. } => short(&session.mechanism().name),
                other => short(&format!("{} — {}", other.label(), session.mechanism().name)),
            })
            .width(ui.available_width() - 86.0)
            .show_ui(ui, |ui| {
                for (name, text) in PRESETS {
                    let source = MechanismSource::Preset((*name).into());
                    let description = prsviz_core::model::Mechanism::from_toml_str(text, name)
                        .map(|m| m.description)
                        .unwrap_or_default();
                    if ui
                        .selectable_label(current == source, *name)
                        .on_hover_text(description)
                        .clicked()
                    {
                        chosen = Some(source);
                    }
                }
                for path in session.mechanism_files() {
                    let source = MechanismSource::File(path.clone());
                    if ui
                        .selectable_label(current == source, source.label())
                        .on_hover_text(path)
                        .clicked()
                    {
                        chosen = Some(source);
                    }
                }
            });
        let field = file_field(ui, &mut self.path, "mechanism.toml", "mechanism file");
        if field.load {
            // Kept by its absolute path: the next run loads the same file from any folder.
            let typed = self.path.trim();
            let path = std::path::absolute(typed).unwrap_or_else(|_| typed.into());
            chosen = Some(MechanismSource::File(path.display().to_string()));
        }
        if field.reload {
            match session.mechanism_source() {
                Some(source @ MechanismSource::File(_)) => chosen = Some(source.clone()),
                _ => self.refuse(
                    session,
                    "no mechanism file is loaded: nothing to reload".into(),
                ),
            }
        }
        if let Some(source) = chosen {
            let file = match &source {
                MechanismSource::File(path) => Some(path.clone()),
                _ => None,
            };
            self.error = None;
            if let Err(e) = session.load_mechanism(source) {
                self.refuse(session, format!("{e}; nothing was loaded"));
            }
            // The field shows what is loaded: the file, or nothing for a preset (the selector
            // names it). A file that failed to load stays in the field, to fix.
            match (file, &self.error) {
                (Some(path), _) => self.path = path,
                (None, None) => self.path.clear(),
                (None, Some(_)) => {}
            }
        }
        // One line always, so that nothing below moves when an error comes or goes (the whole
        // on hover, and in the log).
        match &self.error {
            Some(e) => {
                ui.add(
                    egui::Label::new(egui::RichText::new(format!("⚠ {e}")).color(WARNING))
                        .truncate()
                        .show_tooltip_when_elided(false),
                )
                .on_hover_text(e.as_str());
            }
            None => {
                ui.label(" ");
            }
        }
    }
}

impl crate::ui::context::Panel for MechanismPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        self.draw(ui, cx.session);
    }
}
