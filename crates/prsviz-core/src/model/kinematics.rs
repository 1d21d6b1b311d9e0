//! Kinematics of the 3-PRS at q0 = (α, β, z): the closed-form parasitic motion, inverse
//! kinematics, the Jacobian J = ∂h/∂q0 and its second-order counterpart H, and the velocities and
//! accelerations of every body (the paper's eqs. 2–22, corrected as docs/corrections.md says).
//!
//! Every derivative is analytic. The tilt-dependent parts are written through the platform's
//! angular-velocity columns Ω_j = ∂ω/∂q̇_j: a platform-fixed vector v moves as ∂v/∂q_j = Ω_j × v,
//! and ∂²v/∂q_j∂q_k = (∂Ω_j/∂q_k) × v + Ω_j × (Ω_k × v). With T = Rz(γ)Ry(β)Rx(α) the true
//! angular velocity (docs/corrections.md, correction 3) gives Ω_α = γ_α e_z + T e_x, Ω_β = γ_β e_z + Rz(γ) e_y.

use std::fmt;

use crate::human::Num;

use nalgebra::{Matrix3, Vector3};

use super::mechanism::{Geometry, Mechanism};

/// The generalised coordinates q0 = (α, β, z): tilts about X and Y, and the platform height.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub z_m: f64,
}

impl Pose {
    pub const fn new(alpha_rad: f64, beta_rad: f64, z_m: f64) -> Self {
        Self {
            alpha_rad,
            beta_rad,
            z_m,
        }
    }

    /// (α, β, z) as a vector, the order used by every Jacobian column.
    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.alpha_rad, self.beta_rad, self.z_m)
    }

    pub fn from_vector(q: &Vector3<f64>) -> Self {
        Self::new(q.x, q.y, q.z)
    }
}

/// Sines and cosines of the two tilts.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TiltTrig {
    sin_alpha: f64,
    cos_alpha: f64,
    sin_beta: f64,
    cos_beta: f64,
}

impl TiltTrig {
    fn new(alpha_rad: f64, beta_rad: f64) -> Self {
        let (sin_alpha, cos_alpha) = alpha_rad.sin_cos();
        let (sin_beta, cos_beta) = beta_rad.sin_cos();
        Self {
            sin_alpha,
            cos_alpha,
            sin_beta,
            cos_beta,
        }
    }
}

/// The platform's full pose: parasitic motion x, y, γ (eq. 3) and the rotation T (eq. 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Platform {
    pub x_m: f64,
    pub y_m: f64,
    /// γ = atan2(N, D) as (N, D) = (sα sβ, cα + cβ), its angle made on request
    /// ([`Platform::gamma_rad`]: the model itself needs only its sine and cosine, in T).
    gamma_atan2: (f64, f64),
    /// p = (x, y, z), the platform centre (and centre of mass) in the base frame.
    pub position_m: Vector3<f64>,
    /// T = Rz(γ)·Ry(β)·Rx(α).
    pub world_from_platform: Matrix3<f64>,
}

impl Platform {
    /// γ, the parasitic rotation about z (eq. 3).
    pub fn gamma_rad(&self) -> f64 {
        let (n, d) = self.gamma_atan2;
        n.atan2(d)
    }
}

/// Why one leg cannot reach a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LegLimit {
    /// The spherical joint P_i is farther from its rail than the link is long (eq. 4's radicand
    /// is negative), or exactly at that distance, where the link is perpendicular to the rail
    /// and J is unbounded. `horizontal_m` is P_i's distance from the rail's line.
    OutOfReach {
        horizontal_m: f64,
        link_length_m: f64,
    },
    /// The slider would have to go below the rail's lower end.
    BelowRail { height_m: f64, rail_min_m: f64 },
    /// The slider would have to go above the rail's upper end.
    AboveRail { height_m: f64, rail_max_m: f64 },
}

impl fmt::Display for LegLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LegLimit::OutOfReach {
                horizontal_m,
                link_length_m,
            } => {
                let (d, l) = crate::human::apart(horizontal_m, link_length_m);
                write!(
                    f,
                    "its spherical joint is {d} m from the rail but the link is {l} m long"
                )
            }
            LegLimit::BelowRail {
                height_m,
                rail_min_m,
            } => {
                let (h, end) = crate::human::apart(height_m, rail_min_m);
                write!(
                    f,
                    "the slider would sit at h = {h} m, below the rail's lower end at {end} m"
                )
            }
            LegLimit::AboveRail {
                height_m,
                rail_max_m,
            } => {
                let (h, end) = crate::human::apart(height_m, rail_max_m);
                write!(
                    f,
                    "the slider would sit at h = {h} m, above the rail's upper end at {end} m"
                )
            }
        }
    }
}

/// Why a pose has no kinematic solution.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    #[error(
        "the pose has a non-finite coordinate (α = {}, β = {}, z = {})",
        Num(*alpha_rad),
        Num(*beta_rad),
        Num(*z_m)
    )]
    NonFinite {
        alpha_rad: f64,
        beta_rad: f64,
        z_m: f64,
    },
    /// cos α + cos β ≤ 0: the closed-form parasitic rotation γ of eq. 3 does not apply.
    #[error(
        "α = {} rad, β = {} rad is outside the tilt domain (cos α + cos β must be positive)",
        Num(*alpha_rad),
        Num(*beta_rad)
    )]
    OutsideTiltDomain { alpha_rad: f64, beta_rad: f64 },
    /// One or more legs cannot reach; `legs[i]` is `Some` for each failing leg i (0-based).
    #[error("{}", Unreachable(legs))]
    Unreachable { legs: [Option<LegLimit>; 3] },
}

