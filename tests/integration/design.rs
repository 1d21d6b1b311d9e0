//! Global coupling indices and design sweeps (`prsviz_core::design`), each against a second route:
//! the per-pose analysis with nalgebra's inverse and SVD.

use nalgebra::{Matrix3, SymmetricEigen};
use proptest::prelude::*;
use prsviz_core::design::{
    self, DesignField, GlobalIndices, Region, Vary, evaluate, inertia_ratios_and_condition,
};
use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use prsviz_core::sweep::Axis;

use crate::binary::{fails, ok};

use prsviz_core::design::upper_triangle as upper;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// ρ_i = M(i,i)·(M⁻¹)(i,i) ≥ 1 for a symmetric positive definite M, and the closed-form
    /// condition number equals λ_max/λ_min from nalgebra's eigen-decomposition.
    #[test]
    fn ratios_are_at_least_one_and_the_condition_number_matches(
        a in prop::array::uniform9(-1.0..1.0f64),
        shift in 0.05..2.0f64,
    ) {
        let b = Matrix3::from_row_slice(&a);
        let m = b * b.transpose() + Matrix3::identity() * shift;
        let (rho, cond) = inertia_ratios_and_condition(&upper(&m)).unwrap();
        let inv = m.try_inverse().unwrap();
        for i in 0..3 {
            let reference = m[(i, i)] * inv[(i, i)];
            prop_assert!((rho[i] - reference).abs() <= 1e-12 * reference);
            prop_assert!(rho[i] >= 1.0 - 1e-12, "ρ {}", rho[i]);
        }
        let eig = SymmetricEigen::new(m).eigenvalues;
        let reference = eig.max() / eig.min();
        // The trigonometric eigenvalues lose a few ulps of the spread: 1e-9 relative covers
        // conditions up to ~100 here.
        prop_assert!((cond - reference).abs() <= 1e-9 * reference, "{cond} vs {reference}");
    }
}

/// A decoupled M_g (diagonal) gives ρ = 1 exactly for every leg, and its condition number is the
/// ratio of its extreme diagonal entries.
#[test]
fn a_decoupled_joint_mass_has_ratios_of_exactly_one() {
    let (rho, cond) = inertia_ratios_and_condition(&[0.02, 0.0, 0.0, 0.05, 0.0, 0.01]).unwrap();
    assert_eq!(rho, [1.0, 1.0, 1.0]);
    assert!((cond - 5.0).abs() < 1e-15, "{cond}");
    // One leg decoupled from the other two, which couple: ρ_1 = 1, ρ_2 = ρ_3 > 1.
    let (rho, _) = inertia_ratios_and_condition(&[0.02, 0.0, 0.0, 0.05, 0.01, 0.05]).unwrap();
    assert_eq!(rho[0], 1.0);
    assert!(rho[1] > 1.0 && (rho[1] - rho[2]).abs() < 1e-15);
    assert!(inertia_ratios_and_condition(&[1.0, 1.0, 0.0, 1.0, 0.0, 1.0]).is_none());
}

