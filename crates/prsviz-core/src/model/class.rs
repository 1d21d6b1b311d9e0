//! The one classification of a pose, or of a cell of a sweep or a map: whether the mechanism can
//! take it, and whether the inertia coupling index means anything there. The sweep, the design
//! indices, `check`, the window's map and plots, `reproduce` and the figures all classify through
//! [`PoseClass`], so a cell that one of them calls usable no other calls otherwise.

use super::coupling::{AnalysisOptions, is_beyond_singularity};
use super::mechanism::Mechanism;

/// What a pose is, its first failure in the order they matter (a pose that fails twice is
/// classed by the first): a leg that cannot reach, a slider off its rail, a passive joint
/// beyond its range, two parts that meet, J beyond its singularity, J near-singular, a drive beyond its force, some
/// M_i ≤ 0. So what the parts cannot take comes first, then what cannot be reached under
/// control, then what the drives cannot hold, then where the ICI means nothing. (The joint,
/// interference and drive classes come only from a mechanism whose file sets limits: [`PoseClass::with_limits`];
/// every limit broken is in [`super::limits::PoseLimits`].) Only [`PoseClass::Usable`] poses
/// have a meaningful ICI (the paper's eq. 35 and docs/corrections.md, "Quantities").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PoseClass {
    /// Some leg cannot reach the platform, or J is not invertible: nothing beyond the
    /// kinematics can be computed.
    Unreachable,
    /// Every leg reaches, but a slider lies beyond an end of its rail.
    OffRails,
    /// A spherical or revolute joint beyond the range its mechanism file sets.
    JointLimit,
    /// Two parts that are not joined closer than the clearance the file's `[shapes]` allows.
    Interference,
    /// det J has the opposite sign to its value at home: a singularity of J lies between, which
    /// the mechanism cannot cross under control.
    BeyondSingularity,
    /// |det J| below the mechanism's threshold ([`AnalysisOptions::singular_threshold_m2`]).
    NearSingular,
    /// A drive holds more force at rest here than its `force_max_n`.
    DriveForce,
    /// Some M_i ≤ 0: M_g is not diagonally dominant.
    NotDominant,
    /// Reachable, on the rails, J regular on home's side of its singularity, every M_i > 0.
    Usable,
}

/// Whether the rail ends are part of the question: a sweep or a design region asks at a z; a
/// map of tilt alone with vertical rails holds for every z, where each slider only shifts
/// along its rail, so its rail ends are not (the map says so in its caption).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RailEnds {
    /// The sliders must lie within their rails' ends (the verdict given).
    Checked { on_rails: bool },
    /// The pose stands for every z: rail ends do not apply.
    Ignored,
}

impl PoseClass {
    /// Classifies a pose whose legs reach (`reaches`; with `regular`, J invertible) from its
    /// det J (m²) and M_i (kg), with the mechanism's own near-singular threshold.
    pub fn of(
        mech: &Mechanism,
        options: &AnalysisOptions,
        reaches: bool,
        rails: RailEnds,
        det_j_m2: f64,
        dominance_kg: [f64; 3],
    ) -> Self {
        Self::from_conditions(
            reaches && det_j_m2.is_finite(),
            rails,
            is_beyond_singularity(det_j_m2, mech),
            options.is_near_singular(det_j_m2, mech),
            dominance_kg,
        )
    }

    /// Classifies from the conditions already computed (by [`Self::of`]'s rules: the kernels
    /// of the sweep and of [`super::Coupling`] compute them once per pose).
    pub fn from_conditions(
        reaches: bool,
        rails: RailEnds,
        beyond_singularity: bool,
        near_singular: bool,
        dominance_kg: [f64; 3],
    ) -> Self {
        if !reaches {
            Self::Unreachable
        } else if rails == (RailEnds::Checked { on_rails: false }) {
            Self::OffRails
        } else if beyond_singularity {
            Self::BeyondSingularity
        } else if near_singular {
            Self::NearSingular
        } else if !dominance_kg.iter().all(|m| *m > 0.0) {
            Self::NotDominant
        } else {
            Self::Usable
        }
    }

