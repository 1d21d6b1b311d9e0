//! The checks of docs/corrections.md ("How the implementation is checked"), each computing the same thing two ways.

use crate::common::{self, fd_jacobian, heights};

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use prsviz_core::model::dynamics::{self, Wrench};
use prsviz_core::model::mechanism::Body;
use prsviz_core::model::{
    AnalysisError, AnalysisOptions, ForwardOptions, JointSpaceDynamics, Kinematics, LegLimit,
    Mechanism, Motion, Pose, PoseError, StaticAnalysis, forward_kinematics, inverse_dynamics,
};

/// The paper's mechanism without its rail ends: these checks range over poses beyond them
/// (±25° tilt, ±50 mm heave), where the mathematics holds all the same. The rail ends have their
/// own tests (`crates/prsviz-core/tests/formulas/mechanism.rs`, `tests/integration/cli.rs`).
fn paper() -> Mechanism {
    let mut m = Mechanism::paper();
    m.geometry.rail_min_m = None;
    m.geometry.rail_max_m = None;
    m
}

fn z0() -> f64 {
    paper().geometry.home_z_m
}

/// Poses well inside the paper's workspace and beyond it (±25° tilt, ±30 mm heave).
fn pose_strategy() -> impl Strategy<Value = Vector3<f64>> {
    let lim = 25f64.to_radians();
    (-lim..lim, -lim..lim, -0.03..0.03f64).prop_map(|(a, b, dz)| Vector3::new(a, b, z0() + dz))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn loop_closure_and_link_length_hold(q in pose_strategy()) {
        let mech = paper();
        let k = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
        for (leg, axes) in k.legs.iter().zip(mech.legs()) {
            prop_assert!(axes.tangential.dot(&leg.platform_point_m).abs() < 1e-16);
            let len = (leg.platform_point_m - leg.slider_m).norm();
            prop_assert!((len - mech.geometry.link_length_m).abs() < 1e-16);
            // The revolute joint keeps the link in the rail's vertical plane.
            prop_assert!(axes.tangential.dot(&leg.link_m).abs() < 1e-16);
        }
    }

    #[test]
    fn analytic_j_matches_finite_differences(q in pose_strategy()) {
        let mech = paper();
        let k = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
        let fd = fd_jacobian(|q| heights(&mech, q), &q);
        // |J| ~ 0.04 m/rad and 1: the FD error is ~1e-11 of that.
        prop_assert!((k.jacobian - fd).amax() < 1e-9, "J {} vs FD {}", k.jacobian, fd);
    }

    #[test]
    fn analytic_h_matches_finite_differences_of_j(q in pose_strategy()) {
        let mech = paper();
        let k = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
        let second = k.second_order(&mech);
        for i in 0..3 {
            let fd = fd_jacobian(
                |q| {
                    Kinematics::at(&mech, Pose::from_vector(q)).unwrap().jacobian.row(i).transpose()
                },
                &q,
            );
            let h = second.slider_hessians[i];
            prop_assert!((h - h.transpose()).amax() < 1e-15);
            // |H| ~ 0.04 m/rad²; FD error ~1e-10.
            prop_assert!((h - fd).amax() < 1e-8, "leg {}: H {} vs FD {}", i + 1, h, fd);
        }
    }

    #[test]
    fn forward_kinematics_inverts_inverse_kinematics(q in pose_strategy()) {
        let mech = paper();
        let h = heights(&mech, &q);
        let sol = forward_kinematics(&mech, &h, &ForwardOptions::default()).unwrap();
        prop_assert!(sol.residual_m <= 1e-12);
        prop_assert!((sol.pose.to_vector() - q).amax() < 1e-9, "{:?} vs {}", sol.pose, q);
    }

    #[test]
    fn everything_but_heights_is_independent_of_z(q in pose_strategy(), dz in -0.02..0.02f64) {
        let mech = paper();
        let opts = AnalysisOptions::default();
        let a = StaticAnalysis::at(&mech, Pose::from_vector(&q), &opts).unwrap();
        let b = StaticAnalysis::at(&mech, Pose::from_vector(&(q + Vector3::z() * dz)), &opts)
            .unwrap();
        prop_assert!((a.kinematics.jacobian - b.kinematics.jacobian).amax() < 1e-15);
        prop_assert!((a.mass_matrix - b.mass_matrix).amax() < 1e-17);
        prop_assert!((a.joint_mass - b.joint_mass).amax() < 1e-15);
        for i in 0..3 {
            prop_assert!((a.coupling.ici[i] - b.coupling.ici[i]).abs() < 1e-13);
            let dh = b.kinematics.legs[i].slider_height_m - a.kinematics.legs[i].slider_height_m;
            prop_assert!((dh - dz).abs() < 1e-15);
        }
        prop_assert!((a.coupling.det_j - b.coupling.det_j).abs() < 1e-17);
    }
}

