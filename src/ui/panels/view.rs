//! The view's settings: preset camera views, orthographic projection, the theme, and the two
//! kinds of picture (the whole window; the headless still of this view).

use eframe::egui;

use crate::ui::session::Session;
use crate::ui::state::Theme;
use prsviz_render::Camera;

/// (label, azimuth, elevation): the default three-quarter view, leg 1 in front, from the side,
/// from above.
pub const VIEWS: [(&str, f32, f32); 4] = [
    ("reset (R)", 75.0, 24.0),
    ("front", 90.0, 8.0),
    ("side", 0.0, 8.0),
    ("top", 90.0, 89.0),
];

/// What the view panel asks the window to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewAction {
    /// Save the whole window as it is on screen (`S`).
    WindowShot,
    /// Write the headless still of this view, with the window's camera.
    RenderStill,
}

pub fn ui(ui: &mut egui::Ui, session: &mut Session) -> Option<ViewAction> {
    ui.horizontal_wrapped(|ui| {
        for (name, az, el) in VIEWS {
            if ui.button(name).clicked() {
                let orthographic = session.state.camera.orthographic;
                session.state.camera = Camera {
                    azimuth_deg: az,
                    elevation_deg: el,
                    orthographic,
                    ..Camera::default()
                };
            }
        }
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut session.state.camera.orthographic, "orthographic (O)")
            .on_hover_text("Parallel projection: sizes do not shrink with distance");
        ui.separator();
        ui.selectable_value(&mut session.state.theme, Theme::Dark, "dark");
        ui.selectable_value(&mut session.state.theme, Theme::Light, "light");
    });
    let mut action = None;
    ui.horizontal(|ui| {
        if ui
            .button("save window (S)")
            .on_hover_text("A PNG of the whole window as it is on screen, in the current folder")
            .clicked()
        {
            action = Some(ViewAction::WindowShot);
        }
        if ui
            .button("render this view")
            .on_hover_text(
                "The headless 1280×720 still of this pose with this camera, and the `prsviz \
                 render` command that makes it again",
            )
            .clicked()
        {
            action = Some(ViewAction::RenderStill);
        }
    });
    action
}
