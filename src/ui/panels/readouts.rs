//! Every number about the current pose, from the view model: each leg's h, ICI, M_i and forces,
//! the parasitic motion, det J and M_g. Rows never come and go: a value that does not apply
//! shows a dash.

use eframe::egui::{self, RichText};

use super::{WARNING, leg_colour};
use crate::ui::session::Session;

/// One sentence on each quantity, for the tooltips.
pub const ICI_HELP: &str = "Inertia coupling index, 1 − exp(−δ): how much of the leg's \
    joint-space inertia couples to the other legs (0 none, towards 1 strong).";
pub const DOMINANCE_HELP: &str = "Diagonal dominance M_i = |M_g(i,i)| − Σ|M_g(i,j)|: the ICI is \
    meaningful only where it is positive.";
pub const DET_J_HELP: &str = "Determinant of the Jacobian J = ∂h/∂(α, β, z): zero at a \
    singularity, where the platform can move with the actuators locked.";
pub const WARNING_HELP: &str = "The ICI is not meaningful where J is near-singular, beyond its \
    singularity (det J of the other sign from home), or where M_i ≤ 0.";

pub fn ui(ui: &mut egui::Ui, session: &Session) {
    let view = session.view();
    let analysis = view.analysis.as_ref();
    let dash = || "—".to_owned();
    // Each value in at most 8 characters (its column's width in the monospace font): fixed to
    // the quantity's decimals, or in exponent form where it is too large or too small for them
    // (M_i ≈ 1e26 kg at a singularity).
    let legs = |f: &dyn Fn(usize) -> Option<f64>, digits: usize| -> [String; 3] {
        std::array::from_fn(|i| f(i).map_or_else(dash, |x| prsviz_core::human::fit(x, digits, 8)))
    };
    // Four columns in the panel's fixed width: the names, and each leg's value right-aligned.
    let value_width = 64.0;
    egui::Grid::new("legs")
        .striped(true)
        .num_columns(4)
        .spacing([6.0, 3.0])
        .min_col_width(value_width)
        .max_col_width(104.0)
        .show(ui, |ui| {
            ui.label("");
            for i in 0..3 {
                ui.allocate_ui_with_layout(
                    egui::vec2(value_width, 16.0),
                    egui::Layout::right_to_left(egui::Align::Center),
                    |ui| ui.colored_label(leg_colour(i), format!("leg {}", i + 1)),
                );
            }
            ui.end_row();
            let row = |ui: &mut egui::Ui, name: &str, help: &str, v: [String; 3]| {
                ui.label(name).on_hover_text(help);
                for x in v {
                    ui.allocate_ui_with_layout(
                        egui::vec2(value_width, 16.0),
                        egui::Layout::right_to_left(egui::Align::Center),
                        |ui| ui.monospace(x),
                    );
                }
                ui.end_row();
            };
            let k = view.kinematics.as_ref().ok();
            row(
                ui,
                "h (mm)",
                "Slider height on its rail",
                legs(&|i| k.map(|k| k.legs[i].slider_height_m * 1e3), 3),
            );
            row(
                ui,
                "ICI",
                ICI_HELP,
                legs(&|i| analysis.map(|a| a.coupling.ici[i]), 4),
            );
            row(
                ui,
                "M_i (kg)",
                DOMINANCE_HELP,
                legs(&|i| analysis.map(|a| a.coupling.dominance_kg[i]), 5),
            );
            row(
                ui,
                "τ static (N)",
                "The force each actuator holds at rest here (gravity alone)",
                legs(&|i| analysis.map(|a| a.joint_gravity[i]), 4),
            );
            row(
                ui,
                "τ dynamic (N)",
                "The force each actuator exerts along the trajectory at this instant",
                legs(&|i| view.dynamic_forces_n.map(|d| d[i]), 4),
            );
        });
    let text = match analysis {
        Some(a) => {
            let p = &a.kinematics.platform;
            format!(
                "x={} mm  y={} mm  γ={}°\ndet J = {:.6e} m²",
                signed(p.x_m * 1e3, 3),
                signed(p.y_m * 1e3, 3),
                signed(p.gamma_rad().to_degrees(), 3),
                a.coupling.det_j
            )
        }
        None => "x, y, γ: —\ndet J: —".to_owned(),
    };
    ui.label(RichText::new(text).monospace())
        .on_hover_text(DET_J_HELP);
    // One line, always there: valid, or the first warning with the rest on hover.
    match view.warnings.as_slice() {
        [] => ui.label("✔ ICI valid: J regular and M_i > 0 for every leg"),
        [only] => ui
            .add(egui::Label::new(RichText::new(format!("⚠ {only}")).color(WARNING)).truncate())
            .on_hover_text(format!("{only}\n\n{WARNING_HELP}")),
        [first, rest @ ..] => ui
            .add(
                egui::Label::new(
                    RichText::new(format!("⚠ {} (+{} more)", first, rest.len())).color(WARNING),
                )
                .truncate(),
            )
            .on_hover_text(format!("{}\n\n{WARNING_HELP}", view.warnings.join("\n"))),
    };
}

/// `x` with `digits` decimals; a value that rounds to zero shows as `0.000…`, never `-0.000…`.
pub fn unsigned_zero(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => s,
    }
}

/// As [`unsigned_zero`] with a sign: `+0.0000` for every zero.
fn signed(x: f64, digits: usize) -> String {
    let s = unsigned_zero(x, digits);
    if s.starts_with('-') {
        s
    } else {
        format!("+{s}")
    }
}

/// M_g = J⁻ᵀ M J⁻¹, in its own (collapsible) section.
pub fn joint_mass(ui: &mut egui::Ui, session: &Session) {
    let Some(a) = &session.view().analysis else {
        ui.label("—");
        return;
    };
    egui::Grid::new("mg").num_columns(3).show(ui, |ui| {
        for i in 0..3 {
            for j in 0..3 {
                let x = a.joint_mass[(i, j)];
                let text = prsviz_core::human::fit(x, 5, 10);
                let text = if text.starts_with('-') {
                    text
                } else {
                    format!("+{text}")
                };
                ui.monospace(format!("{text:>11}"));
            }
            ui.end_row();
        }
    });
}