#[test]
fn det_j_at_home_is_three_root_three_over_two_r_squared() {
    let mech = paper();
    let k = Kinematics::at(&mech, Pose::new(0.0, 0.0, z0())).unwrap();
    let r = mech.geometry.platform_radius_m;
    let expected = 1.5 * 3f64.sqrt() * r * r;
    assert_relative_eq!(k.det_j(), expected, max_relative = 1e-14);
    assert_relative_eq!(k.det_j(), 0.0032485, max_relative = 1e-4);
    // Home puts every slider at h ≈ 0.05 m.
    for leg in &k.legs {
        assert!((leg.slider_height_m - 0.05).abs() < 1e-6);
    }
}

/// The parasitic motion of eq. 3 agrees with an independent Newton solution of t_i·P_i = 0.
#[test]
fn parasitic_motion_matches_newton_on_the_loop_closure() {
    let mech = paper();
    for &(a, b) in &[
        (0.1, 0.0),
        (0.0, 0.1),
        (0.17, -0.17),
        (-0.3, 0.25),
        (0.4, 0.4),
    ] {
        let k = Kinematics::at(&mech, Pose::new(a, b, z0())).unwrap();
        let ind = common::bodies(&mech, &Vector3::new(a, b, z0()));
        assert!((k.platform.x_m - ind.platform_position.x).abs() < 1e-15);
        assert!((k.platform.y_m - ind.platform_position.y).abs() < 1e-15);
        assert!((k.platform.gamma_rad() - ind.gamma).abs() < 1e-14);
        assert!((k.platform.world_from_platform - ind.platform_rotation).amax() < 1e-14);
        for i in 0..3 {
            assert!((k.legs[i].slider_height_m - ind.slider_heights[i]).abs() < 1e-15);
        }
    }
}

/// Eq. 29: pure heave, every τ_i = m_tot (z̈ + g) / 3.
#[test]
fn pure_heave_forces_are_a_third_of_the_total_weight() {
    let mech = paper();
    let m_tot = mech.total_mass_kg();
    let g = -mech.gravity_mps2.z;
    for k in 0..=30 {
        let t = 0.1 * k as f64;
        let q = Pose::new(0.0, 0.0, 0.084846 + 0.005 * t.powi(3));
        let qd = Vector3::new(0.0, 0.0, 0.015 * t * t);
        let qdd = Vector3::new(0.0, 0.0, 0.03 * t);
        let d = inverse_dynamics(&mech, q, &qd, &qdd, None).unwrap();
        for i in 0..3 {
            assert_relative_eq!(
                d.forces_n[i],
                m_tot * (qdd.z + g) / 3.0,
                max_relative = 1e-13
            );
        }
    }
}

/// The designs every dynamics check below runs on: the paper's vertical rails (without its rail
/// ends), and rails leaning inward (75°, 62°) and outward (104°) (docs/inclined-rails.md).
fn designs() -> Vec<(f64, Mechanism)> {
    let mut all = vec![(90.0, paper())];
    all.extend([75.0, 62.0, 104.0].map(|theta| (theta, crate::inclined::inclined(theta))));
    all
}

