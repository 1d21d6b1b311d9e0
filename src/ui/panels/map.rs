//! The workspace map: the largest ICI over (α, β) on the 3D view's colour scale, computed on a
//! worker thread whenever the mechanism changes (with vertical rails it does not depend on z;
//! with inclined rails it is the map at the platform's z, and follows z too). A job whose
//! mechanism or z is no longer the session's is cancelled; the last map stays on screen until
//! the next one arrives, so the window never waits for it. Failures have their
//! own colours, the dominance and singular curves are drawn, the trajectory's path is on it, a
//! hover reads a cell out, and a click or drag moves the platform there.

use eframe::egui::{self, Color32, Pos2, Rect, Sense, Stroke, Vec2};

use crate::ui::format::unsigned_zero;
use crate::ui::map_grid::{
    self, CROSSTALK_CELLS, MAP_CELLS, MAP_HALF_DEG, SINGULAR, UNREACHABLE, colour,
};
use crate::ui::session::Session;
use crate::ui::state::MapQuantity;
use crate::ui::workers::map::{Job, start};
use crate::ui::workers::{Waker, crosstalk_map};
use prsviz_core::map::{CellClass, largest_kappa, nearest_index, percentile};
use prsviz_core::model::{Pose, PoseClass};
use prsviz_core::simulate::PdGains;
use prsviz_core::sweep::TiltCell;
use prsviz_render::IciColormap;

/// Texels a cell in the map's texture (room for the curves on the cell edges).
const TEXELS: usize = 3;

/// The map's cells and texture, and the job computing the next ones.
#[derive(Default)]
pub struct WorkspaceMap {
    texture: Option<egui::TextureHandle>,
    /// α outer, β inner, as [`sweep::analyse_tilts`] makes them.
    cells: Vec<TiltCell>,
    classes: Vec<CellClass>,
    job: Option<Job>,
    /// The mechanism version and z the job (or, with none running, the texture) is of.
    of_key: Option<MapKey>,
    /// The mechanism version the texture shows.
    shown_version: Option<u64>,
    /// Where the map's square was drawn last (for tests).
    square: Option<Rect>,
    /// Wakes the window when a map arrives.
    waker: Waker,
    /// What the map colours each cell by (remembered between runs).
    quantity: MapQuantity,
    /// The crosstalk map being computed, and the last one with what it is of (largest
    /// off-diagonal X of each [`CROSSTALK_CELLS`]² cell, m).
    crosstalk_job: Option<crosstalk_map::Job>,
    crosstalk: Option<(CrosstalkKey, Vec<Option<f64>>)>,
    /// What the texture shows: the quantity, the cells' version, the crosstalk's key, the ICI
    /// scale (as bits).
    painted: Option<PaintKey>,
    /// The colour scale of the texture's quantity.
    scale: IciColormap,
}

/// What a crosstalk map is of: the mechanism version, z and the PD gains (as bits).
type CrosstalkKey = (u64, u64, [u64; 2]);

/// What the texture shows: the quantity, the cells' version, the crosstalk's key, the ICI
/// scale (as bits).
type PaintKey = (MapQuantity, Option<u64>, Option<CrosstalkKey>, [u64; 2]);

impl WorkspaceMap {
    pub fn new(waker: Waker, quantity: MapQuantity) -> Self {
        Self {
            waker,
            quantity,
            ..Self::default()
        }
    }

    /// What the map colours each cell by.
    pub fn quantity(&self) -> MapQuantity {
        self.quantity
    }

    /// Whether the map has been computed.
    pub fn ready(&self) -> bool {
        self.texture.is_some()
    }

    /// Where the map's square was drawn last: α from −60° at its left, β from −60° at its bottom.
    pub fn square(&self) -> Option<Rect> {
        self.square
    }

    /// Whether a worker is computing it (its worker wakes the window when it is done).
    pub fn computing(&self) -> bool {
        self.job.is_some()
    }

