//! The static analysis of [`StaticAnalysis`](super::StaticAnalysis) for a block of tilts that
//! share α, laid out lane by lane so that the compiler vectorises it. Sweeps use it.
//!
//! The mathematics is that of `kinematics.rs`, `dynamics::mass_matrix` and `coupling.rs`,
//! specialised to what a sweep needs (x, y, γ, h, det J, ICI, M_i) and to the structure they
//! share: J_i = l_i·∂P_i/∂q / (l_i·e_i), and l_i·e_i is the square root of the reach radicand; a
//! link's angular Jacobian is t_i times a row w_i. With vertical rails every Jacobian's z column
//! is known (ż lifts every body rigidly), so only the α and β columns are formed, and nothing but
//! h depends on z; with inclined rails the z column is formed too (a second compilation of the
//! same pass, chosen per mechanism).
//! `crates/prsviz-core/tests/formulas/batch.rs` checks it against `StaticAnalysis` at random tilts to 1e-12 relative.
//!
//! Every lane operation is a plain loop over [`LANES`] values, which the compiler turns into
//! vector instructions; `atan2` and `exp_m1` run after it, lane by lane. On x86-64 with AVX2 and FMA the loop is compiled a second time for them and
//! chosen at run time.

// The lane loops index by lane on purpose: that plain form is what the vectoriser recognises.
#![allow(clippy::needless_range_loop)]

use super::AnalysisOptions;
use super::mechanism::Mechanism;

/// Lanes per block.
pub const LANES: usize = 8;

/// One tilt's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltResult {
    /// cos α + cos β > 0, where the closed-form parasitic motion holds.
    pub in_domain: bool,
    /// Every leg reaches (rail limits aside).
    pub reachable: bool,
    pub x_m: f64,
    pub y_m: f64,
    pub gamma_rad: f64,
    /// The z the tilt was analysed at.
    pub z_m: f64,
    /// h_i at `z_m` for each leg (travel along the rail).
    pub slider_heights_m: [f64; 3],
    pub det_j: f64,
    pub ici: [f64; 3],
    pub dominance_kg: [f64; 3],
    pub near_singular: bool,
    /// J is invertible with a finite inverse (else the coupling fields are meaningless).
    pub regular: bool,
    /// M_g = J⁻ᵀ M J⁻¹, its upper triangle: (0,0), (0,1), (0,2), (1,1), (1,2), (2,2), in kg.
    pub joint_mass_kg: [f64; 6],
}

impl TiltResult {
    /// An unreachable, empty result: the starting value of output buffers.
    pub const EMPTY: Self = Self {
        in_domain: false,
        reachable: false,
        x_m: 0.0,
        y_m: 0.0,
        gamma_rad: 0.0,
        z_m: 0.0,
        slider_heights_m: [0.0; 3],
        det_j: 0.0,
        ici: [0.0; 3],
        dominance_kg: [0.0; 3],
        near_singular: false,
        regular: false,
        joint_mass_kg: [0.0; 6],
    };
}

/// The mechanism's constants in the form the lanes use.
#[derive(Clone, Copy, Debug)]
pub struct BatchConstants {
    r: f64,
    big_r: f64,
    l2: f64,
    inv_l2: f64,
    ux: [f64; 3],
    uy: [f64; 3],
    tx: [f64; 3],
    ty: [f64; 3],
    mp: f64,
    ip: [[f64; 3]; 3],
    ml: f64,
    il: f64,
    mb: f64,
    det_threshold: f64,
    /// cos θ and sin θ of the rails' inclination.
    cos_theta: f64,
    sin_theta: f64,
    vertical: bool,
}