/// The indices by brute force: the per-pose analysis at every cell of the region.
fn brute_force(mech: &Mechanism, region: &Region) -> GlobalIndices {
    let opts = AnalysisOptions::default();
    let zs = region.z_axis(mech).values();
    let (mut n, mut cells, mut weight) = (0usize, 0usize, 0.0);
    let (mut ici, mut ici_max, mut dom, mut detj, mut rho, mut cond) =
        (0.0, f64::MIN, f64::MAX, f64::MAX, 0.0, 0.0);
    // The crosstalk: the map's cell at every usable pose (none failing, in these regions).
    let (mut xt, mut xt_max, mut xt_failed) = (0.0, f64::MIN, false);
    // The area weights, the trapezoidal rule's: half at either end of an axis of several values.
    let weights = |v: Vec<f64>| -> Vec<(f64, f64)> {
        let last = v.len() - 1;
        let end = |k: usize| last > 0 && (k == 0 || k == last);
        v.into_iter()
            .enumerate()
            .map(|(k, x)| (x, if end(k) { 0.5 } else { 1.0 }))
            .collect()
    };
    let zs = weights(zs);
    // A built machine's limits: the ideal machine's usable area, and what each kind of limit
    // removes from it (the binding limit of each cell, with the static forces of the analysis).
    let real = prsviz_core::model::RealLimits::of(mech);
    let (mut ideal, mut removed) = (0.0, [0.0; 4]);
    for (a, wa) in weights(region.alpha.values()) {
        for (b, wb) in weights(region.beta.values()) {
            for &(z, wz) in &zs {
                let w = wa * wb * wz;
                cells += 1;
                let Ok(s) = StaticAnalysis::at(mech, Pose::new(a, b, z), &opts) else {
                    continue;
                };
                let c = &s.coupling;
                if c.near_singular
                    || c.beyond_singularity
                    || c.dominance_kg.iter().any(|m| *m <= 0.0)
                {
                    continue;
                }
                ideal += w;
                if let Some(real) = &real {
                    let l = real.at(mech, &s.kinematics, Some(&s.joint_gravity));
                    if let Some(b) = l.binding() {
                        let kind = ["spherical", "revolute", "interference", "force"]
                            .iter()
                            .position(|k| b.name().starts_with(k))
                            .unwrap();
                        removed[kind] += w;
                        continue;
                    }
                }
                n += 1;
                weight += w;
                let top = c.ici[0].max(c.ici[1]).max(c.ici[2]);
                ici += w * top;
                ici_max = f64::max(ici_max, top);
                dom = c.dominance_kg.iter().copied().fold(dom, f64::min);
                detj = f64::min(detj, c.det_j.abs());
                let inv = s.joint_mass.try_inverse().unwrap();
                rho += w
                    * (0..3)
                        .map(|i| s.joint_mass[(i, i)] * inv[(i, i)])
                        .fold(f64::MIN, f64::max);
                let sv = s.joint_mass.singular_values();
                cond += w * sv.max() / sv.min();
                if let Some(gains) = region.crosstalk_gains {
                    let cell = prsviz_core::crosstalk::map::cell(
                        mech,
                        Pose::new(a, b, z),
                        &gains,
                        1e-3,
                        &prsviz_core::crosstalk::CrosstalkSettings::default(),
                    );
                    match cell.largest_m() {
                        Some(x) => {
                            xt += w * x;
                            xt_max = f64::max(xt_max, x);
                        }
                        None => xt_failed = true,
                    }
                }
            }
        }
    }
    let some = |x: f64| (n > 0).then_some(x);
    let crosstalk = |x: f64| (region.crosstalk_gains.is_some() && !xt_failed && n > 0).then_some(x);
    GlobalIndices {
        ici_mean: some(ici / weight),
        ici_max: some(ici_max),
        dominance_min_kg: some(dom),
        detj_min_m2: some(detj),
        usable_fraction: n as f64 / cells as f64,
        rho_mean: some(rho / weight),
        cond_mean: some(cond / weight),
        crosstalk_mean_m: crosstalk(xt / weight),
        crosstalk_max_m: crosstalk(xt_max),
        real_fraction: (real.is_some() && ideal > 0.0).then(|| weight / ideal),
        limit_removing_most: real.and_then(|_| {
            let most = removed.iter().copied().fold(0.0, f64::max);
            let k = removed.iter().position(|x| *x == most)?;
            (most > 0.0).then_some(design::LIMIT_KINDS[k])
        }),
        cells,
        usable_cells: n,
    }
}

