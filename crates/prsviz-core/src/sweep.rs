//! Grid sweeps of the static analysis over (α, β, z), in parallel.
//!
//! With vertical rails h_i = z + f_i(α, β), and J, M, M_g, the coupling and det J do not depend on
//! z (docs/corrections.md, correction 4). A sweep then analyses each (α, β) cell once and reuses
//! it for every z; only the rail limits, if the mechanism has any, are checked per z. With
//! inclined rails everything depends on z (docs/inclined-rails.md), and every pose is analysed.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use crate::model::batch::{
    BatchConstants, LANES, PoseLanes, TiltResult, analyse_block, analyse_lanes,
};
use crate::model::{AnalysisOptions, Mechanism, PoseClass, RailEnds, RealLimits};

/// One axis of a grid: `count` values from `start` to `stop`, both included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

impl Axis {
    pub fn single(value: f64) -> Self {
        Self {
            start: value,
            stop: value,
            count: 1,
        }
    }

    /// The `k`-th value, never outside [start, stop] (rounding of the step could put the last
    /// value an ulp beyond STOP).
    pub fn value(&self, k: usize) -> f64 {
        if self.count <= 1 {
            self.start
        } else {
            let v = self.start + (self.stop - self.start) * k as f64 / (self.count - 1) as f64;
            v.clamp(self.start.min(self.stop), self.start.max(self.stop))
        }
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|k| self.value(k)).collect()
    }
}

/// A tilt cell analysed at one z (`result.z_m`); with vertical rails it serves every z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltCell {
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub result: TiltResult,
}

impl TiltCell {
    /// Whether every slider lies within the rail ends at height `z_m`: with vertical rails h
    /// shifts with z from the z the cell was analysed at; with inclined rails `z_m` is that z.
    pub fn on_rails(&self, mech: &Mechanism, z_m: f64) -> bool {
        let g = &mech.geometry;
        let shift = z_m - self.result.z_m;
        self.result.slider_heights_m.iter().all(|h| {
            let h = h + shift;
            g.rail_min_m.is_none_or(|lo| h >= lo) && g.rail_max_m.is_none_or(|hi| h <= hi)
        })
    }

    /// The cell's class (the one rule, [`PoseClass`]), rail ends as `rails` says.
    pub fn class(&self, mech: &Mechanism, rails: RailEnds) -> PoseClass {
        let r = &self.result;
        PoseClass::from_conditions(
            r.reachable && r.regular,
            rails,
            crate::model::coupling::is_beyond_singularity(r.det_j, mech),
            r.near_singular,
            r.dominance_kg,
        )
    }

    /// The cell's class at height `z_m`, rail ends checked there.
    pub fn class_at(&self, mech: &Mechanism, z_m: f64) -> PoseClass {
        self.class(
            mech,
            RailEnds::Checked {
                on_rails: self.on_rails(mech, z_m),
            },
        )
    }

    const EMPTY: Self = Self {
        alpha_rad: 0.0,
        beta_rad: 0.0,
        result: TiltResult::EMPTY,
    };
}

