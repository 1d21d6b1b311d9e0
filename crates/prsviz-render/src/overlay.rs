//! Text and the colour bar, composited onto a rendered frame on the CPU (headless frames; the
//! window draws the same information with egui).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

use super::scene::IciColormap;

/// The embedded UI font (DejaVu Sans, see `assets/fonts/LICENSE-DejaVu.txt`).
pub const FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// An RGBA frame, rows top to bottom.
pub struct Canvas<'a> {
    pub pixels: &'a mut [u8],
    pub width: u32,
    pub height: u32,
}

impl Canvas<'_> {
    fn blend(&mut self, x: i32, y: i32, rgb: [u8; 3], alpha: f32) {
        // A NaN coverage is no coverage.
        let none = alpha.is_nan() || alpha <= 0.0;
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 || none {
            return;
        }
        let i = ((y as u32 * self.width + x as u32) * 4) as usize;
        let a = alpha.min(1.0);
        for (px, &target) in self.pixels[i..i + 3].iter_mut().zip(&rgb) {
            let old = *px as f32;
            *px = (old + (target as f32 - old) * a).round() as u8;
        }
    }

    pub fn fill_rect(&mut self, x0: i32, y0: i32, w: i32, h: i32, rgb: [u8; 3], alpha: f32) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.blend(x, y, rgb, alpha);
            }
        }
    }

    /// The width of `text` at `size_px`.
    pub fn text_width(&self, font: &FontRef<'_>, text: &str, size_px: f32) -> f32 {
        let f = font.as_scaled(PxScale::from(size_px));
        let mut w = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, id);
            }
            w += f.h_advance(id);
            prev = Some(id);
        }
        w
    }

    /// An antialiased segment from `a` to `b`, `width_px` wide (pixels, y down); only the
    /// pixels inside the canvas are visited, wherever the ends lie.
    pub fn line(&mut self, a: (f32, f32), b: (f32, f32), width_px: f32, rgb: [u8; 3]) {
        let half = 0.5 * width_px;
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        self.shade(
            (a.0.min(b.0) - half, a.1.min(b.1) - half),
            (a.0.max(b.0) + half, a.1.max(b.1) + half),
            rgb,
            |x, y| {
                let t = if len2 > 0.0 {
                    (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (x - a.0 - t * dx, y - a.1 - t * dy);
                half + 0.5 - (ex * ex + ey * ey).sqrt()
            },
        );
    }

    /// A filled, antialiased disc of `radius_px` about `centre`.
    pub fn disc(&mut self, centre: (f32, f32), radius_px: f32, rgb: [u8; 3]) {
        let r = radius_px;
        self.shade(
            (centre.0 - r, centre.1 - r),
            (centre.0 + r, centre.1 + r),
            rgb,
            |x, y| r + 0.5 - ((x - centre.0).powi(2) + (y - centre.1).powi(2)).sqrt(),
        );
    }

    /// An antialiased ring of `radius_px` about `centre`, its stroke `width_px` wide.
    pub fn ring(&mut self, centre: (f32, f32), radius_px: f32, width_px: f32, rgb: [u8; 3]) {
        let (r, half) = (radius_px, 0.5 * width_px);
        self.shade(
            (centre.0 - r - half, centre.1 - r - half),
            (centre.0 + r + half, centre.1 + r + half),
            rgb,
            |x, y| {
                let d = ((x - centre.0).powi(2) + (y - centre.1).powi(2)).sqrt();
                half + 0.5 - (d - r).abs()
            },
        );
    }

    /// Blends `rgb` over the pixels of the box `min`..`max` (clipped to the canvas), each by the
    /// coverage `coverage(x, y)` gives at its centre (clamped to 0..1).
    fn shade(
        &mut self,
        min: (f32, f32),
        max: (f32, f32),
        rgb: [u8; 3],
        coverage: impl Fn(f32, f32) -> f32,
    ) {
        let clip = |v: f32, n: u32| (v.floor().max(-1.0).min(n as f32)) as i32;
        let (x0, x1) = (clip(min.0 - 1.0, self.width), clip(max.0 + 1.0, self.width));
        let (y0, y1) = (
            clip(min.1 - 1.0, self.height),
            clip(max.1 + 1.0, self.height),
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let a = coverage(x as f32 + 0.5, y as f32 + 0.5).clamp(0.0, 1.0);
                self.blend(x, y, rgb, a);
            }
        }
    }

    /// Draws `text` with its baseline at y, starting at x; returns the end x.
    pub fn text(
        &mut self,
        font: &FontRef<'_>,
        text: &str,
        x: f32,
        baseline: f32,
        size_px: f32,
        rgb: [u8; 3],
    ) -> f32 {
        let scale = PxScale::from(size_px);
        let f = font.as_scaled(scale);
        let mut caret = x;
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                caret += f.kern(p, id);
            }
            let glyph = id.with_scale_and_position(scale, point(caret, baseline));
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    self.blend(
                        bounds.min.x as i32 + gx as i32,
                        bounds.min.y as i32 + gy as i32,
                        rgb,
                        coverage,
                    );
                });
            }
            caret += f.h_advance(id);
            prev = Some(id);
        }
        caret
    }
}

