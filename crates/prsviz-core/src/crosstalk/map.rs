//! The linearised crosstalk over a grid of tilts: what `plot crosstalk-map`, the window's map
//! and Python's `crosstalk_map` show.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use super::{CrosstalkError, CrosstalkSettings, LinearLoop, kappa};
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use crate::simulate::PdGains;

/// One cell of a crosstalk map: the linearised X and the indices beside it; `None` where the
/// pose cannot be reached, J is singular or the loop does not settle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapCell {
    pub pose: Pose,
    /// X from the linearised loop (m; row = the stepped leg).
    pub linear_m: Option<nalgebra::Matrix3<f64>>,
    /// The largest ICI_i and the largest off-diagonal κ_ij.
    pub ici_max: Option<f64>,
    pub kappa_max: Option<f64>,
    pub det_j: Option<f64>,
}

impl MapCell {
    /// The largest off-diagonal X: the worst disturbance of a leg by another's step.
    pub fn largest_m(&self) -> Option<f64> {
        self.linear_m.map(|x| off_diagonal(&x).fold(0.0, f64::max))
    }

    /// The mean of the six off-diagonal entries.
    pub fn mean_m(&self) -> Option<f64> {
        self.linear_m.map(|x| off_diagonal(&x).sum::<f64>() / 6.0)
    }
}

/// The six entries of X off its diagonal.
pub fn off_diagonal(x: &nalgebra::Matrix3<f64>) -> impl Iterator<Item = f64> + '_ {
    (0..3).flat_map(move |i| (0..3).filter(move |&j| j != i).map(move |j| x[(i, j)]))
}

/// The cell at one pose.
pub fn cell(
    mech: &Mechanism,
    pose: Pose,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
) -> MapCell {
    let analysis = StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).ok();
    let linear_m = analysis.as_ref().and_then(|_| {
        LinearLoop::at(mech, pose, gains)
            .and_then(|l| l.crosstalk(step_m, settings))
            .ok()
    });
    MapCell {
        pose,
        linear_m,
        ici_max: analysis
            .as_ref()
            .map(|a| a.coupling.ici.iter().copied().fold(0.0, f64::max)),
        kappa_max: analysis
            .as_ref()
            .map(|a| off_diagonal(&kappa(&a.joint_mass)).fold(0.0, f64::max)),
        det_j: analysis.map(|a| a.coupling.det_j),
    }
}

/// The cells over α × β at height `z_m` (α outer, as the sweep's rows), in parallel.
pub fn linear_map(
    mech: &Mechanism,
    alphas: &[f64],
    betas: &[f64],
    z_m: f64,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
) -> Result<Vec<MapCell>, CrosstalkError> {
    check_step(step_m)?;
    let cells: Vec<MapCell> = alphas
        .par_iter()
        .flat_map_iter(|&a| row(mech, a, betas, z_m, gains, step_m, settings))
        .collect();
    // A signal stops every row at its next cell (a row of a million cells would take half a
    // minute); the map is then incomplete, and refused.
    if crate::interrupt::requested() {
        return Err(CrosstalkError::Interrupted);
    }
    Ok(cells)
}

/// A map's step must be a finite non-zero length.
fn check_step(step_m: f64) -> Result<(), CrosstalkError> {
    if step_m.is_finite() && step_m != 0.0 {
        Ok(())
    } else {
        Err(CrosstalkError::Step { step_m })
    }
}

/// The cells of one α row, β in order.
fn row(
    mech: &Mechanism,
    alpha: f64,
    betas: &[f64],
    z_m: f64,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
) -> Vec<MapCell> {
    betas
        .iter()
        .take_while(|_| !crate::interrupt::requested())
        .map(|&b| cell(mech, Pose::new(alpha, b, z_m), gains, step_m, settings))
        .collect()
}

/// As [`linear_map`], for a caller that may no longer want it (the window, after a design or
/// gain edit): once `cancel` is true the rows not yet begun are skipped and `Ok(None)` is
/// returned. A cell costs about 28 µs in a release build (a map of the window's 61 × 61 about
/// 0.1 s; 24 s in the tests' debug build), so a stale map must not run to its end.
#[allow(clippy::too_many_arguments)]
pub fn linear_map_cancellable(
    mech: &Mechanism,
    alphas: &[f64],
    betas: &[f64],
    z_m: f64,
    gains: &PdGains,
    step_m: f64,
    settings: &CrosstalkSettings,
    cancel: &AtomicBool,
) -> Result<Option<Vec<MapCell>>, CrosstalkError> {
    check_step(step_m)?;
    let rows: Option<Vec<Vec<MapCell>>> = alphas
        .par_iter()
        .map(|&a| {
            (!cancel.load(Ordering::Relaxed))
                .then(|| row(mech, a, betas, z_m, gains, step_m, settings))
        })
        .collect();
    Ok(rows
        .filter(|_| !cancel.load(Ordering::Relaxed))
        .map(|rows| rows.into_iter().flatten().collect()))
}

/// A map cell as CSV (SI units): the largest and mean off-diagonal X, the indices, and the
/// simulated largest X where the plot marks the cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapRecord {
    pub alpha: f64,
    pub beta: f64,
    pub z: f64,
    pub crosstalk_max_m: Option<f64>,
    pub crosstalk_mean_m: Option<f64>,
    pub kappa_max: Option<f64>,
    pub ici_max: Option<f64>,
    #[serde(rename = "detJ")]
    pub det_j: Option<f64>,
    pub simulated_max_m: Option<f64>,
}

impl MapRecord {
    pub fn of(c: &MapCell, simulated_max_m: Option<f64>) -> Self {
        Self {
            alpha: c.pose.alpha_rad,
            beta: c.pose.beta_rad,
            z: c.pose.z_m,
            crosstalk_max_m: c.largest_m(),
            crosstalk_mean_m: c.mean_m(),
            kappa_max: c.kappa_max,
            ici_max: c.ici_max,
            det_j: c.det_j,
            simulated_max_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PdGains {
        PdGains {
            kp_n_per_m: [2000.0; 3],
            kd_ns_per_m: [4.0; 3],
        }
    }

    /// The map is its cells, α outer, each the one [`cell`] gives at that pose; a cancelled map
    /// returns nothing, not a part of itself.
    #[test]
    fn a_map_is_its_cells_and_a_cancelled_one_is_nothing() {
        let mech = Mechanism::paper();
        let (alphas, betas) = ([-0.1, 0.0, 0.2], [0.05, -0.15]);
        let settings = CrosstalkSettings::default();
        let z = 0.084846;
        let cells = linear_map(&mech, &alphas, &betas, z, &gains(), 1e-3, &settings).unwrap();
        assert_eq!(cells.len(), 6);
        for (k, c) in cells.iter().enumerate() {
            let pose = Pose::new(alphas[k / 2], betas[k % 2], z);
            assert_eq!(*c, cell(&mech, pose, &gains(), 1e-3, &settings));
            assert!(c.largest_m().is_some_and(|x| x > 0.0), "{c:?}");
        }
        let cancelled = linear_map_cancellable(
            &mech,
            &alphas,
            &betas,
            z,
            &gains(),
            1e-3,
            &settings,
            &AtomicBool::new(true),
        );
        assert_eq!(cancelled.unwrap(), None);
        // A step of zero is refused whether or not the map is wanted.
        assert!(linear_map(&mech, &alphas, &betas, z, &gains(), 0.0, &settings).is_err());
    }
}