/// β values with their sines and cosines, shared by every α row.
struct Betas {
    values: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Betas {
    fn new(beta: &Axis) -> Self {
        Self::from_values(beta.values())
    }

    fn from_values(values: Vec<f64>) -> Self {
        let (sin, cos) = values.iter().map(|b| b.sin_cos()).unzip();
        Self { values, sin, cos }
    }
}

/// Fills one α row of cells at height `z_m`, [`LANES`] β values at a time.
fn analyse_row(k: &BatchConstants, alpha_rad: f64, z_m: f64, betas: &Betas, row: &mut [TiltCell]) {
    let (sa, ca) = alpha_rad.sin_cos();
    let mut results = [TiltResult::EMPTY; LANES];
    for (start, cells) in (0..).step_by(LANES).zip(row.chunks_mut(LANES)) {
        let end = start + cells.len();
        let out = &mut results[..cells.len()];
        analyse_block(
            k,
            z_m,
            sa,
            ca,
            &betas.sin[start..end],
            &betas.cos[start..end],
            out,
        );
        for ((cell, result), &b) in cells
            .iter_mut()
            .zip(out.iter())
            .zip(&betas.values[start..end])
        {
            *cell = TiltCell {
                alpha_rad,
                beta_rad: b,
                result: *result,
            };
        }
    }
}

/// Analyses a whole (α, β) grid at height `z_m`, rows of α in parallel; cells in row-major
/// order (α outer).
pub fn analyse_tilts(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z_m: f64,
    options: &AnalysisOptions,
) -> Vec<TiltCell> {
    let mut cells = Vec::new();
    analyse_tilts_into(
        mech,
        alpha,
        beta,
        z_m,
        options,
        &mut cells,
        &AtomicBool::new(false),
    );
    cells
}

/// As [`analyse_tilts`], into a buffer that is reused (resized, not reallocated when large
/// enough): a UI that re-sweeps as the user moves, or a benchmark, allocates once. When `cancel`
/// becomes true the remaining rows are skipped and `false` is returned (the cells are then
/// incomplete); `true` when every row was analysed.
pub fn analyse_tilts_into(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z_m: f64,
    options: &AnalysisOptions,
    cells: &mut Vec<TiltCell>,
    cancel: &AtomicBool,
) -> bool {
    let k = BatchConstants::new(mech, options);
    let betas = Betas::new(beta);
    cells.resize(alpha.count * beta.count, TiltCell::EMPTY);
    if beta.count == 0 {
        return true;
    }
    cells
        .par_chunks_mut(beta.count)
        .enumerate()
        .for_each(|(ka, row)| {
            if !cancel.load(Ordering::Relaxed) {
                analyse_row(&k, alpha.value(ka), z_m, &betas, row);
            }
        });
    !cancel.load(Ordering::Relaxed)
}

/// Analyses an (α, β) grid at height `z_m` row by row in parallel, handing each α row's cells to
/// `per_row` (with the row's α index) as soon as they are made (no grid is held); returns the
/// rows' results in α order. The design indices sum this way.
pub fn map_tilt_rows<T: Send>(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z_m: f64,
    options: &AnalysisOptions,
    per_row: impl Fn(usize, &[TiltCell]) -> T + Sync,
) -> Vec<T> {
    let k = BatchConstants::new(mech, options);
    let betas = Betas::new(beta);
    (0..alpha.count)
        .into_par_iter()
        .map_init(
            || vec![TiltCell::EMPTY; beta.count],
            |row, ka| {
                // After a signal the rows not begun are skipped (each given no cells): the
                // result is incomplete and the caller, which checks the stop flag, discards it.
                // A row takes at most tens of milliseconds, crosstalk and all.
                if crate::interrupt::requested() {
                    return per_row(ka, &[]);
                }
                analyse_row(&k, alpha.value(ka), z_m, &betas, row);
                per_row(ka, row)
            },
        )
        .collect()
}

/// A sweep held in memory as columns (the CSV's, in its order: α outer, then β, then z),
/// each a vector of one value per pose. Empty CSV fields are NaN in the float columns and
/// `false` in `beyond_singularity`. What the Python package hands to numpy without a copy.
pub struct SweepColumns {
    /// `alpha, beta, z, x, y, gamma, ici1, ici2, ici3, m1, m2, m3, detJ`.
    pub floats: Vec<(&'static str, Vec<f64>)>,
    /// `reachable, beyond_singularity`.
    pub flags: Vec<(&'static str, Vec<bool>)>,
    /// `limited_by`, with a built machine's limits (its angles are among `floats`, last);
    /// empty without limits.
    pub names: Vec<(&'static str, Vec<&'static str>)>,
}

/// The float columns a mechanism with limits adds to [`SweepColumns`] (NaN where a leg cannot
/// reach, and `clearance_m` NaN where the file has no `[shapes]`), after
/// [`SWEEP_FLOAT_COLUMNS`].
pub const SWEEP_LIMIT_FLOAT_COLUMNS: [&str; 7] = [
    "spherical1_deg",
    "spherical2_deg",
    "spherical3_deg",
    "revolute1_deg",
    "revolute2_deg",
    "revolute3_deg",
    "clearance_m",
];

/// One task's stretch of every float column, every flag column and the names' column.
type TaskColumns<'a> = (
    Vec<&'a mut [f64]>,
    Vec<&'a mut [bool]>,
    Option<&'a mut [&'static str]>,
);

/// The float columns of [`SweepColumns`], in order.
pub const SWEEP_FLOAT_COLUMNS: [&str; 13] = [
    "alpha", "beta", "z", "x", "y", "gamma", "ici1", "ici2", "ici3", "m1", "m2", "m3", "detJ",
];

/// Poses one sweep task analyses and stores or formats at once. Tasks split the flat product
/// (α outer, z inner) whatever its shape, so a line of 10⁷ α values runs on every core, as fast
/// per pose as a square grid, and holds no more than its output; 4096 poses make a task's
/// overhead (a few vectors, 800 kB of CSV) small against its work (about a millisecond).
pub const TASK_POSES: usize = 4096;

/// α or β values whose sines and cosines are tabulated once (16 bytes each) for a sweep; beyond
/// this count (a long line) they are computed per pose, so that no table outgrows the output.
const TABULATED_ANGLES: usize = 1 << 21;

/// The sines and cosines of `angles`, when there are few enough to tabulate (in parallel: a
/// line's million take 30 ms on one core).
fn sin_cos_table(angles: &[f64]) -> Option<Vec<(f64, f64)>> {
    (angles.len() <= TABULATED_ANGLES).then(|| angles.par_iter().map(|a| a.sin_cos()).collect())
}

/// The product α × β × z of three value lists, flat (α outer, then β, then z), and the analysis
/// of any stretch of it, [`LANES`] poses at a time whatever the stretch's shape.
struct Product<'a> {
    k: BatchConstants,
    alphas: &'a [f64],
    betas: &'a [f64],
    alpha_sin_cos: Option<Vec<(f64, f64)>>,
    beta_sin_cos: Option<Vec<(f64, f64)>>,
    zs: &'a [f64],
}

