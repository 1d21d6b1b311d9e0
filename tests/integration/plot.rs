//! Plots: every kind renders, SVG is real XML, the CSV beside each plot is the model's data, a
//! snapshot, and bad arguments.

use std::path::Path;

use crate::binary::{fails, ok, unreachable_trajectory};

use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis, inverse_dynamics};

/// The args of each kind, on small grids so the test is quick.
fn kinds() -> Vec<(&'static str, Vec<&'static str>)> {
    let map = vec!["--alpha=-40deg:40deg:25", "--beta=-40deg:40deg:25"];
    vec![
        (
            "sliders",
            vec!["--trajectory", "paper-eq23", "--samples", "61"],
        ),
        (
            "forces",
            vec!["--trajectory", "paper-eq29", "--samples", "61"],
        ),
        ("ici-z", vec!["--z", "0.07:0.1:13"]),
        ("ici-alpha", vec!["--alpha=-10deg:10deg:41"]),
        ("ici-beta", vec!["--beta=-10deg:10deg:41"]),
        ("ici-map", map.clone()),
        ("detj-map", map.clone()),
        ("dominance-map", map.clone()),
        ("parasitic", map.clone()),
        (
            "crosstalk",
            vec!["--alpha", "5deg", "--duration", "0.05", "--samples", "101"],
        ),
        ("frequency-map", {
            let mut m = map.clone();
            m.extend(["--stiffness", "2e5"]);
            m
        }),
        ("limit-map", {
            let mut m = map.clone();
            m.extend(["--preset", "paper-built"]);
            m
        }),
        ("clearance-map", {
            let mut m = map;
            m.extend(["--preset", "paper-built"]);
            m
        }),
    ]
}

/// `plot limit-map`: each cell's binding limit in the CSV beside the figure (`sweep`'s columns
/// with the limits' after them: leg 1's ball joint binds at α = −40°, the home pose is free,
/// and every leg's ball joint binds somewhere); the paper's CSV is the plain sweep's. (The
/// figure itself is checked to render, PNG and SVG, with the other kinds.)
#[test]
fn the_limit_map_shows_the_binding_limit() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("built.png");
    ok(&[
        "plot",
        "limit-map",
        "--preset",
        "paper-built",
        "--alpha=-40deg:40deg:9",
        "--beta=-40deg:40deg:9",
        "--out",
        png.to_str().unwrap(),
    ]);
    let (header, rows) = read_csv(&dir.path().join("built.csv"));
    let built = prsviz_core::model::Mechanism::preset("paper-built").unwrap();
    assert_eq!(header.join(","), prsviz_core::sweep::header(&built));
    let col = |n: &str| header.iter().position(|c| c == n).unwrap();
    let at = |a: f64, b: f64| {
        rows.iter()
            .find(|r| {
                (r[col("alpha")].parse::<f64>().unwrap() - a.to_radians()).abs() < 1e-9
                    && (r[col("beta")].parse::<f64>().unwrap() - b.to_radians()).abs() < 1e-9
            })
            .unwrap()
    };
    assert_eq!(&at(-40.0, 0.0)[col("limited_by")], "spherical1");
    assert_eq!(&at(0.0, 0.0)[col("limited_by")], "");
    assert_eq!(&at(0.0, 0.0)[col("reachable")], "true");
    let named: std::collections::HashSet<&str> =
        rows.iter().map(|r| &r[col("limited_by")]).collect();
    for name in ["", "spherical1", "spherical2", "spherical3"] {
        assert!(named.contains(name), "{name} missing: {named:?}");
    }
    let paper = dir.path().join("paper.png");
    ok(&["plot", "limit-map", "--out", paper.to_str().unwrap()]);
    let (header, _) = read_csv(&dir.path().join("paper.csv"));
    assert_eq!(header.join(","), prsviz_core::sweep::SWEEP_COLUMNS);
}