/// The virtual-work τ against Lagrange's equations on the independent model. The Lagrangian route
/// nests central differences (velocities with step 1e-5, then d/dt with 1e-4 and ∂/∂q with
/// 1e-5); measured, it agrees to better than 1e-9 N on forces of 0.3 N, so 1e-8 N bounds it
/// with a tenfold margin.
#[test]
fn virtual_work_matches_lagrange_on_an_independent_model() {
    for (theta, mech) in designs() {
        let z0 = mech.geometry.home_z_m;
        let traj = |t: f64| common::wobble(t, z0);
        for k in 0..5 {
            let t = 0.37 + 0.61 * k as f64;
            let (q, qd, qdd) = traj(t);
            let d = inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None).unwrap();
            let lagrange = common::lagrange_forces(&mech, &traj, t);
            let diff = (d.forces_n - lagrange).amax();
            assert!(
                diff < 1e-8,
                "θ {theta}, t = {t}: virtual work {} vs Lagrange {} (diff {diff:e})",
                d.forces_n,
                lagrange
            );
        }
    }
}

/// M from the model against M by polarisation of the independent kinetic energy. Entries run
/// from ~1e-6 (tilt-heave) to 0.1 (heave); the independent M comes from velocity differences
/// good to ~1e-10 relative, so 1e-12 kg·m² absolute bounds it.
#[test]
fn mass_matrix_matches_independent_kinetic_energy() {
    for (theta, mech) in designs() {
        for k in 0..5 {
            let (q, _, _) = common::wobble(0.5 + 0.8 * k as f64, mech.geometry.home_z_m);
            let kin = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
            let m = dynamics::mass_matrix(&mech, &kin);
            let ind = common::mass_matrix(&mech, &q);
            assert!(
                (m - ind).amax() < 1e-12,
                "θ {theta}: M {m} vs {ind}, diff {:e}",
                (m - ind).amax()
            );
        }
    }
}

/// τ·ḣ + f_e·v + n_e·ω = d(T + V)/dt along a smooth trajectory, with an external wrench; and
/// the potential energy against the independent model's (sliders on their rails).
#[test]
fn power_balance_holds_along_a_trajectory() {
    let wrench = Wrench {
        force_n: Vector3::new(0.3, -0.2, 0.5),
        moment_nm: Vector3::new(0.004, 0.002, -0.003),
    };
    for (theta, mech) in designs() {
        let z0 = mech.geometry.home_z_m;
        let energy = |t: f64| {
            let (q, qd, _) = common::wobble(t, z0);
            let kin = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
            let m = dynamics::mass_matrix(&mech, &kin);
            dynamics::kinetic_energy_j(&m, &qd) + dynamics::potential_energy_j(&mech, &kin)
        };
        for k in 0..8 {
            let t = 0.2 + 0.45 * k as f64;
            let (q, qd, qdd) = common::wobble(t, z0);
            let d =
                inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, Some(&wrench)).unwrap();
            let hd = d.motion.slider_velocities_mps();
            let power = d.forces_n.dot(&hd)
                + wrench.force_n.dot(&d.motion.platform_velocity_mps)
                + wrench
                    .moment_nm
                    .dot(&d.motion.platform_angular_velocity_radps);
            // Fourth-order central difference, step 1e-3 s: error ~1e-12 × the fifth derivative.
            let dt = 1e-3;
            let de = (-energy(t + 2.0 * dt) + 8.0 * energy(t + dt) - 8.0 * energy(t - dt)
                + energy(t - 2.0 * dt))
                / (12.0 * dt);
            assert!(
                (power - de).abs() < 1e-10,
                "θ {theta}, t = {t}: power {power:e} vs dE/dt {de:e}"
            );
            let v_ind = common::potential_energy(&mech, &q);
            let v = dynamics::potential_energy_j(&mech, &d.kinematics);
            assert!((v - v_ind).abs() < 1e-15, "θ {theta}: V {v} vs {v_ind}");
        }
    }
}