    /// Whether the ICI is meaningful here.
    pub fn is_usable(self) -> bool {
        self == Self::Usable
    }

    /// The class once the mechanism's limits are known (`limits`, at this pose), by the
    /// order above: a joint beyond its range outranks the singularity's classes, a drive
    /// beyond its force only the dominance's and usable.
    pub fn with_limits(self, limits: &super::limits::PoseLimits) -> Self {
        match self {
            Self::Unreachable | Self::OffRails => self,
            _ if limits.joint_broken() => Self::JointLimit,
            _ if limits.interference() => Self::Interference,
            Self::BeyondSingularity | Self::NearSingular => self,
            _ if limits.force_broken() => Self::DriveForce,
            _ => self,
        }
    }

    /// Whether a built machine can stand here: every leg reaches on its rails, no joint is
    /// beyond its range and no two parts meet (the sweep's `reachable`).
    pub fn is_reachable(self) -> bool {
        !matches!(
            self,
            Self::Unreachable | Self::OffRails | Self::JointLimit | Self::Interference
        )
    }
}

impl AnalysisOptions {
    /// The |det J| below which J counts as near-singular for `mech`: `min_det_ratio` of its
    /// value at home (m²).
    pub fn singular_threshold_m2(&self, mech: &Mechanism) -> f64 {
        self.min_det_ratio * mech.home_det_j().abs()
    }

    /// Whether `det_j_m2` is near-singular for `mech`.
    pub fn is_near_singular(&self, det_j_m2: f64, mech: &Mechanism) -> bool {
        det_j_m2.abs() < self.singular_threshold_m2(mech)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(rails: RailEnds, det_scale: f64, m: [f64; 3]) -> PoseClass {
        let mech = Mechanism::paper();
        let o = AnalysisOptions::default();
        PoseClass::of(&mech, &o, true, rails, det_scale * mech.home_det_j(), m)
    }

    #[test]
    fn the_first_failure_classes_a_pose() {
        let on = RailEnds::Checked { on_rails: true };
        let off = RailEnds::Checked { on_rails: false };
        let ok = [1e-3; 3];
        let bad = [1e-3, -1e-3, 1e-3];
        assert_eq!(class(on, 1.0, ok), PoseClass::Usable);
        assert_eq!(class(RailEnds::Ignored, 1.0, ok), PoseClass::Usable);
        assert_eq!(class(on, 1.0, bad), PoseClass::NotDominant);
        // M_i = 0 fails dominance (M_i > 0 is required), and so does a NaN.
        assert_eq!(class(on, 1.0, [0.0, 1.0, 1.0]), PoseClass::NotDominant);
        assert_eq!(class(on, 1.0, [f64::NAN, 1.0, 1.0]), PoseClass::NotDominant);
        // The threshold is 1e-3 of home's |det J|: just below it is near-singular, at it not.
        assert_eq!(class(on, 0.999e-3, bad), PoseClass::NearSingular);
        assert_eq!(class(on, 1.0001e-3, ok), PoseClass::Usable);
        assert_eq!(class(on, -0.5, bad), PoseClass::BeyondSingularity);
        assert_eq!(class(on, -1e-4, bad), PoseClass::BeyondSingularity);
        assert_eq!(class(off, -1.0, bad), PoseClass::OffRails);
        let mech = Mechanism::paper();
        let o = AnalysisOptions::default();
        assert_eq!(
            PoseClass::of(&mech, &o, false, off, 1.0, ok),
            PoseClass::Unreachable
        );
        assert_eq!(
            PoseClass::of(&mech, &o, true, on, f64::NAN, ok),
            PoseClass::Unreachable
        );
    }
}
