//! What limits a built machine at a pose beyond the legs' reach, the rails' ends and the
//! singularity of J (docs/real-machine.md): the ranges of its passive joints (a mechanism file's
//! `[joints]`), its parts that meet (`[shapes]`: [`super::interference`]) and the force of its
//! drives (`[drives] force_max_n`, against the static force each slider holds there,
//! G_g = J⁻ᵀ G). A mechanism without such fields has no limits: nothing is checked and nothing
//! changes (the paper's figures stay as they are).
//!
//! Every limit a pose breaks is reported, not only the first; the one that binds (the
//! `limited_by` of the sweep's and `pose`'s output) is the first by kind, joints, then parts
//! that meet, then drives (a pose the parts cannot take before one the drives cannot hold), and
//! within a kind the one beyond its limit by the most (degrees for joints, metres for
//! clearances, a multiple of the limit for forces).

use nalgebra::Vector3;

use super::interference::{Clearance, FixedSolids, Pair, Solids};
use super::joints::{Housings, JointAngles, JointLimits, JointViolation, LimitCosines};
use super::kinematics::{Kinematics, Placement};
use super::mechanism::Mechanism;
use super::shapes::Shapes;

/// One limit a pose breaks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limit {
    /// A passive joint beyond its range.
    Joint(JointViolation),
    /// Two parts closer than the clearance allowed (`allowed_m`, the file's
    /// `shapes.clearance_m`): `distance_m` apart, negative by their depth where they overlap.
    Interference {
        pair: Pair,
        distance_m: f64,
        allowed_m: f64,
    },
    /// Leg `leg`'s (0-based) drive holds `force_n` at rest here, beyond its `limit_n`.
    Force {
        leg: usize,
        force_n: f64,
        limit_n: f64,
    },
}

/// Every name a `limited_by` column can hold for a joint or a drive (the others are the
/// interfering pairs' names, [`super::interference::PAIR_NAMES`]).
pub const LIMIT_NAMES: [&str; 9] = [
    "spherical1",
    "spherical2",
    "spherical3",
    "revolute1",
    "revolute2",
    "revolute3",
    "force1",
    "force2",
    "force3",
];

impl Limit {
    /// Its name in `limited_by` columns: `spherical2`, `revolute1`, `force3` (one of
    /// [`LIMIT_NAMES`]), `interference:link1-platform` (one of
    /// [`super::interference::PAIR_NAMES`]).
    pub fn name(&self) -> &'static str {
        let (kind, leg) = match *self {
            Limit::Joint(JointViolation::Spherical { leg, .. }) => (0, leg),
            Limit::Joint(JointViolation::Revolute { leg, .. }) => (1, leg),
            Limit::Force { leg, .. } => (2, leg),
            Limit::Interference { pair, .. } => return pair.limit_name(),
        };
        LIMIT_NAMES[3 * kind + leg.min(2)]
    }

    /// Whether it is a joint's (the parts cannot take the pose) rather than a drive's.
    pub fn is_joint(&self) -> bool {
        matches!(self, Limit::Joint(_))
    }

    /// Whether it is two parts that meet.
    pub fn is_interference(&self) -> bool {
        matches!(self, Limit::Interference { .. })
    }

    /// Its kind's rank in the order limits bind: joints, parts that meet, drives.
    fn rank(&self) -> u8 {
        match self {
            Limit::Joint(_) => 0,
            Limit::Interference { .. } => 1,
            Limit::Force { .. } => 2,
        }
    }

    /// How far beyond its limit it is, in its own measure: degrees for a joint, metres for a
    /// clearance, the force over the limit for a drive (compared only within a kind).
    pub fn excess(&self) -> f64 {
        match *self {
            Limit::Interference {
                distance_m,
                allowed_m,
                ..
            } => allowed_m - distance_m,
            Limit::Joint(
                JointViolation::Spherical {
                    angle_deg,
                    limit_deg,
                    ..
                }
                | JointViolation::Revolute {
                    angle_deg,
                    limit_deg,
                    ..
                },
            ) => (angle_deg - limit_deg).abs(),
            Limit::Force {
                force_n, limit_n, ..
            } => force_n.abs() / limit_n,
        }
    }
}