/// Every map of a built machine draws its limited cells in their class's colour, as the
/// window's map does (docs/real-machine.md): paper-built's ICI, det J, frequency and crosstalk
/// maps have the joint limit's tan, and its parasitic maps of a file with thick links the
/// raspberry of parts that meet; the paper's maps have neither colour.
#[test]
fn maps_draw_a_built_machines_limited_cells_in_their_colours() {
    let dir = tempfile::tempdir().unwrap();
    let count = |png: &std::path::Path, colour: [u8; 3]| {
        image::open(png)
            .unwrap()
            .to_rgb8()
            .pixels()
            .filter(|p| p.0 == colour)
            .count()
    };
    let tan = prsviz_render::palette::JOINT_LIMIT;
    let raspberry = prsviz_render::palette::INTERFERENCE;
    let mut thick = Mechanism::preset("paper-built").unwrap();
    thick.joints = Default::default();
    thick.drives = Default::default();
    thick.shapes.as_mut().unwrap().link_radius_m = Some(0.004);
    let thick_path = dir.path().join("thick.toml");
    std::fs::write(&thick_path, thick.to_toml()).unwrap();
    let built = vec!["--preset", "paper-built"];
    for (kind, mech, extra, colour) in [
        ("ici-map", built.clone(), vec![], tan),
        ("detj-map", built.clone(), vec![], tan),
        (
            "parasitic",
            vec!["--mechanism", thick_path.to_str().unwrap()],
            vec![],
            raspberry,
        ),
        // Their rows carry no limits: the cells' limits are found pose by pose.
        (
            "frequency-map",
            built.clone(),
            vec!["--stiffness", "2e5"],
            tan,
        ),
        ("crosstalk-map", built.clone(), vec![], tan),
    ] {
        let plot = |mech: &[&str], png: &std::path::Path| {
            let mut args = vec![
                "plot",
                kind,
                "--alpha=-45deg:45deg:31",
                "--beta=-45deg:45deg:31",
            ];
            args.extend(mech);
            args.extend(&extra);
            args.extend(["--out", png.to_str().unwrap()]);
            ok(&args);
        };
        let png = dir.path().join(format!("{kind}.png"));
        plot(&mech, &png);
        assert!(
            count(&png, colour) > 1000,
            "{kind}: {}",
            count(&png, colour)
        );
        let paper = dir.path().join(format!("{kind}-paper.png"));
        plot(&[], &paper);
        assert_eq!(count(&paper, tan) + count(&paper, raspberry), 0, "{kind}");
    }
    // The clearance map needs [shapes]: without, refused naming the section, nothing written.
    let e = fails(&[
        "plot",
        "clearance-map",
        "--out",
        dir.path().join("c.png").to_str().unwrap(),
    ]);
    assert!(e.contains("has no [shapes] section"), "{e}");
    assert!(!dir.path().join("c.png").exists());
}

#[test]
fn every_kind_renders_png_of_the_size_and_svg_that_parses() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, extra) in kinds() {
        let plot_to = |out: &std::path::Path| {
            let mut args = vec![
                "plot",
                kind,
                "--size",
                "640x400",
                "--out",
                out.to_str().unwrap(),
            ];
            args.extend(extra.iter());
            ok(&args);
        };
        let png = dir.path().join(format!("{kind}.png"));
        plot_to(&png);
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (640, 400), "{kind}");
        // Not blank: plenty of non-white pixels, in more than a handful of colours.
        let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(inked > 640 * 400 / 50, "{kind}: only {inked} inked pixels");
        let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(colours.len() > 20, "{kind}: {} colours", colours.len());
        assert!(
            dir.path().join(format!("{kind}.csv")).exists(),
            "{kind}: no CSV"
        );

        let svg = dir.path().join(format!("{kind}.svg"));
        plot_to(&svg);
        let text = std::fs::read_to_string(&svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        // True vector output: text stays text, shapes stay shapes.
        assert!(
            doc.descendants().any(|n| n.has_tag_name("text")),
            "{kind}: no text"
        );
        assert!(
            doc.descendants()
                .any(|n| n.has_tag_name("polyline") || n.has_tag_name("rect")),
            "{kind}: no shapes"
        );
        assert!(
            !doc.descendants().any(|n| n.has_tag_name("image")),
            "{kind}: a raster inside"
        );
    }
}

