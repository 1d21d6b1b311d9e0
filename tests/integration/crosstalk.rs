//! `prsviz crosstalk`: the JSON's keys and shapes, its indices against `pose --json`, the table
//! against the JSON, and bad arguments.

use crate::binary::{fails, ok};

fn json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["crosstalk", "--json"];
    all.extend_from_slice(args);
    serde_json::from_str(&ok(&all)).expect("JSON")
}

fn matrix(v: &serde_json::Value) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| v[i][j].as_f64().expect("a number")))
}

#[test]
fn the_json_has_both_matrices_and_the_indices_of_pose() {
    let args = ["--alpha", "9deg", "--beta", "-16deg"];
    let x = json(&args);
    for key in [
        "nonlinear_m",
        "linear_m",
        "ici",
        "delta",
        "kappa",
        "pose",
        "gains",
        "step_m",
    ] {
        assert!(x.get(key).is_some(), "no `{key}` in {x}");
    }
    assert_eq!(x["step_m"].as_f64(), Some(1e-3));
    assert_eq!(x["gains"]["kp_n_per_m"][2].as_f64(), Some(2000.0));
    let (nl, li) = (matrix(&x["nonlinear_m"]), matrix(&x["linear_m"]));
    // Legs 1 and 3 are strongly coupled here: each disturbs the other by ~150 µm, both routes
    // within 3 % of each other at 1 mm; leg 2 is nearly free of both.
    for (i, j) in [(0, 2), (2, 0)] {
        assert!(
            nl[i][j] > 1.4e-4 && (nl[i][j] / li[i][j] - 1.0).abs() < 0.03,
            "{nl:?} {li:?}"
        );
    }
    assert!(nl[0][1] < 0.15 * nl[0][2], "{nl:?}");
    // The indices are `pose`'s: ICI and δ as printed there, κ from its M_g.
    let mut pose_args = vec!["pose", "--json"];
    pose_args.extend_from_slice(&args);
    let p: serde_json::Value = serde_json::from_str(&ok(&pose_args)).unwrap();
    let mg = matrix(&p["joint_mass_matrix"]);
    let kappa = matrix(&x["kappa"]);
    for i in 0..3 {
        assert_eq!(x["ici"][i], p["ici"][i]);
        assert_eq!(x["delta"][i], p["delta"][i]);
        for j in 0..3 {
            let expected = mg[i][j].abs() / mg[j][j];
            assert!((kappa[i][j] - expected).abs() <= 1e-15 * expected.max(1.0));
        }
    }
}

#[test]
fn the_table_prints_the_jsons_numbers() {
    let args = [
        "--alpha", "20deg", "--beta", "20deg", "--kp", "3000", "--kd", "5", "--step", "0.5mm",
    ];
    let x = json(&args);
    let mut all = vec!["crosstalk"];
    all.extend_from_slice(&args);
    let table = ok(&all);
    assert!(
        table.contains("K_p 3000 N/m, K_d 5 N·s/m; step 0.5 mm"),
        "{table}"
    );
    let nl = matrix(&x["nonlinear_m"]);
    let row = table
        .lines()
        .find(|l| l.contains("leg 2 stepped"))
        .expect("the simulated rows");
    let shown: Vec<&str> = row.split_whitespace().skip(3).collect();
    for (j, cell) in shown.iter().enumerate() {
        let v: f64 = cell.trim_matches(['[', ']']).parse().unwrap();
        assert!(
            (v - nl[1][j] * 1e6).abs() <= 5e-4 * (nl[1][j] * 1e6).max(1.0),
            "{row}"
        );
    }
}

#[test]
fn bad_arguments_are_named() {
    for (args, names) in [
        (vec!["crosstalk", "--step", "0"], "--step"),
        (vec!["crosstalk", "--kp", "-5"], "--kp"),
        (vec!["crosstalk", "--kd", "1,2"], "--kd"),
        (vec!["crosstalk", "--kd", "0"], "not stable"),
        (vec!["crosstalk", "--alpha", "80deg"], "cannot reach"),
        (vec!["crosstalk", "--preset", "nope"], "nope"),
    ] {
        let err = fails(&args);
        assert!(err.contains(names), "{args:?}: {err}");
    }
}

/// `plot crosstalk-map` on a small grid: its CSV, the simulated value at the nine marked cells,
/// each cell what `crosstalk --json` gives there.
#[test]
fn the_crosstalk_map_is_crosstalk_cell_by_cell() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("xmap.png");
    ok(&[
        "plot",
        "crosstalk-map",
        "--alpha",
        "-0.3:0.3:5",
        "--beta",
        "-0.3:0.3:5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(out.exists());
    let mut csv = csv::Reader::from_path(out.with_extension("csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "alpha",
            "beta",
            "z",
            "crosstalk_max_m",
            "crosstalk_mean_m",
            "kappa_max",
            "ici_max",
            "detJ",
            "simulated_max_m"
        ]
    );
    let rows: Vec<Vec<String>> = csv
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 25);
    let marked: Vec<&Vec<String>> = rows.iter().filter(|r| !r[8].is_empty()).collect();
    assert_eq!(marked.len(), 9, "a 3 × 3 lattice of simulated cells");
    let row = marked[4];
    let x = json(&["--alpha", &row[0], "--beta", &row[1]]);
    let largest = |m: [[f64; 3]; 3]| {
        (0..3)
            .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| m[i][j]))
            .fold(0.0, f64::max)
    };
    let value = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(value(&row[3]), largest(matrix(&x["linear_m"])));
    assert_eq!(value(&row[8]), largest(matrix(&x["nonlinear_m"])));
    let err = fails(&[
        "plot",
        "crosstalk-map",
        "--step",
        "1=1mm@0",
        "--out",
        "x.png",
    ]);
    assert!(err.contains("--step"), "{err}");
}

