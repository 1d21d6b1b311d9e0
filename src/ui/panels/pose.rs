//! The pose: α, β and z sliders that stop at the workspace edge, and the camera's preset views.

use eframe::egui;

use crate::model::Pose;
use crate::render::Camera;
use crate::ui::session::Session;

/// (label, azimuth, elevation): the default three-quarter view, leg 1 in front, from the side,
/// from above.
pub const VIEWS: [(&str, f32, f32); 4] = [
    ("reset (R)", 75.0, 24.0),
    ("front", 90.0, 8.0),
    ("side", 0.0, 8.0),
    ("top", 90.0, 89.0),
];

/// The α/β/z sliders (degrees and millimetres on screen, radians and metres inside).
pub fn ui(ui: &mut egui::Ui, session: &mut Session) {
    let playing = session.is_playing();
    ui.add_enabled_ui(!playing, |ui| {
        let pose = session.pose();
        let mut a = pose.alpha_rad.to_degrees();
        let mut b = pose.beta_rad.to_degrees();
        let mut z = pose.z_m * 1e3;
        let z0 = session.mechanism().geometry.home_z_m * 1e3;
        let ra = ui.add(
            egui::Slider::new(&mut a, -60.0..=60.0)
                .text("α (°)")
                .max_decimals(3),
        );
        let rb = ui.add(
            egui::Slider::new(&mut b, -60.0..=60.0)
                .text("β (°)")
                .max_decimals(3),
        );
        let rz = ui.add(
            egui::Slider::new(&mut z, (z0 - 40.0)..=(z0 + 40.0))
                .text("z (mm)")
                .max_decimals(3),
        );
        if ra.changed() || rb.changed() || rz.changed() {
            session.move_to(Pose::new(a.to_radians(), b.to_radians(), z * 1e-3));
        }
        if ui.button("home pose").clicked() {
            let home = session.home();
            session.move_to(home);
        }
    });
    if let Some(l) = session.limit() {
        ui.colored_label(super::WARNING, l);
    }
    ui.horizontal(|ui| {
        ui.label("view");
        for (name, az, el) in VIEWS {
            if ui.button(name).clicked() {
                session.state.camera = Camera {
                    azimuth_deg: az,
                    elevation_deg: el,
                    ..Camera::default()
                };
            }
        }
    });
}
