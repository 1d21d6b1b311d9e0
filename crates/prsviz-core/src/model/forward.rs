//! Forward kinematics: slider travels h → q0 = (α, β, z) by Newton's method with the analytic J.

use nalgebra::Vector3;

use super::invert_jacobian;
use super::kinematics::{Kinematics, Pose};
use super::mechanism::Mechanism;

/// Settings of the Newton solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardOptions {
    /// Converged when max_i |h_i(q0) − h_i| ≤ `tolerance_m`. Default 1e-12 m: a few hundred times
    /// the rounding of h at the paper's scale (~1e-17 m), far below any physical resolution.
    pub tolerance_m: f64,
    /// Newton iterations before giving up. Default 50; from the home pose the paper's workspace
    /// converges in 3–6.
    pub max_iterations: usize,
    /// Halvings of a step that would leave the workspace or raise the residual. Default 30.
    pub max_step_halvings: usize,
    /// Start here; `None` starts at α = β = 0 with z set so the mean slider height matches.
    pub initial_guess: Option<Pose>,
}

impl Default for ForwardOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-12,
            max_iterations: 50,
            max_step_halvings: 30,
            initial_guess: None,
        }
    }
}

/// A converged forward solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardSolution {
    pub pose: Pose,
    pub iterations: usize,
    pub residual_m: f64,
}

/// Why the forward kinematics found no pose.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ForwardError {
    #[error("the slider heights must be finite, got {heights_m:?}")]
    NonFinite { heights_m: [f64; 3] },
    #[error("the initial guess is unreachable: {0}")]
    UnreachableStart(super::kinematics::PoseError),
    #[error(
        "no convergence after {iterations} Newton iterations: residual {residual_m:e} m \
         (tolerance {tolerance_m:e} m); the heights may be outside the workspace"
    )]
    NoConvergence {
        iterations: usize,
        residual_m: f64,
        tolerance_m: f64,
    },
    #[error("J became singular at iteration {iteration} (det J = {det_j:e})")]
    Singular { iteration: usize, det_j: f64 },
}

/// Solves h(q0) = `heights_m` for q0.
pub fn forward_kinematics(
    mech: &Mechanism,
    heights_m: &Vector3<f64>,
    options: &ForwardOptions,
) -> Result<ForwardSolution, ForwardError> {
    if !heights_m.iter().all(|h| h.is_finite()) {
        return Err(ForwardError::NonFinite {
            heights_m: [heights_m.x, heights_m.y, heights_m.z],
        });
    }
    let start = options.initial_guess.unwrap_or_else(|| {
        // At zero tilt with every slider at the mean travel h̄ (docs/inclined-rails.md):
        // z = h̄ sin θ + sqrt(l² − (r − R + h̄ cos θ)²); h̄ + sqrt(l² − (R − r)²) for vertical rails.
        let g = &mech.geometry;
        let (c, s) = g.rail_cos_sin();
        let h = heights_m.mean();
        let across = g.platform_radius_m - g.base_radius_m + h * c;
        let rise = (g.link_length_m.powi(2) - across * across).max(0.0).sqrt();
        Pose::new(0.0, 0.0, h * s + rise)
    });
    let mut kin = Kinematics::at(mech, start).map_err(ForwardError::UnreachableStart)?;
    let residual = |k: &Kinematics| (k.slider_heights_m() - heights_m).amax();
    let mut r = residual(&kin);
    let mut iterations = 0;
    for iteration in 0..=options.max_iterations {
        iterations = iteration;
        if r <= options.tolerance_m {
            return Ok(ForwardSolution {
                pose: kin.pose,
                iterations: iteration,
                residual_m: r,
            });
        }
        if iteration == options.max_iterations {
            break;
        }
        let j_inv = invert_jacobian(&kin.jacobian).ok_or(ForwardError::Singular {
            iteration,
            det_j: kin.det_j(),
        })?;
        let step = j_inv * (kin.slider_heights_m() - heights_m);
        let q = kin.pose.to_vector();
        let mut scale = 1.0;
        let mut accepted = None;
        for _ in 0..=options.max_step_halvings {
            if let Ok(k) = Kinematics::at(mech, Pose::from_vector(&(q - step * scale))) {
                let rk = residual(&k);
                if rk < r {
                    accepted = Some((k, rk));
                    break;
                }
            }
            scale *= 0.5;
        }
        match accepted {
            Some((k, rk)) => {
                kin = k;
                r = rk;
            }
            // No step along the Newton direction lowers the residual: stuck.
            None => break,
        }
    }
    Err(ForwardError::NoConvergence {
        iterations,
        residual_m: r,
        tolerance_m: options.tolerance_m,
    })
}