impl PoseError {
    /// The first failing leg (1-based) and why, for unreachable poses.
    pub fn first_leg(&self) -> Option<(usize, LegLimit)> {
        match self {
            PoseError::Unreachable { legs } => legs
                .iter()
                .enumerate()
                .find_map(|(i, l)| l.map(|l| (i + 1, l))),
            _ => None,
        }
    }
}

struct Unreachable<'a>(&'a [Option<LegLimit>; 3]);

impl fmt::Display for Unreachable<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        for (i, limit) in self.0.iter().enumerate() {
            if let Some(limit) = limit {
                let sep = if first { "" } else { "; " };
                write!(f, "{sep}leg {} cannot reach: {limit}", i + 1)?;
                first = false;
            }
        }
        Ok(())
    }
}

/// One leg at a pose: positions and first-order Jacobians (columns α, β, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// h_i (eq. 4): the slider's travel along its rail from the foot R u_i (its height when the
    /// rails are vertical).
    pub slider_height_m: f64,
    /// e_i, the rail's unit direction (e_z for vertical rails); the slider moves and τ_i acts
    /// along it.
    pub rail_direction: Vector3<f64>,
    /// B_i = R u_i + h_i e_i, the revolute joint on the slider.
    pub slider_m: Vector3<f64>,
    /// P_i = p + T (r u_i), the spherical joint.
    pub platform_point_m: Vector3<f64>,
    /// ρ_i = P_i − p, from the platform centre to P_i.
    pub platform_offset_m: Vector3<f64>,
    /// l_i = P_i − B_i.
    pub link_m: Vector3<f64>,
    /// ∂P_i/∂q0.
    pub point_jacobian: Matrix3<f64>,
    /// t_i, the revolute joint's axis (the leg plane's normal), about which the link turns.
    pub revolute_axis: Vector3<f64>,
    /// w_i, the link's rate of turn about its revolute axis per unit q̇0: ω_li = t_i (w_i·q̇0)
    /// (eq. 19; [`Leg::link_angular_jacobian`]).
    pub link_turn_row: Vector3<f64>,
    /// Row i of J as a column: ḣ_i = J_i · q̇0.
    pub slider_jacobian: Vector3<f64>,
    /// 1 / (l_i·e_i): a slider's rate is the spherical joint's along the link over this
    /// projection (eqs. 7, 13).
    pub inverse_link_along_rail: f64,
}

impl Leg {
    /// W_i with ω_li = W_i q̇0 (eq. 19): every column is parallel to the revolute axis,
    /// W_i = t_i w_iᵀ.
    #[inline]
    pub fn link_angular_jacobian(&self) -> Matrix3<f64> {
        self.revolute_axis * self.link_turn_row.transpose()
    }

    /// Velocity of the link's centre of mass per unit q̇0: (∂P_i/∂q0 + e_i J_i) / 2 (eq. 20).
    #[inline]
    pub fn link_com_jacobian(&self) -> Matrix3<f64> {
        (self.point_jacobian + self.rail_direction * self.slider_jacobian.transpose()) * 0.5
    }

    /// The link centre's generalised force of a force `f` on it, (∂c_i/∂q0)ᵀ f, without forming
    /// the Jacobian: ((∂P_i/∂q0)ᵀ f + J_i (e_i·f)) / 2.
    #[inline]
    pub fn link_com_generalised(&self, f: &Vector3<f64>) -> Vector3<f64> {
        (self.point_jacobian.tr_mul(f) + self.slider_jacobian * self.rail_direction.dot(f)) * 0.5
    }

    /// ∂l_i/∂q0 = ∂P_i/∂q0 − e_i J_i, the link vector's Jacobian.
    #[inline]
    fn link_jacobian(&self) -> Matrix3<f64> {
        self.point_jacobian - self.rail_direction * self.slider_jacobian.transpose()
    }

    /// Angle between the rail and the link, positive when P_i lies outward of its rail
    /// (the paper's θ_i, signed).
    pub fn link_angle_rad(&self, axes: &super::mechanism::LegAxes) -> f64 {
        link_angle_rad(axes, &self.rail_direction, &self.link_m)
    }
}

/// The angle from the rail `e` to the link `l` in the leg's plane, positive outward.
fn link_angle_rad(axes: &super::mechanism::LegAxes, e: &Vector3<f64>, l: &Vector3<f64>) -> f64 {
    // The rail's in-plane normal, outward: e⊥ = sin θ u_i + cos θ e_z.
    let normal = axes.radial * e.z - Vector3::z() * axes.radial.dot(e);
    normal.dot(l).atan2(e.dot(l))
}

/// Where the parts are at a pose, without any rate: the platform's rotation and centre, and
/// each leg's rail, slider, spherical joint and link. What a built machine's limits need (the
/// joints' angles, the parts' solids): a map classifies its cells from this, which costs a
/// fraction of a [`Kinematics`]. Equal to the [`Kinematics`] of the pose in every field, to
/// the bit ([`Placement::of`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// T, platform to world.
    pub world_from_platform: Matrix3<f64>,
    /// p, the platform's centre (the joints' plane).
    pub position_m: Vector3<f64>,
    pub legs: [LegPlacement; 3],
}

/// One leg's parts at a pose (the fields of [`Leg`] of the same names).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegPlacement {
    /// e_i, the rail's unit direction.
    pub rail_direction: Vector3<f64>,
    /// B_i, the revolute joint on the slider.
    pub slider_m: Vector3<f64>,
    /// P_i, the spherical joint.
    pub platform_point_m: Vector3<f64>,
    /// l_i = P_i − B_i.
    pub link_m: Vector3<f64>,
    /// t_i, the revolute joint's axis.
    pub revolute_axis: Vector3<f64>,
}

