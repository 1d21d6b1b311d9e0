//! The A/B window: the design pinned as A and the design shown (B), their workspace maps side
//! by side on one colour scale with the difference B − A beside them, and a designs CSV as a
//! Pareto plot whose points load as B. The maps are computed on worker threads, as the
//! workspace map is (`map.rs`): the last ones stay on screen until the new ones arrive.

use eframe::egui::{self, Color32, Rect, Sense, Vec2};

use super::{FileField, WARNING, file_field};
use crate::ui::map_grid::{self, MAP_CELLS, MAP_HALF_DEG};
use crate::ui::session::Session;
use crate::ui::workers::Waker;
use crate::ui::workers::map::Job;
use prsviz_core::design::table::{DesignTable, lower_is_better, non_dominated};
use prsviz_core::design::{self, INDEX_NAMES};
use prsviz_core::map::{CellClass, percentile};
use prsviz_core::model::Mechanism;
use prsviz_render::IciColormap;

/// What one side's map is of: the design's version and, where either design has inclined
/// rails, the z (as bits) both maps are taken at.
type SideKey = (u64, Option<u64>);

/// One design's map: the job computing it, and the last classes that arrived.
#[derive(Default)]
struct Side {
    job: Option<(SideKey, Job)>,
    shown: Option<(SideKey, Vec<CellClass>)>,
}

impl Side {
    /// Starts the map of `mech` for `key` unless it is shown or on its way; a job for an older
    /// key is cancelled.
    fn follow(&mut self, waker: &Waker, mech: &Mechanism, z_m: f64, key: SideKey) {
        if self.shown.as_ref().is_some_and(|(k, _)| *k == key)
            || self.job.as_ref().is_some_and(|(k, _)| *k == key)
        {
            return;
        }
        if let Some((_, old)) = self.job.take() {
            old.cancel();
        }
        self.job = Some((
            key,
            crate::ui::workers::map::start(mech.clone(), z_m, key.0, waker.clone()),
        ));
    }

    fn poll(&mut self) -> bool {
        let Some((key, job)) = &self.job else {
            return false;
        };
        let Some((_, classes)) = job.try_take() else {
            return false;
        };
        self.shown = Some((*key, classes));
        self.job = None;
        true
    }
}

/// A designs CSV shown as a Pareto plot on two of the global indices.
struct Pareto {
    table: DesignTable,
    x: &'static str,
    y: &'static str,
    /// The rows plotted (those with both indices), their points, and which are non-dominated.
    rows: Vec<usize>,
    points: Vec<(f64, f64)>,
    front: Vec<bool>,
    /// The point last loaded as B.
    chosen: Option<usize>,
}

impl Pareto {
    fn axes(&mut self, x: &'static str, y: &'static str) -> anyhow::Result<()> {
        let (rows, points) = self.table.points(x, y)?;
        self.front = non_dominated(&points, lower_is_better(x), lower_is_better(y));
        (self.x, self.y, self.rows, self.points, self.chosen) = (x, y, rows, points, None);
        Ok(())
    }
}

/// The A/B window's state.
#[derive(Default)]
pub struct ComparePanel {
    a: Side,
    b: Side,
    /// The textures of A, B and B − A, and the pair of keys they show.
    textures: Option<([egui::TextureHandle; 3], (SideKey, SideKey))>,
    /// The shared scale of A's and B's maps, and the largest |B − A| (the difference's scale).
    scale: Option<(IciColormap, f64)>,
    /// The largest ICI of A and B and their difference, cell by cell (α outer, β inner);
    /// `None` where either is not a valid cell.
    values: Vec<(Option<f64>, Option<f64>)>,
    /// The z both maps are at, where it matters.
    z_m: Option<f64>,
    squares: [Option<Rect>; 3],
    pareto: Option<Pareto>,
    csv_path: String,
    message: Option<String>,
    /// Where the Pareto plot drew each point last (for tests: clicking one).
    point_positions: Vec<egui::Pos2>,
    /// Whether the designs CSV remembered from the last run has been loaded again.
    reopened: bool,
    /// Wakes the window when a map arrives.
    waker: Waker,
    /// The designs CSV last shown in the Pareto plot (remembered between runs).
    designs_csv: Option<String>,
}