/// Without --size a figure takes its kind's size: three maps side by side a wide one, which they
/// fill (at 1280 × 720 they took 13 % of it, in a band of white; now more than a third).
#[test]
fn three_map_figures_are_wide_and_filled() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, size, extra) in [
        ("parasitic", (1800, 640), vec![]),
        ("frequency-map", (1800, 640), vec!["--stiffness", "2e5"]),
        ("ici-map", (1280, 720), vec![]),
    ] {
        let png = dir.path().join(format!("{kind}.png"));
        let mut args = vec!["plot", kind, "--out", png.to_str().unwrap()];
        args.extend(extra);
        ok(&args);
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), size, "{kind}");
        let inked = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        let fraction = inked as f64 / (size.0 * size.1) as f64;
        assert!(fraction > 0.35, "{kind}: {:.0} % inked", 100.0 * fraction);
    }
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().iter().map(str::to_owned).collect();
    (h, r.records().map(Result::unwrap).collect())
}

#[test]
fn plot_data_is_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let mech = Mechanism::paper();
    let out = dir.path().join("a.png");
    ok(&[
        "plot",
        "ici-alpha",
        "--alpha=-10deg:10deg:21",
        "--size",
        "320x200",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&dir.path().join("a.csv"));
    assert_eq!(h.join(","), prsviz_core::sweep::SWEEP_COLUMNS);
    assert_eq!(rows.len(), 21);
    for row in rows.iter().step_by(5) {
        let v = |k: usize| row[k].parse::<f64>().unwrap();
        let a = StaticAnalysis::at(
            &mech,
            Pose::new(v(0), v(1), v(2)),
            &AnalysisOptions::default(),
        )
        .unwrap();
        for i in 0..3 {
            assert!((v(6 + i) - a.coupling.ici[i]).abs() < 1e-12);
            assert!((v(9 + i) - a.coupling.dominance_kg[i]).abs() < 1e-14);
        }
    }
    let out = dir.path().join("f.svg");
    ok(&[
        "plot",
        "forces",
        "--trajectory",
        "paper-eq23",
        "--samples",
        "31",
        "--size",
        "320x200",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (h, rows) = read_csv(&dir.path().join("f.csv"));
    assert_eq!(h.join(","), prsviz_core::export::EXPORT_COLUMNS);
    assert_eq!(rows.len(), 31);
    let eq23 = prsviz_core::trajectory::builtin("paper-eq23").unwrap();
    use prsviz_core::trajectory::Trajectory;
    for row in rows.iter().step_by(6) {
        let t: f64 = row[0].parse().unwrap();
        let s = eq23.sample(t);
        let d = inverse_dynamics(&mech, s.pose, &s.q_dot, &s.q_ddot, None).unwrap();
        for i in 0..3 {
            let tau: f64 = row[16 + i].parse().unwrap();
            assert!((tau - d.forces_n[i]).abs() < 1e-12, "t = {t}");
        }
    }
}

/// A plot against a stored image. plotters rasterises on the CPU with the embedded font, so the
/// image depends on this code alone; the tolerance (0.5 % of pixels more than 24 levels off,
/// mean under 0.5 levels) only absorbs rounding in line rasterisation across CPUs and libm
/// versions. `UPDATE_GOLDEN=1` renews it.
#[test]
fn snapshot_of_ici_beta() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ici-beta.png");
    ok(&[
        "plot",
        "ici-beta",
        "--size",
        "640x360",
        "--out",
        out.to_str().unwrap(),
    ]);
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/plot-ici-beta.png");
    if std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        std::fs::copy(&out, &golden).unwrap();
        return;
    }
    let a = image::open(&golden).unwrap().to_rgb8();
    let b = image::open(&out).unwrap().to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut far, mut sum) = (0usize, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d: Vec<u32> = (0..3)
            .map(|c| (p[c] as i32 - q[c] as i32).unsigned_abs())
            .collect();
        sum += d.iter().map(|&x| x as u64).sum::<u64>();
        far += usize::from(d.iter().any(|&x| x > 24));
    }
    let n = (a.width() * a.height()) as f64;
    assert!(
        far as f64 / n < 0.005 && sum as f64 / (3.0 * n) < 0.5,
        "{far} pixels far off"
    );
}

