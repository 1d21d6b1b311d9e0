//! Smoothing differentiation of sampled signals: a local least-squares polynomial around each
//! sample (Savitzky–Golay's filter, generalised to irregular sampling).
//!
//! At each sample time tᵢ the samples with |tⱼ − tᵢ| ≤ w/2 (to rounding) are fitted by a polynomial of degree
//! d in (tⱼ − tᵢ) by least squares (Householder QR of the scaled Vandermonde matrix, from
//! nalgebra); its value and first two derivatives at tᵢ are the estimates. With equal spacing
//! and a full window this is exactly Savitzky–Golay's filter; where the spacing varies, or near
//! the ends of a run, the fit simply uses the samples it has. A window holding fewer than d + 2
//! samples (a gap in the data, a sparse stretch) is widened to the d + 2 samples nearest in
//! time, so that the fit always has one degree of freedom to average over.
//!
//! The default window is 20 median spacings (a 21-point window at the run's median rate) and
//! the default degree 3: a cubic is exact for motions up to a cubic in time over the window,
//! and its second derivative's noise is that of a quadratic's (the odd term does not change the
//! centre's even coefficients on a symmetric window).

use nalgebra::{DMatrix, Vector3};

/// The fit's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalPolynomial {
    /// The window w (s): samples within w/2 of the time fitted. `None`: 20 median spacings.
    pub window_secs: Option<f64>,
    /// The polynomial's degree d, 2 to [`MAX_DEGREE`]. Default 3.
    pub degree: usize,
}

/// The highest degree offered: beyond quintic the fit follows the noise more than the motion.
pub const MAX_DEGREE: usize = 5;

/// The default window in median spacings.
pub const DEFAULT_WINDOW_SPACINGS: f64 = 20.0;

impl Default for LocalPolynomial {
    fn default() -> Self {
        Self {
            window_secs: None,
            degree: 3,
        }
    }
}

/// Why the settings cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SmoothError {
    #[error(
        "the smoothing degree must be 2 to {MAX_DEGREE} (a second derivative needs 2), got {0}"
    )]
    Degree(usize),
    #[error(
        "the smoothing window must be a positive number of seconds, got {}",
        crate::human::Num(*.0)
    )]
    Window(f64),
    #[error(
        "the smoothing window {} s is wider than the run ({} s from its first sample to its \
         last): every fit would span the whole run; give a window of a few sample spacings",
        crate::human::Num(*.window_secs),
        crate::human::Num(*.span_secs)
    )]
    WiderThanRun { window_secs: f64, span_secs: f64 },
    #[error("a run of {samples} samples is too short for a degree-{degree} fit: it needs {needed}")]
    TooShort {
        samples: usize,
        degree: usize,
        needed: usize,
    },
    /// A signal asked the work to stop ([`crate::interrupt`]).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
}

/// Value, rate and acceleration of each of three channels at every sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Derivatives {
    pub value: Vec<Vector3<f64>>,
    pub rate: Vec<Vector3<f64>>,
    pub acceleration: Vec<Vector3<f64>>,
    /// The window used (s).
    pub window_secs: f64,
}

impl LocalPolynomial {
    /// The degree and any window given are usable.
    pub fn validate(&self) -> Result<(), SmoothError> {
        if !(2..=MAX_DEGREE).contains(&self.degree) {
            return Err(SmoothError::Degree(self.degree));
        }
        match self.window_secs {
            Some(w) if !(w.is_finite() && w > 0.0) => Err(SmoothError::Window(w)),
            _ => Ok(()),
        }
    }

    /// The window for samples at `times` (strictly increasing, at least two).
    pub fn window_for(&self, times: &[f64]) -> Result<f64, SmoothError> {
        match self.window_secs {
            Some(w) if w.is_finite() && w > 0.0 => Ok(w),
            Some(w) => Err(SmoothError::Window(w)),
            None => {
                let mut spacings: Vec<f64> = times.windows(2).map(|p| p[1] - p[0]).collect();
                let mid = spacings.len() / 2;
                let (_, median, _) = spacings.select_nth_unstable_by(mid, f64::total_cmp);
                Ok(DEFAULT_WINDOW_SPACINGS * *median)
            }
        }
    }

