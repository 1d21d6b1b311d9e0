//! Inclined rails (docs/inclined-rails.md): every check of `crates/prsviz-core/tests/formulas/model.rs` that the vertical
//! model passes, at rails leaning by θ ≠ 90°, each computing the same thing two ways; and θ = 90°
//! against the vertical model.

use crate::common::{self, fd_jacobian, heights};

use nalgebra::Vector3;
use proptest::prelude::*;
use prsviz_core::model::dynamics;
use prsviz_core::model::{
    AnalysisOptions, ForwardOptions, Kinematics, Mechanism, Pose, StaticAnalysis,
    forward_kinematics, inverse_dynamics,
};

/// Table 1's mechanism with rails at `theta_deg`, no rail ends, and the default home (every
/// slider at h = l along its rail).
pub(crate) fn inclined(theta_deg: f64) -> Mechanism {
    let text = prsviz_core::model::mechanism::PRESETS[0].1;
    let text: String = text
        .lines()
        .filter(|l| {
            !(l.starts_with("home_z_m")
                || l.starts_with("rail_min_m")
                || l.starts_with("rail_max_m"))
        })
        .map(|l| {
            if l.starts_with("[geometry]") {
                format!("[geometry]\nrail_inclination_deg = {theta_deg:?}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    Mechanism::from_toml_str(&text, &format!("θ = {theta_deg}°")).expect("valid inclined mechanism")
}

/// An inclination from 50° to 110° (inward and outward) and a pose around its home: ±15° tilt,
/// ±15 mm heave.
fn case() -> impl Strategy<Value = (f64, Vector3<f64>)> {
    let lim = 15f64.to_radians();
    (50.0..110.0f64, -lim..lim, -lim..lim, -0.015..0.015f64)
        .prop_map(|(theta, a, b, dz)| (theta, Vector3::new(a, b, dz)))
}

/// The pose `offset` from the home of `mech`, if every leg reaches it.
fn around_home(mech: &Mechanism, offset: &Vector3<f64>) -> Option<(Vector3<f64>, Kinematics)> {
    let q = offset + Vector3::z() * mech.geometry.home_z_m;
    let k = Kinematics::at(mech, Pose::from_vector(&q)).ok()?;
    // Keep clear of the link standing perpendicular to its rail, where J is unbounded: l·e_i
    // at least l/2.
    let clear = k
        .legs
        .iter()
        .all(|l| l.link_m.dot(&l.rail_direction) > 0.5 * 0.04);
    clear.then_some((q, k))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    /// The parts' places a map's cell takes (`Placement::at`) are the kinematics' to the bit,
    /// and a pose out of reach is out of reach for both with the same reason (a wider range
    /// than `case`'s, so that some poses are).
    #[test]
    fn placements_are_the_kinematics_positions(
        theta in 50.0..110.0f64,
        a in -1.2..1.2f64,
        b in -1.2..1.2f64,
        dz in -0.06..0.06f64,
    ) {
        use prsviz_core::model::Placement;
        let mech = inclined(theta);
        let pose = Pose::new(a, b, mech.geometry.home_z_m + dz);
        match (Kinematics::at(&mech, pose), Placement::at(&mech, pose)) {
            (Ok(k), Ok(p)) => prop_assert_eq!(p, Placement::of(&k)),
            (Err(e), Err(f)) => prop_assert_eq!(e, f),
            (k, p) => prop_assert!(false, "{:?} against {:?}", k.is_ok(), p.is_ok()),
        }
    }

    #[test]
    fn sliders_stay_on_their_rails_and_links_keep_their_length((theta, off) in case()) {
        let mech = inclined(theta);
        let Some((_, k)) = around_home(&mech, &off) else { return Ok(()) };
        for (leg, axes) in k.legs.iter().zip(mech.legs()) {
            let foot = axes.radial * mech.geometry.base_radius_m;
            let on_rail = foot + leg.rail_direction * leg.slider_height_m;
            prop_assert!((leg.slider_m - on_rail).amax() < 1e-16);
            prop_assert!(axes.tangential.dot(&leg.platform_point_m).abs() < 1e-16);
            prop_assert!(axes.tangential.dot(&leg.rail_direction).abs() < 1e-16);
            let len = (leg.platform_point_m - leg.slider_m).norm();
            prop_assert!((len - mech.geometry.link_length_m).abs() < 1e-16);
        }
    }

    #[test]
    fn analytic_j_matches_finite_differences((theta, off) in case()) {
        let mech = inclined(theta);
        let Some((q, k)) = around_home(&mech, &off) else { return Ok(()) };
        let fd = fd_jacobian(|q| heights(&mech, q), &q);
        // |J| ≤ 0.1 m/rad and 2.5 (l·e ≥ l/2 here): FD error ~1e-10 of the largest entry
        // (truncation scales with the third derivatives, which grow with J).
        prop_assert!((k.jacobian - fd).amax() < 1e-8 * k.jacobian.amax().max(1.0), "θ {theta}: J {} vs FD {}", k.jacobian, fd);
        // The z column is no longer (1, 1, 1) once the rails lean.
        prop_assert!((k.jacobian.column(2) - Vector3::repeat(1.0)).amax() > 1e-6);
    }

    #[test]
    fn analytic_h_matches_finite_differences_of_j((theta, off) in case()) {
        let mech = inclined(theta);
        let Some((q, k)) = around_home(&mech, &off) else { return Ok(()) };
        let second = k.second_order(&mech);
        for i in 0..3 {
            let fd = fd_jacobian(
                |q| Kinematics::at(&mech, Pose::from_vector(q)).unwrap().jacobian.row(i).transpose(),
                &q,
            );
            let h = second.slider_hessians[i];
            prop_assert!((h - h.transpose()).amax() < 1e-14);
            // |H| from 0.005 m/rad² (tilt) to ~100 m⁻¹ (heave, l·e ≥ l/2); FD error ~1e-10
            // of the largest entry (measured 6e-11 at H_zz = 70).
            prop_assert!((h - fd).amax() < 1e-8 * h.amax().max(1.0), "θ {theta}, leg {}: H {} vs FD {}", i + 1, h, fd);
        }
    }

    /// The biases straight along q̇0 (the simulation's route) are the Hessians' contracted with
    /// q̇0 twice, with the rails leaning (the z entries of W_i and H_i count).
    #[test]
    fn direct_biases_are_the_hessians_along_the_rates(
        (theta, off) in case(),
        rates in (-3.0..3.0f64, -3.0..3.0f64, -0.3..0.3f64),
    ) {
        let mech = inclined(theta);
        let Some((_, k)) = around_home(&mech, &off) else { return Ok(()) };
        let qd = Vector3::new(rates.0, rates.1, rates.2);
        let (a, b) = (k.biases(&k.second_order(&mech), &qd), k.biases_direct(&mech, &qd));
        let scale = |v: f64| 1e-13 * v.abs().max(1.0);
        prop_assert!((a.platform_linear - b.platform_linear).amax() < scale(a.platform_linear.amax()));
        prop_assert!((a.platform_angular - b.platform_angular).amax() < scale(a.platform_angular.amax()));
        for i in 0..3 {
            let (x, y) = (&a.legs[i], &b.legs[i]);
            prop_assert!((x.point - y.point).amax() < scale(x.point.amax()));
            prop_assert!((x.slider - y.slider).abs() < scale(x.slider), "θ {theta}: {} vs {}", x.slider, y.slider);
            prop_assert!((x.link_angular - y.link_angular).amax() < scale(x.link_angular.amax()));
            prop_assert!((x.link_com - y.link_com).amax() < scale(x.link_com.amax()));
        }
        // C q̇0 + G in one pass (gravity as the base's acceleration) against the two apart.
        let both = dynamics::velocity_and_gravity_force(&mech, &k, &qd);
        let sum = dynamics::coriolis_force(&mech, &k, &a, &qd) + dynamics::gravity_vector(&mech, &k);
        prop_assert!((both - sum).amax() < 1e-13 * sum.amax(), "θ {theta}: {both} vs {sum}");
    }

    #[test]
    fn forward_kinematics_inverts_inverse_kinematics((theta, off) in case()) {
        let mech = inclined(theta);
        let Some((q, _)) = around_home(&mech, &off) else { return Ok(()) };
        let h = heights(&mech, &q);
        let sol = forward_kinematics(&mech, &h, &ForwardOptions::default()).unwrap();
        prop_assert!(sol.residual_m <= 1e-12);
        prop_assert!((sol.pose.to_vector() - q).amax() < 1e-8, "{:?} vs {}", sol.pose, q);
    }
}

// The dynamics checks (virtual work against Lagrange, M against the kinetic energy, the power
// balance) run over vertical and inclined rails alike in crates/prsviz-core/tests/formulas/model.rs.

/// Link and slider velocities and accelerations against differences of positions: with rails
/// leaning, the links turn as z changes (the z column of W_i), which the vertical check cannot
/// see. Bounds as in crates/prsviz-core/tests/formulas/model.rs.
#[test]
fn body_motion_matches_differences_of_positions() {
    let mech = inclined(70.0);
    let z0 = mech.geometry.home_z_m;
    let at = |t: f64| {
        let (q, _, _) = common::wobble(t, z0);
        Kinematics::at(&mech, Pose::from_vector(&q)).unwrap()
    };
    let (dtv, dt) = (1e-5, 1e-4);
    for k in 0..4 {
        let t = 0.3 + 0.7 * k as f64;
        let (q, qd, qdd) = common::wobble(t, z0);
        let d = inverse_dynamics(&mech, Pose::from_vector(&q), &qd, &qdd, None).unwrap();
        let (vm, vp) = (at(t - dtv), at(t + dtv));
        let (km, k0, kp) = (at(t - dt), at(t), at(t + dt));
        for i in 0..3 {
            let lm = &d.motion.legs[i];
            let hv = (vp.legs[i].slider_height_m - vm.legs[i].slider_height_m) / (2.0 * dtv);
            assert!((lm.slider_velocity_mps - hv).abs() < 1e-10);
            let ha = (kp.legs[i].slider_height_m - 2.0 * k0.legs[i].slider_height_m
                + km.legs[i].slider_height_m)
                / (dt * dt);
            assert!((lm.slider_acceleration_mps2 - ha).abs() < 1e-6);
            let com = |k: &Kinematics| (k.legs[i].platform_point_m + k.legs[i].slider_m) * 0.5;
            assert!(
                (lm.link_com_velocity_mps - (com(&vp) - com(&vm)) / (2.0 * dtv)).amax() < 1e-10
            );
            let ca = (com(&kp) - com(&k0) * 2.0 + com(&km)) / (dt * dt);
            assert!((lm.link_com_acceleration_mps2 - ca).amax() < 1e-6);
            let n = |k: &Kinematics| k.legs[i].link_m.normalize();
            let wl = n(&k0).cross(&((n(&vp) - n(&vm)) / (2.0 * dtv)));
            assert!((lm.link_angular_velocity_radps - wl).amax() < 1e-9);
        }
    }
}

/// The coupling depends on z once the rails lean, and only then: ∂ICI/∂z by central differences.
#[test]
fn ici_depends_on_z_only_for_inclined_rails() {
    let opts = AnalysisOptions::default();
    let dici_dz = |mech: &Mechanism, a: f64, b: f64| {
        let z0 = mech.geometry.home_z_m;
        let ici = |z: f64| {
            StaticAnalysis::at(mech, Pose::new(a, b, z), &opts)
                .unwrap()
                .coupling
                .ici
        };
        let (p, m) = (ici(z0 + 1e-4), ici(z0 - 1e-4));
        [0, 1, 2].map(|i| (p[i] - m[i]) / 2e-4)
    };
    for (a, b) in [(0.0, 0.0), (0.12, -0.05), (-0.08, 0.1)] {
        let vertical = dici_dz(&Mechanism::paper(), a, b);
        // Exactly z-invariant: the differences are rounding (1e-16 / 2e-4).
        assert!(
            vertical.iter().all(|d| d.abs() < 1e-11),
            "vertical ∂ICI/∂z {vertical:?}"
        );
        for theta in [75.0, 100.0] {
            let d = dici_dz(&inclined(theta), a, b);
            // Measured ~0.05 to 0.3 per metre for these designs; a tenth of that is far above
            // the rounding of the difference.
            assert!(d.iter().all(|d| d.abs() > 5e-3), "θ {theta}: ∂ICI/∂z {d:?}");
        }
    }
}

/// det J at home: the closed form of `Mechanism::home_det_j` against the Jacobian itself.
#[test]
fn home_det_j_closed_form_matches_the_jacobian() {
    for theta in [40.0, 60.0, 75.0, 90.0, 100.0, 115.0] {
        let mech = inclined(theta);
        let k = Kinematics::at(&mech, Pose::new(0.0, 0.0, mech.geometry.home_z_m)).unwrap();
        let rel = (k.det_j() - mech.home_det_j()).abs() / k.det_j().abs();
        assert!(
            rel < 1e-13,
            "θ {theta}: det J {} vs closed form {}",
            k.det_j(),
            mech.home_det_j()
        );
    }
}

/// The `paper-rails-75deg` preset: Table 1 with θ = 75°, every slider at h = 0.05 m at home.
#[test]
fn rails_75deg_preset_puts_the_sliders_at_five_centimetres() {
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let paper = Mechanism::paper();
    assert_eq!(mech.geometry.rail_inclination_deg, 75.0);
    assert_eq!(mech.platform, paper.platform);
    assert_eq!(mech.link, paper.link);
    assert_eq!(mech.slider_mass_kg, paper.slider_mass_kg);
    let k = Kinematics::at(&mech, Pose::new(0.0, 0.0, mech.geometry.home_z_m)).unwrap();
    for leg in &k.legs {
        assert!(
            (leg.slider_height_m - 0.05).abs() < 1e-15,
            "h {}",
            leg.slider_height_m
        );
    }
}

/// θ = 90° written in a file is the vertical model to the last bit.
#[test]
fn ninety_degrees_is_the_vertical_model() {
    let text = prsviz_core::model::mechanism::PRESETS[0]
        .1
        .replace("[geometry]", "[geometry]\nrail_inclination_deg = 90.0");
    let explicit = Mechanism::from_toml_str(&text, "explicit").unwrap();
    let paper = Mechanism::paper();
    let opts = AnalysisOptions::default();
    for k in 0..20 {
        let (q, qd, qdd) = common::wobble(0.3 * k as f64, paper.geometry.home_z_m);
        let pose = Pose::from_vector(&q);
        let a = inverse_dynamics(&paper, pose, &qd, &qdd, None).unwrap();
        let b = inverse_dynamics(&explicit, pose, &qd, &qdd, None).unwrap();
        assert_eq!(a.forces_n, b.forces_n);
        let (sa, sb) = (
            StaticAnalysis::at(&paper, pose, &opts).unwrap(),
            StaticAnalysis::at(&explicit, pose, &opts).unwrap(),
        );
        assert_eq!(sa.joint_mass, sb.joint_mass);
        assert_eq!(sa.coupling.ici, sb.coupling.ici);
        for leg in &sa.kinematics.legs {
            assert_eq!(leg.rail_direction, Vector3::z());
        }
    }
}

#[test]
fn inclination_outside_zero_to_180_is_refused_with_the_field() {
    for bad in ["-1.0", "180.5", "nan", "inf"] {
        let text = prsviz_core::model::mechanism::PRESETS[0].1.replace(
            "[geometry]",
            &format!("[geometry]\nrail_inclination_deg = {bad}"),
        );
        let e = Mechanism::from_toml_str(&text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.toml") && e.contains("geometry.rail_inclination_deg"),
            "{e}"
        );
        assert!(e.contains("bad.toml:"), "{e}");
    }
    // The ends themselves are accepted where the geometry reaches: 0° (rails in the base plane,
    // pointing inward) with the sliders about their feet, and 180° (pointing outward) with them
    // 30 to 50 mm inside the feet (h < 0), where the links slope up towards the platform.
    for (theta, lo, hi) in [("0.0", "-0.01", "0.01"), ("180.0", "-0.05", "-0.03")] {
        let text = prsviz_core::model::mechanism::PRESETS[0]
            .1
            .replace("home_z_m = 0.084846", "")
            .replace("rail_min_m = 0.012", &format!("rail_min_m = {lo}"))
            .replace("rail_max_m = 0.2", &format!("rail_max_m = {hi}"))
            .replace(
                "[geometry]",
                &format!("[geometry]\nrail_inclination_deg = {theta}"),
            );
        let mech = Mechanism::from_toml_str(&text, "flat.toml").unwrap();
        let k = Kinematics::at(&mech, Pose::new(0.0, 0.0, mech.geometry.home_z_m)).unwrap();
        let mid = 0.5 * (lo.parse::<f64>().unwrap() + hi.parse::<f64>().unwrap());
        assert!((k.legs[0].slider_height_m - mid).abs() < 1e-12, "θ {theta}");
    }
}

#[test]
fn inclined_geometry_without_reachable_pose_is_refused() {
    // Rails in the base plane, sliders held 0.1 to 0.2 m in from the feet: the link (0.04 m)
    // cannot span the gap to the platform's joints at any height.
    let text = prsviz_core::model::mechanism::PRESETS[0]
        .1
        .replace("home_z_m = 0.084846", "")
        .replace("rail_min_m = 0.012", "rail_min_m = 0.1")
        .replace("[geometry]", "[geometry]\nrail_inclination_deg = 0.0");
    let e = Mechanism::from_toml_str(&text, "flat.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("flat.toml") && e.contains("no reachable pose"),
        "{e}"
    );
    assert!(e.contains("θ = 0°"), "{e}");
}
