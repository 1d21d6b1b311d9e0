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
