//! What a workspace map shows of each (α, β) cell of a sweep ([`crate::sweep::analyse_tilts`]):
//! the cell's class with the largest ICI where it is meaningful, the largest κ_ij, the index of
//! a coarser grid's cell under a finer one's, and the percentile a map's colour scale saturates
//! at. The window's map and A/B panes, the plots and the HTML page draw from these; the colours
//! are the renderer's (`prsviz_render::palette`).

use crate::model::{Kinematics, Mechanism, Placement, Pose, PoseClass, RailEnds, RealLimits};
use crate::sweep::TiltCell;

/// What one cell of a map is: the model's class ([`PoseClass`]), with the largest ICI where it
/// is meaningful.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellClass {
    /// Why the ICI is not meaningful here (never [`PoseClass::Usable`]).
    Invalid(PoseClass),
    /// The ICI is meaningful: the largest of the three.
    Valid(f64),
}

impl CellClass {
    /// Classifies a cell by the model's one rule ([`PoseClass`]). With inclined rails the cell
    /// is at one z and a slider off its rail's ends makes it unreachable; with vertical rails
    /// the map holds for any z, so rail ends do not apply ([`RailEnds::Ignored`]).
    pub fn of(cell: &TiltCell, mech: &Mechanism) -> Self {
        Self::of_real(cell, mech, None)
    }

    /// As [`CellClass::of`], with a built machine's limits (`real`, made once for the map from
    /// the mechanism: [`RealLimits::of`]): a cell whose joints are beyond their ranges, or
    /// whose drives hold more than their force, is of those classes by [`PoseClass`]'s order.
    /// With vertical rails the joints' angles and the static forces do not depend on z, so the
    /// map still holds for any z, unless parts may meet (`[shapes]`): then, as with inclined
    /// rails, the cell is of its own z, rail ends checked ([`Mechanism::maps_hold_for_any_z`]).
    pub fn of_real(cell: &TiltCell, mech: &Mechanism, real: Option<&RealLimits>) -> Self {
        let mut class = if mech.maps_hold_for_any_z() {
            cell.class(mech, RailEnds::Ignored)
        } else {
            cell.class_at(mech, cell.result.z_m)
        };
        if let Some(real) = real
            && !matches!(class, PoseClass::Unreachable | PoseClass::OffRails)
        {
            let pose = Pose::new(cell.alpha_rad, cell.beta_rad, cell.result.z_m);
            if let Ok(placed) = Placement::at(mech, pose) {
                class = real.class(mech, &placed, class, || Kinematics::at(mech, pose).ok());
            }
        }
        match class {
            PoseClass::Usable => {
                let ici = cell.result.ici;
                CellClass::Valid(ici[0].max(ici[1]).max(ici[2]))
            }
            other => CellClass::Invalid(other),
        }
    }

    /// The largest ICI, where it is meaningful.
    pub fn ici(self) -> Option<f64> {
        match self {
            CellClass::Valid(ici) => Some(ici),
            CellClass::Invalid(_) => None,
        }
    }

    /// Whether the cell has a joint-space inertia M_g and a controllable pose: where κ and the
    /// crosstalk have values. They need no diagonal dominance (the ICI does), so a cell where
    /// some M_i ≤ 0, or J is near-singular, has them too.
    pub fn has_coupling(self) -> bool {
        matches!(
            self,
            CellClass::Valid(_)
                | CellClass::Invalid(PoseClass::NotDominant)
                | CellClass::Invalid(PoseClass::NearSingular)
        )
    }
}

/// The largest off-diagonal κ_ij = |M_g(i,j)| / M_g(j,j) of a cell's M_g, given as its upper
/// triangle `[m11, m12, m13, m22, m23, m33]` (as [`crate::model::batch::TiltResult`] holds it).
pub fn largest_kappa(joint_mass_kg: &[f64; 6]) -> f64 {
    let m = joint_mass_kg;
    let full = nalgebra::Matrix3::new(m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5]);
    crate::crosstalk::map::off_diagonal(&crate::crosstalk::kappa(&full)).fold(0.0, f64::max)
}

/// The index, on an axis of `coarse` points, nearest to index `fine` of an axis of `fine_count`
/// points over the same span (both axes include both ends): how a finer map reads a coarser
/// one's cell (the window's 2° crosstalk map under its 1° ICI map).
pub fn nearest_index(fine: usize, fine_count: usize, coarse: usize) -> usize {
    if fine_count < 2 || coarse < 2 {
        return 0;
    }
    let at = fine as f64 * (coarse - 1) as f64 / (fine_count - 1) as f64;
    (at.round() as usize).min(coarse - 1)
}

