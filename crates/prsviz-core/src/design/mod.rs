//! Global coupling indices of a design over a workspace region, and sweeps over designs
//! (docs/design-study.md). Beside `sweep.rs`: it reuses the vectorised kernel through
//! [`crate::sweep::analyse_tilts`] and knows nothing of the CLI or the window.

pub mod optimise;
pub mod table;

use crate::human::Num;
use std::fmt;

use rayon::prelude::*;
use serde::Serialize;

use crate::model::{AnalysisOptions, Mechanism, Pose};
use crate::simulate::PdGains;
use crate::sweep::{self, Axis, TiltCell};

/// The workspace a design is judged over: a grid of α, β and z, and whether its crosstalk is
/// judged too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    pub alpha: Axis,
    pub beta: Axis,
    /// `None`: the design's own home height (one z).
    pub z: Option<Axis>,
    /// The slider PD gains of the crosstalk indices ([`GlobalIndices::crosstalk_max_m`]);
    /// `None` leaves them out. Off by default: the linearised crosstalk of a cell costs about
    /// 26 µs, ten to twenty times all the other indices of that cell together.
    pub crosstalk_gains: Option<PdGains>,
}

/// The crosstalk indices' default gains: `prsviz crosstalk`'s, K_p = 2000 N/m and
/// K_d = 4 N·s/m on every slider (an underdamped drive whose coupling rings,
/// docs/crosstalk.md).
pub const CROSSTALK_GAINS: PdGains = PdGains {
    kp_n_per_m: [2000.0; 3],
    kd_ns_per_m: [4.0; 3],
};

/// The crosstalk indices' set-point step (m): 1 mm. The linearised X is proportional to the
/// step, so they read per millimetre of step.
pub const CROSSTALK_STEP_M: f64 = 1e-3;

impl Default for Region {
    /// α, β ∈ ±10° on a 21 × 21 grid at the home height, without the crosstalk.
    fn default() -> Self {
        let ten = 10f64.to_radians();
        let axis = Axis {
            start: -ten,
            stop: ten,
            count: 21,
        };
        Self {
            alpha: axis,
            beta: axis,
            z: None,
            crosstalk_gains: None,
        }
    }
}

impl Region {
    /// The z axis for `mech`: the region's, or its home height.
    pub fn z_axis(&self, mech: &Mechanism) -> Axis {
        self.z.unwrap_or(Axis::single(mech.geometry.home_z_m))
    }

    /// Cells in the region.
    pub fn cells(&self) -> usize {
        self.alpha.count * self.beta.count * self.z.map_or(1, |z| z.count)
    }
}

/// A design's global coupling indices over a region. Over the *usable* cells (every leg
/// reaches, rail ends included; J is regular: not near-singular and on home's side of the
/// singularity; every M_i > 0; with a built machine's limits, no limit broken); `None` where
/// no cell is usable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct GlobalIndices {
    /// The mean over cells of max_i ICI_i.
    pub ici_mean: Option<f64>,
    /// The max over cells of max_i ICI_i.
    pub ici_max: Option<f64>,
    /// The min over cells and legs of M_i (kg).
    pub dominance_min_kg: Option<f64>,
    /// The min over cells of |det J| (m²).
    pub detj_min_m2: Option<f64>,
    /// Usable cells / all cells.
    pub usable_fraction: f64,
    /// The mean over cells of max_i ρ_i, ρ_i = M_g(i,i)·(M_g⁻¹)(i,i): the ratio of leg i's
    /// inertia with the other legs locked to that with them free; ≥ 1, and 1 exactly when leg i
    /// is decoupled.
    pub rho_mean: Option<f64>,
    /// The mean over cells of the 2-norm condition number of M_g.
    pub cond_mean: Option<f64>,
    /// The mean over cells of the largest off-diagonal entry of the linearised crosstalk
    /// matrix X (m) of a [`CROSSTALK_STEP_M`] step under slider PD with
    /// [`Region::crosstalk_gains`] (docs/crosstalk.md): the worst disturbance of one leg by
    /// another's step. `None` when not asked for, with no usable cell, or where the loop does
    /// not settle at some usable cell (a design that cannot be held there has no bounded
    /// crosstalk).
    pub crosstalk_mean_m: Option<f64>,
    /// The max over cells of the same.
    pub crosstalk_max_m: Option<f64>,
    /// With a built machine's limits (docs/real-machine.md): the area of the region every limit
    /// allows over the area the ideal machine could use there (its usable cells, weighted as
    /// the means are); the other indices are over the first. `None` without limits (the key is
    /// absent) or where the ideal machine has no usable cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub real_fraction: Option<f64>,
    /// With limits: the kind of limit that removes the most of that area (`spherical`,
    /// `revolute`, `interference`, `force`), absent where none removes any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limit_removing_most: Option<&'static str>,
    pub cells: usize,
    pub usable_cells: usize,
}