impl<'a> Product<'a> {
    fn new(
        mech: &Mechanism,
        options: &AnalysisOptions,
        alphas: &'a [f64],
        betas: &'a [f64],
        zs: &'a [f64],
    ) -> Self {
        Self {
            k: BatchConstants::new(mech, options),
            alphas,
            betas,
            alpha_sin_cos: sin_cos_table(alphas),
            beta_sin_cos: sin_cos_table(betas),
            zs,
        }
    }

    fn len(&self) -> usize {
        self.alphas.len() * self.betas.len() * self.zs.len()
    }

    fn alpha_sin_cos(&self, ka: usize) -> (f64, f64) {
        match &self.alpha_sin_cos {
            Some(table) => table[ka],
            None => self.alphas[ka].sin_cos(),
        }
    }

    fn beta_sin_cos(&self, kb: usize) -> (f64, f64) {
        match &self.beta_sin_cos {
            Some(table) => table[kb],
            None => self.betas[kb].sin_cos(),
        }
    }

    /// Analyses the poses `range` of the flat product and hands each, in order, to `visit` with
    /// its height. Vertical rails: one analysis per (α, β) serves all its z (the cell is
    /// analysed at z = 0); inclined: one per pose.
    fn analyse(&self, range: std::ops::Range<usize>, mut visit: impl FnMut(&TiltCell, f64)) {
        let (nb, nz) = (self.betas.len(), self.zs.len());
        if range.is_empty() {
            return;
        }
        let vertical = self.k.rails_vertical();
        // Vertical rails analyse tilts t = ka·nb + kb; inclined rails poses i = t·nz + kz.
        let units = if vertical {
            range.start / nz..(range.end - 1) / nz + 1
        } else {
            range.clone()
        };
        let per_unit_z = if vertical { nz } else { 1 };
        let mut lanes = PoseLanes::EMPTY;
        let mut results = [TiltResult::EMPTY; LANES];
        let mut alpha_at = (usize::MAX, (0.0, 1.0));
        let mut start = units.start;
        while start < units.end {
            let end = (start + LANES).min(units.end);
            for (l, u) in (start..end).enumerate() {
                let (t, kz) = if vertical { (u, 0) } else { (u / nz, u % nz) };
                let (ka, kb) = (t / nb, t % nb);
                if alpha_at.0 != ka {
                    alpha_at = (ka, self.alpha_sin_cos(ka));
                }
                let z_m = if vertical { 0.0 } else { self.zs[kz] };
                lanes.set(l, alpha_at.1, self.beta_sin_cos(kb), z_m);
            }
            let out = &mut results[..end - start];
            analyse_lanes(&self.k, &lanes, out);
            for (u, result) in (start..end).zip(out.iter()) {
                let t = if vertical { u } else { u / nz };
                let cell = TiltCell {
                    alpha_rad: self.alphas[t / nb],
                    beta_rad: self.betas[t % nb],
                    result: *result,
                };
                // The poses of this unit inside the range: every z of a tilt (vertical), or
                // the one pose.
                let first = (u * per_unit_z).max(range.start);
                let last = ((u + 1) * per_unit_z).min(range.end);
                for i in first..last {
                    visit(&cell, self.zs[i % nz]);
                }
            }
            start = end;
        }
    }

