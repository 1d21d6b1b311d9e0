//! Identification of the dynamic parameters from a replayed run: the regressor Y(q0, q̇0, q̈0)
//! with Y π = τ, its identifiable base parameters, their weighted least-squares estimates with
//! standard deviations, and a physically consistent mechanism that fits the run.
//! docs/measured-data.md, "Identification".
//!
//! π holds the twelve parameters the model has ([`PARAMETERS`]): the platform's mass and its
//! inertia tensor about its centre (six entries, in its own frame), the link's mass and its
//! moment about the revolute axis (the only one the model uses), the slider's mass, and the
//! sliders' Coulomb and viscous friction. The model puts every centre of mass at a fixed point
//! (the platform's centre, the link's midpoint), so there are no centre-of-mass offsets to
//! identify.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};

use super::replay::{Replay, ReplayRow};
use crate::model::{DynamicsError, Kinematics, Mechanism, MechanismError, Pose, invert_jacobian};

/// How many parameters π has.
pub const PARAMETER_COUNT: usize = 12;

/// π's entries: their mechanism-file names and units.
pub const PARAMETERS: [(&str, &str); PARAMETER_COUNT] = [
    ("platform.mass_kg", "kg"),
    ("platform.inertia_xx", "kg·m²"),
    ("platform.inertia_xy", "kg·m²"),
    ("platform.inertia_xz", "kg·m²"),
    ("platform.inertia_yy", "kg·m²"),
    ("platform.inertia_yz", "kg·m²"),
    ("platform.inertia_zz", "kg·m²"),
    ("link.mass_kg", "kg"),
    ("link.inertia_axis", "kg·m²"),
    ("slider.mass_kg", "kg"),
    ("slider.friction_coulomb_n", "N"),
    ("slider.friction_viscous_n_s_per_m", "N·s/m"),
];

/// The parameter vector π.
pub type Parameters = SVector<f64, PARAMETER_COUNT>;

/// Y: τ = Y π (rows the legs).
pub type Regressor = SMatrix<f64, 3, PARAMETER_COUNT>;

/// π of a mechanism.
pub fn parameters(mech: &Mechanism) -> Parameters {
    let i = &mech.platform.inertia_kgm2;
    let f = &mech.slider_friction;
    Parameters::from([
        mech.platform.mass_kg,
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)],
        mech.link.mass_kg,
        mech.link_inertia_about_revolute_axis_kgm2(),
        mech.slider_mass_kg,
        f.coulomb_n,
        f.viscous_n_s_per_m,
    ])
}

/// `mech` with the parameters π (not validated).
pub fn with_parameters(mech: &Mechanism, pi: &Parameters) -> Mechanism {
    let mut m = mech.clone();
    m.platform.mass_kg = pi[0];
    m.platform.inertia_kgm2 = inertia_of(pi);
    m.link.mass_kg = pi[7];
    m.link.inertia_kgm2[(0, 0)] = pi[8];
    m.slider_mass_kg = pi[9];
    m.slider_friction.coulomb_n = pi[10];
    m.slider_friction.viscous_n_s_per_m = pi[11];
    m
}

/// I v as a linear map of I's entries (xx, xy, xz, yy, yz, zz).
fn inertia_map(v: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    #[rustfmt::skip]
    let m = SMatrix::<f64, 3, 6>::new(
        v.x, v.y, v.z, 0.0, 0.0, 0.0,
        0.0, v.x, 0.0, v.y, v.z, 0.0,
        0.0, 0.0, v.x, 0.0, v.y, v.z,
    );
    m
}

/// Y(q0, q̇0, q̈0): the actuator forces are Y π for every π (the friction smoothing and the
/// geometry are `mech`'s).
///
/// Each body's generalised force is linear in its parameters: m J_vᵀ (a − g) for a mass (a the
/// centre of mass's acceleration), J_ω,bᵀ (I ε_b + ω_b × I ω_b) for the platform's inertia in its
/// own frame, i_l W_iᵀ ε_li for a link's moment about its revolute axis, m_s J_i (ḧ_i − g·e_i) for
/// a slider; τ = J⁻ᵀ Σ of them, plus F_c tanh(ḣ_i / v_s) + b ḣ_i on each rail (the drive
/// overcomes the friction). The accelerations are the kinematics' (`Motion`), not M, C or G:
/// a test checks Y π against the inverse dynamics.
pub fn regressor(
    mech: &Mechanism,
    pose: Pose,
    q_dot: &Vector3<f64>,
    q_ddot: &Vector3<f64>,
) -> Result<Regressor, DynamicsError> {
    let kin = Kinematics::at(mech, pose)?;
    let j_inv = invert_jacobian(&kin.jacobian)
        .ok_or(DynamicsError::SingularJacobian { det_j: kin.det_j() })?;
    let biases = kin.biases_direct(mech, q_dot);
    let motion = kin.motion(&biases, q_dot, q_ddot);
    let g = mech.gravity_mps2;
    let mut phi = SMatrix::<f64, 3, PARAMETER_COUNT>::zeros();
    phi.set_column(
        0,
        &kin.platform_linear_jacobian
            .tr_mul(&(motion.platform_acceleration_mps2 - g)),
    );
    let t = &kin.platform.world_from_platform;
    let jw_body = t.tr_mul(&kin.platform_angular_jacobian);
    let w = t.tr_mul(&motion.platform_angular_velocity_radps);
    let e = t.tr_mul(&motion.platform_angular_acceleration_radps2);
    let torque = inertia_map(&e) + w.cross_matrix() * inertia_map(&w);
    phi.fixed_view_mut::<3, 6>(0, 1)
        .copy_from(&(jw_body.transpose() * torque));
    for (leg, m) in kin.legs.iter().zip(motion.legs.iter()) {
        let link = leg
            .link_com_jacobian()
            .tr_mul(&(m.link_com_acceleration_mps2 - g));
        let turn = leg
            .link_angular_jacobian()
            .tr_mul(&m.link_angular_acceleration_radps2);
        let slider =
            leg.slider_jacobian * (m.slider_acceleration_mps2 - g.dot(&leg.rail_direction));
        for (c, v) in [(7, link), (8, turn), (9, slider)] {
            let sum = phi.column(c) + v;
            phi.set_column(c, &sum);
        }
    }
    let mut y = j_inv.transpose() * phi;
    let h_dot = kin.jacobian * q_dot;
    let v_s = mech.slider_friction.smoothing_mps;
    for i in 0..3 {
        y[(i, 10)] = (h_dot[i] / v_s).tanh();
        y[(i, 11)] = h_dot[i];
    }
    Ok(y)
}

/// The identification's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// A direction of π is identifiable when its pivot in the column-scaled regressor's
    /// pivoted QR is at least this fraction of the first (default 1e-6: a parameter that moves
    /// the forces a millionth as much as the strongest is not told apart from the others).
    pub rank_tolerance: f64,
    /// The weight of the prior (the mechanism given) in the consistent fit, as the inverse
    /// square of its relative standard deviation: 1 (the default) believes each parameter to
    /// within its own size (100 %), so the run decides every combination it determines better
    /// than that, and the prior what the run cannot (a parameter absorbed into another, or one
    /// the run barely moves). The data's residuals are weighted by each leg's noise, so both
    /// terms count in units of χ².
    pub prior_weight: f64,
    /// Only the samples at or after this time (s) are fitted; `None`: from the run's start,
    /// less a start-up transient the residual shows ([`TRANSIENT_FACTOR`]).
    pub from_secs: Option<f64>,
    /// Only the samples at or before this time (s); `None`: to the run's end, less a closing
    /// transient the residual shows.
    pub to_secs: Option<f64>,
    /// A base parameter whose standard deviation is above this fraction of its estimate is
    /// not identified by the run (default 0.3): its pivot is written as the prior's.
    pub identified_rsd: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            rank_tolerance: 1e-6,
            prior_weight: 1.0,
            from_secs: None,
            to_secs: None,
            identified_rsd: 0.3,
        }
    }
}

/// A sample in the first or last tenth of the samples whose residual (RMS over the legs, from
/// a first fit) is above this many times the run's median residual belongs to a transient:
/// it, every sample before it (after it, at the end), and a half smoothing window beyond it
/// (samples whose window reaches into it) are left out, and the fit is made again.
pub const TRANSIENT_FACTOR: f64 = 10.0;