impl LegPlacement {
    /// As [`Leg::link_angle_rad`].
    pub fn link_angle_rad(&self, axes: &super::mechanism::LegAxes) -> f64 {
        link_angle_rad(axes, &self.rail_direction, &self.link_m)
    }
}

impl Placement {
    /// The parts at `pose`, or why a leg cannot reach it (as [`Kinematics::at`]).
    pub fn at(mech: &Mechanism, pose: Pose) -> Result<Self, PoseError> {
        if !(pose.alpha_rad.is_finite() && pose.beta_rad.is_finite() && pose.z_m.is_finite()) {
            return Err(PoseError::NonFinite {
                alpha_rad: pose.alpha_rad,
                beta_rad: pose.beta_rad,
                z_m: pose.z_m,
            });
        }
        let trig = TiltTrig::new(pose.alpha_rad, pose.beta_rad);
        let reach = Reach::at(mech, pose, &trig)?;
        let g = &mech.geometry;
        Ok(Self {
            world_from_platform: reach.tilt.t,
            position_m: reach.position,
            legs: per_leg(|i| {
                let axes = &mech.legs()[i];
                let rail = Geometry::rail_direction(axes, reach.cos_sin);
                let slider = axes.radial * g.base_radius_m + rail * reach.heights[i];
                let point = reach.position + reach.offsets[i];
                LegPlacement {
                    rail_direction: rail,
                    slider_m: slider,
                    platform_point_m: point,
                    link_m: point - slider,
                    revolute_axis: axes.tangential,
                }
            }),
        })
    }

    /// The parts where `kin` has them.
    pub fn of(kin: &Kinematics) -> Self {
        Self {
            world_from_platform: kin.platform.world_from_platform,
            position_m: kin.platform.position_m,
            legs: kin.legs.map(|l| LegPlacement {
                rail_direction: l.rail_direction,
                slider_m: l.slider_m,
                platform_point_m: l.platform_point_m,
                link_m: l.link_m,
                revolute_axis: l.revolute_axis,
            }),
        }
    }
}

/// The first steps of every pose's kinematics: the tilt, the platform's centre, its joints'
/// offsets and the sliders' heights, or why a leg cannot reach.
struct Reach {
    tilt: Tilt,
    position: Vector3<f64>,
    offsets: [Vector3<f64>; 3],
    heights: [f64; 3],
    cos_sin: (f64, f64),
}

impl Reach {
    #[inline(always)]
    fn at(mech: &Mechanism, pose: Pose, trig: &TiltTrig) -> Result<Self, PoseError> {
        let g = &mech.geometry;
        let r = g.platform_radius_m;
        let tilt = tilt(trig, pose.alpha_rad, pose.beta_rad, r)?;
        let position = Vector3::new(tilt.x, tilt.y, pose.z_m);
        let cos_sin = g.rail_cos_sin();
        // The offsets, points and heights are small; only then build the legs.
        let offsets = per_leg(|i| offset(&tilt.t, &mech.legs()[i].radial, r));
        let solved = per_leg(|i| solve_leg(mech, i, &(position + offsets[i]), cos_sin));
        let heights = match solved {
            [Ok(a), Ok(b), Ok(c)] => [a, b, c],
            _ => {
                return Err(PoseError::Unreachable {
                    legs: solved.map(Result::err),
                });
            }
        };
        Ok(Self {
            tilt,
            position,
            offsets,
            heights,
            cos_sin,
        })
    }
}

/// Positions and first-order kinematics at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    pub pose: Pose,
    pub platform: Platform,
    pub legs: [Leg; 3],
    /// J = ∂h/∂q0 (eq. 12): rows are legs, columns α, β, z; ḣ = J q̇0.
    pub jacobian: Matrix3<f64>,
    /// ∂p/∂q0 (J_u1 of eq. 9).
    pub platform_linear_jacobian: Matrix3<f64>,
    /// ω = J_ω q̇0 with the true angular velocity (eq. 10, corrected); the z column is zero.
    pub platform_angular_jacobian: Matrix3<f64>,
    trig: TiltTrig,
    gamma_gradient: [f64; 2],
    /// 1 / Q² of γ's closed form, Q² = (sα sβ)² + (cα + cβ)².
    gamma_inverse_q2: f64,
}

/// The orientation and parasitic translation at a tilt, shared by every kinematic path.
struct Tilt {
    t: Matrix3<f64>,
    gamma_atan2: (f64, f64),
    sin_gamma: f64,
    cos_gamma: f64,
    gamma_gradient: [f64; 2],
    /// 1 / Q² = 1 / (N² + D²).
    inverse_q2: f64,
    x: f64,
    y: f64,
}

fn tilt(trig: &TiltTrig, alpha_rad: f64, beta_rad: f64, r: f64) -> Result<Tilt, PoseError> {
    let TiltTrig {
        sin_alpha: sa,
        cos_alpha: ca,
        sin_beta: sb,
        cos_beta: cb,
    } = *trig;
    let n = sa * sb;
    let d = ca + cb;
    if d.is_nan() || d <= 0.0 {
        return Err(PoseError::OutsideTiltDomain {
            alpha_rad,
            beta_rad,
        });
    }
    let q2 = n * n + d * d;
    let inv_q = q2.sqrt().recip();
    let inv_q2 = inv_q * inv_q;
    let (sg, cg) = (n * inv_q, d * inv_q);
    // γ = atan(sα sβ / (cα + cβ)); ∂γ/∂α = sβ (1 + cα cβ) / Q², ∂γ/∂β = sα (1 + cα cβ) / Q².
    let k = (1.0 + ca * cb) * inv_q2;
    #[rustfmt::skip]
    let t = Matrix3::new(
        cb * cg, cg * sb * sa - ca * sg, sa * sg + ca * cg * sb,
        cb * sg, ca * cg + sa * sb * sg, ca * sb * sg - cg * sa,
        -sb,     cb * sa,                cb * ca,
    );
    Ok(Tilt {
        x: -r * t[(0, 1)],
        y: 0.5 * r * (t[(1, 1)] - t[(0, 0)]),
        gamma_atan2: (n, d),
        sin_gamma: sg,
        cos_gamma: cg,
        gamma_gradient: [sb * k, sa * k],
        inverse_q2: inv_q2,
        t,
    })
}

