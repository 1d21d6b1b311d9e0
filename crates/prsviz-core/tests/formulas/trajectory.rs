//! Trajectory files: expressions and their exact derivatives, keyframes, validation, errors.

use prsviz_core::model::Mechanism;
use prsviz_core::trajectory::check::{CheckOptions, ProblemKind, check};
use prsviz_core::trajectory::expr::Expr;
use prsviz_core::trajectory::keyframes::{Interpolation, Keyframes};
use prsviz_core::trajectory::{self, Trajectory, TrajectoryFile};

/// Central differences of the value (step 1e-5: error ~1e-10 × third derivative, rounding
/// ~1e-11) and second differences (step 1e-4: error ~1e-8 × fourth derivative, rounding ~1e-8).
fn fd(f: impl Fn(f64) -> f64, t: f64) -> (f64, f64) {
    let h1 = 1e-5;
    let h2 = 1e-4;
    (
        (f(t + h1) - f(t - h1)) / (2.0 * h1),
        (f(t + h2) - 2.0 * f(t) + f(t - h2)) / (h2 * h2),
    )
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn expression_derivatives_match_finite_differences() {
    let cases = [
        "0.084846 + 0.005*t^3",
        "0.12*sin(2*pi*t/3)",
        "cos(t)*exp(-t/2) - tan(t/4)",
        "asin(t/4) + acos(t/5) + atan(3*t)",
        "ln(1 + t^2) + sqrt(t + 1) + abs(t - 0.3)",
        "t^t + 2^(-t) + (t + 1)^-1.5",
        "deg(10)*sin(t) / (2 + cos(3*t))",
        "-t^2 + +t - -1",
    ];
    for src in cases {
        let e = Expr::parse(src).unwrap();
        for k in 0..9 {
            let t = 0.37 + 0.29 * k as f64;
            let j = e.eval(t);
            let (d1, d2) = fd(|x| e.eval(x).value, t);
            assert!(
                close(j.d1, d1, 1e-7),
                "{src} at t = {t}: d1 {} vs FD {d1}",
                j.d1
            );
            assert!(
                close(j.d2, d2, 1e-5),
                "{src} at t = {t}: d2 {} vs FD {d2}",
                j.d2
            );
        }
    }
}

#[test]
fn precedence_and_constants() {
    let at = |s: &str, t: f64| Expr::parse(s).unwrap().eval(t).value;
    assert_eq!(at("-t^2", 2.0), -4.0);
    assert_eq!(at("2^3^2", 0.0), 512.0);
    assert_eq!(at("2*3+4", 0.0), 10.0);
    assert_eq!(at("2*(3+4)", 0.0), 14.0);
    assert_eq!(at("8/2/2", 0.0), 2.0);
    assert_eq!(at("2^-1", 0.0), 0.5);
    assert_eq!(at("1.5e-3*t", 2.0), 3e-3);
    assert_eq!(at("pi", 0.0), std::f64::consts::PI);
    assert_eq!(at("deg(180)", 0.0), std::f64::consts::PI);
    let j = Expr::parse("deg(t)").unwrap().eval(1.0);
    assert_eq!(j.d1, std::f64::consts::PI / 180.0);
}

#[test]
fn expression_errors_point_at_the_position() {
    let err = |s: &str| Expr::parse(s).unwrap_err();
    let e = err("0.12*sine(t)");
    assert_eq!(e.column, 6);
    assert!(e.message.contains("unknown function `sine`"), "{e}");
    let e = err("2*x + t");
    assert_eq!(e.column, 3);
    assert!(e.message.contains("unknown variable `x`"), "{e}");
    let e = err("sin(t");
    assert_eq!(e.column, 6);
    assert!(e.message.contains("missing `)`"), "{e}");
    let e = err("2 ** t");
    assert_eq!(e.column, 4);
    let e = err("t + ");
    assert_eq!(e.column, 5);
    assert!(e.message.contains("found the end"), "{e}");
    let e = err("t $ 2");
    assert_eq!(e.column, 3);
    assert!(e.message.contains("unexpected character `$`"), "{e}");
    let e = err("(t))");
    assert_eq!(e.column, 4);
    let e = err("sqrt t");
    assert!(
        e.message.contains("needs its argument in parentheses"),
        "{e}"
    );
    assert_eq!(e.pointer("sqrt t"), "  sqrt t\n  ^");
    // Deep nesting is refused, not a stack overflow.
    let deep = "(".repeat(10_000) + "t" + &")".repeat(10_000);
    assert!(err(&deep).message.contains("nested more than"));
}

#[test]
fn cubic_spline_is_c2_and_interpolates() {
    let pts = [(0.0, 0.0), (0.7, 0.3), (1.5, -0.2), (2.0, 0.1), (3.0, 0.0)];
    let k = Keyframes::new(&pts, Interpolation::Cubic).unwrap();
    let eps = 1e-9;
    for &(t, v) in &pts {
        assert!((k.eval(t).value - v).abs() < 1e-15);
    }
    for &(t, _) in &pts[1..pts.len() - 1] {
        let (l, r) = (k.eval(t - eps), k.eval(t + eps));
        assert!((l.value - r.value).abs() < 1e-8);
        assert!((l.d1 - r.d1).abs() < 1e-7, "velocity jumps at {t}");
        assert!((l.d2 - r.d2).abs() < 1e-6, "acceleration jumps at {t}");
    }
    // Natural ends.
    assert!(k.eval(0.0 + 1e-12).d2.abs() < 1e-9);
    assert!(k.eval(3.0 - 1e-12).d2.abs() < 1e-9);
    for t in [0.3, 1.1, 1.8, 2.5] {
        let j = k.eval(t);
        let (d1, d2) = fd(|x| k.eval(x).value, t);
        assert!(close(j.d1, d1, 1e-8) && close(j.d2, d2, 1e-5), "t = {t}");
    }
}

#[test]
fn smoothstep_rests_at_keyframes_and_linear_is_continuous() {
    let pts = [(0.0, 1.0), (2.0, 3.0), (3.0, -1.0)];
    let s = Keyframes::new(&pts, Interpolation::Smoothstep).unwrap();
    for &(t, v) in &pts {
        let j = s.eval(t);
        assert!((j.value - v).abs() < 1e-15 && j.d1.abs() < 1e-15);
    }
    for t in [0.5, 1.3, 2.4] {
        let j = s.eval(t);
        let (d1, d2) = fd(|x| s.eval(x).value, t);
        assert!(close(j.d1, d1, 1e-8) && close(j.d2, d2, 1e-5), "t = {t}");
    }
    let l = Keyframes::new(&pts, Interpolation::Linear).unwrap();
    assert!((l.eval(2.0 - 1e-12).value - l.eval(2.0).value).abs() < 1e-10);
    assert_eq!(l.eval(1.0).d1, 1.0);
    assert_eq!(l.eval(1.0).d2, 0.0);
    // Held before the first and after the last keyframe.
    assert_eq!(l.eval(-1.0).value, 1.0);
    assert_eq!(l.eval(9.0).value, -1.0);
}

#[test]
fn keyframes_must_increase() {
    let e = Keyframes::new(&[(0.0, 0.0), (1.0, 1.0), (1.0, 2.0)], Interpolation::Linear)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("keyframe 2 at t = 1 s is not after keyframe 1"),
        "{e}"
    );
    let e = Keyframes::new(&[(1.0, 0.0), (0.5, 1.0)], Interpolation::Cubic).unwrap_err();
    assert!(e.to_string().contains("keyframe 1"), "{e}");
    assert!(Keyframes::new(&[], Interpolation::Cubic).is_err());
}

