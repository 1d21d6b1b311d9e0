//! The passive joints of a built machine (docs/real-machine.md): each leg's revolute and
//! spherical angle against the independent model of `common` (its own Euler angles, Newton on
//! the loop closure, its own rails), closed forms at home, the ball-joint figures for
//! the paper's dimensions, and the limits of a mechanism file, refused where they are bad.

use nalgebra::Vector3;
use prsviz_core::model::{
    Housings, JointAngles, JointViolation, Kinematics, Mechanism, Placement, Pose,
};

use crate::common;

/// The joints' angles by the independent model: the revolute angle as the signed angle from the
/// rail e_i = (B_i − A_i)/h_i to the link about t_i (a cross product, not the model's in-plane
/// normal), the spherical one as the angle between the link and the housing axis carried by the
/// platform's rotation from its direction at home.
fn independent(mech: &Mechanism, q: &Vector3<f64>, axis: Option<Vector3<f64>>) -> [[f64; 2]; 3] {
    let home = common::bodies(mech, &Vector3::new(0.0, 0.0, mech.geometry.home_z_m));
    let b = common::bodies(mech, q);
    std::array::from_fn(|i| {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
        let (u, t) = (
            Vector3::new(-a.sin(), a.cos(), 0.0),
            Vector3::new(a.cos(), a.sin(), 0.0),
        );
        let foot = u * mech.geometry.base_radius_m;
        let e = (b.sliders[i] - foot) / b.slider_heights[i];
        let l = b.platform_points[i] - b.sliders[i];
        let revolute = e.cross(&l).dot(&t).atan2(e.dot(&l)).to_degrees();
        // The housing in platform coordinates: given in the leg's frame (u, t, normal), or the
        // link's direction at home taken into the platform's frame.
        let housing = match axis {
            Some(h) => u * h.x + t * h.y + Vector3::z() * h.z,
            None => {
                let l0 = home.platform_points[i] - home.sliders[i];
                home.platform_rotation.transpose() * l0.normalize()
            }
        };
        let world = b.platform_rotation * housing;
        let spherical = l
            .normalize()
            .dot(&world)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        [spherical, revolute]
    })
}

fn model(mech: &Mechanism, q: &Vector3<f64>) -> JointAngles {
    let k = Kinematics::at(mech, Pose::from_vector(q)).expect("a reachable pose");
    JointAngles::at(mech, &k, &Housings::of(mech))
}

/// At home each link leans asin((R − r)/l) = 29.4° inward from its vertical rail, and sits in
/// the middle of its ball joint's cone (0°); measured from the platform's normal instead, the
/// ball joint is turned by the same 29.4°.
#[test]
fn at_home_the_angles_have_their_closed_forms() {
    let paper = Mechanism::paper();
    let g = &paper.geometry;
    let lean = ((g.base_radius_m - g.platform_radius_m) / g.link_length_m)
        .asin()
        .to_degrees();
    assert!((lean - 29.4).abs() < 0.05, "{lean}");
    let home = Vector3::new(0.0, 0.0, g.home_z_m);
    let a = model(&paper, &home);
    for leg in 0..3 {
        assert!((a.revolute_deg[leg] - lean).abs() < 1e-9, "{a:?}");
        assert!(a.spherical_deg[leg].abs() < 1e-6, "{a:?}");
    }
    let mut normal = paper.clone();
    normal.joints.spherical_axis = Some(Vector3::z());
    let a = model(&normal, &home);
    for leg in 0..3 {
        assert!((a.spherical_deg[leg] - lean).abs() < 1e-9, "{a:?}");
    }
}