    /// The fit at every sample of the three channels `values` taken at `times` (strictly
    /// increasing).
    pub fn derivatives(
        &self,
        times: &[f64],
        values: &[Vector3<f64>],
    ) -> Result<Derivatives, SmoothError> {
        self.validate()?;
        let d = self.degree;
        let n = times.len();
        let needed = d + 2;
        if n < needed {
            return Err(SmoothError::TooShort {
                samples: n,
                degree: d,
                needed,
            });
        }
        let window = self.window_for(times)?;
        // A window given wider than the run: every sample's fit would take every sample,
        // work that grows as the square of the run, for a fit that smooths nothing away. (The
        // default, 20 spacings, is wider only for a run of under 21 samples, whose fits are
        // cheap: each takes the samples it has.)
        let span = times[n - 1] - times[0];
        if self.window_secs.is_some() && window > span {
            return Err(SmoothError::WiderThanRun {
                window_secs: window,
                span_secs: span,
            });
        }
        // Within w/2 to rounding: on an even grid the window's end falls on a sample, which
        // rounding would otherwise keep or drop at random (a 20- or 21-point window).
        let half = 0.5 * window * (1.0 + 1e-9);
        let mut out = Derivatives {
            value: Vec::with_capacity(n),
            rate: Vec::with_capacity(n),
            acceleration: Vec::with_capacity(n),
            window_secs: window,
        };
        let (mut lo, mut hi) = (0usize, 0usize);
        for (i, &ti) in times.iter().enumerate() {
            // A stop is seen within a sample's fit (a few µs).
            crate::interrupt::check(|| format!("smoothing, at sample {i} of {n}"))?;
            // The samples within w/2: [lo, hi).
            while times[lo] < ti - half {
                lo += 1;
            }
            hi = hi.max(i + 1);
            while hi < n && times[hi] <= ti + half {
                hi += 1;
            }
            let (a, b) = widened(times, i, lo, hi, needed);
            let fit = fit_at(times, values, i, a, b, d);
            out.value.push(fit[0]);
            out.rate.push(fit[1]);
            out.acceleration.push(fit[2]);
        }
        Ok(out)
    }
}

/// [lo, hi) widened, nearest sample first, to at least `needed` samples around `i`.
fn widened(times: &[f64], i: usize, lo: usize, hi: usize, needed: usize) -> (usize, usize) {
    let (mut a, mut b) = (lo, hi);
    let ti = times[i];
    while b - a < needed {
        let left = (a > 0).then(|| ti - times[a - 1]);
        let right = (b < times.len()).then(|| times[b] - ti);
        match (left, right) {
            (Some(l), Some(r)) if l <= r => a -= 1,
            (Some(_), None) => a -= 1,
            (_, Some(_)) => b += 1,
            (None, None) => break,
        }
    }
    (a, b)
}

