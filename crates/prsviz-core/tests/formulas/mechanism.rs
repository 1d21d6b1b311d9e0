//! Loading and validating mechanism files.

use prsviz_core::model::Mechanism;
use prsviz_core::model::mechanism::{MechanismError, PRESETS};

/// The `paper` preset's text without its rail ends, for tests that set their own.
fn paper_text() -> String {
    let text = PRESETS[0]
        .1
        .replace("rail_min_m = 0.012\nrail_max_m = 0.2\n", "");
    assert!(!text.contains("rail_m"), "the preset's rail ends moved");
    text
}

fn load_err(text: &str) -> String {
    Mechanism::from_toml_str(text, "test.toml")
        .unwrap_err()
        .to_string()
}

/// The 1-based line of the first line containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn presets_load_with_table_1_values() {
    let p = Mechanism::preset("paper").unwrap();
    assert_eq!(p.geometry.base_radius_m, 0.055);
    assert_eq!(p.geometry.platform_radius_m, 0.03536);
    assert_eq!(p.geometry.link_length_m, 0.040);
    assert_eq!(p.geometry.home_z_m, 0.084846);
    assert_eq!(p.platform.mass_kg, 0.08500249);
    assert_eq!(p.platform.inertia_kgm2[(0, 0)], 2.838e-5);
    assert_eq!(p.platform.inertia_kgm2[(2, 2)], 5.314e-5);
    assert_eq!(p.link.mass_kg, 0.002705);
    assert_eq!(p.link.inertia_kgm2[(0, 0)], 1.145e-6);
    assert_eq!(p.slider_mass_kg, 0.0009738);
    let s = Mechanism::preset("paper-swapped-inertia").unwrap();
    assert_eq!(s.platform.inertia_kgm2[(0, 0)], 5.314e-5);
    assert_eq!(s.platform.inertia_kgm2[(1, 1)], 5.314e-5);
    assert_eq!(s.platform.mass_kg, p.platform.mass_kg);
    assert_eq!(Mechanism::paper(), p);
    assert_eq!(PRESETS.len(), 4);
    let i = Mechanism::preset("paper-rails-75deg").unwrap();
    assert_eq!(i.geometry.rail_inclination_deg, 75.0);
    assert_eq!(p.geometry.rail_inclination_deg, 90.0);
    // paper-built: the paper's design numbers with a built machine's limits, the only preset
    // that has any (docs/real-machine.md).
    let b = Mechanism::preset("paper-built").unwrap();
    let mut unlimited = b.clone();
    unlimited.joints = Default::default();
    unlimited.drives = Default::default();
    unlimited.shapes = None;
    assert!(unlimited.same_design(&p, 0.0));
    assert!(!b.same_design(&p, 0.0));
    assert_eq!(b.joints.spherical_max_deg, Some(30.0));
    assert_eq!(
        (b.joints.revolute_min_deg, b.joints.revolute_max_deg),
        (Some(-10.0), Some(60.0))
    );
    assert_eq!(b.drives.force_max_n, Some(5.0));
    let shapes = b.shapes.unwrap();
    assert_eq!(shapes.link_radius_m, Some(0.003));
    assert_eq!(shapes.clearance_m, Some(0.001));
    for (name, _) in PRESETS.iter().filter(|(n, _)| *n != "paper-built") {
        let m = Mechanism::preset(name).unwrap();
        assert!(
            m.joints.is_none() && m.drives.is_none() && m.shapes.is_none(),
            "{name}"
        );
    }
}

#[test]
fn unknown_preset_lists_the_known_ones() {
    let e = Mechanism::preset("nope").unwrap_err().to_string();
    assert!(
        e.contains("`nope`") && e.contains("paper, paper-swapped-inertia"),
        "{e}"
    );
}

