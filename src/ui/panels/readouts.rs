//! Every number about the current pose, from the view model: parasitic motion, det J, each
//! leg's h, ICI, M_i and forces, M_g, and the warnings.

use eframe::egui;

use super::{WARNING, leg_colour};
use crate::human::Num;
use crate::render::IciColormap;
use crate::ui::session::Session;

pub fn ui(ui: &mut egui::Ui, session: &Session, colormap: &IciColormap) {
    let view = session.view();
    let Some(a) = &view.analysis else {
        for w in &view.warnings {
            ui.colored_label(WARNING, format!("⚠ {w}"));
        }
        return;
    };
    let k = &a.kinematics;
    let c = &a.coupling;
    // Only while playing: the forces of the trajectory's motion at this instant.
    let dynamic = view.dynamic_forces_n.filter(|_| session.is_playing());
    ui.label(format!(
        "x = {:.4} mm   y = {:.4} mm   γ = {:.4}°",
        k.platform.x_m * 1e3 + 0.0,
        k.platform.y_m * 1e3 + 0.0,
        k.platform.gamma_rad.to_degrees() + 0.0
    ));
    ui.label(format!("det J = {:.6e} m²", c.det_j));
    egui::Grid::new("legs").striped(true).show(ui, |ui| {
        ui.label("");
        for i in 0..3 {
            ui.colored_label(leg_colour(i), format!("leg {}", i + 1));
        }
        ui.end_row();
        let row = |ui: &mut egui::Ui, name: &str, v: [f64; 3], digits: usize| {
            ui.label(name);
            for x in v {
                ui.monospace(format!("{x:.digits$}"));
            }
            ui.end_row();
        };
        row(ui, "h (mm)", k.legs.map(|l| l.slider_height_m * 1e3), 3);
        row(ui, "ICI", c.ici, 4);
        row(ui, "M_i (kg)", c.dominance_kg, 5);
        let tau = a.joint_gravity;
        row(ui, "τ static (N)", [tau.x, tau.y, tau.z], 4);
        if let Some(d) = dynamic {
            row(ui, "τ dynamic (N)", [d.x, d.y, d.z], 4);
        }
    });
    ui.label("M_g = J⁻ᵀ M J⁻¹ (kg)");
    egui::Grid::new("mg").show(ui, |ui| {
        for i in 0..3 {
            for j in 0..3 {
                ui.monospace(format!("{:+.5}", a.joint_mass[(i, j)]));
            }
            ui.end_row();
        }
    });
    for w in &view.warnings {
        ui.colored_label(WARNING, format!("⚠ {w}"));
    }
    ui.label(format!(
        "Link and slider colours: each leg's ICI on the viridis scale ({} to {}).",
        Num(colormap.min),
        Num(colormap.max)
    ));
}
