//! The built binary, driven as a user would.

use std::path::Path;
use std::process::Command;

use crate::binary::{fails, ok, prsviz, unreachable_trajectory};
use crate::common;

use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_owned).collect())
        .collect();
    (header, rows)
}

/// Every command and subcommand, found from the parser itself (so a new one cannot be missed),
/// says what it does, and every option of it says what it is; `--help` prints that text.
#[test]
fn every_command_has_help() {
    use clap::CommandFactory;
    fn walk(cmd: &clap::Command, path: &mut Vec<String>, seen: &mut Vec<String>) {
        for sub in cmd.get_subcommands() {
            path.push(sub.get_name().to_owned());
            let about = sub.get_about().map(|a| a.to_string()).unwrap_or_default();
            assert!(
                !about.trim().is_empty(),
                "`prsviz {}` has no about text",
                path.join(" ")
            );
            for arg in sub.get_arguments() {
                let id = arg.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                assert!(
                    !help.trim().is_empty(),
                    "`prsviz {}`: argument `{id}` has no help",
                    path.join(" ")
                );
            }
            let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
            args.push("--help");
            let out = ok(&args);
            // clap prints the about text as its first paragraph.
            let first_line = about.lines().next().unwrap_or_default();
            assert!(
                out.contains(first_line),
                "`prsviz {}` --help does not show its about text:\n{out}",
                path.join(" ")
            );
            seen.push(path.join(" "));
            walk(sub, path, seen);
            path.pop();
        }
    }
    let mut seen = Vec::new();
    walk(&prsviz::cli::Cli::command(), &mut Vec::new(), &mut seen);
    // The walk really went through the command tree: the top-level commands and the design
    // subcommands are all there.
    for expected in [
        "view",
        "pose",
        "export",
        "sweep",
        "presets",
        "trajectories",
        "check",
        "simulate",
        "mjcf",
        "design evaluate",
        "design sweep",
        "design optimise",
        "render",
        "plot",
        "reproduce",
    ] {
        assert!(
            seen.iter().any(|s| s == expected),
            "{expected} not walked: {seen:?}"
        );
    }
}

