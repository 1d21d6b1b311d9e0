//! The passive joints of a built machine (docs/real-machine.md): at a pose, each leg's revolute
//! angle (its link's angle from its rail, about the revolute axis) and spherical angle (its
//! link's angle from its ball joint's housing axis, an axis fixed in the platform), and the
//! limits a mechanism file's `[joints]` may set on them. Without limits nothing is checked and
//! nothing changes: the paper's mechanism has none.

use nalgebra::Vector3;

use super::Pose;
use super::kinematics::{Kinematics, Placement};
use super::mechanism::Mechanism;

/// The ranges of the passive joints (`[joints]` of a mechanism file); `None` where the file sets
/// none. The same for the three legs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLimits {
    /// The cone half-angle of every ball joint (degrees, above 0 and below 180): the most the
    /// link may turn from its housing axis.
    pub spherical_max_deg: Option<f64>,
    /// The housing axis of every ball joint, a unit vector in the leg's own platform frame
    /// (x outward along the joint's radius u_i, y along t_i, z the platform's normal), so that
    /// the three housings are alike. `None`: the link's direction at the home pose (the joint
    /// centred at home).
    pub spherical_axis: Option<Vector3<f64>>,
    /// The revolute joint's range (degrees): the link's angle from its rail's direction about
    /// t_i, positive when the link leans inward, towards the mechanism's axis.
    pub revolute_min_deg: Option<f64>,
    pub revolute_max_deg: Option<f64>,
}

impl JointLimits {
    /// Whether the file sets any limit (an axis alone limits nothing).
    pub fn is_none(&self) -> bool {
        self.spherical_max_deg.is_none()
            && self.revolute_min_deg.is_none()
            && self.revolute_max_deg.is_none()
    }
}

/// Each leg's housing axis in its platform frame (x along u_i, y along t_i, z the normal), as
/// [`JointAngles::at`] takes them: the mechanism's `spherical_axis`, else the link's direction
/// at the home pose. Computed once for a sweep or a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Housings(pub [Vector3<f64>; 3]);

impl Housings {
    pub fn of(mech: &Mechanism) -> Self {
        if let Some(axis) = mech.joints.spherical_axis {
            return Self([axis; 3]);
        }
        let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        let Ok(k) = Kinematics::at(mech, home) else {
            // A home out of reach (a design still being edited): the platform's normal.
            return Self([Vector3::z(); 3]);
        };
        Self(std::array::from_fn(|i| {
            let axes = &mech.legs()[i];
            let l = k.legs[i].link_m.normalize();
            // In the leg's platform frame at home (the platform's frame is the base's there,
            // but for the rotation T of the home pose, which is the identity at zero tilt).
            let t = &k.platform.world_from_platform;
            let local = t.tr_mul(&l);
            Vector3::new(
                local.dot(&axes.radial),
                local.dot(&axes.tangential),
                local.z,
            )
        }))
    }
}

/// The joints' angles at one pose (degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointAngles {
    /// The angle between each link (from its revolute to its spherical joint) and its ball
    /// joint's housing axis: 0 to 180.
    pub spherical_deg: [f64; 3],
    /// Each link's angle from its rail, positive leaning inward: −180 to 180.
    pub revolute_deg: [f64; 3],
}

impl JointAngles {
    /// The angles at the pose `kin` is of.
    pub fn at(mech: &Mechanism, kin: &Kinematics, housings: &Housings) -> Self {
        Self::placed(mech, &Placement::of(kin), housings)
    }

    /// The angles with the parts where `placed` has them (a map's cell: [`Placement::at`]).
    pub fn placed(mech: &Mechanism, placed: &Placement, housings: &Housings) -> Self {
        let t = &placed.world_from_platform;
        let spherical_deg = std::array::from_fn(|i| {
            let axes = &mech.legs()[i];
            let h = housings.0[i];
            let local = axes.radial * h.x + axes.tangential * h.y + Vector3::z() * h.z;
            let axis = t * local;
            let l = &placed.legs[i].link_m;
            // atan2 of the cross and dot products: accurate near 0 and 180°, where acos is not.
            l.cross(&axis).norm().atan2(l.dot(&axis)).to_degrees()
        });
        let revolute_deg =
            std::array::from_fn(|i| -placed.legs[i].link_angle_rad(&mech.legs()[i]).to_degrees());
        Self {
            spherical_deg,
            revolute_deg,
        }
    }

