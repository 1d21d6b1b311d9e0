//! Bad input and faults, one test per class: every one gets a clear error (or correct output),
//! a non-zero exit, no panic and no partial output.

use std::path::Path;
use std::process::Command;

use crate::binary::{fails, ok, prsviz};
use prsviz_core::model::Mechanism;
use prsviz_core::sweep::Axis;
use prsviz_core::trajectory::expr::{Expr, MAX_EXPR_CHARS, MAX_NESTING};
use prsviz_core::trajectory::keyframes::{Interpolation, Keyframes};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

use crate::binary::gpu_tests_skipped;

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

// 1. Long and deeply built expressions.

#[test]
fn long_expressions_evaluate_in_a_loop() {
    // 200 000 terms: a tree of this depth overflowed the stack when evaluated or dropped.
    let n = 200_000;
    let text = vec!["0.0001*t"; n].join("+");
    let e = Expr::parse(&text).unwrap();
    let j = e.eval(2.0);
    // Σ 0.0001·t = 20 t: value 40, d/dt 20, d²/dt² 0 (to the rounding of 2e5 additions).
    assert!((j.value - 40.0).abs() < 1e-9, "{}", j.value);
    assert!((j.d1 - 20.0).abs() < 1e-9, "{}", j.d1);
    assert_eq!(j.d2, 0.0);
    // A long constant part folds to one instruction.
    let constant = vec!["1"; n].join("+") + "+t";
    let e = Expr::parse(&constant).unwrap();
    assert_eq!(e.program_len(), 3);
    assert_eq!(e.eval(0.5).value, n as f64 + 0.5);
    // The same expression through a trajectory file and the binary.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.toml");
    std::fs::write(
        &path,
        format!("duration = 1\nalpha = \"{}\"\nbeta = 0\nz = 0.084846\n", {
            vec!["0.000001*t"; n].join("+")
        }),
    )
    .unwrap();
    let out = ok(&["check", path.to_str().unwrap(), "--samples", "11"]);
    assert!(out.contains("ok: every sample is reachable"), "{out}");
}

#[test]
fn nesting_and_length_have_documented_limits() {
    let deep = |n: usize| format!("{}t{}", "(".repeat(n), ")".repeat(n));
    // Within the limit it parses; one deeper is refused with the limit named.
    assert!(Expr::parse(&deep(MAX_NESTING - 1)).is_ok());
    let e = Expr::parse(&deep(100_000)).unwrap_err();
    assert!(
        e.message
            .contains(&format!("nested more than {MAX_NESTING} deep")),
        "{e}"
    );
    for text in [
        "-".repeat(100_000) + "t",
        "sin(".repeat(100_000) + "t" + &")".repeat(100_000),
        "2^".repeat(100_000) + "t",
    ] {
        let e = Expr::parse(&text).unwrap_err();
        assert!(e.message.contains("nested more than"), "{e}");
        // The pointer shows the part around the column, not 100 000 characters.
        assert!(e.pointer(&text).len() < 400);
    }
    let e = Expr::parse(&"t".repeat(MAX_EXPR_CHARS + 1)).unwrap_err();
    assert!(
        e.message.contains(&format!("at most {MAX_EXPR_CHARS}")),
        "{e}"
    );
}

#[test]
fn compiled_expressions_keep_exact_derivatives() {
    // Constant sub-expressions fold; what varies keeps its exact jets.
    let e = Expr::parse("(2*3)^2*t^(1+1) + sin(pi/2)*t + 2^3^2").unwrap();
    let j = e.eval(3.0);
    assert_eq!(j.value, 36.0 * 9.0 + 3.0 + 512.0);
    assert_eq!(j.d1, 36.0 * 6.0 + 1.0);
    assert_eq!(j.d2, 72.0);
    // A varying exponent goes through exp(y ln x): d/dt t^t = t^t (ln t + 1).
    let j = Expr::parse("t^(t)").unwrap().eval(2.0);
    assert!((j.d1 - 4.0 * (2f64.ln() + 1.0)).abs() < 1e-12);
}

// 2. Counts that size memory.

#[test]
fn absurd_counts_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("long.toml");
    std::fs::write(
        &long,
        "duration = 1e10\nfps = 100\nalpha = 0\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let frames = dir.path().join("frames");
    let err = fails(&[
        "render",
        "--trajectory",
        long.to_str().unwrap(),
        "--out",
        frames.to_str().unwrap(),
    ]);
    assert!(
        err.contains("frames, more than the limit of 100000") && err.contains("--frames"),
        "{err}"
    );
    assert!(!frames.exists());
    // The GIF's pixels are bounded too.
    let err = fails(&[
        "render",
        "--trajectory",
        "tilt-circle",
        "--frames",
        "100000",
        "--gif",
        dir.path().join("a.gif").to_str().unwrap(),
        "--gif-width",
        "4096",
        "--out",
        frames.to_str().unwrap(),
    ]);
    assert!(err.contains("more than the limit of 268435456"), "{err}");
    let err = fails(&[
        "render",
        "--trajectory",
        "tilt-circle",
        "--frames",
        "100001",
        "--out",
        "x",
    ]);
    assert!(err.contains("100001 is not in 1..=100000"), "{err}");
    let err = fails(&[
        "export",
        "--trajectory",
        "tilt-circle",
        "--samples",
        "1000001",
        "--out",
        "x.csv",
    ]);
    assert!(err.contains("1000001 is not in 1..=1000000"), "{err}");
    let err = fails(&["check", "tilt-circle", "--samples", "100000000"]);
    assert!(err.contains("is not in 2..=10000000"), "{err}");
    let err = fails(&["sweep", "--alpha", "0:1:1000001", "--out", "x.csv"]);
    assert!(
        err.contains("COUNT: 1000001 is more than the limit of 1000000"),
        "{err}"
    );
    let err = fails(&[
        "sweep",
        "--alpha",
        "0:0.1:100000",
        "--beta",
        "0:0.1:100000",
        "--out",
        "x.csv",
    ]);
    assert!(err.contains("more than the limit of 1000000"), "{err}");
    let err = fails(&[
        "plot",
        "ici-map",
        "--alpha",
        "0:0.1:10000",
        "--beta",
        "0:0.1:10000",
        "--out",
        "x.png",
    ]);
    assert!(err.contains("the plot's cells"), "{err}");
    let err = fails(&["render", "--size", "100000x10", "--out", "x.png"]);
    assert!(err.contains("each side must be 16 to 8192 pixels"), "{err}");
    // A trajectory file's own counts.
    let hint = dir.path().join("hint.toml");
    std::fs::write(
        &hint,
        "duration = 1\nsamples = 1000000000000\nalpha = 0\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let err = fails(&[
        "export",
        "--trajectory",
        hint.to_str().unwrap(),
        "--out",
        "x.csv",
    ]);
    assert!(
        err.contains("hint.toml:2: field `samples`: must be 1 to 1000000"),
        "{err}"
    );
    // A file larger than the source limit is refused unread.
    let huge = dir.path().join("huge.toml");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(prsviz_core::limits::MAX_SOURCE_BYTES + 1)
        .unwrap();
    let err = fails(&["check", huge.to_str().unwrap()]);
    assert!(err.contains("is larger than 16777216 bytes"), "{err}");
    assert_eq!(
        files_in(dir.path()),
        ["hint.toml", "huge.toml", "long.toml"]
    );
}

// 3. Numbers on the command line.