/// A sample is fitted only where every slider moves at least this many times the friction's
/// smoothing speed v_s (the prior's `slider.friction_smoothing_mps`; 5 v_s = 0.5 mm/s by
/// default). Slower, Coulomb's term tanh(ḣ/v_s) turns with the speed, so the speed's error
/// (the smoothing's, from the encoders' noise) moves the regressor: an error in the variables
/// that biases the Coulomb force and the slider's mass (by half their standard deviation in
/// the Monte Carlo of docs/measured-data.md); and a real slider near a reversal sticks and
/// creeps as no Coulomb model says. Beyond 5 v_s, tanh is 1 to 1e-4.
pub const MOVING_SMOOTHINGS: f64 = 5.0;

/// The standard deviations are from blocks of this many smoothing windows in time (at least:
/// blocks are made longer to be at most [`MAX_BLOCKS`]): residuals a window apart are
/// independent (the smoothing makes a sample's rates from its window), so blocks of four
/// windows hold all but an eighth of a sample's correlated neighbours, on average, and a
/// 10 s run at 1 kHz still has 125 blocks.
pub const BLOCK_WINDOWS: f64 = 4.0;

/// The most blocks the standard deviations are made from (memory: about 1.3 kB a block, its 12 × 13 factor).
pub const MAX_BLOCKS: usize = 4096;

/// A written parameter more than this many times its prior, or less than its prior over it,
/// is reported as far from the prior (a parameter whose prior is zero is not judged): the
/// prior's geometry may not be the robot's.
pub const FAR_FROM_PRIOR: f64 = 3.0;

/// One identifiable combination of parameters: π_pivot + Σ c_k π_k, and its estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct BaseParameter {
    pub pivot: usize,
    /// (k, c) of the unidentifiable parameters it absorbs (|c| > 1e-12).
    pub combination: Vec<(usize, f64)>,
    /// The weighted least-squares estimate, and its standard deviation ([`Uncertainty`]: from
    /// blocks of the run in time, holding for residuals correlated within a few windows).
    pub estimate: f64,
    pub std: f64,
    /// The standard deviation were the residuals independent (σ² (XᵀX)⁻¹), for comparison.
    pub std_independent: f64,
    /// What its standard deviation is relative to: the estimate's magnitude; for a product of
    /// inertia or a friction coefficient (whose value may well be zero), at least a tenth of
    /// the size of its kind: the prior's largest moment, the run's RMS force, that over its
    /// RMS rate.
    pub size: f64,
}

impl BaseParameter {
    /// Its standard deviation over its size ([`BaseParameter::size`]; infinite for a size of
    /// zero).
    pub fn relative_std(&self) -> f64 {
        self.std / self.size
    }

    /// Its value for a full parameter vector π.
    pub fn value(&self, pi: &Parameters) -> f64 {
        pi[self.pivot]
            + self
                .combination
                .iter()
                .map(|&(k, c)| c * pi[k])
                .sum::<f64>()
    }

    /// In words: "platform.mass_kg + 0.5 link.mass_kg".
    pub fn describe(&self) -> String {
        let mut s = PARAMETERS[self.pivot].0.to_owned();
        for &(k, c) in &self.combination {
            let sign = if c < 0.0 { '−' } else { '+' };
            s += &format!(" {sign} {:.6} {}", c.abs(), PARAMETERS[k].0);
        }
        s
    }
}

/// How the base parameters' standard deviations were made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Uncertainty {
    /// From `blocks` blocks of the run, each `block_secs` long (the last one shorter), by the
    /// block-robust sandwich with Bell and McCaffrey's bias-reduced adjustment (CR2): the
    /// scores of each block, adjusted for its leverage, summed as independent. It holds for
    /// residuals correlated within a block (the smoothing's, from the encoders' noise) and of
    /// unequal size between blocks, and is unbiased for independent ones (where the plain
    /// sandwich understates by about the share of the fit each block takes).
    Blocks { blocks: usize, block_secs: f64 },
    /// Were the residuals independent, σ² (XᵀX)⁻¹: where the run makes too few blocks (fewer
    /// than twice the base parameters), or a block alone determines a combination.
    Independent { blocks: usize },
}

/// What an identification found.
#[derive(Clone, Debug)]
pub struct Identification {
    /// The prior with the identified parameters: physically consistent, validated.
    pub mechanism: Mechanism,
    pub prior: Parameters,
    pub identified: Parameters,
    pub base: Vec<BaseParameter>,
    /// Parameters that are no base parameter's pivot (each absorbed into one, or not seen).
    pub unidentifiable: Vec<usize>,
    /// Of the column-scaled base regressor (σ_max / σ_min).
    pub condition_number: f64,
    /// Samples used (those a half window from either end of the run, within the span asked
    /// for, transients left out).
    pub samples: usize,
    /// The times of the first and last sample used (s).
    pub span_secs: (f64, f64),
    /// The smoothing window (s) of the replay identified from.
    pub window_secs: f64,
    /// Samples within the span left out because a slider moved slower than
    /// [`MOVING_SMOOTHINGS`] × v_s.
    pub slow_left_out: usize,
    /// How the standard deviations were made.
    pub uncertainty: Uncertainty,
    /// Where a start-up transient was found: the samples before this time (s) are left out.
    pub transient_until_secs: Option<f64>,
    /// Where a closing transient was found: the samples after this time (s) are left out.
    pub transient_from_secs: Option<f64>,
    /// The base parameters (by index into `base`) whose relative standard deviation is above
    /// the options' `identified_rsd`: their pivots are written as the prior's.
    pub not_identified: Vec<usize>,
    /// Parameters written far from the prior ([`FAR_FROM_PRIOR`]), with written / prior.
    pub far_from_prior: Vec<(usize, f64)>,
    /// Each leg's residual standard deviation from the first, unweighted fit (its weight is the
    /// inverse).
    pub leg_sigma_n: Vector3<f64>,
    /// The residual's RMS per leg with the prior, with the base estimates (the least-squares
    /// optimum), and with the identified mechanism.
    pub residual_rms_prior_n: Vector3<f64>,
    pub residual_rms_base_n: Vector3<f64>,
    pub residual_rms_identified_n: Vector3<f64>,
    /// Whether the least-squares optimum (with the unidentifiable parameters at the prior's)
    /// was already physically consistent; when not, the identified mechanism is the consistent
    /// one nearest to it in the fit's metric.
    pub optimum_consistent: bool,
    /// Parameters the consistent fit left at (within twice) their floor, a thousandth of the
    /// prior's: the run, through the combinations it determines, pulls them toward zero.
    pub at_floor: Vec<usize>,
    /// Whether the platform's inertia had to be made positive definite (its eigenvalues raised
    /// to a thousandth of the prior's largest moment) after the bounded fit.
    pub inertia_raised: bool,
}

/// The floor of each mass and of the link's moment in the consistent fit, as a fraction of the
/// prior's.
pub const FLOOR: f64 = 1e-3;

/// Why a run cannot identify the parameters.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    #[error("the run has no measured forces (tau1..tau3): the parameters are identified from them")]
    NoForces,
    /// A signal asked the work to stop ([`crate::interrupt`]): every pass over the run's
    /// samples looks at the flag at each sample's regressor.
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    #[error(
        "only {usable} samples are a half smoothing window ({half_window_secs} s) from the run's \
         ends; the identification needs at least {needed}"
    )]
    TooFew {
        usable: usize,
        needed: usize,
        half_window_secs: f64,
    },
    #[error("{place} (t = {t_secs} s): {error}")]
    Regressor {
        place: String,
        t_secs: f64,
        error: DynamicsError,
    },
    #[error(
        "only {moving} of the {samples} samples have every slider moving at {slowest_mps} m/s \
         or faster (5 × the prior's slider.friction_smoothing_mps; slower, Coulomb's friction \
         turns with the speed): the run does not excite the dynamics; the identification \
         needs at least {needed}"
    )]
    TooSlow {
        moving: usize,
        samples: usize,
        slowest_mps: f64,
        needed: usize,
    },
    #[error("the measured forces do not move with any parameter: the regressor is zero")]
    NothingSeen,
    #[error("the identified mechanism is refused: {0}")]
    Mechanism(#[from] MechanismError),
    #[error(
        "the span asked for, t = {} s to {} s, {why} (the run's samples are at t = {} s to {} \
         s)",
        crate::human::Num(*.from_secs),
        crate::human::Num(*.to_secs),
        crate::human::Num(*.first_secs),
        crate::human::Num(*.last_secs)
    )]
    Span {
        from_secs: f64,
        to_secs: f64,
        first_secs: f64,
        last_secs: f64,
        why: &'static str,
    },
}