/// At random reachable poses, vertical rails and rails at 75°, the housing at home or given:
/// the model's angles are the independent model's to 1e-7 degrees.
#[test]
fn the_angles_agree_with_the_independent_model() {
    let inclined = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut compared = 0;
    for (mech, axis) in [
        (Mechanism::paper(), None),
        (inclined.clone(), None),
        (
            Mechanism::paper(),
            Some(Vector3::new(-0.3, 0.1, 0.9).normalize()),
        ),
        (inclined, Some(Vector3::z())),
    ] {
        let mut mech = mech;
        mech.joints.spherical_axis = axis;
        let z0 = mech.geometry.home_z_m;
        for _ in 0..60 {
            let q = Vector3::new(
                (next() - 0.5) * 0.8,
                (next() - 0.5) * 0.8,
                z0 + (next() - 0.5) * 0.01,
            );
            if Kinematics::at(&mech, Pose::from_vector(&q)).is_err() {
                continue;
            }
            let a = model(&mech, &q);
            let b = independent(&mech, &q, axis);
            for leg in 0..3 {
                assert!(
                    (a.spherical_deg[leg] - b[leg][0]).abs() < 1e-7
                        && (a.revolute_deg[leg] - b[leg][1]).abs() < 1e-7,
                    "{} at {q:?}, leg {}: {a:?} vs {b:?}",
                    mech.name,
                    leg + 1
                );
            }
            compared += 1;
        }
    }
    assert!(compared > 150, "{compared} poses compared");
}

/// The figures for the paper's dimensions (computed there independently of prsviz):
/// over α, β ∈ ±30° the ball joints, centred at home, must turn through up to 65°, and a cone of
/// 30° allows 60 % of the poses the map calls reachable (25°: 44 %, 35°: 75 %). Here on the
/// map's own grid (1°), the reachable poses being those every leg reaches, by the independent
/// model's angles.
#[test]
fn a_thirty_degree_ball_joint_allows_sixty_percent_of_the_map() {
    let paper = Mechanism::paper();
    let z0 = paper.geometry.home_z_m;
    let mut worst = Vec::new();
    for i in -30..=30 {
        for j in -30..=30 {
            let q = Vector3::new(f64::from(i).to_radians(), f64::from(j).to_radians(), z0);
            if Kinematics::at(&paper, Pose::from_vector(&q)).is_err() {
                continue;
            }
            let b = independent(&paper, &q, None);
            worst.push(b.iter().map(|a| a[0]).fold(0.0, f64::max));
        }
    }
    let largest = worst.iter().copied().fold(0.0, f64::max);
    assert!((largest - 65.0).abs() < 1.0, "largest {largest}°");
    let share =
        |cone: f64| worst.iter().filter(|w| **w <= cone).count() as f64 / worst.len() as f64;
    let shares = [share(25.0), share(30.0), share(35.0)];
    for (got, want) in shares.iter().zip([0.44, 0.60, 0.75]) {
        assert!((got - want).abs() < 0.01, "{shares:?}");
    }
}

/// A limit is reported for the leg and joint that break it, with the angle and the limit.
#[test]
fn violations_name_the_leg_the_joint_and_the_limit() {
    let mut mech = Mechanism::paper();
    mech.joints.spherical_max_deg = Some(30.0);
    mech.joints.revolute_min_deg = Some(0.0);
    mech.joints.revolute_max_deg = Some(40.0);
    let z0 = mech.geometry.home_z_m;
    let home = model(&mech, &Vector3::new(0.0, 0.0, z0));
    assert!(home.violations(&mech.joints).is_empty());
    // α = −20°, β = 25°: the ball joints turn well past 30°.
    let a = model(
        &mech,
        &Vector3::new((-20f64).to_radians(), 25f64.to_radians(), z0),
    );
    let v = a.violations(&mech.joints);
    assert!(!v.is_empty(), "{a:?}");
    for violation in &v {
        match *violation {
            JointViolation::Spherical {
                leg,
                angle_deg,
                limit_deg,
            } => {
                assert_eq!(limit_deg, 30.0);
                assert!(angle_deg > 30.0 && angle_deg == a.spherical_deg[leg]);
            }
            JointViolation::Revolute {
                leg,
                angle_deg,
                limit_deg,
            } => {
                assert!(limit_deg == 0.0 || limit_deg == 40.0);
                assert!(!(0.0..=40.0).contains(&angle_deg) && angle_deg == a.revolute_deg[leg]);
            }
        }
        let text = violation.to_string();
        assert!(
            text.starts_with("leg ") && text.contains("joint at"),
            "{text}"
        );
    }
    // Without limits nothing is ever a violation.
    assert!(a.violations(&Mechanism::paper().joints).is_empty());
}