#[test]
fn every_numeric_argument_is_checked_where_it_is_parsed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--distance", "0"], "the distance must be positive"),
        (vec!["--distance", "-1"], "the distance must be positive"),
        (vec!["--distance", "nan"], "not a finite number"),
        (vec!["--elevation", "nan"], "not a finite number"),
        (vec!["--elevation", "95"], "between -89 and 89"),
        (vec!["--azimuth", "inf"], "not a finite number"),
        (
            vec!["--target", "0,nan,0"],
            "every coordinate must be finite",
        ),
        (
            vec!["--gif-width", "0"],
            "each side must be 16 to 8192 pixels",
        ),
        (vec!["--ici-range", "0:nan"], "MIN and MAX must be finite"),
        (vec!["--alpha", "nan"], "not a finite angle"),
        (vec!["--z", "inf"], "not a finite length"),
    ] {
        let mut all = vec!["render", "--out", out];
        all.extend(args.iter());
        let o = prsviz(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{all:?}: {err}");
    }
    let err = fails(&["view", "--exit-after", "nan"]);
    assert!(err.contains("positive number of seconds"), "{err}");
    let err = fails(&["render", "--gif", "a.gif", "--out", out]);
    assert!(
        err.contains("--gif applies to a trajectory's frames"),
        "{err}"
    );
    assert!(files_in(dir.path()).is_empty());
}

// 4. Rail ends.

#[test]
fn poses_beyond_the_rail_ends_are_unreachable() {
    let err = fails(&["pose", "--z", "-1"]);
    assert!(
        err.contains("leg 1 cannot reach: the slider would sit at h = -1.03485 m, below the rail's lower end at 0.012 m"),
        "{err}"
    );
    let err = fails(&["pose", "--z", "100"]);
    assert!(err.contains("above the rail's upper end at 0.2 m"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let low = dir.path().join("low.toml");
    std::fs::write(&low, "duration = 1\nalpha = 0\nbeta = 0\nz = 0.01\n").unwrap();
    let o = prsviz(&["check", low.to_str().unwrap()]);
    assert!(!o.status.success());
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("error:   leg 1 unreachable")
            && report.contains("below the rail's lower end"),
        "{report}"
    );
    // Every preset has rail ends, and the renderer draws the rails to exactly them.
    for (name, _) in prsviz_core::model::mechanism::PRESETS {
        let m = Mechanism::preset(name).unwrap();
        let (lo, hi) = (
            m.geometry.rail_min_m.unwrap(),
            m.geometry.rail_max_m.unwrap(),
        );
        let p = prsviz_render::scene::Proportions::of(&m, Some(10.0));
        let half = p.slider_half_m.z;
        assert_eq!(p.rail_top_m, hi as f32 + half, "{name}");
        assert_eq!(
            p.rail_stops_m,
            [Some(lo as f32 - half), Some(hi as f32 + half)]
        );
        // The drawn sizes are the interference check's (the core's, in f64) to f32 rounding.
        let s = prsviz_core::model::shapes::Shapes::of(&m);
        for (drawn, checked) in [
            (p.link_radius_m, s.link_radius_m),
            (p.joint_radius_m, s.joint_radius_m),
            (p.rail_radius_m, s.rail_radius_m),
            (p.slider_half_m.x, s.slider_half_m.x),
            (p.slider_half_m.y, s.slider_half_m.y),
            (p.slider_half_m.z, s.slider_half_m.z),
            (p.revolute_radius_m, s.revolute_radius_m),
            (p.revolute_half_length_m, s.revolute_half_length_m),
            (p.platform_radius_m, s.platform_radius_m),
            (p.platform_thickness_m, s.platform_thickness_m),
            (p.platform_offset_m, s.platform_offset_m),
            (p.base_radius_m, s.base_radius_m),
            (p.base_thickness_m, s.base_thickness_m),
            (p.rail_top_m, s.rail_top_m(&m.geometry, Some(10.0))),
        ] {
            assert!(
                (f64::from(drawn) - checked).abs() <= 1e-6 * checked,
                "{name}: drawn {drawn} against {checked}"
            );
        }
        // The lower stop stands on the base plate (z = 0), not below it.
        assert!(p.rail_stops_m[0].unwrap() >= 0.0);
    }
}

// 5. Keyframe ends.

/// Second-order one-sided differences at an end: f'(a) ≈ (−3f(a) + 4f(a+h) − f(a+2h)) / 2h.
fn one_sided(f: impl Fn(f64) -> f64, a: f64, h: f64) -> f64 {
    (-3.0 * f(a) + 4.0 * f(a + h) - f(a + 2.0 * h)) / (2.0 * h)
}

#[test]
fn keyframe_ends_take_the_curves_one_sided_derivatives() {
    let points = [(0.0, 0.0), (1.0, 0.2), (2.5, -0.1), (3.0, 0.05)];
    for interp in [
        Interpolation::Linear,
        Interpolation::Cubic,
        Interpolation::Smoothstep,
    ] {
        let k = Keyframes::new(&points, interp).unwrap();
        let h = 1e-5;
        let start = k.eval(0.0);
        let end = k.eval(3.0);
        let fd_start = one_sided(|t| k.eval(t).value, 0.0, h);
        let fd_end = -one_sided(|t| k.eval(3.0 - t).value, 0.0, h);
        assert!(
            (start.d1 - fd_start).abs() < 1e-6,
            "{interp:?}: {} vs {fd_start}",
            start.d1
        );
        assert!(
            (end.d1 - fd_end).abs() < 1e-6,
            "{interp:?}: {} vs {fd_end}",
            end.d1
        );
        // Just inside the ends the curve agrees with its end values (continuity from inside).
        let inside = k.eval(1e-9);
        assert!((inside.d1 - start.d1).abs() < 1e-6 && (inside.d2 - start.d2).abs() < 1e-5);
        let inside = k.eval(3.0 - 1e-9);
        assert!((inside.d1 - end.d1).abs() < 1e-6 && (inside.d2 - end.d2).abs() < 1e-5);
        // Beyond the ends the value holds.
        assert_eq!(k.eval(-1.0).d1, 0.0);
        assert_eq!(k.eval(4.0).d1, 0.0);
    }
    // The linear and cubic ends move: zero there was the defect.
    let k = Keyframes::new(&points, Interpolation::Linear).unwrap();
    assert_eq!(k.eval(0.0).d1, 0.2);
    assert!((k.eval(3.0).d1 - 0.3).abs() < 1e-12);
}

#[test]
fn export_end_rows_follow_the_curve() {
    let text = "duration = 3\nalpha = { interpolation = \"cubic\", unit = \"deg\", keyframes = \
                [[0, 0], [1, 6], [2.5, -4], [3, 2]] }\nbeta = 0\nz = 0.084846\n";
    let traj = TrajectoryFile::from_toml_str(text, "ends.toml").unwrap();
    let mech = Mechanism::paper();
    let row = |t: f64| prsviz_core::export::ExportRecord::at(&mech, &traj, t).unwrap();
    for (end, inward) in [(0.0, 1.0), (3.0, -1.0)] {
        let r = row(end);
        let s = traj.sample(end);
        assert!(s.q_dot.x.abs() > 0.01, "α̇ at t = {end} is {}", s.q_dot.x);
        // ḣ = J q̇ from the curve's analytic derivative ...
        let k = prsviz_core::model::Kinematics::at(&mech, s.pose).unwrap();
        let hd = k.jacobian * s.q_dot;
        assert!((r.hd1 - hd.x).abs() < 1e-15 && (r.hd2 - hd.y).abs() < 1e-15);
        // ... and against differences of the heights at interior samples.
        let h = 1e-5;
        let fd = inward * one_sided(|d| row(end + inward * d).h1, 0.0, h);
        assert!((r.hd1 - fd).abs() < 1e-7, "t = {end}: ḣ1 {} vs {fd}", r.hd1);
        // The force is continuous into the interior (it jumped before).
        let next = row(end + inward * 1e-7);
        assert!(
            (r.tau1 - next.tau1).abs() < 1e-5,
            "{} vs {}",
            r.tau1,
            next.tau1
        );
    }
}

// 6. No `error:` noise from Mesa.

#[test]
fn a_successful_render_without_a_runtime_folder_prints_no_error() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("still.png");
    let o = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(["render", "--size", "64x48", "--out", out.to_str().unwrap()])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.to_lowercase().contains("error"), "{err}");
    assert!(out.exists());
}