    /// Whether a worker is computing the crosstalk map.
    pub fn computing_crosstalk(&self) -> bool {
        self.crosstalk_job.is_some()
    }

    /// Starts the computation for the session's mechanism (and, with inclined rails, its z), if
    /// it is not the one shown. A job for an older key is cancelled: its worker stops at its
    /// next row.
    pub fn follow(&mut self, session: &Session) {
        let mech = session.mechanism();
        let key = MapKey {
            version: session.mechanism_version(),
            z_bits: (!mech.maps_hold_for_any_z()).then(|| session.pose().z_m.to_bits()),
        };
        if self.of_key == Some(key) {
            return;
        }
        // Only z moved (a trajectory heaving with inclined rails): let the running map finish,
        // then the next frame starts the one for the z of then. One worker at a time, so a
        // playing trajectory cannot queue a sweep a frame.
        if self.job.as_ref().is_some_and(|j| j.version == key.version) {
            return;
        }
        self.of_key = Some(key);
        if let Some(old) = self.job.take() {
            old.cancel();
        }
        self.job = Some(start(
            mech.clone(),
            session.pose().z_m,
            key.version,
            self.waker.clone(),
        ));
    }

    /// Starts the crosstalk map for the session's mechanism, z and Simulate gains when it is
    /// shown and not the one held. A job for another key is cancelled (dropped): a stale map
    /// would hold the cores for tens of seconds in a debug build.
    fn follow_crosstalk(&mut self, session: &Session, gains: &PdGains) {
        if self.quantity != MapQuantity::Crosstalk {
            return;
        }
        let key = self.crosstalk_key(session, gains);
        if self.crosstalk.as_ref().is_some_and(|(k, _)| *k == key)
            || self.crosstalk_job.as_ref().is_some_and(|j| j.key == key)
        {
            return;
        }
        self.crosstalk_job = Some(crosstalk_map::start(
            session.mechanism().clone(),
            session.pose().z_m,
            *gains,
            key,
            self.waker.clone(),
        ));
    }

    fn crosstalk_key(&self, session: &Session, gains: &PdGains) -> CrosstalkKey {
        let mech = session.mechanism();
        let z = if mech.geometry.rails_vertical() {
            0
        } else {
            session.pose().z_m.to_bits()
        };
        (
            session.mechanism_version(),
            z,
            [
                gains.kp_n_per_m[0].to_bits(),
                gains.kd_ns_per_m[0].to_bits(),
            ],
        )
    }

    /// Whether the crosstalk map of the session's mechanism, z and `gains` is held (for tests).
    pub fn crosstalk_ready(&self, session: &Session, gains: &PdGains) -> bool {
        let key = self.crosstalk_key(session, gains);
        self.crosstalk.as_ref().is_some_and(|(k, _)| *k == key)
    }

    /// The mechanism version of the map on screen (for tests: it catches up with the session's).
    pub fn shown_version(&self) -> Option<u64> {
        self.shown_version
    }

    /// Whether the map shown is of another mechanism or z than the session's (a new one is on
    /// its way).
    pub fn stale(&self) -> bool {
        self.job.is_some() && self.texture.is_some()
    }