fn assert_close(a: &GlobalIndices, b: &GlobalIndices) {
    assert_eq!(
        (a.cells, a.usable_cells),
        (b.cells, b.usable_cells),
        "{a:?} vs {b:?}"
    );
    assert_eq!(a.limit_removing_most, b.limit_removing_most);
    for name in design::INDEX_NAMES.iter().chain(&[design::REAL_FRACTION]) {
        let (x, y) = (a.get(name), b.get(name));
        match (x, y) {
            (Some(x), Some(y)) => assert!(
                (x - y).abs() <= 1e-10 * y.abs().max(1e-12),
                "{name}: {x} vs {y}"
            ),
            (None, None) => {}
            _ => panic!("{name}: {x:?} vs {y:?}"),
        }
    }
}

/// Over regions that reach the edge of the workspace (so that some cells fail), vertical and
/// inclined, with a z axis, the kernel's indices equal the brute-force ones; for paper-built
/// (its joints, parts and drives) over the region its limits allow, with the same real
/// fraction and the same limit removing most (its ball joints).
#[test]
fn indices_equal_the_per_pose_analysis() {
    let wide = Axis {
        start: (-40f64).to_radians(),
        stop: 30f64.to_radians(),
        count: 15,
    };
    for preset in [
        "paper",
        "paper-swapped-inertia",
        "paper-rails-75deg",
        "paper-built",
    ] {
        let mech = Mechanism::preset(preset).unwrap();
        let z0 = mech.geometry.home_z_m;
        for region in [
            Region::default(),
            Region {
                alpha: wide,
                beta: wide,
                z: Some(Axis {
                    start: z0 - 0.02,
                    stop: z0 + 0.02,
                    count: 3,
                }),
                crosstalk_gains: None,
            },
            // The crosstalk too, over a coarser grid with two heights (computed once a tilt
            // with vertical rails, once a cell with inclined ones).
            Region {
                alpha: Axis { count: 5, ..wide },
                beta: Axis { count: 4, ..wide },
                z: Some(Axis {
                    start: z0 - 0.01,
                    stop: z0 + 0.01,
                    count: 2,
                }),
                crosstalk_gains: Some(design::CROSSTALK_GAINS),
            },
        ] {
            let fast = evaluate(&mech, &region);
            let slow = brute_force(&mech, &region);
            assert_close(&fast, &slow);
            assert!(fast.rho_mean.unwrap() >= 1.0);
            if preset == "paper-built" && region.alpha.count == 15 {
                let f = fast.real_fraction.unwrap();
                assert!(f > 0.3 && f < 0.9, "{f}");
                assert_eq!(fast.limit_removing_most, Some("spherical"));
            } else if preset != "paper-built" {
                assert_eq!(fast.real_fraction, None);
            }
        }
    }
}

#[test]
fn the_paper_is_usable_over_the_default_region_and_a_region_out_of_reach_has_no_indices() {
    let mech = Mechanism::paper();
    let g = evaluate(&mech, &Region::default());
    assert_eq!(
        (g.cells, g.usable_cells, g.usable_fraction),
        (441, 441, 1.0)
    );
    // Table 1 as printed: the ICI about 0.32 at home, a little more towards ±10°.
    assert!(
        g.ici_mean.unwrap() > 0.32 && g.ici_max.unwrap() < 0.4,
        "{g:?}"
    );
    let far = Region {
        alpha: Axis::single(80f64.to_radians()),
        beta: Axis::single(0.0),
        z: None,
        crosstalk_gains: Some(design::CROSSTALK_GAINS),
    };
    let g = evaluate(&mech, &far);
    assert_eq!(g.usable_fraction, 0.0);
    assert!(g.ici_mean.is_none() && g.rho_mean.is_none() && g.cond_mean.is_none());
    assert!(g.crosstalk_mean_m.is_none() && g.crosstalk_max_m.is_none());
}