    /// The product split into tasks of [`TASK_POSES`] poses: their flat ranges, in order.
    fn tasks(&self) -> impl IndexedParallelIterator<Item = std::ops::Range<usize>> + '_ {
        self.task_range(0..self.len().div_ceil(TASK_POSES))
    }

    /// The tasks numbered `numbers`: their flat ranges, in order.
    fn task_range(
        &self,
        numbers: std::ops::Range<usize>,
    ) -> impl IndexedParallelIterator<Item = std::ops::Range<usize>> + '_ {
        let n = self.len();
        numbers
            .into_par_iter()
            .map(move |t| t * TASK_POSES..((t + 1) * TASK_POSES).min(n))
    }
}

/// The CSV row's float values of a record, NaN where a field is empty (the order of
/// [`SWEEP_FLOAT_COLUMNS`]).
fn float_values(r: &SweepRecord) -> [f64; 13] {
    let nan = f64::NAN;
    [
        r.alpha,
        r.beta,
        r.z,
        r.x.unwrap_or(nan),
        r.y.unwrap_or(nan),
        r.gamma.unwrap_or(nan),
        r.ici1.unwrap_or(nan),
        r.ici2.unwrap_or(nan),
        r.ici3.unwrap_or(nan),
        r.m1.unwrap_or(nan),
        r.m2.unwrap_or(nan),
        r.m3.unwrap_or(nan),
        r.det_j.unwrap_or(nan),
    ]
}