    /// Whether some joint is beyond its range at `placed`: the verdict of
    /// [`JointAngles::placed`]'s [`JointAngles::violations`] being non-empty, without the
    /// angles where the cosines decide it beyond rounding (`cosines`, made once from `limits`;
    /// a map's cell asks only this). Where a cosine lies within 1e-9 of a limit's, the angle
    /// decides, as it does for the full route.
    pub fn any_broken(
        mech: &Mechanism,
        placed: &Placement,
        housings: &Housings,
        limits: &JointLimits,
        cosines: &LimitCosines,
    ) -> bool {
        const BAND: f64 = 1e-9;
        let t = &placed.world_from_platform;
        let exact = || {
            !Self::placed(mech, placed, housings)
                .violations(limits)
                .is_empty()
        };
        if limits.spherical_max_deg.is_some() && cosines.cone_cos.is_none() {
            return exact();
        }
        for i in 0..3 {
            let axes = &mech.legs()[i];
            let leg = &placed.legs[i];
            let l = &leg.link_m;
            if let Some(cone) = cosines.cone_cos {
                let h = housings.0[i];
                let axis = t * (axes.radial * h.x + axes.tangential * h.y + Vector3::z() * h.z);
                let c = l.dot(&axis) / (l.norm() * axis.norm());
                if c < cone - BAND {
                    return true;
                }
                if c.is_nan() || c <= cone + BAND {
                    return exact();
                }
            }
            if let Some([lo, hi]) = cosines.wedge {
                // The link's direction in the leg's plane, (cos, sin) of its angle: along the
                // rail and towards the axis (the revolute angle's sense).
                let e = &leg.rail_direction;
                let normal = axes.radial * e.z - Vector3::z() * axes.radial.dot(e);
                let len = l.norm();
                let (x, y) = (e.dot(l) / len, -normal.dot(l) / len);
                // Within the wedge (under 180°) from lo counter-clockwise to hi: left of lo's
                // direction and right of hi's.
                let after_lo = lo.0 * y - lo.1 * x;
                let before_hi = x * hi.1 - y * hi.0;
                if after_lo < -BAND || before_hi < -BAND {
                    return true;
                }
                if after_lo.is_nan() || after_lo <= BAND || before_hi <= BAND {
                    return exact();
                }
            } else if limits.revolute_min_deg.is_some() || limits.revolute_max_deg.is_some() {
                return exact();
            }
        }
        false
    }

    /// Every limit these angles break, leg by leg (spherical before revolute).
    pub fn violations(&self, limits: &JointLimits) -> Vec<JointViolation> {
        let mut out = Vec::new();
        for leg in 0..3 {
            if let Some(max) = limits.spherical_max_deg
                && self.spherical_deg[leg] > max
            {
                out.push(JointViolation::Spherical {
                    leg,
                    angle_deg: self.spherical_deg[leg],
                    limit_deg: max,
                });
            }
        }
        for leg in 0..3 {
            let a = self.revolute_deg[leg];
            let below = limits.revolute_min_deg.filter(|lo| a < *lo);
            let above = limits.revolute_max_deg.filter(|hi| a > *hi);
            if let Some(limit_deg) = below.or(above) {
                out.push(JointViolation::Revolute {
                    leg,
                    angle_deg: a,
                    limit_deg,
                });
            }
        }
        out
    }
}

/// The joints' limits as the cosines [`JointAngles::any_broken`] compares with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LimitCosines {
    /// cos of the ball joints' cone half-angle.
    cone_cos: Option<f64>,
    /// (cos, sin) of the revolute range's ends, where both are set, −180° < min < max < 180°
    /// and the range is under 180° (else the angles decide).
    wedge: Option<[(f64, f64); 2]>,
}

impl LimitCosines {
    pub fn of(limits: &JointLimits) -> Self {
        let cone_cos = limits
            .spherical_max_deg
            .filter(|c| *c > 0.0 && *c < 180.0)
            .map(|c| c.to_radians().cos());
        let wedge = match (limits.revolute_min_deg, limits.revolute_max_deg) {
            (Some(lo), Some(hi)) if -180.0 < lo && lo < hi && hi < 180.0 && hi - lo < 180.0 => {
                let at = |deg: f64| {
                    let (s, c) = deg.to_radians().sin_cos();
                    (c, s)
                };
                Some([at(lo), at(hi)])
            }
            _ => None,
        };
        Self { cone_cos, wedge }
    }
}

/// A joint beyond its limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointViolation {
    /// Leg `leg`'s (0-based) ball joint turned `angle_deg` from its housing axis, beyond its
    /// cone's `limit_deg`.
    Spherical {
        leg: usize,
        angle_deg: f64,
        limit_deg: f64,
    },
    /// Leg `leg`'s revolute joint at `angle_deg`, beyond the end `limit_deg` of its range.
    Revolute {
        leg: usize,
        angle_deg: f64,
        limit_deg: f64,
    },
}

impl JointViolation {
    /// Its name in `limited_by` columns: `spherical1`, `revolute3`.
    pub fn name(&self) -> String {
        match self {
            JointViolation::Spherical { leg, .. } => format!("spherical{}", leg + 1),
            JointViolation::Revolute { leg, .. } => format!("revolute{}", leg + 1),
        }
    }
}

impl std::fmt::Display for JointViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JointViolation::Spherical {
                leg,
                angle_deg,
                limit_deg,
            } => write!(
                f,
                "leg {}'s spherical joint at {angle_deg:.1}°, beyond its {limit_deg}° cone",
                leg + 1
            ),
            JointViolation::Revolute {
                leg,
                angle_deg,
                limit_deg,
            } => write!(
                f,
                "leg {}'s revolute joint at {angle_deg:.1}°, beyond its end at {limit_deg}°",
                leg + 1
            ),
        }
    }
}