/// `[joints]` and `[drives]` in a mechanism file: read, written back to the same mechanism,
/// compared as design numbers; bad values refused naming the field and the line; a file without
/// them written byte for byte as before.
#[test]
fn joint_and_drive_limits_load_write_back_and_are_checked() {
    let paper_text = Mechanism::paper().to_toml();
    assert!(!paper_text.contains("[joints]") && !paper_text.contains("[drives]"));
    let text = format!(
        "{paper_text}\n[joints]\nspherical_max_deg = 30.0\nspherical_axis = [0, 0, 2]\n\
         revolute_min_deg = -10.0\nrevolute_max_deg = 60.0\n\n[drives]\nforce_max_n = 5.0\n\
         speed_max_mps = 0.5\n"
    );
    let m = Mechanism::from_toml_str(&text, "built.toml").unwrap();
    assert_eq!(m.joints.spherical_max_deg, Some(30.0));
    assert_eq!(m.joints.spherical_axis, Some(Vector3::z()));
    assert_eq!(
        (m.joints.revolute_min_deg, m.joints.revolute_max_deg),
        (Some(-10.0), Some(60.0))
    );
    assert_eq!(m.drives.force_max_n, Some(5.0));
    assert_eq!(m.drives.speed_max_mps, Some(0.5));
    assert_eq!(m.drives.acceleration_max_mps2, None);
    let again = Mechanism::from_toml_str(&m.to_toml(), "again").unwrap();
    assert_eq!(again, m);
    assert!(!m.same_design(&Mechanism::paper(), 1e-12));
    for (line, field, want) in [
        (
            "spherical_max_deg = 180.0",
            "joints.spherical_max_deg",
            "below 180",
        ),
        (
            "spherical_max_deg = 0.0",
            "joints.spherical_max_deg",
            "above 0",
        ),
        (
            "spherical_max_deg = nan",
            "joints.spherical_max_deg",
            "finite",
        ),
        (
            "spherical_axis = [0, 0, 0]",
            "joints.spherical_axis",
            "length",
        ),
        ("spherical_axis = [0, 1]", "joints.spherical_axis", "3"),
        (
            "revolute_max_deg = 200.0",
            "joints.revolute_max_deg",
            "±180",
        ),
    ] {
        let bad = format!("{paper_text}\n[joints]\n{line}\n");
        let e = Mechanism::from_toml_str(&bad, "bad.toml")
            .unwrap_err()
            .to_string();
        let at = bad.lines().count();
        assert!(
            e.contains("bad.toml") && e.contains(field) && e.contains(want),
            "{line}: {e}"
        );
        assert!(e.contains(&format!(":{at}")), "{line}: no line {at} in {e}");
    }
    let crossed =
        format!("{paper_text}\n[joints]\nrevolute_min_deg = 20.0\nrevolute_max_deg = 10.0\n");
    let e = Mechanism::from_toml_str(&crossed, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joints.revolute_max_deg") && e.contains("above"),
        "{e}"
    );
    for line in [
        "force_max_n = -1.0",
        "speed_max_mps = 0.0",
        "acceleration_max_mps2 = inf",
    ] {
        let bad = format!("{paper_text}\n[drives]\n{line}\n");
        let e = Mechanism::from_toml_str(&bad, "bad.toml")
            .unwrap_err()
            .to_string();
        let field = format!("drives.{}", line.split(' ').next().unwrap());
        assert!(e.contains(&field), "{line}: {e}");
    }
    let unknown = format!("{paper_text}\n[drives]\ntorque_max = 1.0\n");
    assert!(
        Mechanism::from_toml_str(&unknown, "bad.toml")
            .unwrap_err()
            .to_string()
            .contains("torque_max")
    );
}

/// The slider forces that hold the platform at rest by the independent route: virtual work,
/// τ = J⁻ᵀ ∂V/∂q, with V the independent potential energy differentiated by central differences
/// and J the independent model's (finite differences of its slider heights).
fn independent_static_forces(mech: &Mechanism, q: &Vector3<f64>) -> Vector3<f64> {
    let dv = Vector3::from_fn(|k, _| {
        let step = 1e-6;
        let mut up = *q;
        let mut down = *q;
        up[k] += step;
        down[k] -= step;
        (common::potential_energy(mech, &up) - common::potential_energy(mech, &down)) / (2.0 * step)
    });
    common::jacobian(mech, q)
        .try_inverse()
        .expect("J regular")
        .tr_mul(&dv)
}