/// What the overlay shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OverlayInfo {
    pub time_secs: Option<f64>,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub z_m: f64,
    /// ICI_i and M_i per leg, when the coupling is known.
    pub coupling: Option<([f64; 3], [f64; 3])>,
    /// Warnings shown in red (M_i ≤ 0, J near-singular).
    pub warnings: Vec<String>,
    /// Pixel positions of the leg labels (the sliders), if visible.
    pub leg_labels: [Option<(f32, f32)>; 3],
    /// Show the text block (t, α, β, z, per-leg values); the colour bar is always drawn.
    pub show_text: bool,
    /// The name of the design drawn as a ghost, if one is (captioned under the colour bar).
    pub ghost: Option<String>,
    /// A built machine's marks (docs/real-machine.md): each joint at or near its limit, and the
    /// two parts that come closest; drawn on headless frames and in the window's 3D view.
    pub marks: Vec<Mark>,
}

/// A mark on the 3D view: at a projected point (pixels), with a line to a second point where it
/// joins two (the closest points of two parts), its text, and whether the limit is broken.
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    pub at: (f32, f32),
    pub to: Option<(f32, f32)>,
    pub text: String,
    pub broken: bool,
}

use crate::palette::{GHOST, INK, MUTED, NEAR_LIMIT, WARNING};

/// Nice tick values over [min, max]: steps of 1, 2 or 5 × 10^k, about five of them.
pub fn ticks(min: f64, max: f64) -> Vec<f64> {
    let span = (max - min).abs().max(f64::MIN_POSITIVE);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0 + 1e-9)
        .unwrap_or(10.0 * mag);
    let first = (min / step).ceil() as i64;
    let last = (max / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// [`ticks`] with their labels, all with the decimals the step needs (the window's colour bar
/// and the headless one label alike).
pub fn tick_labels(min: f64, max: f64) -> Vec<(f64, String)> {
    let marks = ticks(min, max);
    let decimals = match marks.as_slice() {
        [a, b, ..] => (-(b - a).log10().floor()).max(0.0) as usize,
        _ => 1,
    };
    marks
        .into_iter()
        .map(|t| (t, format!("{:.decimals$}", t + 0.0)))
        .collect()
}

/// Where the ICI colour bar and its parts go in a view `width` × `height` (pixels, or the
/// window's points) at text scale `scale` (1 at 720 px high): the headless frames and the
/// window's 3D view both place the bar, its ticks and the legs' marks with this, so the two
/// agree. The bar stands at the right edge, from 20 % of the height down over 56 % of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourBarLayout {
    pub scale: f32,
    /// The bar's left, top, width and height.
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
    /// The size of the title ("ICI") and of the tick and leg labels.
    pub title_size: f32,
    pub label_size: f32,
}

impl ColourBarLayout {
    /// The layout for a view of `width` × `height`, whose widest tick label at `scale` is
    /// `label_w` wide (measured by the caller's font).
    pub fn new(width: f32, height: f32, scale: f32, label_w: f32) -> Self {
        let w = (18.0 * scale).round();
        Self {
            scale,
            x: width - (30.0 * scale + label_w + 16.0 * scale).trunc() - w,
            y: (0.20 * height).round(),
            w,
            h: (0.56 * height).round(),
            title_size: 19.0 * scale,
            label_size: 16.0 * scale,
        }
    }

    /// The scale of a view `height` high: 1 at 720, never below `min` (the window keeps its
    /// text legible in a small view).
    pub fn scale_for(height: f32, min: f32) -> f32 {
        (height / 720.0).max(min)
    }