/// A design sweep's rows are the designs built field by field and evaluated alone; the home
/// height follows a change of geometry so that the sliders keep their home travel.
#[test]
fn design_sweep_rows_are_the_designs_evaluated_alone() {
    let base = Mechanism::preset("paper-rails-75deg").unwrap();
    let vary = vec![
        Vary {
            path: "geometry.rail_inclination_deg".into(),
            field: DesignField::RailInclination,
            values: Axis {
                start: 60.0,
                stop: 90.0,
                count: 4,
            },
        },
        Vary {
            path: "platform.mass_kg".into(),
            field: DesignField::PlatformMass,
            values: Axis {
                start: 0.05,
                stop: 0.1,
                count: 3,
            },
        },
    ];
    let region = Region::default();
    let rows = design::sweep_designs(&base, &vary, &region, &|_| {});
    assert_eq!(rows.len(), 12);
    // The first field varies slowest.
    assert_eq!(rows[0].values, vec![60.0, 0.05]);
    assert_eq!(rows[1].values, vec![60.0, vary[1].values.value(1)]);
    assert_eq!(rows[11].values, vec![90.0, 0.1]);
    for row in &rows {
        let mut m = base.clone();
        m.geometry.rail_inclination_deg = row.values[0];
        m.platform.mass_kg = row.values[1];
        m.geometry.home_z_m = m.geometry.home_z_for_travel(0.05).unwrap();
        let alone = evaluate(&m, &region);
        assert_eq!(row.result.as_ref().unwrap(), &alone);
    }
    // An invalid design is a row with the reason.
    let bad = vec![Vary {
        path: "link.mass_kg".into(),
        field: DesignField::LinkMass,
        values: Axis {
            start: -0.001,
            stop: 0.001,
            count: 3,
        },
    }];
    let rows = design::sweep_designs(&base, &bad, &region, &|_| {});
    let e = rows[0].result.as_ref().unwrap_err().to_string();
    assert!(
        e.contains("link.mass_kg") && e.contains("must be positive"),
        "{e}"
    );
    assert!(rows[1].result.is_err() && rows[2].result.is_ok());
}

