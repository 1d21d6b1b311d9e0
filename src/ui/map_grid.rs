//! The workspace map's grid and its drawing, shared by the map pane and the A/B pane: its
//! range and cells, the classes' colours, and the axes, colour bar and legend beside a map.
//! What each cell is (its class, κ, the percentile a scale saturates at) is the core's
//! (`prsviz_core::map`).

use eframe::egui::{self, Color32, Rect, Stroke};

use super::panels::srgb;
use prsviz_core::map::CellClass;
use prsviz_core::model::Mechanism;
use prsviz_render::overlay::tick_labels;
use prsviz_render::{IciColormap, palette};

/// The map's range: ±60° in α and β, the range of the pose sliders.
pub const MAP_HALF_DEG: f64 = 60.0;
/// Cells on each side: one a degree.
pub const MAP_CELLS: usize = 121;
/// Cells on each side of the crosstalk map: one every 2° (its cell costs about 28 µs, the
/// ICI's about 0.1 µs; at 2° the map takes about 0.1 s in a release build).
pub const CROSSTALK_CELLS: usize = 61;

/// The classes' colours (the palette's, as the figures draw them).
pub const UNREACHABLE: Color32 = srgb(palette::UNREACHABLE);
pub const SINGULAR: Color32 = srgb(palette::NEAR_SINGULAR);
pub const BEYOND: Color32 = srgb(palette::BEYOND);
pub const NOT_DOMINANT: Color32 = srgb(palette::NOT_DOMINANT);
pub const JOINT_LIMIT: Color32 = srgb(palette::JOINT_LIMIT);
pub const INTERFERENCE: Color32 = srgb(palette::INTERFERENCE);
pub const DRIVE_FORCE: Color32 = srgb(palette::DRIVE_FORCE);

/// A cell's colour: its class's, or its ICI's on `colormap`.
pub fn colour(class: CellClass, colormap: &IciColormap) -> Color32 {
    srgb(palette::cell_srgb8(class, colormap))
}

/// The α (or β) in degrees of cell `k` of the map's axis.
pub fn cell_deg(k: usize) -> f64 {
    -MAP_HALF_DEG + k as f64 * 2.0 * MAP_HALF_DEG / (MAP_CELLS - 1) as f64
}

/// α ticks below the map, β ticks to its left, every 30°.
pub fn axes(painter: &egui::Painter, rect: Rect, ink: Color32) {
    let font = egui::FontId::proportional(11.0);
    for v in [-60, -30, 0, 30, 60] {
        let u = (v as f64 + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG);
        let x = rect.left() + u as f32 * rect.width();
        painter.line_segment(
            [
                egui::pos2(x, rect.bottom()),
                egui::pos2(x, rect.bottom() + 3.0),
            ],
            Stroke::new(1.0, ink),
        );
        painter.text(
            egui::pos2(x, rect.bottom() + 4.0),
            egui::Align2::CENTER_TOP,
            v.to_string(),
            font.clone(),
            ink,
        );
        let y = rect.bottom() - u as f32 * rect.height();
        painter.line_segment(
            [egui::pos2(rect.left() - 3.0, y), egui::pos2(rect.left(), y)],
            Stroke::new(1.0, ink),
        );
        painter.text(
            egui::pos2(rect.left() - 5.0, y),
            egui::Align2::RIGHT_CENTER,
            v.to_string(),
            font.clone(),
            ink,
        );
    }
    painter.text(
        egui::pos2(rect.right() + 14.0, rect.bottom() + 4.0),
        egui::Align2::LEFT_TOP,
        "α (°)",
        font.clone(),
        ink,
    );
    painter.text(
        egui::pos2(rect.left() - 5.0, rect.top() + 0.125 * rect.height()),
        egui::Align2::RIGHT_CENTER,
        "β (°)",
        font,
        ink,
    );
}

/// A colour bar right of a map's square, `colour(u)` from u = 1 at its top to 0 at its bottom;
/// returns where it is.
pub fn colour_bar(painter: &egui::Painter, rect: Rect, colour: impl Fn(f64) -> Color32) -> Rect {
    colour_bar_of(painter, rect, 0.55 * rect.height(), colour)
}