// 7. Stale and mixed output; numbers for people.

#[test]
fn a_frames_folder_with_old_frames_needs_overwrite() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    for k in 0..5 {
        std::fs::write(frames.join(format!("frame_{k:05}.png")), b"old").unwrap();
    }
    std::fs::write(frames.join("notes.txt"), b"mine").unwrap();
    let base = [
        "render",
        "--trajectory",
        "tilt-circle",
        "--frames",
        "3",
        "--size",
        "64x48",
        "--out",
    ];
    let mut args = base.to_vec();
    args.push(frames.to_str().unwrap());
    let err = fails(&args);
    assert!(
        err.contains("is not empty (6 files, 5 of them frames of an earlier run)")
            && err.contains("--overwrite"),
        "{err}"
    );
    args.push("--overwrite");
    ok(&args);
    assert_eq!(
        files_in(&frames),
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "notes.txt"
        ]
    );
    assert_ne!(
        std::fs::read(frames.join("frame_00000.png")).unwrap(),
        b"old"
    );
}

#[test]
fn numbers_in_messages_are_printed_for_people() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("far.toml");
    let text = prsviz_core::model::mechanism::PRESETS[0]
        .1
        .replace("link_length_m = 0.040", "link_length_m = 0.001");
    std::fs::write(&bad, text).unwrap();
    let err = fails(&["pose", "--mechanism", bad.to_str().unwrap()]);
    assert!(err.contains("|R − r| = 0.01964 m"), "{err}");
    assert!(!err.contains("0.0196399"), "{err}");
}

// 8. Interrupted runs.

/// How long a test waits for a child process to reach a state before calling it a hang: the
/// debug binary starts in well under a second on an idle machine; only a hang reaches this.
const HANG: std::time::Duration = std::time::Duration::from_secs(300);

/// Waits until `done` holds (looked at every 20 ms), failing with `what` after [`HANG`]. What is
/// waited for is a state of another process (a file, a signal handler, a blocked write): there
/// is no channel to block on, so it is looked at, with a deadline only a hang reaches.
#[track_caller]
fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !done() {
        assert!(start.elapsed() < HANG, "waited {HANG:?} for {what}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Whether process `pid` catches SIGINT and SIGTERM (its handler is installed): from the
/// caught-signals mask in /proc (bit n − 1 for signal n).
fn catches_int_and_term(pid: u32) -> bool {
    let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) else {
        return false;
    };
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigCgt:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .is_some_and(|mask| {
            let bit = |signal: u32| 1u64 << (signal - 1);
            mask & bit(2) != 0 && mask & bit(15) != 0
        })
}

/// Whether a thread of process `pid` sleeps in a write to a pipe (its kernel wait channel).
fn blocked_writing_a_pipe(pid: u32) -> bool {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return false;
    };
    tasks.flatten().any(|t| {
        std::fs::read_to_string(t.path().join("wchan")).is_ok_and(|w| w.contains("pipe_write"))
    })
}

fn signal(child: &std::process::Child, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn a_signal_during_render_leaves_whole_frames_and_exit_130() {
    if gpu_tests_skipped() {
        return;
    }
    for name in ["INT", "TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let frames = dir.path().join("frames");
        let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
            .args([
                "render",
                "--trajectory",
                "tilt-circle",
                "--frames",
                "2000",
                "--size",
                "320x180",
            ])
            .arg("--out")
            .arg(&frames)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        wait_for("the third frame", || {
            frames.join("frame_00002.png").exists()
        });
        signal(&child, name);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "SIG{name}: {err}");
        let names = files_in(&frames);
        assert!(
            names
                .iter()
                .all(|n| n.starts_with("frame_") && n.ends_with(".png")),
            "{names:?}"
        );
        let n = names.len();
        assert!((3..2000).contains(&n), "{n}");
        assert!(
            err.contains(&format!("interrupted: {n} whole frames of 2000 written to")),
            "SIG{name}, {n} frames: {err}"
        );
        // The frames written are the first n, each a whole PNG.
        for k in 0..n {
            let img = image::open(frames.join(format!("frame_{k:05}.png"))).unwrap();
            assert_eq!((img.width(), img.height()), (320, 180));
        }
    }
}

/// One large frame (8192², six seconds of lavapipe's time here) is drawn in bands, and a
/// signal stops it at the next band: exit 130 within a second of the signal (the backstop's
/// grace set far beyond, so that it is the renderer that stops), and no file.
#[test]
fn a_signal_stops_one_large_frame_between_its_bands() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(["render", "--size", "8192x8192", "--out"])
        .arg(&out)
        .env("PRSVIZ_SIGNAL_GRACE_SECS", "60")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    signal(&child, "INT");
    let signalled = std::time::Instant::now();
    let o = child.wait_with_output().unwrap();
    let late = signalled.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        late.as_secs_f64() < 1.0,
        "stopped {late:?} after the signal: {err}"
    );
    assert!(
        files_in(dir.path()).is_empty(),
        "{:?}",
        files_in(dir.path())
    );
}

#[test]
fn a_signal_during_a_sweep_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args([
            "sweep",
            "--alpha=-0.5:0.5:1000",
            "--beta=-0.5:0.5:1000",
            "--z",
            "0.07:0.1:100",
        ])
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the temporary file is being written (the handler is installed before it is
    // made; the 10⁸ poses take minutes, so the signal comes mid-sweep).
    wait_for("the sweep's temporary file", || {
        !files_in(dir.path()).is_empty()
    });
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(
        files_in(dir.path()).is_empty(),
        "{:?}",
        files_in(dir.path())
    );
}

// 9. Outputs that are not regular files.

#[test]
fn outputs_that_are_not_regular_files_are_written_through() {
    let dir = tempfile::tempdir().unwrap();
    // `-` is standard output.
    let csv = ok(&["sweep", "--alpha", "0:0.1:3", "--out", "-"]);
    assert!(
        csv.starts_with("alpha,beta,z,") && csv.lines().count() == 4,
        "{csv}"
    );
    let csv = ok(&[
        "export",
        "--trajectory",
        "paper-eq23",
        "--samples",
        "5",
        "--out",
        "-",
    ]);
    assert_eq!(csv.lines().count(), 6);
    // A symbolic link is followed; the link stays and its target is written.
    let target = dir.path().join("target.csv");
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("target.csv", &link).unwrap();
    ok(&["sweep", "--out", link.to_str().unwrap()]);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("alpha,")
    );
    // A named pipe: its reader gets the CSV, and it stays a pipe.
    let fifo = dir.path().join("pipe");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    ok(&[
        "sweep",
        "--alpha",
        "0:0.1:3",
        "--out",
        fifo.to_str().unwrap(),
    ]);
    assert_eq!(reader.join().unwrap().lines().count(), 4);
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    // A full device: the error is reported, and the device node stays (a copy of /dev/full,
    // made where mknod is allowed, else /dev/full itself, which is never replaced).
    let full = dir.path().join("full");
    let made = Command::new("mknod")
        .args([full.to_str().unwrap(), "c", "1", "7"])
        .status()
        .is_ok_and(|s| s.success());
    let full = if made { full } else { "/dev/full".into() };
    let err = fails(&["sweep", "--out", full.to_str().unwrap()]);
    assert!(err.contains("No space left on device"), "{err}");
    assert!(
        std::fs::symlink_metadata(&full)
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // A folder is not a file.
    let err = fails(&["sweep", "--out", dir.path().to_str().unwrap()]);
    assert!(err.contains("is a folder, not a file"), "{err}");
}