/// The sweep of every (α, β, z) in the product of the three value lists, computed exactly as
/// `prsviz sweep` computes its rows (vertical rails: one analysis per (α, β) for every z;
/// inclined: one per pose), in parallel tasks of [`TASK_POSES`] poses whatever the shape, into
/// columns: memory is the output's (15 columns, 106 bytes a pose) and a few task buffers. The
/// caller bounds the counts. After an interrupt ([`crate::interrupt`]) the remaining tasks are
/// skipped and the columns are incomplete: the caller discards them.
pub fn sweep_columns(
    mech: &Mechanism,
    alphas: &[f64],
    betas: &[f64],
    zs: &[f64],
    options: &AnalysisOptions,
) -> SweepColumns {
    let product = Product::new(mech, options, alphas, betas, zs);
    let n = product.len();
    // A built machine's limits add six angles and `limited_by` (docs/real-machine.md).
    let real = RealLimits::of(mech);
    let float_names: Vec<&'static str> = SWEEP_FLOAT_COLUMNS
        .iter()
        .chain(
            real.as_ref()
                .map_or(&[][..], |_| &SWEEP_LIMIT_FLOAT_COLUMNS[..]),
        )
        .copied()
        .collect();
    let mut floats: Vec<Vec<f64>> = float_names.iter().map(|_| vec![0.0; n]).collect();
    let mut flags: Vec<Vec<bool>> = (0..2).map(|_| vec![false; n]).collect();
    let mut names: Vec<&'static str> = vec![""; if real.is_some() { n } else { 0 }];
    let mut tasks: Vec<TaskColumns<'_>> = (0..n.div_ceil(TASK_POSES))
        .map(|_| {
            (
                Vec::with_capacity(float_names.len()),
                Vec::with_capacity(2),
                None,
            )
        })
        .collect();
    for col in floats.iter_mut() {
        for (t, chunk) in col.chunks_mut(TASK_POSES).enumerate() {
            tasks[t].0.push(chunk);
        }
    }
    for col in flags.iter_mut() {
        for (t, chunk) in col.chunks_mut(TASK_POSES).enumerate() {
            tasks[t].1.push(chunk);
        }
    }
    for (t, chunk) in names.chunks_mut(TASK_POSES).enumerate() {
        tasks[t].2 = Some(chunk);
    }
    product
        .tasks()
        .zip(tasks)
        .for_each(|(range, (mut f, mut b, mut l))| {
            if crate::interrupt::requested() {
                return;
            }
            let mut i = 0;
            product.analyse(range, |cell, z_m| {
                let r = SweepRecord::with_limits(mech, cell, z_m, real.as_ref());
                for (col, v) in f.iter_mut().zip(float_values(&r)) {
                    col[i] = v;
                }
                if let (Some(limits), Some(l)) = (&r.limits, l.as_mut()) {
                    for (col, v) in f[SWEEP_FLOAT_COLUMNS.len()..]
                        .iter_mut()
                        .zip(limits.floats())
                    {
                        col[i] = v.unwrap_or(f64::NAN);
                    }
                    l[i] = limits.limited_by;
                }
                b[0][i] = r.reachable;
                b[1][i] = r.beyond_singularity.unwrap_or(false);
                i += 1;
            });
        });
    SweepColumns {
        floats: float_names.into_iter().zip(floats).collect(),
        flags: vec![
            ("reachable", flags.remove(0)),
            ("beyond_singularity", flags.remove(0)),
        ],
        names: if real.is_some() {
            vec![("limited_by", names)]
        } else {
            Vec::new()
        },
    }
}

/// A row of the sweep CSV.
#[derive(Serialize)]
pub struct SweepRecord {
    pub alpha: f64,
    pub beta: f64,
    pub z: f64,
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub gamma: Option<f64>,
    pub ici1: Option<f64>,
    pub ici2: Option<f64>,
    pub ici3: Option<f64>,
    pub m1: Option<f64>,
    pub m2: Option<f64>,
    pub m3: Option<f64>,
    #[serde(rename = "detJ")]
    pub det_j: Option<f64>,
    /// Every leg reaches within its rails and, with a built machine's limits, no joint is
    /// beyond its range.
    pub reachable: bool,
    /// det J has the opposite sign to home's (empty where unreachable).
    pub beyond_singularity: Option<bool>,
    /// With a built machine's limits (docs/real-machine.md): the joints' angles and what binds,
    /// the CSV's last columns ([`SWEEP_LIMIT_COLUMNS`]); `None` without limits (the CSV is as
    /// it was).
    #[serde(skip)]
    pub limits: Option<SweepLimits>,
}

/// The sweep CSV's column names.
pub const SWEEP_COLUMNS: &str =
    "alpha,beta,z,x,y,gamma,ici1,ici2,ici3,m1,m2,m3,detJ,reachable,beyond_singularity";

/// The sweep CSV's header line of `mech` (without its line end): [`SWEEP_COLUMNS`], and with a
/// built machine's limits [`SWEEP_LIMIT_COLUMNS`] after them.
pub fn header(mech: &Mechanism) -> String {
    if RealLimits::apply_to(mech) {
        format!("{SWEEP_COLUMNS},{SWEEP_LIMIT_COLUMNS}")
    } else {
        SWEEP_COLUMNS.to_owned()
    }
}