/// The rows whose smoothing window is whole (at least a half window from either end of the
/// run), within `from`..=`to` where given. "A half window" is taken to 1e-9 of the window, as
/// the smoother takes its window's ends: on an even grid the sample a half window from an end
/// is in whether the window was given or computed from the spacing (rounding does not choose);
/// so is a sample at `from` or `to`.
fn usable(
    replay: &Replay,
    from: Option<f64>,
    to: Option<f64>,
) -> Result<&[ReplayRow], IdentifyError> {
    let rows = &replay.rows;
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Ok(rows);
    };
    let (first_t, last_t) = (first.motion.t, last.motion.t);
    let span = |why| IdentifyError::Span {
        from_secs: from.unwrap_or(first_t),
        to_secs: to.unwrap_or(last_t),
        first_secs: first_t,
        last_secs: last_t,
        why,
    };
    if from.is_some_and(|f| !f.is_finite()) || to.is_some_and(|t| !t.is_finite()) {
        return Err(span("is not finite"));
    }
    if let (Some(f), Some(t)) = (from, to)
        && f >= t
    {
        return Err(span("ends before it starts"));
    }
    let half = 0.5 * replay.window_secs * (1.0 - 1e-9);
    // A sample at `from` or `to` to rounding (1e-9 of the window) is in.
    let slack = 1e-9 * replay.window_secs;
    let t0 = (first_t + half).max(from.map_or(f64::NEG_INFINITY, |f| f - slack));
    let t1 = (last_t - half).min(to.map_or(f64::INFINITY, |t| t + slack));
    let a = rows.partition_point(|r| r.motion.t < t0);
    let b = rows.partition_point(|r| r.motion.t <= t1);
    if (from.is_some() || to.is_some()) && b <= a {
        return Err(span(
            "holds no sample a half smoothing window from the run's ends",
        ));
    }
    Ok(&rows[a..b.max(a)])
}

/// The samples to keep of `rows` (as a range of indices) once the start-up and closing
/// transients are left out ([`TRANSIENT_FACTOR`]); `residual` is each row's, from a first fit.
/// `trim` says at which ends to look (not at an end the user fixed).
fn without_transients(
    rows: &[&ReplayRow],
    residual: &[f64],
    half_window_secs: f64,
    trim: (bool, bool),
) -> std::ops::Range<usize> {
    let n = rows.len();
    let mut sorted: Vec<f64> = residual.iter().copied().filter(|r| r.is_finite()).collect();
    if sorted.is_empty() {
        return 0..n;
    }
    let mid = sorted.len() / 2;
    let (_, median, _) = sorted.select_nth_unstable_by(mid, f64::total_cmp);
    let limit = TRANSIENT_FACTOR * *median;
    if limit <= 0.0 {
        return 0..n;
    }
    let tenth = n / 10;
    let t = |k: usize| rows[k].motion.t;
    let start = if trim.0 {
        (0..tenth)
            .rev()
            .find(|&k| residual[k] > limit)
            .map_or(0, |k| {
                rows.partition_point(|r| r.motion.t < t(k) + half_window_secs)
            })
    } else {
        0
    };
    let end = if trim.1 {
        (n - tenth..n)
            .find(|&k| residual[k] > limit)
            .map_or(n, |k| {
                rows.partition_point(|r| r.motion.t <= t(k) - half_window_secs)
            })
    } else {
        n
    };
    start..end.max(start)
}

/// The upper-triangular factor of [W | τ] (13 × 13), by blocks of rows (memory independent of
/// the run's length).
struct Triangular {
    r: DMatrix<f64>,
    block: Vec<f64>,
    rows: usize,
}

const AUGMENTED: usize = PARAMETER_COUNT + 1;
const BLOCK_ROWS: usize = 192;

impl Triangular {
    fn new() -> Self {
        Self {
            r: DMatrix::zeros(AUGMENTED, AUGMENTED),
            block: Vec::with_capacity(BLOCK_ROWS * AUGMENTED),
            rows: 0,
        }
    }

    fn push(&mut self, y: &[f64; PARAMETER_COUNT], tau: f64) {
        self.block.extend_from_slice(y);
        self.block.push(tau);
        self.rows += 1;
        if self.block.len() == BLOCK_ROWS * AUGMENTED {
            self.flush();
        }
    }

    fn flush(&mut self) {
        let n = self.block.len() / AUGMENTED;
        if n == 0 {
            return;
        }
        let stacked = DMatrix::from_fn(AUGMENTED + n, AUGMENTED, |i, j| {
            if i < AUGMENTED {
                self.r[(i, j)]
            } else {
                self.block[(i - AUGMENTED) * AUGMENTED + j]
            }
        });
        self.r = stacked.qr().r().rows(0, AUGMENTED).into_owned();
        self.block.clear();
    }

    /// R (12 × 12), z = Qᵀ τ and the residual's square outside R's range.
    fn finish(mut self) -> (DMatrix<f64>, DVector<f64>, f64) {
        self.flush();
        let p = PARAMETER_COUNT;
        let r = self.r.view((0, 0), (p, p)).into_owned();
        let z = self.r.view((0, p), (p, 1)).column(0).into_owned();
        (r, z, self.r[(p, p)].powi(2))
    }
}

/// Pivoted QR by largest remaining column norm (Businger–Golub), by modified Gram–Schmidt with
/// reorthogonalisation: nalgebra's `ColPivQR` pivots on the largest single entry instead, which
/// does not reveal the rank reliably. Returns the column order, the orthonormal columns and R.
fn pivoted_qr(a: &DMatrix<f64>) -> (Vec<usize>, DMatrix<f64>, DMatrix<f64>) {
    let (m, n) = a.shape();
    let mut cols: Vec<DVector<f64>> = (0..n).map(|j| a.column(j).into_owned()).collect();
    let mut order: Vec<usize> = (0..n).collect();
    let mut q = DMatrix::zeros(m, n.min(m));
    let mut r = DMatrix::zeros(n.min(m), n);
    for k in 0..n.min(m) {
        let best = (k..n)
            .max_by(|&x, &y| cols[x].norm().total_cmp(&cols[y].norm()))
            .unwrap_or(k);
        cols.swap(k, best);
        order.swap(k, best);
        // R's columns follow the order too.
        for i in 0..k {
            let (a, b) = (r[(i, k)], r[(i, best)]);
            r[(i, k)] = b;
            r[(i, best)] = a;
        }
        let norm = cols[k].norm();
        r[(k, k)] = norm;
        if norm == 0.0 {
            continue;
        }
        let qk = &cols[k] / norm;
        for j in k + 1..n {
            for _ in 0..2 {
                let c = qk.dot(&cols[j]);
                r[(k, j)] += c;
                cols[j] -= &qk * c;
            }
        }
        q.set_column(k, &qk);
    }
    (order, q, r)
}

/// Which parameter names a base parameter when several could: the first in this order that
/// adds a direction the ones before it do not span. The link's mass comes last: it acts as half
/// a point mass at each end of the link plus a moment about the revolute axis, so where it
/// combines it is the one absorbed ("platform.mass_kg + 1.5 link.mass_kg").
pub const NAMING_ORDER: [usize; PARAMETER_COUNT] = [0, 1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 7];

/// The base parameters in [`NAMING_ORDER`], then the others: Gram–Schmidt over the
/// unit-norm columns of `a` in that order, keeping a column whose part outside the span of those
/// kept is at least `tolerance`. `None` unless it keeps exactly `rank` (the pivoted QR's rank),
/// so that naming never changes what is identifiable.
fn named_order(a: &DMatrix<f64>, rank: usize, tolerance: f64) -> Option<Vec<usize>> {
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let (mut kept, mut rest) = (Vec::new(), Vec::new());
    for &k in &NAMING_ORDER {
        let mut v = a.column(k).into_owned();
        let norm = v.norm();
        for _ in 0..2 {
            for q in &basis {
                let c = q.dot(&v);
                v -= q * c;
            }
        }
        if norm > 0.0 && v.norm() > tolerance * norm {
            basis.push(&v / v.norm());
            kept.push(k);
        } else {
            rest.push(k);
        }
    }
    (kept.len() == rank).then(|| kept.into_iter().chain(rest).collect())
}