/// The kinds of limit, as [`GlobalIndices::limit_removing_most`] names them.
pub const LIMIT_KINDS: [&str; 4] = ["spherical", "revolute", "interference", "force"];

/// The index a mechanism with a built machine's limits adds to [`INDEX_NAMES`].
pub const REAL_FRACTION: &str = "real_fraction";

/// The indices of `mech`'s designs, in the order of the CSV columns and JSON keys:
/// [`INDEX_NAMES`], and [`REAL_FRACTION`] where its file sets limits (so a design study of a
/// mechanism without them is as it was).
pub fn index_names(mech: &Mechanism) -> Vec<&'static str> {
    let mut names = INDEX_NAMES.to_vec();
    if crate::model::RealLimits::apply_to(mech) {
        names.push(REAL_FRACTION);
    }
    names
}

/// The index names, in the order of the CSV columns and JSON keys.
pub const INDEX_NAMES: [&str; 9] = [
    "ici_mean",
    "ici_max",
    "dominance_min_kg",
    "detj_min_m2",
    "usable_fraction",
    "rho_mean",
    "cond_mean",
    "crosstalk_mean_m",
    "crosstalk_max_m",
];

/// Whether the index needs the crosstalk computed ([`Region::crosstalk_gains`]).
pub fn is_crosstalk_index(name: &str) -> bool {
    name.starts_with("crosstalk_")
}

/// An index as a person reads it, with its unit: the window's tables and plot axes show these;
/// files and programs use [`INDEX_NAMES`]. `None` for a name that is not an index.
pub fn index_label(name: &str) -> Option<&'static str> {
    Some(match name {
        "ici_mean" => "mean ICI",
        "ici_max" => "largest ICI",
        "dominance_min_kg" => "least M_i (kg)",
        "detj_min_m2" => "least |det J| (m²)",
        "usable_fraction" => "usable fraction",
        "rho_mean" => "mean ρ",
        "cond_mean" => "mean cond(M_g)",
        "crosstalk_mean_m" => "mean crosstalk (m)",
        "crosstalk_max_m" => "largest crosstalk (m)",
        "real_fraction" => "real fraction",
        _ => return None,
    })
}

impl GlobalIndices {
    /// An index by its name (as in [`INDEX_NAMES`]).
    pub fn get(&self, name: &str) -> Option<f64> {
        match name {
            "ici_mean" => self.ici_mean,
            "ici_max" => self.ici_max,
            "dominance_min_kg" => self.dominance_min_kg,
            "detj_min_m2" => self.detj_min_m2,
            "usable_fraction" => Some(self.usable_fraction),
            "rho_mean" => self.rho_mean,
            "cond_mean" => self.cond_mean,
            "crosstalk_mean_m" => self.crosstalk_mean_m,
            "crosstalk_max_m" => self.crosstalk_max_m,
            "real_fraction" => self.real_fraction,
            _ => None,
        }
    }
}

/// A symmetric matrix's upper triangle, (0,0), (0,1), (0,2), (1,1), (1,2), (2,2): the form
/// [`inertia_ratios_and_condition`] and the sweep kernel keep M_g in.
pub fn upper_triangle(m: &nalgebra::Matrix3<f64>) -> [f64; 6] {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 2)],
    ]
}

