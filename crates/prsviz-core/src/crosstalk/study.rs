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

/// One pose's entries: X_ij with the pair candidates' values for each ordered pair, and the
/// row total Σ_j X_ij with the row candidates' for each stepped leg.
struct PoseEntries {
    pair: [(f64, [f64; 8]); 6],
    row: [(f64, [f64; 6]); 3],
}

fn entries(mech: &Mechanism, pose: Pose, x: &Matrix3<f64>) -> Option<PoseEntries> {
    let ix = indices(mech, pose)?;
    let mut pair = [(0.0, [0.0; 8]); 6];
    let mut row = [(0.0, [0.0; 6]); 3];
    let mut k = 0;
    for i in 0..3 {
        let mut total = 0.0;
        for j in (0..3).filter(|&j| j != i) {
            pair[k] = (x[(i, j)], pair_values(&ix, i, j));
            total += x[(i, j)];
            k += 1;
        }
        row[i] = (total, row_values(&ix, i));
    }
    Some(PoseEntries { pair, row })
}

/// Each candidate's Spearman ρ over the poses `of` (pair candidates, then row candidates).
fn rank_correlations<'a>(
    of: impl Iterator<Item = &'a PoseEntries> + Clone,
) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
    let pair_x: Vec<f64> = of.clone().flat_map(|e| e.pair.map(|p| p.0)).collect();
    let row_x: Vec<f64> = of.clone().flat_map(|e| e.row.map(|r| r.0)).collect();
    let pair = (0..PAIR_CANDIDATES.len())
        .map(|k| {
            let c: Vec<f64> = of.clone().flat_map(|e| e.pair.map(|p| p.1[k])).collect();
            spearman(&c, &pair_x)
        })
        .collect();
    let row = (0..ROW_CANDIDATES.len())
        .map(|k| {
            let c: Vec<f64> = of.clone().flat_map(|e| e.row.map(|r| r.1[k])).collect();
            spearman(&c, &row_x)
        })
        .collect();
    (pair, row)
}

/// The correlations over the cells of several designs pooled: each design's poses with its
/// own indices (a design sweep's question: across designs, does the index rank the crosstalk?).
pub fn correlate_designs(sets: &[(&Mechanism, &[Cell])]) -> Correlations {
    let all: Vec<PoseEntries> = sets
        .iter()
        .flat_map(|(m, cells)| cells.iter().map(move |(p, x)| (*m, p, x)))
        .filter_map(|(mech, pose, x)| entries(mech, *pose, x))
        .collect();
    let (pair, row) = rank_correlations(all.iter());
    Correlations {
        poses: all.len(),
        pair: PAIR_CANDIDATES.iter().copied().zip(pair).collect(),
        row: ROW_CANDIDATES.iter().copied().zip(row).collect(),
    }
}

/// A rank correlation with its bootstrap interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranked {
    /// Spearman's ρ over every pose (`None` where undefined: a constant sample).
    pub rho: Option<f64>,
    /// The 2.5th and 97.5th percentiles of ρ over the resamples (`None` where a resample's ρ
    /// is undefined, or there are fewer than two poses).
    pub interval: Option<(f64, f64)>,
}