/// Velocities and accelerations of every body against central differences of positions.
#[test]
fn body_velocities_and_accelerations_match_differences_of_positions() {
    let mech = paper();
    let at = |t: f64| {
        let (q, _, _) = common::wobble(t, z0());
        Kinematics::at(&mech, Pose::from_vector(&q)).unwrap()
    };
    let motion_at = |t: f64| {
        let (q, qd, qdd) = common::wobble(t, z0());
        inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None)
            .unwrap()
            .motion
    };
    let dt = 1e-4;
    for k in 0..5 {
        let t = 0.3 + 0.7 * k as f64;
        let (q, qd, qdd) = common::wobble(t, z0());
        let d = inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None).unwrap();
        // Velocities: central differences with step 1e-5 s, error ~1e-12 here (quadratic in
        // the step); accelerations: second differences with step 1e-4 s, error ~1e-8 from the
        // truncation plus ~1e-9 from rounding (1e-17 m / 1e-8 s²).
        let dtv = 1e-5;
        let (vm, vp) = (at(t - dtv), at(t + dtv));
        let (km, k0, kp) = (at(t - dt), at(t), at(t + dt));
        let vel = |f: &dyn Fn(&Kinematics) -> Vector3<f64>| (f(&vp) - f(&vm)) / (2.0 * dtv);
        let acc =
            |f: &dyn Fn(&Kinematics) -> Vector3<f64>| (f(&kp) - f(&k0) * 2.0 + f(&km)) / (dt * dt);
        let rate = |f: &dyn Fn(&Motion) -> Vector3<f64>| {
            (f(&motion_at(t + dtv)) - f(&motion_at(t - dtv))) / (2.0 * dtv)
        };
        let m = &d.motion;
        let pos = |k: &Kinematics| k.platform.position_m;
        assert!((m.platform_velocity_mps - vel(&pos)).amax() < 1e-9);
        assert!((m.platform_acceleration_mps2 - acc(&pos)).amax() < 1e-6);
        // ω from Ṫ Tᵀ = [ω]×.
        let tdot =
            (vp.platform.world_from_platform - vm.platform.world_from_platform) / (2.0 * dtv);
        let skew = tdot * k0.platform.world_from_platform.transpose();
        let w = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
        assert!((m.platform_angular_velocity_radps - w).amax() < 1e-9);
        let eps = rate(&|m| m.platform_angular_velocity_radps);
        assert!((m.platform_angular_acceleration_radps2 - eps).amax() < 1e-9);
        for i in 0..3 {
            let lm = &m.legs[i];
            let h = |k: &Kinematics| Vector3::repeat(k.legs[i].slider_height_m);
            assert!((lm.slider_velocity_mps - vel(&h).x).abs() < 1e-10);
            assert!((lm.slider_acceleration_mps2 - acc(&h).x).abs() < 1e-6);
            let com = |k: &Kinematics| (k.legs[i].platform_point_m + k.legs[i].slider_m) * 0.5;
            assert!((lm.link_com_velocity_mps - vel(&com)).amax() < 1e-10);
            assert!((lm.link_com_acceleration_mps2 - acc(&com)).amax() < 1e-6);
            let pp = |k: &Kinematics| k.legs[i].platform_point_m;
            assert!((lm.platform_point_acceleration_mps2 - acc(&pp)).amax() < 1e-6);
            // Link ω from the link direction n: ω = n × ṅ (ω ⊥ n).
            let n = |k: &Kinematics| k.legs[i].link_m.normalize();
            let wl = n(&k0).cross(&vel(&n));
            assert!((lm.link_angular_velocity_radps - wl).amax() < 1e-9);
            let axis = mech.legs()[i].tangential;
            assert!(lm.link_angular_velocity_radps.cross(&axis).amax() < 1e-15);
            let el = rate(&|m| m.legs[i].link_angular_velocity_radps);
            assert!((lm.link_angular_acceleration_radps2 - el).amax() < 1e-9);
        }
    }
}

/// C_g, M_g and G_g reproduce τ from the slider motion (eq. 33).
#[test]
fn joint_space_dynamics_reproduce_the_forces() {
    let mech = paper();
    for k in 0..5 {
        let (q, qd, qdd) = common::wobble(0.4 + 0.9 * k as f64, z0());
        let d = inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None).unwrap();
        let js = JointSpaceDynamics::from_inverse_dynamics(&mech, &d).unwrap();
        let hd = d.motion.slider_velocities_mps();
        let hdd = d.motion.slider_accelerations_mps2();
        let tau = js.joint_mass * hdd + js.joint_coriolis * hd + js.joint_gravity;
        assert!((tau - d.forces_n).amax() < 1e-14, "{tau} vs {}", d.forces_n);
    }
}