    fn poll(
        &mut self,
        ctx: &egui::Context,
        session: &Session,
        colormap: &IciColormap,
        gains: &PdGains,
    ) {
        if let Some(job) = &self.job
            && let Some((cells, classes)) = job.try_take()
        {
            self.shown_version = Some(job.version);
            self.job = None;
            self.classes = classes;
            self.cells = cells;
        }
        if let Some(job) = &self.crosstalk_job
            && let Some(values) = job.try_take()
        {
            self.crosstalk = Some((job.key, values));
            self.crosstalk_job = None;
        }
        if self.cells.len() != MAP_CELLS * MAP_CELLS {
            return;
        }
        let quantity = self.quantity;
        let crosstalk_key = self.crosstalk.as_ref().map(|(k, _)| *k);
        let key = (
            quantity,
            self.shown_version,
            crosstalk_key,
            [colormap.min.to_bits(), colormap.max.to_bits()],
        );
        if self.painted == Some(key) && self.texture.is_some() {
            return;
        }
        self.painted = Some(key);
        // Each cell's value of the quantity (None: the class's colour, or grey while the
        // crosstalk is computed), and the scale.
        let wanted = self.crosstalk_key(session, gains);
        let crosstalk = self
            .crosstalk
            .as_ref()
            .filter(|(k, _)| *k == wanted)
            .map(|(_, v)| v);
        let values: Vec<Option<f64>> = match quantity {
            MapQuantity::Ici => self.classes.iter().map(|c| c.ici()).collect(),
            MapQuantity::Kappa => self
                .cells
                .iter()
                .zip(&self.classes)
                .map(|(cell, c)| {
                    c.has_coupling()
                        .then(|| largest_kappa(&cell.result.joint_mass_kg))
                })
                .collect(),
            MapQuantity::Crosstalk => (0..MAP_CELLS * MAP_CELLS)
                .map(|k| {
                    let x = crosstalk_at(crosstalk?, k / MAP_CELLS, k % MAP_CELLS)?;
                    self.classes[k].has_coupling().then_some(x * 1e6)
                })
                .collect(),
        };
        self.scale = match quantity {
            MapQuantity::Ici => *colormap,
            MapQuantity::Kappa => IciColormap { min: 0.0, max: 1.0 },
            MapQuantity::Crosstalk => {
                // Saturating at the 95th percentile of the cells where the ICI is meaningful
                // (the workspace in use): X runs up without bound towards the singular curve,
                // and the band where some M_i ≤ 0 would otherwise set the scale.
                let valid = values
                    .iter()
                    .zip(&self.classes)
                    .filter(|(_, c)| c.ici().is_some())
                    .filter_map(|(v, _)| *v);
                let top = percentile(valid, 0.95).unwrap_or(1.0).max(1e-9);
                IciColormap { min: 0.0, max: top }
            }
        };
        let edges = edges(&self.cells);
        // The cells and both curves go into one texture, TEXELS a cell: painting hundreds of
        // curve segments every frame cost a fifth of the window's frame on lavapipe.
        // Image rows run top to bottom: β from +60° down; columns α from −60°.
        let side = MAP_CELLS * TEXELS;
        let mut pixels = vec![Color32::BLACK; side * side];
        for row in 0..MAP_CELLS {
            let j = MAP_CELLS - 1 - row;
            for i in 0..MAP_CELLS {
                let k = i * MAP_CELLS + j;
                let c = match (values[k], self.classes[k]) {
                    (Some(v), _) => {
                        let [r, g, b] = self.scale.srgb8(v);
                        Color32::from_rgb(r, g, b)
                    }
                    // A cell with coupling but no value (yet): the crosstalk is being computed,
                    // or its loop does not settle there.
                    (None, class) if quantity != MapQuantity::Ici && class.has_coupling() => {
                        UNREACHABLE
                    }
                    (None, class) => colour(class, colormap),
                };
                for dy in 0..TEXELS {
                    let start = (row * TEXELS + dy) * side + i * TEXELS;
                    pixels[start..start + TEXELS].fill(c);
                }
            }
        }
        // The curves along the cell edges, two texels wide; the singular one over the other.
        for curve in [Curve::Dominance, Curve::Singular] {
            let c = match curve {
                Curve::Dominance => Color32::WHITE,
                Curve::Singular => SINGULAR,
            };
            for (_, a, b) in edges.iter().filter(|e| e.0 == curve) {
                // Corner (i, j) is texel column i·TEXELS and row (MAP_CELLS − j)·TEXELS.
                let (x0, y0) = (a.0 * TEXELS, (MAP_CELLS - a.1) * TEXELS);
                let (x1, y1) = (b.0 * TEXELS, (MAP_CELLS - b.1) * TEXELS);
                for x in x0.min(x1).saturating_sub(1)..=x0.max(x1).min(side - 1) {
                    for y in y0.min(y1).saturating_sub(1)..=y0.max(y1).min(side - 1) {
                        let on_line = (x0 == x1 && (x + 1 == x0 || x == x0))
                            || (y0 == y1 && (y + 1 == y0 || y == y0));
                        if on_line {
                            pixels[y * side + x] = c;
                        }
                    }
                }
            }
        }
        let image = egui::ColorImage::new([side, side], pixels);
        self.texture = Some(ctx.load_texture("workspace-map", image, egui::TextureOptions::LINEAR));
    }

