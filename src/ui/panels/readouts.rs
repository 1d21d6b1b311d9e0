//! Every number about the current pose, from the view model: each leg's h, ICI, M_i and forces,
//! the parasitic motion, det J and M_g. Rows never come and go: a value that does not apply
//! shows a dash.

use eframe::egui::{self, RichText};

use super::{WARNING, leg_colour};
use crate::ui::context::{Panel, PanelContext};
use crate::ui::format::signed;
use crate::ui::session::Session;
use crate::ui::terms::{DET_J_HELP, DOMINANCE_HELP, ICI_HELP, WARNING_HELP};

/// Every number about the current pose (the inspector's Readouts).
pub struct ReadoutsPanel;

impl Panel for ReadoutsPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        readouts(ui, cx.session);
    }
}

/// M_g = J⁻ᵀ M J⁻¹, in its own (collapsible) section.
pub struct JointMassPanel;

impl Panel for JointMassPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        joint_mass(ui, cx.session);
    }
}

fn readouts(ui: &mut egui::Ui, session: &Session) {
    let view = session.view();
    let analysis = view.analysis.as_ref();
    let dash = || "—".to_owned();
    // Each value in at most 8 characters (its column's width in the monospace font): fixed to
    // the quantity's decimals, or in exponent form where it is too large or too small for them
    // (M_i ≈ 1e26 kg at a singularity).
    let legs = |f: &dyn Fn(usize) -> Option<f64>, digits: usize| -> [String; 3] {
        std::array::from_fn(|i| f(i).map_or_else(dash, |x| prsviz_core::human::fit(x, digits, 8)))
    };
    legs_grid(ui, "legs", |ui| {
        ui.label("");
        for i in 0..3 {
            value_cell(
                ui,
                RichText::new(format!("leg {}", i + 1)).color(leg_colour(i)),
            );
        }
        ui.end_row();
        let row = |ui: &mut egui::Ui, name: &str, help: &str, v: [String; 3]| {
            ui.label(name).on_hover_text(help);
            for x in v {
                value_cell(ui, RichText::new(x).monospace());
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
            .add(
                egui::Label::new(RichText::new(format!("⚠ {only}")).color(WARNING))
                    .truncate()
                    .show_tooltip_when_elided(false),
            )
            .on_hover_text(format!("{only}\n\n{WARNING_HELP}")),
        [first, rest @ ..] => ui
            .add(
                egui::Label::new(
                    RichText::new(format!("⚠ {} (+{} more)", first, rest.len())).color(WARNING),
                )
                .truncate()
                .show_tooltip_when_elided(false),
            )
            .on_hover_text(format!("{}\n\n{WARNING_HELP}", view.warnings.join("\n"))),
    };
}

/// A built machine's joints (docs/real-machine.md), in a fold of their own under the readouts
/// (shown only where the mechanism's file sets limits, so it comes with the mechanism, never
/// while it moves): each joint's angle, in the warning colour beyond its limit, the limit on
/// hover.
pub struct JointsPanel;

impl Panel for JointsPanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut PanelContext<'_>) {
        joints(ui, cx.session);
    }
}

fn joints(ui: &mut egui::Ui, session: &Session) {
    let view = session.view();
    let Some(l) = &view.limits else {
        return;
    };
    legs_grid(ui, "joints", |ui| {
        let j = &session.mechanism().joints;
        let beyond = |name: &str, leg: usize| {
            l.violations
                .iter()
                .any(|v| v.name() == format!("{name}{}", leg + 1))
        };
        let marked = |ui: &mut egui::Ui, name: &str, help: String, v: [f64; 3], kind| {
            ui.label(name).on_hover_text(help);
            for (i, x) in v.into_iter().enumerate() {
                // Two decimals always (an angle fits; rounding's 3e-15° reads 0.00).
                let text = RichText::new(crate::ui::format::unsigned_zero(x, 2)).monospace();
                let text = if beyond(kind, i) {
                    text.color(WARNING)
                } else {
                    text
                };
                value_cell(ui, text);
            }
            ui.end_row();
        };
        let limit = |x: Option<f64>| x.map_or_else(|| "none".to_owned(), |v| format!("{v}°"));
        marked(
            ui,
            "spherical (°)",
            format!(
                "Each ball joint's angle from its housing axis; its cone: {}",
                limit(j.spherical_max_deg)
            ),
            l.angles.spherical_deg,
            "spherical",
        );
        marked(
            ui,
            "revolute (°)",
            format!(
                "Each link's angle from its rail, positive leaning inward; its range: {} \
                 to {}",
                limit(j.revolute_min_deg),
                limit(j.revolute_max_deg)
            ),
            l.angles.revolute_deg,
            "revolute",
        );
    });
    // With `[shapes]`: the two parts that come closest, and how close.
    if let Some(c) = l.clearance {
        let (a, b) = c.pair.parts();
        let allowed_mm = 1e3
            * session
                .mechanism()
                .shapes
                .and_then(|f| f.clearance_m)
                .unwrap_or(0.0);
        let text = RichText::new(format!(
            "clearance {} mm, {a} to {b}",
            crate::ui::format::unsigned_zero(1e3 * c.distance_m, 2)
        ));
        let text = if l.interference() {
            text.color(WARNING)
        } else {
            text
        };
        ui.label(text).on_hover_text(format!(
            "The smallest gap between two parts that are not joined (negative: they overlap \
             by so much); the mechanism's [shapes] allows {} mm at least",
            prsviz_core::human::Num(allowed_mm)
        ));
    }
}

/// The width of a leg's value column.
const VALUE_WIDTH: f32 = 64.0;

/// A table of four columns in the panel's fixed width: the names, and each leg's value
/// right-aligned (the readouts' and the joints').
fn legs_grid(ui: &mut egui::Ui, id: &str, rows: impl FnOnce(&mut egui::Ui)) {
    egui::Grid::new(id)
        .striped(true)
        .num_columns(4)
        .spacing([6.0, 3.0])
        .min_col_width(VALUE_WIDTH)
        .max_col_width(104.0)
        .show(ui, rows);
}

/// One leg's value, right-aligned in its column.
fn value_cell(ui: &mut egui::Ui, text: RichText) {
    ui.allocate_ui_with_layout(
        egui::vec2(VALUE_WIDTH, 16.0),
        egui::Layout::right_to_left(egui::Align::Center),
        |ui| ui.label(text),
    );
}

fn joint_mass(ui: &mut egui::Ui, session: &Session) {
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