/// [`colour_bar`] of a given height (points).
fn colour_bar_of(
    painter: &egui::Painter,
    rect: Rect,
    height: f32,
    colour: impl Fn(f64) -> Color32,
) -> Rect {
    let bar = Rect::from_min_size(
        rect.right_top() + egui::vec2(14.0, 0.0),
        egui::vec2(10.0, height),
    );
    let steps = 48;
    for k in 0..steps {
        let u = 1.0 - k as f64 / (steps - 1) as f64;
        let y0 = bar.top() + bar.height() * k as f32 / steps as f32;
        painter.rect_filled(
            Rect::from_min_max(
                egui::pos2(bar.left(), y0),
                egui::pos2(bar.right(), y0 + bar.height() / steps as f32 + 0.5),
            ),
            0.0,
            colour(u),
        );
    }
    bar
}

/// The classes a built machine's limits add to a map of `mechs` (docs/real-machine.md): those
/// that some of them set, in [`PoseClass`]'s order.
///
/// [`PoseClass`]: prsviz_core::model::PoseClass
pub fn limit_entries<'a>(
    mechs: impl IntoIterator<Item = &'a Mechanism>,
) -> Vec<(Color32, &'static str)> {
    let (mut joints, mut parts, mut force) = (false, false, false);
    for m in mechs {
        joints |= !m.joints.is_none();
        parts |= m.shapes.is_some();
        force |= m.drives.force_max_n.is_some();
    }
    [
        (joints, JOINT_LIMIT, "joint limit"),
        (parts, INTERFERENCE, "parts meet"),
        (force, DRIVE_FORCE, "drive force"),
    ]
    .into_iter()
    .filter(|e| e.0)
    .map(|(_, c, n)| (c, n))
    .collect()
}

/// The colour scale (the 3D view's) and the failure colours, right of the map, with `real`'s
/// (the classes of a built machine's limits: [`limit_entries`]).
pub fn legend(
    painter: &egui::Painter,
    rect: Rect,
    colormap: &IciColormap,
    ink: Color32,
    real: &[(Color32, &'static str)],
) {
    let font = egui::FontId::proportional(11.0);
    let entries: Vec<(Color32, &str)> = [
        (NOT_DOMINANT, "M_i ≤ 0"),
        (SINGULAR, "J near-singular"),
        (BEYOND, "beyond det J = 0"),
    ]
    .iter()
    .chain(real.iter())
    .chain(&[(UNREACHABLE, "unreachable")])
    .copied()
    .collect();
    // The bar gives way to the entries below it, so that they end with the map (a small map at
    // 1024×640 has room for both only so), but keeps a third of the map's height.
    // The entries close up (13 points apart, down to 10 in a smaller font) before the bar
    // shrinks below a quarter of the map: a built machine's three more fit a small map too.
    let n = entries.len() as f32;
    let least_bar = 0.25 * rect.height();
    let step = ((rect.height() - 8.0 - least_bar) / n).clamp(10.0, 13.0);
    let entry_font = egui::FontId::proportional(if step < 12.0 { 10.0 } else { 11.0 });
    let below = 8.0 + step * n;
    let height = (rect.height() - below).clamp(least_bar, 0.55 * rect.height());
    let bar = colour_bar_of(painter, rect, height, |u| {
        let [r, g, b] = colormap.srgb8(colormap.min + u * (colormap.max - colormap.min));
        Color32::from_rgb(r, g, b)
    });
    // Labels 16 points apart at least: every second one, or every third on a short bar.
    let every = if bar.height() < 64.0 { 3 } else { 2 };
    for (v, label) in tick_labels(colormap.min, colormap.max)
        .into_iter()
        .step_by(every)
    {
        let y = bar.bottom() - colormap.unit(v) as f32 * bar.height();
        painter.text(
            egui::pos2(bar.right() + 3.0, y),
            egui::Align2::LEFT_CENTER,
            label,
            font.clone(),
            ink,
        );
    }
    let mut y = bar.bottom() + 8.0;
    for (c, text) in entries {
        painter.rect_filled(
            Rect::from_min_size(egui::pos2(bar.left(), y), egui::vec2(10.0, 9.0)),
            1.0,
            c,
        );
        painter.text(
            egui::pos2(bar.right() + 3.0, y + 4.5),
            egui::Align2::LEFT_CENTER,
            text,
            entry_font.clone(),
            ink,
        );
        y += step;
    }
}