/// A reachable pose's class without limits, rail ends aside (the maps' rule at home height).
fn class_of(
    mech: &Mechanism,
    s: &prsviz_core::model::StaticAnalysis,
) -> prsviz_core::model::PoseClass {
    prsviz_core::model::PoseClass::of(
        mech,
        &prsviz_core::model::AnalysisOptions::default(),
        true,
        prsviz_core::model::RailEnds::Ignored,
        s.coupling.det_j,
        s.coupling.dominance_kg,
    )
}

/// Over the paper-built preset's map at home height (±39°, 3° steps), with a drive limit low
/// enough to bind (0.35 N), the limits broken at each pose are the ones the independent angles
/// and forces break, leg by leg (poses within 1e-6 of a limit skipped), and the class follows
/// the documented order: a joint beyond its range outranks the singularity's classes, a drive
/// only dominance and usable.
#[test]
fn the_limits_broken_are_the_independent_models() {
    use prsviz_core::model::{AnalysisOptions, PoseClass, RealLimits, StaticAnalysis};
    let mut mech = Mechanism::preset("paper-built").unwrap();
    mech.drives.force_max_n = Some(0.35);
    // Joints and drives alone (parts that meet: tests/formulas/interference.rs).
    mech.shapes = None;
    let real = RealLimits::of(&mech).expect("paper-built has limits");
    let j = mech.joints;
    let (cone, lo, hi) = (
        j.spherical_max_deg.unwrap(),
        j.revolute_min_deg.unwrap(),
        j.revolute_max_deg.unwrap(),
    );
    let z0 = mech.geometry.home_z_m;
    let options = AnalysisOptions::default();
    let (mut checked, mut joints, mut forces) = (0, 0, 0);
    for a in (-13..=13).map(|k| f64::from(3 * k).to_radians()) {
        for b in (-13..=13).map(|k| f64::from(3 * k).to_radians()) {
            let q = Vector3::new(a, b, z0);
            let Ok(k) = Kinematics::at(&mech, Pose::from_vector(&q)) else {
                continue;
            };
            let Ok(s) = StaticAnalysis::from_kinematics(&mech, k, &options) else {
                continue;
            };
            let got = real.at(&mech, &k, Some(&s.joint_gravity));
            let angles = independent(&mech, &q, None);
            let tau = independent_static_forces(&mech, &q);
            let near = (0..3).any(|i| {
                (angles[i][0] - cone).abs() < 1e-6
                    || (angles[i][1] - lo).abs() < 1e-6
                    || (angles[i][1] - hi).abs() < 1e-6
                    || (tau[i].abs() - 0.35).abs() < 1e-6
            });
            if near {
                continue;
            }
            let mut want: Vec<String> = Vec::new();
            for (i, [spherical, _]) in angles.iter().enumerate() {
                if *spherical > cone {
                    want.push(format!("spherical{}", i + 1));
                }
            }
            for (i, [_, revolute]) in angles.iter().enumerate() {
                if *revolute < lo || *revolute > hi {
                    want.push(format!("revolute{}", i + 1));
                }
            }
            for i in 0..3 {
                if tau[i].abs() > 0.35 {
                    want.push(format!("force{}", i + 1));
                }
            }
            let names: Vec<&str> = got.violations.iter().map(|v| v.name()).collect();
            assert_eq!(names, want, "at α = {a}, β = {b}: {:?}", got.violations);
            checked += 1;
            joints += usize::from(got.joint_broken());
            forces += usize::from(got.force_broken());
            // The class: a joint first (past the singularity's classes), a drive after them.
            let class = class_of(&mech, &s);
            let real_class = class.with_limits(&got);
            // The lazy route a map takes gives the same class, from the parts' places alone
            // (equal to the kinematics' in every field, to the bit).
            let placed = Placement::at(&mech, k.pose).unwrap();
            assert_eq!(placed, Placement::of(&k));
            assert_eq!(real.class(&mech, &placed, class, || Some(k)), real_class);
            let expected = if got.joint_broken() {
                PoseClass::JointLimit
            } else if matches!(
                class,
                PoseClass::BeyondSingularity | PoseClass::NearSingular
            ) {
                class
            } else if got.force_broken() {
                PoseClass::DriveForce
            } else {
                class
            };
            assert_eq!(real_class, expected);
            assert_eq!(real_class.is_reachable(), !got.joint_broken());
        }
    }
    // The grid has free poses, joint-limited ones and drive-limited ones.
    assert!(checked > 400, "{checked}");
    assert!(joints > 60 && joints < checked, "{joints} of {checked}");
    assert!(forces > 10, "{forces} of {checked}");
}