#[test]
fn non_positive_values_name_line_and_field() {
    let text = paper_text().replace("mass_kg = 0.002705", "mass_kg = -0.002705");
    let e = load_err(&text);
    let line = line_of(&text, "mass_kg = -0.002705");
    assert!(
        e.contains(&format!(
            "test.toml:{line}: field `link.mass_kg`: must be positive"
        )),
        "{e}"
    );
    let text = paper_text().replace("link_length_m = 0.040", "link_length_m = 0");
    let e = load_err(&text);
    assert!(
        e.contains("field `geometry.link_length_m`: must be positive, got 0"),
        "{e}"
    );
}

#[test]
fn inertia_must_be_symmetric_positive_definite() {
    let text = paper_text().replace(
        "inertia_kgm2 = [2.838e-5, 2.838e-5, 5.314e-5]",
        "inertia_kgm2 = [2.838e-5, -2.838e-5, 5.314e-5]",
    );
    let e = load_err(&text);
    let line = line_of(&text, "-2.838e-5");
    assert!(
        e.contains(&format!(
            "test.toml:{line}: field `platform.inertia_kgm2`: must be positive definite"
        )),
        "{e}"
    );
    let text = paper_text().replace(
        "inertia_kgm2 = [1.145e-6, 1.145e-6, 1e-8]",
        "inertia_kgm2 = [[1.145e-6, 1e-7, 0], [0, 1.145e-6, 0], [0, 0, 1e-8]]",
    );
    assert!(load_err(&text).contains("`link.inertia_kgm2`: must be symmetric"));
    let text = paper_text().replace(
        "inertia_kgm2 = [1.145e-6, 1.145e-6, 1e-8]",
        "inertia_kgm2 = [[1.145e-6, 1e-7, 0], [1e-7, 1.145e-6, 0], [0, 0, 1e-8]]",
    );
    let m = Mechanism::from_toml_str(&text, "full.toml").unwrap();
    assert_eq!(m.link.inertia_kgm2[(0, 1)], 1e-7);
}

#[test]
fn malformed_toml_names_file_and_line() {
    let text = paper_text().replace("mass_kg = 0.0009738", "mass_kg = = 0.0009738");
    let e = Mechanism::from_toml_str(&text, "bad.toml").unwrap_err();
    let line = line_of(&text, "= = 0.0009738");
    assert!(
        matches!(&e, MechanismError::Source(prsviz_core::toml_source::SourceError::Parse(p)) if p.line == line),
        "{e}"
    );
    assert!(
        e.to_string().starts_with(&format!("bad.toml:{line}:")),
        "{e}"
    );
}

#[test]
fn unknown_and_missing_fields_are_named() {
    let text = paper_text().replace("mass_kg = 0.0009738", "mass_kg = 0.0009738\ncolour = 3");
    let e = load_err(&text);
    assert!(e.contains("colour"), "{e}");
    let text = paper_text().replace("link_length_m = 0.040", "");
    let e = load_err(&text);
    assert!(e.contains("link_length_m"), "{e}");
}

#[test]
fn rails_must_be_ordered_and_hold_the_home_pose() {
    let text = paper_text().replace(
        "home_z_m = 0.084846",
        "home_z_m = 0.084846\nrail_min_m = 0.06\nrail_max_m = 0.02",
    );
    assert!(load_err(&text).contains("`geometry.rail_max_m`: must be above"));
    let text = paper_text().replace(
        "home_z_m = 0.084846",
        "home_z_m = 0.084846\nrail_min_m = 0.06\nrail_max_m = 0.09",
    );
    let e = load_err(&text);
    assert!(
        e.contains("`geometry.home_z_m`: the home pose is not reachable: leg 1"),
        "{e}"
    );
    // Without home_z_m the home pose sits at mid-rail.
    let text = paper_text().replace(
        "home_z_m = 0.084846",
        "rail_min_m = 0.06\nrail_max_m = 0.09",
    );
    let m = Mechanism::from_toml_str(&text, "rails.toml").unwrap();
    let k = prsviz_core::model::Kinematics::at(
        &m,
        prsviz_core::model::Pose::new(0.0, 0.0, m.geometry.home_z_m),
    )
    .unwrap();
    assert!((k.legs[0].slider_height_m - 0.075).abs() < 1e-15);
}