/// The columns a mechanism with limits adds after [`SWEEP_COLUMNS`].
pub const SWEEP_LIMIT_COLUMNS: &str = "spherical1_deg,spherical2_deg,spherical3_deg,\
revolute1_deg,revolute2_deg,revolute3_deg,clearance_m,limited_by";

/// A sweep row's limits (and an `export` row's: the same columns after its own): each joint's
/// angle (empty where a leg cannot reach), the smallest
/// clearance between parts (empty where the file has no `[shapes]`) and the binding limit
/// (empty where the pose is free). A joint beyond its range or parts that meet make the row
/// unreachable (its coupling fields empty, as any pose the machine cannot take); a drive beyond
/// its force leaves it reachable (the machine gets there; its drive cannot hold it at rest) and
/// is named.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepLimits {
    pub spherical1_deg: Option<f64>,
    pub spherical2_deg: Option<f64>,
    pub spherical3_deg: Option<f64>,
    pub revolute1_deg: Option<f64>,
    pub revolute2_deg: Option<f64>,
    pub revolute3_deg: Option<f64>,
    pub clearance_m: Option<f64>,
    pub limited_by: &'static str,
    /// Whether a joint is beyond its range or parts meet (what made the row unreachable).
    #[serde(skip)]
    pub blocked: bool,
}

impl SweepLimits {
    const NONE: Self = Self {
        spherical1_deg: None,
        spherical2_deg: None,
        spherical3_deg: None,
        revolute1_deg: None,
        revolute2_deg: None,
        revolute3_deg: None,
        clearance_m: None,
        limited_by: "",
        blocked: false,
    };

    /// The columns of a pose's limits (`l`, [`RealLimits::at`]'s).
    pub fn of(l: &crate::model::PoseLimits) -> Self {
        let [s1, s2, s3] = l.angles.spherical_deg;
        let [r1, r2, r3] = l.angles.revolute_deg;
        Self {
            spherical1_deg: Some(s1),
            spherical2_deg: Some(s2),
            spherical3_deg: Some(s3),
            revolute1_deg: Some(r1),
            revolute2_deg: Some(r2),
            revolute3_deg: Some(r3),
            clearance_m: l.clearance.map(|c| c.distance_m),
            limited_by: l.limited_by(),
            blocked: l.blocked(),
        }
    }

    /// Its numbers in the columns' order ([`SWEEP_LIMIT_FLOAT_COLUMNS`]): the angles,
    /// spherical then revolute, and the clearance.
    pub fn floats(&self) -> [Option<f64>; 7] {
        [
            self.spherical1_deg,
            self.spherical2_deg,
            self.spherical3_deg,
            self.revolute1_deg,
            self.revolute2_deg,
            self.revolute3_deg,
            self.clearance_m,
        ]
    }
}

impl SweepRecord {
    /// The record of `cell` at height `z_m`; unreachable cells keep x, y, γ where defined and
    /// leave the coupling fields empty. With vertical rails a cell analysed at any z serves
    /// (h shifts with z); with inclined rails `z_m` must be the z the cell was analysed at.
    pub fn new(mech: &Mechanism, cell: &TiltCell, z_m: f64) -> Self {
        Self::with_limits(mech, cell, z_m, None)
    }

