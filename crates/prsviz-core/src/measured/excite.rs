//! An excitation trajectory for identification: a finite Fourier series in α, β and z that
//! keeps within the workspace, clear of singularity and of the rails' ends, and within a built
//! machine's joint ranges, parts and drives where its file sets them, chosen to minimise the
//! condition number of the stacked regressor over it. docs/measured-data.md, "Excitation".
//!
//! Each coordinate is q(t) = q_home + Σₖ aₖ (1 − cos(k ω t)), k = 1..H, ω = 2π/T: it starts and
//! ends at home at rest (q(0) = q(T) = q_home, q̇(0) = q̇(T) = 0), so the robot can run it
//! from home and repeat it, and its rates and accelerations are exact in closed form (no
//! differentiation). The coefficients are found by Nelder–Mead (argmin) from the best of
//! seeded random starts.

use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, Vector3};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};

use super::identify::{
    PARAMETER_COUNT, PredictedBase, geometric_mean_relative_std, named_base, predict, regressor,
};
use crate::human::Num;
use crate::model::{Kinematics, Mechanism, Pose};

/// What the excitation may do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExciteSettings {
    /// T (s): the period, and the trajectory's duration. Default 10 s.
    pub duration_secs: f64,
    /// H, the harmonics per coordinate. Default 4 (twelve coefficients).
    pub harmonics: usize,
    /// The largest tilt |α|, |β| from home (rad). Default 15°.
    pub max_tilt_rad: f64,
    /// The largest heave |z − z_home| (m). Default 10 mm.
    pub max_heave_m: f64,
    /// The closest |det J| may come to zero, as a fraction of home's. Default 0.3.
    pub min_det_ratio: f64,
    /// The clearance kept from each rail's ends (m). Default 2 mm.
    pub rail_margin_m: f64,
    /// Samples of the period the condition number is taken over. Default 200.
    pub samples: usize,
    /// Seeded random starts, and Nelder–Mead polishes from the best of them. Defaults 200, 3.
    pub starts: usize,
    pub polishes: usize,
    /// Nelder–Mead iterations per polish. Default 1500.
    pub iterations: u64,
    pub seed: u64,
    /// What the search minimises. Default [`Objective::Identifiability`].
    pub objective: Objective,
    /// The force noise (N, each leg) and sample rate (Hz) of the run the predicted standard
    /// deviations are for ([`Excitation::predicted`]). Defaults 0.01 N and 1 kHz.
    pub force_noise_n: f64,
    pub rate_hz: f64,
}

/// What the excitation's search minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// The geometric mean of the base parameters' predicted relative standard deviations (at
    /// any noise: they scale together), so that every one is determined as well as the
    /// limits allow: a D-optimal design of the regressor scaled by the parameters' sizes,
    /// but on the diagonal of the covariance, as the report gives it.
    Identifiability,
    /// The condition number of the column-scaled base regressor: every direction seen, but a
    /// small parameter (an inertia beside the masses) may still be lost in the noise.
    Condition,
}

impl Default for ExciteSettings {
    fn default() -> Self {
        Self {
            duration_secs: 10.0,
            harmonics: 4,
            max_tilt_rad: 15f64.to_radians(),
            max_heave_m: 0.01,
            min_det_ratio: 0.3,
            rail_margin_m: 0.002,
            samples: 200,
            starts: 200,
            polishes: 3,
            iterations: 1500,
            seed: 1,
            objective: Objective::Identifiability,
            force_noise_n: 0.01,
            rate_hz: 1000.0,
        }
    }
}

/// The most harmonics and samples offered (each sizes the search and its memory).
pub const MAX_HARMONICS: usize = 12;
pub const MAX_SAMPLES: usize = 5000;

/// An excitation found.
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    pub settings: ExciteSettings,
    pub home: Pose,
    /// aₖ of α, β (rad) and z (m), k = 1..H.
    pub coefficients: [Vec<f64>; 3],
    /// The condition number of the column-scaled base regressor over the period.
    pub condition_number: f64,
    /// The base parameters it was judged on (their indices in π).
    pub base: Vec<usize>,
    /// Each base parameter's standard deviation predicted for a run of this motion with the
    /// settings' force noise and sample rate ([`super::identify::predict`]).
    pub predicted: Vec<PredictedBase>,
}