#[test]
fn design_commands_write_what_they_say() {
    let out = ok(&["design", "evaluate", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in design::INDEX_NAMES {
        // The crosstalk is judged only when asked for (null otherwise).
        let asked = !design::is_crosstalk_index(key);
        assert!(
            v.get(key).is_some_and(|x| x.is_number() == asked),
            "{key} in {out}"
        );
    }
    let g = evaluate(&Mechanism::paper(), &Region::default());
    assert_eq!(v["ici_mean"].as_f64(), g.ici_mean);
    let table = ok(&["design", "evaluate", "--preset", "paper-rails-75deg"]);
    assert!(table.contains("usable cells      441 of 441"), "{table}");
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("d.csv");
    let p = csv_path.to_str().unwrap();
    ok(&[
        "design",
        "sweep",
        "--vary",
        "geometry.base_radius_m=0.045:0.065:3",
        "--vary",
        "link.mass_kg=-0.001:0.003:3",
        "--out",
        p,
    ]);
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    assert_eq!(header[..2], ["geometry.base_radius_m", "link.mass_kg"]);
    assert_eq!(header.last().unwrap(), "error");
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 9);
    assert!(rows[0][header.len() - 1].contains("must be positive"));
    assert!(rows[1][2].parse::<f64>().is_ok());
    // Bad arguments: exit 2 with the field named; no file.
    let bad = dir.path().join("bad.csv");
    let e = fails(&[
        "design",
        "sweep",
        "--vary",
        "geometry.nope=1:2:3",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(e.contains("unknown field `geometry.nope`"), "{e}");
    let e = fails(&[
        "design",
        "sweep",
        "--vary",
        "platform.mass_kg=1:2:1000",
        "--vary",
        "link.mass_kg=1:2:1001",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(e.contains("designs") && e.contains("1000000"), "{e}");
    assert!(!bad.exists());
}

/// The optimiser against a dense brute-force sweep of the same box: no worse; its indices hold
/// on a 4× finer grid (< 1 %); the same seed gives the same design.
#[test]
fn the_optimum_beats_a_dense_sweep_and_is_reproducible() {
    use prsviz_core::design::optimise::{Bound, OptimiseOptions, Problem, Requirement, optimise};
    let base = Mechanism::preset("paper-rails-75deg").unwrap();
    let bounds = [
        Bound {
            path: "geometry.rail_inclination_deg".into(),
            field: DesignField::RailInclination,
            min: 50.0,
            max: 110.0,
        },
        Bound {
            path: "geometry.base_radius_m".into(),
            field: DesignField::BaseRadius,
            min: 0.045,
            max: 0.065,
        },
    ];
    let requirements = [Requirement {
        index: "usable_fraction".into(),
        at_least: true,
        value: 1.0,
    }];
    let region = Region::default();
    let problem = Problem {
        base: &base,
        bounds: &bounds,
        region: &region,
        index: "ici_mean",
        maximise: false,
        requirements: &requirements,
    };
    let options = OptimiseOptions::default();
    let best = optimise(&problem, &options).unwrap();
    assert!(best.feasible);
    let found = best.indices.ici_mean.unwrap();
    // The brute force: 121 × 81 designs over the same box.
    let vary: Vec<Vary> = bounds
        .iter()
        .zip([121, 81])
        .map(|(b, count)| Vary {
            path: b.path.clone(),
            field: b.field,
            values: Axis {
                start: b.min,
                stop: b.max,
                count,
            },
        })
        .collect();
    let rows = design::sweep_designs(&base, &vary, &region, &|_| {});
    let brute = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .filter(|g| g.usable_fraction >= 1.0)
        .filter_map(|g| g.ici_mean)
        .fold(f64::INFINITY, f64::min);
    assert!(
        found <= brute + 1e-12,
        "optimum {found} vs brute force {brute}"
    );
    // A 4× finer grid of the same region moves every index by less than 1 % (the means are
    // area means, trapezoid-weighted: docs/design-study.md).
    let ten = 10f64.to_radians();
    let finer = Region {
        alpha: Axis {
            start: -ten,
            stop: ten,
            count: 81,
        },
        beta: Axis {
            start: -ten,
            stop: ten,
            count: 81,
        },
        z: None,
        crosstalk_gains: None,
    };
    let fine = evaluate(&best.mechanism, &finer);
    for name in [
        "ici_mean",
        "ici_max",
        "dominance_min_kg",
        "detj_min_m2",
        "rho_mean",
        "cond_mean",
    ] {
        let (a, b) = (best.indices.get(name).unwrap(), fine.get(name).unwrap());
        assert!(
            (a - b).abs() < 0.01 * b.abs(),
            "{name}: {a} vs {b} on the finer grid"
        );
    }
    // Deterministic for a seed.
    let again = optimise(&problem, &options).unwrap();
    assert_eq!(again.values, best.values);
    assert_eq!(again.log.len(), best.log.len());
    // The log's best cost never rises.
    assert!(
        best.log
            .windows(2)
            .all(|w| w[1].best_cost <= w[0].best_cost)
    );
}

#[test]
fn design_optimise_writes_a_loadable_design_and_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("best.toml");
    let o = out.to_str().unwrap();
    ok(&[
        "design",
        "optimise",
        "--preset",
        "paper-rails-75deg",
        "--vary",
        "geometry.rail_inclination_deg=60:100",
        "--minimise",
        "rho_mean",
        "--require",
        "usable_fraction>=1",
        "--samples",
        "32",
        "--starts",
        "2",
        "--out",
        o,
    ]);
    let m = Mechanism::from_file(&out).unwrap();
    assert!(m.name.ends_with("(optimised)"));
    let log = std::fs::read_to_string(dir.path().join("best.csv")).unwrap();
    assert!(log.starts_with("evaluation,phase,geometry.rail_inclination_deg,cost,best_cost"));
    assert!(log.lines().count() > 33);
    let json = ok(&["design", "evaluate", "--mechanism", o, "--json"]);
    assert!(json.contains("\"usable_fraction\": 1.0"), "{json}");
    // A requirement nothing meets: exit 1, nothing written.
    let none = dir.path().join("none.toml");
    let e = fails(&[
        "design",
        "optimise",
        "--vary",
        "platform.mass_kg=0.05:0.1",
        "--minimise",
        "ici_mean",
        "--require",
        "ici_max<=0.01",
        "--samples",
        "8",
        "--starts",
        "1",
        "--out",
        none.to_str().unwrap(),
    ]);
    assert!(e.contains("meets every --require"), "{e}");
    assert!(!none.exists() && !dir.path().join("none.csv").exists());
    let e = fails(&[
        "design",
        "optimise",
        "--vary",
        "platform.mass_kg=0.05:0.1",
        "--out",
        o,
    ]);
    assert!(e.contains("--minimise") || e.contains("required"), "{e}");
}

/// The non-dominated designs by brute force: no other is at least as good on both and better on
/// one; the plot's CSV marks them.
#[test]
fn pareto_marks_exactly_the_non_dominated_designs() {
    use prsviz_plot::pareto::{lower_is_better, non_dominated};
    let pts = [
        (0.3, 0.01),
        (0.2, 0.005),
        (0.25, 0.012),
        (0.2, 0.004),
        (0.4, 0.012),
        (0.1, 0.001),
    ];
    // x: ici_mean (lower better); y: dominance_min_kg (higher better).
    assert!(lower_is_better("ici_mean") && !lower_is_better("dominance_min_kg"));
    let front = non_dominated(&pts, true, false);
    assert_eq!(front, [false, true, true, false, false, true]);
    let dir = tempfile::tempdir().unwrap();
    let designs = dir.path().join("designs.csv");
    ok(&[
        "design",
        "sweep",
        "--preset",
        "paper-rails-75deg",
        "--vary",
        "geometry.rail_inclination_deg=60:100:9",
        "--vary",
        "platform.mass_kg=0.05:0.12:4",
        "--out",
        designs.to_str().unwrap(),
    ]);
    let out = dir.path().join("pareto.png");
    ok(&[
        "plot",
        "pareto",
        "--designs",
        designs.to_str().unwrap(),
        "--x",
        "ici_mean",
        "--y",
        "dominance_min_kg",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(image::open(&out).unwrap().width() == 1280);
    let mut r = csv::Reader::from_path(dir.path().join("pareto.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            (
                r[col("ici_mean")].parse().unwrap(),
                r[col("dominance_min_kg")].parse().unwrap(),
            )
        })
        .collect();
    for (i, row) in rows.iter().enumerate() {
        let dominated = pts
            .iter()
            .any(|&(u, v)| u <= pts[i].0 && v >= pts[i].1 && (u < pts[i].0 || v > pts[i].1));
        assert_eq!(
            &row[col("pareto")],
            if dominated { "false" } else { "true" }
        );
    }
    let e = fails(&[
        "plot",
        "pareto",
        "--designs",
        designs.to_str().unwrap(),
        "--x",
        "nope",
        "--y",
        "ici_max",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(e.contains("unknown index `nope`"), "{e}");
}

/// Every field's TOML path parses back to the field (the report's box names its fields so).
#[test]
fn every_design_field_path_parses_back() {
    use prsviz_core::design::{DESIGN_FIELDS, DesignField};
    for (path, field) in DESIGN_FIELDS {
        assert_eq!(field.path(), path);
        assert_eq!(DesignField::parse(field.path()), Ok(field));
    }
}

/// The crosstalk indices: off unless asked for; with `--crosstalk` they are the map's
/// largest off-diagonal X at each cell, averaged and maximised; `design optimise --minimise
/// crosstalk_max` computes them by itself and finds a design no worse than any of a sweep's.
#[test]
fn design_evaluate_and_optimise_judge_the_crosstalk() {
    let region = ["--alpha", "-5deg:5deg:3", "--beta", "-5deg:5deg:3"];
    let plain: serde_json::Value =
        serde_json::from_str(&ok(
            &[&["design", "evaluate", "--json"], &region[..]].concat()
        ))
        .unwrap();
    assert!(plain["crosstalk_max_m"].is_null(), "{plain}");
    let with: serde_json::Value = serde_json::from_str(&ok(&[
        &["design", "evaluate", "--json", "--crosstalk"],
        &region[..],
    ]
    .concat()))
    .unwrap();
    let mech = Mechanism::paper();
    let mut largest = 0.0f64;
    for a in [-5.0f64, 0.0, 5.0] {
        for b in [-5.0f64, 0.0, 5.0] {
            let cell = prsviz_core::crosstalk::map::cell(
                &mech,
                Pose::new(a.to_radians(), b.to_radians(), mech.geometry.home_z_m),
                &design::CROSSTALK_GAINS,
                1e-3,
                &prsviz_core::crosstalk::CrosstalkSettings::default(),
            );
            largest = largest.max(cell.largest_m().unwrap());
        }
    }
    assert_eq!(with["crosstalk_max_m"].as_f64().unwrap(), largest);
    assert!(with["crosstalk_mean_m"].as_f64().unwrap() < largest);
    let table = ok(&[&["design", "evaluate", "--crosstalk-kd", "8"], &region[..]].concat());
    assert!(
        table.contains("crosstalk_max_m") && table.contains("K_d 8 N·s/m"),
        "{table}"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("quiet.toml");
    ok(&[
        &[
            "design",
            "optimise",
            "--vary",
            "platform.mass_kg=0.05:0.2",
            "--minimise",
            "crosstalk_max_m",
            "--samples",
            "6",
            "--starts",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
        &region[..],
    ]
    .concat());
    let best = Mechanism::from_file(&out).unwrap();
    let judged: serde_json::Value = serde_json::from_str(&ok(&[
        &[
            "design",
            "evaluate",
            "--json",
            "--crosstalk",
            "--mechanism",
            out.to_str().unwrap(),
        ],
        &region[..],
    ]
    .concat()))
    .unwrap();
    let found = judged["crosstalk_max_m"].as_f64().unwrap();
    for mass in [0.05, 0.1, 0.15, 0.2] {
        let mut m = mech.clone();
        m.platform.mass_kg = mass;
        let g = evaluate(
            &m,
            &Region {
                alpha: Axis {
                    start: -5f64.to_radians(),
                    stop: 5f64.to_radians(),
                    count: 3,
                },
                beta: Axis {
                    start: -5f64.to_radians(),
                    stop: 5f64.to_radians(),
                    count: 3,
                },
                z: None,
                crosstalk_gains: Some(design::CROSSTALK_GAINS),
            },
        );
        // The optimum lies on the box's edge (the lightest platform), which Nelder–Mead
        // approaches without needing to reach it: within 1e-4.
        assert!(
            found <= g.crosstalk_max_m.unwrap() * (1.0 + 1e-4),
            "{mass} kg: {found} vs {g:?}"
        );
    }
    assert!(best.platform.mass_kg >= 0.05 && best.platform.mass_kg <= 0.2);
}

/// A built machine's design study (docs/real-machine.md): `design evaluate` reports
/// `real_fraction` and the limit that removes most, `design sweep` has a `real_fraction`
/// column, and the optimiser meets a required minimum of it: the design it writes, evaluated on
/// its own, has that much of the region its limits allow. A mechanism without limits has none
/// of these, and a requirement on `real_fraction` of it is refused naming the index.
#[test]
fn the_design_study_judges_a_built_machine_over_its_real_workspace() {
    let dir = tempfile::tempdir().unwrap();
    let region = ["--alpha=-30deg:30deg:13", "--beta=-30deg:30deg:13"];
    let json: serde_json::Value = serde_json::from_str(&ok(&[
        "design",
        "evaluate",
        "--preset",
        "paper-built",
        region[0],
        region[1],
        "--json",
    ]))
    .unwrap();
    let f = json["real_fraction"].as_f64().unwrap();
    assert!(f > 0.5 && f < 0.95, "{f}");
    assert_eq!(json["limit_removing_most"], "spherical");
    let paper = ok(&["design", "evaluate", region[0], region[1], "--json"]);
    assert!(!paper.contains("real_fraction"), "{paper}");
    // The sweep's column.
    let sweep = dir.path().join("designs.csv");
    ok(&[
        "design",
        "sweep",
        "--preset",
        "paper-built",
        "--vary",
        "geometry.platform_radius_m=0.03:0.04:3",
        region[0],
        region[1],
        "--out",
        sweep.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&sweep).unwrap();
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with(",real_fraction,error"),
        "{text}"
    );
    // `--require` keeps exactly the rows that meet it, in their order, to the byte.
    let fractions: Vec<f64> = csv::Reader::from_path(&sweep)
        .unwrap()
        .deserialize::<std::collections::HashMap<String, String>>()
        .map(|r| r.unwrap()["real_fraction"].parse().unwrap())
        .collect();
    assert_eq!(fractions.len(), 3);
    let cut = 0.5 * (fractions[0] + fractions[2]);
    let kept = dir.path().join("kept.csv");
    let out = crate::binary::prsviz(&[
        "design",
        "sweep",
        "--preset",
        "paper-built",
        "--vary",
        "geometry.platform_radius_m=0.03:0.04:3",
        "--require",
        &format!("real_fraction>={cut}"),
        region[0],
        region[1],
        "--out",
        kept.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let mut lines = text.lines();
    let expected: Vec<&str> = std::iter::once(lines.next().unwrap())
        .chain(
            lines
                .zip(&fractions)
                .filter(|(_, f)| **f >= cut)
                .map(|(l, _)| l),
        )
        .collect();
    assert!(expected.len() > 1 && expected.len() < 4, "{fractions:?}");
    let kept_text = std::fs::read_to_string(&kept).unwrap();
    assert_eq!(kept_text.lines().collect::<Vec<_>>(), expected);
    assert!(
        stderr.contains(&format!(
            "{} of the 3 valid met every --require",
            expected.len() - 1
        )),
        "{stderr}"
    );
    // The optimiser, required to keep 90 % of the ideal region (paper-built's r = 35.36 mm
    // keeps 72.6 %; a smaller platform keeps more: 98 % at 30 mm).
    let out = dir.path().join("best.toml");
    ok(&[
        "design",
        "optimise",
        "--preset",
        "paper-built",
        "--vary",
        "geometry.platform_radius_m=0.026:0.04",
        "--minimise",
        "ici_mean",
        "--require",
        "real_fraction>=0.9",
        "--samples",
        "12",
        "--starts",
        "1",
        region[0],
        region[1],
        "--out",
        out.to_str().unwrap(),
    ]);
    let best: serde_json::Value = serde_json::from_str(&ok(&[
        "design",
        "evaluate",
        "--mechanism",
        out.to_str().unwrap(),
        region[0],
        region[1],
        "--json",
    ]))
    .unwrap();
    assert!(best["real_fraction"].as_f64().unwrap() >= 0.9, "{best}");
    let e = fails(&[
        "design",
        "optimise",
        "--vary",
        "platform.mass_kg=0.05:0.1",
        "--minimise",
        "ici_mean",
        "--require",
        "real_fraction>=0.9",
        "--out",
        dir.path().join("x.toml").to_str().unwrap(),
    ]);
    assert!(
        e.contains("real_fraction") && e.contains("sets no joint, part or drive limits"),
        "{e}"
    );
    let none = dir.path().join("none.csv");
    let e = fails(&[
        "design",
        "sweep",
        "--vary",
        "platform.mass_kg=0.05:0.1:2",
        "--require",
        "real_fraction>=0.9",
        "--out",
        none.to_str().unwrap(),
    ]);
    assert!(
        e.contains("--require real_fraction") && e.contains("sets no joint, part or drive limits"),
        "{e}"
    );
    assert!(!none.exists());
}