    /// The height of `ici` on the bar (its centre line; the top row is the map's maximum).
    pub fn y_of(&self, colormap: &IciColormap, ici: f64) -> f32 {
        self.y + (1.0 - colormap.unit(ici) as f32) * (self.h - 1.0)
    }

    /// Each tick's height and label.
    pub fn ticks(&self, colormap: &IciColormap) -> Vec<(f32, String)> {
        tick_labels(colormap.min, colormap.max)
            .into_iter()
            .map(|(t, label)| (self.y_of(colormap, t), label))
            .collect()
    }

    /// The legs' marks, lowest ICI first, grouped where their labels would overlap (within a
    /// label's height of the group's first): each group's height and its legs (0-based).
    pub fn leg_groups(&self, colormap: &IciColormap, ici: [f64; 3]) -> Vec<(f32, Vec<usize>)> {
        let mut order: Vec<usize> = (0..3).collect();
        order.sort_by(|&a, &b| ici[a].total_cmp(&ici[b]));
        let mut groups: Vec<(f32, Vec<usize>)> = Vec::new();
        for i in order {
            let y = self.y_of(colormap, ici[i]).round();
            match groups.last_mut() {
                Some((y0, legs)) if (y - *y0).abs() < self.label_size => legs.push(i),
                _ => groups.push((y, vec![i])),
            }
        }
        groups
    }
}

/// Draws the colour bar with its ticks and leg markers, the leg labels, and (optionally) the text.
pub fn draw(canvas: &mut Canvas<'_>, colormap: &IciColormap, info: &OverlayInfo) {
    let Ok(font) = FontRef::try_from_slice(FONT_TTF) else {
        return;
    };
    let s = canvas.height as f32 / 720.0;
    let size = 19.0 * s;
    let small = 16.0 * s;
    let bar = ColourBarLayout::new(
        canvas.width as f32,
        canvas.height as f32,
        s,
        canvas.text_width(&font, "0.00", small),
    );
    let (bar_x, bar_y, bar_w, bar_h) = (bar.x as i32, bar.y as i32, bar.w as i32, bar.h as i32);
    canvas.text(
        &font,
        "ICI",
        bar.x + 0.5 * bar.w - 0.5 * canvas.text_width(&font, "ICI", bar.title_size),
        bar.y - 14.0 * s,
        bar.title_size,
        INK,
    );
    for row in 0..bar_h {
        let u = 1.0 - row as f64 / (bar_h - 1).max(1) as f64;
        let ici = colormap.min + u * (colormap.max - colormap.min);
        canvas.fill_rect(bar_x, bar_y + row, bar_w, 1, colormap.srgb8(ici), 1.0);
    }
    // A hairline frame around the bar.
    canvas.fill_rect(bar_x - 1, bar_y - 1, bar_w + 2, 1, MUTED, 0.8);
    canvas.fill_rect(bar_x - 1, bar_y + bar_h, bar_w + 2, 1, MUTED, 0.8);
    canvas.fill_rect(bar_x - 1, bar_y, 1, bar_h, MUTED, 0.8);
    canvas.fill_rect(bar_x + bar_w, bar_y, 1, bar_h, MUTED, 0.8);
    for (y, label) in bar.ticks(colormap) {
        canvas.fill_rect(
            bar_x + bar_w,
            y.round() as i32,
            (5.0 * s) as i32,
            1,
            MUTED,
            1.0,
        );
        canvas.text(
            &font,
            &label,
            bar.x + bar.w + 9.0 * s,
            y + 0.35 * small,
            small,
            MUTED,
        );
    }
    // Each leg's ICI as a numbered notch left of the bar; the labels of a group whose marks
    // would overlap are set side by side.
    if let Some((ici, _)) = info.coupling {
        for (y, legs) in bar.leg_groups(colormap, ici) {
            let x = bar_x - (6.0 * s) as i32;
            let mut lx = x as f32 - 3.0 * s;
            for (k, &i) in legs.iter().enumerate() {
                let y = if k == 0 {
                    y
                } else {
                    bar.y_of(colormap, ici[i]).round()
                };
                canvas.fill_rect(
                    x,
                    y as i32 - (1.0 * s) as i32,
                    (5.0 * s) as i32,
                    (3.0 * s).max(2.0) as i32,
                    INK,
                    1.0,
                );
                let label = format!("{}", i + 1);
                let w = canvas.text_width(&font, &label, small);
                lx -= w + if k == 0 { 0.0 } else { 4.0 * s };
                canvas.text(&font, &label, lx, y + 0.35 * small, small, INK);
            }
        }
    }
    for (i, pos) in info.leg_labels.iter().enumerate() {
        if let Some((x, y)) = pos {
            canvas.text(
                &font,
                &format!("{}", i + 1),
                *x + 14.0 * s,
                *y + 6.0 * s,
                size,
                INK,
            );
        }
    }
    draw_marks(canvas, &font, &info.marks, s);
    if info.show_text {
        let x = 24.0 * s;
        let mut y = 36.0 * s;
        let line = 27.0 * s;
        if let Some(t) = info.time_secs {
            canvas.text(&font, &format!("t = {t:.2} s"), x, y, size, INK);
            y += line;
        }
        canvas.text(
            &font,
            &format!(
                "α = {:+.2}°   β = {:+.2}°   z = {:.1} mm",
                shown_degrees(info.alpha_rad),
                shown_degrees(info.beta_rad),
                info.z_m * 1e3
            ),
            x,
            y,
            size,
            INK,
        );
        y += line;
        if let Some((ici, m)) = info.coupling {
            for i in 0..3 {
                canvas.text(&font, &format!("leg {}", i + 1), x, y, small, MUTED);
                canvas.text(
                    &font,
                    &format!("ICI {:.3}    M{} = {:.4} kg", ici[i], i + 1, m[i]),
                    x + 52.0 * s,
                    y,
                    small,
                    INK,
                );
                y += 0.9 * line;
            }
        }
    }
    // The ghost's caption under the colour bar: its swatch and its name.
    if let Some(name) = &info.ghost {
        let y = bar_y + bar_h + (34.0 * s) as i32;
        let text = format!("ghost: {name}");
        let width = canvas.text_width(&font, &text, small);
        let right = canvas.width as f32 - 20.0 * s;
        let x = right - width;
        let sw = (12.0 * s) as i32;
        canvas.fill_rect((x - 18.0 * s) as i32, y - sw, sw, sw, GHOST, 0.8);
        canvas.text(&font, &text, x, y as f32, small, INK);
    }
    // Warnings at the bottom left, on a pale backing so they read over any part.
    let line = 27.0 * s;
    let mut y = canvas.height as f32 - 24.0 * s;
    for w in info.warnings.iter().rev() {
        let text = format!("⚠ {w}");
        let width = canvas.text_width(&font, &text, size);
        canvas.fill_rect(
            (16.0 * s) as i32,
            (y - 0.95 * size) as i32,
            (width + 16.0 * s) as i32,
            (1.3 * size) as i32,
            [0xff, 0xff, 0xff],
            0.75,
        );
        canvas.text(&font, &text, 24.0 * s, y, size, WARNING);
        y -= line;
    }
}