/// The base parameters of a stacked regressor `w` (rows any number, columns π's), named as
/// [`identify`] names them, at the default rank tolerance.
pub(crate) fn named_base(w: &DMatrix<f64>) -> Vec<usize> {
    let p = PARAMETER_COUNT;
    let scales = Parameters::from_fn(|k, _| w.column(k).norm());
    let scaled = scale_columns(w, &scales);
    let (pivoted, _, rp) = pivoted_qr(&scaled);
    let tolerance = IdentifyOptions::default().rank_tolerance;
    let rank = (0..p.min(w.nrows()))
        .take_while(|&k| rp[(k, k)] > tolerance * rp[(0, 0)])
        .count();
    let order = named_order(&scaled, rank, tolerance).unwrap_or(pivoted);
    order[..rank].to_vec()
}

/// The weighted regressor rows of `rows`, and their forces, triangularised.
fn accumulate(
    mech: &Mechanism,
    rows: &[&ReplayRow],
    weights: &Vector3<f64>,
) -> Result<Triangular, IdentifyError> {
    let mut acc = Triangular::new();
    for row in rows {
        let y = row_regressor(mech, row)?;
        let tau = row.measured_forces_n.ok_or(IdentifyError::NoForces)?;
        for i in 0..3 {
            let w = weights[i];
            let yi: [f64; PARAMETER_COUNT] = std::array::from_fn(|k| y[(i, k)] * w);
            acc.push(&yi, tau[i] * w);
        }
    }
    Ok(acc)
}

fn row_regressor(mech: &Mechanism, row: &ReplayRow) -> Result<Regressor, IdentifyError> {
    crate::interrupt::check(String::new)?;
    let m = &row.motion;
    regressor(
        mech,
        Pose::new(m.alpha, m.beta, m.z),
        &row.q_dot,
        &row.q_ddot,
    )
    .map_err(|error| IdentifyError::Regressor {
        place: format!("sample at t = {}", m.t),
        t_secs: m.t,
        error,
    })
}

/// Each row's residual with the parameters `pi`, the RMS over its legs.
fn row_residuals(
    mech: &Mechanism,
    rows: &[&ReplayRow],
    pi: &Parameters,
) -> Result<Vec<f64>, IdentifyError> {
    rows.iter()
        .map(|row| {
            let y = row_regressor(mech, row)?;
            let tau = row.measured_forces_n.ok_or(IdentifyError::NoForces)?;
            Ok(((tau - y * pi).norm_squared() / 3.0).sqrt())
        })
        .collect()
}

/// The residual's RMS per leg for each of the parameter vectors `pis`, in one pass over the
/// run (one regressor a sample for all of them).
fn residual_rms<const N: usize>(
    mech: &Mechanism,
    rows: &[&ReplayRow],
    pis: [&Parameters; N],
) -> Result<[Vector3<f64>; N], IdentifyError> {
    let mut sums = [Vector3::zeros(); N];
    for row in rows {
        let y = row_regressor(mech, row)?;
        let tau = row.measured_forces_n.ok_or(IdentifyError::NoForces)?;
        for (sum, pi) in sums.iter_mut().zip(pis) {
            *sum += (tau - y * pi).map(|r| r * r);
        }
    }
    Ok(sums.map(|sum| (sum / rows.len().max(1) as f64).map(f64::sqrt)))
}

/// The platform's inertia tensor of π.
fn inertia_of(pi: &Parameters) -> Matrix3<f64> {
    #[rustfmt::skip]
    let i = Matrix3::new(
        pi[1], pi[2], pi[3],
        pi[2], pi[4], pi[5],
        pi[3], pi[5], pi[6],
    );
    i
}

/// Whether π is physically consistent: masses and the link's moment positive, the platform's
/// inertia positive definite, friction not negative.
pub fn is_consistent(pi: &Parameters) -> bool {
    [0, 7, 8, 9].iter().all(|&k| pi[k] > 0.0)
        && pi[10] >= 0.0
        && pi[11] >= 0.0
        && inertia_of(pi).cholesky().is_some()
}

/// The convex fit min ‖A π − c‖² subject to π ≥ `lower` (masses and the link's moment above
/// their floors, friction not negative; `NEG_INFINITY` for the inertia's entries), by a primal
/// active-set method (twelve unknowns, exact in finitely many steps). A stacks the weighted data
/// (R, z) over the prior's rows √μ (π − π₀) / s; each subproblem is solved by QR of A's free
/// columns, not by normal equations, whose condition is A's squared. `fixed` entries are held
/// at `start`'s values.
fn bounded_fit(
    a: &DMatrix<f64>,
    c: &DVector<f64>,
    lower: &Parameters,
    fixed: &[bool; PARAMETER_COUNT],
    start: &Parameters,
) -> Parameters {
    let p = PARAMETER_COUNT;
    // A feasible start.
    let mut x = Parameters::from_fn(|k, _| start[k].max(lower[k]));
    let mut active: Vec<bool> = (0..p).map(|k| !fixed[k] && x[k] <= lower[k]).collect();
    for _ in 0..10 * p {
        let free: Vec<usize> = (0..p).filter(|&k| !fixed[k] && !active[k]).collect();
        // The minimiser over the free entries with the others held.
        let mut y = x;
        if !free.is_empty() {
            let held = DVector::from_fn(c.len(), |i, _| {
                (0..p)
                    .filter(|k| !free.contains(k))
                    .map(|k| a[(i, k)] * x[k])
                    .sum::<f64>()
            });
            let af = DMatrix::from_fn(a.nrows(), free.len(), |i, j| a[(i, free[j])]);
            let rhs = c - held;
            let qr = af.qr();
            let mut qtb = rhs.clone();
            qr.q_tr_mul(&mut qtb);
            let top = qtb.rows(0, free.len()).into_owned();
            if let Some(sol) = qr.r().solve_upper_triangular(&top) {
                for (i, &k) in free.iter().enumerate() {
                    y[k] = sol[i];
                }
            }
        }
        // Step toward it as far as the bounds allow.
        let mut alpha = 1.0;
        let mut blocking = None;
        for &k in &free {
            if y[k] < lower[k] && y[k] < x[k] {
                let t = (x[k] - lower[k]) / (x[k] - y[k]);
                if t < alpha {
                    alpha = t;
                    blocking = Some(k);
                }
            }
        }
        x += (y - x) * alpha;
        if let Some(k) = blocking {
            x[k] = lower[k];
            active[k] = true;
            continue;
        }
        // At the free minimiser: release the bound whose multiplier is most negative.
        let pv = DVector::from_column_slice(x.as_slice());
        let gradient = a.tr_mul(&(a * &pv - c));
        let release = (0..p)
            .filter(|&k| active[k] && gradient[k] < 0.0)
            .min_by(|&i, &j| gradient[i].total_cmp(&gradient[j]));
        match release {
            Some(k) => active[k] = false,
            None => break,
        }
    }
    x
}

