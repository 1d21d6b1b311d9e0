//! Does the ICI predict crosstalk? The Spearman rank correlation of each candidate index with
//! the crosstalk it should predict, over a workspace: what `prsviz reproduce` reports.

use nalgebra::Matrix3;

use super::map::{MapCell, cell};
use super::{CrosstalkSettings, kappa};
use crate::design::{inertia_ratios_and_condition, upper_triangle};
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use crate::simulate::PdGains;

/// Spearman's rank correlation of two equally long samples: Pearson's correlation of their
/// ranks, ties given their mean rank. `None` for fewer than two pairs or a constant sample.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    let n = x.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// 1-based ranks, ties sharing their mean rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < order.len() {
        let mut end = k;
        while end + 1 < order.len() && v[order[end + 1]] == v[order[k]] {
            end += 1;
        }
        let mean = (k + end) as f64 / 2.0 + 1.0;
        for &i in &order[k..=end] {
            r[i] = mean;
        }
        k = end + 1;
    }
    r
}

/// The indices of one pose that might predict its crosstalk.
struct Indices {
    ici: [f64; 3],
    delta: [f64; 3],
    kappa: Matrix3<f64>,
    dominance: [f64; 3],
    rho: [f64; 3],
    cond: f64,
}

fn indices(mech: &Mechanism, pose: Pose) -> Option<Indices> {
    let a = StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).ok()?;
    if !a.coupling.is_valid() {
        return None;
    }
    let m = &a.joint_mass;
    let (rho, cond) = inertia_ratios_and_condition(&upper_triangle(m))?;
    Some(Indices {
        ici: a.coupling.ici,
        delta: a.coupling.delta,
        kappa: kappa(m),
        dominance: a.coupling.dominance_kg,
        rho,
        cond,
    })
}

/// The candidates for one leg j disturbed by leg i's step, by name.
pub const PAIR_CANDIDATES: [&str; 8] = [
    "ICI_j (the disturbed leg's)",
    "ICI_i (the stepped leg's)",
    "δ_j",
    "δ_i",
    "κ_ij = |M_g(i,j)| / M_g(j,j)",
    "M_j",
    "ρ_j",
    "cond M_g",
];

fn pair_values(x: &Indices, i: usize, j: usize) -> [f64; 8] {
    [
        x.ici[j],
        x.ici[i],
        x.delta[j],
        x.delta[i],
        x.kappa[(i, j)],
        x.dominance[j],
        x.rho[j],
        x.cond,
    ]
}

/// The candidates for the total disturbance Σ_{j≠i} X_ij of the other two legs by leg i's step.
pub const ROW_CANDIDATES: [&str; 6] = [
    "ICI_i (the stepped leg's)",
    "δ_i",
    "Σ_j κ_ij",
    "M_i",
    "ρ_i",
    "cond M_g",
];

fn row_values(x: &Indices, i: usize) -> [f64; 6] {
    let others = (0..3).filter(|&j| j != i);
    [
        x.ici[i],
        x.delta[i],
        others.map(|j| x.kappa[(i, j)]).sum(),
        x.dominance[i],
        x.rho[i],
        x.cond,
    ]
}