/// Why no excitation was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExciteError {
    #[error("{what} must be {range}, got {value}")]
    Setting {
        what: &'static str,
        range: String,
        value: String,
    },
    #[error(
        "no start of the search stays within the workspace and the limits (tilt {max_tilt_deg}°, \
         heave {max_heave_m} m, det J ≥ {min_det_ratio} of home, {rail_margin_m} m from the rail \
         ends, and the mechanism file's joint, part and drive limits): loosen them, or give \
         the excitation longer (--duration)"
    )]
    NoFeasibleStart {
        max_tilt_deg: f64,
        max_heave_m: f64,
        min_det_ratio: f64,
        rail_margin_m: f64,
    },
    #[error("interrupted")]
    Interrupted,
}

impl Excitation {
    /// q, q̇, q̈ at t.
    pub fn motion(&self, t: f64) -> (Pose, Vector3<f64>, Vector3<f64>) {
        motion(
            &self.home,
            &self.coefficients,
            self.settings.duration_secs,
            t,
        )
    }

    /// The trajectory file (docs/file-formats.md): every command loads it.
    pub fn to_toml(&self, mech_name: &str) -> String {
        let w = format!("2*pi*t/{:?}", self.settings.duration_secs);
        let series = |home: f64, a: &[f64]| {
            let mut s = format!("{home:?}");
            for (k, ak) in a.iter().enumerate() {
                let sign = if *ak < 0.0 { '-' } else { '+' };
                s += &format!(" {sign} {:?}*(1 - cos({}*{w}))", ak.abs(), k + 1);
            }
            s
        };
        let [a, b, z] = &self.coefficients;
        format!(
            "# An excitation trajectory for identification, written by prsviz excite for `{mech_name}`.\n\
             # Each coordinate is its home value plus a sum of a_k (1 - cos(k 2 pi t / T)): it starts\n\
             # and ends at home at rest.\n\
             name = \"excite\"\n\
             description = \"Excitation: {h} harmonics over {T} s, condition number {c:.2} of the base regressor\"\n\
             duration = {T:?}\n\
             samples = {n}\n\
             alpha = \"{alpha}\"\n\
             beta = \"{beta}\"\n\
             z = \"{zs}\"\n",
            h = self.settings.harmonics,
            T = self.settings.duration_secs,
            c = self.condition_number,
            n = (self.settings.duration_secs * 100.0).round() as u64 + 1,
            alpha = series(self.home.alpha_rad, a),
            beta = series(self.home.beta_rad, b),
            zs = series(self.home.z_m, z),
        )
    }
}

fn motion(
    home: &Pose,
    coefficients: &[Vec<f64>; 3],
    period: f64,
    t: f64,
) -> (Pose, Vector3<f64>, Vector3<f64>) {
    let w = std::f64::consts::TAU / period;
    let mut q = Vector3::new(home.alpha_rad, home.beta_rad, home.z_m);
    let (mut qd, mut qdd) = (Vector3::zeros(), Vector3::zeros());
    for (c, a) in coefficients.iter().enumerate() {
        for (k, ak) in a.iter().enumerate() {
            let kw = (k + 1) as f64 * w;
            let (s, co) = (kw * t).sin_cos();
            q[c] += ak * (1.0 - co);
            qd[c] += ak * kw * s;
            qdd[c] += ak * kw * kw * co;
        }
    }
    (Pose::from_vector(&q), qd, qdd)
}

/// The search: the problem's view for the cost, in units of each coordinate's limit.
struct Search<'a> {
    mech: &'a Mechanism,
    settings: &'a ExciteSettings,
    /// A built machine's joint ranges and parts, made once (`None` without).
    real: Option<crate::model::RealLimits>,
    /// The mechanism's own parameters π, for its drives' forces τ = Y π.
    parameters: super::identify::Parameters,
    home: Pose,
    /// The base parameters judged (their indices), once known.
    base: Vec<usize>,
}