/// ρ_i = M_g(i,i)·(M_g⁻¹)(i,i) for each leg, and the 2-norm condition number of M_g, from its
/// upper triangle (00, 01, 02, 11, 12, 22). M_g is symmetric positive definite where J is
/// regular, so its eigenvalues are real and positive: the condition number is λ_max / λ_min,
/// from the closed form of a symmetric 3 × 3 matrix's eigenvalues. `None` if M_g is singular.
pub fn inertia_ratios_and_condition(m: &[f64; 6]) -> Option<([f64; 3], f64)> {
    let [a, b, c, d, e, f] = *m;
    // Cofactors of [[a, b, c], [b, d, e], [c, e, f]].
    let c00 = d * f - e * e;
    let c11 = a * f - c * c;
    let c22 = a * d - b * b;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let det = a * c00 + b * c01 + c * c02;
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    let rho = [a * c00 / det, d * c11 / det, f * c22 / det];
    let eig = symmetric_eigenvalues(m).map(f64::abs);
    let hi = eig[0].max(eig[1]).max(eig[2]);
    let lo = eig[0].min(eig[1]).min(eig[2]);
    Some((rho, hi / lo))
}

/// The eigenvalues of the symmetric matrix [[a, b, c], [b, d, e], [c, e, f]], ascending, by the
/// trigonometric closed form (Smith 1961).
fn symmetric_eigenvalues(m: &[f64; 6]) -> [f64; 3] {
    let [a, b, c, d, e, f] = *m;
    let p1 = b * b + c * c + e * e;
    let q = (a + d + f) / 3.0;
    if p1 == 0.0 {
        let mut v = [a, d, f];
        v.sort_by(f64::total_cmp);
        return v;
    }
    let (aa, dd, ff) = (a - q, d - q, f - q);
    let p2 = aa * aa + dd * dd + ff * ff + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    // B = (A − qI)/p; r = det(B)/2, clamped to [−1, 1] against rounding.
    let det_b = (aa * (dd * ff - e * e) - b * (b * ff - e * c) + c * (b * e - dd * c)) / p.powi(3);
    let r = (det_b / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let mid = 3.0 * q - hi - lo;
    [lo, mid, hi]
}

/// Whether a cell analysed at `z_m` is usable (see [`GlobalIndices`]): the one rule,
/// [`crate::model::PoseClass`], rail ends checked at `z_m`.
fn usable(mech: &Mechanism, cell: &TiltCell, z_m: f64) -> bool {
    cell.class_at(mech, z_m).is_usable()
}

/// The weight of node `k` of `count` in the area of the region: the trapezoidal rule's, half
/// at each end of an axis (so a corner counts a quarter), 1 on an axis of one value. The means
/// are then means over the region's area, not over its nodes: a node mean gives the region's
/// edges a share that shrinks only as 1/count and so moves with the grid (at the optimum of
/// docs/cli.md, cond_mean by 2.3 % from 21 × 21 to 81 × 81); the area mean converges as 1/count².
pub fn trapezoid_weight(k: usize, count: usize) -> f64 {
    if count > 1 && (k == 0 || k + 1 == count) {
        0.5
    } else {
        1.0
    }
}

/// Running sums over the usable cells (the means weighted by [`trapezoid_weight`]).
#[derive(Clone, Copy, Debug)]
struct Sums {
    cells: usize,
    usable: usize,
    /// The usable cells' weights, summed.
    weight: f64,
    ici: f64,
    ici_max: f64,
    dominance_min: f64,
    detj_min: f64,
    rho: f64,
    cond: f64,
    /// Σ w·(largest off-diagonal X) and its max, over the usable cells; whether some usable
    /// cell's loop did not settle.
    crosstalk: f64,
    crosstalk_max: f64,
    crosstalk_failed: bool,
    /// The weight of the cells the ideal machine could use (usable without the limits), and of
    /// those each kind of limit removes ([`LIMIT_KINDS`]' order).
    ideal_weight: f64,
    removed: [f64; 4],
}

/// A cell's crosstalk, as [`Sums::add`] takes it: not asked for, the largest off-diagonal X
/// (m), or a loop that does not settle.
#[derive(Clone, Copy, Debug)]
enum CellCrosstalk {
    NotAsked,
    Largest(f64),
    Failed,
}

impl Sums {
    const EMPTY: Self = Self {
        cells: 0,
        usable: 0,
        weight: 0.0,
        ici: 0.0,
        ici_max: f64::NEG_INFINITY,
        dominance_min: f64::INFINITY,
        detj_min: f64::INFINITY,
        rho: 0.0,
        cond: 0.0,
        crosstalk: 0.0,
        crosstalk_max: f64::NEG_INFINITY,
        crosstalk_failed: false,
        ideal_weight: 0.0,
        removed: [0.0; 4],
    };

    /// Adds a cell at height `z_m` with weight `w`; `crosstalk(z_m)` gives its crosstalk
    /// (asked only of a usable cell).
    fn add(
        &mut self,
        mech: &Mechanism,
        real: Option<&crate::model::RealLimits>,
        cell: &TiltCell,
        z_m: f64,
        w: f64,
        crosstalk: &mut dyn FnMut(f64) -> CellCrosstalk,
    ) {
        self.cells += 1;
        if !usable(mech, cell, z_m) {
            return;
        }
        self.ideal_weight += w;
        // A built machine's limits take the cell out of the region where one binds (the
        // cell is usable by the ideal machine, so every limit it breaks is what removes it).
        if let Some(real) = real {
            let pose = Pose::new(cell.alpha_rad, cell.beta_rad, z_m);
            if let Ok(k) = crate::model::Kinematics::at(mech, pose)
                && let Some(limit) = real.at_pose(mech, &k).binding()
            {
                let kind = match limit {
                    crate::model::Limit::Joint(crate::model::JointViolation::Spherical {
                        ..
                    }) => 0,
                    crate::model::Limit::Joint(_) => 1,
                    crate::model::Limit::Interference { .. } => 2,
                    crate::model::Limit::Force { .. } => 3,
                };
                self.removed[kind] += w;
                return;
            }
        }
        let r = &cell.result;
        let Some((rho, cond)) = inertia_ratios_and_condition(&r.joint_mass_kg) else {
            return;
        };
        match crosstalk(z_m) {
            CellCrosstalk::NotAsked => {}
            CellCrosstalk::Largest(x) => {
                self.crosstalk += w * x;
                self.crosstalk_max = self.crosstalk_max.max(x);
            }
            CellCrosstalk::Failed => self.crosstalk_failed = true,
        }
        self.usable += 1;
        self.weight += w;
        let ici = r.ici[0].max(r.ici[1]).max(r.ici[2]);
        self.ici += w * ici;
        self.ici_max = self.ici_max.max(ici);
        for m in r.dominance_kg {
            self.dominance_min = self.dominance_min.min(m);
        }
        self.detj_min = self.detj_min.min(r.det_j.abs());
        self.rho += w * rho[0].max(rho[1]).max(rho[2]);
        self.cond += w * cond;
    }

    fn merge(a: Self, b: Self) -> Self {
        Self {
            cells: a.cells + b.cells,
            usable: a.usable + b.usable,
            weight: a.weight + b.weight,
            ici: a.ici + b.ici,
            ici_max: a.ici_max.max(b.ici_max),
            dominance_min: a.dominance_min.min(b.dominance_min),
            detj_min: a.detj_min.min(b.detj_min),
            rho: a.rho + b.rho,
            cond: a.cond + b.cond,
            crosstalk: a.crosstalk + b.crosstalk,
            crosstalk_max: a.crosstalk_max.max(b.crosstalk_max),
            crosstalk_failed: a.crosstalk_failed || b.crosstalk_failed,
            ideal_weight: a.ideal_weight + b.ideal_weight,
            removed: std::array::from_fn(|k| a.removed[k] + b.removed[k]),
        }
    }

    fn indices(&self, crosstalk_asked: bool, limits: bool) -> GlobalIndices {
        let n = self.weight;
        let some = |x: f64| (self.usable > 0).then_some(x);
        let crosstalk = |x: f64| (crosstalk_asked && !self.crosstalk_failed).then_some(x);
        GlobalIndices {
            ici_mean: some(self.ici / n),
            ici_max: some(self.ici_max),
            dominance_min_kg: some(self.dominance_min),
            detj_min_m2: some(self.detj_min),
            usable_fraction: if self.cells == 0 {
                0.0
            } else {
                self.usable as f64 / self.cells as f64
            },
            rho_mean: some(self.rho / n),
            cond_mean: some(self.cond / n),
            crosstalk_mean_m: some(self.crosstalk / n).and_then(crosstalk),
            crosstalk_max_m: some(self.crosstalk_max).and_then(crosstalk),
            real_fraction: (limits && self.ideal_weight > 0.0)
                .then(|| self.weight / self.ideal_weight),
            limit_removing_most: limits
                .then(|| {
                    let (k, most) = self
                        .removed
                        .iter()
                        .enumerate()
                        .fold((0, 0.0), |b, (k, &x)| if x > b.1 { (k, x) } else { b });
                    (most > 0.0).then_some(LIMIT_KINDS[k])
                })
                .flatten(),
            cells: self.cells,
            usable_cells: self.usable,
        }
    }
}

/// The global indices of `mech` over `region`. With vertical rails each tilt is analysed once
/// for every z; with inclined rails once per z. Rows are analysed and summed in parallel.
pub fn evaluate(mech: &Mechanism, region: &Region) -> GlobalIndices {
    let options = AnalysisOptions::default();
    // A built machine's limits, made once (docs/real-machine.md): the indices are over the
    // region they allow.
    let real = crate::model::RealLimits::of(mech);
    let real = real.as_ref();
    let z_axis = region.z_axis(mech);
    let zs: Vec<(f64, f64)> = z_axis
        .values()
        .into_iter()
        .enumerate()
        .map(|(k, z)| (z, trapezoid_weight(k, z_axis.count)))
        .collect();
    // Each α row is analysed and summed at once, rows in parallel, then merged in α order: the
    // same sums, to the last bit, however the threads share the work (the optimiser's
    // determinism depends on it).
    let sum_at = |z_analysed: f64, zs: &[(f64, f64)]| {
        sweep::map_tilt_rows(
            mech,
            &region.alpha,
            &region.beta,
            z_analysed,
            &options,
            |i, row| {
                let mut s = Sums::EMPTY;
                let wa = trapezoid_weight(i, region.alpha.count);
                for (j, cell) in row.iter().enumerate() {
                    let wab = wa * trapezoid_weight(j, region.beta.count);
                    // With vertical rails X does not depend on z (M_g, J and K_geo do not):
                    // computed once a tilt, at its first usable height.
                    let mut once = None;
                    let mut crosstalk = |z: f64| match region.crosstalk_gains {
                        None => CellCrosstalk::NotAsked,
                        Some(gains) => *once.get_or_insert_with(|| {
                            cell_crosstalk(
                                mech,
                                Pose::new(cell.alpha_rad, cell.beta_rad, z),
                                &gains,
                            )
                        }),
                    };
                    for &(z, wz) in zs {
                        s.add(mech, real, cell, z, wab * wz, &mut crosstalk);
                    }
                }
                s
            },
        )
        .into_iter()
        .fold(Sums::EMPTY, Sums::merge)
    };
    let sums = if mech.geometry.rails_vertical() {
        sum_at(0.0, &zs)
    } else {
        zs.iter()
            .map(|&(z, w)| sum_at(z, &[(z, w)]))
            .fold(Sums::EMPTY, Sums::merge)
    };
    sums.indices(region.crosstalk_gains.is_some(), real.is_some())
}

/// The largest off-diagonal linearised X at a usable pose, or a loop that does not settle.
fn cell_crosstalk(mech: &Mechanism, pose: Pose, gains: &PdGains) -> CellCrosstalk {
    let settings = crate::crosstalk::CrosstalkSettings::default();
    match crate::crosstalk::LinearLoop::at(mech, pose, gains)
        .and_then(|l| l.crosstalk(CROSSTALK_STEP_M, &settings))
    {
        Ok(x) => {
            CellCrosstalk::Largest(crate::crosstalk::map::off_diagonal(&x).fold(0.0, f64::max))
        }
        Err(_) => CellCrosstalk::Failed,
    }
}

/// A numeric field of a mechanism file, by its TOML path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignField {
    BaseRadius,
    PlatformRadius,
    LinkLength,
    RailInclination,
    HomeZ,
    RailMin,
    RailMax,
    PlatformMass,
    PlatformInertia(Xyz),
    LinkMass,
    LinkInertia(Xyz),
    SliderMass,
    Gravity(Xyz),
}