impl Tilt {
    /// Ω_α and Ω_β: the platform's angular velocity per unit α̇ and β̇.
    fn omegas(&self) -> [Vector3<f64>; 2] {
        let c0 = self.t.column(0);
        [
            Vector3::new(c0.x, c0.y, c0.z + self.gamma_gradient[0]),
            Vector3::new(-self.sin_gamma, self.cos_gamma, self.gamma_gradient[1]),
        ]
    }
}

/// `[f(0), f(1), f(2)]`, written out so that the three values are built in place
/// (`std::array::from_fn` moves each large element through a closure call).
#[inline(always)]
fn per_leg<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// `[f(0), f(1)]` over the two tilt coordinates α, β.
#[inline(always)]
fn per_tilt<T>(mut f: impl FnMut(usize) -> T) -> [T; 2] {
    [f(0), f(1)]
}

/// The platform offset ρ_i = T (r u_i) = r (u_x T e_x + u_y T e_y).
#[inline]
fn offset(t: &Matrix3<f64>, u: &Vector3<f64>, r: f64) -> Vector3<f64> {
    (t.column(0) * u.x + t.column(1) * u.y) * r
}

/// The check of one leg: its slider travel h_i, or why it cannot reach. With d = P_i − A_i and
/// the rail e_i, |d − h e_i| = l gives h_i = e_i·d − sqrt(l² − (e⊥·d)²), where e⊥ = sin θ u_i +
/// cos θ e_z is the in-plane normal of the rail (eq. 4 when θ = 90°; docs/inclined-rails.md).
#[inline]
fn solve_leg(
    mech: &Mechanism,
    leg: usize,
    point: &Vector3<f64>,
    cos_sin: (f64, f64),
) -> Result<f64, LegLimit> {
    let g = &mech.geometry;
    let u = &mech.legs()[leg].radial;
    // P_i has no tangential component (loop closure), so d lies in the plane of u_i and e_z.
    let radial = u.dot(point) - g.base_radius_m;
    let (c, s) = cos_sin;
    let along = s * point.z - c * radial;
    let across = s * radial + c * point.z;
    let l = g.link_length_m;
    let s2 = l * l - across * across;
    if s2.is_nan() || s2 <= 0.0 {
        return Err(LegLimit::OutOfReach {
            horizontal_m: across.abs(),
            link_length_m: l,
        });
    }
    let h = along - s2.sqrt();
    if let Some(lo) = g.rail_min_m
        && h < lo
    {
        return Err(LegLimit::BelowRail {
            height_m: h,
            rail_min_m: lo,
        });
    }
    if let Some(hi) = g.rail_max_m
        && h > hi
    {
        return Err(LegLimit::AboveRail {
            height_m: h,
            rail_max_m: hi,
        });
    }
    Ok(h)
}

/// The spherical joints P_i at `pose` without any reach check; `None` outside the tilt domain.
/// (Mechanism validation probes poses this way.)
pub(crate) fn platform_points_unchecked(mech: &Mechanism, pose: Pose) -> Option<[Vector3<f64>; 3]> {
    let trig = TiltTrig::new(pose.alpha_rad, pose.beta_rad);
    let r = mech.geometry.platform_radius_m;
    let tilt = tilt(&trig, pose.alpha_rad, pose.beta_rad, r).ok()?;
    Some(per_leg(|i| {
        Vector3::new(tilt.x, tilt.y, pose.z_m) + offset(&tilt.t, &mech.legs()[i].radial, r)
    }))
}

/// Whether every leg reaches the tilt of `pose` with vertical rails, where reach does not depend
/// on z (rail limits ignored).
pub(crate) fn leg_reaches(mech: &Mechanism, pose: Pose) -> bool {
    let g = &mech.geometry;
    platform_points_unchecked(mech, pose).is_some_and(|points| {
        points.iter().zip(mech.legs()).all(|(p, axes)| {
            let radial = axes.radial.dot(p) - g.base_radius_m;
            g.link_length_m.powi(2) - radial * radial > 0.0
        })
    })
}

impl Kinematics {
    /// Kinematics at a pose, or why the pose is unreachable.
    #[inline]
    pub fn at(mech: &Mechanism, pose: Pose) -> Result<Self, PoseError> {
        if !(pose.alpha_rad.is_finite() && pose.beta_rad.is_finite() && pose.z_m.is_finite()) {
            return Err(PoseError::NonFinite {
                alpha_rad: pose.alpha_rad,
                beta_rad: pose.beta_rad,
                z_m: pose.z_m,
            });
        }
        Self::with_trig(mech, pose, &TiltTrig::new(pose.alpha_rad, pose.beta_rad))
    }

