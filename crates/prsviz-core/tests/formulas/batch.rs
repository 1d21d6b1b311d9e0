//! The vectorised sweep kernel against the reference static analysis.

use nalgebra::Matrix3;
use proptest::prelude::*;
use prsviz_core::model::batch::{BatchConstants, LANES, TiltResult, analyse_block};
use prsviz_core::model::{
    AnalysisError, AnalysisOptions, Mechanism, Pose, PoseError, StaticAnalysis,
};

/// Same quantity, two operation orders: they agree to a few ulps of the larger terms. Near a
/// singularity M_g's entries grow like 1/det J and so does their rounding, hence relative.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-11 * b.abs().max(1e-3)
}

fn compare(mech: &Mechanism, alpha: f64, betas: &[f64]) {
    compare_at(mech, alpha, betas, 0.0);
}

/// cond(J), the 2-norm condition number of the Jacobian at the analysed pose: M_g's rounding,
/// relative to its largest entry, grows like ε·cond(J). (|det J| of home over |det J| was used
/// for it until a pose beyond the singularity, at det J = −8.8e-6 m² and 2.7e-3 of home's,
/// had cond(J) ≈ 3500 against that ratio's 367 and parted by 1.4e-12, just over the bound.)
fn cond_j(a: &StaticAnalysis) -> f64 {
    let sv = a.kinematics.jacobian.singular_values();
    (sv.max() / sv.min()).max(1.0)
}