/// A cost far above any condition number or relative standard deviation a usable motion has: a
/// trajectory that breaks a limit (plus by how much), or one that loses a base parameter.
const INFEASIBLE: f64 = 1e12;

/// The share of each drive limit the search allows itself (the rest is the margin for the
/// dense check between its samples).
const DRIVE_SHARE: f64 = 0.98;

impl Search<'_> {
    /// Unit coefficients (each coordinate's sum of |aₖ| at most 1 keeps it within its limit
    /// since |1 − cos| ≤ 2: scaled by half the limit) to coefficients.
    fn coefficients(&self, unit: &[f64]) -> [Vec<f64>; 3] {
        let h = self.settings.harmonics;
        let scale = [
            0.5 * self.settings.max_tilt_rad,
            0.5 * self.settings.max_tilt_rad,
            0.5 * self.settings.max_heave_m,
        ];
        std::array::from_fn(|c| (0..h).map(|k| unit[c * h + k] * scale[c]).collect())
    }

    /// The column-scaled regressor over the period's samples, or how far the trajectory breaks
    /// a limit.
    fn stacked(&self, unit: &[f64]) -> Result<(DMatrix<f64>, Vec<Vector3<f64>>), f64> {
        let h = self.settings.harmonics;
        let mut excess = 0.0;
        for c in 0..3 {
            let sum: f64 = unit[c * h..(c + 1) * h].iter().map(|u| u.abs()).sum();
            excess += (sum - 1.0).max(0.0);
        }
        if excess > 0.0 {
            return Err(excess);
        }
        let coefficients = self.coefficients(unit);
        let n = self.settings.samples;
        let g = &self.mech.geometry;
        let home_det = self.mech.home_det_j();
        let mut w = DMatrix::zeros(3 * n, PARAMETER_COUNT);
        let mut rates = Vec::with_capacity(n);
        let mut broken = 0.0;
        for s in 0..n {
            let t = self.settings.duration_secs * s as f64 / n as f64;
            let (pose, qd, qdd) = motion(&self.home, &coefficients, self.settings.duration_secs, t);
            let Ok(kin) = Kinematics::at(self.mech, pose) else {
                broken += 1.0;
                continue;
            };
            let ratio = kin.det_j() / home_det;
            broken += (self.settings.min_det_ratio - ratio).max(0.0);
            let m = self.settings.rail_margin_m;
            for leg in &kin.legs {
                let hgt = leg.slider_height_m;
                if let Some(lo) = g.rail_min_m {
                    broken += (lo + m - hgt).max(0.0) / m;
                }
                if let Some(hi) = g.rail_max_m {
                    broken += (hgt - (hi - m)).max(0.0) / m;
                }
            }
            // A built machine's limits (docs/real-machine.md): its joints' ranges and parts,
            // and its drives' force (the inverse dynamics' τ), speed (ḣ) and acceleration (ḧ)
            // within 98 % of each limit, so that the dense check of the result (ten times as
            // many samples as the search's) finds them within the limits too.
            if let Some(real) = &self.real {
                broken += real
                    .at(self.mech, &kin, None)
                    .violations
                    .iter()
                    .map(|l| 1.0 + l.excess())
                    .sum::<f64>();
            }
            if broken > 0.0 {
                continue;
            }
            let Ok(y) = regressor(self.mech, pose, &qd, &qdd) else {
                broken += 1.0;
                continue;
            };
            // The drives: τ = Y π (the regressor is the inverse dynamics, linear in the
            // parameters), ḣ = J q̇ and ḧ = J q̈ + J̇ q̇.
            let d = &self.mech.drives;
            if !d.is_none() {
                let accelerations = || {
                    kin.motion(&kin.biases_direct(self.mech, &qd), &qd, &qdd)
                        .slider_accelerations_mps2()
                };
                for (limit, values) in [
                    (d.force_max_n, y * self.parameters),
                    (d.speed_max_mps, kin.jacobian * qd),
                    (
                        d.acceleration_max_mps2,
                        d.acceleration_max_mps2
                            .map_or_else(Vector3::zeros, |_| accelerations()),
                    ),
                ] {
                    if let Some(limit) = limit {
                        broken += values
                            .iter()
                            .map(|v| (v.abs() / (DRIVE_SHARE * limit) - 1.0).max(0.0))
                            .sum::<f64>();
                    }
                }
                if broken > 0.0 {
                    continue;
                }
            }
            w.view_mut((3 * s, 0), (3, PARAMETER_COUNT)).copy_from(&y);
            rates.push(kin.jacobian * qd);
        }
        if broken > 0.0 {
            Err(broken)
        } else {
            Ok((w, rates))
        }
    }

    /// The base parameters' standard deviations predicted for a run of `run_samples` with
    /// `force_noise_n`.
    fn predicted(&self, unit: &[f64], run_samples: f64, force_noise_n: f64) -> Vec<PredictedBase> {
        self.stacked(unit)
            .map(|(w, rates)| predict(self.mech, &w, &rates, run_samples, force_noise_n))
            .unwrap_or_default()
    }

    fn cost(&self, unit: &[f64]) -> f64 {
        if crate::interrupt::requested() {
            return INFEASIBLE;
        }
        match (self.stacked(unit), self.settings.objective) {
            (Err(broken), _) => INFEASIBLE * (1.0 + broken),
            (Ok((w, _)), Objective::Condition) => condition(&w, &self.base),
            (Ok((w, rates)), Objective::Identifiability) => {
                let n = (w.nrows() / 3) as f64;
                let found = predict(self.mech, &w, &rates, n, 1.0);
                // A motion that loses a base parameter the mechanism has is not a candidate.
                if found.len() < self.base.len() {
                    return INFEASIBLE;
                }
                // Their geometric mean: each parameter's relative standard deviation halved
                // counts the same, whichever it is (a largest one would chase the parameter the
                // limits can least help, the link's tiny moment, and lose the rest).
                let mean = geometric_mean_relative_std(&found);
                if mean.is_finite() { mean } else { INFEASIBLE }
            }
        }
    }
}