impl BatchConstants {
    pub fn new(mech: &Mechanism, options: &AnalysisOptions) -> Self {
        let g = &mech.geometry;
        let legs = mech.legs();
        let ip = &mech.platform.inertia_kgm2;
        let (cos_theta, sin_theta) = g.rail_cos_sin();
        Self {
            r: g.platform_radius_m,
            big_r: g.base_radius_m,
            l2: g.link_length_m * g.link_length_m,
            inv_l2: (g.link_length_m * g.link_length_m).recip(),
            ux: legs.map(|a| a.radial.x),
            uy: legs.map(|a| a.radial.y),
            tx: legs.map(|a| a.tangential.x),
            ty: legs.map(|a| a.tangential.y),
            mp: mech.platform.mass_kg,
            ip: std::array::from_fn(|i| std::array::from_fn(|j| ip[(i, j)])),
            ml: mech.link.mass_kg,
            il: mech.link_inertia_about_revolute_axis_kgm2(),
            mb: mech.slider_mass_kg,
            det_threshold: options.singular_threshold_m2(mech),
            cos_theta,
            sin_theta,
            vertical: g.rails_vertical(),
        }
    }

    /// Whether the rails are vertical, so that one analysis of a tilt serves every z.
    pub fn rails_vertical(&self) -> bool {
        self.vertical
    }
}

/// A value in every lane. Each operation is a loop over the lanes that the compiler turns into
/// vector instructions.
#[derive(Clone, Copy, Debug, PartialEq)]
struct V([f64; LANES]);

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl std::ops::$trait for V {
            type Output = V;
            #[inline(always)]
            fn $method(self, o: V) -> V {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                V(r)
            }
        }
        impl std::ops::$trait<f64> for V {
            type Output = V;
            #[inline(always)]
            fn $method(self, o: f64) -> V {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o;
                }
                V(r)
            }
        }
        impl std::ops::$trait<V> for f64 {
            type Output = V;
            #[inline(always)]
            fn $method(self, o: V) -> V {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self $op o.0[i];
                }
                V(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl std::ops::Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        self * -1.0
    }
}

impl V {
    #[inline(always)]
    fn splat(x: f64) -> V {
        V([x; LANES])
    }

    #[inline(always)]
    fn sqrt(self) -> V {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i].sqrt();
        }
        V(r)
    }

    #[inline(always)]
    fn abs(self) -> V {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = self.0[i].abs();
        }
        V(r)
    }

    /// Where `self > 0`, its square root; elsewhere 1 (the lane is marked unreachable).
    #[inline(always)]
    fn sqrt_or_one(self) -> V {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            let x = self.0[i];
            r[i] = if x > 0.0 { x } else { 1.0 };
        }
        V(r).sqrt()
    }

    #[inline(always)]
    fn positive(self) -> [bool; LANES] {
        let mut r = [false; LANES];
        for i in 0..LANES {
            r[i] = self.0[i] > 0.0;
        }
        r
    }
}