    /// The pane: the map of the session's mechanism, its crosstalk under `gains` (the Simulate
    /// tab's) when that is the quantity shown.
    fn draw(
        &mut self,
        ui: &mut egui::Ui,
        session: &mut Session,
        colormap: &IciColormap,
        gains: &PdGains,
    ) {
        self.follow(session);
        self.follow_crosstalk(session, gains);
        self.poll(ui.ctx(), session, colormap, gains);
        let quantity = self.quantity;
        let at = if session.mechanism().maps_hold_for_any_z() {
            "any z".to_owned()
        } else {
            format!("z = {:.1} mm", session.pose().z_m * 1e3)
        };
        let (what, detail) = match quantity {
            MapQuantity::Ici => (
                format!("largest ICI ({at})"),
                format!("The largest ICI_i over α, β ∈ ±{MAP_HALF_DEG}°, on the 3D view's scale"),
            ),
            MapQuantity::Kappa => (
                format!("largest κ_ij ({at})"),
                "The largest κ_ij = |M_g(i,j)| / M_g(j,j) over i ≠ j, on [0, 1]".to_owned(),
            ),
            MapQuantity::Crosstalk => (
                if self.crosstalk_ready(session, gains) {
                    format!("largest X_ij, µm ({at})")
                } else {
                    "largest X_ij: computing…".to_owned()
                },
                format!(
                    "The largest disturbance X_ij of one leg by a 1 mm set-point step of another, \
                     linearised, under slider PD with the Simulate tab's gains (K_p {:.0} N/m, \
                     K_d {:.1} N·s/m), on a 2° grid; the colours saturate at the 95th percentile \
                     of the cells where the ICI is meaningful",
                    gains.kp_n_per_m[0], gains.kd_ns_per_m[0]
                ),
            ),
        };
        ui.horizontal(|ui| {
            for q in MapQuantity::ALL {
                ui.selectable_value(&mut self.quantity, q, q.name())
                    .on_hover_text(q.help());
            }
            ui.label(what).on_hover_text(detail);
        });
        let Some(tex) = self.texture.clone() else {
            ui.label("computing…");
            return;
        };
        let avail = ui.available_size();
        let side = (avail.y - 22.0)
            .min(avail.x - 150.0)
            .clamp(80.0, 400.0)
            .floor();
        // The whole height there is, whatever the square's side: a panel sized by its content
        // would otherwise shrink to the map, which then shrinks with it, frame after frame.
        let (outer, response) = ui.allocate_exact_size(
            egui::vec2(side + 150.0, avail.y.max(side + 22.0)),
            Sense::click_and_drag(),
        );
        let rect = Rect::from_min_size(outer.min + egui::vec2(30.0, 7.0), Vec2::splat(side - 7.0));
        self.square = Some(rect);
        let painter = ui.painter_at(outer);
        painter.image(
            tex.id(),
            rect,
            Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
            Color32::WHITE,
        );
        let to_screen = |a_deg: f64, b_deg: f64| {
            egui::pos2(
                rect.left() + ((a_deg + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.width(),
                rect.bottom()
                    - ((b_deg + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.height(),
            )
        };
        let to_degrees = |p: Pos2| {
            (
                -MAP_HALF_DEG
                    + (p.x - rect.left()) as f64 / rect.width() as f64 * 2.0 * MAP_HALF_DEG,
                -MAP_HALF_DEG
                    + (rect.bottom() - p.y) as f64 / rect.height() as f64 * 2.0 * MAP_HALF_DEG,
            )
        };
        map_grid::axes(&painter, rect, ui.visuals().text_color());
        let limits = map_grid::limit_entries([session.mechanism()]);
        map_grid::legend(
            &painter,
            rect,
            &self.scale,
            ui.visuals().text_color(),
            &limits,
        );
        // The trajectory's path, and the current pose.
        if let Some(t) = session.trajectory() {
            let path: Vec<Pos2> = t
                .rows
                .iter()
                .map(|r| to_screen(r.alpha.to_degrees(), r.beta.to_degrees()))
                .collect();
            painter.add(egui::Shape::line(
                path.clone(),
                Stroke::new(3.0, Color32::BLACK),
            ));
            painter.add(egui::Shape::line(path, Stroke::new(1.5, Color32::WHITE)));
        }
        let pose = session.pose();
        let here = to_screen(pose.alpha_rad.to_degrees(), pose.beta_rad.to_degrees());
        painter.circle_stroke(here, 5.0, Stroke::new(2.0, Color32::WHITE));
        painter.circle_stroke(here, 7.0, Stroke::new(1.5, Color32::BLACK));
        let over_map = |p: Pos2| rect.contains(p);
        if let Some(p) = response.hover_pos().filter(|p| over_map(*p)) {
            let (a, b) = to_degrees(p);
            let text = self.readout(a, b);
            response.clone().on_hover_text_at_pointer(text);
        }
        if (response.clicked() || response.dragged())
            && let Some(p) = response.interact_pointer_pos()
            && !session.pose_locked()
        {
            let p = rect.clamp(p);
            let (a, b) = to_degrees(p);
            session.move_to(Pose::new(a.to_radians(), b.to_radians(), pose.z_m));
        }
    }

    /// The cell nearest to (α, β) in degrees.
    fn cell_at(&self, a_deg: f64, b_deg: f64) -> Option<(usize, usize)> {
        let index = |v: f64| {
            let k = ((v + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG) * (MAP_CELLS - 1) as f64).round();
            (0.0..MAP_CELLS as f64).contains(&k).then_some(k as usize)
        };
        Some((index(a_deg)?, index(b_deg)?))
    }

    /// What the hover shows at (α, β): the cell's values, or why there are none.
    fn readout(&self, a_deg: f64, b_deg: f64) -> String {
        let head = format!(
            "α = {}°, β = {}°",
            unsigned_zero(a_deg, 1),
            unsigned_zero(b_deg, 1)
        );
        let Some((i, j)) = self.cell_at(a_deg, b_deg) else {
            return head;
        };
        let k = i * MAP_CELLS + j;
        let (Some(cell), Some(class)) = (self.cells.get(k), self.classes.get(k)) else {
            return head;
        };
        let r = &cell.result;
        // The crosstalk of the nearest cell of its coarser grid, where it has been computed.
        let crosstalk = self
            .crosstalk
            .as_ref()
            .and_then(|(_, v)| crosstalk_at(v, i, j));
        let values = || {
            let mut text = format!(
                "ICI {:.3} / {:.3} / {:.3}\nM_i {:.4} / {:.4} / {:.4} kg\nlargest κ_ij {:.3}",
                r.ici[0],
                r.ici[1],
                r.ici[2],
                r.dominance_kg[0],
                r.dominance_kg[1],
                r.dominance_kg[2],
                largest_kappa(&r.joint_mass_kg)
            );
            if let Some(x) = crosstalk {
                text += &format!("\nlargest crosstalk {:.1} µm (1 mm step)", x * 1e6);
            }
            text
        };
        match class {
            CellClass::Invalid(PoseClass::Unreachable) => format!("{head}\na leg cannot reach"),
            CellClass::Invalid(PoseClass::OffRails) => {
                format!("{head}\na slider is beyond its rail's end")
            }
            CellClass::Invalid(PoseClass::BeyondSingularity) => {
                format!("{head}\nbeyond the singularity of J (det J < 0)")
            }
            CellClass::Invalid(PoseClass::NearSingular) => {
                format!("{head}\nJ near-singular\n{}", values())
            }
            CellClass::Invalid(PoseClass::JointLimit) => {
                format!("{head}\na joint beyond its range (the pose's readouts say which)")
            }
            CellClass::Invalid(PoseClass::Interference) => {
                format!("{head}\ntwo parts meet (the pose's readouts say which)")
            }
            CellClass::Invalid(PoseClass::DriveForce) => {
                format!(
                    "{head}\na drive holds more than its force here\n{}",
                    values()
                )
            }
            CellClass::Invalid(_) => {
                format!("{head}\nM_i ≤ 0: not diagonally dominant\n{}", values())
            }
            CellClass::Valid(_) => format!("{head}\n{}", values()),
        }
    }
}

/// A cell corner: column from the left, row from the bottom.
type Corner = (usize, usize);

/// One cell edge of a curve.
type Edge = (Curve, Corner, Corner);

/// The two curves drawn on the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Curve {
    /// min M_i = 0.
    Dominance,
    /// det J = 0.
    Singular,
}

/// The cell edges where min M_i or det J changes sign, as pairs of cell corners (column, row
/// from the bottom).
fn edges(cells: &[TiltCell]) -> Vec<Edge> {
    let value = |curve: Curve, k: usize| {
        let r = &cells[k].result;
        (r.reachable && r.regular).then(|| match curve {
            Curve::Dominance => r.dominance_kg.iter().copied().fold(f64::MAX, f64::min),
            Curve::Singular => r.det_j,
        })
    };
    let changes = |curve, a, b| matches!((value(curve, a), value(curve, b)), (Some(x), Some(y)) if (x > 0.0) != (y > 0.0));
    let mut out = Vec::new();
    if cells.len() != MAP_CELLS * MAP_CELLS {
        return out;
    }
    for curve in [Curve::Dominance, Curve::Singular] {
        for i in 0..MAP_CELLS {
            for j in 0..MAP_CELLS {
                let k = i * MAP_CELLS + j;
                if i + 1 < MAP_CELLS && changes(curve, k, k + MAP_CELLS) {
                    // The edge between columns i and i + 1, along row j.
                    out.push((curve, (i + 1, j), (i + 1, j + 1)));
                }
                if j + 1 < MAP_CELLS && changes(curve, k, k + 1) {
                    // The edge between rows j and j + 1, along column i.
                    out.push((curve, (i, j + 1), (i + 1, j + 1)));
                }
            }
        }
    }
    out
}

/// The crosstalk (m) of the cell of the coarser crosstalk grid nearest to the map's cell (i, j).
fn crosstalk_at(values: &[Option<f64>], i: usize, j: usize) -> Option<f64> {
    let near = |k| nearest_index(k, MAP_CELLS, CROSSTALK_CELLS);
    *values.get(near(i) * CROSSTALK_CELLS + near(j))?
}

/// What a map is of: the mechanism's version and, with inclined rails, the z (as bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct MapKey {
    version: u64,
    z_bits: Option<u64>,
}

impl crate::ui::context::Panel for WorkspaceMap {
    fn ui(&mut self, ui: &mut egui::Ui, cx: &mut crate::ui::context::PanelContext<'_>) {
        let gains = cx.gains;
        self.draw(ui, cx.session, cx.colormap, &gains);
    }
}