/// The sweep's limits are the per-pose classification's: over paper-built (±45°, 5° steps, a
/// drive limit of 0.35 N so that forces bind too, a clearance of 3.4 mm so that parts meet)
/// every CSV row's angles, clearance, `limited_by` and `reachable` are those of
/// `RealLimits::at` at its pose, its class is the per-pose class with the limits, and the
/// header has the limits' columns; the paper's CSV has none.
#[test]
fn the_sweep_classifies_as_each_pose_does() {
    use prsviz_core::model::{AnalysisOptions, PoseClass, RealLimits, StaticAnalysis};
    use prsviz_core::sweep::{Axis, SWEEP_COLUMNS, SWEEP_LIMIT_COLUMNS, write_sweep};
    let mut mech = Mechanism::preset("paper-built").unwrap();
    mech.drives.force_max_n = Some(0.35);
    mech.shapes.as_mut().unwrap().clearance_m = Some(0.0034);
    let axis = Axis {
        start: -45f64.to_radians(),
        stop: 45f64.to_radians(),
        count: 19,
    };
    let z = Axis::single(mech.geometry.home_z_m);
    let options = AnalysisOptions::default();
    let mut out = Vec::new();
    write_sweep(&mech, &axis, &axis, &z, &options, &mut out, &|_| {}).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, format!("{SWEEP_COLUMNS},{SWEEP_LIMIT_COLUMNS}"));
    let names: Vec<&str> = header.split(',').collect();
    let col = |n: &str| names.iter().position(|c| *c == n).unwrap();
    let real = RealLimits::of(&mech).unwrap();
    let (mut joint, mut parts, mut force, mut free) = (0, 0, 0, 0);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), names.len(), "{line}");
        let num = |n: &str| f[col(n)].parse::<f64>().unwrap();
        let pose = Pose::new(num("alpha"), num("beta"), num("z"));
        let Ok(k) = Kinematics::at(&mech, pose) else {
            assert_eq!(f[col("reachable")], "false");
            assert_eq!(f[col("limited_by")], "");
            assert_eq!(f[col("spherical1_deg")], "");
            continue;
        };
        let s = StaticAnalysis::from_kinematics(&mech, k, &options).ok();
        let l = real.at(&mech, &k, s.as_ref().map(|s| &s.joint_gravity));
        // Off its rails a pose is of that class first: no limit binds there.
        let g = &mech.geometry;
        let on_rails = k.legs.iter().all(|leg| {
            g.rail_min_m.is_none_or(|lo| leg.slider_height_m >= lo)
                && g.rail_max_m.is_none_or(|hi| leg.slider_height_m <= hi)
        });
        let limited_by = if on_rails { l.limited_by() } else { "" };
        assert_eq!(f[col("limited_by")], limited_by, "{line}");
        for (i, want) in l
            .angles
            .spherical_deg
            .iter()
            .chain(&l.angles.revolute_deg)
            .enumerate()
        {
            let name = SWEEP_LIMIT_COLUMNS.split(',').nth(i).unwrap();
            assert_eq!(num(name), *want, "{name} in {line}");
        }
        assert_eq!(
            num("clearance_m"),
            l.clearance.unwrap().distance_m,
            "{line}"
        );
        assert_eq!(
            f[col("reachable")] == "true",
            on_rails && !l.blocked(),
            "{line}"
        );
        if !on_rails {
            continue;
        }
        // The row's class is the pose's, limits included.
        let record = prsviz_core::sweep::SweepRecord::with_limits(
            &mech,
            &prsviz_core::sweep::analyse_tilts(
                &mech,
                &Axis::single(pose.alpha_rad),
                &Axis::single(pose.beta_rad),
                pose.z_m,
                &options,
            )[0],
            pose.z_m,
            Some(&real),
        );
        let per_pose = s.as_ref().map_or(PoseClass::Unreachable, |s| {
            class_of(&mech, s).with_limits(&l)
        });
        assert_eq!(record.class(&mech), per_pose, "{line}");
        match l.binding() {
            Some(b) if b.is_joint() => joint += 1,
            Some(b) if b.is_interference() => {
                assert_eq!(per_pose, PoseClass::Interference, "{line}");
                parts += 1
            }
            Some(_) => force += 1,
            None => free += 1,
        }
    }
    assert!(
        joint > 20 && parts > 5 && force > 5 && free > 20,
        "{joint} {parts} {force} {free}"
    );
    // Without limits the header is as it was.
    let mut out = Vec::new();
    write_sweep(
        &Mechanism::paper(),
        &axis,
        &axis,
        &z,
        &options,
        &mut out,
        &|_| {},
    )
    .unwrap();
    assert_eq!(
        String::from_utf8(out).unwrap().lines().next(),
        Some(SWEEP_COLUMNS)
    );
}