/// With massless links and sliders, M_g at home has the closed form of docs/corrections.md:
/// diagonal m_p/9 + 4 I_tilt/(9 r²), off-diagonal m_p/9 − 2 I_tilt/(9 r²).
#[test]
fn platform_only_joint_mass_at_home_has_the_closed_form() {
    let paper = paper();
    for i_tilt in [2.838e-5, 5.314e-5, 1e-4] {
        let tiny = Body {
            mass_kg: 0.0,
            inertia_kgm2: Matrix3::zeros(),
        };
        let mech = Mechanism::new(
            "platform-only",
            paper.geometry.clone(),
            Body {
                mass_kg: paper.platform.mass_kg,
                inertia_kgm2: Matrix3::from_diagonal(&Vector3::new(i_tilt, i_tilt, 5.314e-5)),
            },
            tiny,
            0.0,
            paper.gravity_mps2,
        );
        let a = StaticAnalysis::at(
            &mech,
            Pose::new(0.0, 0.0, z0()),
            &AnalysisOptions::default(),
        )
        .unwrap();
        let (mp, r) = (mech.platform.mass_kg, mech.geometry.platform_radius_m);
        let diag = mp / 9.0 + 4.0 * i_tilt / (9.0 * r * r);
        let off = mp / 9.0 - 2.0 * i_tilt / (9.0 * r * r);
        for i in 0..3 {
            for j in 0..3 {
                let expected = if i == j { diag } else { off };
                assert!((a.joint_mass[(i, j)] - expected).abs() < 1e-15);
            }
        }
    }
}

/// docs/corrections.md, correction 5: Table 1 as printed gives ICI ≈ 0.32 and M_i ≈ 0.014 at home; the
/// swapped-inertia reading makes the platform's off-diagonal vanish.
#[test]
fn home_coupling_for_both_presets() {
    let opts = AnalysisOptions::default();
    let home = Pose::new(0.0, 0.0, z0());
    let a = StaticAnalysis::at(&paper(), home, &opts).unwrap();
    for i in 0..3 {
        assert!((a.coupling.ici[i] - 0.32).abs() < 0.01, "{:?}", a.coupling);
        assert!((a.coupling.dominance_kg[i] - 0.014).abs() < 0.001);
        assert_relative_eq!(
            a.coupling.ici[i],
            1.0 - (-a.coupling.delta[i]).exp(),
            max_relative = 1e-15
        );
    }
    let swapped = Mechanism::preset("paper-swapped-inertia").unwrap();
    let b = StaticAnalysis::at(&swapped, home, &opts).unwrap();
    let mp = swapped.platform.mass_kg;
    let r = swapped.geometry.platform_radius_m;
    // The platform's share of the off-diagonal, m_p/9 − 2 I_tilt/(9 r²), is ~1e-7 of m_p/9
    // because 5.314e-5 is m_p r²/2 to four figures; what remains comes from the links.
    assert!((mp / 9.0 - 2.0 * 5.314e-5 / (9.0 * r * r)).abs() < 1e-5);
    for i in 0..3 {
        assert!(b.coupling.ici[i] < 1e-3);
        assert!(b.coupling.dominance_kg[i] > 0.025 && b.coupling.dominance_kg[i] < 0.033);
    }
}