/// Identifies π from a replayed run with measured forces, starting from (and regularised
/// toward) `prior`'s parameters.
pub fn identify(
    prior: &Mechanism,
    replay: &Replay,
    options: &IdentifyOptions,
) -> Result<Identification, IdentifyError> {
    if replay
        .rows
        .first()
        .is_none_or(|r| r.measured_forces_n.is_none())
    {
        return Err(IdentifyError::NoForces);
    }
    let within = usable(replay, options.from_secs, options.to_secs)?;
    let needed = PARAMETER_COUNT + 1;
    // Only where every slider moves: near a reversal Coulomb's term turns with the speed.
    let slowest_mps = MOVING_SMOOTHINGS * prior.slider_friction.smoothing_mps;
    let moving: Vec<&ReplayRow> = within
        .iter()
        .filter(|r| {
            [r.motion.hd1, r.motion.hd2, r.motion.hd3]
                .iter()
                .all(|v| v.abs() >= slowest_mps)
        })
        .collect();
    let slow_left_out = within.len() - moving.len();
    if moving.len() < needed && within.len() >= needed {
        return Err(IdentifyError::TooSlow {
            moving: moving.len(),
            samples: within.len(),
            slowest_mps,
            needed,
        });
    }
    let mut rows: &[&ReplayRow] = &moving;
    let too_few = |rows: &[&ReplayRow]| {
        (rows.len() < needed).then_some(IdentifyError::TooFew {
            usable: rows.len(),
            needed,
            half_window_secs: 0.5 * replay.window_secs,
        })
    };
    if let Some(e) = too_few(rows) {
        return Err(e);
    }
    let p = PARAMETER_COUNT;
    let pi_prior = parameters(prior);

    // 1. Unweighted: the base parameters and a first estimate, for each leg's noise; then
    // again without the transients its residual shows, at the ends the user left open.
    let first_fit = |rows: &[&ReplayRow]| -> Result<_, IdentifyError> {
        let (r0, z0, _) = accumulate(prior, rows, &Vector3::repeat(1.0))?.finish();
        let scales = Parameters::from_fn(|k, _| r0.column(k).norm());
        if scales.amax() == 0.0 {
            return Err(IdentifyError::NothingSeen);
        }
        let scaled = scale_columns(&r0, &scales);
        let (pivoted, _, rp) = pivoted_qr(&scaled);
        let rank = (0..p)
            .take_while(|&k| rp[(k, k)] > options.rank_tolerance * rp[(0, 0)])
            .count();
        let order = named_order(&scaled, rank, options.rank_tolerance).unwrap_or(pivoted);
        let first = solve_base(&r0, &z0, &scales, &order, rank);
        let estimate = full_parameters(&first.beta, &pi_prior, &first.k, &order, rank, &scales);
        Ok((scales, rank, order, estimate))
    };
    let (mut transient_until_secs, mut transient_from_secs) = (None, None);
    let trim = (options.from_secs.is_none(), options.to_secs.is_none());
    let mut fitted = first_fit(rows)?;
    for _ in 0..2 {
        if !(trim.0 || trim.1) {
            break;
        }
        let residual = row_residuals(prior, rows, &fitted.3)?;
        let keep = without_transients(rows, &residual, 0.5 * replay.window_secs, trim);
        if keep.len() == rows.len() {
            break;
        }
        if keep.start > 0 {
            transient_until_secs = Some(rows[keep.start].motion.t);
        }
        if keep.end < rows.len() {
            transient_from_secs = Some(rows[keep.end - 1].motion.t);
        }
        rows = &rows[keep];
        if let Some(e) = too_few(rows) {
            return Err(e);
        }
        fitted = first_fit(rows)?;
    }
    let (scales, rank, order, first_estimate) = fitted;
    let base_of = |r: &DMatrix<f64>, z: &DVector<f64>| solve_base(r, z, &scales, &order, rank);
    let leg_sigma =
        residual_rms(prior, rows, [&first_estimate])?[0].map(|s| if s > 0.0 { s } else { 1.0 });

    // 2. Weighted by each leg's noise: the estimates and their covariance.
    let weights = leg_sigma.map(f64::recip);
    let (rw, zw, outside) = accumulate(prior, rows, &weights)?.finish();
    let fit = base_of(&rw, &zw);
    let dof = (3 * rows.len()).saturating_sub(rank).max(1) as f64;
    let sigma2 = (outside + fit.residual_in_range) / dof;
    let span = rows.last().map_or(0.0, |r| r.motion.t) - rows.first().map_or(0.0, |r| r.motion.t);
    let block_secs = (BLOCK_WINDOWS * replay.window_secs).max(span / MAX_BLOCKS as f64);
    let (uncertainty, blocked) =
        match block_covariance(prior, rows, &weights, &order[..rank], &scales, block_secs)? {
            (blocks, Some(v)) => (Uncertainty::Blocks { blocks, block_secs }, Some(v)),
            (blocks, None) => (Uncertainty::Independent { blocks }, None),
        };
    // Each kind's size, from the prior and the run.
    let rms_tau = rows
        .iter()
        .filter_map(|r| r.measured_forces_n)
        .map(|t| t.norm_squared() / 3.0)
        .sum::<f64>()
        .sqrt()
        / (rows.len() as f64).sqrt();
    let rms_rate = rows
        .iter()
        .map(|r| Vector3::new(r.motion.hd1, r.motion.hd2, r.motion.hd3).norm_squared() / 3.0)
        .sum::<f64>()
        .sqrt()
        / (rows.len() as f64).sqrt();
    let inertia_size = pi_prior[1].max(pi_prior[4]).max(pi_prior[6]);
    let kind = kind_sizes(&pi_prior, rms_tau, rms_rate);
    let base: Vec<BaseParameter> = (0..rank)
        .map(|b| {
            let pivot = order[b];
            let combination = (rank..p)
                .map(|d| {
                    (
                        order[d],
                        fit.k[(b, d - rank)] * scales[order[d]] / scales[pivot],
                    )
                })
                .filter(|&(_, c)| c.abs() > 1e-12)
                .collect();
            BaseParameter {
                pivot,
                combination,
                estimate: fit.beta[b],
                std: blocked.as_ref().map_or_else(
                    || (sigma2 * fit.covariance[(b, b)]).sqrt(),
                    |v| v[(b, b)].sqrt(),
                ),
                std_independent: (sigma2 * fit.covariance[(b, b)]).sqrt(),
                size: base_size(pivot, fit.beta[b], &kind),
            }
        })
        .collect();
    let optimum = full_parameters(&fit.beta, &pi_prior, &fit.k, &order, rank, &scales);
    let optimum_consistent = is_consistent(&optimum);

    // 3. The consistent parameters nearest the optimum, the prior deciding what the run
    // cannot: prior deviations are measured against the prior's own size, or where that is
    // zero against a size of its kind.
    let prior_scales = Parameters::from_fn(|k, _| {
        if pi_prior[k].abs() > 0.0 {
            pi_prior[k].abs()
        } else {
            kind[k]
        }
    });
    let mu = options.prior_weight;
    let start = if optimum_consistent {
        optimum
    } else {
        pi_prior
    };
    // Masses and the link's moment stay above a thousandth of the prior's (the file must have
    // them positive, and a fit that ends there says so: `at_floor`), friction not negative.
    let lower = Parameters::from_fn(|k, _| match k {
        0 | 7 | 8 | 9 => FLOOR * pi_prior[k],
        10 | 11 => 0.0,
        _ => f64::NEG_INFINITY,
    });
    let rows_a = DMatrix::from_fn(2 * p, p, |i, j| {
        if i < p {
            rw[(i, j)]
        } else if i - p == j {
            mu.sqrt() / prior_scales[j]
        } else {
            0.0
        }
    });
    let rows_c = DVector::from_fn(2 * p, |i, _| {
        if i < p {
            zw[i]
        } else {
            mu.sqrt() / prior_scales[i - p] * pi_prior[i - p]
        }
    });
    // A base parameter the run does not determine (its relative standard deviation above
    // the options' limit) is written as the prior's: its pivot is held there.
    let not_identified: Vec<usize> = (0..base.len())
        .filter(|&b| {
            // A NaN relative standard deviation is not a determined one.
            base[b]
                .relative_std()
                .partial_cmp(&options.identified_rsd)
                .is_none_or(|o| o == std::cmp::Ordering::Greater)
        })
        .collect();
    let mut held = [false; PARAMETER_COUNT];
    let mut start = start;
    for &b in &not_identified {
        held[base[b].pivot] = true;
        start[base[b].pivot] = pi_prior[base[b].pivot];
    }
    let mut identified = bounded_fit(&rows_a, &rows_c, &lower, &held, &start);
    // The platform's inertia positive definite: where the bounded fit's is not, its eigenvalues
    // are raised to a floor and the other parameters fitted again with it held.
    let inertia_raised = inertia_of(&identified).cholesky().is_none();
    if inertia_raised {
        let floor = FLOOR * inertia_size;
        let eig = inertia_of(&identified).symmetric_eigen();
        let clipped = eig.eigenvectors
            * Matrix3::from_diagonal(&eig.eigenvalues.map(|v| v.max(floor)))
            * eig.eigenvectors.transpose();
        for (k, (i, j)) in [
            (1, (0, 0)),
            (2, (0, 1)),
            (3, (0, 2)),
            (4, (1, 1)),
            (5, (1, 2)),
            (6, (2, 2)),
        ] {
            identified[k] = clipped[(i, j)];
        }
        let mut fixed = held;
        fixed[1..7].iter_mut().for_each(|f| *f = true);
        identified = bounded_fit(&rows_a, &rows_c, &lower, &fixed, &identified);
    }
    let far_from_prior = (0..p)
        .filter(|&k| pi_prior[k] != 0.0)
        .map(|k| (k, identified[k] / pi_prior[k]))
        .filter(|&(_, ratio)| !(1.0 / FAR_FROM_PRIOR..=FAR_FROM_PRIOR).contains(&ratio))
        .collect();
    let floors = lower;
    let at_floor = (0..p)
        .filter(|&k| floors[k] > 0.0 && identified[k] < 2.0 * floors[k])
        .collect();
    let mechanism = with_parameters(prior, &identified).validated("the identified mechanism")?;
    let [
        residual_rms_prior_n,
        residual_rms_base_n,
        residual_rms_identified_n,
    ] = residual_rms(prior, rows, [&pi_prior, &optimum, &identified])?;
    Ok(Identification {
        residual_rms_prior_n,
        residual_rms_base_n,
        residual_rms_identified_n,
        mechanism,
        prior: pi_prior,
        identified,
        unidentifiable: order[rank..].to_vec(),
        condition_number: fit.condition_number,
        samples: rows.len(),
        span_secs: (
            rows.first().map_or(0.0, |r| r.motion.t),
            rows.last().map_or(0.0, |r| r.motion.t),
        ),
        transient_until_secs,
        transient_from_secs,
        window_secs: replay.window_secs,
        slow_left_out,
        uncertainty,
        not_identified,
        far_from_prior,
        leg_sigma_n: leg_sigma,
        base,
        optimum_consistent,
        at_floor,
        inertia_raised,
    })
}