/// A built machine's marks (docs/real-machine.md), as the window's 3D view draws them: a ring
/// on each joint at or near its limit with its angle, a line between the two parts that come
/// closest with the clearance; amber near a limit, the warning colour beyond it. Each label
/// takes the first of four places beside its mark that no earlier mark or label covers, on a
/// pale backing so that it reads over any part. `s` is the frame's scale (height / 720).
fn draw_marks(canvas: &mut Canvas<'_>, font: &FontRef<'_>, marks: &[Mark], s: f32) {
    let size = 16.0 * s;
    let mut taken: Vec<[f32; 4]> = Vec::new();
    let mut lines: Vec<[f32; 4]> = Vec::new();
    // A point projected from near the camera's plane can land far off the frame: such a mark
    // is not drawn (and no box of its sizes the loops).
    let near = |p: (f32, f32)| p.0.abs() < 1e5 && p.1.abs() < 1e5;
    for m in marks.iter().filter(|m| near(m.at) && m.to.is_none_or(near)) {
        let colour = if m.broken { WARNING } else { NEAR_LIMIT };
        let (ax, ay) = match m.to {
            Some(to) => {
                canvas.line(m.at, to, 2.0 * s, colour);
                for p in [m.at, to] {
                    canvas.disc(p, 3.0 * s, colour);
                }
                lines.push([m.at.0, m.at.1, to.0, to.1]);
                (0.5 * (m.at.0 + to.0), 0.5 * (m.at.1 + to.1))
            }
            None => {
                canvas.ring(m.at, 9.0 * s, 2.0 * s, colour);
                let r = 11.0 * s;
                taken.push([m.at.0 - r, m.at.1 - r, m.at.0 + r, m.at.1 + r]);
                m.at
            }
        };
        let (w, h) = (canvas.text_width(font, &m.text, size), size);
        let pad = (3.0 * s, 2.0 * s);
        let place = label_place(
            (ax, ay),
            (w, h),
            pad,
            (15.0 * s, 6.0 * s),
            &taken,
            &lines,
            4.0 * s,
        );
        let b = [
            place.0 - pad.0,
            place.1 - pad.1,
            place.0 + w + pad.0,
            place.1 + h + pad.1,
        ];
        canvas.fill_rect(
            b[0] as i32,
            b[1] as i32,
            (b[2] - b[0]) as i32,
            (b[3] - b[1]) as i32,
            [0xff, 0xff, 0xff],
            0.75,
        );
        canvas.text(font, &m.text, place.0, place.1 + 0.8 * h, size, colour);
        taken.push(b);
    }
}