/// One of the three axes: an inertia's diagonal entry or a gravity component, so that a field
/// cannot name a fourth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Xyz {
    X,
    Y,
    Z,
}

impl Xyz {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Every field a design sweep can vary, by its TOML path (an inertia's diagonal entry as
/// `[k]`: the three numbers of a diagonal inertia).
pub const DESIGN_FIELDS: [(&str, DesignField); 19] = [
    ("geometry.base_radius_m", DesignField::BaseRadius),
    ("geometry.platform_radius_m", DesignField::PlatformRadius),
    ("geometry.link_length_m", DesignField::LinkLength),
    (
        "geometry.rail_inclination_deg",
        DesignField::RailInclination,
    ),
    ("geometry.home_z_m", DesignField::HomeZ),
    ("geometry.rail_min_m", DesignField::RailMin),
    ("geometry.rail_max_m", DesignField::RailMax),
    ("platform.mass_kg", DesignField::PlatformMass),
    (
        "platform.inertia_kgm2[0]",
        DesignField::PlatformInertia(Xyz::X),
    ),
    (
        "platform.inertia_kgm2[1]",
        DesignField::PlatformInertia(Xyz::Y),
    ),
    (
        "platform.inertia_kgm2[2]",
        DesignField::PlatformInertia(Xyz::Z),
    ),
    ("link.mass_kg", DesignField::LinkMass),
    ("link.inertia_kgm2[0]", DesignField::LinkInertia(Xyz::X)),
    ("link.inertia_kgm2[1]", DesignField::LinkInertia(Xyz::Y)),
    ("link.inertia_kgm2[2]", DesignField::LinkInertia(Xyz::Z)),
    ("slider.mass_kg", DesignField::SliderMass),
    ("gravity_mps2[0]", DesignField::Gravity(Xyz::X)),
    ("gravity_mps2[1]", DesignField::Gravity(Xyz::Y)),
    ("gravity_mps2[2]", DesignField::Gravity(Xyz::Z)),
];

impl DesignField {
    /// The field of a TOML path, or an error listing the known ones.
    pub fn parse(path: &str) -> Result<Self, String> {
        DESIGN_FIELDS
            .iter()
            .find(|(name, _)| *name == path)
            .map(|(_, f)| *f)
            .ok_or_else(|| {
                let known: Vec<&str> = DESIGN_FIELDS.iter().map(|(n, _)| *n).collect();
                format!("unknown field `{path}`; known: {}", known.join(", "))
            })
    }

    /// Its TOML path (the name [`DesignField::parse`] takes).
    pub fn path(self) -> &'static str {
        DESIGN_FIELDS
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("", |(name, _)| name)
    }

    /// How a person reads it, as the window's design fields name it: its label, its unit, and
    /// the factor from SI to that unit (`l links`, ` mm`, 1000).
    pub fn label(self) -> (&'static str, &'static str, f64) {
        match self {
            DesignField::BaseRadius => ("R rails", " mm", 1e3),
            DesignField::PlatformRadius => ("r joints", " mm", 1e3),
            DesignField::LinkLength => ("l links", " mm", 1e3),
            DesignField::RailInclination => ("θ rails", "°", 1.0),
            DesignField::HomeZ => ("z₀ home height", " mm", 1e3),
            DesignField::RailMin => ("rail low end", " mm", 1e3),
            DesignField::RailMax => ("rail high end", " mm", 1e3),
            DesignField::PlatformMass => ("m platform", " g", 1e3),
            DesignField::PlatformInertia(a) => (
                ["I_xx platform", "I_yy platform", "I_zz platform"][a.index()],
                " kg·mm²",
                1e6,
            ),
            DesignField::LinkMass => ("m link", " g", 1e3),
            DesignField::LinkInertia(a) => (
                ["I_xx link", "I_yy link", "I_zz link"][a.index()],
                " kg·mm²",
                1e6,
            ),
            DesignField::SliderMass => ("m slider", " g", 1e3),
            DesignField::Gravity(a) => (["g_x", "g_y", "g_z"][a.index()], " m/s²", 1.0),
        }
    }

    /// Whether changing it moves the geometry the home pose stands on (the home height then
    /// follows, keeping the sliders' home travel).
    fn moves_home(self) -> bool {
        matches!(
            self,
            DesignField::BaseRadius
                | DesignField::PlatformRadius
                | DesignField::LinkLength
                | DesignField::RailInclination
        )
    }

    /// Its value in `m` (SI); `None` for a rail end the design does not have.
    pub fn get(self, m: &Mechanism) -> Option<f64> {
        let g = &m.geometry;
        Some(match self {
            DesignField::BaseRadius => g.base_radius_m,
            DesignField::PlatformRadius => g.platform_radius_m,
            DesignField::LinkLength => g.link_length_m,
            DesignField::RailInclination => g.rail_inclination_deg,
            DesignField::HomeZ => g.home_z_m,
            DesignField::RailMin => g.rail_min_m?,
            DesignField::RailMax => g.rail_max_m?,
            DesignField::PlatformMass => m.platform.mass_kg,
            DesignField::PlatformInertia(k) => m.platform.inertia_kgm2[(k.index(), k.index())],
            DesignField::LinkMass => m.link.mass_kg,
            DesignField::LinkInertia(k) => m.link.inertia_kgm2[(k.index(), k.index())],
            DesignField::SliderMass => m.slider_mass_kg,
            DesignField::Gravity(k) => m.gravity_mps2[k.index()],
        })
    }

    fn set(self, m: &mut Mechanism, v: f64) {
        let g = &mut m.geometry;
        match self {
            DesignField::BaseRadius => g.base_radius_m = v,
            DesignField::PlatformRadius => g.platform_radius_m = v,
            DesignField::LinkLength => g.link_length_m = v,
            DesignField::RailInclination => g.rail_inclination_deg = v,
            DesignField::HomeZ => g.home_z_m = v,
            DesignField::RailMin => g.rail_min_m = Some(v),
            DesignField::RailMax => g.rail_max_m = Some(v),
            DesignField::PlatformMass => m.platform.mass_kg = v,
            DesignField::PlatformInertia(k) => m.platform.inertia_kgm2[(k.index(), k.index())] = v,
            DesignField::LinkMass => m.link.mass_kg = v,
            DesignField::LinkInertia(k) => m.link.inertia_kgm2[(k.index(), k.index())] = v,
            DesignField::SliderMass => m.slider_mass_kg = v,
            DesignField::Gravity(k) => m.gravity_mps2[k.index()] = v,
        }
    }
}

/// One varied field and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    pub path: String,
    pub field: DesignField,
    pub values: Axis,
}