/// Each parameter's size of its kind: a mass's or moment's prior, the prior's largest moment
/// for the inertia's entries, the run's RMS force for Coulomb's, that over its RMS rate for
/// the viscous coefficient.
fn kind_sizes(pi_prior: &Parameters, rms_tau_n: f64, rms_rate_mps: f64) -> Parameters {
    let inertia_size = pi_prior[1].max(pi_prior[4]).max(pi_prior[6]);
    Parameters::from([
        pi_prior[0],
        inertia_size,
        inertia_size,
        inertia_size,
        inertia_size,
        inertia_size,
        inertia_size,
        pi_prior[7],
        pi_prior[8],
        pi_prior[9],
        rms_tau_n.max(1e-9),
        (rms_tau_n / rms_rate_mps.max(1e-9)).max(1e-9),
    ])
}

/// What a base parameter's relative standard deviation is relative to
/// ([`BaseParameter::size`]).
fn base_size(pivot: usize, value: f64, kind: &Parameters) -> f64 {
    match pivot {
        2 | 3 | 5 | 10 | 11 => value.abs().max(0.1 * kind[pivot]),
        _ => value.abs(),
    }
}

/// A base parameter as a run of a planned motion would determine it ([`predict`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PredictedBase {
    pub pivot: usize,
    /// (k, c) of the parameters it absorbs, as [`BaseParameter::combination`].
    pub combination: Vec<(usize, f64)>,
    /// Its value with the mechanism's parameters, the size its relative standard deviation is
    /// of, and its predicted standard deviation.
    pub value: f64,
    pub size: f64,
    pub std: f64,
}

/// The geometric mean of predictions' relative standard deviations: what `excite`'s `rsd`
/// objective minimises (1 for none).
pub fn geometric_mean_relative_std(predicted: &[PredictedBase]) -> f64 {
    (predicted.iter().map(|b| b.relative_std().ln()).sum::<f64>() / predicted.len().max(1) as f64)
        .exp()
}

impl PredictedBase {
    /// Its predicted standard deviation over its size.
    pub fn relative_std(&self) -> f64 {
        self.std / self.size
    }

    /// In words, as [`BaseParameter::describe`].
    pub fn describe(&self) -> String {
        BaseParameter {
            pivot: self.pivot,
            combination: self.combination.clone(),
            estimate: self.value,
            std: self.std,
            std_independent: self.std,
            size: self.size,
        }
        .describe()
    }
}

/// The base parameters a run would identify, and their standard deviations, predicted from the
/// regressor `w` of a planned motion (3 rows a sample, n equally spaced samples of it;
/// `rates_mps` the sliders' rates at them) for a run of `run_samples` (N) samples of the same
/// motion with force noise of standard deviation `force_noise_n` on each leg, independent:
/// σ² (XᵀX)⁻¹ of the base columns times n / N (the run's Gram matrix is N / n times the
/// plan's). What `identify` would report
/// of a noiseless motion measured so; it leaves out the slow samples and the run's ends, so
/// the prediction is a little optimistic, and it counts no encoder noise.
pub fn predict(
    mech: &Mechanism,
    w: &DMatrix<f64>,
    rates_mps: &[Vector3<f64>],
    run_samples: f64,
    force_noise_n: f64,
) -> Vec<PredictedBase> {
    let p = PARAMETER_COUNT;
    let pi = parameters(mech);
    let scales = Parameters::from_fn(|k, _| w.column(k).norm());
    if scales.amax() == 0.0 || w.nrows() < p {
        return Vec::new();
    }
    let scaled = scale_columns(w, &scales);
    let (pivoted, _, rp) = pivoted_qr(&scaled);
    let tolerance = IdentifyOptions::default().rank_tolerance;
    let rank = (0..p)
        .take_while(|&k| rp[(k, k)] > tolerance * rp[(0, 0)])
        .count();
    let order = named_order(&scaled, rank, tolerance).unwrap_or(pivoted);
    let tau = w * pi;
    let (r, _, _) = {
        let mut acc = Triangular::new();
        for i in 0..w.nrows() {
            let row: [f64; PARAMETER_COUNT] = std::array::from_fn(|k| w[(i, k)]);
            acc.push(&row, tau[i]);
        }
        acc.finish()
    };
    let fit = solve_base(&r, &DVector::zeros(p), &scales, &order, rank);
    let n = (w.nrows() / 3) as f64;
    let rms_tau = (tau.norm_squared() / w.nrows() as f64).sqrt();
    let rms_rate = (rates_mps.iter().map(|v| v.norm_squared()).sum::<f64>()
        / (3 * rates_mps.len().max(1)) as f64)
        .sqrt();
    let kind = kind_sizes(&pi, rms_tau, rms_rate);
    let variance_scale = force_noise_n * force_noise_n * n / run_samples;
    (0..rank)
        .map(|b| {
            let pivot = order[b];
            let combination: Vec<(usize, f64)> = (rank..p)
                .map(|d| {
                    (
                        order[d],
                        fit.k[(b, d - rank)] * scales[order[d]] / scales[pivot],
                    )
                })
                .filter(|&(_, c)| c.abs() > 1e-12)
                .collect();
            let value = pi[pivot] + combination.iter().map(|&(k, c)| c * pi[k]).sum::<f64>();
            PredictedBase {
                pivot,
                combination,
                value,
                size: base_size(pivot, value, &kind),
                std: (variance_scale * fit.covariance[(b, b)]).sqrt(),
            }
        })
        .collect()
}

/// The base estimates' covariance (physical units) from blocks of `block_secs` in time (with
/// the count of blocks), or `None` where it cannot be made ([`Uncertainty::Independent`]).
///
/// Each block's weighted rows [X_g | τ_g] are kept as their triangular factor [F_g | f_g]
/// (so F_gᵀF_g = X_gᵀX_g and F_gᵀf_g = X_gᵀτ_g, 12 × (k + 1) whatever the block's length); the
/// stacked factors give R and β. With Z_g = F_g R⁻¹ (the block's share of the fit: M_g =
/// Z_gᵀZ_g, whose eigenvalues are below 1 unless the block alone determines a combination),
/// the block's score in R's frame is Z_gᵀ (f_g − F_g β) and CR2 adjusts it by
/// (I − M_g)^(−1/2): with u_g so adjusted, cov(β) = R⁻¹ (Σ_g u_g u_gᵀ) R⁻ᵀ. The columns are
/// scaled by `scales` (the regressor's column norms) throughout, for conditioning.
fn block_covariance(
    mech: &Mechanism,
    rows: &[&ReplayRow],
    weights: &Vector3<f64>,
    base: &[usize],
    scales: &Parameters,
    block_secs: f64,
) -> Result<(usize, Option<DMatrix<f64>>), IdentifyError> {
    let k = base.len();
    let p = PARAMETER_COUNT;
    let Some(first) = rows.first() else {
        return Ok((0, None));
    };
    // The block of a row: at most MAX_BLOCKS (the last sample, at span / block_secs =
    // MAX_BLOCKS exactly, is the last block's).
    let block_of = |row: &ReplayRow| {
        (((row.motion.t - first.motion.t) / block_secs).floor() as u64).min(MAX_BLOCKS as u64 - 1)
    };
    // [F_g | f_g] of each block (its rows triangularised as the fit's are), base columns scaled.
    let blocks = rows
        .chunk_by(|a, b| block_of(a) == block_of(b))
        .map(|block| {
            let (r, z, _) = accumulate(mech, block, weights)?.finish();
            Ok(DMatrix::from_fn(p, k + 1, |i, j| {
                if j < k {
                    r[(i, base[j])] / scales[base[j]]
                } else {
                    z[i]
                }
            }))
        })
        .collect::<Result<Vec<DMatrix<f64>>, IdentifyError>>()?;
    let count = blocks.len();
    let scaled = cr2_covariance(&blocks, k);
    Ok((
        count,
        scaled.map(|v| {
            DMatrix::from_fn(k, k, |i, j| v[(i, j)] / (scales[base[i]] * scales[base[j]]))
        }),
    ))
}