    /// As [`Kinematics::at`] with the tilt's sines and cosines given (they must match `pose`).
    #[inline]
    fn with_trig(mech: &Mechanism, pose: Pose, trig: &TiltTrig) -> Result<Self, PoseError> {
        let g = &mech.geometry;
        let r = g.platform_radius_m;
        // Reach first: the offsets, points and heights are small; only then build the legs.
        let Reach {
            tilt,
            position,
            offsets,
            heights,
            cos_sin,
        } = Reach::at(mech, pose, trig)?;
        let t = &tilt.t;
        let [om_a, om_b] = tilt.omegas();
        let (c0, c1) = (t.column(0).into_owned(), t.column(1).into_owned());
        // x = −r T[0,1], y = (r/2)(T[1,1] − T[0,0]); ∂(T e_k)/∂q_j = Ω_j × T e_k.
        let dp = |om: &Vector3<f64>| {
            let d0 = om.cross(&c0);
            let d1 = om.cross(&c1);
            Vector3::new(-r * d1.x, 0.5 * r * (d1.y - d0.x), 0.0)
        };
        let (dp_a, dp_b) = (dp(&om_a), dp(&om_b));
        let ez = Vector3::z();
        let jv = Matrix3::from_columns(&[dp_a, dp_b, ez]);
        let jw = Matrix3::from_columns(&[om_a, om_b, Vector3::zeros()]);
        let inv_l2 = (g.link_length_m * g.link_length_m).recip();
        let legs = per_leg(
            #[inline(always)]
            |i| {
                let axes = &mech.legs()[i];
                let rho = offsets[i];
                let point = position + rho;
                let h = heights[i];
                let rail = Geometry::rail_direction(axes, cos_sin);
                let slider = axes.radial * g.base_radius_m + rail * h;
                let link = point - slider;
                let dpoint =
                    Matrix3::from_columns(&[dp_a + om_a.cross(&rho), dp_b + om_b.cross(&rho), ez]);
                // Eq. 7 (corrected): J_bi = [l_iᵀ, (ρ_i × l_i)ᵀ] / (l_iᵀ e_i), then J_i = J_bi J_u,
                // which is l_iᵀ ∂P_i/∂q0 / (l_iᵀ e_i): Ω_j·(ρ_i × l_i) = l_i·(Ω_j × ρ_i).
                let inverse_link_along_rail = link.dot(&rail).recip();
                let j_row = dpoint.tr_mul(&link) * inverse_link_along_rail;
                // Eq. 19: ω_li = l_i × (v_Pi − ḣ_i e_i) / l², column by column. The link and its
                // rates lie in the leg's plane, normal to t_i, so each column is t_i times
                // t_i·(l_i × ∂l_i/∂q_c) / l² = ∂l_i/∂q_c · n_i with n_i = t_i × l_i / l²; and
                // ∂l_i/∂q0 = ∂P_i/∂q0 − e_i J_i. With vertical rails the z entry vanishes
                // (J_iz = 1, to rounding); inclined, it does not.
                let n = axes.tangential.cross(&link) * inv_l2;
                let turn = dpoint.tr_mul(&n) - j_row * rail.dot(&n);
                Leg {
                    slider_height_m: h,
                    rail_direction: rail,
                    slider_m: slider,
                    platform_point_m: point,
                    platform_offset_m: rho,
                    link_m: link,
                    point_jacobian: dpoint,
                    revolute_axis: axes.tangential,
                    link_turn_row: turn,
                    slider_jacobian: j_row,
                    inverse_link_along_rail,
                }
            },
        );
        let jacobian = Matrix3::from_rows(&[
            legs[0].slider_jacobian.transpose(),
            legs[1].slider_jacobian.transpose(),
            legs[2].slider_jacobian.transpose(),
        ]);
        Ok(Self {
            pose,
            platform: Platform {
                x_m: tilt.x,
                y_m: tilt.y,
                gamma_atan2: tilt.gamma_atan2,
                position_m: position,
                world_from_platform: tilt.t,
            },
            legs,
            jacobian,
            platform_linear_jacobian: jv,
            platform_angular_jacobian: jw,
            trig: *trig,
            gamma_gradient: tilt.gamma_gradient,
            gamma_inverse_q2: tilt.inverse_q2,
        })
    }

