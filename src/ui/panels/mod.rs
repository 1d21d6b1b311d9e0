//! One type per panel, each in its own file with its own state, drawn through the one
//! [`super::context::Panel`] signature: it reads the session and the window's settings from its
//! [`super::context::PanelContext`], changes the model through the session's methods, and asks
//! for the rest (a setting, a pane, a picture) by an action the app applies after the frame.
//! Panels share the modules beside them (`format`, `map_grid`, `terms`, `workers`), not each
//! other.

pub mod compare;
pub mod design;
pub mod help;
pub mod map;
pub mod mechanism;
pub mod playback;
pub mod plots;
pub mod pose;
pub mod readouts;
pub mod simulate;
pub mod view;
pub mod view_3d;

use eframe::egui::{self, Color32};

/// Leg i's colour (0-based): the same in every plot, readout and mark.
pub fn leg_colour(i: usize) -> Color32 {
    srgb(prsviz_render::palette::LEGS[i])
}

/// A palette colour for egui.
pub const fn srgb(c: prsviz_render::palette::Srgb8) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

/// The colour of warnings and errors.
pub const WARNING: Color32 = srgb(prsviz_render::palette::WARNING);

/// What a file field asked for this frame.
pub struct FileField {
    /// Load what the field names (the button, or Enter in the field).
    pub load: bool,
    /// Load the current file again (after an edit).
    pub reload: bool,
}

/// A path field with `load` and `reload` buttons; Enter in the field loads.
pub fn file_field(ui: &mut egui::Ui, path: &mut String, hint: &str, what: &str) -> FileField {
    ui.horizontal(|ui| {
        let buttons = 2.0 * 62.0;
        let edit = ui.add(
            egui::TextEdit::singleline(path)
                .hint_text(hint)
                .desired_width((ui.available_width() - buttons).max(60.0)),
        );
        let entered = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        let load = ui
            .button("load")
            .on_hover_text(format!(
                "Load the {what} named in the field (or press Enter)"
            ))
            .clicked();
        let reload = ui
            .button("reload")
            .on_hover_text(format!("Load the current {what} again, after editing it"))
            .clicked();
        FileField {
            load: load || entered,
            reload,
        }
    })
    .inner
}