impl Limit {
    /// Where a move stopped, when this is what lies just beyond: "leg 2's spherical joint at
    /// its 30° cone", "link 1 meets the platform".
    pub fn stop(&self) -> String {
        let n = |x: f64| crate::human::Num(x);
        match *self {
            Limit::Joint(JointViolation::Spherical { leg, limit_deg, .. }) => format!(
                "leg {}'s spherical joint at its {}° cone",
                leg + 1,
                n(limit_deg)
            ),
            Limit::Joint(JointViolation::Revolute { leg, limit_deg, .. }) => format!(
                "leg {}'s revolute joint at its end at {}°",
                leg + 1,
                n(limit_deg)
            ),
            Limit::Force { leg, limit_n, .. } => {
                format!("leg {}'s drive at its {} N", leg + 1, n(limit_n))
            }
            Limit::Interference { pair, .. } => {
                let (a, b) = pair.parts();
                format!("{a} meets {b}")
            }
        }
    }
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Limit::Joint(j) => j.fmt(f),
            Limit::Interference {
                pair,
                distance_m,
                allowed_m,
            } => {
                let (a, b) = pair.parts();
                let mm = |x: f64| crate::human::Num(1e3 * x);
                if *distance_m < 0.0 {
                    write!(f, "{a} and {b} overlap by {} mm", mm(-distance_m))
                } else {
                    write!(
                        f,
                        "{a} and {b} are {} mm apart, closer than the {} mm allowed",
                        mm(*distance_m),
                        mm(*allowed_m)
                    )
                }
            }
            Limit::Force {
                leg,
                force_n,
                limit_n,
            } => write!(
                f,
                "leg {}'s drive holds {} N here, beyond its {} N",
                leg + 1,
                crate::human::Num(force_n.abs()),
                crate::human::Num(*limit_n)
            ),
        }
    }
}

/// A mechanism's limits, made once for a sweep, a map or a run (the housings' axes are
/// computed at the home pose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealLimits {
    joints: JointLimits,
    /// The joints' limits as a map's fast check compares with them.
    cosines: LimitCosines,
    force_max_n: Option<f64>,
    housings: Housings,
    /// The parts' sizes and fixed solids where the file has `[shapes]` (then parts that meet
    /// are checked).
    solids: Option<FixedSolids>,
}

/// The joints' angles at a pose, its smallest clearance and every limit it breaks.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseLimits {
    pub angles: JointAngles,
    /// The smallest clearance between parts not joined, where the file has `[shapes]`.
    pub clearance: Option<Clearance>,
    /// Every limit broken: joints (leg by leg, spherical before revolute), then parts that
    /// meet (in pair order), then drives.
    pub violations: Vec<Limit>,
}

impl RealLimits {
    /// The limits `mech`'s file sets; `None` when it sets none (a `[joints]` with only an axis
    /// limits nothing; speed and acceleration limits bound motions, not poses: `check` and the
    /// simulation take them).
    pub fn of(mech: &Mechanism) -> Option<Self> {
        Self::apply_to(mech).then(|| Self {
            joints: mech.joints,
            cosines: LimitCosines::of(&mech.joints),
            force_max_n: mech.drives.force_max_n,
            housings: Housings::of(mech),
            solids: mech
                .shapes
                .map(|_| FixedSolids::of(mech, &Shapes::of(mech))),
        })
    }

    /// Whether `mech` has limits that bound a pose ([`RealLimits::of`] is `Some`), without
    /// making them (no housing axes computed): for the front ends' "are there limits" checks.
    pub fn apply_to(mech: &Mechanism) -> bool {
        !mech.joints.is_none() || mech.drives.force_max_n.is_some() || mech.shapes.is_some()
    }

    /// The angles at the pose `kin` is of, and what it breaks; `static_forces_n` (G_g, the
    /// force each drive holds at rest) where the pose has them (J regular).
    pub fn at(
        &self,
        mech: &Mechanism,
        kin: &Kinematics,
        static_forces_n: Option<&Vector3<f64>>,
    ) -> PoseLimits {
        let angles = JointAngles::at(mech, kin, &self.housings);
        let mut violations: Vec<Limit> = angles
            .violations(&self.joints)
            .into_iter()
            .map(Limit::Joint)
            .collect();
        let clearance = self.solids.as_ref().map(|fixed| {
            let shapes = fixed.shapes();
            let found = Solids::placed_in(fixed, &Placement::of(kin)).check();
            violations.extend(found.violations.iter().map(|c| Limit::Interference {
                pair: c.pair,
                distance_m: c.distance_m,
                allowed_m: shapes.clearance_m,
            }));
            found.smallest
        });
        if let (Some(limit_n), Some(f)) = (self.force_max_n, static_forces_n) {
            for leg in 0..3 {
                if f[leg].abs() > limit_n {
                    violations.push(Limit::Force {
                        leg,
                        force_n: f[leg],
                        limit_n,
                    });
                }
            }
        }
        PoseLimits {
            angles,
            clearance,
            violations,
        }
    }