/// CR2's covariance of the least-squares β of blocks [F_g | f_g] (k columns of F, then f):
/// see [`block_covariance`]. `None` with fewer than 2k blocks, a rank-deficient whole, or a
/// block that alone determines a combination.
fn cr2_covariance(blocks: &[DMatrix<f64>], k: usize) -> Option<DMatrix<f64>> {
    let count = blocks.len();
    if count < 2 * k || k == 0 {
        return None;
    }
    let rows: usize = blocks.iter().map(|b| b.nrows()).sum();
    let mut stacked = DMatrix::zeros(rows, k + 1);
    let mut at = 0;
    for b in blocks {
        stacked.rows_mut(at, b.nrows()).copy_from(b);
        at += b.nrows();
    }
    let whole = stacked.qr().r();
    let r = whole.view((0, 0), (k, k)).into_owned();
    let r_inv = r.try_inverse()?;
    let beta = &r_inv * whole.view((0, k), (k, 1));
    let mut omega = DMatrix::zeros(k, k);
    for block in blocks {
        let f = block.columns(0, k);
        let residual = block.column(k) - f * &beta;
        let z = f * &r_inv;
        let score = z.tr_mul(&residual);
        let share = (z.transpose() * &z).symmetric_eigen();
        // A NaN share, or one at 1, is a block that alone determines a combination.
        if share
            .eigenvalues
            .iter()
            .any(|&l| l.is_nan() || l >= 1.0 - 1e-9)
        {
            return None;
        }
        let adjust = &share.eigenvectors
            * DMatrix::from_diagonal(
                &share
                    .eigenvalues
                    .map(|l: f64| (1.0 - l.max(0.0)).sqrt().recip()),
            )
            * share.eigenvectors.transpose();
        let u = adjust * score;
        omega += &u * u.transpose();
    }
    Some(&r_inv * omega * r_inv.transpose())
}

fn scale_columns(r: &DMatrix<f64>, scales: &Parameters) -> DMatrix<f64> {
    DMatrix::from_fn(r.nrows(), r.ncols(), |i, j| {
        if scales[j] > 0.0 {
            r[(i, j)] / scales[j]
        } else {
            0.0
        }
    })
}

/// The base least-squares solution in physical units.
struct BaseFit {
    /// β (physical units, in pivot order).
    beta: DVector<f64>,
    /// K = R₁₁⁻¹ R₁₂ of the scaled problem (rank × (P − rank)).
    k: DMatrix<f64>,
    /// cov(β) / σ² in physical units.
    covariance: DMatrix<f64>,
    /// ‖z‖² − ‖Q_Bᵀ z‖²: the residual inside R's range.
    residual_in_range: f64,
    condition_number: f64,
}

fn solve_base(
    r: &DMatrix<f64>,
    z: &DVector<f64>,
    scales: &Parameters,
    order: &[usize],
    rank: usize,
) -> BaseFit {
    let p = PARAMETER_COUNT;
    let scaled = scale_columns(r, scales);
    // The same order as the unweighted factorisation: refactor with the columns permuted.
    let permuted = DMatrix::from_fn(p, p, |i, j| scaled[(i, order[j])]);
    let qr = permuted.qr();
    let (q, rr) = (qr.q(), qr.r());
    let r11 = rr.view((0, 0), (rank, rank)).into_owned();
    let r12 = rr.view((0, rank), (rank, p - rank)).into_owned();
    let qz = q.columns(0, rank).tr_mul(z);
    let inverse = r11
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::zeros(rank, rank));
    let beta_scaled = &inverse * &qz;
    let k = &inverse * r12;
    let cov_scaled = &inverse * inverse.transpose();
    let beta = DVector::from_fn(rank, |b, _| beta_scaled[b] / scales[order[b]]);
    let covariance = DMatrix::from_fn(rank, rank, |a, b| {
        cov_scaled[(a, b)] / (scales[order[a]] * scales[order[b]])
    });
    let sv = r11.singular_values();
    let condition_number = sv.max() / sv.min();
    BaseFit {
        beta,
        k,
        covariance,
        residual_in_range: (z.norm_squared() - qz.norm_squared()).max(0.0),
        condition_number,
    }
}