#[test]
fn bad_plot_arguments_get_clear_errors() {
    let err = fails(&["plot", "pie", "--out", "x.png"]);
    assert!(
        err.contains("invalid value 'pie'") && err.contains("ici-map"),
        "{err}"
    );
    let err = fails(&["plot", "sliders", "--out", "x.png"]);
    assert!(err.contains("needs --trajectory"), "{err}");
    let err = fails(&["plot", "ici-map", "--out", "x.jpg"]);
    assert!(err.contains("must end in .png or .svg"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let bad = unreachable_trajectory(dir.path());
    let out = dir.path().join("f.png");
    let err = fails(&[
        "plot",
        "forces",
        "--trajectory",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("leg 1 unreachable"), "{err}");
    assert!(!out.exists() && !dir.path().join("f.csv").exists());
}

#[test]
fn reproduce_writes_every_figure_and_an_honest_report() {
    let dir = tempfile::tempdir().unwrap();
    // `--quick`: the crosstalk study's simulated grids coarse (the report's take minutes in a
    // debug build); everything else is the report's.
    ok(&[
        "reproduce",
        "--quick",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let report = std::fs::read_to_string(dir.path().join("REPORT.md")).unwrap();
    for needle in [
        "| \\|J\\| at home | 0.00324 | 0.0032485 | 0.0032485 |",
        "0.315580 … 0.315580 (flat)",
        "Fig. 5 cannot come from this mechanism",
        "0.025 < M_i < 0.033",
        "tunes nothing to the figures",
        "## Is Fig. 5 an inclined mechanism?",
        "722 cases",
        "No inclination, with either inertia reading, gives Fig. 5",
        "## How far is the paper's design from the least coupled one?",
        "| `ici_mean` | 0.34623 |",
        "## Does the ICI predict crosstalk?",
        "| κ_ij = \\|M_g(i,j)\\| / M_g(j,j) | +0.832 | +0.893 |",
        "`paper`, simulated (",
        "2 designs, simulated (",
        "best ranked by κ_ij",
        "](crosstalk-study-paper.png)",
        "### By region",
        "| ±10° | simulated | 9 |",
        "| ±30° | linearised |",
        "95 % bootstrap interval (200 resamples",
    ] {
        assert!(report.contains(needle), "REPORT.md lacks {needle:?}");
    }
    // Written outside the repository, the report links to a copy of the corrections page beside
    // it; every relative link in it resolves.
    assert!(
        report.contains("[corrections.md](corrections.md)"),
        "{report}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("corrections.md")).unwrap(),
        prsviz::reproduce::CORRECTIONS
    );
    for link in report.split("](").skip(1) {
        let target = link.split(')').next().unwrap();
        assert!(dir.path().join(target).exists(), "broken link {target}");
    }
    // Every figure the report shows exists, with its data beside it.
    let figures: Vec<&str> = report
        .lines()
        .filter_map(|l| l.strip_prefix("![").and_then(|l| l.split("](").nth(1)))
        .map(|l| l.trim_end_matches(')'))
        .collect();
    // Nine for `paper`, six for the swapped preset (the kinematic ones are shared), the
    // closest case of the Fig. 5 search for each, the optimum's map, and the crosstalk study's
    // scatter of each preset.
    assert_eq!(figures.len(), 20, "{figures:?}");
    for f in figures {
        assert!(dir.path().join(f).exists(), "{f}");
        assert!(
            dir.path().join(f).with_extension("csv").exists(),
            "{f} has no CSV"
        );
    }
    for fig in [
        "fig2-sliders-paper.png",
        "fig4-forces-paper.png",
        "fig5-ici-z-paper.png",
        "fig6-ici-alpha-paper.png",
        "fig7-ici-beta-paper.png",
    ] {
        assert!(dir.path().join(fig).exists(), "{fig}");
    }
}

/// The Fig. 5 search: each case's numbers are those of the per-pose analysis of its mechanism,
/// vertical rails give a flat curve, and no case is left in that fails over the range.
#[test]
fn the_fig5_search_reports_what_the_model_gives() {
    use prsviz_core::model::{AnalysisOptions, Pose, StaticAnalysis};
    let (cases, tried) = prsviz::reproduce::fig5_search().unwrap();
    assert_eq!(tried, 722);
    assert!(cases.len() > 100, "{}", cases.len());
    let opts = AnalysisOptions::default();
    for c in cases.iter().step_by(7) {
        let mech = c.mechanism().unwrap();
        let at = |dz: f64| {
            StaticAnalysis::at(&mech, Pose::new(0.0, 0.0, c.home_z_m + dz), &opts)
                .unwrap()
                .coupling
        };
        let min = at(c.min_at_m);
        assert!((min.ici[0] - c.min_ici).abs() < 1e-15, "θ {}", c.theta_deg);
        assert!((at(-0.024).ici[0] - c.ends.0).abs() < 1e-15);
        assert!((at(0.024).ici[0] - c.ends.1).abs() < 1e-15);
        // Every height of the range is valid, as the search requires.
        for k in 0..=8 {
            let a = at(-0.024 + 0.006 * k as f64);
            assert!(a.dominance_kg.iter().all(|m| *m > 0.0) && !a.near_singular);
        }
    }
    let vertical: Vec<_> = cases.iter().filter(|c| c.theta_deg == 90.0).collect();
    assert_eq!(vertical.len(), 2);
    assert!(vertical.iter().all(|c| c.flat && !c.interior));
    assert!(
        cases
            .iter()
            .filter(|c| c.theta_deg != 90.0)
            .all(|c| !c.flat)
    );
}

/// The crosstalk comparison of docs/simulation.md: a step on slider 1 disturbs slider 2 far less where
/// slider 2's ICI is small (α = 9°, β = −16°: ICI_2 = 0.004) than where it is large (α = β = 20°:
/// ICI_2 = 0.60). The figures quoted there are these runs'.
#[test]
fn crosstalk_at_two_poses_ranks_as_the_disturbed_legs_ici() {
    use prsviz_plot::crosstalk::{CrosstalkSpec, crosstalk};
    let mech = Mechanism::paper();
    let z = mech.geometry.home_z_m;
    let run = |a: f64, b: f64| {
        crosstalk(
            &mech,
            &CrosstalkSpec::default_at(Pose::new(a.to_radians(), b.to_radians(), z)),
        )
        .unwrap()
    };
    let (low, high) = (run(9.0, -16.0), run(20.0, 20.0));
    assert!(low.analysis.coupling.ici[1] < 0.01 && high.analysis.coupling.ici[1] > 0.5);
    let (pl, ph) = (low.peak_disturbance_m[1], high.peak_disturbance_m[1]);
    assert!(
        ph > 5.0 * pl,
        "slider 2's peak: {pl:e} m at low ICI, {ph:e} m at high"
    );
    // The stepped slider reaches its new set-point at both poses.
    for r in [&low, &high] {
        let last = r.samples.last().unwrap();
        assert!((last.heights_m[0] - r.held_heights_m[0] - 1e-3).abs() < 2e-5);
    }
    eprintln!(
        "slider 2's peak disturbance: {:.1} µm (ICI_2 {:.3}) against {:.1} µm (ICI_2 {:.3})",
        pl * 1e6,
        low.analysis.coupling.ici[1],
        ph * 1e6,
        high.analysis.coupling.ici[1]
    );
}