    /// Slider heights h = (h_1, h_2, h_3).
    pub fn slider_heights_m(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.legs[i].slider_height_m)
    }

    /// det J.
    pub fn det_j(&self) -> f64 {
        self.jacobian.determinant()
    }

    /// Second-order kinematics: the Hessians that carry q̇0 into accelerations.
    #[inline]
    pub fn second_order(&self, mech: &Mechanism) -> SecondOrder {
        let TiltTrig {
            sin_alpha: sa,
            cos_alpha: ca,
            sin_beta: sb,
            cos_beta: cb,
        } = self.trig;
        let r = mech.geometry.platform_radius_m;
        // γ = atan2(N, D), N = sα sβ, D = cα + cβ: its Hessian.
        let (n, d) = (sa * sb, ca + cb);
        let q2 = n * n + d * d;
        let dn = [ca * sb, sa * cb];
        let dd = [-sa, -sb];
        let ddn = [[-sa * sb, ca * cb], [ca * cb, -sa * sb]];
        let ddd = [[-ca, 0.0], [0.0, -cb]];
        let gg = self.gamma_gradient;
        let gamma_hessian: [[f64; 2]; 2] = per_tilt(|j| {
            per_tilt(|k| {
                (dd[k] * dn[j] + d * ddn[j][k] - dn[k] * dd[j] - n * ddd[j][k]) / q2
                    - gg[j] * 2.0 * (n * dn[k] + d * dd[k]) / q2
            })
        });
        let t = &self.platform.world_from_platform;
        let c0 = t.column(0).into_owned();
        let ez = Vector3::z();
        let om = self.omegas();
        // Rz(γ) e_y is Ω_β without its e_z part.
        let e_g = Vector3::new(om[1].x, om[1].y, 0.0);
        let z_c0 = ez.cross(&c0);
        let z_eg = ez.cross(&e_g);
        // domega[j][k] = ∂Ω_j/∂q_k.
        let domega = [
            [
                ez * gamma_hessian[0][0] + z_c0 * gg[0],
                ez * gamma_hessian[0][1] + z_c0 * gg[1] + e_g.cross(&c0),
            ],
            [
                ez * gamma_hessian[1][0] + z_eg * gg[0],
                ez * gamma_hessian[1][1] + z_eg * gg[1],
            ],
        ];
        let second = |v: &Vector3<f64>, j: usize, k: usize| {
            domega[j][k].cross(v) + om[j].cross(&om[k].cross(v))
        };
        let c1 = t.column(1).into_owned();
        // Hessians are symmetric: the (α, β) entry serves (β, α) too.
        const PAIRS: [(usize, usize); 3] = [(0, 0), (0, 1), (1, 1)];
        let hessian_of_p = |j: usize, k: usize| {
            let d0 = second(&c0, j, k);
            let d1 = second(&c1, j, k);
            Vector3::new(-r * d1.x, 0.5 * r * (d1.y - d0.x), 0.0)
        };
        let (p00, p01, p11) = (hessian_of_p(0, 0), hessian_of_p(0, 1), hessian_of_p(1, 1));
        let platform_hessian = [[p00, p01], [p01, p11]];
        let l2 = mech.geometry.link_length_m.powi(2);
        let slider_hessians = per_leg(|i| {
            let leg = &self.legs[i];
            // Eq. 13 with ω_li ⊥ l_i: ḧ_i = (l_i·a_Pi + l² |ω_li|²) / (l_i·e_i); ω_li = t_i (wᵀ q̇)
            // with w = W_iᵀ t_i, so |ω_li|² = q̇ᵀ w wᵀ q̇. P_i is linear in z, so only the
            // (α, β) block of its Hessian is non-zero; w has a z entry when the rails lean.
            let w = &leg.link_turn_row;
            let mut h = w * w.transpose() * l2;
            for (j, k) in PAIRS {
                let ddp = platform_hessian[j][k] + second(&leg.platform_offset_m, j, k);
                let v = leg.link_m.dot(&ddp);
                h[(j, k)] += v;
                if j != k {
                    h[(k, j)] += v;
                }
            }
            h * leg.inverse_link_along_rail
        });
        SecondOrder {
            slider_hessians,
            platform_hessian,
            omega_partials: domega,
        }
    }

    fn omegas(&self) -> [Vector3<f64>; 2] {
        let jw = &self.platform_angular_jacobian;
        [jw.column(0).into_owned(), jw.column(1).into_owned()]
    }

    /// Time derivatives of every Jacobian along q̇0 (so that a = J q̈0 + J̇ q̇0 for each body).
    #[inline]
    pub fn jacobian_rates(&self, second: &SecondOrder, rates: &Vector3<f64>) -> JacobianRates {
        let q = rates;
        let mut jv_dot = Matrix3::zeros();
        let mut jw_dot = Matrix3::zeros();
        for j in 0..2 {
            let col_v = second.platform_hessian[j][0] * q.x + second.platform_hessian[j][1] * q.y;
            let col_w = second.omega_partials[j][0] * q.x + second.omega_partials[j][1] * q.y;
            jv_dot.set_column(j, &col_v);
            jw_dot.set_column(j, &col_w);
        }
        let omega = self.platform_angular_jacobian * q;
        let om = self.omegas();
        let l2 = self.legs[0].link_m.norm_squared();
        let legs = per_leg(|i| {
            let leg = &self.legs[i];
            let rho = &leg.platform_offset_m;
            let w_rho = omega.cross(rho);
            let mut point = Matrix3::zeros();
            for (j, om_j) in om.iter().enumerate() {
                let col = jv_dot.column(j) + jw_dot.column(j).cross(rho) + om_j.cross(&w_rho);
                point.set_column(j, &col);
            }
            let slider = second.slider_hessians[i] * q;
            let j_row = self.jacobian.row(i).transpose();
            let v_point = leg.point_jacobian * q;
            let e = &leg.rail_direction;
            let link_rate = v_point - e * j_row.dot(q);
            let dlink = leg.link_jacobian();
            let dlink_dot = point - e * slider.transpose();
            let com_dot = point + e * slider.transpose();
            // Ẇ = (l̇ × (∂P − e J) + l × (∂P − e J)˙) / l², column by column (with vertical
            // rails the z columns of both factors vanish exactly: J_iz = 1, H_i has no z row).
            let inv_l2 = l2.recip();
            let w_dot = |c: usize| {
                (link_rate.cross(&dlink.column(c)) + leg.link_m.cross(&dlink_dot.column(c)))
                    * inv_l2
            };
            let link_angular = Matrix3::from_columns(&[w_dot(0), w_dot(1), w_dot(2)]);
            LegJacobianRates {
                point,
                slider,
                link_angular,
                link_com: com_dot * 0.5,
            }
        });
        JacobianRates {
            platform_linear: jv_dot,
            platform_angular: jw_dot,
            legs,
        }
    }

    /// The velocity-product accelerations J̇ q̇0 of every body, straight from the Hessians
    /// (cheaper than forming every J̇, which only the Coriolis matrix needs).
    #[inline]
    pub fn biases(&self, second: &SecondOrder, q_dot: &Vector3<f64>) -> Biases {
        let (qa, qb) = (q_dot.x, q_dot.y);
        let quad = |h: &[[Vector3<f64>; 2]; 2]| {
            h[0][0] * (qa * qa) + h[0][1] * (2.0 * qa * qb) + h[1][1] * (qb * qb)
        };
        let platform_linear = quad(&second.platform_hessian);
        // Σ ∂Ω_j/∂q_k q̇_j q̇_k (∂Ω_α/∂β and ∂Ω_β/∂α differ, so all four terms count).
        let d = &second.omega_partials;
        let platform_angular =
            d[0][0] * (qa * qa) + (d[0][1] + d[1][0]) * (qa * qb) + d[1][1] * (qb * qb);
        let omega = self.platform_angular_jacobian * q_dot;
        let inv_l2 = self.legs[0].link_m.norm_squared().recip();
        let legs = per_leg(|i| {
            let leg = &self.legs[i];
            let rho = &leg.platform_offset_m;
            // P_i = p + ρ_i with ρ_i fixed in the platform.
            let point =
                platform_linear + platform_angular.cross(rho) + omega.cross(&omega.cross(rho));
            let slider = q_dot.dot(&(second.slider_hessians[i] * q_dot));
            LegBiases::of(leg, point, slider, inv_l2)
        });
        Biases {
            platform_linear,
            platform_angular,
            legs,
        }
    }

    /// The velocity-product accelerations J̇ q̇0 of every body, straight along q̇0: the same
    /// values as [`Kinematics::biases`] without forming any Hessian (the simulation's
    /// right-hand side needs only these; a test checks the two routes agree).
    ///
    /// The platform's angular bias is ε = Σ_jk ∂Ω_j/∂q_k q̇_j q̇_k, which with Ω_α = T e_x +
    /// γ_α e_z and Ω_β = Rz(γ) e_y + γ_β e_z is e_z γ̈_b + (e_z × T e_x) α̇ γ̇ + (Rz(γ) e_y × T e_x)
    /// α̇ β̇ + (e_z × Rz(γ) e_y) β̇ γ̇, with γ̈_b = q̇ᵀ ∇²γ q̇; every body-fixed vector v then has
    /// the bias ε × v + ω × (ω × v), and each slider ḧ_i = (l_i·a_Pi + l² |ω_li|²) / (l_i·e_i).
    #[inline]
    pub fn biases_direct(&self, mech: &Mechanism, q_dot: &Vector3<f64>) -> Biases {
        let TiltTrig {
            sin_alpha: sa,
            cos_alpha: ca,
            sin_beta: sb,
            cos_beta: cb,
        } = self.trig;
        let (qa, qb) = (q_dot.x, q_dot.y);
        // γ = atan2(N, D), N = sα sβ, D = cα + cβ, contracted with q̇ twice.
        let (n, d) = (sa * sb, ca + cb);
        let n_dot = ca * sb * qa + sa * cb * qb;
        let d_dot = -sa * qa - sb * qb;
        let n_ddot = -sa * sb * (qa * qa + qb * qb) + 2.0 * ca * cb * qa * qb;
        let d_ddot = -ca * qa * qa - cb * qb * qb;
        let gg = self.gamma_gradient;
        let gamma_dot = gg[0] * qa + gg[1] * qb;
        let gamma_bias = (d * n_ddot - n * d_ddot - 2.0 * gamma_dot * (n * n_dot + d * d_dot))
            * self.gamma_inverse_q2;
        let t = &self.platform.world_from_platform;
        let c0 = t.column(0).into_owned();
        let c1 = t.column(1).into_owned();
        let om = self.omegas();
        let e_g = Vector3::new(om[1].x, om[1].y, 0.0);
        let ez = Vector3::z();
        let platform_angular = ez * gamma_bias
            + ez.cross(&c0) * (qa * gamma_dot)
            + e_g.cross(&c0) * (qa * qb)
            + ez.cross(&e_g) * (qb * gamma_dot);
        let omega = self.platform_angular_jacobian * q_dot;
        // ω × (ω × v) = ω (ω·v) − |ω|² v.
        let omega2 = omega.norm_squared();
        let bias_of =
            |v: &Vector3<f64>| platform_angular.cross(v) + omega * omega.dot(v) - v * omega2;
        let r = mech.geometry.platform_radius_m;
        let (d0, d1) = (bias_of(&c0), bias_of(&c1));
        // x = −r T[0,1], y = (r/2)(T[1,1] − T[0,0]), z free.
        let platform_linear = Vector3::new(-r * d1.x, 0.5 * r * (d1.y - d0.x), 0.0);
        let l2 = mech.geometry.link_length_m.powi(2);
        let inv_l2 = l2.recip();
        let legs = per_leg(
            #[inline(always)]
            |i| {
                let leg = &self.legs[i];
                // The bias is linear in v, and ρ_i = r (u_x T e_x + u_y T e_y).
                let u = &mech.legs()[i].radial;
                let point = platform_linear + (d0 * u.x + d1 * u.y) * r;
                let link_rate = leg.link_turn_row.dot(q_dot).powi(2);
                let slider =
                    (leg.link_m.dot(&point) + l2 * link_rate) * leg.inverse_link_along_rail;
                LegBiases::of(leg, point, slider, inv_l2)
            },
        );
        Biases {
            platform_linear,
            platform_angular,
            legs,
        }
    }

    /// Velocities and accelerations of every body for rates q̇0 and accelerations q̈0.
    #[inline]
    pub fn motion(&self, biases: &Biases, q_dot: &Vector3<f64>, q_ddot: &Vector3<f64>) -> Motion {
        let legs = per_leg(|i| {
            let leg = &self.legs[i];
            let b = &biases.legs[i];
            let j_row = &leg.slider_jacobian;
            LegMotion {
                slider_velocity_mps: j_row.dot(q_dot),
                slider_acceleration_mps2: j_row.dot(q_ddot) + b.slider,
                platform_point_velocity_mps: leg.point_jacobian * q_dot,
                platform_point_acceleration_mps2: leg.point_jacobian * q_ddot + b.point,
                link_angular_velocity_radps: leg.revolute_axis * leg.link_turn_row.dot(q_dot),
                link_angular_acceleration_radps2: leg.revolute_axis * leg.link_turn_row.dot(q_ddot)
                    + b.link_angular,
                link_com_velocity_mps: leg.link_com_jacobian() * q_dot,
                link_com_acceleration_mps2: leg.link_com_jacobian() * q_ddot + b.link_com,
            }
        });
        Motion {
            platform_velocity_mps: self.platform_linear_jacobian * q_dot,
            platform_angular_velocity_radps: self.platform_angular_jacobian * q_dot,
            platform_acceleration_mps2: self.platform_linear_jacobian * q_ddot
                + biases.platform_linear,
            platform_angular_acceleration_radps2: self.platform_angular_jacobian * q_ddot
                + biases.platform_angular,
            legs,
        }
    }
}