/// Why a design of a sweep has no indices.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid(pub String);

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Every slider's travel at the home pose, if the home is at zero tilt and reachable.
pub fn home_travel(mech: &Mechanism) -> Option<f64> {
    let home = crate::model::Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let k = crate::model::Kinematics::at(mech, home).ok()?;
    Some(k.legs[0].slider_height_m)
}

/// Moves the home height so that every slider stands at travel `h0_m` at zero tilt.
pub fn set_home_travel(m: &mut Mechanism, h0_m: f64) -> Result<(), Invalid> {
    let g = &mut m.geometry;
    g.home_z_m = g.home_z_for_travel(h0_m).ok_or_else(|| {
        Invalid(format!(
            "no platform height puts the sliders at h₀ = {} mm with R = {} mm, \
             r = {} mm, l = {} mm and θ = {}°: the links cannot reach",
            Num(h0_m * 1e3),
            Num(g.base_radius_m * 1e3),
            Num(g.platform_radius_m * 1e3),
            Num(g.link_length_m * 1e3),
            Num(g.rail_inclination_deg)
        ))
    })?;
    Ok(())
}

/// A validation error in one line, without the line number of the generated file.
pub fn reason(e: &crate::model::MechanismError) -> String {
    use crate::model::MechanismError;
    use crate::toml_source::SourceError;
    match e {
        MechanismError::Source(SourceError::Invalid { field, message, .. }) => {
            format!("{field} {message}")
        }
        MechanismError::NoReachablePose { reason, .. } => format!("no reachable pose: {reason}"),
        other => other.to_string(),
    }
}