/// `render --ghost`: a file that is missing or not a mechanism is named, nothing is written;
/// a good one draws the ghost, captioned with its name.
#[test]
fn render_ghost_names_a_bad_file_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.png");
    let out_s = out.to_str().unwrap();
    let err = fails(&["render", "--ghost", "no-such-design.toml", "--out", out_s]);
    assert!(
        err.contains("--ghost") && err.contains("no-such-design.toml"),
        "{err}"
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[geometry]\nbase_radius_m = \"wide\"\n").unwrap();
    let err = fails(&["render", "--ghost", bad.to_str().unwrap(), "--out", out_s]);
    assert!(err.contains("bad.toml"), "{err}");
    // A ghost trajectory: only beside a trajectory, named when it does not load or fit.
    let err = fails(&[
        "render",
        "--ghost-trajectory",
        "tilt-circle",
        "--out",
        out_s,
    ]);
    assert!(err.contains("--trajectory"), "{err}");
    let frames = dir.path().join("frames");
    let frames_s = frames.to_str().unwrap();
    let err = fails(&[
        "render",
        "--trajectory",
        "tilt-circle",
        "--ghost-trajectory",
        "no-such-motion.toml",
        "--out",
        frames_s,
    ]);
    assert!(
        err.contains("--ghost-trajectory") && err.contains("no-such-motion.toml"),
        "{err}"
    );
    let far = dir.path().join("far.toml");
    std::fs::write(
        &far,
        "duration = 1.0\nalpha = \"1.2\"\nbeta = \"0\"\nz = \"0.2\"\n",
    )
    .unwrap();
    let err = fails(&[
        "render",
        "--trajectory",
        "tilt-circle",
        "--ghost-trajectory",
        far.to_str().unwrap(),
        "--out",
        frames_s,
    ]);
    assert!(err.contains("--ghost-trajectory"), "{err}");
    assert!(!out.exists() && !frames.exists(), "no partial output");
}

/// Every bad `simulate`, `mjcf`, crosstalk and `render --video` argument is refused before anything runs, naming
/// the value.
#[test]
fn simulate_mjcf_and_video_refuse_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let o = out.to_str().unwrap();
    let png = dir.path().join("x.png");
    let p = png.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["simulate", "--out", o], "needs --trajectory"),
        (
            &["simulate", "--control", "open-loop", "--out", o],
            "needs --trajectory",
        ),
        (&["simulate", "--control", "pd", "--out", o], "needs --kp"),
        (
            &[
                "simulate",
                "--trajectory",
                "paper-eq23",
                "--kp",
                "10",
                "--out",
                o,
            ],
            "for --control pd",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "1",
                "--kd",
                "1",
                "--step",
                "4=1mm@0",
                "--out",
                o,
            ],
            "must be 1, 2 or 3",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "1",
                "--kd",
                "1",
                "--step",
                "1=abc@0",
                "--out",
                o,
            ],
            "is not a length",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "1",
                "--kd",
                "1",
                "--step",
                "1=1mm@9",
                "--out",
                o,
            ],
            "after the end",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "-1",
                "--kd",
                "1",
                "--out",
                o,
            ],
            "not negative",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "1,2",
                "--kd",
                "1",
                "--out",
                o,
            ],
            "three",
        ),
        (
            &[
                "simulate",
                "--trajectory",
                "paper-eq23",
                "--duration",
                "9",
                "--out",
                o,
            ],
            "longer than",
        ),
        (
            &[
                "simulate",
                "--control",
                "none",
                "--duration",
                "1e9",
                "--out",
                o,
            ],
            "at most",
        ),
        (
            &[
                "simulate",
                "--control",
                "none",
                "--alpha",
                "80deg",
                "--out",
                o,
            ],
            "not usable",
        ),
        (
            &[
                "simulate",
                "--control",
                "none",
                "--wrench",
                "1,2,3",
                "--out",
                o,
            ],
            "six",
        ),
        (
            &["simulate", "--trajectory", "nope", "--out", o],
            "unknown trajectory",
        ),
        (&["pose", "--stiffness", "0"], "positive"),
        (
            &["plot", "crosstalk", "--alpha=-10deg:10deg:3", "--out", p],
            "one pose",
        ),
        (
            &["plot", "ici-map", "--kp", "10", "--out", p],
            "for `plot crosstalk`",
        ),
        (&["plot", "frequency-map", "--out", p], "needs --stiffness"),
        (
            &["plot", "crosstalk", "--step", "1=1mm@2", "--out", p],
            "after the end",
        ),
        (&["mjcf", "--timestep", "0", "--out", o], "positive"),
        (&["render", "--trajectory", "paper-eq23"], "need --out DIR"),
        (&["render", "--video", p], "give --trajectory too"),
        (&["render", "--alpha", "0"], "needs --out"),
        (
            &["render", "--trajectory", "paper-eq23", "--video", "-"],
            "not `-`",
        ),
    ];
    for (args, needle) in cases {
        let err = fails(args);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    assert!(!png.exists());
}

// 10. Bad input, the third class: overflowing grids and out-of-range numbers, outputs that
// alias, several outputs, child processes, signals, arrays of the wrong length, duplicate
// headers, names written into other formats.

/// The bytes of every file in `dir`, to show that a refused command damaged none of them.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    files_in(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap_or_default();
            (n, bytes)
        })
        .collect()
}