#[test]
fn pose_json_matches_the_library() {
    let out = ok(&[
        "pose",
        "--alpha",
        "5deg",
        "--beta=-0.1",
        "--z",
        "0.09",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mech = Mechanism::paper();
    let a = StaticAnalysis::at(
        &mech,
        Pose::new(5f64.to_radians(), -0.1, 0.09),
        &AnalysisOptions::default(),
    )
    .unwrap();
    assert_eq!(v["alpha_rad"].as_f64().unwrap(), 5f64.to_radians());
    for i in 0..3 {
        assert_eq!(v["ici"][i].as_f64().unwrap(), a.coupling.ici[i]);
        assert_eq!(
            v["dominance_kg"][i].as_f64().unwrap(),
            a.coupling.dominance_kg[i]
        );
        assert_eq!(
            v["slider_heights_m"][i].as_f64().unwrap(),
            a.kinematics.legs[i].slider_height_m
        );
        for j in 0..3 {
            assert_eq!(
                v["joint_mass_matrix"][i][j].as_f64().unwrap(),
                a.joint_mass[(i, j)]
            );
        }
    }
    assert_eq!(v["det_j"].as_f64().unwrap(), a.coupling.det_j);
    assert_eq!(v["ici_valid"], true);
}

#[test]
fn pose_table_reads_well() {
    let out = ok(&["pose"]);
    for needle in [
        "det J = 3.248451590e-3",
        "ICI",
        "M_g = J⁻ᵀ M J⁻¹",
        "ICI valid",
    ] {
        assert!(out.contains(needle), "missing {needle}: {out}");
    }
    let out = ok(&["pose", "--preset", "paper-swapped-inertia"]);
    assert!(out.contains("mechanism  paper-swapped-inertia"));
}

#[test]
fn unreachable_pose_names_the_leg_and_fails() {
    let err = fails(&["pose", "--alpha", "80deg"]);
    assert!(err.contains("leg 1 cannot reach"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    let err = fails(&["pose", "--alpha", "ten"]);
    assert!(err.contains("`ten` is not an angle"), "{err}");
    let err = fails(&["pose", "--preset", "nope"]);
    assert!(
        err.contains("known presets: paper, paper-swapped-inertia"),
        "{err}"
    );
}

#[test]
fn export_writes_the_documented_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eq29.csv");
    ok(&[
        "export",
        "--trajectory",
        "paper-eq29",
        "--samples",
        "31",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    assert_eq!(header.join(","), prsviz_core::export::EXPORT_COLUMNS);
    assert_eq!(rows.len(), 31);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mech = Mechanism::paper();
    for row in &rows {
        let t: f64 = row[col("t")].parse().unwrap();
        let tau: f64 = row[col("tau2")].parse().unwrap();
        let expected = mech.total_mass_kg() * (0.03 * t + 9.81) / 3.0;
        assert!(
            (tau - expected).abs() < 1e-13,
            "t = {t}: {tau} vs {expected}"
        );
    }
    assert_eq!(rows[0][col("t")], "0.0");
    assert_eq!(rows[30][col("t")], "3.0");
    // Full precision: the z column parses back to the exact trajectory value.
    let z_last: f64 = rows[30][col("z")].parse().unwrap();
    assert_eq!(z_last, 0.084846 + 0.005 * 27.0);
}

#[test]
fn export_leaving_the_workspace_fails_with_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let mech = dir.path().join("rails.toml");
    let text = prsviz_core::model::mechanism::PRESETS[0]
        .1
        .replace("rail_max_m = 0.2", "rail_max_m = 0.1");
    std::fs::write(&mech, text).unwrap();
    let out = dir.path().join("bad.csv");
    let err = fails(&[
        "export",
        "--trajectory",
        "paper-eq29",
        "--samples",
        "301",
        "--mechanism",
        mech.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // z = 0.084846 + 0.005 t³ lifts the sliders past 0.1 m at t = (0.05/0.005)^(1/3) ≈ 2.1544 s;
    // validation samples 2001 times over [0, 3] s, so the first bad sample is t = 2.1555 s.
    assert!(err.contains("nothing was written"), "{err}");
    assert!(
        err.contains("leg 1 unreachable for t ∈ [2.1555, 3] s")
            && err.contains("first at t = 2.1555 s: leg 1 cannot reach"),
        "{err}"
    );
    assert!(err.contains("above the rail's upper end at 0.1 m"), "{err}");
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "stray files left"
    );
    let err = fails(&["export", "--trajectory", "nope", "--out", "x.csv"]);
    assert!(
        err.contains("built-in trajectories: paper-eq23, paper-eq29"),
        "{err}"
    );
}

#[test]
fn sweep_writes_the_grid_with_reachability() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid.csv");
    ok(&[
        "sweep",
        "--alpha=-10deg:10deg:5",
        "--beta",
        "0:80deg:3",
        "--z",
        "0.08:0.09:2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    assert_eq!(header.join(","), prsviz_core::sweep::SWEEP_COLUMNS);
    assert_eq!(rows.len(), 5 * 3 * 2);
    let mech = Mechanism::paper();
    let opts = AnalysisOptions::default();
    let mut unreachable = 0;
    for row in &rows {
        let v = |k: usize| row[k].parse::<f64>().unwrap();
        let pose = Pose::new(v(0), v(1), v(2));
        match StaticAnalysis::at(&mech, pose, &opts) {
            Ok(a) => {
                assert_eq!(row[13], "true");
                // The sweep analyses each tilt once at z = 0 and reuses it for every z; the
                // rounding of h at another z moves the last digits only.
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-3);
                for i in 0..3 {
                    assert!(close(v(6 + i), a.coupling.ici[i]));
                    assert!(close(v(9 + i), a.coupling.dominance_kg[i]));
                }
                assert!(close(v(12), a.coupling.det_j));
            }
            Err(_) => {
                unreachable += 1;
                assert_eq!(row[13], "false");
                assert_eq!(row[6], "");
                assert_eq!(row[12], "");
            }
        }
    }
    // β = 80° is beyond reach for every α of the grid.
    assert_eq!(unreachable, 5 * 2);
}

/// A built machine's limits (paper-built) on the command line: `sweep` adds the joints' angles
/// and `limited_by`, with `reachable` false where a ball joint is beyond its cone; `pose` prints
/// them and names what binds; `presets` lists the preset.
#[test]
fn sweep_and_pose_report_a_built_machines_limits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("built.csv");
    ok(&[
        "sweep",
        "--preset",
        "paper-built",
        "--alpha=0:40deg:5",
        "--beta",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    let built = Mechanism::preset("paper-built").unwrap();
    assert_eq!(header.join(","), prsviz_core::sweep::header(&built));
    assert!(
        header
            .join(",")
            .ends_with(prsviz_core::sweep::SWEEP_LIMIT_COLUMNS)
    );
    let col = |n: &str| header.iter().position(|c| c == n).unwrap();
    // α = 0 to 30° are free; at 40° the ball joints of legs 2 and 3 are past their 30° cone
    // (they reach it at α = 33.2°, where the window's slider stops).
    let limited: Vec<&str> = rows.iter().map(|r| r[col("limited_by")].as_str()).collect();
    assert_eq!(limited, ["", "", "", "", "spherical2"]);
    let reachable: Vec<&str> = rows.iter().map(|r| r[col("reachable")].as_str()).collect();
    assert_eq!(reachable, ["true", "true", "true", "true", "false"]);
    for r in &rows[4..] {
        assert_eq!(
            r[col("ici1")],
            "",
            "a pose the machine cannot take has no ICI"
        );
        assert!(r[col("spherical2_deg")].parse::<f64>().unwrap() > 30.0);
    }
    let table = ok(&["pose", "--preset", "paper-built", "--alpha", "35deg"]);
    assert!(table.contains("spherical angle (°)"), "{table}");
    assert!(table.contains("limited by spherical2"), "{table}");
    assert!(
        table.contains("leg 2's spherical joint at 31.6°, beyond its 30° cone"),
        "{table}"
    );
    let free = ok(&["pose", "--preset", "paper-built"]);
    assert!(free.contains("limited by nothing"), "{free}");
    // Its [shapes]: the clearance, in the table and in the sweep's column, the pose's own.
    assert!(
        free.contains("clearance  3.90444 mm between link1-platform (1 mm allowed)"),
        "{free}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["pose", "--preset", "paper-built", "--json"])).unwrap();
    assert_eq!(json["closest_pair"], "link1-platform");
    assert_eq!(json["interfering"], serde_json::json!([]));
    assert_eq!(
        rows[0][col("clearance_m")].parse::<f64>().unwrap(),
        json["clearance_m"].as_f64().unwrap()
    );
    // export goes on with the same columns, its rows the poses' (a drive's force the row's τ).
    let exported = dir.path().join("export.csv");
    ok(&[
        "export",
        "--preset",
        "paper-built",
        "--trajectory",
        "paper-eq23",
        "--samples",
        "7",
        "--out",
        exported.to_str().unwrap(),
    ]);
    let (eheader, erows) = read_csv(&exported);
    assert_eq!(eheader.join(","), prsviz_core::export::header(&built));
    assert_eq!(
        eheader.join(","),
        format!(
            "{},{}",
            prsviz_core::export::EXPORT_COLUMNS,
            prsviz_core::sweep::SWEEP_LIMIT_COLUMNS
        )
    );
    let ecol = |n: &str| eheader.iter().position(|c| c == n).unwrap();
    let home = &erows[0];
    assert_eq!(home[ecol("clearance_m")], rows[0][col("clearance_m")]);
    assert_eq!(home[ecol("revolute1_deg")], rows[0][col("revolute1_deg")]);
    assert!(erows.iter().all(|r| r[ecol("limited_by")].is_empty()));
    // The paper's export and sweep have none of these columns.
    let paper = dir.path().join("paper.csv");
    ok(&[
        "export",
        "--trajectory",
        "paper-eq23",
        "--samples",
        "3",
        "--out",
        paper.to_str().unwrap(),
    ]);
    assert_eq!(
        read_csv(&paper).0.join(","),
        prsviz_core::export::EXPORT_COLUMNS
    );
    // The paper's table has no such rows.
    assert!(!ok(&["pose"]).contains("spherical angle"));
    assert!(ok(&["presets"]).contains("paper-built"));
}

#[test]
fn sweep_specs_are_validated() {
    let err = fails(&["sweep", "--alpha", "0:1", "--out", "x.csv"]);
    assert!(
        err.contains("'--alpha <ALPHA>': `0:1`: expected a value or START:STOP:COUNT"),
        "{err}"
    );
    let err = fails(&["sweep", "--beta", "0:1:zero", "--out", "x.csv"]);
    assert!(err.contains("COUNT `zero` is not a whole number"), "{err}");
    let err = fails(&["sweep", "--z", "0:1:0", "--out", "x.csv"]);
    assert!(err.contains("COUNT must be at least 1"), "{err}");
}

#[test]
fn listings_show_presets_and_trajectories() {
    let out = ok(&["presets"]);
    assert!(out.contains("paper ") && out.contains("paper-swapped-inertia"));
    let out = ok(&["trajectories"]);
    for name in [
        "paper-eq23",
        "paper-eq29",
        "tilt-circle",
        "heave-and-tilt",
        "edge-sweep",
        "figure-eight",
    ] {
        assert!(out.contains(name), "{name} missing: {out}");
    }
}

#[test]
fn trajectory_files_export_and_check() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wave.toml");
    std::fs::write(
        &path,
        "name = \"wave\"\nduration = 2.0\nsamples = 21\nalpha = \"deg(5)*sin(pi*t)\"\nbeta = 0\n\
         [z]\ninterpolation = \"cubic\"\nkeyframes = [[0, 0.08], [1, 0.09], [2, 0.08]]\n",
    )
    .unwrap();
    let out = dir.path().join("wave.csv");
    ok(&[
        "export",
        "--trajectory",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 21, "the file's samples hint sets the row count");
    let report = ok(&["check", path.to_str().unwrap()]);
    assert!(report.contains("ok: every sample is reachable"), "{report}");
    // edge-sweep only warns: exit 0, warnings listed.
    let report = ok(&["check", "edge-sweep"]);
    assert!(report.contains("warning: M_2 ≤ 0"), "{report}");
    // An unreachable motion fails with its interval and leg.
    let bad = unreachable_trajectory(dir.path());
    let out = prsviz(&["check", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("error:   leg 1 unreachable for t ∈ ["),
        "{stdout}"
    );
    // A broken expression points at its column.
    std::fs::write(
        &bad,
        "duration = 3\nalpha = \"0.12*sine(t)\"\nbeta = 0\nz = 0.08\n",
    )
    .unwrap();
    let err = fails(&["check", bad.to_str().unwrap()]);
    assert!(
        err.contains("bad.toml:2: field `alpha`: expression error at column 6"),
        "{err}"
    );
    assert!(err.contains("  0.12*sine(t)\n       ^"), "{err}");
    let err = fails(&["export", "--trajectory", "missing.toml", "--out", "x.csv"]);
    assert!(
        err.contains("cannot read trajectory file missing.toml"),
        "{err}"
    );
}

/// The render command on a machine with an adapter (lavapipe in CI): a still, and a sequence
/// with numbered frames, a GIF, and no temporary files left behind.
#[test]
fn render_writes_stills_sequences_and_gifs() {
    if crate::binary::gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let still = dir.path().join("still.png");
    ok(&[
        "render",
        "--alpha",
        "5deg",
        "--size",
        "320x200",
        "--out",
        still.to_str().unwrap(),
    ]);
    let img = image::open(&still).unwrap();
    assert_eq!((img.width(), img.height()), (320, 200));
    let frames = dir.path().join("frames");
    let gif = dir.path().join("anim.gif");
    ok(&[
        "render",
        "--trajectory",
        "paper-eq29",
        "--frames",
        "4",
        "--size",
        "160x90",
        "--gif",
        gif.to_str().unwrap(),
        "--gif-width",
        "80",
        "--out",
        frames.to_str().unwrap(),
    ]);
    let mut names: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png"
        ]
    );
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    use image::AnimationDecoder;
    assert_eq!(decoder.into_frames().count(), 4);
    // A trajectory that leaves the workspace fails before any frame is written.
    let bad = unreachable_trajectory(dir.path());
    let out = dir.path().join("bad-frames");
    let err = fails(&[
        "render",
        "--trajectory",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("leg 1 unreachable"), "{err}");
    assert!(!out.exists());
    let err = fails(&["render", "--size", "10x10", "--out", "x.png"]);
    assert!(err.contains("16 to 8192"), "{err}");
}

/// With no adapter at all (here: asking for a backend Linux lacks), `render` says what to
/// install and fails; the commands that need no GPU keep working.
#[test]
fn render_without_an_adapter_says_what_to_install() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let run = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(["render", "--out", out.to_str().unwrap()])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8(run.stderr).unwrap();
    assert!(err.contains("no graphics adapter found"), "{err}");
    assert!(
        err.contains("apt-get install mesa-vulkan-drivers libvulkan1"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists());
    let pose = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args(["pose", "--json"])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    assert!(pose.status.success());
}

/// Without a display the visualiser says so, points to the headless commands and fails cleanly.
#[test]
fn visualiser_without_a_display_points_to_the_headless_commands() {
    let run = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8(run.stderr).unwrap();
    assert!(err.contains("no display"), "{err}");
    assert!(
        err.contains("prsviz render") && err.contains("prsviz plot"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// Two CSVs with the same header and rows, numbers equal to 1e-12 relative (of the larger, or
/// 1e-12 absolute near zero) and every other field identical.
fn assert_csv_close(a: &Path, b: &Path) {
    let (ha, ra) = read_csv(a);
    let (hb, rb) = read_csv(b);
    assert_eq!(ha, hb, "{} vs {}", a.display(), b.display());
    assert_eq!(ra.len(), rb.len());
    for (k, (x, y)) in ra.iter().zip(&rb).enumerate() {
        for (c, (u, v)) in x.iter().zip(y).enumerate() {
            match (u.parse::<f64>(), v.parse::<f64>()) {
                (Ok(p), Ok(q)) => assert!(
                    (p - q).abs() <= 1e-12 * p.abs().max(q.abs()).max(1.0),
                    "{}: row {k}, {}: {p} vs {q}",
                    a.display(),
                    ha[c]
                ),
                _ => assert_eq!(u, v, "{}: row {k}, {}", a.display(), ha[c]),
            }
        }
    }
}

/// With vertical rails (θ = 90°, the default and written out) every output equals what the
/// model gave before inclined rails existed: `tests/reference/` holds exports and a sweep made by
/// the vertical-only model (commit "Reference outputs of the vertical-rail model").
#[test]
fn vertical_rails_reproduce_the_reference_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference");
    let explicit = dir.path().join("paper-90.toml");
    let text = prsviz_core::model::mechanism::PRESETS[0]
        .1
        .replace("[geometry]", "[geometry]\nrail_inclination_deg = 90.0");
    std::fs::write(&explicit, text).unwrap();
    for preset in ["paper", "paper-swapped-inertia"] {
        for traj in ["paper-eq23", "figure-eight", "edge-sweep", "heave-and-tilt"] {
            let out = dir.path().join(format!("{preset}-{traj}.csv"));
            let s = out.to_str().unwrap();
            ok(&[
                "export",
                "--trajectory",
                traj,
                "--samples",
                "41",
                "--preset",
                preset,
                "--out",
                s,
            ]);
            assert_csv_close(&out, &reference.join(format!("{preset}-{traj}.csv")));
        }
    }
    let out = dir.path().join("explicit.csv");
    let s = out.to_str().unwrap();
    let m = explicit.to_str().unwrap();
    ok(&[
        "export",
        "--trajectory",
        "figure-eight",
        "--samples",
        "41",
        "--mechanism",
        m,
        "--out",
        s,
    ]);
    assert_csv_close(&out, &reference.join("paper-figure-eight.csv"));
    let out = dir.path().join("sweep.csv");
    let s = out.to_str().unwrap();
    let grid = [
        "--alpha=-40deg:40deg:17",
        "--beta=-40deg:40deg:17",
        "--z",
        "0.07:0.1:4",
    ];
    ok(&[&["sweep", "--out", s][..], &grid[..]].concat());
    assert_csv_close(&out, &reference.join("paper-sweep.csv"));
}

/// An inclined sweep analyses every z: its rows equal the per-pose analysis at that z, and the
/// ICI changes with z at fixed tilt.
#[test]
fn inclined_sweep_rows_follow_z() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep.csv");
    let s = out.to_str().unwrap();
    ok(&[
        "sweep",
        "--preset",
        "paper-rails-75deg",
        "--alpha=-6deg:6deg:3",
        "--beta",
        "4deg",
        "--z",
        "0.07:0.1:4",
        "--out",
        s,
    ]);
    let (header, rows) = read_csv(&out);
    assert_eq!(rows.len(), 12);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let opts = AnalysisOptions::default();
    let mut icis = Vec::new();
    for row in &rows {
        let f = |name: &str| row[col(name)].parse::<f64>().unwrap();
        let pose = Pose::new(f("alpha"), f("beta"), f("z"));
        let a = StaticAnalysis::at(&mech, pose, &opts).unwrap();
        assert!((f("ici1") - a.coupling.ici[0]).abs() < 1e-12, "{row:?}");
        assert!((f("m3") - a.coupling.dominance_kg[2]).abs() < 1e-12);
        assert!((f("detJ") - a.coupling.det_j).abs() < 1e-15);
        icis.push(f("ici1"));
    }
    // Rows run z fastest: the four z of the first tilt differ.
    assert!((icis[0] - icis[3]).abs() > 1e-4, "{icis:?}");
}

/// `simulate --trajectory` (open loop) writes the `export` columns of the simulated motion and
/// the tracking error; over the first second of `paper-eq23` (before the open-loop instability,
/// crates/prsviz-core/src/simulate/tests.rs) the simulated rows equal `export`'s to 1e-9 m, and τ is the export's.
#[test]
fn simulate_open_loop_csv_follows_the_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let traj = dir.path().join("eq23-1s.toml");
    std::fs::write(
        &traj,
        "duration = 1.0\nalpha = \"pi*t/90\"\nbeta = 0.0\nz = \"0.084846 + 0.005*t^3\"\n",
    )
    .unwrap();
    let (sim, exp) = (dir.path().join("sim.csv"), dir.path().join("exp.csv"));
    let t = traj.to_str().unwrap();
    ok(&[
        "simulate",
        "--trajectory",
        t,
        "--samples",
        "51",
        "--out",
        sim.to_str().unwrap(),
    ]);
    ok(&[
        "export",
        "--trajectory",
        t,
        "--samples",
        "51",
        "--out",
        exp.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&sim);
    assert_eq!(header.join(","), prsviz_core::export::SIMULATION_COLUMNS);
    let (eh, erows) = read_csv(&exp);
    assert_eq!(header[..eh.len()], eh[..]);
    assert_eq!(rows.len(), 51);
    let f = |s: &str| s.parse::<f64>().unwrap();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (r, e) in rows.iter().zip(&erows) {
        for name in ["h1", "h2", "h3"] {
            assert!(
                (f(&r[col(name)]) - f(&e[col(name)])).abs() < 1e-9,
                "{name} at t = {}",
                r[0]
            );
        }
        for name in ["tau1", "tau2", "tau3"] {
            assert!(
                (f(&r[col(name)]) - f(&e[col(name)])).abs() < 1e-9,
                "{name} at t = {}",
                r[0]
            );
        }
        for (i, err) in ["err1", "err2", "err3"].iter().enumerate() {
            let h = f(&r[col(&format!("h{}", i + 1))]);
            let href = f(&r[col(&format!("href{}", i + 1))]);
            assert_eq!(f(&r[col(err)]), h - href);
            assert!(f(&r[col(err)]).abs() < 1e-9);
        }
    }
}

/// τ = 0 with gravity off, from a trajectory's initial velocity: the energy column is conserved
/// to 1e-8 over 10 s, and it is the kinetic energy of the independent model in crates/prsviz-core/tests/formulas/common
/// (body velocities by differences of positions) to 1e-7.
#[test]
fn simulate_free_motion_conserves_the_independent_energy() {
    let dir = tempfile::tempdir().unwrap();
    let mech_path = dir.path().join("weightless.toml");
    let text = std::fs::read_to_string("assets/mechanisms/paper.toml")
        .unwrap()
        .replace(
            "gravity_mps2 = [0.0, 0.0, -9.81]",
            "gravity_mps2 = [0.0, 0.0, 0.0]",
        );
    std::fs::write(&mech_path, text).unwrap();
    let traj = dir.path().join("push.toml");
    std::fs::write(
        &traj,
        "duration = 10.0\nalpha = \"0.012*t\"\nbeta = \"-0.009*t\"\nz = \"0.084846 + 0.0004*t\"\n",
    )
    .unwrap();
    let out = dir.path().join("free.csv");
    ok(&[
        "simulate",
        "--mechanism",
        mech_path.to_str().unwrap(),
        "--trajectory",
        traj.to_str().unwrap(),
        "--control",
        "none",
        "--samples",
        "41",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let f = |r: &Vec<String>, name: &str| r[col(name)].parse::<f64>().unwrap();
    let mech = Mechanism::from_file(&mech_path).unwrap();
    let e0 = f(&rows[0], "energy_j");
    for r in &rows {
        let e = f(r, "energy_j");
        assert!(((e - e0) / e0).abs() <= 1e-8, "t = {}: {e} vs {e0}", r[0]);
        let q = nalgebra::Vector3::new(f(r, "alpha"), f(r, "beta"), f(r, "z"));
        let hd = nalgebra::Vector3::new(f(r, "hd1"), f(r, "hd2"), f(r, "hd3"));
        let qd = common::jacobian(&mech, &q).try_inverse().unwrap() * hd;
        let independent = common::kinetic_energy(&mech, &q, &qd);
        assert!(
            ((independent - e) / e).abs() <= 1e-7,
            "t = {}: {independent} vs {e}",
            r[0]
        );
        // τ = 0 and no gravity: every applied force is zero.
        assert_eq!(f(r, "tau1"), 0.0);
    }
    // It moved: 10 s at these rates tilts the platform by about 0.12 rad.
    assert!(f(rows.last().unwrap(), "alpha").abs() > 0.05);
}

/// PD at a held pose with a set-point step: the stepped slider settles on the new set-point,
/// the others are disturbed and come back (the crosstalk).
#[test]
fn simulate_pd_step_settles() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("step.csv");
    ok(&[
        "simulate",
        "--control",
        "pd",
        "--kp",
        "4000",
        "--kd",
        "40",
        "--alpha",
        "5deg",
        "--step",
        "2=1mm@0.05",
        "--duration",
        "0.6",
        "--samples",
        "121",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let f = |r: &Vec<String>, name: &str| r[col(name)].parse::<f64>().unwrap();
    let first = &rows[0];
    let last = rows.last().unwrap();
    assert!((f(last, "h2") - f(first, "h2") - 1e-3).abs() < 1e-6);
    assert!((f(last, "href2") - f(first, "href2") - 1e-3).abs() < 1e-15);
    for leg in ["h1", "h3"] {
        let peak = rows
            .iter()
            .map(|r| (f(r, leg) - f(first, leg)).abs())
            .fold(0.0, f64::max);
        // A thousandth of the step at least (5 µm for leg 1, 0.1 mm for leg 3 at this pose).
        assert!(peak > 1e-6, "{leg} was not disturbed: {peak}");
        assert!((f(last, leg) - f(first, leg)).abs() < 1e-6);
    }
    // Before the step nothing moves: the feedforward holds the pose exactly.
    for r in rows.iter().filter(|r| f(r, "t") < 0.05) {
        assert!(f(r, "err2").abs() < 1e-12, "{}", r[0]);
    }
}

/// A run that leaves the workspace keeps what it computed: the rows up to the stop, and an exit
/// status of 1 with the time, the leg and the reason.
#[test]
fn simulate_stops_at_the_rail_end_keeping_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fall.csv");
    let err = fails(&[
        "simulate",
        "--control",
        "none",
        "--duration",
        "0.2",
        "--samples",
        "201",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("t = 0.0880"), "{err}");
    assert!(
        err.contains("leg 1 cannot reach") && err.contains("lower end"),
        "{err}"
    );
    assert!(
        err.contains("the 89 rows before it") && err.contains("are written to"),
        "{err}"
    );
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 89);
}

/// `mjcf` writes a well-formed model with the parts docs/simulation.md lists.
#[test]
fn mjcf_has_the_documented_structure() {
    let xml = ok(&["mjcf", "--preset", "paper-rails-75deg", "--out", "-"]);
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let count = |tag: &str| doc.descendants().filter(|n| n.has_tag_name(tag)).count();
    assert_eq!(count("freejoint"), 1);
    assert_eq!(count("connect"), 3);
    assert_eq!(count("motor"), 3);
    let joints: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("joint"))
        .map(|n| (n.attribute("name").unwrap(), n.attribute("type").unwrap()))
        .collect();
    assert_eq!(
        joints,
        [
            ("slide1", "slide"),
            ("hinge1", "hinge"),
            ("slide2", "slide"),
            ("hinge2", "hinge"),
            ("slide3", "slide"),
            ("hinge3", "hinge")
        ]
    );
    // The slide axes are the inclined rails' e_i (θ = 75°: e_z component sin 75°).
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let (_, s) = mech.geometry.rail_cos_sin();
    for n in doc
        .descendants()
        .filter(|n| n.attribute("type") == Some("slide"))
    {
        let axis: Vec<f64> = n
            .attribute("axis")
            .unwrap()
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!((axis[2] - s).abs() < 1e-15, "{axis:?}");
    }
    // Masses as the mechanism's.
    let masses: f64 = doc
        .descendants()
        .filter(|n| n.has_tag_name("inertial"))
        .map(|n| n.attribute("mass").unwrap().parse::<f64>().unwrap())
        .sum();
    assert!((masses - mech.total_mass_kg()).abs() < 1e-15);
}

/// `pose --stiffness` adds the natural frequencies; the JSON's satisfy det(K − ω² M_g) = 0 with
/// the JSON's own M_g, and the mechanism file's stiffness is the default.
#[test]
fn pose_reports_natural_frequencies() {
    let out = ok(&[
        "pose",
        "--alpha",
        "4deg",
        "--stiffness",
        "1e5,2e5,3e5",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mg = nalgebra::Matrix3::from_fn(|i, j| v["joint_mass_matrix"][i][j].as_f64().unwrap());
    let k = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e5, 2e5, 3e5));
    let modes = &v["natural_modes"];
    for j in 0..3 {
        let w = modes["omega_rad_s"][j].as_f64().unwrap();
        let f = modes["frequencies_hz"][j].as_f64().unwrap();
        assert!((w / std::f64::consts::TAU - f).abs() < 1e-12 * f);
        let det = (k - mg * (w * w)).determinant();
        assert!(det.abs() < 1e-9 * k.determinant(), "mode {j}: det {det:e}");
    }
    let table = ok(&["pose", "--stiffness", "2e5"]);
    assert!(
        table.contains("natural frequencies") && table.contains("f (Hz)"),
        "{table}"
    );
    assert!(!table.contains("-0.000000"), "{table}");
    let plain = ok(&["pose", "--json"]);
    assert!(!plain.contains("natural_modes"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stiff.toml");
    let text = std::fs::read_to_string("assets/mechanisms/paper.toml").unwrap()
        + "stiffness_n_per_m = 2e5\n";
    std::fs::write(&path, text).unwrap();
    let from_file = ok(&["pose", "--mechanism", path.to_str().unwrap(), "--json"]);
    let a: serde_json::Value = serde_json::from_str(&from_file).unwrap();
    let b: serde_json::Value =
        serde_json::from_str(&ok(&["pose", "--stiffness", "2e5", "--json"])).unwrap();
    assert_eq!(a["natural_modes"], b["natural_modes"]);
}

fn ffprobe(path: &Path, entries: &str) -> String {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-count_frames"])
        .args([
            "-show_entries",
            entries,
            "-of",
            "default=noprint_wrappers=1",
        ])
        .arg(path)
        .output()
        .expect("ffprobe (the test script installs ffmpeg)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `render --video`: an H.264 (yuv420p) MP4 whose frame count and duration are the sequence's at
/// its fps, and whose frames decode to the PNG frames of the same run. The bounds: libx264 at
/// crf 18 misses a flat colour by a level or two (the mean: measured 1.7 to 2.2 of 255 over the
/// three frames checked; bound 3), and 4:2:0 halves the colour resolution, which smears the
/// colour edges of links and labels (the tail: 99 % of the channel values within 7 to 15 of
/// 255 measured; bound 24).
#[test]
fn render_video_matches_the_frames() {
    if crate::binary::gpu_tests_skipped() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let frames_dir = dir.path().join("frames");
    let video = dir.path().join("eq23.mp4");
    ok(&[
        "render",
        "--trajectory",
        "paper-eq23",
        "--size",
        "320x180",
        "--out",
        frames_dir.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
    ]);
    // paper-eq23: 3 s at 30 frames/s, both ends: 91 frames, 91/30 s.
    let info = ffprobe(
        &video,
        "stream=codec_name,pix_fmt,width,height,r_frame_rate,nb_read_frames,duration",
    );
    for line in [
        "codec_name=h264",
        "pix_fmt=yuv420p",
        "width=320",
        "height=180",
        "r_frame_rate=30/1",
        "nb_read_frames=91",
    ] {
        assert!(info.lines().any(|l| l == line), "{line} in {info}");
    }
    let duration: f64 = info
        .lines()
        .find_map(|l| l.strip_prefix("duration="))
        .unwrap()
        .parse()
        .unwrap();
    assert!((duration - 91.0 / 30.0).abs() < 1e-3, "{duration}");
    for k in [0usize, 45, 90] {
        let decoded = dir.path().join(format!("decoded_{k}.png"));
        let status = Command::new("ffmpeg")
            .args(["-v", "error", "-y", "-i"])
            .arg(&video)
            .args(["-vf", &format!("select=eq(n\\,{k})"), "-frames:v", "1"])
            .arg(&decoded)
            .status()
            .unwrap();
        assert!(status.success());
        let a = image::open(frames_dir.join(format!("frame_{k:05}.png")))
            .unwrap()
            .to_rgb8();
        let b = image::open(&decoded).unwrap().to_rgb8();
        assert_eq!(a.dimensions(), b.dimensions());
        let mut diffs: Vec<u8> = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(x, y)| x.abs_diff(*y))
            .collect();
        let mean = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
        diffs.sort_unstable();
        let p99 = diffs[diffs.len() * 99 / 100];
        eprintln!("frame {k}: mean difference {mean:.2}, 99th percentile {p99}");
        assert!(mean <= 3.0, "frame {k}: mean difference {mean}");
        assert!(p99 <= 24, "frame {k}: 99th percentile {p99}");
    }
}

/// Without the `ffmpeg` program `--video` says which package to install, before anything is
/// rendered, and writes nothing.
#[test]
fn render_video_without_ffmpeg_names_the_package() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("v.mp4");
    let out = Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .env("PATH", dir.path())
        .args(["render", "--trajectory", "paper-eq23", "--video"])
        .arg(&video)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("ffmpeg") && err.contains("apt-get install ffmpeg"),
        "{err}"
    );
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}

/// A vertical load on the platform that the feedforward does not know (gravity compensation
/// only): with vertical rails at home each slider carries a third of it, so each sags by
/// F / (3 K_p) once the transient has died away, the closed form to 1e-9 m.
#[test]
fn simulate_a_load_sags_the_sliders_by_the_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("load.csv");
    ok(&[
        "simulate",
        "--control",
        "pd",
        "--kp",
        "2000",
        "--kd",
        "4",
        "--feedforward",
        "gravity",
        "--wrench",
        "0,0,-0.5,0,0,0",
        "--duration",
        "0.5",
        "--samples",
        "51",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let last = rows.last().unwrap();
    for e in ["err1", "err2", "err3"] {
        let sag: f64 = last[col(e)].parse().unwrap();
        assert!((sag + 0.5 / 3.0 / 2000.0).abs() < 1e-9, "{e}: {sag}");
    }
}

/// A built machine's drives saturate and its joints stop a run (docs/real-machine.md). A PD
/// step of 5 mm at 2000 N/m on paper-built (5 N drives) asks slider 1 for about 10 N: the run
/// and the same run on the machine without a force limit agree up to the step; at the step the
/// unlimited run's force is the one asked for, above 5 N, and the limited run applies 5 N and
/// marks `saturated1`; no force is ever beyond 5 N, and a drive is marked exactly where it gives
/// its limit. The applied forces are the ones the dynamics used: the energy the drives put in
/// after the step, ∫ τ·ḣ dt, is the change of T + V to 1e-4 of the work. A 50 mm step tilts the platform until
/// leg 3's ball joint reaches its cone: the run stops there, naming it, its rows within range.
#[test]
fn simulate_saturates_the_drives_and_stops_at_a_joint_limit() {
    let dir = tempfile::tempdir().unwrap();
    let built = Mechanism::preset("paper-built").unwrap();
    let mut free = built.clone();
    free.drives = Default::default();
    let free_path = dir.path().join("unlimited.toml");
    std::fs::write(&free_path, free.to_toml()).unwrap();
    let run = |mech: &[&str], step: &str, out: &Path| {
        let mut args = vec!["simulate"];
        args.extend_from_slice(mech);
        args.extend_from_slice(&[
            "--control",
            "pd",
            "--kp",
            "2000",
            "--kd",
            "40",
            "--step",
            step,
            "--duration",
            "0.2",
            "--samples",
            "8001",
            "--out",
            out.to_str().unwrap(),
        ]);
        prsviz(&args)
    };
    let limited = dir.path().join("limited.csv");
    let unlimited = dir.path().join("unlimited.csv");
    assert!(
        run(&["--preset", "paper-built"], "1=5mm@0.05", &limited)
            .status
            .success()
    );
    let o = run(
        &["--mechanism", free_path.to_str().unwrap()],
        "1=5mm@0.05",
        &unlimited,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = read_csv(&limited);
    let (free_header, free_rows) = read_csv(&unlimited);
    assert!(
        header
            .join(",")
            .ends_with(",saturated1,saturated2,saturated3")
    );
    assert!(!free_header.iter().any(|h| h.starts_with("saturated")));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let f = |r: &Vec<String>, name: &str| r[col(name)].parse::<f64>().unwrap();
    let step = rows.iter().position(|r| f(r, "t") >= 0.05 - 1e-12).unwrap();
    for k in 0..step {
        assert_eq!(rows[k][..33], free_rows[k][..33], "row {k}");
    }
    let asked = free_rows[step][col("tau1")].parse::<f64>().unwrap();
    assert!(asked > 9.0, "the step asks for {asked} N");
    assert_eq!(f(&rows[step], "tau1"), 5.0);
    assert_eq!(rows[step][col("saturated1")], "true");
    let mut saturated = 0;
    for r in &rows {
        for leg in 1..=3 {
            let tau = f(r, &format!("tau{leg}"));
            assert!(tau.abs() <= 5.0, "t = {}: {tau}", r[0]);
            let marked = r[col(&format!("saturated{leg}"))] == "true";
            assert_eq!(marked, tau.abs() == 5.0, "t = {}", r[0]);
            saturated += usize::from(marked);
        }
    }
    assert!(saturated >= 1);
    // The energy balance with the forces applied: Simpson's rule over each pair of sample
    // intervals after the step (25 µs apart: the PD transient's time constant, m/k_d ≈ 0.6 ms,
    // is 24 samples; the force jumps at the step itself, where ḣ = 0, and its slope where the
    // drive leaves saturation, which leaves 4e-5 of the work at this spacing and 4e-7 without a
    // limit).
    let power = |r: &Vec<String>| {
        (1..=3)
            .map(|i| f(r, &format!("tau{i}")) * f(r, &format!("hd{i}")))
            .sum::<f64>()
    };
    let (mut work, mut scale) = (0.0, 0.0);
    let mut k = step;
    while k + 2 < rows.len() {
        let dt = f(&rows[k + 1], "t") - f(&rows[k], "t");
        let (a, b, c) = (power(&rows[k]), power(&rows[k + 1]), power(&rows[k + 2]));
        work += dt / 3.0 * (a + 4.0 * b + c);
        scale += dt / 3.0 * (a.abs() + 4.0 * b.abs() + c.abs());
        k += 2;
    }
    let de = f(&rows[k], "energy_j") - f(&rows[step], "energy_j");
    // Had the dynamics applied the force asked for, the excess over 5 N while saturated (0.6
    // ms; about 2.5 N · 0.06 m/s · 0.6 ms = 1e-4 J, 6 % of the work) would be missing here.
    assert!(
        (de - work).abs() <= 1e-4 * scale,
        "ΔE {de} vs work {work} of {scale}"
    );
    // A step that tilts the platform past a ball joint's cone stops the run there.
    let far = dir.path().join("far.csv");
    let o = prsviz(&[
        "simulate",
        "--preset",
        "paper-built",
        "--control",
        "pd",
        "--kp",
        "200",
        "--kd",
        "4",
        "--step",
        "1=50mm@0.05",
        "--duration",
        "1",
        "--samples",
        "101",
        "--out",
        far.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "the mechanism reaches a limit of the machine: leg 3's spherical joint at its 30° cone"
        ),
        "{err}"
    );
    let (_, far_rows) = read_csv(&far);
    let real = prsviz_core::model::RealLimits::of(&built).unwrap();
    let last = far_rows.last().unwrap();
    let q = |n: &str| last[col(n)].parse::<f64>().unwrap();
    let k = prsviz_core::model::Kinematics::at(&built, Pose::new(q("alpha"), q("beta"), q("z")))
        .unwrap();
    assert!(!real.at(&built, &k, None).joint_broken());
    assert!(far_rows.len() < 101);
}