/// A map's fast verdict on the joints (`JointAngles::any_broken`, cosines against the limits')
/// is the angles' own (`violations` non-empty) at every pose, with limits set at each pose's
/// own angles and a hair either side of them (where the cosines cannot decide and the angles
/// must), on vertical and inclined rails, and with limits the cosines do not cover (one
/// revolute end, a range of 180° or more).
#[test]
fn the_fast_joint_verdict_is_the_angles() {
    use prsviz_core::model::{JointLimits, LimitCosines};
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = |lo: f64, hi: f64| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        lo + (hi - lo) * (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut counts = [0usize; 2];
    for preset in ["paper-built", "paper-rails-75deg"] {
        let mech = Mechanism::preset(preset).unwrap();
        let housings = Housings::of(&mech);
        for _ in 0..400 {
            let pose = Pose::new(
                uniform(-0.8, 0.8),
                uniform(-0.8, 0.8),
                mech.geometry.home_z_m + uniform(-0.01, 0.01),
            );
            let Ok(placed) = Placement::at(&mech, pose) else {
                continue;
            };
            let angles = JointAngles::placed(&mech, &placed, &housings);
            let leg = (uniform(0.0, 3.0) as usize).min(2);
            let (s, r) = (angles.spherical_deg[leg], angles.revolute_deg[leg]);
            for hair in [0.0, 1e-12, -1e-12, 1e-7, -1e-7, 3.0, -3.0] {
                let candidates = [
                    JointLimits {
                        spherical_max_deg: Some(s + hair),
                        ..Default::default()
                    },
                    JointLimits {
                        revolute_min_deg: Some(r + hair),
                        revolute_max_deg: Some(r + 40.0),
                        ..Default::default()
                    },
                    JointLimits {
                        revolute_min_deg: Some(r - 40.0),
                        revolute_max_deg: Some(r + hair),
                        ..Default::default()
                    },
                    JointLimits {
                        spherical_max_deg: Some(s + 10.0),
                        revolute_min_deg: Some(r + hair),
                        ..Default::default()
                    },
                    JointLimits {
                        revolute_min_deg: Some(r + hair - 100.0),
                        revolute_max_deg: Some(r + hair + 100.0),
                        ..Default::default()
                    },
                ];
                for limits in candidates {
                    let cosines = LimitCosines::of(&limits);
                    let fast =
                        JointAngles::any_broken(&mech, &placed, &housings, &limits, &cosines);
                    let want = !angles.violations(&limits).is_empty();
                    assert_eq!(fast, want, "{preset} {pose:?} {limits:?}");
                    counts[usize::from(want)] += 1;
                }
            }
        }
    }
    assert!(counts[0] > 1000 && counts[1] > 1000, "{counts:?}");
}