/// `m` validated as a mechanism file would be, the error in one line.
pub fn validated(m: &Mechanism) -> Result<Mechanism, Invalid> {
    m.validated("the design").map_err(|e| Invalid(reason(&e)))
}

/// `base` with each field set to its value, validated as a mechanism file would be. While the
/// geometry changes (R, r, l, θ) and `geometry.home_z_m` is not varied itself, the home height
/// follows so that the sliders keep their home travel; a length or angle that is itself
/// invalid is left to the validation, which names the field. The window's design panel edits
/// through this too.
pub fn design(base: &Mechanism, values: &[(DesignField, f64)]) -> Result<Mechanism, Invalid> {
    let mut m = base.clone();
    let h0 = home_travel(base);
    for &(field, v) in values {
        field.set(&mut m, v);
    }
    let plausible = values.iter().all(|&(f, v)| {
        v.is_finite()
            && match f {
                DesignField::RailInclination => (0.0..=180.0).contains(&v),
                f if f.moves_home() => v > 0.0,
                _ => true,
            }
    });
    let follow = values.iter().any(|(f, _)| f.moves_home())
        && !values.iter().any(|(f, _)| *f == DesignField::HomeZ);
    if follow
        && plausible
        && let Some(h0) = h0
    {
        set_home_travel(&mut m, h0)?;
    }
    validated(&m)
}