/// The `fraction` percentile of `values` by the nearest rank (the smallest value that at least
/// that fraction of the values do not exceed); `None` when there are none. NaNs are left out.
/// A map's colours saturate at its 95th percentile, so that the few cells by a singularity
/// (where the ICI, the crosstalk and the A/B difference run up without bound) do not wash the
/// rest out.
pub fn percentile(values: impl IntoIterator<Item = f64>, fraction: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let rank = (fraction.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize;
    Some(v[rank.clamp(1, v.len()) - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{AnalysisOptions, LegLimit, Pose, PoseError, StaticAnalysis};
    use crate::sweep::{Axis, analyse_tilts};

    /// A sweep's cell class is the pose's own analysis: usable cells carry the largest ICI of
    /// `StaticAnalysis` at that pose, and κ is that of its M_g.
    #[test]
    fn a_cell_is_classified_as_its_pose_is_analysed() {
        let mech = Mechanism::paper();
        let axis = Axis {
            start: -0.9,
            stop: 0.9,
            count: 13,
        };
        let z = mech.geometry.home_z_m;
        let cells = analyse_tilts(&mech, &axis, &axis, z, &AnalysisOptions::default());
        let mut classes = [0usize; 2];
        for cell in &cells {
            let pose = Pose::new(cell.alpha_rad, cell.beta_rad, z);
            let class = CellClass::of(cell, &mech);
            match StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()) {
                Ok(a)
                    if PoseClass::of(
                        &mech,
                        &AnalysisOptions::default(),
                        true,
                        RailEnds::Ignored,
                        a.coupling.det_j,
                        a.coupling.dominance_kg,
                    )
                    .is_usable() =>
                {
                    let ici = a.coupling.ici.iter().copied().fold(0.0, f64::max);
                    let got = class.ici().expect("a usable cell");
                    assert!((got - ici).abs() < 1e-12, "{pose:?}: {got} vs {ici}");
                    let k = largest_kappa(&cell.result.joint_mass_kg);
                    let want = crate::crosstalk::map::off_diagonal(&crate::crosstalk::kappa(
                        &a.joint_mass,
                    ))
                    .fold(0.0, f64::max);
                    assert!((k - want).abs() < 1e-12, "{pose:?}: κ {k} vs {want}");
                    assert!(class.has_coupling());
                    classes[0] += 1;
                }
                _ => {
                    assert!(class.ici().is_none(), "{pose:?}: {class:?}");
                    classes[1] += 1;
                }
            }
        }
        // Both kinds occur over ±52°.
        assert!(classes[0] > 0 && classes[1] > 0, "{classes:?}");
    }

    /// A built machine's map classes (the lazy route, from the cell's parts' places) are the
    /// full route's: each pose's kinematics and static analysis, every limit it breaks
    /// ([`RealLimits::at`]) and [`PoseClass::with_limits`]; with joints, parts and a drive
    /// force small enough to bind, every class occurs.
    #[test]
    fn a_built_machines_cells_are_classified_as_their_poses_limits() {
        let mut weak = Mechanism::preset("paper-built").unwrap();
        weak.drives.force_max_n = Some(0.4);
        // Thick links and no joint limits: parts meet before a joint binds.
        let mut thick = Mechanism::preset("paper-built").unwrap();
        thick.joints = Default::default();
        thick.shapes.as_mut().unwrap().link_radius_m = Some(0.004);
        let options = AnalysisOptions::default();
        let axis = Axis {
            start: -0.9,
            stop: 0.9,
            count: 37,
        };
        let mut seen = std::collections::BTreeSet::new();
        for mech in [weak, thick] {
            let real = RealLimits::of(&mech).unwrap();
            let z = mech.geometry.home_z_m;
            let cells = analyse_tilts(&mech, &axis, &axis, z, &options);
            for cell in &cells {
                let pose = Pose::new(cell.alpha_rad, cell.beta_rad, z);
                let got = CellClass::of_real(cell, &mech, Some(&real));
                let want = match StaticAnalysis::at(&mech, pose, &options) {
                    Ok(a) => {
                        // With [shapes] a cell is of its own z, its rail ends checked (a pose
                        // the kinematics solve is on its rails).
                        let rails = RailEnds::Checked { on_rails: true };
                        let class = PoseClass::of(
                            &mech,
                            &options,
                            true,
                            rails,
                            a.coupling.det_j,
                            a.coupling.dominance_kg,
                        );
                        let limits = real.at(&mech, &a.kinematics, Some(&a.joint_gravity));
                        class.with_limits(&limits)
                    }
                    // Every leg reaches but a slider is beyond its rail's end: off the rails.
                    Err(crate::model::AnalysisError::Pose(PoseError::Unreachable { legs }))
                        if legs
                            .iter()
                            .flatten()
                            .all(|l| !matches!(l, LegLimit::OutOfReach { .. })) =>
                    {
                        PoseClass::OffRails
                    }
                    Err(_) => PoseClass::Unreachable,
                };
                match got {
                    CellClass::Valid(_) => assert_eq!(want, PoseClass::Usable, "{pose:?}"),
                    CellClass::Invalid(c) => assert_eq!(c, want, "{pose:?}"),
                }
                seen.insert(format!("{want:?}"));
            }
        }
        for class in ["Usable", "JointLimit", "Interference", "DriveForce"] {
            assert!(seen.contains(class), "{class} never occurs: {seen:?}");
        }
    }

    #[test]
    fn nearest_index_maps_ends_to_ends_and_rounds_between() {
        // 121 one-degree cells over a 61-cell, two-degree grid.
        assert_eq!(nearest_index(0, 121, 61), 0);
        assert_eq!(nearest_index(120, 121, 61), 60);
        assert_eq!(nearest_index(60, 121, 61), 30);
        assert_eq!(nearest_index(3, 121, 61), 2); // 1.5 rounds away from zero
        assert_eq!(nearest_index(5, 1, 61), 0);
    }

    #[test]
    fn percentile_is_the_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(v.iter().copied(), 0.95), Some(95.0));
        assert_eq!(percentile(v.iter().copied(), 1.0), Some(100.0));
        assert_eq!(percentile(v.iter().copied(), 0.0), Some(1.0));
        assert_eq!(percentile([3.0, f64::NAN, 1.0, 2.0], 0.5), Some(2.0));
        assert_eq!(percentile([], 0.95), None);
        assert_eq!(percentile([7.0], 0.95), Some(7.0));
    }
}
