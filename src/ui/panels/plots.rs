//! Live plots of the trajectory: ICI, forces and slider heights over time, with a cursor at the
//! current time; a click jumps there.

use eframe::egui::{self, Color32};
use egui_plot::{Line, Plot, PlotPoints, VLine};

use super::leg_colour;
use crate::export::ExportRecord;
use crate::ui::session::Session;

/// One value per leg from a trajectory row.
type LegValues = fn(&ExportRecord) -> [f64; 3];

pub fn ui(ui: &mut egui::Ui, session: &mut Session) {
    let Some(traj) = session.trajectory() else {
        ui.label("Pick a trajectory to see ICI, forces and slider heights over time.");
        return;
    };
    // At most ~240 points a line: the curves are smooth, and every segment is triangles that
    // a software rasteriser (lavapipe) pays for each frame.
    let stride = traj.rows.len().div_ceil(240).max(1);
    let rows: Vec<&ExportRecord> = traj
        .rows
        .iter()
        .step_by(stride)
        .chain(traj.rows.last())
        .collect();
    let now = session.time_secs();
    let width = (ui.available_width() / 3.0 - 8.0).max(100.0);
    let height = ui.available_height().max(80.0);
    let mut jump = None;
    ui.horizontal(|ui| {
        let series: [(&str, LegValues); 3] = [
            ("ICI", |r| [r.ici1, r.ici2, r.ici3]),
            ("τ (N)", |r| [r.tau1, r.tau2, r.tau3]),
            ("h (mm)", |r| [r.h1 * 1e3, r.h2 * 1e3, r.h3 * 1e3]),
        ];
        for (label, f) in series {
            let response = Plot::new(label)
                .width(width)
                .height(height)
                .y_axis_label(label)
                .x_axis_label("t (s)")
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .show_background(false)
                .show(ui, |p| {
                    for i in 0..3 {
                        let pts: PlotPoints<'_> = rows.iter().map(|r| [r.t, f(r)[i]]).collect();
                        p.line(
                            Line::new(format!("leg {}", i + 1), pts)
                                .color(leg_colour(i))
                                .width(2.0),
                        );
                    }
                    p.vline(VLine::new("t", now).color(Color32::from_gray(190)));
                    p.pointer_coordinate()
                });
            if response.response.clicked()
                && let Some(pt) = response.inner
            {
                jump = Some(pt.x);
            }
        }
    });
    if let Some(t) = jump {
        session.seek(t);
    }
}