/// Computed torque from the command line: with the plant's own model no leg disturbs another
/// (in `crosstalk` and in `simulate`'s CSV alike); a model of another geometry is refused.
#[test]
fn computed_torque_removes_the_crosstalk() {
    let x = json(&[
        "--alpha",
        "9deg",
        "--beta",
        "-16deg",
        "--control",
        "computed-torque",
    ]);
    assert_eq!(x["control"], "computed-torque");
    assert_eq!(x["controller_mechanism"], "paper");
    let nl = matrix(&x["nonlinear_m"]);
    for (i, row) in nl.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert!(i == j || v.abs() <= 1e-9, "{nl:?}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ct.csv");
    ok(&[
        "simulate",
        "--control",
        "computed-torque",
        "--kp",
        "2000",
        "--kd",
        "4",
        "--step",
        "1=1mm@0.01",
        "--duration",
        "0.1",
        "--alpha",
        "9deg",
        "--beta",
        "-16deg",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut csv = csv::Reader::from_path(&out).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (e1, e2, e3) = (col("err1"), col("err2"), col("err3"));
    let mut stepped = 0.0f64;
    for r in csv.records() {
        let r = r.unwrap();
        let v = |k: usize| r[k].parse::<f64>().unwrap();
        stepped = stepped.max(v(e1).abs());
        assert!(v(e2).abs() <= 1e-9 && v(e3).abs() <= 1e-9, "{r:?}");
    }
    assert!(stepped > 5e-4, "leg 1 was stepped by 1 mm: {stepped}");
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        prsviz_core::model::mechanism::PRESETS
            .iter()
            .find(|(n, _)| *n == "paper-rails-75deg")
            .unwrap()
            .1,
    )
    .unwrap();
    let err = fails(&[
        "crosstalk",
        "--control",
        "computed-torque",
        "--controller-mechanism",
        other.to_str().unwrap(),
    ]);
    assert!(
        err.contains("geometry") && err.contains("--controller-mechanism"),
        "{err}"
    );
    let err = fails(&["crosstalk", "--control", "open-loop"]);
    assert!(
        err.contains("`pd`, `computed-torque` or `decoupled`"),
        "{err}"
    );
    let err = fails(&[
        "crosstalk",
        "--controller-mechanism",
        other.to_str().unwrap(),
    ]);
    assert!(
        err.contains("--controller-mechanism") && err.contains("is for --control computed-torque"),
        "{err}"
    );
    let err = fails(&["crosstalk", "--rise-time", "11s"]);
    assert!(
        err.contains("the rise time") && err.contains("10 s"),
        "{err}"
    );
}

/// Decoupled control from the command line: for a step (no acceleration to feed forward) its
/// crosstalk is PD's; for a move over 20 ms it is lower, and `rise_secs` says the move. A
/// simulated move (`LEG=DH@T~RISE`) follows the minimum-jerk profile: half way at its middle.
#[test]
fn decoupled_control_lowers_the_crosstalk_of_a_move() {
    let largest = |x: &serde_json::Value| {
        let m = matrix(&x["linear_m"]);
        (0..3)
            .flat_map(|i| (0..3).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j])
            .fold(0.0, f64::max)
    };
    let pose = ["--alpha", "9deg", "--beta", "-16deg"];
    let run = |extra: &[&str]| json(&[&pose[..], extra].concat());
    let pd_step = run(&[]);
    let dec_step = run(&["--control", "decoupled"]);
    assert_eq!(dec_step["control"], "decoupled");
    assert_eq!(dec_step["controller_mechanism"], "paper");
    assert!((largest(&dec_step) / largest(&pd_step) - 1.0).abs() <= 1e-6);
    let pd_move = run(&["--rise-time", "20ms"]);
    let dec_move = run(&["--rise-time", "20ms", "--control", "decoupled"]);
    assert_eq!(dec_move["rise_secs"], 0.02);
    assert!(
        largest(&dec_move) < 0.8 * largest(&pd_move),
        "decoupled {} PD {}",
        largest(&dec_move),
        largest(&pd_move)
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("move.csv");
    ok(&[
        "simulate",
        "--control",
        "decoupled",
        "--kp",
        "2000",
        "--kd",
        "4",
        "--step",
        "1=1mm@0.01~20ms",
        "--duration",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut csv = csv::Reader::from_path(&out).unwrap();
    let header = csv.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (t, r1) = (col("t"), col("href1"));
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    let at = |secs: f64| {
        rows.iter()
            .find(|r| (r[t].parse::<f64>().unwrap() - secs).abs() < 1e-9)
            .map(|r| r[r1].parse::<f64>().unwrap())
            .unwrap()
    };
    let rise = at(0.02) - at(0.0);
    assert!(
        (rise - 0.5e-3).abs() <= 1e-12,
        "half way at mid-move: {rise}"
    );
    assert!((at(0.05) - at(0.0) - 1e-3).abs() <= 1e-12);
    let err = fails(&["simulate", "--control", "decoupled", "--step", "1=1mm@0~x"]);
    assert!(err.contains("`x` is not a number"), "{err}");
}