/// Where a mark's label of `size` (w, h) goes beside its `anchor`: the first of four places
/// (above right, below right, above left, below left, `offset` (dx, dy) away) whose box, `pad`
/// (x, y) around the text, meets none of `taken` (boxes x0, y0, x1, y1) and comes no nearer
/// than `clear` to any of `lines` (segments x0, y0, x1, y1: a line mark's own line, which a
/// box about it would wall its label off from); where all four are taken, the same four a
/// line further out, up to four lines; else the first. The headless frames and the window's 3D
/// view place their labels so.
pub fn label_place(
    anchor: (f32, f32),
    size: (f32, f32),
    pad: (f32, f32),
    offset: (f32, f32),
    taken: &[[f32; 4]],
    lines: &[[f32; 4]],
    clear: f32,
) -> (f32, f32) {
    let ((ax, ay), (w, h), (dx, dy)) = (anchor, size, offset);
    let overlaps =
        |a: &[f32; 4], b: &[f32; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
    let free = |(x, y): (f32, f32)| {
        let b = [x - pad.0, y - pad.1, x + w + pad.0, y + h + pad.1];
        let grown = [b[0] - clear, b[1] - clear, b[2] + clear, b[3] + clear];
        !taken.iter().any(|t| overlaps(t, &b))
            && !lines.iter().any(|l| segment_meets_box(l, &grown))
    };
    let first = (ax + dx, ay - h - dy);
    (0..4)
        .flat_map(|k| {
            let dy = dy + k as f32 * (h + 2.0 * pad.1);
            [
                (ax + dx, ay - h - dy),
                (ax + dx, ay + dy),
                (ax - dx - w, ay - h - dy),
                (ax - dx - w, ay + dy),
            ]
        })
        .find(|p| free(*p))
        .unwrap_or(first)
}

/// Whether the segment `l` (x0, y0, x1, y1) meets the box `b` (x0, y0, x1, y1): clipped to
/// the box's slabs (Liang–Barsky), something of it is left.
fn segment_meets_box(l: &[f32; 4], b: &[f32; 4]) -> bool {
    let (dx, dy) = (l[2] - l[0], l[3] - l[1]);
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-dx, l[0] - b[0]),
        (dx, b[2] - l[0]),
        (-dy, l[1] - b[1]),
        (dy, b[3] - l[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    t0 <= t1
}

/// An angle in degrees as the overlay shows it, to 0.01°: rounded first, then `+ 0.0` turns
/// −0.0 into +0.0, so a tilt of −1e−15 rad reads "+0.00°", not "-0.00°".
fn shown_degrees(rad: f64) -> f64 {
    (rad.to_degrees() * 100.0).round() / 100.0 + 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The headless marks as the window draws them: a hollow ring in amber at a joint near its
    /// limit, a line in the warning colour between two parts closer than allowed, each with its
    /// label; a mark projected far off the frame is left out; no marks, no amber.
    #[test]
    fn marks_are_drawn_ring_and_line_with_labels() {
        let (w, h) = (1280u32, 720u32);
        let draw_with = |marks: Vec<Mark>| {
            let mut pixels = vec![255u8; (w * h * 4) as usize];
            let mut canvas = Canvas {
                pixels: &mut pixels,
                width: w,
                height: h,
            };
            let info = OverlayInfo {
                marks,
                ..Default::default()
            };
            draw(&mut canvas, &IciColormap::default(), &info);
            pixels
        };
        let at = |px: &[u8], x: u32, y: u32| {
            let i = ((y * w + x) * 4) as usize;
            [px[i], px[i + 1], px[i + 2]]
        };
        let count_in = |px: &[u8], colour: [u8; 3], x0: u32, y0: u32, x1: u32, y1: u32| {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .filter(|&(x, y)| at(px, x, y) == colour)
                .count()
        };
        let px = draw_with(vec![
            Mark {
                at: (100.0, 200.0),
                to: None,
                text: "29.1°".into(),
                broken: false,
            },
            Mark {
                at: (300.0, 100.0),
                to: Some((400.0, 150.0)),
                text: "0.42 mm".into(),
                broken: true,
            },
            Mark {
                at: (1e9, 100.0),
                to: Some((600.0, 500.0)),
                text: "far".into(),
                broken: true,
            },
            Mark {
                at: (f32::NAN, 100.0),
                to: Some((600.0, 500.0)),
                text: "nan".into(),
                broken: true,
            },
        ]);
        // At 720 pixels high the scale is 1: the ring's radius is 9 pixels.
        let r = 9;
        // The ring: amber on its circle, white at its centre.
        assert_eq!(at(&px, 100 + r - 1, 200), NEAR_LIMIT);
        assert_eq!(at(&px, 100, 200 - r), NEAR_LIMIT);
        assert_eq!(at(&px, 100, 200), [255, 255, 255]);
        // The line, and its ends' dots.
        assert_eq!(at(&px, 350, 125), WARNING);
        assert_eq!(at(&px, 300, 100), WARNING);
        assert_eq!(at(&px, 400, 150), WARNING);
        // The labels: text of the mark's colour beside it, outside the ring and the line
        // (antialiased: inked pixels, a few of them the full colour).
        let inked = |x0: u32, y0: u32, x1: u32, y1: u32| {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .filter(|&(x, y)| at(&px, x, y) != [255, 255, 255])
                .count()
        };
        assert!(count_in(&px, NEAR_LIMIT, 100 + r + 2, 150, 260, 200) > 3);
        assert!(
            inked(100 + r + 2, 150, 260, 200) > 60,
            "{}",
            inked(111, 150, 260, 200)
        );
        assert!(count_in(&px, WARNING, 360, 60, 480, 120) > 3);
        assert!(
            inked(360, 60, 480, 120) > 60,
            "{}",
            inked(360, 60, 480, 120)
        );
        // Nothing drawn outside these (the far mark left out): every amber pixel near the ring.
        assert_eq!(
            count_in(&px, NEAR_LIMIT, 0, 0, w, h),
            count_in(&px, NEAR_LIMIT, 80, 150, 260, 220)
        );
        // The line's label sits beside it, next to its midpoint, not walled off above it.
        assert!(count_in(&px, WARNING, 355, 95, 440, 125) > 3);
        assert_eq!(
            count_in(&px, WARNING, 0, 0, w, h),
            count_in(&px, WARNING, 290, 60, 480, 160),
            "the far and the NaN marks are left out"
        );
        let none = draw_with(Vec::new());
        assert_eq!(count_in(&none, NEAR_LIMIT, 0, 0, w, h), 0);
    }

    #[test]
    fn ticks_are_round_and_inside() {
        let f = |a: f64, b: f64| {
            ticks(a, b)
                .iter()
                .map(|t| format!("{t:.1}"))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            f(0.0, 0.6),
            ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6"]
        );
        assert_eq!(f(0.0, 1.0), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let g: Vec<String> = ticks(0.15, 0.45)
            .iter()
            .map(|t| format!("{t:.2}"))
            .collect();
        assert_eq!(g, ["0.15", "0.20", "0.25", "0.30", "0.35", "0.40", "0.45"]);
    }

    #[test]
    fn tiny_negative_tilts_show_as_plus_zero() {
        assert_eq!(format!("{:+.2}", shown_degrees(-1e-15)), "+0.00");
        assert_eq!(format!("{:+.2}", shown_degrees(-0.0)), "+0.00");
        assert_eq!(
            format!("{:+.2}", shown_degrees(-10f64.to_radians())),
            "-10.00"
        );
        assert_eq!(
            format!("{:+.2}", shown_degrees(0.123f64.to_radians())),
            "+0.12"
        );
    }
}