/// One row of a design sweep: the varied values, then the indices or why there are none.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignRow {
    pub values: Vec<f64>,
    pub result: Result<GlobalIndices, Invalid>,
}

/// Every combination of the varied values (the first varies slowest), evaluated in parallel.
/// `progress` receives the number of designs finished so far.
pub fn sweep_designs(
    base: &Mechanism,
    vary: &[Vary],
    region: &Region,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<DesignRow> {
    let total: usize = vary.iter().map(|v| v.values.count).product();
    let done = std::sync::atomic::AtomicU64::new(0);
    (0..total)
        .into_par_iter()
        .map(|k| {
            // Mixed radix, the last field fastest.
            let mut rest = k;
            let mut values = vec![0.0; vary.len()];
            for (i, v) in vary.iter().enumerate().rev() {
                values[i] = v.values.value(rest % v.values.count);
                rest /= v.values.count;
            }
            let set: Vec<(DesignField, f64)> = vary
                .iter()
                .zip(&values)
                .map(|(v, x)| (v.field, *x))
                .collect();
            // A signal stops the sweep: the rest are skipped (the caller then writes nothing).
            let result = if crate::interrupt::requested() {
                Err(Invalid("interrupted".into()))
            } else {
                design(base, &set).map(|m| evaluate(&m, region))
            };
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if n.is_multiple_of(64) || n as usize == total {
                progress(n);
            }
            DesignRow { values, result }
        })
        .collect()
}