/// π with its unidentifiable parameters at the prior's and its base ones making β.
fn full_parameters(
    beta: &DVector<f64>,
    prior: &Parameters,
    k: &DMatrix<f64>,
    order: &[usize],
    rank: usize,
    scales: &Parameters,
) -> Parameters {
    let mut pi = *prior;
    for b in 0..rank {
        let pivot = order[b];
        let absorbed: f64 = (rank..PARAMETER_COUNT)
            .map(|d| k[(b, d - rank)] * scales[order[d]] / scales[pivot] * prior[order[d]])
            .sum();
        pi[pivot] = beta[b] - absorbed;
    }
    pi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CR2 two ways: from the blocks' triangular factors in the parameters' space (as
    /// identify computes it) and from its definition in the samples' space, with the dense
    /// hat matrix: cov = (XᵀX)⁻¹ Σ_g X_gᵀ (I − H_gg)^(−1/2) e_g e_gᵀ (I − H_gg)^(−1/2) X_g
    /// (XᵀX)⁻¹, H = X (XᵀX)⁻¹ Xᵀ, e the least-squares residual. And under independent noise
    /// it matches σ² (XᵀX)⁻¹ on average (its bias-reduction), where the plain block sandwich
    /// falls short by about the blocks' share k / G.
    #[test]
    fn cr2_from_factors_is_cr2_by_its_definition() {
        let (k, per, count) = (3usize, 7usize, 12usize);
        let mut state = 0x1234_5678_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let n = per * count;
        let x = DMatrix::from_fn(n, k, |i, j| {
            let t = i as f64 / n as f64;
            [1.0, (7.0 * t).sin(), (3.0 * t).cos() * t][j] + 0.3 * uniform()
        });
        let tau = DVector::from_fn(n, |i, _| x[(i, 0)] * 2.0 - x[(i, 1)] + uniform());
        // Blocks as their triangular factors (a QR of each), as identify keeps them.
        let factors = |tau: &DVector<f64>| -> Vec<DMatrix<f64>> {
            (0..count)
                .map(|g| {
                    let mut raw = DMatrix::zeros(per, k + 1);
                    raw.columns_mut(0, k).copy_from(&x.rows(g * per, per));
                    raw.column_mut(k).copy_from(&tau.rows(g * per, per));
                    raw.qr().r()
                })
                .collect()
        };
        let blocks = factors(&tau);
        let got = cr2_covariance(&blocks, k).unwrap();
        // By the definition.
        let xtx_inv = (x.transpose() * &x).try_inverse().unwrap();
        let beta = &xtx_inv * x.transpose() * &tau;
        let e = &tau - &x * &beta;
        let mut meat = DMatrix::zeros(k, k);
        for g in 0..count {
            let xg = x.rows(g * per, per);
            let h = xg * &xtx_inv * xg.transpose();
            let eig = (DMatrix::identity(per, per) - h).symmetric_eigen();
            let root = &eig.eigenvectors
                * DMatrix::from_diagonal(&eig.eigenvalues.map(|l| l.sqrt().recip()))
                * eig.eigenvectors.transpose();
            let s = xg.transpose() * root * e.rows(g * per, per);
            meat += &s * s.transpose();
        }
        let expected = &xtx_inv * meat * &xtx_inv;
        assert!(
            (&got - &expected).amax() < 1e-12 * expected.amax(),
            "{got} vs {expected}"
        );
        // Too few blocks: none.
        assert!(cr2_covariance(&blocks[..2 * k - 1], k).is_none());
        // Independent noise of σ = 0.5: over 4000 draws CR2's mean is σ² (XᵀX)⁻¹ within 3 %
        // on the diagonal (its standard error here is about 1 %); the plain block sandwich's
        // is short by about k / G = 25 %.
        let draws = 4000;
        let (mut cr2_mean, mut plain_mean) = (DMatrix::zeros(k, k), DMatrix::zeros(k, k));
        for _ in 0..draws {
            let noise = DVector::from_fn(n, |_, _| {
                // A sum of 12 uniforms less 6: close to a standard normal.
                0.5 * ((0..12).map(|_| uniform() + 0.5).sum::<f64>() - 6.0)
            });
            let tau = &x * DVector::from_column_slice(&[2.0, -1.0, 0.5]) + noise;
            cr2_mean += cr2_covariance(&factors(&tau), k).unwrap() / draws as f64;
            let beta = &xtx_inv * x.transpose() * &tau;
            let e = &tau - &x * &beta;
            let mut meat = DMatrix::zeros(k, k);
            for g in 0..count {
                let s = x.rows(g * per, per).transpose() * e.rows(g * per, per);
                meat += &s * s.transpose();
            }
            plain_mean += &xtx_inv * meat * &xtx_inv / draws as f64;
        }
        for j in 0..k {
            let truth = 0.25 * xtx_inv[(j, j)];
            let (cr2, plain) = (cr2_mean[(j, j)] / truth, plain_mean[(j, j)] / truth);
            assert!((cr2 - 1.0).abs() < 0.03, "column {j}: CR2 / truth {cr2}");
            assert!(plain < 0.9, "column {j}: plain / truth {plain}");
        }
    }

    /// The pivoted QR reproduces its matrix, is orthonormal, and puts a dependent column last.
    #[test]
    fn pivoted_qr_reveals_a_dependent_column() {
        let a = DMatrix::from_row_slice(
            5,
            4,
            &[
                1.0, 2.0, 3.0, 0.5, 0.0, 1.0, 1.0, 0.2, 2.0, 0.0, 2.0, 0.1, 1.0, 1.0, 2.0, 0.9,
                3.0, 1.0, 4.0, 0.3,
            ],
        );
        // Column 2 = column 0 + column 1.
        let (order, q, r) = pivoted_qr(&a);
        let permuted = DMatrix::from_fn(5, 4, |i, j| a[(i, order[j])]);
        assert!((&q * &r - permuted).amax() < 1e-13);
        // The columns of the rank are orthonormal (the fourth is rounding's direction).
        let q3 = q.columns(0, 3);
        assert!((q3.transpose() * q3 - DMatrix::identity(3, 3)).amax() < 1e-14);
        assert!(r[(3, 3)].abs() < 1e-13 * r[(0, 0)], "{r}");
        assert!(r[(2, 2)] > 1e-3);
    }
}

/// A base parameter as reported (`identify --json`, Python's `identify`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BaseReport {
    /// "platform.mass_kg + 1.500000 link.mass_kg".
    pub combination: String,
    /// The parameter it is named by, and the (parameter, coefficient) pairs it absorbs.
    pub pivot: &'static str,
    pub absorbs: Vec<(&'static str, f64)>,
    pub unit: &'static str,
    pub estimate: f64,
    /// Its standard deviation (`IdentifyReport::uncertainty` says how it was made), and what it
    /// would be were the residuals independent.
    pub std: f64,
    pub std_independent: f64,
    /// std / size: the estimate's magnitude, or for a product of inertia or a friction
    /// coefficient at least a tenth of the size of its kind (`size`).
    pub relative_std: f64,
    /// What `relative_std` is relative to.
    pub size: f64,
    /// Whether the run determines it (`relative_std` at most the options' `identified_rsd`);
    /// where not, its pivot is written as the prior's.
    pub identified_by_run: bool,
    /// Its value with the prior's parameters, and with the identified mechanism's.
    pub prior: f64,
    pub identified: f64,
}

/// How the standard deviations were made, as reported: `method` "blocks" (CR2 over `blocks`
/// blocks of `block_secs`) or "independent" (too few blocks: `blocks` of them).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UncertaintyReport {
    pub method: &'static str,
    pub blocks: usize,
    pub block_secs: Option<f64>,
}

/// A parameter written far from its prior ([`FAR_FROM_PRIOR`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FarReport {
    pub parameter: &'static str,
    pub prior: f64,
    pub written: f64,
    /// written / prior.
    pub ratio: f64,
}

/// What `identify` reports: the same content from the command line and from Python.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IdentifyReport {
    pub samples: usize,
    /// The first and last sample's time (s).
    pub span_secs: [f64; 2],
    /// Where the samples before a start-up transient's end were left out (s), or null.
    pub transient_until_secs: Option<f64>,
    /// Where the samples after a closing transient's start were left out (s), or null.
    pub transient_from_secs: Option<f64>,
    /// The smoothing window (s).
    pub window_secs: f64,
    /// Samples left out because a slider moved slower than 5 v_s ([`MOVING_SMOOTHINGS`]).
    pub slow_left_out: usize,
    /// How the standard deviations were made.
    pub uncertainty: UncertaintyReport,
    /// The pivots of the base parameters the run does not determine, written as the prior's.
    pub not_identified: Vec<&'static str>,
    pub far_from_prior: Vec<FarReport>,
    pub base: Vec<BaseReport>,
    pub unidentifiable: Vec<&'static str>,
    pub condition_number: f64,
    pub leg_sigma_n: [f64; 3],
    pub residual_rms_prior_n: [f64; 3],
    pub residual_rms_base_n: [f64; 3],
    pub residual_rms_identified_n: [f64; 3],
    pub optimum_consistent: bool,
    pub at_floor: Vec<&'static str>,
    pub inertia_raised: bool,
    /// Every parameter by its name: the prior's value and the identified one.
    pub prior: std::collections::BTreeMap<&'static str, f64>,
    pub identified: std::collections::BTreeMap<&'static str, f64>,
}

impl Identification {
    /// The report of this identification.
    pub fn report(&self) -> IdentifyReport {
        let name = |k: usize| PARAMETERS[k].0;
        let by_name = |pi: &Parameters| (0..PARAMETER_COUNT).map(|k| (name(k), pi[k])).collect();
        let arr = |v: &Vector3<f64>| [v.x, v.y, v.z];
        IdentifyReport {
            samples: self.samples,
            span_secs: [self.span_secs.0, self.span_secs.1],
            transient_until_secs: self.transient_until_secs,
            transient_from_secs: self.transient_from_secs,
            window_secs: self.window_secs,
            slow_left_out: self.slow_left_out,
            uncertainty: match self.uncertainty {
                Uncertainty::Blocks { blocks, block_secs } => UncertaintyReport {
                    method: "blocks",
                    blocks,
                    block_secs: Some(block_secs),
                },
                Uncertainty::Independent { blocks } => UncertaintyReport {
                    method: "independent",
                    blocks,
                    block_secs: None,
                },
            },
            not_identified: self
                .not_identified
                .iter()
                .map(|&b| name(self.base[b].pivot))
                .collect(),
            far_from_prior: self
                .far_from_prior
                .iter()
                .map(|&(k, ratio)| FarReport {
                    parameter: name(k),
                    prior: self.prior[k],
                    written: self.identified[k],
                    ratio,
                })
                .collect(),
            base: self
                .base
                .iter()
                .enumerate()
                .map(|(i, b)| BaseReport {
                    combination: b.describe(),
                    pivot: name(b.pivot),
                    absorbs: b.combination.iter().map(|&(k, c)| (name(k), c)).collect(),
                    unit: PARAMETERS[b.pivot].1,
                    estimate: b.estimate,
                    std: b.std,
                    std_independent: b.std_independent,
                    relative_std: b.relative_std(),
                    size: b.size,
                    identified_by_run: !self.not_identified.contains(&i),
                    prior: b.value(&self.prior),
                    identified: b.value(&self.identified),
                })
                .collect(),
            unidentifiable: self.unidentifiable.iter().map(|&k| name(k)).collect(),
            condition_number: self.condition_number,
            leg_sigma_n: arr(&self.leg_sigma_n),
            residual_rms_prior_n: arr(&self.residual_rms_prior_n),
            residual_rms_base_n: arr(&self.residual_rms_base_n),
            residual_rms_identified_n: arr(&self.residual_rms_identified_n),
            optimum_consistent: self.optimum_consistent,
            at_floor: self.at_floor.iter().map(|&k| name(k)).collect(),
            inertia_raised: self.inertia_raised,
            prior: by_name(&self.prior),
            identified: by_name(&self.identified),
        }
    }
}
