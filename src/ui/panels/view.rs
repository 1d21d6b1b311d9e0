//! The view's settings: preset camera views, orthographic projection, the theme, and the two
//! kinds of picture (the whole window; the headless still of this view).

use eframe::egui;

use crate::ui::context::{Action, Panel, PanelContext};
use crate::ui::state::{Settings, Theme};
use prsviz_render::Camera;

/// (label, azimuth, elevation): the default three-quarter view, leg 1 in front, from the side,
/// from above.
pub const VIEWS: [(&str, f32, f32); 4] = [
    ("reset (R)", 75.0, 24.0),
    ("front", 90.0, 8.0),
    ("side", 0.0, 8.0),
    ("top", 90.0, 89.0),
];

/// The View tab's own state: the folder field as typed, and why the last one was refused.
#[derive(Default)]
pub struct ViewPanel {
    folder: Option<String>,
    error: Option<String>,
}

impl ViewPanel {
    /// Checks the folder pictures are to go to, as the field does: it must be an existing
    /// folder; a relative one is taken from the folder in force (`settings`'). Returns it,
    /// absolute, for the app to set; on an error `None`, and the error says why.
    pub fn set_folder(&mut self, settings: &Settings, typed: &str) -> Option<String> {
        let path = std::path::Path::new(typed.trim());
        let absolute = if path.is_absolute() {
            path.to_path_buf()
        } else {
            settings.output_dir().join(path)
        };
        match std::fs::metadata(&absolute) {
            Ok(m) if m.is_dir() => {
                let shown = absolute.display().to_string();
                self.folder = Some(shown.clone());
                self.error = None;
                return Some(shown);
            }
            Ok(_) => self.error = Some(format!("{} is not a folder", absolute.display())),
            Err(e) => self.error = Some(format!("{}: {e}", absolute.display())),
        }
        None
    }

    /// Why the last folder was refused.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

impl Panel for ViewPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        controls(ui, cx);
        // The folder the pictures go to, absolute, and a field to change it; the line under it
        // is always there (the error, or what the folder is for), so nothing moves.
        let mut typed = self
            .folder
            .clone()
            .unwrap_or_else(|| cx.settings.output_dir().display().to_string());
        ui.horizontal(|ui| {
            ui.label("pictures to");
            let edit = ui.add(
                egui::TextEdit::singleline(&mut typed)
                    .desired_width(ui.available_width() - 8.0)
                    .hint_text("a folder"),
            );
            if edit.changed() {
                self.folder = Some(typed.clone());
            }
            if edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                match self.set_folder(cx.settings, &typed) {
                    Some(folder) => cx.act(Action::SetOutputDir(folder)),
                    None => {
                        let why = self.error.clone().unwrap_or_default();
                        cx.session
                            .refuse("pictures folder", format!("{why}; the folder stays"));
                    }
                }
            }
            edit.on_hover_text(
                "The folder `save window` and `render this view` write to (Enter sets it)",
            );
        });
        match &self.error {
            Some(e) => ui.colored_label(super::WARNING, format!("{e}; the folder stays")),
            None => {
                ui.label(egui::RichText::new("files are named by the time they were made").weak())
            }
        };
    }
}

fn controls(ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
    let camera = cx.settings.camera;
    ui.horizontal_wrapped(|ui| {
        for (name, az, el) in VIEWS {
            if ui.button(name).clicked() {
                cx.act(Action::SetCamera(Camera {
                    azimuth_deg: az,
                    elevation_deg: el,
                    orthographic: camera.orthographic,
                    ..Camera::default()
                }));
            }
        }
    });
    ui.horizontal(|ui| {
        let mut orthographic = camera.orthographic;
        if ui
            .checkbox(&mut orthographic, "orthographic (O)")
            .on_hover_text("Parallel projection: sizes do not shrink with distance")
            .changed()
        {
            cx.act(Action::SetCamera(Camera {
                orthographic,
                ..camera
            }));
        }
        ui.separator();
        let mut theme = cx.settings.theme;
        let dark = ui.selectable_value(&mut theme, Theme::Dark, "dark");
        let light = ui.selectable_value(&mut theme, Theme::Light, "light");
        if dark.changed() || light.changed() {
            cx.act(Action::SetTheme(theme));
        }
    });
    ui.horizontal(|ui| {
        if ui
            .button("save window (S)")
            .on_hover_text("A PNG of the whole window as it is on screen, in the folder below")
            .clicked()
        {
            cx.act(Action::WindowShot);
        }
        if ui
            .button("render this view")
            .on_hover_text(
                "The headless 1280×720 still of this pose with this camera, and the `prsviz \
                 render` command that makes it again",
            )
            .clicked()
        {
            cx.act(Action::RenderStill);
        }
    });
}
