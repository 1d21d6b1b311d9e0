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

use crate::model::batch::{BatchConstants, LANES, TiltResult, analyse_block};
use crate::model::{AnalysisOptions, Mechanism, PoseClass, RailEnds};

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
}

/// One α row's stretch of every float column and every flag column.
type RowColumns<'a> = (Vec<&'a mut [f64]>, Vec<&'a mut [bool]>);

/// The float columns of [`SweepColumns`], in order.
pub const SWEEP_FLOAT_COLUMNS: [&str; 13] = [
    "alpha", "beta", "z", "x", "y", "gamma", "ici1", "ici2", "ici3", "m1", "m2", "m3", "detJ",
];

/// The sweep of every (α, β, z) in the product of the three value lists, computed exactly as
/// `prsviz sweep` computes its rows (vertical rails: one analysis per (α, β) for every z;
/// inclined: one per pose), α rows in parallel, into columns. The caller bounds the counts.
pub fn sweep_columns(
    mech: &Mechanism,
    alphas: &[f64],
    betas: &[f64],
    zs: &[f64],
    options: &AnalysisOptions,
) -> SweepColumns {
    let k = BatchConstants::new(mech, options);
    let bs = Betas::from_values(betas.to_vec());
    let vertical = k.rails_vertical();
    let row_len = betas.len() * zs.len();
    let n = alphas.len() * row_len;
    let mut floats: Vec<Vec<f64>> = (0..SWEEP_FLOAT_COLUMNS.len())
        .map(|_| vec![0.0; n])
        .collect();
    let mut flags: Vec<Vec<bool>> = (0..2).map(|_| vec![false; n]).collect();
    if row_len > 0 {
        // Each α row owns its stretch of every column.
        let mut rows: Vec<RowColumns<'_>> = (0..alphas.len())
            .map(|_| (Vec::with_capacity(13), Vec::with_capacity(2)))
            .collect();
        for col in floats.iter_mut() {
            for (r, chunk) in col.chunks_mut(row_len).enumerate() {
                rows[r].0.push(chunk);
            }
        }
        for col in flags.iter_mut() {
            for (r, chunk) in col.chunks_mut(row_len).enumerate() {
                rows[r].1.push(chunk);
            }
        }
        rows.into_par_iter()
            .enumerate()
            .for_each(|(ka, (mut f, mut b))| {
                // After a signal the rows left are skipped (the caller discards the columns).
                if crate::interrupt::requested() {
                    return;
                }
                let analyses = if vertical { 1 } else { zs.len() };
                let mut cells = vec![TiltCell::EMPTY; betas.len() * analyses];
                for (kz, row) in cells.chunks_mut(betas.len()).enumerate() {
                    let z_m = if vertical { 0.0 } else { zs[kz] };
                    analyse_row(&k, alphas[ka], z_m, &bs, row);
                }
                let nan = f64::NAN;
                let mut i = 0;
                for kb in 0..betas.len() {
                    for (kz, &z_m) in zs.iter().enumerate() {
                        let at = if vertical { 0 } else { kz * betas.len() };
                        let r = SweepRecord::new(mech, &cells[at + kb], z_m);
                        let values = [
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
                        ];
                        for (col, v) in f.iter_mut().zip(values) {
                            col[i] = v;
                        }
                        b[0][i] = r.reachable;
                        b[1][i] = r.beyond_singularity.unwrap_or(false);
                        i += 1;
                    }
                }
            });
    }
    SweepColumns {
        floats: SWEEP_FLOAT_COLUMNS.iter().copied().zip(floats).collect(),
        flags: vec![
            ("reachable", flags.remove(0)),
            ("beyond_singularity", flags.remove(0)),
        ],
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
    pub reachable: bool,
    /// det J has the opposite sign to home's (empty where unreachable).
    pub beyond_singularity: Option<bool>,
}

/// The sweep CSV's column names.
pub const SWEEP_COLUMNS: &str =
    "alpha,beta,z,x,y,gamma,ici1,ici2,ici3,m1,m2,m3,detJ,reachable,beyond_singularity";

impl SweepRecord {
    /// The record of `cell` at height `z_m`; unreachable cells keep x, y, γ where defined and
    /// leave the coupling fields empty. With vertical rails a cell analysed at any z serves
    /// (h shifts with z); with inclined rails `z_m` must be the z the cell was analysed at.
    pub fn new(mech: &Mechanism, cell: &TiltCell, z_m: f64) -> Self {
        let g = &mech.geometry;
        debug_assert!(g.rails_vertical() || cell.result.z_m == z_m);
        let r = &cell.result;
        let reachable = r.reachable && cell.on_rails(mech, z_m);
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
        }
    }
}