/// The value and first two derivatives at `times[i]` of the degree-`d` least-squares fit to
/// the samples [a, b).
fn fit_at(
    times: &[f64],
    values: &[Vector3<f64>],
    i: usize,
    a: usize,
    b: usize,
    d: usize,
) -> [Vector3<f64>; 3] {
    let ti = times[i];
    let m = b - a;
    // τ = (t − tᵢ) / s on about [−1, 1], so the Vandermonde's columns are of one size.
    let s = (times[b - 1] - ti).abs().max((ti - times[a]).abs());
    let s = if s > 0.0 { s } else { 1.0 };
    let v = DMatrix::from_fn(m, d + 1, |r, c| ((times[a + r] - ti) / s).powi(c as i32));
    let mut y = DMatrix::from_fn(m, 3, |r, c| values[a + r][c]);
    let qr = v.qr();
    qr.q_tr_mul(&mut y);
    let r = qr.r();
    let top = y.rows(0, d + 1).into_owned();
    // R is invertible: m ≥ d + 2 distinct times.
    let c = r
        .solve_upper_triangular(&top)
        .unwrap_or_else(|| DMatrix::zeros(d + 1, 3));
    let row = |k: usize, f: f64| Vector3::new(c[(k, 0)], c[(k, 1)], c[(k, 2)]) * f;
    [row(0, 1.0), row(1, 1.0 / s), row(2, 2.0 / (s * s))]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn splitmix(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal deviate (Box–Muller).
    fn normal(state: &mut u64) -> f64 {
        let (u, v) = (splitmix(state).max(1e-300), splitmix(state));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// A cubic in time is fitted exactly, on irregular samples with a gap, at every sample
    /// (the ends and the gap included): value, rate and acceleration in closed form.
    #[test]
    fn a_cubic_is_differentiated_exactly_on_irregular_samples() {
        let mut seed = 7;
        let mut times = Vec::new();
        let mut t = 0.0;
        for k in 0..400 {
            t += 1e-3 * (0.5 + splitmix(&mut seed));
            if k == 200 {
                t += 0.05; // a gap of fifty spacings
            }
            times.push(t);
        }
        let f = |t: f64| {
            [
                0.05 + 0.01 * t - 0.3 * t * t + 0.7 * t * t * t,
                -0.02 * t,
                1.0,
            ]
        };
        let df = |t: f64| [0.01 - 0.6 * t + 2.1 * t * t, -0.02, 0.0];
        let ddf = |t: f64| [-0.6 + 4.2 * t, 0.0, 0.0];
        let values: Vec<Vector3<f64>> = times.iter().map(|&t| Vector3::from(f(t))).collect();
        let fit = LocalPolynomial::default()
            .derivatives(&times, &values)
            .unwrap();
        for (k, &t) in times.iter().enumerate() {
            assert!((fit.value[k] - Vector3::from(f(t))).amax() < 1e-14);
            assert!((fit.rate[k] - Vector3::from(df(t))).amax() < 1e-11, "{k}");
            assert!(
                (fit.acceleration[k] - Vector3::from(ddf(t))).amax() < 1e-8,
                "{k}: {} vs {:?}",
                fit.acceleration[k],
                ddf(t)
            );
        }
    }

    /// On white noise of standard deviation σ the estimates scatter as least squares says:
    /// σ √((VᵀV)⁻¹)ₖₖ for coefficient k, computed here by the normal equations' inverse
    /// (not the QR the fit uses), within 4 % over 20 000 samples.
    #[test]
    fn noise_passes_as_least_squares_predicts() {
        let n = 20_000;
        let dt = 1e-3;
        let sigma = 1e-6;
        let mut seed = 11;
        let times: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let values: Vec<Vector3<f64>> = (0..n)
            .map(|_| Vector3::new(normal(&mut seed), normal(&mut seed), 0.0) * sigma)
            .collect();
        let fit = LocalPolynomial {
            window_secs: Some(20.0 * dt),
            degree: 3,
        }
        .derivatives(&times, &values)
        .unwrap();
        // The interior's window: 21 points at τ = k/10, k = −10..10.
        let v = DMatrix::from_fn(21, 4, |r, c| ((r as f64 - 10.0) / 10.0).powi(c as i32));
        let inv = (v.transpose() * &v).try_inverse().unwrap();
        let scale = [1.0, 1.0 / (10.0 * dt), 2.0 / (10.0 * dt).powi(2)];
        let interior = 20..n - 20;
        for (k, est) in [&fit.value, &fit.rate, &fit.acceleration]
            .iter()
            .enumerate()
        {
            let predicted = sigma * inv[(k, k)].sqrt() * scale[k];
            let m = interior.len() as f64;
            let rms = (interior
                .clone()
                .map(|i| est[i].x.powi(2) + est[i].y.powi(2))
                .sum::<f64>()
                / (2.0 * m))
                .sqrt();
            assert!(
                (rms / predicted - 1.0).abs() < 0.04,
                "derivative {k}: {rms:e} vs {predicted:e}"
            );
        }
    }

    #[test]
    fn bad_settings_are_refused() {
        let times: Vec<f64> = (0..10).map(f64::from).collect();
        let values = vec![Vector3::zeros(); 10];
        let fit = |w, d| {
            LocalPolynomial {
                window_secs: w,
                degree: d,
            }
            .derivatives(&times, &values)
            .unwrap_err()
            .to_string()
        };
        assert!(fit(None, 1).contains("degree must be 2 to 5"));
        assert!(fit(Some(0.0), 3).contains("positive number of seconds"));
        assert!(fit(Some(f64::NAN), 3).contains("positive number of seconds"));
        let short = LocalPolynomial::default()
            .derivatives(&times[..4], &values[..4])
            .unwrap_err();
        assert!(short.to_string().contains("needs 5"), "{short}");
    }
}