#[test]
fn files_are_read_and_missing_files_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, paper_text()).unwrap();
    assert_eq!(Mechanism::from_file(&path).unwrap().name, "paper");
    let e = Mechanism::from_file(&dir.path().join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
}

/// A mechanism written as a file loads back to the same mechanism, bit for bit: every preset,
/// a full platform inertia, odd characters in the name, an inclined design without rail ends.
#[test]
fn mechanisms_written_as_files_load_back_to_the_same() {
    let mut cases: Vec<Mechanism> = PRESETS
        .iter()
        .map(|(name, _)| Mechanism::preset(name).unwrap())
        .collect();
    let mut odd = Mechanism::paper();
    odd.name = "a \"quoted\" \\ name\twith a tab".into();
    odd.description = "ünïcode — and a newline\nhere".into();
    odd.platform.inertia_kgm2 = nalgebra::Matrix3::new(
        3.0e-5, 2.0e-6, -1.0e-6, 2.0e-6, 2.5e-5, 3.0e-6, -1.0e-6, 3.0e-6, 5.0e-5,
    );
    odd.gravity_mps2 = nalgebra::Vector3::new(0.1, -0.2, -9.7);
    cases.push(odd);
    let mut open = Mechanism::preset("paper-rails-75deg").unwrap();
    open.geometry.rail_min_m = None;
    open.geometry.rail_max_m = None;
    open.geometry.rail_inclination_deg = 81.25;
    open.geometry.home_z_m = open.geometry.home_z_for_travel(0.05).unwrap();
    cases.push(open);
    for m in cases {
        let text = m.to_toml();
        let back =
            Mechanism::from_toml_str(&text, "written").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, m, "{text}");
        assert_eq!(m.validated("again").unwrap(), m);
    }
}

/// Slider friction: read, written back by `to_toml` to the same mechanism, written into the
/// MJCF as MuJoCo's damping and frictionloss, and refused out of range with file, line, field.
#[test]
fn slider_friction_reads_writes_and_is_checked() {
    let with = |extra: &str| {
        PRESETS[0].1.replace(
            "mass_kg = 0.0009738",
            &format!("mass_kg = 0.0009738\n{extra}"),
        )
    };
    let text = with("friction_coulomb_n = 0.05\nfriction_viscous_n_s_per_m = 0.5");
    let m = Mechanism::from_toml_str(&text, "f.toml").unwrap();
    assert_eq!(m.slider_friction.coulomb_n, 0.05);
    assert_eq!(m.slider_friction.viscous_n_s_per_m, 0.5);
    assert_eq!(m.slider_friction.smoothing_mps, 1e-4);
    let again = Mechanism::from_toml_str(&m.to_toml(), "again.toml").unwrap();
    assert_eq!(again, m);
    let xml = prsviz_core::mjcf::model_text(&m, 1e-4).unwrap();
    assert!(
        xml.contains("damping=\"0.5\" frictionloss=\"0.05\""),
        "{xml}"
    );
    assert!(
        !prsviz_core::mjcf::model_text(&Mechanism::paper(), 1e-4)
            .unwrap()
            .contains("frictionloss")
    );
    let bad = with("friction_coulomb_n = -0.1");
    let e = load_err(&bad);
    let line = line_of(&bad, "friction_coulomb_n");
    assert!(
        e.contains(&format!(
            "test.toml:{line}: field `slider.friction_coulomb_n`: must be 0 to"
        )),
        "{e}"
    );
    let e = load_err(&with("friction_smoothing_mps = 0"));
    assert!(e.contains("slider.friction_smoothing_mps"), "{e}");
}