    /// The angles and the limits broken at the pose `kin` is of, the static forces computed
    /// here where a drive's force is limited ([`static_forces_n`]; a sweep or a map calls this).
    pub fn at_pose(&self, mech: &Mechanism, kin: &Kinematics) -> PoseLimits {
        let forces = self.force_max_n.and_then(|_| static_forces_n(mech, kin));
        self.at(mech, kin, forces.as_ref())
    }

    /// `class` (the pose's class without limits) with the limits, as
    /// [`super::PoseClass::with_limits`] gives it from [`RealLimits::at_pose`], computing only
    /// what decides it, from the parts' places (`placed`, [`Placement::at`]): the pose's
    /// kinematics (`kinematics`, called at most once) only where a drive's force may decide,
    /// for the static forces; they are left out where a joint already binds, parts meet or the
    /// pose is near or beyond the singularity. A map classifies every cell this way.
    pub fn class(
        &self,
        mech: &Mechanism,
        placed: &Placement,
        class: super::PoseClass,
        kinematics: impl FnOnce() -> Option<Kinematics>,
    ) -> super::PoseClass {
        use super::PoseClass;
        if matches!(class, PoseClass::Unreachable | PoseClass::OffRails) {
            return class;
        }
        if JointAngles::any_broken(mech, placed, &self.housings, &self.joints, &self.cosines) {
            return PoseClass::JointLimit;
        }
        if self
            .solids
            .as_ref()
            .is_some_and(|fixed| Solids::placed_in(fixed, placed).interferes())
        {
            return PoseClass::Interference;
        }
        if matches!(
            class,
            PoseClass::BeyondSingularity | PoseClass::NearSingular
        ) {
            return class;
        }
        let force = self.force_max_n.is_some_and(|limit| {
            kinematics()
                .and_then(|kin| static_forces_n(mech, &kin))
                .is_some_and(|f| f.iter().any(|x| x.abs() > limit))
        });
        if force { PoseClass::DriveForce } else { class }
    }

    /// The passive joints' ranges.
    pub fn joints(&self) -> &JointLimits {
        &self.joints
    }

    /// The drives' force limit (N).
    pub fn force_max_n(&self) -> Option<f64> {
        self.force_max_n
    }

    /// The parts' sizes, where parts that meet are checked (the file has `[shapes]`).
    pub fn shapes(&self) -> Option<&Shapes> {
        self.solids.as_ref().map(FixedSolids::shapes)
    }
}

/// The force each drive holds at rest at the pose `kin` is of, G_g = J⁻ᵀ G (N), without the
/// mass matrix a [`super::StaticAnalysis`] also computes (the same numbers as its
/// `joint_gravity`, to the bit); `None` where J is singular.
pub fn static_forces_n(mech: &Mechanism, kin: &Kinematics) -> Option<Vector3<f64>> {
    super::invert_jacobian(&kin.jacobian)
        .map(|inv| inv.tr_mul(&super::dynamics::gravity_vector(mech, kin)))
}

impl PoseLimits {
    /// The limit that binds: the first kind broken (joints, then parts that meet, then
    /// drives), and within it the one beyond its limit by the most (the first in leg or pair
    /// order among those within rounding, 1e-9, of each other: a symmetric pose names its lower
    /// leg); `None` where the pose is free.
    pub fn binding(&self) -> Option<&Limit> {
        let rank = self.violations.iter().map(Limit::rank).min()?;
        let mut best: Option<&Limit> = None;
        for l in self.violations.iter().filter(|l| l.rank() == rank) {
            if best.is_none_or(|b| l.excess() > b.excess() + 1e-9) {
                best = Some(l);
            }
        }
        best
    }