/// Legs 2 and 3 are mirror images across the YZ plane.
#[test]
fn legs_two_and_three_are_symmetric() {
    let mech = paper();
    let opts = AnalysisOptions::default();
    for k in -10..=10 {
        let a = (k as f64).to_radians();
        let s = StaticAnalysis::at(&mech, Pose::new(a, 0.0, z0()), &opts).unwrap();
        assert!((s.coupling.ici[1] - s.coupling.ici[2]).abs() < 1e-14);
        let p = StaticAnalysis::at(&mech, Pose::new(0.0, a, z0()), &opts).unwrap();
        let m = StaticAnalysis::at(&mech, Pose::new(0.0, -a, z0()), &opts).unwrap();
        assert!((p.coupling.ici[1] - m.coupling.ici[2]).abs() < 1e-14);
        assert!((p.coupling.ici[0] - m.coupling.ici[0]).abs() < 1e-14);
    }
}

#[test]
fn unreachable_poses_are_reported_with_the_leg_and_reason() {
    let mech = paper();
    let err = Kinematics::at(&mech, Pose::new(80f64.to_radians(), 0.0, z0())).unwrap_err();
    let (leg, limit) = err.first_leg().unwrap();
    assert_eq!(leg, 1);
    assert!(matches!(limit, LegLimit::OutOfReach { .. }));
    assert!(err.to_string().contains("leg 1 cannot reach"), "{err}");
    let e = Kinematics::at(&mech, Pose::new(1.7, 1.7, z0())).unwrap_err();
    assert!(matches!(e, PoseError::OutsideTiltDomain { .. }), "{e}");
    let e = Kinematics::at(&mech, Pose::new(f64::NAN, 0.0, z0())).unwrap_err();
    assert!(matches!(e, PoseError::NonFinite { .. }));
    let e = StaticAnalysis::at(
        &mech,
        Pose::new(80f64.to_radians(), 0.0, z0()),
        &Default::default(),
    )
    .unwrap_err();
    assert!(matches!(e, AnalysisError::Pose(_)));
}

#[test]
fn rail_limits_are_enforced() {
    let mut mech = paper();
    mech.geometry.rail_min_m = Some(0.02);
    mech.geometry.rail_max_m = Some(0.08);
    let e = Kinematics::at(&mech, Pose::new(0.0, 0.0, 0.2)).unwrap_err();
    assert!(
        matches!(e.first_leg(), Some((1, LegLimit::AboveRail { .. }))),
        "{e}"
    );
    let e = Kinematics::at(&mech, Pose::new(0.0, 0.0, 0.04)).unwrap_err();
    assert!(
        matches!(e.first_leg(), Some((1, LegLimit::BelowRail { .. }))),
        "{e}"
    );
    assert!(Kinematics::at(&mech, Pose::new(0.0, 0.0, z0())).is_ok());
}

/// Near the edge of the workspace, where a link lies almost flat, the analysis still answers
/// with finite numbers, and the flags say when the index is meaningless.
#[test]
fn near_singular_and_dominance_flags() {
    let mech = paper();
    let opts = AnalysisOptions::default();
    // Scan α outwards to the last reachable tilt: every computed value is finite.
    let mut last = None;
    for k in 0..2000 {
        let a = k as f64 * 0.001;
        match StaticAnalysis::at(&mech, Pose::new(a, 0.0, z0()), &opts) {
            Ok(s) => {
                assert!(s.joint_mass.iter().all(|x| x.is_finite()));
                assert!(s.coupling.ici.iter().all(|x| x.is_finite()));
                last = Some(s);
            }
            Err(e) => {
                assert!(
                    matches!(e, AnalysisError::Pose(PoseError::Unreachable { .. })),
                    "{e}"
                );
                break;
            }
        }
    }
    let edge = last.unwrap();
    // At the edge leg 1's link is nearly horizontal: J blows up and M_g's leg-1 terms with it.
    assert!(edge.kinematics.legs[0].link_m.z < 2e-3);
    // A threshold above det J flags the pose as near-singular.
    let strict = AnalysisOptions {
        min_det_ratio: 10.0,
    };
    let s = StaticAnalysis::at(&mech, Pose::new(0.0, 0.0, z0()), &strict).unwrap();
    assert!(s.coupling.near_singular && !s.coupling.is_valid());
    let s = StaticAnalysis::at(&mech, Pose::new(0.0, 0.0, z0()), &opts).unwrap();
    assert!(!s.coupling.near_singular && s.coupling.is_valid());
}