/// Second-order kinematics at a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrder {
    /// H_i = ∂²h_i/∂q0² (symmetric; its z row and column vanish for vertical rails only):
    /// ḧ_i = J_i q̈0 + q̇0ᵀ H_i q̇0.
    pub slider_hessians: [Matrix3<f64>; 3],
    /// ∂²p/∂q_j∂q_k for j, k ∈ {α, β} (the paper's H_u1).
    pub platform_hessian: [[Vector3<f64>; 2]; 2],
    /// ∂Ω_j/∂q_k for j, k ∈ {α, β} (the paper's H_u2, with the true angular velocity).
    pub omega_partials: [[Vector3<f64>; 2]; 2],
}

/// J̇ = dJ/dt along q̇0 for one leg's Jacobians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegJacobianRates {
    pub point: Matrix3<f64>,
    /// d/dt of row i of J, as a column: (H_i q̇0).
    pub slider: Vector3<f64>,
    pub link_angular: Matrix3<f64>,
    pub link_com: Matrix3<f64>,
}

/// J̇ for every body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianRates {
    pub platform_linear: Matrix3<f64>,
    pub platform_angular: Matrix3<f64>,
    pub legs: [LegJacobianRates; 3],
}

/// J̇ q̇0 of one leg's bodies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegBiases {
    pub point: Vector3<f64>,
    /// q̇0ᵀ H_i q̇0.
    pub slider: f64,
    pub link_angular: Vector3<f64>,
    pub link_com: Vector3<f64>,
}