/// Compares the kernel with the reference at (α, β_k, z); returns how many poses were
/// reachable (and so compared value by value).
fn compare_at(mech: &Mechanism, alpha: f64, betas: &[f64], z: f64) -> usize {
    let mut compared = 0;
    // The kernel leaves the rail ends to the sweep, which checks them per z; the reference
    // must ignore them too. (With vertical rails a sweep analyses each tilt once, at z = 0.)
    let mut mech = mech.clone();
    mech.geometry.rail_min_m = None;
    mech.geometry.rail_max_m = None;
    let mech = &mech;
    let opts = AnalysisOptions::default();
    let k = BatchConstants::new(mech, &opts);
    let (sa, ca) = alpha.sin_cos();
    let sb: Vec<f64> = betas.iter().map(|b| b.sin()).collect();
    let cb: Vec<f64> = betas.iter().map(|b| b.cos()).collect();
    let mut out = vec![TiltResult::EMPTY; betas.len()];
    analyse_block(&k, z, sa, ca, &sb, &cb, &mut out);
    for (b, r) in betas.iter().zip(&out) {
        let pose = Pose::new(alpha, *b, z);
        match StaticAnalysis::at(mech, pose, &opts) {
            Ok(a) => {
                compared += 1;
                assert!(r.reachable && r.in_domain && r.regular, "α {alpha} β {b}");
                let p = &a.kinematics.platform;
                assert!(close(r.x_m, p.x_m) && close(r.y_m, p.y_m));
                assert!(close(r.gamma_rad, p.gamma_rad()));
                for i in 0..3 {
                    assert!(close(
                        r.slider_heights_m[i],
                        a.kinematics.legs[i].slider_height_m
                    ));
                    assert!(
                        close(r.ici[i], a.coupling.ici[i]),
                        "ICI {} vs {}",
                        r.ici[i],
                        a.coupling.ici[i]
                    );
                    // M_g = J⁻ᵀ M J⁻¹: its rounding, relative to its largest entry, grows like
                    // ε·cond(J), and cond(J) ∝ 1/|det J| near the singular curve. Measured: at
                    // det J = 3e-5 of home (M_g ≈ 8e7 kg) the two orders of operations part by
                    // 3.2e-4 kg, 4e-12 relative, half of ε·cond. Bound: 1e-12 relative, or
                    // 16 ε·cond(J) where that is larger.
                    let scale = a.joint_mass.abs().max();
                    let relative = 1e-12f64.max(16.0 * f64::EPSILON * cond_j(&a));
                    let diff = (r.dominance_kg[i] - a.coupling.dominance_kg[i]).abs();
                    assert!(
                        diff <= relative * scale,
                        "M_{i}: {} vs {} ({diff:e}; det J = {:e})",
                        r.dominance_kg[i],
                        a.coupling.dominance_kg[i],
                        a.coupling.det_j
                    );
                }
                assert!(close(r.det_j, a.coupling.det_j));
                // M_g itself, entry by entry (the design indices use it), to the bound above.
                let scale = a.joint_mass.abs().max();
                let relative = 1e-12f64.max(16.0 * f64::EPSILON * cond_j(&a));
                for (k, (i, j)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
                    .into_iter()
                    .enumerate()
                {
                    let diff = (r.joint_mass_kg[k] - a.joint_mass[(i, j)]).abs();
                    assert!(diff <= relative * scale, "M_g({i},{j}): {diff:e}");
                }
                assert_eq!(r.near_singular, a.coupling.near_singular);
            }
            Err(AnalysisError::Pose(PoseError::Unreachable { .. })) => {
                assert!(r.in_domain && !r.reachable, "α {alpha} β {b}");
            }
            Err(AnalysisError::Pose(PoseError::OutsideTiltDomain { .. })) => {
                assert!(!r.in_domain && !r.reachable);
            }
            Err(e) => panic!("unexpected {e}"),
        }
    }
    compared
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn batch_matches_static_analysis(
        alpha in -1.7..1.7f64,
        betas in prop::collection::vec(-1.7..1.7f64, 1..=LANES),
    ) {
        compare(&Mechanism::paper(), alpha, &betas);
    }

    /// Inclined rails, inward and outward, at heights around home: the kernel's second
    /// compilation (the z column formed) against the reference.
    #[test]
    fn batch_matches_static_analysis_with_inclined_rails(
        theta in 0.0..180.0f64,
        dz in -0.03..0.03f64,
        alpha in -1.2..1.2f64,
        betas in prop::collection::vec(-1.2..1.2f64, 1..=LANES),
    ) {
        let mut mech = Mechanism::preset("paper-rails-75deg").unwrap();
        mech.geometry.rail_inclination_deg = theta;
        let z = mech.geometry.home_z_m + dz;
        compare_at(&mech, alpha, &betas, z);
    }
}

#[test]
fn batch_compares_reachable_inclined_poses() {
    let betas: Vec<f64> = (0..LANES).map(|k| -0.3 + 0.08 * k as f64).collect();
    for theta in [65.0, 75.0, 85.0, 95.0, 100.0] {
        let mut mech = Mechanism::preset("paper-rails-75deg").unwrap();
        mech.geometry.rail_inclination_deg = theta;
        let z = mech.geometry.home_z_m;
        let compared: usize = [-0.3, 0.0, 0.25]
            .iter()
            .map(|&a| compare_at(&mech, a, &betas, z))
            .sum();
        assert!(
            compared >= 12,
            "θ {theta}: only {compared} reachable poses compared"
        );
    }
}

#[test]
fn batch_matches_with_a_full_platform_inertia_and_other_presets() {
    let mut mech = Mechanism::paper();
    mech.platform.inertia_kgm2 = Matrix3::new(
        3.0e-5, 2.0e-6, -1.0e-6, 2.0e-6, 2.5e-5, 3.0e-6, -1.0e-6, 3.0e-6, 5.0e-5,
    );
    let betas: Vec<f64> = (0..LANES).map(|k| -0.3 + 0.08 * k as f64).collect();
    for a in [-0.4, -0.1, 0.0, 0.2, 0.5] {
        compare(&mech, a, &betas);
        compare(
            &Mechanism::preset("paper-swapped-inertia").unwrap(),
            a,
            &betas,
        );
    }
}

/// A sweep whose cancel flag is set analyses nothing more and says it did not finish; unset, it
/// fills every cell.
#[test]
fn a_cancelled_sweep_stops_and_says_so() {
    use prsviz_core::sweep::{self, Axis};
    use std::sync::atomic::AtomicBool;
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let axis = Axis {
        start: -0.5,
        stop: 0.5,
        count: 41,
    };
    let opts = AnalysisOptions::default();
    let z = mech.geometry.home_z_m;
    let mut cells = Vec::new();
    let done = sweep::analyse_tilts_into(
        &mech,
        &axis,
        &axis,
        z,
        &opts,
        &mut cells,
        &AtomicBool::new(true),
    );
    assert!(!done);
    assert!(cells.iter().all(|c| c.result == TiltResult::EMPTY));
    let done = sweep::analyse_tilts_into(
        &mech,
        &axis,
        &axis,
        z,
        &opts,
        &mut cells,
        &AtomicBool::new(false),
    );
    assert!(done);
    assert!(cells.iter().filter(|c| c.result.reachable).count() > 1000);
    assert!(cells.iter().all(|c| c.result.z_m == z));
}

/// The columns of `sweep_columns` over alphas × betas × zs, one pose a row.
fn columns(mech: &Mechanism, a: &[f64], b: &[f64], z: &[f64]) -> Vec<(Vec<u64>, [bool; 2])> {
    let cols = prsviz_core::sweep::sweep_columns(mech, a, b, z, &AnalysisOptions::default());
    let n = a.len() * b.len() * z.len();
    (0..n)
        .map(|i| {
            let floats = cols.floats.iter().map(|(_, c)| c[i].to_bits()).collect();
            (floats, [cols.flags[0].1[i], cols.flags[1].1[i]])
        })
        .collect()
}

/// A sweep splits its poses into tasks whatever the grid's shape: every pose of a line of α, a
/// line of β, a column of z and a grid whose rows straddle tasks is, bit for bit, the same pose
/// of one grid that holds them all; and that grid agrees with the reference analysis pose by
/// pose (vertical rails, whose tilts are analysed once for every z, and inclined ones).
#[test]
fn sweeps_of_every_shape_agree_with_the_grid_and_the_reference() {
    let line = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect()
    };
    // Rails that end 3 mm above the sliders' home height: the higher, tilted poses leave them.
    let short_rails = |mut mech: Mechanism| {
        let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
        let legs = prsviz_core::model::Kinematics::at(&mech, home)
            .unwrap()
            .legs;
        let top = legs
            .iter()
            .map(|l| l.slider_height_m)
            .fold(f64::MIN, f64::max);
        mech.geometry.rail_max_m = Some(top + 0.003);
        mech
    };
    let vertical = short_rails(Mechanism::paper());
    let inclined = short_rails(Mechanism::preset("paper-rails-75deg").unwrap());
    for mech in [&vertical, &inclined] {
        let h = mech.geometry.home_z_m;
        let (alphas, betas, zs) = (
            line(9000, -0.6, 0.6),
            line(9000, -0.6, 0.6),
            line(9000, h - 0.01, h + 0.01),
        );
        let (a0, b0, z0) = (alphas[4321], betas[777], zs[5000]);
        // Lines, each longer than two tasks, against the grid through their pose.
        let a_line = columns(mech, &alphas, &[b0], &[z0]);
        let b_line = columns(mech, &[a0], &betas, &[z0]);
        let z_line = columns(mech, &[a0], &[b0], &zs);
        let grid_a = columns(mech, &alphas[4000..4010], &[b0], &[z0]);
        assert_eq!(&a_line[4000..4010], &grid_a[..]);
        let grid_b = columns(mech, &[a0], &betas[700..710], &[z0]);
        assert_eq!(&b_line[700..710], &grid_b[..]);
        let grid_z = columns(mech, &[a0], &[b0], &zs[4990..5010]);
        assert_eq!(&z_line[4990..5010], &grid_z[..]);
        // A grid whose rows (61 × 7 poses) do not divide a task, against its own lines.
        let (ga, gb, gz) = (
            line(23, -0.5, 0.5),
            line(61, -0.5, 0.5),
            line(7, h - 0.008, h),
        );
        let grid = columns(mech, &ga, &gb, &gz);
        assert_eq!(grid.len(), 23 * 61 * 7);
        let mut reachable = 0;
        for (ka, &a) in ga.iter().enumerate() {
            let row = columns(mech, &[a], &gb, &gz);
            assert_eq!(&grid[ka * 61 * 7..(ka + 1) * 61 * 7], &row[..]);
            for (kb, &b) in gb.iter().enumerate().step_by(5) {
                for (kz, &z) in gz.iter().enumerate() {
                    let (floats, [ok, _]) = &grid[(ka * 61 + kb) * 7 + kz];
                    let v = |c: usize| f64::from_bits(floats[c]);
                    assert_eq!((v(0), v(1), v(2)), (a, b, z));
                    let reference =
                        StaticAnalysis::at(mech, Pose::new(a, b, z), &AnalysisOptions::default());
                    assert_eq!(*ok, reference.is_ok(), "α {a} β {b} z {z}");
                    if let Ok(r) = reference {
                        reachable += 1;
                        for i in 0..3 {
                            assert!(close(v(6 + i), r.coupling.ici[i]), "ICI at α {a} β {b}");
                        }
                        assert!(close(v(12), r.kinematics.det_j()));
                    }
                }
            }
        }
        let compared = 23 * 13 * 7;
        assert!(
            reachable > 200 && reachable < compared,
            "{reachable} of {compared} poses reachable"
        );
    }
}

/// The case a CI run's proptest found (inclined rails at 89.7°, beyond the singularity): the
/// kernel and the reference agree within the bound of cond(J) itself.
#[test]
fn a_pose_beyond_the_singularity_agrees_within_its_conditioning() {
    let mut mech = Mechanism::preset("paper-rails-75deg").unwrap();
    mech.geometry.rail_inclination_deg = 89.67771663441137;
    let z = mech.geometry.home_z_m - 0.012124570815606367;
    assert_eq!(
        compare_at(&mech, -0.8363364397724605, &[0.5488772488573956], z),
        1
    );
}