#[inline(always)]
fn dot3(a: &[V; 3], b: &[V; 3]) -> V {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What the vectorised pass leaves for the scalar one, lane by lane.
#[derive(Clone, Copy)]
struct Lanes {
    n: V,
    d: V,
    x: V,
    y: V,
    heights: [V; 3],
    reach: [[bool; LANES]; 3],
    det: V,
    diag: [V; 3],
    off: [V; 3],
    /// M_g's upper triangle: (0,0), (0,1), (0,2), (1,1), (1,2), (2,2).
    joint_mass: [V; 6],
}

/// The vectorisable pass. `inline(always)` so that each caller compiles it for its own target
/// features.
#[inline(always)]
fn lanes_body<const INCLINED: bool>(
    k: &BatchConstants,
    z: &[f64; LANES],
    sa: &[f64; LANES],
    ca: &[f64; LANES],
    sb: &[f64; LANES],
    cb: &[f64; LANES],
) -> Lanes {
    let r = k.r;
    let (sb, cb) = (V(*sb), V(*cb));
    let (sa, ca, z) = (V(*sa), V(*ca), V(*z));
    let n = sb * sa;
    let d = cb + ca;
    let q2 = n * n + d * d;
    let inv_q = 1.0 / q2.sqrt();
    let (sg, cg) = (n * inv_q, d * inv_q);
    let kk = (cb * ca + 1.0) / q2;
    let (ga, gb) = (sb * kk, sa * kk);
    // T = Rz(γ) Ry(β) Rx(α).
    let (t00, t01, t02) = (cb * cg, cg * sb * sa - sg * ca, sg * sa + cg * sb * ca);
    let (t10, t11, t12) = (cb * sg, cg * ca + sb * sg * sa, sb * sg * ca - cg * sa);
    let (t20, t21, t22) = (-sb, cb * sa, cb * ca);
    let x = t01 * -r;
    let y = (t11 - t00) * (0.5 * r);
    // Ω_α = γ_α e_z + T e_x, Ω_β = γ_β e_z + Rz(γ) e_y.
    let om = [[t00, t10, t20 + ga], [-sg, cg, gb]];
    // ∂p/∂q_j from ∂(T e_k)/∂q_j = Ω_j × T e_k, and the angular velocity column in the
    // platform frame, Tᵀ Ω_j.
    let mut dp = [[V::splat(0.0); 2]; 2];
    let mut wb = [[V::splat(0.0); 3]; 2];
    for j in 0..2 {
        let [ox, oy, oz] = om[j];
        let c1x = oy * t21 - oz * t11;
        let c1y = oz * t01 - ox * t21;
        let c0x = oy * t20 - oz * t10;
        dp[j] = [c1x * -r, (c1y - c0x) * (0.5 * r)];
        wb[j] = [
            t00 * ox + t10 * oy + t20 * oz,
            t01 * ox + t11 * oy + t21 * oz,
            t02 * ox + t12 * oy + t22 * oz,
        ];
    }
    let ip = &k.ip;
    let iw = |w: &[V; 3]| {
        [
            w[0] * ip[0][0] + w[1] * ip[0][1] + w[2] * ip[0][2],
            w[0] * ip[1][0] + w[1] * ip[1][1] + w[2] * ip[1][2],
            w[0] * ip[2][0] + w[1] * ip[2][1] + w[2] * ip[2][2],
        ]
    };
    let (iwa, iwb) = (iw(&wb[0]), iw(&wb[1]));
    // M, symmetric: (αα, αβ, ββ, αz, βz, zz).
    let mut m_aa = (dp[0][0] * dp[0][0] + dp[0][1] * dp[0][1]) * k.mp + dot3(&wb[0], &iwa);
    let mut m_ab = (dp[0][0] * dp[1][0] + dp[0][1] * dp[1][1]) * k.mp + dot3(&wb[0], &iwb);
    let mut m_bb = (dp[1][0] * dp[1][0] + dp[1][1] * dp[1][1]) * k.mp + dot3(&wb[1], &iwb);
    let mut m_az = V::splat(0.0);
    let mut m_bz = V::splat(0.0);
    let mut m_zz = V::splat(k.mp + 3.0 * (k.ml + k.mb));
    if INCLINED {
        m_zz = V::splat(k.mp);
    }
    let (ct, st) = (k.cos_theta, k.sin_theta);
    let mut rows = [[V::splat(0.0); 3]; 3];
    let mut heights = [V::splat(0.0); 3];
    let mut reach = [[false; LANES]; 3];
    for i in 0..3 {
        let (ux, uy) = (k.ux[i], k.uy[i]);
        let rho = [
            (t00 * ux + t01 * uy) * r,
            (t10 * ux + t11 * uy) * r,
            (t20 * ux + t21 * uy) * r,
        ];
        let (px, py, pz) = (x + rho[0], y + rho[1], rho[2] + z);
        let radial = px * ux + py * uy - k.big_r;
        // Along and across the rail e_i = −cos θ u_i + sin θ e_z (for vertical rails: pz and
        // radial); l_i·e_i = s.
        let (along, across) = if INCLINED {
            (pz * st - radial * ct, radial * st + pz * ct)
        } else {
            (pz, radial)
        };
        let s2 = k.l2 - across * across;
        reach[i] = s2.positive();
        let s = s2.sqrt_or_one();
        let h = along - s;
        heights[i] = h;
        let link = if INCLINED {
            let hc = h * ct;
            [
                px - k.big_r * ux + hc * ux,
                py - k.big_r * uy + hc * uy,
                pz - h * st,
            ]
        } else {
            [px - k.big_r * ux, py - k.big_r * uy, s]
        };
        let inv_s = 1.0 / s;
        // t_i × l_i (t_i has no z component).
        let txl = [
            link[2] * k.ty[i],
            link[2] * -k.tx[i],
            link[1] * k.tx[i] - link[0] * k.ty[i],
        ];
        // (t_i × l_i)·e_i, which is t_i × l_i's z component for vertical rails.
        let txle = if INCLINED {
            txl[2] * st - (txl[0] * ux + txl[1] * uy) * ct
        } else {
            txl[2]
        };
        let mut jrow = [V::splat(0.0); 2];
        let mut w = [V::splat(0.0); 2];
        let mut com = [[V::splat(0.0); 3]; 2];
        for j in 0..2 {
            let [ox, oy, oz] = om[j];
            // ∂P_i/∂q_j = ∂p/∂q_j + Ω_j × ρ_i.
            let dpi = [
                dp[j][0] + oy * rho[2] - oz * rho[1],
                dp[j][1] + oz * rho[0] - ox * rho[2],
                ox * rho[1] - oy * rho[0],
            ];
            let jij = dot3(&link, &dpi) * inv_s;
            jrow[j] = jij;
            // ω_li = t_i (t_i × l_i)·(∂P_i − e_i J_i) / l² per unit q̇_j.
            w[j] = (txl[0] * dpi[0] + txl[1] * dpi[1] + txl[2] * dpi[2] - jij * txle) * k.inv_l2;
            // The link's centre: (∂P_i + e_i J_i) / 2.
            com[j] = if INCLINED {
                let jc = jij * ct;
                [
                    (dpi[0] - jc * ux) * 0.5,
                    (dpi[1] - jc * uy) * 0.5,
                    (dpi[2] + jij * st) * 0.5,
                ]
            } else {
                [dpi[0] * 0.5, dpi[1] * 0.5, (dpi[2] + jij) * 0.5]
            };
        }
        m_aa = m_aa + dot3(&com[0], &com[0]) * k.ml + w[0] * w[0] * k.il + jrow[0] * jrow[0] * k.mb;
        m_ab = m_ab + dot3(&com[0], &com[1]) * k.ml + w[0] * w[1] * k.il + jrow[0] * jrow[1] * k.mb;
        m_bb = m_bb + dot3(&com[1], &com[1]) * k.ml + w[1] * w[1] * k.il + jrow[1] * jrow[1] * k.mb;
        if INCLINED {
            // The z column: ∂P_i/∂z = e_z.
            let jz = link[2] * inv_s;
            let wz = (txl[2] - jz * txle) * k.inv_l2;
            let jc = jz * ct;
            let comz = [jc * (-0.5 * ux), jc * (-0.5 * uy), (jz * st + 1.0) * 0.5];
            m_az = m_az + dot3(&com[0], &comz) * k.ml + w[0] * wz * k.il + jrow[0] * jz * k.mb;
            m_bz = m_bz + dot3(&com[1], &comz) * k.ml + w[1] * wz * k.il + jrow[1] * jz * k.mb;
            m_zz = m_zz + dot3(&comz, &comz) * k.ml + wz * wz * k.il + jz * jz * k.mb;
            rows[i] = [jrow[0], jrow[1], jz];
        } else {
            m_az = m_az + com[0][2] * k.ml + jrow[0] * k.mb;
            m_bz = m_bz + com[1][2] * k.ml + jrow[1] * k.mb;
            rows[i] = [jrow[0], jrow[1], V::splat(1.0)];
        }
    }
    // J's rows r_i = (J_iα, J_iβ, J_iz); J⁻¹'s column i is r_{i+1} × r_{i+2} / det J.
    let cross = |a: &[V; 3], b: &[V; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let cols = [
        cross(&rows[1], &rows[2]),
        cross(&rows[2], &rows[0]),
        cross(&rows[0], &rows[1]),
    ];
    let det = dot3(&rows[0], &cols[0]);
    let inv_det = 1.0 / det;
    // J⁻¹ (rows q, columns legs).
    let inv = [
        [
            cols[0][0] * inv_det,
            cols[1][0] * inv_det,
            cols[2][0] * inv_det,
        ],
        [
            cols[0][1] * inv_det,
            cols[1][1] * inv_det,
            cols[2][1] * inv_det,
        ],
        [
            cols[0][2] * inv_det,
            cols[1][2] * inv_det,
            cols[2][2] * inv_det,
        ],
    ];
    let m = [[m_aa, m_ab, m_az], [m_ab, m_bb, m_bz], [m_az, m_bz, m_zz]];
    // A = M J⁻¹, then M_g = J⁻ᵀ A.
    let mut a = [[V::splat(0.0); 3]; 3];
    for q in 0..3 {
        for i in 0..3 {
            a[q][i] = m[q][0] * inv[0][i] + m[q][1] * inv[1][i] + m[q][2] * inv[2][i];
        }
    }
    let mg = |i: usize, j: usize| inv[0][i] * a[0][j] + inv[1][i] * a[1][j] + inv[2][i] * a[2][j];
    let diag = [mg(0, 0).abs(), mg(1, 1).abs(), mg(2, 2).abs()];
    let off = [
        mg(0, 1).abs() + mg(0, 2).abs(),
        mg(1, 2).abs() + mg(1, 0).abs(),
        mg(2, 0).abs() + mg(2, 1).abs(),
    ];
    let joint_mass = [mg(0, 0), mg(0, 1), mg(0, 2), mg(1, 1), mg(1, 2), mg(2, 2)];
    Lanes {
        n,
        d,
        x,
        y,
        heights,
        reach,
        det,
        diag,
        off,
        joint_mass,
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lanes_avx2<const INCLINED: bool>(
    k: &BatchConstants,
    z: &[f64; LANES],
    sa: &[f64; LANES],
    ca: &[f64; LANES],
    sb: &[f64; LANES],
    cb: &[f64; LANES],
) -> Lanes {
    lanes_body::<INCLINED>(k, z, sa, ca, sb, cb)
}

fn lanes_for<const INCLINED: bool>(
    k: &BatchConstants,
    z: &[f64; LANES],
    sa: &[f64; LANES],
    ca: &[f64; LANES],
    sb: &[f64; LANES],
    cb: &[f64; LANES],
) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has just been found to support AVX2 and FMA.
            return unsafe { lanes_avx2::<INCLINED>(k, z, sa, ca, sb, cb) };
        }
    }
    lanes_body::<INCLINED>(k, z, sa, ca, sb, cb)
}

fn lanes(
    k: &BatchConstants,
    z: &[f64; LANES],
    sa: &[f64; LANES],
    ca: &[f64; LANES],
    sb: &[f64; LANES],
    cb: &[f64; LANES],
) -> Lanes {
    if k.vertical {
        lanes_for::<false>(k, z, sa, ca, sb, cb)
    } else {
        lanes_for::<true>(k, z, sa, ca, sb, cb)
    }
}

/// The sines and cosines of up to [`LANES`] poses' α and β, and their heights z (m): one
/// lane per pose, any mix of poses (a row of β at one α and z, a line of α, a column of z).
#[derive(Clone, Copy, Debug)]
pub struct PoseLanes {
    pub sin_alpha: [f64; LANES],
    pub cos_alpha: [f64; LANES],
    pub sin_beta: [f64; LANES],
    pub cos_beta: [f64; LANES],
    pub z_m: [f64; LANES],
}

impl PoseLanes {
    pub const EMPTY: Self = Self {
        sin_alpha: [0.0; LANES],
        cos_alpha: [1.0; LANES],
        sin_beta: [0.0; LANES],
        cos_beta: [1.0; LANES],
        z_m: [0.0; LANES],
    };

    /// Sets lane `l` to the pose (α, β, z) given by its angles' sines and cosines.
    pub fn set(
        &mut self,
        l: usize,
        (sin_alpha, cos_alpha): (f64, f64),
        (sin_beta, cos_beta): (f64, f64),
        z_m: f64,
    ) {
        self.sin_alpha[l] = sin_alpha;
        self.cos_alpha[l] = cos_alpha;
        self.sin_beta[l] = sin_beta;
        self.cos_beta[l] = cos_beta;
        self.z_m[l] = z_m;
    }
}

/// Analyses up to [`LANES`] poses (α, β_l, z) sharing α and z: `sin_beta`, `cos_beta` and `out`
/// have the same length, at most `LANES`. Rail ends are not checked (a sweep checks them per z).
pub fn analyse_block(
    k: &BatchConstants,
    z_m: f64,
    sin_alpha: f64,
    cos_alpha: f64,
    sin_beta: &[f64],
    cos_beta: &[f64],
    out: &mut [TiltResult],
) {
    let count = out.len().min(LANES).min(sin_beta.len()).min(cos_beta.len());
    if count == 0 {
        return;
    }
    let mut p = PoseLanes::EMPTY;
    for l in 0..count {
        p.set(l, (sin_alpha, cos_alpha), (sin_beta[l], cos_beta[l]), z_m);
    }
    analyse_lanes(k, &p, &mut out[..count]);
}

/// Analyses the first `out.len()` (at most [`LANES`]) poses of `p`, each lane its own pose.
/// Rail ends are not checked (a sweep checks them per z).
pub fn analyse_lanes(k: &BatchConstants, p: &PoseLanes, out: &mut [TiltResult]) {
    let count = out.len().min(LANES);
    if count == 0 {
        return;
    }
    // Lanes past `count` keep whatever pose they hold (by default the home tilt); they are not
    // read.
    let v = lanes(
        k,
        &p.z_m,
        &p.sin_alpha,
        &p.cos_alpha,
        &p.sin_beta,
        &p.cos_beta,
    );
    for (l, o) in out.iter_mut().enumerate().take(count) {
        let in_domain = v.d.0[l] > 0.0;
        let reachable = in_domain && (0..3).all(|i| v.reach[i][l]);
        let det = v.det.0[l];
        let regular = reachable && det != 0.0 && det.is_finite();
        let mut ici = [0.0; 3];
        let mut dominance_kg = [0.0; 3];
        for i in 0..3 {
            let delta = v.off[i].0[l] / v.diag[i].0[l];
            ici[i] = -(-delta).exp_m1();
            dominance_kg[i] = v.diag[i].0[l] - v.off[i].0[l];
        }
        *o = TiltResult {
            in_domain,
            reachable,
            x_m: v.x.0[l],
            y_m: v.y.0[l],
            gamma_rad: v.n.0[l].atan2(v.d.0[l]),
            z_m: p.z_m[l],
            slider_heights_m: [v.heights[0].0[l], v.heights[1].0[l], v.heights[2].0[l]],
            det_j: det,
            ici,
            dominance_kg,
            near_singular: det.abs() < k.det_threshold,
            regular: regular && ici.iter().all(|x| x.is_finite()),
            joint_mass_kg: v.joint_mass.map(|m| m.0[l]),
        };
    }
}