impl SweepRecord {
    /// The row's class by the one rule ([`PoseClass`]); `reachable` already holds the rail
    /// ends, and a row without det J (unreachable, or J not invertible) is unreachable.
    pub fn class(&self, mech: &Mechanism) -> PoseClass {
        match (self.reachable, self.det_j, self.m1, self.m2, self.m3) {
            (true, Some(det_j), Some(m1), Some(m2), Some(m3)) => PoseClass::of(
                mech,
                &AnalysisOptions::default(),
                true,
                RailEnds::Ignored,
                det_j,
                [m1, m2, m3],
            ),
            _ => PoseClass::Unreachable,
        }
    }
}

/// Counts of a finished sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SweepSummary {
    pub poses: u64,
    pub reachable: u64,
}

/// Runs a sweep and writes its CSV (header first) to `out`, α outer, then β, then z. Rows are
/// analysed and formatted in parallel, a block of α rows at a time, so memory stays bounded.
/// `progress` receives the number of poses finished so far.
pub fn write_sweep(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z: &Axis,
    options: &AnalysisOptions,
    out: &mut dyn Write,
    progress: &(dyn Fn(u64) + Sync),
) -> anyhow::Result<SweepSummary> {
    writeln!(out, "{SWEEP_COLUMNS}")?;
    let k = BatchConstants::new(mech, options);
    let betas = Betas::new(beta);
    let zs = z.values();
    let per_alpha = (beta.count * z.count) as u64;
    let vertical = k.rails_vertical();
    let block = (rayon::current_num_threads() * 8).max(1);
    let mut summary = SweepSummary::default();
    let mut ka = 0;
    while ka < alpha.count {
        let end = (ka + block).min(alpha.count);
        let chunks: Vec<anyhow::Result<(Vec<u8>, u64)>> = (ka..end)
            .into_par_iter()
            .map(|ka| {
                let mut w = csv::WriterBuilder::new()
                    .has_headers(false)
                    .from_writer(Vec::with_capacity(beta.count * zs.len() * 200));
                let mut reachable = 0;
                // Vertical rails: one analysis of the row serves every z. Inclined: one per z,
                // held as [z][β] and written β outer, z inner.
                let analyses = if vertical { 1 } else { zs.len() };
                let mut cells = vec![TiltCell::EMPTY; beta.count * analyses];
                for (kz, row) in cells.chunks_mut(beta.count).enumerate() {
                    let z_m = if vertical { 0.0 } else { zs[kz] };
                    analyse_row(&k, alpha.value(ka), z_m, &betas, row);
                }
                for kb in 0..beta.count {
                    for (kz, &z_m) in zs.iter().enumerate() {
                        let at = if vertical { 0 } else { kz * beta.count };
                        let rec = SweepRecord::new(mech, &cells[at + kb], z_m);
                        reachable += u64::from(rec.reachable);
                        w.serialize(rec)?;
                    }
                }
                Ok((w.into_inner().map_err(|e| e.into_error())?, reachable))
            })
            .collect();
        for chunk in chunks {
            let (bytes, reachable) = chunk?;
            out.write_all(&bytes)?;
            summary.reachable += reachable;
            summary.poses += per_alpha;
        }
        progress(summary.poses);
        ka = end;
    }
    Ok(summary)
}