    /// As [`SweepRecord::new`], with a built machine's limits (`real`, made once for the sweep
    /// by [`RealLimits::of`]): the joints' angles and what binds, and `reachable` false where a
    /// joint is beyond its range.
    pub fn with_limits(
        mech: &Mechanism,
        cell: &TiltCell,
        z_m: f64,
        real: Option<&RealLimits>,
    ) -> Self {
        let g = &mech.geometry;
        debug_assert!(g.rails_vertical() || cell.result.z_m == z_m);
        let r = &cell.result;
        let on_rails = cell.on_rails(mech, z_m);
        let mut reachable = r.reachable && on_rails;
        let limits = real.map(|real| {
            let pose = crate::model::Pose::new(cell.alpha_rad, cell.beta_rad, z_m);
            let Some(k) = r
                .reachable
                .then(|| crate::model::Kinematics::at(mech, pose).ok())
                .flatten()
            else {
                return SweepLimits::NONE;
            };
            let mut l = SweepLimits::of(&real.at_pose(mech, &k));
            // Off its rails a slider's pose is of that class first (PoseClass's order): its
            // angles and clearance are given, no limit binds.
            if !on_rails {
                l.limited_by = "";
                l.blocked = false;
            }
            l
        });
        reachable &= !limits.is_some_and(|l| l.blocked);
        let c = Some(r).filter(|r| reachable && r.regular);
        let (x, y, gamma) = if r.in_domain {
            (
                Some(r.x_m + 0.0),
                Some(r.y_m + 0.0),
                Some(r.gamma_rad + 0.0),
            )
        } else {
            (None, None, None)
        };
        Self {
            alpha: cell.alpha_rad,
            beta: cell.beta_rad,
            z: z_m,
            x,
            y,
            gamma,
            ici1: c.map(|c| c.ici[0]),
            ici2: c.map(|c| c.ici[1]),
            ici3: c.map(|c| c.ici[2]),
            m1: c.map(|c| c.dominance_kg[0]),
            m2: c.map(|c| c.dominance_kg[1]),
            m3: c.map(|c| c.dominance_kg[2]),
            det_j: c.map(|c| c.det_j),
            reachable,
            beyond_singularity: c
                .map(|c| crate::model::coupling::is_beyond_singularity(c.det_j, mech)),
            limits,
        }
    }
}

impl SweepRecord {
    /// Writes the row as the sweep CSV has it (with its limits' columns where it has them).
    pub fn write_to<W: Write>(&self, w: &mut csv::Writer<W>) -> csv::Result<()> {
        match self.limits {
            Some(l) => w.serialize((self, l)),
            None => w.serialize(self),
        }
    }

    /// The row's class by the one rule ([`PoseClass`]); `reachable` already holds the rail
    /// ends, and a row without det J (unreachable, or J not invertible) is unreachable.
    pub fn class(&self, mech: &Mechanism) -> PoseClass {
        if let Some(l) = self.limits.filter(|l| l.blocked) {
            // Joints bind before parts that meet (PoseClass's order, and `limited_by`'s).
            return if l.limited_by.starts_with("interference:") {
                PoseClass::Interference
            } else {
                PoseClass::JointLimit
            };
        }
        let class = match (self.reachable, self.det_j, self.m1, self.m2, self.m3) {
            (true, Some(det_j), Some(m1), Some(m2), Some(m3)) => PoseClass::of(
                mech,
                &AnalysisOptions::default(),
                true,
                RailEnds::Ignored,
                det_j,
                [m1, m2, m3],
            ),
            _ => PoseClass::Unreachable,
        };
        // A drive beyond its force: after the singularity's classes (PoseClass's order).
        let force = self
            .limits
            .is_some_and(|l| l.limited_by.starts_with("force"));
        match class {
            PoseClass::NotDominant | PoseClass::Usable if force => PoseClass::DriveForce,
            other => other,
        }
    }
}

/// Counts of a finished sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SweepSummary {
    pub poses: u64,
    pub reachable: u64,
}