fn file(body: &str) -> String {
    format!("name = \"test\"\nduration = 3.0\n{body}")
}

fn load_err(text: &str) -> String {
    TrajectoryFile::from_toml_str(text, "t.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn file_errors_name_the_line_and_field() {
    let e = load_err(&file("alpha = \"0.12*sine(t)\"\nbeta = 0\nz = 0.08"));
    assert!(
        e.starts_with(
            "t.toml:3: field `alpha`: expression error at column 6: unknown function `sine`"
        ),
        "{e}"
    );
    assert!(e.contains("  0.12*sine(t)\n       ^"), "{e}");
    let e = load_err(&file("alpha = 0\nbeta = \"2*q\"\nz = 0.08"));
    assert!(
        e.contains("t.toml:4: field `beta`") && e.contains("unknown variable `q`"),
        "{e}"
    );
    let e = load_err("duration = 0\nalpha = 0\nbeta = 0\nz = 0.08");
    assert!(
        e.contains("t.toml:1: field `duration`: must be a positive number of seconds, got 0"),
        "{e}"
    );
    let e = load_err("duration = -2\nalpha = 0\nbeta = 0\nz = 0.08");
    assert!(e.contains("got -2"), "{e}");
    let e = load_err(&file(
        "alpha = 0\nbeta = 0\n[z]\ninterpolation = \"cubic\"\nkeyframes = [[0, 0.08], [2, 0.09], [1, 0.1]]",
    ));
    assert!(
        e.contains("field `z`: keyframe 2 at t = 1 s is not after keyframe 1 at t = 2 s"),
        "{e}"
    );
    let e = load_err(&file(
        "alpha = 0\nbeta = 0\n[z]\ninterpolation = \"cubic\"\nkeyframes = [[0, 0.08], [0, 0.09]]",
    ));
    assert!(e.contains("not after"), "{e}");
    let e = load_err(&file(
        "alpha = 0\nbeta = 0\n[z]\ninterpolation = \"spline\"\nkeyframes = [[0, 0.08]]",
    ));
    assert!(e.contains("unknown variant `spline`"), "{e}");
    let e = load_err(&file("alpha = 0\nbeta = 0\nz = true"));
    assert!(
        e.contains("field `z`: expected a number, an expression"),
        "{e}"
    );
    let e = load_err(&file("alpha = 0\nbeta = 0"));
    assert!(e.contains("missing field `z`"), "{e}");
    let e = load_err(&file("alpha = 0\nbeta = 0\nz = 0.08\ncolour = 1"));
    assert!(e.contains("colour"), "{e}");
    let e = load_err("duration = = 1");
    assert!(e.starts_with("t.toml:1:"), "{e}");
}

#[test]
fn degrees_in_keyframes_and_expressions_agree() {
    let text = file(
        "beta = \"deg(12)*t/3\"\nz = 0.084846\n[alpha]\ninterpolation = \"linear\"\nunit = \"deg\"\nkeyframes = [[0, 0], [3, 12]]",
    );
    let f = TrajectoryFile::from_toml_str(&text, "d.toml").unwrap();
    let s = f.sample(1.5);
    assert!((s.pose.alpha_rad - 6f64.to_radians()).abs() < 1e-15);
    assert!((s.pose.alpha_rad - s.pose.beta_rad).abs() < 1e-15);
    assert!((s.q_dot.x - s.q_dot.y).abs() < 1e-15);
    let e = load_err(&file(
        "alpha = 0\nbeta = 0\n[z]\ninterpolation = \"linear\"\nunit = \"deg\"\nkeyframes = [[0, 0]]",
    ));
    assert!(e.contains("applies to α and β only"), "{e}");
}

#[test]
fn check_reports_intervals_legs_and_nan_with_t() {
    let mech = Mechanism::paper();
    // α = −8 t² degrees reaches −72° at t = 3 s, well past the reach of the legs.
    let text = file("alpha = \"-deg(8*t^2)\"\nbeta = 0\nz = \"0.084846 + 0.001*ln(t + 1)\"");
    let f = TrajectoryFile::from_toml_str(&text, "c.toml").unwrap();
    let r = check(
        &mech,
        &f,
        &CheckOptions {
            samples: 301,
            ..Default::default()
        },
    );
    assert!(!r.is_usable());
    let unreachable: Vec<_> = r
        .errors()
        .filter(|i| matches!(i.kind, ProblemKind::Unreachable { .. }))
        .collect();
    assert!(!unreachable.is_empty(), "{r}");
    // It passes det J = 0 (α ≈ −38.7° at β = 0) at t ≈ 2.20 s, the first error, and −51° (the
    // reach) at t ≈ 2.52 s, staying beyond both.
    let first = r.first_error().unwrap();
    assert_eq!(first.kind, ProblemKind::BeyondSingularity, "{r}");
    assert!(
        first.t_start_secs > 2.15 && first.t_start_secs < 2.25,
        "{r}"
    );
    let reach = unreachable[0];
    assert!(reach.t_start_secs > 2.45 && reach.t_start_secs < 2.6, "{r}");
    assert_eq!(reach.t_end_secs, 3.0);
    assert!(r.to_string().contains("leg 1 unreachable for t ∈ ["), "{r}");
    // Dominance fails before the leg goes out of reach: a warning interval with its legs.
    assert!(
        r.warnings()
            .any(|i| matches!(i.kind, ProblemKind::DominanceFails { .. })),
        "{r}"
    );

    // ln(t − 1) is undefined up to t = 1 (NaN before, −∞ at 1).
    let text = file("alpha = 0\nbeta = 0\nz = \"0.084846 + 0.001*ln(t - 1)\"");
    let f = TrajectoryFile::from_toml_str(&text, "nan.toml").unwrap();
    let r = check(
        &mech,
        &f,
        &CheckOptions {
            samples: 31,
            ..Default::default()
        },
    );
    let nan = r
        .errors()
        .find(|i| i.kind == ProblemKind::NonFinite)
        .unwrap();
    assert_eq!(nan.t_start_secs, 0.0);
    assert_eq!(nan.t_end_secs, 1.0);
    assert!(nan.first.contains("z = NaN"), "{nan}");
}

#[test]
fn builtins_load_and_are_usable() {
    let mech = Mechanism::paper();
    let builtins = trajectory::builtins().unwrap();
    assert_eq!(builtins.len(), trajectory::BUILTIN_FILES.len());
    for b in builtins {
        assert!(!b.description.is_empty());
        let r = check(&mech, b, &CheckOptions::default());
        assert!(r.is_usable(), "{r}");
        if b.name != "edge-sweep" {
            assert!(r.intervals.is_empty(), "{r}");
        } else {
            assert!(
                r.warnings().count() > 0,
                "edge-sweep should reach M_i ≤ 0: {r}"
            );
        }
    }
    // eq. 29 as a file is the closed form it replaced.
    let eq29 = trajectory::builtin("paper-eq29").unwrap();
    let s = eq29.sample(2.0);
    assert_eq!(s.pose.z_m, 0.084846 + 0.005 * 8.0);
    assert!((s.q_dot.z - 0.015 * 4.0).abs() < 1e-16);
    assert!((s.q_ddot.z - 0.03 * 2.0).abs() < 1e-16);
    let eq23 = trajectory::builtin("paper-eq23").unwrap();
    assert!((eq23.sample(1.5).pose.alpha_rad - std::f64::consts::PI * 1.5 / 90.0).abs() < 1e-16);
}

/// `check` with a built machine's limits (paper-built: 30° ball joints, 0.5 m/s, 5 m/s²): a heave
/// z = z0 + 0.02 sin(40 t) at zero tilt moves every slider as z does (vertical rails), so its
/// worst speed is 0.02·40 = 0.8 m/s and its worst acceleration 0.02·40² = 32 m/s², both beyond
/// the drives' and reported per leg with their worst values; the ball joints stay centred, and
/// the forces (about a third of the moving mass times g + 32 m/s², 1.4 N) within 5 N. edge-sweep
/// (α to −36°) takes leg 1's ball joint past its cone: an error with the worst angle; with thick
/// links, link 1 into the platform. The paper's mechanism, with no limits, reports none of these.
#[test]
fn check_reports_a_built_machines_limits_with_their_worst_values() {
    let built = Mechanism::preset("paper-built").unwrap();
    let options = CheckOptions::default();
    let heave = TrajectoryFile::from_toml_str(
        "name = \"fast-heave\"\nduration = 1\nalpha = 0\nbeta = 0\nz = \"0.084846 + 0.02*sin(40*t)\"\n",
        "heave.toml",
    )
    .unwrap();
    let r = check(&built, &heave, &options);
    assert!(!r.is_usable(), "{r}");
    for leg in 1..=3 {
        for (kind, worst) in [
            (ProblemKind::DriveSpeed { leg }, 0.8),
            (ProblemKind::DriveAcceleration { leg }, 32.0),
        ] {
            let runs: Vec<_> = r.errors().filter(|i| i.kind == kind).collect();
            assert!(!runs.is_empty(), "no {kind}: {r}");
            // The largest over every run, from the worst sample's message and its excess.
            let largest = runs.iter().map(|i| i.worst_excess).fold(0.0, f64::max);
            let limit = if worst == 0.8 { 0.5 } else { 5.0 };
            assert!(
                (largest * limit - worst).abs() < 1e-3 * worst,
                "{kind}: worst {} against {worst}",
                largest * limit
            );
            assert!(
                runs[0].worst.as_ref().unwrap().1.contains("beyond its"),
                "{r}"
            );
        }
        assert!(
            !r.intervals.iter().any(|i| matches!(
                i.kind,
                ProblemKind::DriveForce { .. } | ProblemKind::SphericalLimit { .. }
            )),
            "{r}"
        );
    }
    assert!(r.to_string().contains("; worst at t = "), "{r}");
    let sweep = trajectory::resolve("edge-sweep").unwrap();
    let r = check(&built, &sweep, &options);
    let cone = r
        .errors()
        .find(|i| i.kind == ProblemKind::SphericalLimit { leg: 1 })
        .unwrap_or_else(|| panic!("{r}"));
    let (_, worst) = cone.worst.as_ref().unwrap();
    assert!(worst.starts_with("leg 1's spherical joint at "), "{worst}");
    assert!(cone.worst_excess > 0.0);
    // With links 9 mm across (the joints' and drives' limits left out), edge-sweep takes link
    // 1 into the platform: an interference error, its worst the deepest, as the pose reports.
    let mut thick = built.clone();
    thick.joints = Default::default();
    thick.drives = Default::default();
    thick.shapes.as_mut().unwrap().link_radius_m = Some(0.0045);
    let r = check(&thick, &sweep, &options);
    let meets = r
        .errors()
        .find(|i| matches!(i.kind, ProblemKind::Interference { .. }))
        .unwrap_or_else(|| panic!("{r}"));
    let ProblemKind::Interference { pair } = meets.kind else {
        unreachable!()
    };
    assert_eq!(pair.name(), "link1-platform", "{r}");
    assert_eq!(meets.kind.to_string(), "link 1 meets the platform");
    let (t, worst) = meets.worst.as_ref().unwrap();
    let real = prsviz_core::model::RealLimits::of(&thick).unwrap();
    let k = prsviz_core::model::Kinematics::at(&thick, sweep.sample(*t).pose).unwrap();
    let at_worst = real.at(&thick, &k, None);
    let c = at_worst.clearance.unwrap();
    assert_eq!(c.pair, pair);
    assert!(
        (meets.worst_excess - (0.001 - c.distance_m)).abs() < 1e-15,
        "{r}"
    );
    assert!(worst.contains("link 1 and the platform"), "{worst}");
    // The paper: none of the limits' kinds.
    for traj in [&heave, &sweep] {
        let r = check(&Mechanism::paper(), traj, &options);
        assert!(r.intervals.iter().all(|i| i.worst.is_none()), "{r}");
    }
}