/// The difference map's colour: blue where B couples less than A, red where more, white where
/// they agree; `max` is the |B − A| of full colour (beyond, saturated).
pub fn difference_colour(d: f64, max: f64) -> Color32 {
    let t = if max > 0.0 {
        (0.5 - 0.5 * d / max).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let c = colorous::RED_BLUE.eval_continuous(t);
    Color32::from_rgb(c.r, c.g, c.b)
}

impl ComparePanel {
    pub fn new(waker: Waker, designs_csv: Option<String>) -> Self {
        Self {
            waker,
            designs_csv,
            ..Self::default()
        }
    }

    /// The designs CSV last shown in the Pareto plot.
    pub fn designs_csv(&self) -> Option<&str> {
        self.designs_csv.as_deref()
    }

    /// Which of the two maps are being computed: A's, B's.
    pub fn computing(&self) -> [bool; 2] {
        [self.a.job.is_some(), self.b.job.is_some()]
    }

    /// Whether both maps and their difference are on screen, and of the designs now shown.
    pub fn ready(&self, session: &Session) -> bool {
        let keys = self.keys(session);
        self.textures
            .as_ref()
            .is_some_and(|(_, shown)| keys.is_some_and(|k| k == *shown))
    }

    /// The colour scale A's and B's maps share, and the difference map's ±range (the 95th
    /// percentile of |B − A| over the cells valid in both; beyond it the colour saturates).
    pub fn scale(&self) -> Option<(IciColormap, f64)> {
        self.scale
    }

    /// A's and B's largest ICI at cell (i, j) of the ±60° grid (α index i, β index j), where
    /// that cell is valid for each.
    pub fn values_at(&self, i: usize, j: usize) -> (Option<f64>, Option<f64>) {
        self.values
            .get(i * MAP_CELLS + j)
            .copied()
            .unwrap_or((None, None))
    }

    /// Where the A, B and B − A squares were drawn last.
    pub fn squares(&self) -> [Option<Rect>; 3] {
        self.squares
    }

    /// The designs CSV's plotted points (empty with none loaded).
    pub fn pareto_points(&self) -> &[(f64, f64)] {
        self.pareto.as_ref().map_or(&[], |p| p.points.as_slice())
    }

    /// Which of [`ComparePanel::pareto_points`] are non-dominated.
    pub fn pareto_front(&self) -> &[bool] {
        self.pareto.as_ref().map_or(&[], |p| p.front.as_slice())
    }

    /// Where the Pareto plot drew its points last.
    pub fn point_positions(&self) -> &[egui::Pos2] {
        &self.point_positions
    }

    /// Which of [`ComparePanel::pareto_points`] was loaded as B.
    pub fn chosen(&self) -> Option<usize> {
        self.pareto.as_ref().and_then(|p| p.chosen)
    }

    /// The last error or what was loaded.
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    fn keys(&self, session: &Session) -> Option<(SideKey, SideKey)> {
        let a = session.design_a()?;
        let b = session.mechanism();
        let z = (!(a.maps_hold_for_any_z() && b.maps_hold_for_any_z()))
            .then(|| session.pose().z_m.to_bits());
        Some((
            (session.design_a_version(), z),
            (session.mechanism_version(), z),
        ))
    }

    /// Starts what is missing, takes what arrived, and builds the textures once both maps are
    /// of the designs now shown.
    fn follow(&mut self, ctx: &egui::Context, session: &Session) {
        let (Some(keys), Some(a)) = (self.keys(session), session.design_a()) else {
            return;
        };
        let z = session.pose().z_m;
        self.a.follow(&self.waker, a, z, keys.0);
        self.b.follow(&self.waker, session.mechanism(), z, keys.1);
        let changed = self.a.poll() | self.b.poll();
        let (Some((ka, ca)), Some((kb, cb))) = (&self.a.shown, &self.b.shown) else {
            return;
        };
        if !(changed || self.textures.is_none()) || (*ka, *kb) != keys {
            return;
        }
        self.values = ca.iter().zip(cb).map(|(x, y)| (x.ici(), y.ici())).collect();
        // A's and B's maps on the fixed ICI scale of every other map (the workspace map's, the
        // 3D view's colour bar), so that a colour means the same number in every pane.
        let colormap = IciColormap::default();
        // The difference's scale: the 95th percentile of |B − A|, so that the few cells by a
        // singularity (where the ICI runs up) do not wash the rest out; beyond it, saturated.
        let diffs = self
            .values
            .iter()
            .filter_map(|(x, y)| Some((y.as_ref()? - x.as_ref()?).abs()));
        let diff_max = percentile(diffs, 0.95).unwrap_or(0.0);
        let image = |colour: &dyn Fn(usize) -> Color32| {
            // Rows top to bottom: β from +60° down; columns α from −60°.
            let pixels = (0..MAP_CELLS)
                .flat_map(|row| (0..MAP_CELLS).map(move |i| (row, i)))
                .map(|(row, i)| colour(i * MAP_CELLS + (MAP_CELLS - 1 - row)))
                .collect();
            egui::ColorImage::new([MAP_CELLS, MAP_CELLS], pixels)
        };
        let tex = |name: &str, img| ctx.load_texture(name, img, egui::TextureOptions::NEAREST);
        let a_img = image(&|k| map_grid::colour(ca[k], &colormap));
        let b_img = image(&|k| map_grid::colour(cb[k], &colormap));
        let values = &self.values;
        let d_img = image(&|k| match values[k] {
            (Some(x), Some(y)) => difference_colour(y - x, diff_max),
            _ => map_grid::UNREACHABLE,
        });
        self.textures = Some((
            [
                tex("compare-a", a_img),
                tex("compare-b", b_img),
                tex("compare-diff", d_img),
            ],
            keys,
        ));
        self.scale = Some((colormap, diff_max));
        self.z_m = keys.0.1.map(f64::from_bits);
    }

    /// Reads a designs CSV for the Pareto plot (the mean ICI against the least |det J|, the
    /// coupling against the distance from singularity, until other axes are chosen).
    pub fn load_csv(&mut self, path: &str) {
        let path = path.trim();
        let read = DesignTable::read(std::path::Path::new(path)).and_then(|table| {
            if table.varied.is_empty() {
                anyhow::bail!(
                    "{path}: no column is a field of a mechanism file (it is not a `design \
                     sweep` CSV)"
                );
            }
            let mut p = Pareto {
                table,
                x: "ici_mean",
                y: "detj_min_m2",
                rows: Vec::new(),
                points: Vec::new(),
                front: Vec::new(),
                chosen: None,
            };
            p.axes("ici_mean", "detj_min_m2")?;
            Ok(p)
        });
        match read {
            Ok(p) => {
                self.message = Some(format!(
                    "{} designs, {} non-dominated: click one to load it as B",
                    p.points.len(),
                    p.front.iter().filter(|f| **f).count()
                ));
                self.pareto = Some(p);
                self.csv_path = path.to_owned();
                self.designs_csv = Some(path.to_owned());
            }
            Err(e) => self.message = Some(format!("{e:#}")),
        }
    }

    /// Loads the design of plotted point `k` as B: its row's varied values applied to A (the
    /// design the sweep was made from, pinned first if nothing is).
    pub fn choose(&mut self, session: &mut Session, k: usize) {
        let Some(p) = &mut self.pareto else { return };
        let Some(&row) = p.rows.get(k) else { return };
        if session.design_a().is_none() {
            let m = session.mechanism().clone();
            session.set_design_a(Some(m));
        }
        let Some(base) = session.design_a().cloned() else {
            return;
        };
        let line = p.table.rows[row].line;
        let made = p
            .table
            .assignments(row)
            .and_then(|values| design::design(&base, &values).map_err(|e| anyhow::anyhow!("{e}")));
        match made {
            Ok(mut m) => {
                let file = std::path::Path::new(&p.table.path)
                    .file_name()
                    .map_or_else(|| p.table.path.clone(), |f| f.to_string_lossy().into());
                m.name = format!("{file} line {line}");
                session.set_design(m);
                p.chosen = Some(k);
                self.message = Some(format!("B is the design of {file} line {line}"));
            }
            Err(e) => self.message = Some(format!("line {line} did not load: {e:#}")),
        }
    }

    /// What a point of the Pareto plot is: its line of the CSV, the fields the sweep varied
    /// there, and the two indices plotted (by their labels).
    pub fn describe(&self, k: usize) -> String {
        let Some(p) = &self.pareto else {
            return String::new();
        };
        let (Some(&row), Some(q)) = (p.rows.get(k), p.points.get(k)) else {
            return String::new();
        };
        let record = &p.table.rows[row];
        let mut text = format!("line {}", record.line);
        // Each varied field as the design fields name it, in their units (the CSV's own
        // column name and text on the table's rows, `prsviz design`'s).
        for (column, field) in &p.table.varied {
            let Some(raw) = record.raw.get(*column) else {
                continue;
            };
            let (label, unit, scale) = field.label();
            text += &match raw.trim().parse::<f64>() {
                Ok(v) => format!("\n{label} = {}{unit}", prsviz_core::human::Num(v * scale)),
                Err(_) => format!("\n{label} = {raw}"),
            };
        }
        let label = |name: &'static str| design::index_label(name).unwrap_or(name);
        text += &format!(
            "\n{}: {}\n{}: {}\nclick: load it as B",
            label(p.x),
            prsviz_core::human::Num(q.0),
            label(p.y),
            prsviz_core::human::Num(q.1)
        );
        text
    }

    fn draw(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        if session.design_a().is_none() {
            ui.label(
                "Pin a design as A (the Design tab), edit on, and A and B are compared \
                 here; or load a designs CSV below and click a design.",
            );
        } else {
            self.follow(ui.ctx(), session);
            self.maps_ui(ui, session);
        }
        egui::CollapsingHeader::new("Pareto plot of a designs CSV")
            .default_open(session.design_a().is_none())
            .show(ui, |ui| self.pareto_ui(ui, session));
    }

    fn maps_ui(&mut self, ui: &mut egui::Ui, session: &Session) {
        let ink = ui.visuals().text_color();
        // The limits' classes in the legend where either design sets limits.
        let limits = map_grid::limit_entries(
            [session.design_a(), Some(session.mechanism())]
                .into_iter()
                .flatten(),
        );
        let Some(([ta, tb, td], _)) = self.textures.clone() else {
            ui.label("computing the maps of A and B…");
            return;
        };
        let where_z = self
            .z_m
            .map_or_else(|| "any z".to_owned(), |z| format!("z = {:.1} mm", z * 1e3));
        let stale = if self.ready(session) {
            ""
        } else {
            " (updating…)"
        };
        ui.label(format!(
            "largest ICI over α, β ∈ ±{MAP_HALF_DEG}° at {where_z}{stale}"
        ));
        let Some((colormap, diff_max)) = self.scale else {
            return;
        };
        // Three squares across the window's width, each with its axes (40 px), two with a
        // legend (120 px), A with room for its α label (44 px), and the spacing between them:
        // exactly the width there is, so the window does not grow to fit, frame after frame.
        let spacing = 2.0 * ui.spacing().item_spacing.x;
        let side = ((ui.available_width() - 3.0 * 40.0 - 44.0 - 2.0 * 120.0 - spacing - 1.0) / 3.0)
            .floor()
            .clamp(100.0, 300.0);
        ui.horizontal_top(|ui| {
            for (k, (tex, title)) in [(&ta, "A"), (&tb, "B"), (&td, "B − A")]
                .into_iter()
                .enumerate()
            {
                let extra = if k == 0 { 44.0 } else { 120.0 };
                let (outer, response) = ui.allocate_exact_size(
                    egui::vec2(side + 40.0 + extra, side + 40.0),
                    Sense::hover(),
                );
                let rect =
                    Rect::from_min_size(outer.min + egui::vec2(34.0, 18.0), Vec2::splat(side));
                self.squares[k] = Some(rect);
                let painter = ui.painter_at(outer);
                painter.text(
                    rect.center_top() - egui::vec2(0.0, 4.0),
                    egui::Align2::CENTER_BOTTOM,
                    title,
                    egui::FontId::proportional(13.0),
                    ink,
                );
                painter.image(
                    tex.id(),
                    rect,
                    Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                    Color32::WHITE,
                );
                map_grid::axes(&painter, rect, ink);
                match k {
                    1 => map_grid::legend(&painter, rect, &colormap, ink, &limits),
                    2 => difference_legend(&painter, rect, diff_max, ink),
                    _ => {}
                }
                if let Some(p) = response.hover_pos().filter(|p| rect.contains(*p)) {
                    let u = ((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0);
                    let v = ((rect.bottom() - p.y) / rect.height()).clamp(0.0, 1.0);
                    let i = (u * (MAP_CELLS - 1) as f32).round() as usize;
                    let j = (v * (MAP_CELLS - 1) as f32).round() as usize;
                    let (a, b) = self.values_at(i, j);
                    let show =
                        |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| format!("{x:.4}"));
                    let diff = match (a, b) {
                        (Some(x), Some(y)) => format!("{:+.4}", y - x),
                        _ => "—".to_owned(),
                    };
                    response.on_hover_text_at_pointer(format!(
                        "α = {:.0}°, β = {:.0}°\nA {}   B {}   B − A {diff}",
                        map_grid::cell_deg(i),
                        map_grid::cell_deg(j),
                        show(a),
                        show(b)
                    ));
                }
            }
        });
    }

    fn pareto_ui(&mut self, ui: &mut egui::Ui, session: &mut Session) {
        // The CSV of the last run opens again (once; a file gone since says so).
        if !self.reopened {
            self.reopened = true;
            if let Some(p) = self.designs_csv.clone()
                && self.pareto.is_none()
            {
                self.csv_path = p.clone();
                self.load_csv(&p);
            }
        }
        let FileField { load, reload } =
            file_field(ui, &mut self.csv_path, "designs.csv", "designs CSV");
        if load || reload {
            let path = self.csv_path.clone();
            self.load_csv(&path);
        }
        if let Some(m) = &self.message {
            let colour = if self.pareto.is_some() && !m.contains("did not load") {
                ui.visuals().text_color()
            } else {
                WARNING
            };
            ui.colored_label(colour, m);
        }
        let Some(p) = &mut self.pareto else {
            return;
        };
        let mut axes = (p.x, p.y);
        ui.horizontal(|ui| {
            for (label, axis) in [("x", &mut axes.0), ("y", &mut axes.1)] {
                egui::ComboBox::from_label(label)
                    .selected_text(design::index_label(axis).unwrap_or(axis))
                    .show_ui(ui, |ui| {
                        for name in INDEX_NAMES {
                            ui.selectable_value(
                                axis,
                                name,
                                design::index_label(name).unwrap_or(name),
                            )
                            .on_hover_text(format!("`{name}` in the CSV"));
                        }
                    });
            }
        });
        if axes != (p.x, p.y)
            && let Err(e) = p.axes(axes.0, axes.1)
        {
            self.message = Some(format!("{e:#}"));
        }
        let Some(p) = &self.pareto else { return };
        let better = |name: &str| {
            if lower_is_better(name) {
                "lower is better"
            } else {
                "higher is better"
            }
        };
        let grey = Color32::from_gray(150);
        let accent = Color32::from_rgb(0xd6, 0x27, 0x28);
        let ink = ui.visuals().strong_text_color();
        let mut positions = Vec::with_capacity(p.points.len());
        let mut clicked = None;
        let mut hovered = None;
        let label = |name: &'static str| design::index_label(name).unwrap_or(name);
        // The data's box, with room above it for the legend (top right), so that no point is
        // ever under it.
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for q in &p.points {
            (x0, x1, y0, y1) = (x0.min(q.0), x1.max(q.0), y0.min(q.1), y1.max(q.1));
        }
        let (dx, dy) = ((x1 - x0).max(1e-12), (y1 - y0).max(1e-12));
        let bounds = egui_plot::PlotBounds::from_min_max(
            [x0 - 0.05 * dx, y0 - 0.08 * dy],
            [x1 + 0.05 * dx, y1 + 0.45 * dy],
        );
        // The axes' labels are short (a rotated one longer than the plot runs over what is
        // above it); which way is better is said once, above the plot.
        ui.label(
            egui::RichText::new(format!(
                "{}: {}; {}: {}. Hover a point for its design; click to load it as B.",
                label(p.x),
                better(p.x),
                label(p.y),
                better(p.y)
            ))
            .weak(),
        );
        egui_plot::Plot::new("pareto")
            .height(ui.available_height().clamp(160.0, 320.0))
            .x_axis_label(label(p.x))
            .y_axis_label(label(p.y))
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .show_x(false)
            .show_y(false)
            .legend(egui_plot::Legend::default().position(egui_plot::Corner::RightTop))
            .show(ui, |plot| {
                plot.set_plot_bounds(bounds);
                let of = |front: bool| -> Vec<[f64; 2]> {
                    p.points
                        .iter()
                        .zip(&p.front)
                        .filter(|(_, f)| **f == front)
                        .map(|(q, _)| [q.0, q.1])
                        .collect()
                };
                plot.points(
                    egui_plot::Points::new("designs", of(false))
                        .color(grey)
                        .radius(2.0),
                );
                plot.points(
                    egui_plot::Points::new("non-dominated", of(true))
                        .color(accent)
                        .radius(3.5),
                );
                if let Some(k) = p.chosen {
                    let q = p.points[k];
                    plot.points(
                        egui_plot::Points::new("B", vec![[q.0, q.1]])
                            // The text's colour: dark on the light theme, light on the dark.
                            .color(ink)
                            .shape(egui_plot::MarkerShape::Diamond)
                            .filled(false)
                            .radius(7.0),
                    );
                }
                positions = p
                    .points
                    .iter()
                    .map(|q| plot.screen_from_plot(egui_plot::PlotPoint::new(q.0, q.1)))
                    .collect();
                let nearest = |at: egui::Pos2| {
                    positions
                        .iter()
                        .enumerate()
                        .map(|(k, q)| (k, q.distance(at)))
                        .filter(|(_, d)| *d <= 10.0)
                        .min_by(|x, y| x.1.total_cmp(&y.1))
                        .map(|(k, _)| k)
                };
                if let Some(at) = plot.response().hover_pos() {
                    hovered = nearest(at);
                }
                if plot.response().clicked()
                    && let Some(at) = plot.response().interact_pointer_pos()
                {
                    clicked = nearest(at);
                }
            });
        // Hovering a point names its design: the line, the varied fields, both indices.
        if let Some(k) = hovered {
            let text = self.describe(k);
            egui::Tooltip::always_open(
                ui.ctx().clone(),
                ui.layer_id(),
                ui.scope_id().with("pareto point"),
                egui::PopupAnchor::Pointer,
            )
            .show(|ui| {
                ui.label(text);
            });
        }
        self.point_positions = positions;
        if let Some(k) = clicked {
            self.choose(session, k);
        }
    }
}

/// The difference map's scale, right of it: blue (B couples less) to red (B couples more).
fn difference_legend(painter: &egui::Painter, rect: Rect, max: f64, ink: Color32) {
    let font = egui::FontId::proportional(11.0);
    let bar = map_grid::colour_bar(painter, rect, |u| {
        difference_colour(max * (2.0 * u - 1.0), max)
    });
    // Where A and B agree everywhere there is no scale to give (it read ±0.000): say so.
    let same = max <= 0.0;
    let ticks: &[(f64, f32)] = if same {
        &[(0.0, bar.center().y)]
    } else {
        &[
            (max, bar.top()),
            (0.0, bar.center().y),
            (-max, bar.bottom()),
        ]
    };
    for &(d, y) in ticks {
        // Significant digits, so that a small difference (1e-4) still reads as a number.
        let text = match d {
            0.0 => "0".to_owned(),
            d if d > 0.0 => format!("+{}", prsviz_core::human::fit(d, 3, 8)),
            d => prsviz_core::human::fit(d, 3, 8),
        };
        painter.text(
            egui::pos2(bar.right() + 3.0, y),
            egui::Align2::LEFT_CENTER,
            text,
            font.clone(),
            ink,
        );
    }
    painter.text(
        egui::pos2(bar.left(), bar.bottom() + 8.0),
        egui::Align2::LEFT_TOP,
        if same {
            "B − A = 0:\nthe same ICI\neverywhere"
        } else {
            "B − A\nblue: B less\ncoupled"
        },
        font,
        ink,
    );
}

impl crate::ui::context::Panel for ComparePanel {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        self.draw(ui, cx.session);
    }
}