/// The correlations over a set of poses: each candidate's Spearman ρ with X_ij (every ordered
/// pair i ≠ j of every pose) and with the row totals.
#[derive(Clone, Debug, PartialEq)]
pub struct Correlations {
    /// Poses where the ICI is meaningful and X exists.
    pub poses: usize,
    pub pair: Vec<(&'static str, Option<f64>)>,
    pub row: Vec<(&'static str, Option<f64>)>,
}

/// Every ordered pair (i stepped, j disturbed) of every pose of `cells` where the ICI is
/// meaningful: X_ij with the [`PAIR_CANDIDATES`]' values, for scatter plots.
pub fn pair_samples(mech: &Mechanism, cells: &[(Pose, Matrix3<f64>)]) -> Vec<(f64, [f64; 8])> {
    let mut out = Vec::new();
    for (pose, x) in cells {
        let Some(ix) = indices(mech, *pose) else {
            continue;
        };
        for i in 0..3 {
            for j in (0..3).filter(|&j| j != i) {
                out.push((x[(i, j)], pair_values(&ix, i, j)));
            }
        }
    }
    out
}

/// A pose and its crosstalk matrix X (m).
pub type Cell = (Pose, Matrix3<f64>);

/// The correlations over `cells` (a pose and its X, the linearised map's or simulated).
pub fn correlate(mech: &Mechanism, cells: &[Cell]) -> Correlations {
    correlate_designs(&[(mech, cells)])
}

/// The correlations over the cells of several designs pooled: each design's poses with its
/// own indices (a design sweep's question: across designs, does the index rank the crosstalk?).
pub fn correlate_designs(sets: &[(&Mechanism, &[Cell])]) -> Correlations {
    let mut pair_x = Vec::new();
    let mut pair_c: Vec<Vec<f64>> = vec![Vec::new(); PAIR_CANDIDATES.len()];
    let mut row_x = Vec::new();
    let mut row_c: Vec<Vec<f64>> = vec![Vec::new(); ROW_CANDIDATES.len()];
    let mut poses = 0;
    for (mech, pose, x) in sets
        .iter()
        .flat_map(|(m, cells)| cells.iter().map(move |(p, x)| (*m, p, x)))
    {
        let Some(ix) = indices(mech, *pose) else {
            continue;
        };
        poses += 1;
        for i in 0..3 {
            let mut total = 0.0;
            for j in (0..3).filter(|&j| j != i) {
                pair_x.push(x[(i, j)]);
                total += x[(i, j)];
                for (k, v) in pair_values(&ix, i, j).into_iter().enumerate() {
                    pair_c[k].push(v);
                }
            }
            row_x.push(total);
            for (k, v) in row_values(&ix, i).into_iter().enumerate() {
                row_c[k].push(v);
            }
        }
    }
    Correlations {
        poses,
        pair: PAIR_CANDIDATES
            .iter()
            .zip(&pair_c)
            .map(|(n, c)| (*n, spearman(c, &pair_x)))
            .collect(),
        row: ROW_CANDIDATES
            .iter()
            .zip(&row_c)
            .map(|(n, c)| (*n, spearman(c, &row_x)))
            .collect(),
    }
}

/// The linearised X over α × β at the home height, for the study.
pub fn linear_cells(
    mech: &Mechanism,
    tilts: &[f64],
    gains: &PdGains,
    settings: &CrosstalkSettings,
) -> Vec<(Pose, Matrix3<f64>)> {
    let cells: Vec<MapCell> = grid(tilts, mech.geometry.home_z_m)
        .into_iter()
        .map(|p| cell(mech, p, gains, 1e-3, settings))
        .collect();
    cells
        .into_iter()
        .filter_map(|c| Some((c.pose, c.linear_m?)))
        .collect()
}

/// The simulated X (a 1 mm step of each leg under slider PD, `super::nonlinear`) at each pose
/// where it can be computed, in parallel; the poses where the loop cannot hold or the
/// simulation stops are left out.
pub fn simulated_cells(
    mech: &Mechanism,
    poses: &[Pose],
    gains: &PdGains,
    settings: &CrosstalkSettings,
) -> Vec<(Pose, Matrix3<f64>)> {
    use rayon::prelude::*;
    poses
        .par_iter()
        .filter_map(|&pose| {
            StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).ok()?;
            let lin = super::LinearLoop::at(mech, pose, gains).ok()?;
            let x = super::nonlinear(
                mech,
                &super::Controller::Pd,
                pose,
                &lin,
                gains,
                1e-3,
                settings,
            )
            .ok()?;
            Some((pose, x))
        })
        .collect()
}

/// The poses of a square grid of tilts, α outer, at height `z_m`.
pub fn grid(tilts: &[f64], z_m: f64) -> Vec<Pose> {
    tilts
        .iter()
        .flat_map(|&a| tilts.iter().map(move |&b| Pose::new(a, b, z_m)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::spearman;

    #[test]
    fn spearman_is_rank_correlation() {
        // Any increasing transform has ρ = 1, any decreasing one −1.
        let x = [0.3, -1.0, 2.5, 7.0, 0.0];
        let up: Vec<f64> = x.iter().map(|v: &f64| v.exp()).collect();
        let down: Vec<f64> = x.iter().map(|v| -v * v * v).collect();
        assert_eq!(spearman(&x, &up), Some(1.0));
        assert!((spearman(&x, &down).unwrap() + 1.0).abs() < 1e-15);
        // Without ties ρ = 1 − 6 Σd² / (n(n² − 1)): ranks (1..5) against (2, 1, 4, 3, 5),
        // Σd² = 4, ρ = 1 − 24/120 = 0.8.
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [20.0, 10.0, 40.0, 30.0, 50.0];
        assert!((spearman(&a, &b).unwrap() - 0.8).abs() < 1e-15);
        // Ties share their mean rank: (1, 2, 2, 3) has ranks (1, 2.5, 2.5, 4).
        let t = [1.0, 2.0, 2.0, 3.0];
        assert!((spearman(&t, &[1.0, 2.5, 2.5, 4.0]).unwrap() - 1.0).abs() < 1e-15);
        assert_eq!(spearman(&[1.0, 1.0], &[2.0, 3.0]), None);
    }
}
