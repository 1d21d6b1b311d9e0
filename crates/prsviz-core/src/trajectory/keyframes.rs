//! Keyframed coordinates: (time, value) pairs joined by linear, natural cubic spline or
//! smooth-step segments, with analytic first and second derivatives.

use super::expr::Jet;
use crate::human::Num;

/// How keyframes are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Straight segments: continuous value, velocity jumps at keyframes, zero acceleration
    /// inside a segment (at a keyframe the segment to its right is used).
    Linear,
    /// The natural cubic spline: C² (value, velocity and acceleration continuous), zero
    /// acceleration at the first and last keyframe.
    Cubic,
    /// Each segment eased by 3u² − 2u³: C¹, at rest at every keyframe.
    Smoothstep,
}

/// A validated keyframe curve. Strictly before the first keyframe and after the last the value
/// holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframes {
    times: Vec<f64>,
    values: Vec<f64>,
    interpolation: Interpolation,
    /// Second derivatives at the knots (cubic only).
    moments: Vec<f64>,
}

/// Why keyframes were refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum KeyframeError {
    #[error("needs at least one keyframe")]
    Empty,
    #[error("keyframe {index} has a non-finite time or value")]
    NonFinite { index: usize },
    #[error(
        "keyframe {index} at t = {} s is not after keyframe {prev_index} at t = {} s (times must \
         increase strictly)",
        Num(*t),
        Num(*prev_t)
    )]
    NotIncreasing {
        index: usize,
        t: f64,
        prev_index: usize,
        prev_t: f64,
    },
}

impl Keyframes {
    pub fn new(points: &[(f64, f64)], interpolation: Interpolation) -> Result<Self, KeyframeError> {
        if points.is_empty() {
            return Err(KeyframeError::Empty);
        }
        for (i, &(t, v)) in points.iter().enumerate() {
            if !(t.is_finite() && v.is_finite()) {
                return Err(KeyframeError::NonFinite { index: i });
            }
            if i > 0 && t <= points[i - 1].0 {
                return Err(KeyframeError::NotIncreasing {
                    index: i,
                    t,
                    prev_index: i - 1,
                    prev_t: points[i - 1].0,
                });
            }
        }
        let times: Vec<f64> = points.iter().map(|p| p.0).collect();
        let values: Vec<f64> = points.iter().map(|p| p.1).collect();
        let moments = if interpolation == Interpolation::Cubic {
            natural_spline_moments(&times, &values)
        } else {
            Vec::new()
        };
        Ok(Self {
            times,
            values,
            interpolation,
            moments,
        })
    }

    /// Value, velocity and acceleration at t. On [first, last] the curve's own derivatives are
    /// used, one-sided at the ends (at the first keyframe those of the first segment, at the
    /// last those of the last); only strictly before the first keyframe or after the last does
    /// the value hold with zero derivatives.
    pub fn eval(&self, t: f64) -> Jet {
        let n = self.times.len();
        if n == 1 || t < self.times[0] {
            return Jet::constant(self.values[0]);
        }
        if t > self.times[n - 1] {
            return Jet::constant(self.values[n - 1]);
        }
        // The segment [t_k, t_k+1) containing t; the last segment for t = t_last.
        let k = (self.times.partition_point(|&x| x <= t) - 1).min(n - 2);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let (y0, y1) = (self.values[k], self.values[k + 1]);
        let h = t1 - t0;
        let u = (t - t0) / h;
        match self.interpolation {
            Interpolation::Linear => Jet {
                value: y0 + (y1 - y0) * u,
                d1: (y1 - y0) / h,
                d2: 0.0,
            },
            Interpolation::Smoothstep => {
                let dy = y1 - y0;
                Jet {
                    value: y0 + dy * u * u * (3.0 - 2.0 * u),
                    d1: dy * 6.0 * u * (1.0 - u) / h,
                    d2: dy * 6.0 * (1.0 - 2.0 * u) / (h * h),
                }
            }
            Interpolation::Cubic => {
                let (m0, m1) = (self.moments[k], self.moments[k + 1]);
                let (a, b) = (t1 - t, t - t0);
                Jet {
                    value: m0 * a.powi(3) / (6.0 * h)
                        + m1 * b.powi(3) / (6.0 * h)
                        + (y0 / h - m0 * h / 6.0) * a
                        + (y1 / h - m1 * h / 6.0) * b,
                    d1: -m0 * a * a / (2.0 * h) + m1 * b * b / (2.0 * h) - (y0 / h - m0 * h / 6.0)
                        + (y1 / h - m1 * h / 6.0),
                    d2: (m0 * a + m1 * b) / h,
                }
            }
        }
    }
}

/// Second derivatives M_k of the natural cubic spline through (t_k, y_k): M_0 = M_n−1 = 0 and
/// h_k−1 M_k−1 + 2 (h_k−1 + h_k) M_k + h_k M_k+1 = 6 (Δ_k − Δ_k−1), by the Thomas algorithm.
fn natural_spline_moments(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    // Interior unknowns M_1..M_n−2.
    let size = n - 2;
    let mut diag = vec![0.0; size];
    let mut rhs = vec![0.0; size];
    for i in 0..size {
        let k = i + 1;
        diag[i] = 2.0 * (h[k - 1] + h[k]);
        rhs[i] = 6.0 * (slope[k] - slope[k - 1]);
    }
    for i in 1..size {
        let w = h[i] / diag[i - 1];
        diag[i] -= w * h[i];
        rhs[i] -= w * rhs[i - 1];
    }
    m[size] = rhs[size - 1] / diag[size - 1];
    for i in (0..size - 1).rev() {
        m[i + 1] = (rhs[i] - h[i + 1] * m[i + 2]) / diag[i];
    }
    m
}