/// σ_max / σ_min of the columns `base` of `w`, each scaled to unit norm.
fn condition(w: &DMatrix<f64>, base: &[usize]) -> f64 {
    let cols: Vec<_> = base
        .iter()
        .map(|&k| {
            let c = w.column(k);
            let n = c.norm();
            if n > 0.0 { c / n } else { c.into_owned() }
        })
        .collect();
    let m = DMatrix::from_columns(&cols);
    let sv = m.singular_values();
    let (hi, lo) = (sv.max(), sv.min());
    if lo > 0.0 { hi / lo } else { INFEASIBLE }
}

/// Nelder–Mead's view of the search.
struct Cost<'s, 'a>(&'s Search<'a>);

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, unit: &Self::Param) -> Result<f64, Error> {
        Ok(self.0.cost(unit))
    }
}

/// The excitation for `mech` with `settings`.
pub fn excite(mech: &Mechanism, settings: &ExciteSettings) -> Result<Excitation, ExciteError> {
    let s = settings;
    let bad = |what: &'static str, range: &str, value: String| ExciteError::Setting {
        what,
        range: range.into(),
        value,
    };
    if !(s.duration_secs.is_finite() && s.duration_secs > 0.0 && s.duration_secs <= 3600.0) {
        return Err(bad(
            "the duration",
            "above 0 and at most 3600 s",
            Num(s.duration_secs).to_string(),
        ));
    }
    if !(1..=MAX_HARMONICS).contains(&s.harmonics) {
        return Err(bad("the harmonics", "1 to 12", s.harmonics.to_string()));
    }
    if !(s.max_tilt_rad.is_finite() && s.max_tilt_rad > 0.0 && s.max_tilt_rad < 1.5) {
        return Err(bad(
            "the largest tilt",
            "above 0° and below 85.9° (1.5 rad)",
            format!("{}°", Num(s.max_tilt_rad.to_degrees())),
        ));
    }
    if !(s.max_heave_m.is_finite() && s.max_heave_m >= 0.0 && s.max_heave_m < 1.0) {
        return Err(bad(
            "the largest heave",
            "0 or more and below 1 m",
            format!("{} m", Num(s.max_heave_m)),
        ));
    }
    if !(s.min_det_ratio.is_finite() && (0.0..1.0).contains(&s.min_det_ratio)) {
        return Err(bad(
            "the det J ratio",
            "0 or more and below 1",
            Num(s.min_det_ratio).to_string(),
        ));
    }
    if !(s.rail_margin_m.is_finite() && s.rail_margin_m > 0.0) {
        return Err(bad(
            "the rail margin",
            "above 0 m",
            format!("{} m", Num(s.rail_margin_m)),
        ));
    }
    if !(3 * PARAMETER_COUNT..=MAX_SAMPLES).contains(&s.samples) {
        return Err(bad("the samples", "36 to 5000", s.samples.to_string()));
    }
    if !(1..=10_000).contains(&s.starts) || !(1..=s.starts).contains(&s.polishes) {
        return Err(bad(
            "the starts and polishes",
            "1 to 10000 starts, 1 to starts polishes",
            format!("{} and {}", s.starts, s.polishes),
        ));
    }
    if !(s.force_noise_n.is_finite() && s.force_noise_n > 0.0 && s.force_noise_n <= 1e6) {
        return Err(bad(
            "the force noise",
            "above 0 and at most 1e6 N",
            format!("{} N", Num(s.force_noise_n)),
        ));
    }
    if !(s.rate_hz.is_finite() && s.rate_hz > 0.0 && s.rate_hz <= 1e7) {
        return Err(bad(
            "the sample rate",
            "above 0 and at most 1e7 Hz",
            format!("{} Hz", Num(s.rate_hz)),
        ));
    }
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let d = 3 * s.harmonics;
    let mut search = Search {
        mech,
        settings: s,
        // The drives' force is judged along the motion below, not at rest.
        real: crate::model::RealLimits::of(mech)
            .filter(|_| !mech.joints.is_none() || mech.shapes.is_some()),
        parameters: super::identify::parameters(mech),
        home,
        base: Vec::new(),
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(s.seed);
    let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    // Points with every coordinate's |aₖ| summing to at most 1 (inside the limits).
    let mut points: Vec<Vec<f64>> = Vec::with_capacity(s.starts);
    for _ in 0..s.starts {
        let mut p: Vec<f64> = (0..d).map(|_| 2.0 * uniform() - 1.0).collect();
        for c in 0..3 {
            let chunk = &mut p[c * s.harmonics..(c + 1) * s.harmonics];
            let sum: f64 = chunk.iter().map(|u| u.abs()).sum();
            let target = 0.4 + 0.6 * uniform();
            chunk.iter_mut().for_each(|u| *u *= target / sum.max(1e-12));
        }
        points.push(p);
    }
    // A built machine's drives may allow none of these over a short period (their speeds and
    // accelerations grow as 1/T and 1/T²): then the starts are halved, up to six times (a
    // sixty-fourth of the limits), before the search gives up. Without drive limits the starts
    // are as they always were.
    if !mech.drives.is_none() {
        for _ in 0..6 {
            if points.iter().any(|p| search.stacked(p).is_ok()) {
                break;
            }
            points.iter_mut().flatten().for_each(|u| *u *= 0.5);
        }
    }
    // Which parameters are base ones: judged on the first feasible start (the structure of the
    // mechanism, not of the motion, decides which combine).
    let first = points
        .iter()
        .find_map(|p| search.stacked(p).ok().map(|(w, _)| w))
        .ok_or(ExciteError::NoFeasibleStart {
            max_tilt_deg: s.max_tilt_rad.to_degrees(),
            max_heave_m: s.max_heave_m,
            min_det_ratio: s.min_det_ratio,
            rail_margin_m: s.rail_margin_m,
        })?;
    search.base = named_base(&first);
    let costs: Vec<f64> = points.iter().map(|p| search.cost(p)).collect();
    if crate::interrupt::requested() {
        return Err(ExciteError::Interrupted);
    }
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    let (mut best, mut best_cost) = (points[order[0]].clone(), costs[order[0]]);
    for &start in order.iter().take(s.polishes) {
        let x0 = &points[start];
        let mut simplex = vec![x0.clone()];
        for axis in 0..d {
            let mut v = x0.clone();
            v[axis] += if v[axis] > 0.0 { -0.05 } else { 0.05 };
            simplex.push(v);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-8)
            .map_err(|_| ExciteError::Interrupted)?;
        let result = Executor::new(Cost(&search), solver)
            .configure(|state| state.max_iters(s.iterations))
            .run();
        if crate::interrupt::requested() {
            return Err(ExciteError::Interrupted);
        }
        if let Ok(r) = result
            && let Some(p) = r.state().best_param.clone()
        {
            let c = search.cost(&p);
            if c < best_cost {
                best = p;
                best_cost = c;
            }
        }
    }
    // The best must be feasible and see every base parameter (a cost below INFEASIBLE);
    // else nothing the search tried is usable, and that is said as such, not as a stop.
    let no_motion = || ExciteError::NoFeasibleStart {
        max_tilt_deg: s.max_tilt_rad.to_degrees(),
        max_heave_m: s.max_heave_m,
        min_det_ratio: s.min_det_ratio,
        rail_margin_m: s.rail_margin_m,
    };
    if best_cost.is_nan() || best_cost >= INFEASIBLE {
        return Err(no_motion());
    }
    let (w, _) = search.stacked(&best).map_err(|_| no_motion())?;
    Ok(Excitation {
        settings: *s,
        home,
        coefficients: search.coefficients(&best),
        condition_number: condition(&w, &search.base),
        base: search.base.clone(),
        predicted: search.predicted(&best, s.rate_hz * s.duration_secs, s.force_noise_n),
    })
}