#[test]
fn numbers_outside_their_physical_range_are_refused_naming_the_argument() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str, &str)] = &[
        // Grids whose ends overflow, or whose step does.
        (
            &["sweep", "--alpha=-1e308:1e308:3", "--out", o],
            "--alpha",
            "within one turn",
        ),
        (
            &[
                "design",
                "sweep",
                "--vary",
                "geometry.base_radius_m=-1.7e308:1.7e308:3",
                "--out",
                o,
            ],
            "--vary",
            "STOP − START overflows",
        ),
        (
            &["sweep", "--z", "-1e300:1e300:5", "--out", o],
            "--z",
            "within ±1000 m",
        ),
        (&["pose", "--alpha", "400deg"], "--alpha", "within one turn"),
        (&["pose", "--beta", "7"], "--beta", "within one turn"),
        (&["pose", "--z", "2000"], "--z", "within ±1000 m"),
        (
            &["mjcf", "--timestep", "1e300", "--out", o],
            "--timestep",
            "from 1e-7 to 0.1 s",
        ),
        (
            &["mjcf", "--timestep", "1e-9", "--out", o],
            "--timestep",
            "from 1e-7 to 0.1 s",
        ),
        (
            &["pose", "--stiffness", "1.7e308"],
            "--stiffness",
            "at most 1e12 N/m",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "1e13",
                "--kd",
                "4",
                "--out",
                o,
            ],
            "--kp",
            "at most 1e12",
        ),
        (
            &[
                "simulate",
                "--control",
                "pd",
                "--kp",
                "2000",
                "--kd",
                "1e10",
                "--out",
                o,
            ],
            "--kd",
            "at most 1e9",
        ),
        (
            &[
                "simulate",
                "--control",
                "none",
                "--wrench",
                "0,0,-1e7,0,0,0",
                "--out",
                o,
            ],
            "--wrench",
            "within ±1e6 N",
        ),
        (
            &["render", "--ici-range", "0:1e308", "--out", o],
            "--ici-range",
            "the ICI lies in 0 to 1",
        ),
        (
            &["render", "--ici-range=-1:0.5", "--out", o],
            "--ici-range",
            "the ICI lies in 0 to 1",
        ),
        (
            &["view", "--exit-after", "1e300"],
            "--exit-after",
            "from 0 to 1e6 s",
        ),
    ];
    for (args, names, needle) in cases {
        let err = fails(args);
        assert!(
            err.contains(names) && err.contains(needle),
            "{args:?}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // Where a grid is allowed, every value it gives is finite and inside the bounds given.
    let a = Axis {
        start: -0.3,
        stop: 0.7,
        count: 7,
    };
    let v = a.values();
    assert!(v.iter().all(|x| x.is_finite() && (-0.3..=0.7).contains(x)));
    assert_eq!((v[0], v[6]), (-0.3, 0.7));
}

#[test]
fn mechanism_fields_outside_their_physical_range_are_refused_with_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mechanisms/paper.toml"),
    )
    .unwrap();
    let cases = [
        (
            "base_radius_m = ",
            "base_radius_m = 5000.0 #",
            "geometry.base_radius_m",
            "at most 1000 m",
        ),
        (
            "gravity_mps2 = ",
            "gravity_mps2 = [0.0, 0.0, -1e5] #",
            "gravity_mps2",
            "within ±1000 m/s²",
        ),
        ("mass_kg = ", "mass_kg = 1e9 #", "mass_kg", "at most 1e6 kg"),
        (
            "home_z_m = ",
            "home_z_m = 1e300 #",
            "geometry.home_z_m",
            "within ±1000 m",
        ),
        // Arrays of the wrong length: serde alone would take the first three numbers.
        (
            "gravity_mps2 = ",
            "gravity_mps2 = [0.0, 0.0, -9.81, 5.0] #",
            "gravity_mps2",
            "invalid length 4, expected an array of 3 numbers",
        ),
        (
            "inertia_kgm2 = ",
            "inertia_kgm2 = [1e-5, 1e-5, 1e-5, 1e-5] #",
            "inertia_kgm2",
            "got 4 numbers",
        ),
        (
            "inertia_kgm2 = ",
            "inertia_kgm2 = [[1e-5, 0, 0], [0, 1e-5, 0]] #",
            "inertia_kgm2",
            "got rows of 3, 3",
        ),
        (
            "inertia_kgm2 = ",
            "inertia_kgm2 = [1e-5, 1e-5, 1e7] #",
            "inertia_kgm2",
            "within ±1e6 kg·m²",
        ),
    ];
    for (k, (key, replacement, field, needle)) in cases.iter().enumerate() {
        let line = paper
            .lines()
            .position(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("no `{key}` line"));
        let text: String = paper
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == line {
                    format!("{replacement}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let path = dir.path().join(format!("m{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let err = fails(&["pose", "--mechanism", path.to_str().unwrap()]);
        let at = format!("m{k}.toml:{}", line + 1);
        assert!(
            err.contains(&at) && err.contains(field) && err.contains(needle),
            "{replacement}: expected {at}, {field}, {needle}: {err}"
        );
    }
    // A keyframe of three numbers in a trajectory file.
    let traj = dir.path().join("k.toml");
    std::fs::write(
        &traj,
        "duration = 2\nalpha = 0\nbeta = 0\n[z]\ninterpolation = \"linear\"\n\
         keyframes = [[0, 0.08, 1], [2, 0.09]]\n",
    )
    .unwrap();
    let err = fails(&["check", traj.to_str().unwrap()]);
    assert!(
        err.contains("k.toml:4") && err.contains("expected an array of 2 numbers"),
        "{err}"
    );
}

#[test]
fn an_output_that_is_an_input_or_another_output_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |name: &str| d.join(name).to_str().unwrap().to_owned();
    std::fs::write(
        d.join("t.toml"),
        "duration = 1\nalpha = 0\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mechanisms/paper.toml"),
        d.join("m.toml"),
    )
    .unwrap();
    std::os::unix::fs::symlink("t.toml", d.join("link.toml")).unwrap();
    std::fs::hard_link(d.join("t.toml"), d.join("hard.toml")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    ok(&[
        "design",
        "sweep",
        "--vary",
        "geometry.base_radius_m=0.06:0.08:2",
        "--out",
        &p("designs.csv"),
    ]);
    let before = contents(d);
    let traj = p("t.toml");
    let cases: Vec<(Vec<String>, &str)> = vec![
        // The trajectory read, by a link, a hard link and another spelling of its path.
        (
            vec![
                "simulate",
                "--trajectory",
                &traj,
                "--control",
                "pd",
                "--kp",
                "100",
                "--kd",
                "1",
                "--out",
                &p("link.toml"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "is the same file as --trajectory",
        ),
        (
            vec![
                "simulate",
                "--trajectory",
                &traj,
                "--control",
                "pd",
                "--kp",
                "100",
                "--kd",
                "1",
                "--out",
                &p("hard.toml"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "is the same file as --trajectory",
        ),
        (
            vec![
                "export".to_owned(),
                "--trajectory".to_owned(),
                traj.clone(),
                "--out".to_owned(),
                format!("{}/sub/../t.toml", d.display()),
            ],
            "is the same file as --trajectory",
        ),
        // The mechanism read.
        (
            vec![
                "mjcf".to_owned(),
                "--mechanism".to_owned(),
                p("m.toml"),
                "--out".to_owned(),
                p("m.toml"),
            ],
            "is the same file as --mechanism",
        ),
        (
            vec![
                "design",
                "sweep",
                "--vary",
                "geometry.base_radius_m=0.06:0.08:2",
                "--mechanism",
                &p("m.toml"),
                "--out",
                &p("m.toml"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "is the same file as --mechanism",
        ),
        // A plot's data CSV over its own input.
        (
            vec![
                "plot",
                "pareto",
                "--designs",
                &p("designs.csv"),
                "--x",
                "ici_mean",
                "--y",
                "detj_min_m2",
                "--out",
                &p("designs.png"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "its data CSV",
        ),
        // Two outputs of one command.
        (
            vec![
                "render",
                "--trajectory",
                "paper-eq23",
                "--gif",
                &p("a.gif"),
                "--video",
                &format!("{}/./a.gif", d.display()),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "--video",
        ),
        (
            vec![
                "render",
                "--trajectory",
                "paper-eq23",
                "--out",
                &p("frames"),
                "--video",
                &p("frames"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "--video",
        ),
        (
            vec![
                "design",
                "optimise",
                "--vary",
                "geometry.base_radius_m=0.06:0.08",
                "--minimise",
                "ici_mean",
                "--out",
                &p("o.toml"),
                "--log",
                &format!("{}/sub/../o.toml", d.display()),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "--log",
        ),
        // The controller's mechanism is an input too.
        (
            vec![
                "simulate",
                "--trajectory",
                "paper-eq23",
                "--control",
                "computed-torque",
                "--kp",
                "100",
                "--kd",
                "1",
                "--controller-mechanism",
                &p("m.toml"),
                "--out",
                &p("m.toml"),
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "is the same file as --controller-mechanism",
        ),
        // Two outputs to standard output.
        (
            vec![
                "render",
                "--trajectory",
                "paper-eq23",
                "--gif",
                "-",
                "--video",
                "-",
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "--gif - and --video - would both write to standard output",
        ),
    ];
    for (args, needle) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = fails(&args);
        assert!(
            err.contains(needle) && err.contains("nothing was written"),
            "{args:?}: {err}"
        );
        assert_eq!(contents(d), before, "{args:?} changed a file");
    }
}

#[test]
fn a_command_with_several_outputs_writes_all_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // design optimise: the design, then its log in a folder that does not exist.
    let design = d.join("o.toml");
    let err = fails(&[
        "design",
        "optimise",
        "--vary",
        "geometry.base_radius_m=0.06:0.08",
        "--minimise",
        "ici_mean",
        "--samples",
        "4",
        "--starts",
        "1",
        "--out",
        design.to_str().unwrap(),
        "--log",
        d.join("missing/log.csv").to_str().unwrap(),
    ]);
    assert!(err.contains("cannot create a file in"), "{err}");
    assert!(files_in(d).is_empty(), "{:?}", files_in(d));
    // A plot whose data CSV cannot be written (a folder stands where it would go): no figure.
    std::fs::create_dir(d.join("fig.csv")).unwrap();
    let err = fails(&[
        "plot",
        "ici-beta",
        "--out",
        d.join("fig.png").to_str().unwrap(),
    ]);
    assert!(err.contains("fig.csv"), "{err}");
    assert_eq!(files_in(d), vec!["fig.csv".to_owned()]);
    // `--out -` never makes a companion file named `-…`.
    let err = fails(&[
        "design",
        "optimise",
        "--vary",
        "geometry.base_radius_m=0.06:0.08",
        "--minimise",
        "ici_mean",
        "--out",
        "-",
    ]);
    assert!(
        err.contains("give its convergence log a file with --log"),
        "{err}"
    );
    let err = fails(&["plot", "ici-beta", "--out", "-"]);
    assert!(err.contains("not `-`"), "{err}");
}

/// A stand-in for ffmpeg, first on PATH: `script` is its body (the real ffprobe stays).
fn fake_ffmpeg(dir: &Path, script: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let path = bin.join("ffmpeg");
    std::fs::write(&path, format!("#!/bin/sh\n{script}\n")).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

#[test]
fn a_video_that_ffmpeg_truncated_is_not_reported_as_written() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Reads every frame, writes a file that holds none, and says it succeeded (as ffmpeg does
    // on a full disk).
    let path = fake_ffmpeg(
        dir.path(),
        "[ \"$1\" = -version ] && exit 0\nfor a; do out=\"$a\"; done\ncat >/dev/null\n\
         printf 'not an mp4' > \"$out\"\nexit 0",
    );
    let video = dir.path().join("v.mp4");
    let o = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args([
            "render",
            "--trajectory",
            "paper-eq23",
            "--size",
            "64x64",
            "--video",
        ])
        .arg(&video)
        .env("PATH", path)
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the video holds 0 of the 91 frames sent")
            && err.contains("nothing was written"),
        "{err}"
    );
    assert_eq!(files_in(dir.path()), vec!["bin".to_owned()]);
}

#[test]
fn ffmpeg_ends_with_prsviz_when_it_is_stopped() {
    if gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Takes no frames and never ends: prsviz blocks writing to it, so only the signal's
    // backstop can stop the command, and it must take ffmpeg with it.
    let pid_file = dir.path().join("ffmpeg.pid");
    let path = fake_ffmpeg(
        dir.path(),
        &format!(
            "[ \"$1\" = -version ] && exit 0\necho $$ > {}\nexec sleep 600",
            pid_file.display()
        ),
    );
    let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args([
            "render",
            "--trajectory",
            "tilt-circle",
            "--size",
            "640x360",
            "--video",
        ])
        .arg(dir.path().join("v.mp4"))
        .env("PATH", path)
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("ffmpeg to start", || pid_file.exists());
    // Until the pipe is full and prsviz is blocked in a write to it.
    wait_for("prsviz blocked writing to ffmpeg", || {
        blocked_writing_a_pipe(child.id())
    });
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let pid = std::fs::read_to_string(&pid_file).unwrap();
    let alive = || Path::new(&format!("/proc/{}", pid.trim())).exists();
    wait_for(
        &format!("ffmpeg (pid {}) to end with prsviz", pid.trim()),
        || !alive(),
    );
    assert_eq!(
        files_in(dir.path()),
        vec!["bin".to_owned(), "ffmpeg.pid".to_owned()],
        "a partial video was left"
    );
}

#[test]
fn a_signal_stops_simulate_and_design_optimise_at_their_next_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.csv");
    let long_simulation: Vec<String> = [
        "simulate",
        "--control",
        "pd",
        "--kp",
        "2000",
        "--kd",
        "4",
        "--duration",
        "3600",
        "--samples",
        "2",
        "--out",
    ]
    .into_iter()
    .map(String::from)
    .chain([out.to_str().unwrap().to_owned()])
    .collect();
    let design = dir.path().join("o.toml");
    let long_optimisation: Vec<String> = [
        "design",
        "optimise",
        "--vary",
        "geometry.base_radius_m=0.05:0.09",
        "--vary",
        "geometry.link_length_m=0.05:0.09",
        "--alpha=-10deg:10deg:301",
        "--beta=-10deg:10deg:301",
        "--minimise",
        "ici_mean",
        "--samples",
        "400",
        "--out",
    ]
    .into_iter()
    .map(String::from)
    .chain([design.to_str().unwrap().to_owned()])
    .collect();
    for (args, own_message) in [
        (long_simulation, "the simulation stopped at t = "),
        (long_optimisation, "interrupted: nothing was written"),
    ] {
        for name in ["INT", "TERM"] {
            // The backstop's grace is minutes here: the command must stop at its next step by
            // itself, however slow a step is on a loaded machine (its 2 s default is for users).
            let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
                .args(&args)
                .env("PRSVIZ_SIGNAL_GRACE_SECS", HANG.as_secs().to_string())
                .current_dir(dir.path())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            // Once its handler is installed: a signal before it would kill it outright.
            wait_for("the signal handler", || catches_int_and_term(child.id()));
            signal(&child, name);
            let o = child.wait_with_output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(130), "{args:?} SIG{name}: {err}");
            // The command's own message, not the backstop's: it stopped at its next step.
            assert!(
                err.contains(own_message) && !err.contains("no partial file was left behind"),
                "{args:?} SIG{name}: {err}"
            );
            assert!(
                files_in(dir.path()).is_empty(),
                "{:?}",
                files_in(dir.path())
            );
        }
    }
}

/// A grace that is not a number of seconds is named in a warning; the command runs.
#[test]
fn a_bad_signal_grace_is_named_and_the_default_kept() {
    let o = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(["pose"])
        .env("PRSVIZ_SIGNAL_GRACE_SECS", "soon")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("PRSVIZ_SIGNAL_GRACE_SECS = \"soon\" is not a number of seconds")
            && err.contains("stays 2 s"),
        "{err}"
    );
}

#[test]
fn a_designs_csv_with_a_column_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("d.csv");
    std::fs::write(
        &csv,
        "geometry.base_radius_m,ici_mean,ici_mean,detj_min_m2\n0.07,0.3,0.3,0.001\n",
    )
    .unwrap();
    let err = fails(&[
        "plot",
        "pareto",
        "--designs",
        csv.to_str().unwrap(),
        "--x",
        "ici_mean",
        "--y",
        "detj_min_m2",
        "--out",
        dir.path().join("p.png").to_str().unwrap(),
    ]);
    assert!(
        err.contains("d.csv:1: the column `ici_mean` appears twice (columns 2 and 3)"),
        "{err}"
    );
    assert_eq!(files_in(dir.path()), vec!["d.csv".to_owned()]);
}

#[test]
fn names_are_escaped_for_the_formats_they_are_written_into() {
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mechanisms/paper.toml"),
    )
    .unwrap();
    // (as written in TOML, as the name reads)
    for (k, (toml, name)) in [
        ("a--b", "a--b"),
        ("--", "--"),
        ("x<y>&\\\"z\\\"", "x<y>&\"z\""),
        ("and--->", "and--->"),
        ("bell\\u0007", "bell\u{7}"),
    ]
    .iter()
    .enumerate()
    {
        let text: String = paper
            .lines()
            .map(|l| {
                if l.starts_with("name = ") {
                    format!("name = \"{toml}\"\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let m = dir.path().join(format!("m{k}.toml"));
        std::fs::write(&m, text).unwrap();
        let xml = dir.path().join(format!("m{k}.xml"));
        ok(&[
            "mjcf",
            "--mechanism",
            m.to_str().unwrap(),
            "--out",
            xml.to_str().unwrap(),
        ]);
        let text = std::fs::read_to_string(&xml).unwrap();
        let doc = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("name {name:?}: ill-formed MJCF: {e}"));
        let model = doc.root_element().attribute("model").unwrap();
        let expected = name.replace('\u{7}', "\u{fffd}");
        assert_eq!(model, expected, "the model's name");
    }
}

/// No input may make a reader allocate without bound (issue 38): a file with no line ends
/// (`/dev/zero`, a 2 MB line of digits) is refused at its first long line, naming the file and
/// the line, by the run reader (`replay`, `identify`) and the designs reader (`plot pareto`,
/// `design optimise --start`-style reads), with no panic and nothing written.
#[test]
fn a_line_without_end_is_refused_not_read_whole() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("long.csv");
    std::fs::write(
        &long,
        "t,h1,h2,h3\n0,".to_owned() + &"1".repeat(2 << 20) + ",0,0\n",
    )
    .unwrap();
    let long = long.to_str().unwrap();
    for (args, line) in [
        (
            vec!["replay", "--data", "/dev/zero", "--out", "r.csv"],
            "line 1",
        ),
        (
            vec!["identify", "--data", "/dev/zero", "--out", "i.toml"],
            "line 1",
        ),
        (vec!["replay", "--data", long, "--out", "r.csv"], "line 2"),
        (
            vec![
                "plot",
                "pareto",
                "--designs",
                "/dev/zero",
                "--x",
                "ici_mean",
                "--y",
                "detj_min_m2",
                "--out",
                "p.png",
            ],
            "line 1",
        ),
        (
            vec![
                "plot",
                "pareto",
                "--designs",
                long,
                "--x",
                "ici_mean",
                "--y",
                "detj_min_m2",
                "--out",
                "p.png",
            ],
            "line 2",
        ),
    ] {
        let err = fails(&args);
        assert!(
            err.contains(line) && err.contains("longer than 1048576 bytes"),
            "{args:?}: {err}"
        );
    }
}

/// A column is one channel's (issue 38): a column map or `--column` that names one column for
/// two channels is refused, naming both, whether by flag, by a map file, or by a flag that
/// lands on another channel's default name.
#[test]
fn one_column_for_two_channels_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = d.join("run.csv");
    ok(&[
        "export",
        "--trajectory",
        "tilt-circle",
        "--samples",
        "201",
        "--out",
        data.to_str().unwrap(),
    ]);
    let map = d.join("map.toml");
    std::fs::write(&map, "[columns]\ntau1 = \"tau2\"\n").unwrap();
    let data = data.to_str().unwrap();
    for (extra, needle) in [
        (
            vec!["--column", "h1=h2"],
            "h1 and h2 both name column `h2` (column 9)",
        ),
        (
            vec!["--columns", map.to_str().unwrap()],
            "tau1 and tau2 both name column `tau2`",
        ),
        (vec!["--column", "t=h3"], "t and h3 both name column `h3`"),
    ] {
        let mut args = vec!["replay", "--data", data, "--out", "r.csv"];
        args.extend(extra);
        let err = fails(&args);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// Line numbers are the file's whatever its line ends (issue 38): a bad value and a short row
/// on line 7 are reported at line 7 in an LF file and in a CRLF one alike.
#[test]
fn a_crlf_files_lines_are_counted_as_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<String> = (0..8)
        .map(|k| format!("{},0.05,0.05,0.05", k as f64 * 0.01))
        .collect();
    let mut bad = rows.clone();
    bad[5] = "0.05,abc,0.05,0.05".into();
    let mut short = rows.clone();
    short[5] = "0.05,0.05".into();
    for (name, body, needle) in [
        ("bad", &bad, ":7: column `h1`"),
        (
            "short",
            &short,
            ":7: the row has 2 fields where the header has 4",
        ),
    ] {
        for (end, suffix) in [("\n", "lf"), ("\r\n", "crlf")] {
            let path = dir.path().join(format!("{name}-{suffix}.csv"));
            let text: String = std::iter::once("t,h1,h2,h3")
                .chain(body.iter().map(String::as_str))
                .map(|l| format!("{l}{end}"))
                .collect();
            std::fs::write(&path, text).unwrap();
            let err = fails(&["replay", "--data", path.to_str().unwrap(), "--out", "r.csv"]);
            assert!(err.contains(needle), "{name} {suffix}: {err}");
        }
    }
}

/// SIGTERM stops every long command with exit 130 and no file (issue 38): `excite` in its
/// search, `plot crosstalk-map` in its map or its simulated marks, `crosstalk` in its
/// simulations (at a pose the signal finds, the time named). Each signal comes once the
/// handler is installed and some work is under way.
#[test]
fn a_signal_in_excite_or_a_crosstalk_map_exits_130() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec!["excite", "--harmonics", "12", "--out", "e.toml"],
        vec![
            "plot",
            "crosstalk-map",
            "--alpha=-0.7:0.7:400",
            "--beta=-0.7:0.7:400",
            "--out",
            "m.png",
        ],
    ] {
        let child = Command::new(env!("CARGO_BIN_EXE_prsviz"))
            .args(&args)
            .current_dir(dir.path())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        wait_for("the signal handler", || catches_int_and_term(child.id()));
        std::thread::sleep(std::time::Duration::from_millis(300));
        signal(&child, "TERM");
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{args:?}: {err}");
        assert!(err.contains("interrupted") && !err.contains("NaN"), "{err}");
        assert!(
            files_in(dir.path()).is_empty(),
            "{:?}",
            files_in(dir.path())
        );
    }
}

/// Measured channels are range-checked as SI values (issue 38): a scale of t that makes the
/// samples closer than 1 ns, or its times beyond ±1e9 s, forces beyond ±1e6 N and travels
/// beyond ±1000 m are refused naming the line, the channel and the range; none gives NaN or
/// inf as a result with exit 0, and the numbers are printed to six significant digits.
#[test]
fn measured_channels_out_of_their_physical_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("run.csv");
    ok(&[
        "export",
        "--trajectory",
        "tilt-circle",
        "--samples",
        "201",
        "--out",
        data.to_str().unwrap(),
    ]);
    let data = data.to_str().unwrap();
    for (command, flag, value, needle) in [
        (
            "replay",
            "--scale",
            "t=1e-300",
            "run.csv:3: time 4e-302 s is 4e-302 s after the previous sample: samples closer \
             than 1e-9 s",
        ),
        ("replay", "--scale", "t=1e10", "s is beyond ±1e9 s"),
        ("identify", "--scale", "tau=1e300", "N is beyond ±1e6 N"),
        ("replay", "--scale", "tau=-1e300", "N is beyond ±1e6 N"),
        (
            "replay",
            "--offset",
            "href=1e6",
            "href1 = 1e6 m is beyond ±1000 m",
        ),
        // A window given wider than the run (every fit the whole run).
        (
            "replay",
            "--window",
            "1000",
            "the smoothing window 1000 s is wider than the run",
        ),
        (
            "identify",
            "--window",
            "1e300",
            "the smoothing window 1e300 s is wider than the run",
        ),
    ] {
        let out_name = if command == "identify" {
            "i.toml"
        } else {
            "r.csv"
        };
        let mut args = vec![command, "--data", data, flag, value, "--out", out_name];
        if flag == "--offset" && value.starts_with("href") {
            args.extend([
                "--column",
                "href1=x",
                "--column",
                "href2=y",
                "--column",
                "href3=gamma",
            ]);
        }
        let err = fails(&args);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(err.len() < 400, "{err}");
    }
}

/// A run that does not excite the dynamics is said to (issue 38): a robot standing still for
/// 2 s (its static forces measured) is refused by `identify`, naming the samples that move
/// and why, and nothing is written, where it used to write masses a thousandth of the prior's.
#[test]
fn a_robot_standing_still_identifies_nothing_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let still = dir.path().join("still.toml");
    std::fs::write(&still, "duration = 2\nalpha = 0\nbeta = 0\nz = 0.084846\n").unwrap();
    let data = dir.path().join("still.csv");
    ok(&[
        "export",
        "--trajectory",
        still.to_str().unwrap(),
        "--samples",
        "2001",
        "--out",
        data.to_str().unwrap(),
    ]);
    let err = fails(&[
        "identify",
        "--data",
        data.to_str().unwrap(),
        "--out",
        "i.toml",
    ]);
    assert!(
        err.contains("only 0 of the 1981 samples have every slider moving")
            && err.contains("the run does not excite the dynamics"),
        "{err}"
    );
}

/// The subcommands of `prsviz` (and of `prsviz plot` and `prsviz design`) as `--help` lists
/// them, each with the arguments it needs to start, `help` and the window left out.
fn every_command(run: &Path) -> Vec<(String, Vec<String>)> {
    let listed = |prefix: &[&str]| -> Vec<String> {
        let mut args = prefix.to_vec();
        args.push("--help");
        let help = ok(&args);
        help.lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter_map(|l| l.split_whitespace().next())
            .filter(|c| *c != "help")
            .map(str::to_owned)
            .collect()
    };
    let data = run.to_str().unwrap();
    let mut commands = Vec::new();
    for c in listed(&[]) {
        let base: &[&str] = match c.as_str() {
            "view" | "plot" | "design" | "presets" | "trajectories" => continue,
            "export" => &["--trajectory", "figure-eight", "--out", "o.csv"],
            "html" => &["--trajectory", "figure-eight", "--out", "o.html"],
            "render" => &["--out", "o.png"],
            "reproduce" => &["--out", "od"],
            "simulate" => &["--control", "none", "--duration", "0.1", "--out", "o.csv"],
            "replay" => &["--data", data, "--out", "o.csv"],
            "identify" => &["--data", data, "--out", "o.toml"],
            "excite" => &["--out", "o.toml"],
            "check" => &["figure-eight"],
            "pose" | "crosstalk" => &[],
            _ => &["--out", "o.csv"],
        };
        commands.push((c, base.iter().map(|s| s.to_string()).collect()));
    }
    for (group, out) in [("plot", "o.png"), ("design", "o.csv")] {
        for c in listed(&[group]) {
            commands.push((format!("{group} {c}"), vec!["--out".into(), out.into()]));
        }
    }
    commands
}

/// Every option of every command that takes a value, given a number too large, too large and
/// negative, and too small to print in full (1e308, −1e308, 1e-308): whatever each does with it
/// (most refuse it, some accept it), no message or report prints a number in full (three
/// hundred digits) and none panics. The options are read from `--help`, so a new one is tested
/// as soon as it is added.
#[test]
fn no_number_is_printed_in_full_whatever_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.csv");
    ok(&[
        "export",
        "--trajectory",
        "figure-eight",
        "--samples",
        "4001",
        "--out",
        run.to_str().unwrap(),
    ]);
    let mut cases = Vec::new();
    for (command, base) in every_command(&run) {
        let mut help_args: Vec<&str> = command.split(' ').collect();
        help_args.push("--help");
        let help = ok(&help_args);
        for line in help.lines() {
            // `      --alpha <ALPHA>` or `  -o, --out <OUT>`.
            let option = line.trim_start();
            let option = option
                .get(4..)
                .filter(|_| option.starts_with("-") && option.get(2..4) == Some(", "))
                .unwrap_or(option);
            let Some(rest) = option.strip_prefix("--") else {
                continue;
            };
            let Some((flag, _)) = rest.split_once(" <") else {
                continue;
            };
            if base.iter().any(|b| *b == format!("--{flag}")) {
                continue;
            }
            for value in ["1e308", "-1e308", "1e-308"] {
                let mut args: Vec<String> = command.split(' ').map(str::to_owned).collect();
                args.extend(base.iter().cloned());
                args.push(format!("--{flag}={value}"));
                cases.push(args);
            }
        }
    }
    assert!(cases.len() > 300, "only {} cases", cases.len());
    let bin = env!("CARGO_BIN_EXE_prsviz");
    let failures: Vec<String> = std::thread::scope(|s| {
        let chunks: Vec<_> = cases.chunks(cases.len().div_ceil(2)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                s.spawn(move || {
                    let mut failures = Vec::new();
                    for args in chunk {
                        let scratch = tempfile::tempdir().unwrap();
                        // `timeout` bounds a value that is accepted and then runs long.
                        let out = Command::new("timeout")
                            .arg("120")
                            .arg(bin)
                            .args(args)
                            .current_dir(scratch.path())
                            .output()
                            .unwrap();
                        let text = format!(
                            "{}{}",
                            String::from_utf8_lossy(&out.stdout),
                            String::from_utf8_lossy(&out.stderr)
                        );
                        let code = out.status.code();
                        if longest_digit_run(&text) >= 20
                            || text.contains("panicked")
                            || !matches!(code, Some(0..=2 | 130))
                        {
                            failures.push(format!("{args:?} ({code:?}): {text}"));
                        }
                    }
                    failures
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The length of the longest run of decimal digits in `text`.
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// wgpu ignores a backend name it does not know, and an empty list asks for none: a typo in
/// `WGPU_BACKEND` read as "no graphics adapter found". It is named, with the names known.
#[test]
fn a_backend_that_wgpu_does_not_know_is_named() {
    for (value, unknown) in [
        ("vulcan", "\"vulcan\""),
        ("", "\"\""),
        ("vulkan, gll", "\"gll\""),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_prsviz"))
            .args(["render", "--size", "32x32", "--out", "x.png"])
            .current_dir(dir.path())
            .env("WGPU_BACKEND", value)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{value:?}: {err}");
        assert!(
            err.contains(&format!(
                "WGPU_BACKEND = {value:?}: {unknown} is not a backend"
            )) && err.contains("vulkan, gl"),
            "{value:?}: {err}"
        );
        assert!(files_in(dir.path()).is_empty());
    }
}