impl LegBiases {
    /// A leg's biases from its spherical joint's and its slider's: the link's centre moves
    /// halfway between them, and ε_li = l_i × l̈_i / l² (ω_li ⊥ l_i).
    #[inline]
    fn of(leg: &Leg, point: Vector3<f64>, slider: f64, inv_l2: f64) -> Self {
        let e = &leg.rail_direction;
        let link_accel = point - e * slider;
        Self {
            point,
            slider,
            link_angular: leg.link_m.cross(&link_accel) * inv_l2,
            link_com: (point + e * slider) * 0.5,
        }
    }
}

/// The velocity-product accelerations J̇ q̇0 of every body: a = J q̈0 + bias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biases {
    pub platform_linear: Vector3<f64>,
    pub platform_angular: Vector3<f64>,
    pub legs: [LegBiases; 3],
}

impl JacobianRates {
    /// J̇ q̇0 of every body, from the J̇ matrices (the route [`Kinematics::biases`] shortcuts).
    pub fn biases(&self, q_dot: &Vector3<f64>) -> Biases {
        Biases {
            platform_linear: self.platform_linear * q_dot,
            platform_angular: self.platform_angular * q_dot,
            legs: per_leg(|i| {
                let r = &self.legs[i];
                LegBiases {
                    point: r.point * q_dot,
                    slider: r.slider.dot(q_dot),
                    link_angular: r.link_angular * q_dot,
                    link_com: r.link_com * q_dot,
                }
            }),
        }
    }

    /// J̇ of the slider Jacobian J (rows are legs).
    pub fn jacobian_dot(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, c| self.legs[i].slider[c])
    }
}

/// One leg's velocities and accelerations (eqs. 12, 18–22).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegMotion {
    pub slider_velocity_mps: f64,
    pub slider_acceleration_mps2: f64,
    pub platform_point_velocity_mps: Vector3<f64>,
    pub platform_point_acceleration_mps2: Vector3<f64>,
    pub link_angular_velocity_radps: Vector3<f64>,
    pub link_angular_acceleration_radps2: Vector3<f64>,
    pub link_com_velocity_mps: Vector3<f64>,
    pub link_com_acceleration_mps2: Vector3<f64>,
}

/// Velocities and accelerations of the whole mechanism.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    pub platform_velocity_mps: Vector3<f64>,
    pub platform_angular_velocity_radps: Vector3<f64>,
    pub platform_acceleration_mps2: Vector3<f64>,
    pub platform_angular_acceleration_radps2: Vector3<f64>,
    pub legs: [LegMotion; 3],
}

impl Motion {
    /// ḣ.
    pub fn slider_velocities_mps(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.legs[i].slider_velocity_mps)
    }

    /// ḧ.
    pub fn slider_accelerations_mps2(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.legs[i].slider_acceleration_mps2)
    }
}