/// Runs a sweep and writes its CSV (header first) to `out`, α outer, then β, then z. Poses are
/// analysed and formatted in parallel, a block of tasks of [`TASK_POSES`] poses at a time
/// whatever the grid's shape, so memory stays bounded (a few MB). `progress` receives the
/// number of poses finished so far.
pub fn write_sweep(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z: &Axis,
    options: &AnalysisOptions,
    out: &mut dyn Write,
    progress: &(dyn Fn(u64) + Sync),
) -> anyhow::Result<SweepSummary> {
    // A built machine's limits add their columns (docs/real-machine.md); without, the CSV is as
    // it was, byte for byte.
    let real = crate::model::RealLimits::of(mech);
    writeln!(out, "{}", header(mech))?;
    let (alphas, betas, zs) = (alpha.values(), beta.values(), z.values());
    let product = Product::new(mech, options, &alphas, &betas, &zs);
    let block = (rayon::current_num_threads() * 4).max(1);
    let tasks = product.len().div_ceil(TASK_POSES);
    let mut summary = SweepSummary::default();
    for first in (0..tasks).step_by(block) {
        let chunks: Vec<anyhow::Result<(Vec<u8>, u64, u64)>> = product
            .task_range(first..(first + block).min(tasks))
            .map(|range| {
                let mut w = csv::WriterBuilder::new()
                    .has_headers(false)
                    .from_writer(Vec::with_capacity(range.len() * 200));
                let mut reachable = 0;
                let mut failed = Ok(());
                let poses = range.len() as u64;
                product.analyse(range, |cell, z_m| {
                    let rec = SweepRecord::with_limits(mech, cell, z_m, real.as_ref());
                    reachable += u64::from(rec.reachable);
                    if failed.is_ok() {
                        failed = rec.write_to(&mut w);
                    }
                });
                failed?;
                Ok((
                    w.into_inner().map_err(|e| e.into_error())?,
                    reachable,
                    poses,
                ))
            })
            .collect();
        for chunk in chunks {
            let (bytes, reachable, poses) = chunk?;
            out.write_all(&bytes)?;
            summary.reachable += reachable;
            summary.poses += poses;
        }
        progress(summary.poses);
    }
    Ok(summary)
}

/// J, M and M_g at every pose of the product alphas × betas × zs (α outer, z inner), each
/// flattened row-major (9 values a pose), from the reference analysis (what `pose` reports);
/// NaN where the pose cannot be analysed (a leg cannot reach, a rail ends, J is singular). In
/// parallel tasks of [`TASK_POSES`] poses; after an interrupt the rest is skipped.
pub fn sweep_matrices(
    mech: &Mechanism,
    alphas: &[f64],
    betas: &[f64],
    zs: &[f64],
) -> Vec<(&'static str, Vec<f64>)> {
    let n = alphas.len() * betas.len() * zs.len();
    let (nb, nz) = (betas.len(), zs.len());
    // Zeroed memory comes from the system untouched (no serial fill of gigabytes that no
    // interrupt could stop); each task writes every one of its values, NaN where the pose
    // is not reachable.
    let mut out: Vec<Vec<f64>> = (0..3).map(|_| vec![0.0; 9 * n]).collect();
    let mut tasks: Vec<Vec<&mut [f64]>> = (0..n.div_ceil(TASK_POSES)).map(|_| Vec::new()).collect();
    for col in out.iter_mut() {
        for (t, chunk) in col.chunks_mut(9 * TASK_POSES).enumerate() {
            tasks[t].push(chunk);
        }
    }
    let options = AnalysisOptions::default();
    tasks.into_par_iter().enumerate().for_each(|(t, mut cols)| {
        if crate::interrupt::requested() {
            return;
        }
        for j in 0..cols[0].len() / 9 {
            let i = t * TASK_POSES + j;
            let pose =
                crate::model::Pose::new(alphas[i / (nb * nz)], betas[(i / nz) % nb], zs[i % nz]);
            match crate::model::StaticAnalysis::at(mech, pose, &options) {
                Ok(a) => {
                    for (col, m) in
                        cols.iter_mut()
                            .zip([&a.kinematics.jacobian, &a.mass_matrix, &a.joint_mass])
                    {
                        for r in 0..3 {
                            for c in 0..3 {
                                col[9 * j + 3 * r + c] = m[(r, c)];
                            }
                        }
                    }
                }
                Err(_) => {
                    for col in cols.iter_mut() {
                        col[9 * j..9 * j + 9].fill(f64::NAN);
                    }
                }
            }
        }
    });
    ["J", "M", "M_g"].into_iter().zip(out).collect()
}
