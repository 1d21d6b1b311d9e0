//! Grid sweeps of the static analysis over (α, β, z), in parallel.
//!
//! Because the rails are vertical, h_i = z + f_i(α, β) and J, M, M_g, the coupling and det J do
//! not depend on z (MODEL.md, correction 3). A sweep therefore analyses each (α, β) cell once and
//! reuses it for every z; only the rail limits, if the mechanism has any, are checked per z.

use std::io::Write;

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

use crate::model::coupling::JointMass;
use crate::model::kinematics::parasitic_motion;
use crate::model::{AnalysisOptions, Kinematics, Mechanism, Pose, TiltTrig};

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

    pub fn value(&self, k: usize) -> f64 {
        if self.count <= 1 {
            self.start
        } else {
            self.start + (self.stop - self.start) * k as f64 / (self.count - 1) as f64
        }
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|k| self.value(k)).collect()
    }
}

/// A tilt cell analysed once for every z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltCell {
    pub alpha_rad: f64,
    pub beta_rad: f64,
    /// `None` where the parasitic motion is undefined (cos α + cos β ≤ 0).
    pub parasitic: Option<(f64, f64, f64)>,
    /// f_i = h_i − z, to check rail limits per z.
    pub height_offsets_m: Vector3<f64>,
    /// `None` where a leg cannot reach or J is exactly singular.
    pub coupling: Option<crate::model::Coupling>,
    /// Whether every leg reaches (rail limits aside).
    pub reachable: bool,
}

impl TiltCell {
    const EMPTY: Self = Self {
        alpha_rad: 0.0,
        beta_rad: 0.0,
        parasitic: None,
        height_offsets_m: Vector3::new(0.0, 0.0, 0.0),
        coupling: None,
        reachable: false,
    };
}

/// Analyses one tilt with the rail limits of `free` removed.
pub fn analyse_tilt(
    free: &Mechanism,
    alpha_rad: f64,
    beta_rad: f64,
    trig: &TiltTrig,
    options: &AnalysisOptions,
) -> TiltCell {
    let mut cell = TiltCell {
        alpha_rad,
        beta_rad,
        ..TiltCell::EMPTY
    };
    let z_ref = 0.0;
    match Kinematics::with_trig(free, Pose::new(alpha_rad, beta_rad, z_ref), trig) {
        Ok(kin) => {
            let p = &kin.platform;
            cell.parasitic = Some((p.x_m, p.y_m, p.gamma_rad));
            cell.height_offsets_m = kin.slider_heights_m().add_scalar(-z_ref);
            cell.reachable = true;
            cell.coupling = JointMass::of(free, &kin, options).ok().map(|a| a.coupling);
        }
        Err(crate::model::PoseError::Unreachable { .. }) => {
            // The parasitic motion is still defined; report it for the unreachable cell.
            cell.parasitic = parasitic_motion(free, alpha_rad, beta_rad).ok();
        }
        Err(_) => {}
    }
    cell
}

/// The mechanism with unbounded rails, for the z-independent part of a sweep.
pub fn without_rails(mech: &Mechanism) -> Mechanism {
    let mut free = mech.clone();
    free.geometry.rail_min_m = None;
    free.geometry.rail_max_m = None;
    free
}

/// β values with their sines and cosines, shared by every α row.
fn beta_trig(beta: &Axis) -> Vec<(f64, f64, f64)> {
    beta.values()
        .into_iter()
        .map(|b| {
            let (s, c) = b.sin_cos();
            (b, s, c)
        })
        .collect()
}

/// The cells of one α row.
fn analyse_row<'a>(
    free: &'a Mechanism,
    alpha_rad: f64,
    betas: &'a [(f64, f64, f64)],
    options: &'a AnalysisOptions,
) -> impl Iterator<Item = TiltCell> + 'a {
    let (sin_alpha, cos_alpha) = alpha_rad.sin_cos();
    betas.iter().map(move |&(b, sin_beta, cos_beta)| {
        let trig = TiltTrig {
            sin_alpha,
            cos_alpha,
            sin_beta,
            cos_beta,
        };
        analyse_tilt(free, alpha_rad, b, &trig, options)
    })
}

/// Analyses a whole (α, β) grid, rows of α in parallel; cells in row-major order (α outer).
pub fn analyse_tilts(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    options: &AnalysisOptions,
) -> Vec<TiltCell> {
    let free = without_rails(mech);
    let betas = beta_trig(beta);
    let mut cells = vec![TiltCell::EMPTY; alpha.count * beta.count];
    if beta.count == 0 {
        return cells;
    }
    cells
        .par_chunks_mut(beta.count)
        .enumerate()
        .for_each(|(ka, row)| {
            for (slot, cell) in
                row.iter_mut()
                    .zip(analyse_row(&free, alpha.value(ka), &betas, options))
            {
                *slot = cell;
            }
        });
    cells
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
}

/// The sweep CSV's column names.
pub const SWEEP_COLUMNS: &str = "alpha,beta,z,x,y,gamma,ici1,ici2,ici3,m1,m2,m3,detJ,reachable";

impl SweepRecord {
    /// The record of `cell` at height `z_m`; unreachable cells keep x, y, γ where defined and
    /// leave the coupling fields empty.
    pub fn new(mech: &Mechanism, cell: &TiltCell, z_m: f64) -> Self {
        let g = &mech.geometry;
        let on_rails = cell.height_offsets_m.iter().all(|f| {
            let h = z_m + f;
            g.rail_min_m.is_none_or(|lo| h >= lo) && g.rail_max_m.is_none_or(|hi| h <= hi)
        });
        let reachable = cell.reachable && on_rails;
        let c = cell.coupling.filter(|_| reachable);
        let (x, y, gamma) = match cell.parasitic {
            Some((x, y, g)) => (Some(x), Some(y), Some(g)),
            None => (None, None, None),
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
    let free = without_rails(mech);
    let betas = beta_trig(beta);
    let zs = z.values();
    let per_alpha = (beta.count * z.count) as u64;
    let block = (rayon::current_num_threads() * 8).max(1);
    let mut summary = SweepSummary::default();
    let mut ka = 0;
    while ka < alpha.count {
        let end = (ka + block).min(alpha.count);
        let chunks: Vec<anyhow::Result<(Vec<u8>, u64)>> = (ka..end)
            .into_par_iter()
            .map(|k| {
                let mut w = csv::WriterBuilder::new()
                    .has_headers(false)
                    .from_writer(Vec::with_capacity(betas.len() * zs.len() * 200));
                let mut reachable = 0;
                for cell in analyse_row(&free, alpha.value(k), &betas, options) {
                    for &z_m in &zs {
                        let rec = SweepRecord::new(mech, &cell, z_m);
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
