//! The linearised crosstalk over a grid of tilts: what `plot crosstalk-map`, the window's map
//! and Python's `crosstalk_map` show.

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
    if !(step_m.is_finite() && step_m != 0.0) {
        return Err(CrosstalkError::Step { step_m });
    }
    Ok(alphas
        .par_iter()
        .flat_map_iter(|&a| {
            betas
                .iter()
                .map(move |&b| cell(mech, Pose::new(a, b, z_m), gains, step_m, settings))
        })
        .collect())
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