/// The correlations with their intervals, over one set of poses.
#[derive(Clone, Debug, PartialEq)]
pub struct RankedCorrelations {
    /// Poses where the ICI is meaningful and X exists.
    pub poses: usize,
    /// Bootstrap resamples drawn.
    pub resamples: usize,
    /// Each [`PAIR_CANDIDATES`]' correlation with X_ij, then each [`ROW_CANDIDATES`]' with
    /// Σ_j X_ij.
    pub pair: Vec<(&'static str, Ranked)>,
    pub row: Vec<(&'static str, Ranked)>,
}

/// The most resamples offered (each costs a ranking of every candidate).
pub const MAX_RESAMPLES: usize = 100_000;

/// The correlations over `cells` with 95 % bootstrap intervals: `resamples` sets of the poses
/// drawn with replacement (seeded by `seed`: the same seed, the same intervals), each
/// candidate's ρ computed on each, the interval its 2.5th to 97.5th percentile. Poses, not
/// pairs, are resampled: the six pairs and three totals of one pose share its mass matrix and
/// are not independent draws. The interval is the percentile one (its coverage is tested).
pub fn correlate_with_intervals(
    mech: &Mechanism,
    cells: &[Cell],
    resamples: usize,
    seed: u64,
) -> RankedCorrelations {
    let all: Vec<PoseEntries> = cells
        .iter()
        .filter_map(|(pose, x)| entries(mech, *pose, x))
        .collect();
    let (pair, row) = rank_correlations(all.iter());
    let resamples = resamples.min(MAX_RESAMPLES);
    let split = pair.len();
    let intervals = bootstrap(all.len(), resamples, seed, |picks| {
        let (p, r) = rank_correlations(picks.iter().map(|&k| &all[k]));
        p.into_iter().chain(r).collect()
    });
    // Every candidate keeps its ρ; its interval is `None` where the bootstrap gave none (fewer
    // than two poses: then it gives no intervals at all).
    let ranked = |names: &[&'static str], rhos: Vec<Option<f64>>, offset: usize| {
        names
            .iter()
            .zip(rhos)
            .enumerate()
            .map(|(i, (name, rho))| {
                (
                    *name,
                    Ranked {
                        rho,
                        interval: intervals.get(offset + i).copied().flatten(),
                    },
                )
            })
            .collect()
    };
    RankedCorrelations {
        poses: all.len(),
        resamples,
        pair: ranked(&PAIR_CANDIDATES, pair, 0),
        row: ranked(&ROW_CANDIDATES, row, split),
    }
}

/// Percentile bootstrap: `resamples` draws of `n` units with replacement (seeded), `statistic`
/// of each draw's units (a vector of values, `None` where undefined), and each value's 2.5th
/// and 97.5th percentile over the draws (`None` where a draw left it undefined, or with fewer
/// than two units). An empty vector when there is nothing to draw.
fn bootstrap(
    n: usize,
    resamples: usize,
    seed: u64,
    statistic: impl Fn(&[usize]) -> Vec<Option<f64>>,
) -> Vec<Option<(f64, f64)>> {
    use rand_xoshiro::Xoshiro256PlusPlus;
    use rand_xoshiro::rand_core::{RngCore, SeedableRng};
    if n < 2 || resamples < 2 {
        return Vec::new();
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut draws: Vec<Vec<f64>> = Vec::new();
    let mut undefined: Vec<bool> = Vec::new();
    let mut picks = vec![0usize; n];
    for _ in 0..resamples {
        // The modulo's bias is below n / 2⁶⁴.
        picks
            .iter_mut()
            .for_each(|p| *p = (rng.next_u64() % n as u64) as usize);
        let values = statistic(&picks);
        if draws.is_empty() {
            draws = vec![Vec::with_capacity(resamples); values.len()];
            undefined = vec![false; values.len()];
        }
        for (k, v) in values.into_iter().enumerate().take(draws.len()) {
            match v {
                Some(v) => draws[k].push(v),
                None => undefined[k] = true,
            }
        }
    }
    draws
        .iter_mut()
        .zip(undefined)
        .map(|(d, undefined)| {
            if undefined {
                return None;
            }
            d.sort_by(f64::total_cmp);
            let at = |q: f64| d[(q * (d.len() - 1) as f64).round() as usize];
            Some((at(0.025), at(0.975)))
        })
        .collect()
}

/// The cells of `cells` within ±`half_rad` in both α and β (to 1e-9 rad).
pub fn within(cells: &[Cell], half_rad: f64) -> Vec<Cell> {
    cells
        .iter()
        .filter(|(p, _)| {
            p.alpha_rad.abs() <= half_rad + 1e-9 && p.beta_rad.abs() <= half_rad + 1e-9
        })
        .copied()
        .collect()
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

    /// The intervals' ρ is `correlate`'s (one route to the point estimate for both), they are
    /// the same for the same seed and not for another, and `within` keeps the region's cells.
    #[test]
    fn intervals_are_seeded_around_correlates_rho() {
        use super::*;
        let mech = Mechanism::paper();
        let gains = PdGains {
            kp_n_per_m: [2000.0; 3],
            kd_ns_per_m: [4.0; 3],
        };
        let tilts: Vec<f64> = (0..5)
            .map(|k| (-10.0 + 5.0 * k as f64).to_radians())
            .collect();
        let cells = linear_cells(&mech, &tilts, &gains, &CrosstalkSettings::default());
        assert_eq!(cells.len(), 25);
        let plain = correlate(&mech, &cells);
        let a = correlate_with_intervals(&mech, &cells, 100, 3);
        assert_eq!(a, correlate_with_intervals(&mech, &cells, 100, 3));
        assert_ne!(a, correlate_with_intervals(&mech, &cells, 100, 4));
        assert_eq!(a.poses, plain.poses);
        for (x, y) in a
            .pair
            .iter()
            .zip(&plain.pair)
            .chain(a.row.iter().zip(&plain.row))
        {
            assert_eq!((x.0, x.1.rho), *y);
        }
        assert!(a.pair[4].1.interval.is_some());
        assert_eq!(within(&cells, 5f64.to_radians()).len(), 9);
        // One pose: every candidate still named, none with an interval (no panic downstream).
        let one = correlate_with_intervals(&mech, &cells[12..13], 100, 3);
        assert_eq!(one.poses, 1);
        assert_eq!(
            (one.pair.len(), one.row.len()),
            (PAIR_CANDIDATES.len(), ROW_CANDIDATES.len())
        );
        assert!(
            one.pair
                .iter()
                .chain(&one.row)
                .all(|(_, r)| r.interval.is_none())
        );
    }

    /// The percentile bootstrap of Spearman's ρ covers the truth about 95 % of the time: 100
    /// samples of 150 bivariate normal pairs with correlation 0.6, whose Spearman ρ is
    /// (6/π) asin(0.3) (a closed form), each with 400 resamples.
    #[test]
    fn the_bootstrap_interval_covers_the_truth() {
        let r: f64 = 0.6;
        let truth = 6.0 / std::f64::consts::PI * (r / 2.0).asin();
        let mut state = 0x9e37_79b9_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (trials, n) = (100, 150);
        let mut covered = 0;
        for trial in 0..trials {
            let mut x = Vec::with_capacity(n);
            let mut y = Vec::with_capacity(n);
            for _ in 0..n {
                let (u, v) = (uniform(), uniform());
                let a = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                let b = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).sin();
                x.push(a);
                y.push(r * a + (1.0 - r * r).sqrt() * b);
            }
            let interval = super::bootstrap(n, 400, trial, |picks| {
                let xs: Vec<f64> = picks.iter().map(|&k| x[k]).collect();
                let ys: Vec<f64> = picks.iter().map(|&k| y[k]).collect();
                vec![spearman(&xs, &ys)]
            });
            let (lo, hi) = interval[0].unwrap();
            assert!(lo < hi);
            if (lo..=hi).contains(&truth) {
                covered += 1;
            }
        }
        // 95 % nominal; with 100 trials its standard error is 2.2 %.
        assert!(
            (88..=100).contains(&covered),
            "covered {covered} of {trials}"
        );
    }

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