/// The condition number of the column-scaled base regressor over the motions `samples`
/// ((q0, q̇0, q̈0) each), the measure [`excite`] minimises, for any motion (a trajectory's, to
/// compare); `None` where a sample cannot be evaluated.
pub fn condition_number(
    mech: &Mechanism,
    samples: &[(Pose, Vector3<f64>, Vector3<f64>)],
) -> Option<f64> {
    let mut w = DMatrix::zeros(3 * samples.len(), PARAMETER_COUNT);
    for (s, (pose, qd, qdd)) in samples.iter().enumerate() {
        let y = regressor(mech, *pose, qd, qdd).ok()?;
        w.view_mut((3 * s, 0), (3, PARAMETER_COUNT)).copy_from(&y);
    }
    Some(condition(&w, &named_base(&w)))
}

/// The base parameters' standard deviations predicted for a run of `run_samples` samples of
/// the motions `samples` (equally spaced over it; (q0, q̇0, q̈0) each) with force noise
/// `force_noise_n`, as [`Excitation::predicted`] gives them, for any motion (a trajectory's,
/// to compare); `None` where a sample cannot be evaluated.
pub fn predicted_for(
    mech: &Mechanism,
    samples: &[(Pose, Vector3<f64>, Vector3<f64>)],
    run_samples: f64,
    force_noise_n: f64,
) -> Option<Vec<PredictedBase>> {
    let mut w = DMatrix::zeros(3 * samples.len(), PARAMETER_COUNT);
    let mut rates = Vec::with_capacity(samples.len());
    for (s, (pose, qd, qdd)) in samples.iter().enumerate() {
        let y = regressor(mech, *pose, qd, qdd).ok()?;
        w.view_mut((3 * s, 0), (3, PARAMETER_COUNT)).copy_from(&y);
        rates.push(Kinematics::at(mech, *pose).ok()?.jacobian * qd);
    }
    Some(predict(mech, &w, &rates, run_samples, force_noise_n))
}