#[test]
fn forward_kinematics_reports_failure_instead_of_nan() {
    let mech = paper();
    // Sliders 0.2 m apart cannot hold a platform with links of 0.04 m.
    let e = forward_kinematics(
        &mech,
        &Vector3::new(0.0, 0.2, 0.0),
        &ForwardOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no convergence"), "{e}");
    let e = forward_kinematics(
        &mech,
        &Vector3::new(f64::NAN, 0.05, 0.05),
        &ForwardOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
}

/// A trajectory that exercises the Euler-rate correction: at β = 10° the true angular velocity
/// differs from (α̇, β̇, γ̇), so J differs from the paper's shortcut.
#[test]
fn true_angular_velocity_differs_from_euler_rates_off_beta_zero() {
    let mech = paper();
    let k = Kinematics::at(&mech, Pose::new(0.1, 10f64.to_radians(), z0())).unwrap();
    let jw = k.platform_angular_jacobian;
    let euler_alpha = Vector3::x();
    assert!((jw.column(0) - euler_alpha).norm() > 1e-3);
    // At β = γ = 0 they coincide.
    let k = Kinematics::at(&mech, Pose::new(0.1, 0.0, z0())).unwrap();
    assert!((k.platform_angular_jacobian.column(0) - Vector3::x()).norm() < 1e-15);
}

#[test]
fn geometry_without_reachable_pose_is_rejected() {
    let mut text = prsviz_core::model::mechanism::PRESETS[0].1.to_owned();
    text = text.replace("link_length_m = 0.040", "link_length_m = 0.010");
    let e = Mechanism::from_toml_str(&text, "short.toml").unwrap_err();
    assert!(e.to_string().contains("no reachable pose"), "{e}");
}

/// The three routes to the velocity-product accelerations agree: straight from the Hessians,
/// through the J̇ matrices (what the Coriolis matrix uses) and directly along q̇0 without any
/// Hessian (what the simulation uses), and C q̇0 matches the matrix C times q̇0.
#[test]
fn biases_and_coriolis_agree_between_routes() {
    let mech = paper();
    for k in 0..6 {
        let (q, qd, qdd) = common::wobble(0.3 + 0.7 * k as f64, z0());
        let d = inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None).unwrap();
        let via_rates = d.jacobian_rates().biases(&qd);
        let b = &d.biases;
        assert!((b.platform_linear - via_rates.platform_linear).amax() < 1e-15);
        assert!((b.platform_angular - via_rates.platform_angular).amax() < 1e-14);
        for i in 0..3 {
            let (x, y) = (&b.legs[i], &via_rates.legs[i]);
            assert!((x.point - y.point).amax() < 1e-15);
            assert!((x.slider - y.slider).abs() < 1e-15);
            assert!((x.link_angular - y.link_angular).amax() < 1e-12);
            assert!((x.link_com - y.link_com).amax() < 1e-15);
        }
        let direct = d.kinematics.biases_direct(&mech, &qd);
        assert!((b.platform_linear - direct.platform_linear).amax() < 1e-15);
        assert!((b.platform_angular - direct.platform_angular).amax() < 1e-14);
        for i in 0..3 {
            let (x, y) = (&b.legs[i], &direct.legs[i]);
            assert!((x.point - y.point).amax() < 1e-15);
            assert!(
                (x.slider - y.slider).abs() < 1e-15,
                "{} vs {}",
                x.slider,
                y.slider
            );
            assert!((x.link_angular - y.link_angular).amax() < 1e-12);
            assert!((x.link_com - y.link_com).amax() < 1e-15);
        }
        let cq = d.coriolis_matrix(&mech) * qd;
        assert!(
            (cq - d.coriolis_force).amax() < 1e-17,
            "{cq} vs {}",
            d.coriolis_force
        );
        // The simulation's one pass: gravity as the base's acceleration −g.
        let both = dynamics::velocity_and_gravity_force(&mech, &d.kinematics, &qd);
        let sum = d.coriolis_force + d.gravity;
        assert!((both - sum).amax() < 1e-14 * sum.amax(), "{both} vs {sum}");
    }
}
