//! The pose: α, β and z sliders that stop at the workspace edge and at the singularity of J,
//! with the reason kept in view until the pose changes.

use eframe::egui;

use crate::ui::context::{Panel, PanelContext};
use crate::ui::session::Session;
use prsviz_core::model::Pose;

use crate::ui::format::unsigned_zero;

/// The α/β/z sliders (degrees and millimetres on screen, radians and metres inside).
pub struct PosePanel;

impl Panel for PosePanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        sliders(ui, cx.session);
    }
}

fn sliders(ui: &mut egui::Ui, session: &mut Session) {
    let playing = session.pose_locked();
    ui.add_enabled_ui(!playing, |ui| {
        let pose = session.pose();
        let mut a = pose.alpha_rad.to_degrees();
        let mut b = pose.beta_rad.to_degrees();
        let mut z = pose.z_m * 1e3;
        let z0 = session.mechanism().geometry.home_z_m * 1e3;
        fn slider<'a>(
            value: &'a mut f64,
            range: std::ops::RangeInclusive<f64>,
            text: &str,
        ) -> egui::Slider<'a> {
            egui::Slider::new(value, range)
                // Existing values stay as they are: clamping or rounding them would report a
                // change (and move the pose, or pause playback) without any input.
                .clamping(egui::SliderClamping::Edits)
                .text(text)
                .max_decimals(3)
                .custom_formatter(|v, _| unsigned_zero(v, 3))
        }
        let ra = ui
            .add(slider(&mut a, -60.0..=60.0, "α (°)"))
            .on_hover_text("Tilt about X");
        let rb = ui
            .add(slider(&mut b, -60.0..=60.0, "β (°)"))
            .on_hover_text("Tilt about Y");
        // The home button on z's row, at the panel's right edge: the rows keep their heights.
        let (rz, home) = ui
            .horizontal(|ui| {
                let rz = ui
                    .add(slider(&mut z, (z0 - 40.0)..=(z0 + 40.0), "z (mm)"))
                    .on_hover_text("Platform height");
                let home = ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    ui.button("home pose")
                        .on_hover_text("α = β = 0 at the mechanism's home height")
                        .clicked()
                });
                (rz, home.inner)
            })
            .inner;
        // A field hands back its shown value (three decimals) when it loses focus: only a value
        // that differs from what was shown moves the pose, so rounding never does (it would
        // also clear the edge message).
        let shown = |x: f64| (x * 1e3).round();
        let moved = |changed: bool, new: f64, old: f64| changed && shown(new) != shown(old);
        let target = Pose::new(
            if moved(ra.changed(), a, pose.alpha_rad.to_degrees()) {
                a.to_radians()
            } else {
                pose.alpha_rad
            },
            if moved(rb.changed(), b, pose.beta_rad.to_degrees()) {
                b.to_radians()
            } else {
                pose.beta_rad
            },
            if moved(rz.changed(), z, pose.z_m * 1e3) {
                z * 1e-3
            } else {
                pose.z_m
            },
        );
        session.move_to(target);
        if home {
            let home = session.home();
            session.move_to(home);
        }
    });
    // Three lines of body text are kept for the reason a move stopped, shown or not, so nothing
    // below moves (body size: legible, as every message).
    let height = 3.0 * ui.text_style_height(&egui::TextStyle::Body) + 6.0;
    let width = ui.available_width();
    ui.allocate_ui(egui::vec2(width, height), |ui| {
        ui.set_min_size(egui::vec2(width, height));
        if let Some(l) = session.limit() {
            ui.add(egui::Label::new(egui::RichText::new(l).color(super::WARNING)).wrap());
        }
    });
}