    /// The binding limit's name, empty where the pose is free (the `limited_by` column).
    pub fn limited_by(&self) -> &'static str {
        self.binding().map_or("", Limit::name)
    }

    /// Whether some joint is beyond its range.
    pub fn joint_broken(&self) -> bool {
        self.violations.iter().any(Limit::is_joint)
    }

    /// Whether two parts meet.
    pub fn interference(&self) -> bool {
        self.violations.iter().any(Limit::is_interference)
    }

    /// Whether the machine cannot take the pose: a joint beyond its range or parts that meet
    /// (a drive beyond its force leaves the pose one the machine can take).
    pub fn blocked(&self) -> bool {
        self.joint_broken() || self.interference()
    }

    /// Whether some drive is beyond its force.
    pub fn force_broken(&self) -> bool {
        self.violations
            .iter()
            .any(|l| matches!(l, Limit::Force { .. }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn force(leg: usize, force_n: f64) -> Limit {
        Limit::Force {
            leg,
            force_n,
            limit_n: 5.0,
        }
    }

    fn spherical(leg: usize, angle_deg: f64) -> Limit {
        Limit::Joint(JointViolation::Spherical {
            leg,
            angle_deg,
            limit_deg: 30.0,
        })
    }

    fn limits(violations: Vec<Limit>) -> PoseLimits {
        PoseLimits {
            angles: JointAngles {
                spherical_deg: [0.0; 3],
                revolute_deg: [0.0; 3],
            },
            clearance: None,
            violations,
        }
    }

    /// Joints bind before drives whatever the excess; within a kind the largest excess binds.
    #[test]
    fn the_binding_limit_is_the_first_kind_and_the_largest_excess() {
        assert_eq!(limits(vec![]).limited_by(), "");
        let l = limits(vec![
            spherical(0, 31.0),
            spherical(2, 34.0),
            force(1, -50.0),
        ]);
        assert_eq!(l.limited_by(), "spherical3");
        assert!(l.joint_broken() && l.force_broken());
        let l = limits(vec![force(0, 6.0), force(2, -7.5)]);
        assert_eq!(l.limited_by(), "force3");
        assert!(!l.joint_broken());
        let revolute = Limit::Joint(JointViolation::Revolute {
            leg: 1,
            angle_deg: -14.0,
            limit_deg: -10.0,
        });
        assert_eq!(
            limits(vec![spherical(0, 31.0), revolute]).limited_by(),
            "revolute2"
        );
        // Equal to rounding: the lower leg.
        let tie = limits(vec![
            spherical(1, 31.586398594272),
            spherical(2, 31.586398594272058),
        ]);
        assert_eq!(tie.limited_by(), "spherical2");
        assert_eq!(
            force(2, -7.5).to_string(),
            "leg 3's drive holds 7.5 N here, beyond its 5 N"
        );
    }

    /// The names are the joints' own (`JointViolation::name`), leg by leg.
    #[test]
    fn names_follow_the_legs() {
        for leg in 0..3 {
            let s = spherical(leg, 40.0);
            let Limit::Joint(j) = s else { unreachable!() };
            assert_eq!(s.name(), j.name());
            assert_eq!(force(leg, 9.0).name(), format!("force{}", leg + 1));
        }
    }

    /// The static forces without the mass matrix are the static analysis's, to the bit.
    #[test]
    fn static_forces_are_the_analysis_joint_gravity() {
        use crate::model::{Pose, StaticAnalysis};
        for mech in [
            Mechanism::paper(),
            Mechanism::preset("paper-rails-75deg").unwrap(),
        ] {
            for (a, b) in [(0.0, 0.0), (0.2, -0.1), (-0.3, 0.25)] {
                let pose = Pose::new(a, b, mech.geometry.home_z_m);
                let s = StaticAnalysis::at(&mech, pose, &Default::default()).unwrap();
                let f = static_forces_n(&mech, &s.kinematics).unwrap();
                assert_eq!(f, s.joint_gravity, "{} at {pose:?}", mech.name);
            }
        }
    }

    /// The paper's mechanism sets no limit: nothing is checked.
    #[test]
    fn the_paper_has_no_limits() {
        assert!(RealLimits::of(&Mechanism::paper()).is_none());
    }
}
