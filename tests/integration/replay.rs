//! A measured run replayed on the model (`prsviz replay`, `prsviz_core::measured`): the motion
//! and forces of a known run recovered, the smoothing's error of the order it should have, and
//! every kind of bad data refused with its place.

use nalgebra::Vector3;
use prsviz_core::export::records;
use prsviz_core::measured::MeasuredRun;
use prsviz_core::measured::replay::{ReplayOptions, replay};
use prsviz_core::measured::smooth::LocalPolynomial;
use prsviz_core::model::Mechanism;

use crate::binary::{fails, prsviz_in_scratch};

/// `export`'s rows of tilt-circle at 1 kHz, as a "measured" run of travels and forces.
fn tilt_circle_run(mech: &Mechanism) -> (Vec<prsviz_core::export::ExportRecord>, MeasuredRun) {
    let traj = prsviz_core::trajectory::resolve("tilt-circle").unwrap();
    let rows = records(mech, &traj, 8001).unwrap();
    let run = MeasuredRun::from_arrays(
        "export",
        rows.iter().map(|r| r.t).collect(),
        rows.iter()
            .map(|r| Vector3::new(r.h1, r.h2, r.h3))
            .collect(),
        Some(
            rows.iter()
                .map(|r| Vector3::new(r.tau1, r.tau2, r.tau3))
                .collect(),
        ),
        None,
        mech,
    )
    .unwrap();
    (rows, run)
}

/// Replaying `export`'s own rows: the pose is the trajectory's to the forward kinematics'
/// tolerance, the ICI its, and the rates, accelerations and forces its within the smoothing's
/// bias, which for a cubic fit on a symmetric window falls as w² in the acceleration (halving
/// the window divides it by 4) and faster in the rate.
#[test]
fn replaying_an_export_recovers_its_motion_and_forces() {
    let mech = Mechanism::paper();
    let (rows, run) = tilt_circle_run(&mech);
    let errors = |window: f64| {
        let options = ReplayOptions {
            smoothing: LocalPolynomial {
                window_secs: Some(window),
                degree: 3,
            },
            ..Default::default()
        };
        let replayed = replay(&mech, &run, &options).unwrap();
        let mut worst = [0.0f64; 4];
        // Away from the ends, where the window is whole.
        let n = rows.len();
        for (r, e) in replayed.rows[100..n - 100].iter().zip(&rows[100..n - 100]) {
            let m = &r.motion;
            assert!((m.alpha - e.alpha).abs() < 1e-10 && (m.beta - e.beta).abs() < 1e-10);
            assert!((m.z - e.z).abs() < 1e-12);
            assert!((m.ici1 - e.ici1).abs() < 1e-9, "{} vs {}", m.ici1, e.ici1);
            let d =
                |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
            worst[0] = worst[0].max(d([m.hd1, m.hd2, m.hd3], [e.hd1, e.hd2, e.hd3]));
            worst[1] = worst[1].max(d([m.hdd1, m.hdd2, m.hdd3], [e.hdd1, e.hdd2, e.hdd3]));
            worst[2] = worst[2].max(d([m.tau1, m.tau2, m.tau3], [e.tau1, e.tau2, e.tau3]));
            worst[3] = worst[3].max(r.residual_n().unwrap().amax());
        }
        worst
    };
    let wide = errors(0.04);
    let narrow = errors(0.02);
    // tilt-circle's travels: about 3 mm at 0.25 Hz, ḣ ~ 5 mm/s, ḧ ~ 8 mm/s².
    assert!(wide[0] < 1e-7 && wide[1] < 1e-4, "{wide:?}");
    let ratio = wide[1] / narrow[1];
    assert!(
        (3.6..4.4).contains(&ratio),
        "acceleration error ratio {ratio}: {wide:?} {narrow:?}"
    );
    assert!(
        wide[0] / narrow[0] > 3.6,
        "rate error ratio {}",
        wide[0] / narrow[0]
    );
    // The residual is the force error of the model's motion, and small next to τ (~0.3 N).
    assert_eq!(wide[2], wide[3]);
    assert!(wide[2] < 1e-5, "{wide:?}");
}

/// The measured motion as a typed trajectory (what the window plays) is the trajectory its
/// file (`replay --trajectory-out`) loads as: the same keyframes, name, description, duration
/// and samples, so the same pose at every time; and it is the run's motion.
#[test]
fn the_measured_motion_is_the_trajectory_its_file_loads_as() {
    use prsviz_core::measured::replay::Motion;
    use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
    let mech = Mechanism::paper();
    let (rows, run) = tilt_circle_run(&mech);
    let replayed = replay(&mech, &run, &ReplayOptions::default()).unwrap();
    let typed = replayed
        .to_trajectory(&mech, Motion::Measured, "run", "run.csv")
        .unwrap();
    let text = replayed
        .to_trajectory_toml(&mech, Motion::Measured, "run", "run.csv")
        .unwrap();
    let loaded = TrajectoryFile::from_toml_str(&text, "the file").unwrap();
    assert_eq!(typed, loaded);
    assert_eq!(typed.samples, Some(8001));
    assert!(
        typed.description.contains("8001 samples"),
        "{}",
        typed.description
    );
    // The run's motion, to the smoothing's and the spline's error (tilt-circle tilts 10°).
    for r in rows.iter().step_by(400) {
        let p = typed.sample(r.t).pose;
        assert!(
            (p.alpha_rad - r.alpha).abs() < 1e-6 && (p.beta_rad - r.beta).abs() < 1e-6,
            "t = {}: {p:?}",
            r.t
        );
    }
    // A run without commanded travels has no commanded motion, by either route.
    for e in [
        replayed
            .to_trajectory(&mech, Motion::Commanded, "run", "run.csv")
            .map(|_| ()),
        replayed
            .to_trajectory_toml(&mech, Motion::Commanded, "run", "run.csv")
            .map(|_| ()),
    ] {
        assert!(e.unwrap_err().to_string().contains("no commanded travels"));
    }
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// `simulate`'s CSV loads as it is, and the same run in millimetres and milliseconds under
/// other column names, with a column map, replays to the same numbers.
#[test]
fn replay_reads_prsviz_csvs_and_other_units_alike() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim.csv");
    let (out, _s) = prsviz_in_scratch(&[
        "simulate",
        "--trajectory",
        "tilt-circle",
        "--control",
        "pd",
        "--kp",
        "2000",
        "--kd",
        "4",
        "--samples",
        "2001",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let replay_out = dir.path().join("replay.csv");
    let figure = dir.path().join("replay.png");
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        sim.to_str().unwrap(),
        "--out",
        replay_out.to_str().unwrap(),
        "--plot",
        figure.to_str().unwrap(),
        "--size",
        "1024x900",
        "--trajectory-out",
        dir.path().join("run.toml").to_str().unwrap(),
        "--commanded-out",
        dir.path().join("commanded.toml").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // The commanded motion: the simulation was told to follow tilt-circle, so the pose of its
    // commanded travels is tilt-circle's (to the cubic keyframes' interpolation).
    {
        use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
        let commanded = TrajectoryFile::from_file(&dir.path().join("commanded.toml")).unwrap();
        let told = prsviz_core::trajectory::resolve("tilt-circle").unwrap();
        assert_eq!(commanded.name(), "sim commanded");
        // The keyframes are a natural spline (zero acceleration at its ends, as a run that
        // starts and stops at rest has): tilt-circle starts and ends mid-turn with β̈ = 0.43
        // rad/s², so near its ends the spline is off by the order of β̈·h²/12 = 1.4e-5 rad
        // (h = 20 ms, a quarter of the smoothing window), an error that decays by a factor of
        // about 3.7 a knot; a quarter second in, only the O(h⁴) interpolation is left.
        let (mut inner, mut ends): (f64, f64) = (0.0, 0.0);
        for k in 0..=800 {
            let t = told.duration_secs() * k as f64 / 800.0;
            let (a, b) = (commanded.sample(t).pose, told.sample(t).pose);
            let off = (a.alpha_rad - b.alpha_rad)
                .abs()
                .max((a.beta_rad - b.beta_rad).abs())
                .max((a.z_m - b.z_m).abs());
            if (0.25..=told.duration_secs() - 0.25).contains(&t) {
                inner = inner.max(off);
            } else {
                ends = ends.max(off);
            }
        }
        assert!(
            inner < 1e-8 && ends < 2e-5,
            "commanded vs told: {inner:e}, ends {ends:e}"
        );
    }
    // The figure beside the CSV, of the size asked (its panels are looked at in the docs).
    let png = image::open(&figure).unwrap();
    assert_eq!((png.width(), png.height()), (1024, 900));
    // The measured motion as a trajectory: it passes `check`, and its poses are the replay's
    // away from the ends (the smoothing's edges and the controller's first transient).
    use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
    let traj = TrajectoryFile::from_file(&dir.path().join("run.toml")).unwrap();
    prsviz_core::trajectory::check::validate(&Mechanism::paper(), &traj, 0).unwrap();
    assert_eq!(traj.name(), "sim");
    assert!(
        err.contains("replayed 2001 samples") && err.contains("residual"),
        "{err}"
    );
    let table = |path: &std::path::Path| -> (Vec<String>, Vec<Vec<f64>>) {
        let mut r = csv::Reader::from_path(path).unwrap();
        let h = r.headers().unwrap().iter().map(str::to_owned).collect();
        let rows = r
            .records()
            .map(|x| x.unwrap().iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        (h, rows)
    };
    let (header, rows) = table(&replay_out);
    for name in [
        "alpha",
        "tau1",
        "ici3",
        "hm1",
        "tau_meas1",
        "res3",
        "href1",
        "err2",
    ] {
        assert!(header.iter().any(|h| h == name), "no {name} in {header:?}");
    }
    let (sim_header, sim_rows) = table(&sim);
    let col = |h: &[String], name: &str| h.iter().position(|x| x == name).unwrap();
    // The pose is the simulated one, and the trajectory's away from the ends.
    for (r, s) in rows.iter().zip(&sim_rows) {
        for name in ["alpha", "beta", "z"] {
            let (a, b) = (r[col(&header, name)], s[col(&sim_header, name)]);
            assert!((a - b).abs() < 1e-10, "{name}: {a} vs {b}");
        }
        let t = r[col(&header, "t")];
        if (0.2..7.8).contains(&t) {
            let p = traj.sample(t).pose;
            let a = r[col(&header, "alpha")];
            assert!(
                (p.alpha_rad - a).abs() < 1e-6,
                "t = {t}: {} vs {a}",
                p.alpha_rad
            );
        }
    }
    // The same run in mm and ms, its columns renamed, the travels offset by an encoder zero.
    let mut text = String::from("time_ms,enc_a,enc_b,enc_c,f1,f2,f3\n");
    for s in &sim_rows {
        let v = |name: &str| s[col(&sim_header, name)];
        text += &format!(
            "{},{},{},{},{},{},{}\n",
            v("t") * 1e3,
            (v("h1") - 0.04) * 1e3,
            v("h2") * 1e3,
            v("h3") * 1e3,
            v("tau1"),
            v("tau2"),
            v("tau3")
        );
    }
    let data = write(dir.path(), "mm.csv", &text);
    let map = write(
        dir.path(),
        "mm.toml",
        "[columns]\nt = \"time_ms\"\nh1 = \"enc_a\"\nh2 = \"enc_b\"\nh3 = \"enc_c\"\n\
         tau1 = \"f1\"\ntau2 = \"f2\"\ntau3 = \"f3\"\n[scale]\nt = 0.001\nh = 0.001\n\
         [offset]\nh1 = 0.04\n",
    );
    let mm_out = dir.path().join("mm-replay.csv");
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        &data,
        "--columns",
        &map,
        "--out",
        mm_out.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A run without commanded travels has no commanded motion to write: refused, nothing
    // written; an output that is an input is refused too.
    let commanded = dir.path().join("mm-commanded.toml");
    let mm_out2 = dir.path().join("mm-replay2.csv");
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        &data,
        "--columns",
        &map,
        "--out",
        mm_out2.to_str().unwrap(),
        "--commanded-out",
        commanded.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("no commanded travels"),
        "{err}"
    );
    assert!(
        !commanded.exists() && !mm_out2.exists(),
        "no partial output"
    );
    let before = std::fs::read(&data).unwrap();
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        &data,
        "--columns",
        &map,
        "--out",
        mm_out2.to_str().unwrap(),
        "--trajectory-out",
        &data,
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("--trajectory-out") && err.contains("--data"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&data).unwrap(),
        before,
        "the data is untouched"
    );
    let (mm_header, mm_rows) = table(&mm_out);
    assert!(
        !mm_header.iter().any(|h| h == "href1"),
        "no commanded travels were given"
    );
    for (a, b) in mm_rows.iter().zip(&rows) {
        for name in ["alpha", "z", "hd1", "tau2", "res1"] {
            let (x, y) = (a[col(&mm_header, name)], b[col(&header, name)]);
            assert!(
                (x - y).abs() < 1e-7 * y.abs().max(1.0),
                "{name}: {x} vs {y}"
            );
        }
    }
    // The map beside the data (`mm.columns.toml` for `mm.csv`) is read without --columns, and
    // named on standard error.
    std::fs::copy(&map, dir.path().join("mm.columns.toml")).unwrap();
    let beside_out = dir.path().join("mm-beside.csv");
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        &data,
        "--out",
        beside_out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && err.contains("mm.columns.toml (beside the data)"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&beside_out).unwrap(),
        std::fs::read(&mm_out).unwrap()
    );
    // Flags do what the file does.
    let (out, _s) = prsviz_in_scratch(&[
        "replay",
        "--data",
        &data,
        "--column",
        "t=time_ms",
        "--column",
        "h1=enc_a",
        "--column",
        "h2=enc_b",
        "--column",
        "h3=enc_c",
        "--scale",
        "t=1e-3",
        "--scale",
        "h=1e-3",
        "--offset",
        "h1=0.04",
        "--out",
        "-",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Bad data and bad settings: each refused with the file, line and column or the flag, and no
/// output written.
#[test]
fn bad_runs_are_refused_with_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = "t,h1,h2,h3\n0,0.05,0.05,0.05\n0.001,0.05,0.05,0.05\n0.002,0.05,0.05,0.05\n\
                0.003,0.05,0.05,0.05\n0.004,0.05,0.05,0.05\n0.005,0.05,0.05,0.05\n";
    let ok = write(d, "good.csv", good);
    let cases: Vec<(String, Vec<String>, &str)> = vec![
        (
            write(d, "a.csv", "time,h1,h2,h3\n0,0.05,0.05,0.05\n"),
            vec![],
            "no column `t` for t (time (s)); the header has: time, h1, h2, h3",
        ),
        (
            write(d, "b.csv", &good.replace("0.002,0.05", "0.001,0.05")),
            vec![],
            "b.csv:4: time 0.001 s does not come after the previous sample's 0.001 s",
        ),
        (
            write(
                d,
                "c.csv",
                &good.replace("0.003,0.05,0.05", "0.003,0.05,NaN"),
            ),
            vec![],
            "c.csv:5: column `h2` (measured slider travel (m)): `NaN` is not finite",
        ),
        (
            write(d, "e.csv", &good.replace("0.003,0.05,0.05", "0.003,0.05,")),
            vec![],
            "e.csv:5: column `h2` (measured slider travel (m)): no value",
        ),
        (
            write(d, "f.csv", "t,h1,h2,h1\n0,0.05,0.05,0.05\n"),
            vec![],
            "f.csv: the header names column `h1` twice (columns 2 and 4)",
        ),
        (
            write(d, "g.csv", &good.replace("0.004,0.05", "0.004,0.5")),
            vec![],
            "g.csv:6: h1 = 0.5 m is off the rail (its upper end is at",
        ),
        (
            write(d, "h.csv", "t,h1,h2,h3,tau1,tau2\n0,0.05,0.05,0.05,0,0\n"),
            vec![],
            "no column `tau3` for tau3",
        ),
        (
            write(
                d,
                "i.csv",
                &good.replace("0.004,0.05,0.05,0.05", "0.004,0.05,0.02,0.05"),
            ),
            vec![],
            "i.csv:6 (t = 0.004 s): no pose has these slider travels",
        ),
        (
            ok.clone(),
            vec!["--column".into(), "h4=x".into()],
            "--column `h4=x`: no channel `h4`",
        ),
        (
            ok.clone(),
            vec!["--scale".into(), "h=0".into()],
            "--scale `h=0`: h's scale must be a finite number other than 0, got 0",
        ),
        (
            ok.clone(),
            vec!["--scale".into(), "h".into()],
            "--scale `h`: expected KEY=VALUE",
        ),
        (
            ok.clone(),
            vec![
                "--columns".into(),
                write(d, "bad.toml", "[columns]\nt = \"a\"\n[units]\n"),
            ],
            "bad.toml:3:2: unknown field `units`",
        ),
        (
            ok.clone(),
            vec!["--degree".into(), "1".into()],
            "degree must be 2 to 5",
        ),
        (
            ok.clone(),
            vec!["--plot".into(), "figure.jpg".into()],
            "figure.jpg: the plot file must end in .png or .svg",
        ),
        (
            write(
                d,
                "j.csv",
                "t,h1,h2,h3\n0,0.05,0.05,0.05\n0.001,0.05,0.05,0.05\n",
            ),
            vec![],
            "a run of 2 samples is too short for a degree-3 fit: it needs 5",
        ),
    ];
    for (data, extra, expected) in cases {
        let mut args: Vec<&str> = vec!["replay", "--data", &data, "--out", "out.csv"];
        args.extend(extra.iter().map(String::as_str));
        let err = fails(&args);
        assert!(
            err.contains(expected),
            "{args:?}:\n{err}\nexpected: {expected}"
        );
    }
}

/// A mechanism that is not the paper's: heavier platform, lighter links, friction.
fn true_mechanism() -> Mechanism {
    use prsviz_core::measured::identify::{parameters, with_parameters};
    let paper = Mechanism::paper();
    let mut pi = parameters(&paper);
    pi[0] *= 1.3; // platform mass
    pi[1] *= 0.8;
    pi[4] *= 0.8;
    pi[6] *= 1.2;
    pi[7] *= 0.7; // link mass
    pi[8] *= 1.5; // link moment
    pi[9] *= 1.2; // slider mass
    pi[10] = 0.02; // Coulomb, N
    pi[11] = 0.5; // viscous, N·s/m
    with_parameters(&paper, &pi)
        .validated("the true mechanism")
        .unwrap()
}

/// Y π is the inverse dynamics' τ (less friction) at random states, with vertical and leaning
/// rails: two routes to the forces, the regressor's from the bodies' accelerations, the
/// dynamics' from M, C and G.
#[test]
fn the_regressor_times_the_parameters_is_the_inverse_dynamics() {
    use prsviz_core::measured::identify::{parameters, regressor};
    use prsviz_core::model::{Pose, inverse_dynamics};
    let vertical = true_mechanism();
    let text = vertical
        .to_toml()
        .replace("rail_inclination_deg = 90.0", "rail_inclination_deg = 75.0");
    let inclined = Mechanism::from_toml_str(&text, "inclined").unwrap();
    assert_eq!(inclined.geometry.rail_inclination_deg, 75.0);
    for mech in [&vertical, &inclined] {
        let pi = parameters(mech);
        for k in 0..40 {
            let t = 0.37 * k as f64;
            let (q, qd, qdd) = crate::common::wobble(t, mech.geometry.home_z_m);
            let pose = Pose::from_vector(&q);
            let y = regressor(mech, pose, &(qd * 3.0), &(qdd * 5.0)).unwrap();
            let d = inverse_dynamics(mech, pose, &(qd * 3.0), &(qdd * 5.0), None).unwrap();
            let rates = d.kinematics.jacobian * (qd * 3.0);
            let expected = d.forces_n - mech.slider_friction.forces_n(&rates);
            let got = y * pi;
            assert!(
                (got - expected).amax() < 1e-12 * expected.amax().max(1.0),
                "{}: {got} vs {expected}",
                mech.geometry.rail_inclination_deg
            );
        }
    }
}

/// The rig's controller: computed torque with the nominal (paper's) model, 20 Hz and ζ = 0.7
/// error dynamics, tracking figure-eight; a plant that is not the model tracks it imperfectly.
fn rig_actuation() -> prsviz_core::simulate::Actuation {
    use prsviz_core::simulate::{AccelerationGains, Actuation, Control, Reference};
    let w = std::f64::consts::TAU * 20.0;
    Actuation {
        reference: Reference::Trajectory(Box::new(
            prsviz_core::trajectory::resolve("figure-eight").unwrap(),
        )),
        control: Control::ComputedTorque {
            gains: AccelerationGains {
                kp_per_s2: [w * w; 3],
                kd_per_s: [1.4 * w; 3],
            },
            steps: Vec::new(),
            model: Box::new(Mechanism::paper()),
        },
    }
}

/// `plant` under the rig's controller for figure-eight's 5 s, sampled at 1 kHz.
fn rig_run(plant: &Mechanism) -> Vec<prsviz_core::simulate::SimulationSample> {
    rig_run_from(plant, 0.0)
}

/// As [`rig_run`], the platform started `offset_m` above the reference's first pose: the
/// controller pulls it back in a start-up transient of some 0.1 s (20 Hz, ζ = 0.7).
fn rig_run_from(plant: &Mechanism, offset_m: f64) -> Vec<prsviz_core::simulate::SimulationSample> {
    use prsviz_core::simulate::{Simulator, State};
    let actuation = rig_actuation();
    let s = actuation.reference().sample(0.0);
    let mut pose = s.pose;
    pose.z_m += offset_m;
    let initial = State {
        pose,
        q_dot: s.q_dot,
    };
    let mut sim =
        Simulator::new(plant.clone(), actuation, initial, None, Default::default()).unwrap();
    let (samples, stopped) = sim.run(5.0, 5001);
    assert!(stopped.is_none(), "{stopped:?}");
    samples
}

/// A "measured" run of `truth` on the rig, with encoder quantisation of `quantum_m` and force
/// noise of standard deviation `force_noise_n`.
fn measured_run(
    truth: &Mechanism,
    quantum_m: f64,
    force_noise_n: f64,
) -> (Vec<prsviz_core::simulate::SimulationSample>, MeasuredRun) {
    measure(truth, rig_run(truth), quantum_m, force_noise_n)
}

/// `samples` of `truth` as measured: encoders quantised to `quantum_m`, forces with noise of
/// standard deviation `force_noise_n` (a fixed seed).
fn measure(
    truth: &Mechanism,
    samples: Vec<prsviz_core::simulate::SimulationSample>,
    quantum_m: f64,
    force_noise_n: f64,
) -> (Vec<prsviz_core::simulate::SimulationSample>, MeasuredRun) {
    let mut seed = 0x5eed_u64;
    let mut normal = move || {
        let mut u = || {
            seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (a, b) = (u().max(1e-300), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let quantise = |h: f64| (h / quantum_m).round() * quantum_m;
    let heights = samples.iter().map(|s| s.heights_m.map(quantise)).collect();
    let forces = samples
        .iter()
        .map(|s| s.forces_n + Vector3::new(normal(), normal(), normal()) * force_noise_n)
        .collect();
    let run = MeasuredRun::from_arrays(
        "simulated",
        samples.iter().map(|s| s.t_secs).collect(),
        heights,
        Some(forces),
        None,
        truth,
    )
    .unwrap();
    (samples, run)
}

/// Identification from a rig run of a mechanism that is not the prior (0.1 µm encoders, 1 mN
/// force noise): every base parameter's estimate within three standard deviations of the
/// truth's value of that combination, the residual down to the noise, the identified
/// mechanism valid, and under the rig's controller it moves like the truth, closer than the
/// prior does.
#[test]
fn identification_finds_the_true_parameters_within_their_uncertainty() {
    use prsviz_core::measured::identify::{IdentifyOptions, PARAMETERS, identify, parameters};
    let truth = true_mechanism();
    let (measured, run) = measured_run(&truth, 1e-7, 1e-3);
    let prior = Mechanism::paper();
    let replayed = replay(&prior, &run, &ReplayOptions::default()).unwrap();
    let id = identify(&prior, &replayed, &IdentifyOptions::default()).unwrap();
    let pi_true = parameters(&truth);
    // Eleven combinations: the link's mass acts as half a point mass at each end of the link
    // (1.5 m_l on the platform, its inertia r²-weighted, 0.5 m_l on each slider) and the rest
    // as a moment l²/4 m_l about the revolute axis, so it is no parameter of its own.
    assert_eq!(id.base.len(), 11);
    assert_eq!(
        id.unidentifiable
            .iter()
            .map(|&k| PARAMETERS[k].0)
            .collect::<Vec<_>>(),
        ["link.mass_kg"]
    );
    for b in &id.base {
        let t = b.value(&pi_true);
        assert!(
            (b.estimate - t).abs() < 3.0 * b.std,
            "{}: {:e} ± {:e}, truth {t:e}",
            b.describe(),
            b.estimate,
            b.std
        );
    }
    let slider = id
        .base
        .iter()
        .find(|b| PARAMETERS[b.pivot].0 == "slider.mass_kg")
        .unwrap();
    assert_eq!(slider.combination.len(), 1);
    assert!(
        (slider.combination[0].1 - 0.5).abs() < 1e-9,
        "{}",
        slider.describe()
    );
    // The residual falls from the prior's to the noise (1 mN), the consistent fit as low as
    // the unconstrained optimum; each leg's noise is found.
    for leg in 0..3 {
        assert!(
            id.residual_rms_prior_n[leg] > 0.05,
            "{:?}",
            id.residual_rms_prior_n
        );
        assert!(
            id.residual_rms_base_n[leg] < 1.1e-3,
            "{:?}",
            id.residual_rms_base_n
        );
        assert!(id.residual_rms_identified_n[leg] < 1.001 * id.residual_rms_base_n[leg]);
        assert!(
            (id.leg_sigma_n[leg] / 1e-3 - 1.0).abs() < 0.1,
            "{:?}",
            id.leg_sigma_n
        );
    }
    assert!(id.at_floor.is_empty() && !id.inertia_raised);
    // Under the rig's controller the identified mechanism moves as the truth does, a thousand
    // times closer than the prior.
    let rms = |plant: &Mechanism| {
        let sim = rig_run(plant);
        let sum: f64 = sim
            .iter()
            .zip(&measured)
            .map(|(a, b)| (a.heights_m - b.heights_m).norm_squared())
            .sum();
        (sum / (3.0 * sim.len() as f64)).sqrt()
    };
    let (prior_rms, identified_rms) = (rms(&prior), rms(&id.mechanism));
    assert!(
        identified_rms < 1e-3 * prior_rms,
        "prior {prior_rms:e} m, identified {identified_rms:e} m"
    );
}

/// `samples` of `truth` as measured with seed `seed`: each encoder with white noise of
/// standard deviation `encoder_noise_m`, each force with `force_noise_n`.
fn noisy_run(
    truth: &Mechanism,
    samples: &[prsviz_core::simulate::SimulationSample],
    seed: u64,
    encoder_noise_m: f64,
    force_noise_n: f64,
) -> MeasuredRun {
    let times: Vec<f64> = samples.iter().map(|s| s.t_secs).collect();
    let heights: Vec<Vector3<f64>> = samples.iter().map(|s| s.heights_m).collect();
    let forces: Vec<Vector3<f64>> = samples.iter().map(|s| s.forces_n).collect();
    noisy(
        truth,
        &times,
        &heights,
        &forces,
        seed,
        encoder_noise_m,
        force_noise_n,
    )
}

/// Travels and forces at `times` as measured with seed `seed` ([`noisy_run`]).
fn noisy(
    truth: &Mechanism,
    times: &[f64],
    heights: &[Vector3<f64>],
    forces: &[Vector3<f64>],
    seed: u64,
    encoder_noise_m: f64,
    force_noise_n: f64,
) -> MeasuredRun {
    let mut state = seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0x5eed;
    let mut normal = move || {
        let mut u = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (a, b) = (u().max(1e-300), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let mut noise = |sigma: f64| Vector3::new(normal(), normal(), normal()) * sigma;
    let heights = heights.iter().map(|h| h + noise(encoder_noise_m)).collect();
    let forces = forces.iter().map(|f| f + noise(force_noise_n)).collect();
    MeasuredRun::from_arrays(
        "simulated",
        times.to_vec(),
        heights,
        Some(forces),
        None,
        truth,
    )
    .unwrap()
}

/// The standard deviations are what they say (issue 37 §2), a Monte Carlo on prsviz's own
/// rig: one noiseless run of a mechanism that is not the prior, then 100 noise seeds, each
/// measured with 0.3 µm white encoder noise (a 1 µm encoder's quantisation, which the
/// smoothing turns into residuals correlated over its window) and 10 mN force noise, replayed
/// and identified with the defaults. Over the base parameters the runs determine (median
/// relative standard deviation at most 30 %), the z-scores (estimate less the truth's value of
/// its combination, over the reported standard deviation) pooled have a standard deviation
/// within 0.9–1.1, and each parameter's scatter over the seeds is 0.8–1.25 times its mean
/// reported standard deviation (with 100 seeds a standard deviation is good to about 7 %).
#[test]
fn the_standard_deviations_hold_over_noise_seeds() {
    use prsviz_core::measured::identify::{IdentifyOptions, Uncertainty, identify, parameters};
    use rayon::prelude::*;
    let truth = true_mechanism();
    let samples = rig_run(&truth);
    let prior = Mechanism::paper();
    let pi_true = parameters(&truth);
    let seeds = 100u64;
    // (estimate − truth, std, relative std) of every base parameter, by seed.
    let runs: Vec<Vec<[f64; 3]>> = (0..seeds)
        .into_par_iter()
        .map(|seed| {
            let run = noisy_run(&truth, &samples, seed, 3e-7, 1e-2);
            let replayed = replay(&prior, &run, &ReplayOptions::default()).unwrap();
            let id = identify(&prior, &replayed, &IdentifyOptions::default()).unwrap();
            assert!(
                matches!(id.uncertainty, Uncertainty::Blocks { blocks, .. } if blocks > 50),
                "{:?}",
                id.uncertainty
            );
            id.base
                .iter()
                .map(|b| [b.estimate - b.value(&pi_true), b.std, b.relative_std()])
                .collect()
        })
        .collect();
    let count = runs[0].len();
    assert!(runs.iter().all(|r| r.len() == count));
    let sd = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut pooled = Vec::new();
    let mut checked = 0;
    for b in 0..count {
        if median(runs.iter().map(|r| r[b][2]).collect()) > 0.3 {
            continue;
        }
        checked += 1;
        let errors: Vec<f64> = runs.iter().map(|r| r[b][0]).collect();
        let mean_std = runs.iter().map(|r| r[b][1]).sum::<f64>() / seeds as f64;
        let ratio = sd(&errors) / mean_std;
        assert!(
            (0.8..=1.25).contains(&ratio),
            "base parameter {b}: scatter {:e} over reported {mean_std:e} = {ratio}",
            sd(&errors)
        );
        pooled.extend(runs.iter().map(|r| r[b][0] / r[b][1]));
    }
    assert!(checked >= 4, "only {checked} base parameters determined");
    let z = sd(&pooled);
    assert!(
        (0.9..=1.1).contains(&z),
        "pooled z-scores' standard deviation {z}"
    );
}

/// Which samples are fitted does not depend on rounding: `--window 0.02` and the default
/// window (20 spacings of 1 ms, computed from the times) fit the same samples to the same
/// estimates, the sample a half window from either end included.
#[test]
fn the_samples_fitted_do_not_depend_on_rounding() {
    use prsviz_core::measured::identify::{IdentifyOptions, identify};
    let truth = true_mechanism();
    let (_, run) = measured_run(&truth, 1e-7, 1e-3);
    let prior = Mechanism::paper();
    let fit = |window: Option<f64>| {
        let options = ReplayOptions {
            smoothing: LocalPolynomial {
                window_secs: window,
                ..Default::default()
            },
            ..Default::default()
        };
        let replayed = replay(&prior, &run, &options).unwrap();
        (
            replayed.window_secs,
            identify(&prior, &replayed, &IdentifyOptions::default()).unwrap(),
        )
    };
    let ((w_default, a), (w_given, b)) = (fit(None), fit(Some(0.02)));
    assert!((w_default - 0.02).abs() < 1e-12 && w_default != w_given);
    assert_eq!((a.samples, a.slow_left_out), (b.samples, b.slow_left_out));
    // 5001 samples less a half window (10 samples) at either end, the 10th included; of
    // them, those where a slider moves slower than 5 v_s are left out (and counted).
    assert_eq!(a.samples + a.slow_left_out, 5001 - 2 * 10);
    assert!(a.slow_left_out > 0 && a.slow_left_out < a.samples / 4);
    assert_eq!(a.span_secs, b.span_secs);
    for (x, y) in a.base.iter().zip(&b.base) {
        assert!(
            (x.estimate - y.estimate).abs() < 1e-3 * x.std,
            "{}: {} vs {}",
            x.describe(),
            x.estimate,
            y.estimate
        );
    }
}

/// A run that starts off its reference: the controller's start-up transient is faster than
/// the smoothing follows, and biases a fit that keeps it. The rule (a residual above 10× its
/// median in the run's first tenth) leaves it out, and every base parameter is then within
/// three standard deviations of the truth; fitted from t = 0 on (`from_secs`, the user's
/// choice, no trimming), some parameter is not. `to_secs` fits only the span asked for.
#[test]
fn a_start_up_transient_is_left_out_of_the_fit() {
    use prsviz_core::measured::identify::{IdentifyOptions, identify, parameters};
    let truth = true_mechanism();
    let (_, run) = measure(&truth, rig_run_from(&truth, 1e-3), 1e-7, 1e-3);
    let prior = Mechanism::paper();
    let replayed = replay(&prior, &run, &ReplayOptions::default()).unwrap();
    let pi_true = parameters(&truth);
    let trimmed = identify(&prior, &replayed, &IdentifyOptions::default()).unwrap();
    // The error in the trimmed fit's standard deviations (the run's precision without the
    // transient; a fit that keeps it reports larger ones, its residuals there being large).
    let worst = |id: &prsviz_core::measured::identify::Identification| {
        id.base
            .iter()
            .zip(&trimmed.base)
            .map(|(b, t)| (b.estimate - b.value(&pi_true)).abs() / t.std)
            .fold(0.0, f64::max)
    };
    let until = trimmed.transient_until_secs.expect("a start-up transient");
    assert!(until > 0.02 && until < 0.5, "{until}");
    assert!(trimmed.transient_from_secs.is_none());
    assert!(worst(&trimmed) < 3.0, "{}", worst(&trimmed));
    let kept = identify(
        &prior,
        &replayed,
        &IdentifyOptions {
            from_secs: Some(0.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(kept.transient_until_secs.is_none());
    assert!(kept.samples > trimmed.samples);
    assert!(worst(&kept) > 5.0, "{}", worst(&kept));
    let span = identify(
        &prior,
        &replayed,
        &IdentifyOptions {
            from_secs: Some(1.0),
            to_secs: Some(3.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert!((span.span_secs.0 - 1.0).abs() < 1e-9);
    assert!((span.span_secs.1 - 3.0).abs() < 1e-9);
    assert_eq!(span.samples + span.slow_left_out, 2001);
    let e = identify(
        &prior,
        &replayed,
        &IdentifyOptions {
            from_secs: Some(7.0),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("t = 7 s to") && e.contains("holds no sample"),
        "{e}"
    );
}

/// A run too noisy (50 mN) to determine every base parameter: each one whose relative
/// standard deviation is above 30 % is reported as not identified and its pivot written as the
/// prior's, the others are not; `identify` on the same run's CSV says so in the table, on
/// standard error and in the file it writes; a written parameter far from the prior is
/// warned of.
#[test]
fn what_the_run_does_not_determine_is_said_and_written_as_the_prior() {
    use prsviz_core::measured::identify::{IdentifyOptions, identify, parameters};
    let truth = true_mechanism();
    let (_, run) = measured_run(&truth, 1e-7, 0.05);
    let prior = Mechanism::paper();
    let pi_prior = parameters(&prior);
    let replayed = replay(&prior, &run, &ReplayOptions::default()).unwrap();
    let id = identify(&prior, &replayed, &IdentifyOptions::default()).unwrap();
    assert!(!id.not_identified.is_empty());
    assert!(id.not_identified.len() < id.base.len());
    for (i, b) in id.base.iter().enumerate() {
        let not = id.not_identified.contains(&i);
        assert_eq!(not, b.relative_std() > 0.3, "{}", b.describe());
        if not {
            assert_eq!(
                id.identified[b.pivot],
                pi_prior[b.pivot],
                "{}",
                b.describe()
            );
        }
    }
    for &(k, ratio) in &id.far_from_prior {
        assert!(!(1.0 / 3.0..=3.0).contains(&ratio), "{k}: {ratio}");
    }
    // The command line, on the run's CSV.
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("t,h1,h2,h3,tau1,tau2,tau3\n");
    let forces = run.forces_n.as_ref().unwrap();
    for ((t, h), f) in run.times_s.iter().zip(&run.heights_m).zip(forces) {
        csv += &format!("{t},{},{},{},{},{},{}\n", h.x, h.y, h.z, f.x, f.y, f.z);
    }
    let data = write(dir.path(), "noisy.csv", &csv);
    let out_path = dir.path().join("id.toml");
    let (out, _s) = prsviz_in_scratch(&[
        "identify",
        "--data",
        &data,
        "--out",
        out_path.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let text = std::fs::read_to_string(&out_path).unwrap();
    let report = id.report();
    let said = format!(
        "not identified by this run (relative standard deviation above 30 %), written as the \
         prior's: {}",
        report.not_identified.join(", ")
    );
    assert!(stderr.contains(&format!("warning: {said}")), "{stderr}");
    assert!(text.starts_with(&format!("# {said}\n")), "{text}");
    assert!(
        stdout.contains("not identified by this run, written as the prior's"),
        "{stdout}"
    );
    assert!(
        stdout.contains("smoothing window 0.02 s, 20 median sample spacings"),
        "{stdout}"
    );
    for f in &report.far_from_prior {
        assert!(
            stderr.contains(&format!("warning: {} written", f.parameter)),
            "{stderr}"
        );
    }
    assert!(!stdout.contains("kept near the prior"), "{stdout}");
}

/// A prior whose geometry is not the robot's (vertical rails for a run on 75° rails, the
/// issue's case) fits the forces with masses that are physically wrong: each parameter
/// written more than 3× or under a third of the prior's is warned of, on standard error and
/// in the file's first lines, the ratio never printed as "0.00".
#[test]
fn a_prior_of_another_geometry_is_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("e75.csv");
    let out = dir.path().join("id.toml");
    let (o, _s) = prsviz_in_scratch(&[
        "export",
        "--preset",
        "paper-rails-75deg",
        "--trajectory",
        "figure-eight",
        "--samples",
        "2001",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let (o, _s) = prsviz_in_scratch(&[
        "identify",
        "--data",
        data.to_str().unwrap(),
        "--preset",
        "paper",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let far = report["far_from_prior"].as_array().unwrap();
    assert!(far.len() >= 2, "{report}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let text = std::fs::read_to_string(&out).unwrap();
    for f in far {
        let ratio = f["ratio"].as_f64().unwrap();
        assert!(!(1.0 / 3.0..=3.0).contains(&ratio), "{f}");
        let said = format!("{} written", f["parameter"].as_str().unwrap());
        assert!(stderr.contains(&format!("warning: {said}")), "{stderr}");
        assert!(text.contains(&format!("# {said}")), "{text}");
    }
    assert!(stderr.contains("check that the prior's geometry is the robot's"));
    assert!(!stderr.contains(" 0.00×"), "{stderr}");
}

/// `identify` on `export`'s rows of figure-eight (the paper's exact forces) with a prior 30 %
/// heavier: the report says what it found, the residual falls, the file it writes loads in
/// every command, and a run without forces is refused before anything is written.
#[test]
fn identify_writes_a_mechanism_every_command_loads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = d.join("e.csv");
    let (out, _s) = prsviz_in_scratch(&[
        "export",
        "--trajectory",
        "figure-eight",
        "--samples",
        "2501",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let heavy = Mechanism::paper()
        .to_toml()
        .replace("mass_kg = 0.08500249", "mass_kg = 0.11");
    let prior = write(d, "heavy.toml", &heavy);
    let identified = d.join("id.toml");
    let (out, _s) = prsviz_in_scratch(&[
        "identify",
        "--data",
        data.to_str().unwrap(),
        "--mechanism",
        &prior,
        "--window",
        "0.006",
        "--json",
        "--out",
        identified.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "samples",
        "base",
        "unidentifiable",
        "condition_number",
        "leg_sigma_n",
        "residual_rms_prior_n",
        "residual_rms_identified_n",
        "identified",
        "prior",
    ] {
        assert!(report.get(key).is_some(), "no {key} in {report}");
    }
    let mass = &report["base"][0];
    assert_eq!(
        mass["combination"],
        "platform.mass_kg + 1.500000 link.mass_kg"
    );
    let paper = 0.08500249 + 1.5 * 0.002705;
    let estimate = mass["estimate"].as_f64().unwrap();
    assert!(
        (estimate / paper - 1.0).abs() < 1e-3,
        "{estimate} vs {paper}"
    );
    let before = report["residual_rms_prior_n"][0].as_f64().unwrap();
    let after = report["residual_rms_identified_n"][0].as_f64().unwrap();
    assert!(after < 0.01 * before, "{before} → {after}");
    // The file loads.
    let (out, _s) = prsviz_in_scratch(&["pose", "--mechanism", identified.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&identified).unwrap();
    assert!(text.contains("name = \"paper (identified)\""), "{text}");
    // A span that is none, or holds no sample: refused naming it, nothing written.
    let data = data.to_str().unwrap();
    let err = fails(&[
        "identify", "--data", data, "--from", "2", "--to", "1", "--out", "x.toml",
    ]);
    assert!(
        err.contains("--from 2 --to 1: the span ends before it starts"),
        "{err}"
    );
    let err = fails(&[
        "identify", "--data", data, "--from", "99", "--out", "x.toml",
    ]);
    assert!(
        err.contains("t = 99 s to 5 s") && err.contains("holds no sample"),
        "{err}"
    );
    let err = fails(&["identify", "--data", data, "--to", "nan", "--out", "x.toml"]);
    assert!(err.contains("--to") && err.contains("finite"), "{err}");
    // No forces: refused, nothing written.
    let bare = write(
        d,
        "bare.csv",
        "t,h1,h2,h3\n0,0.05,0.05,0.05\n0.001,0.05,0.05,0.05\n0.002,0.05,0.05,0.05\n0.003,0.05,0.05,0.05\n0.004,0.05,0.05,0.05\n0.005,0.05,0.05,0.05\n",
    );
    let err = fails(&["identify", "--data", &bare, "--out", "id.toml"]);
    assert!(
        err.contains("the run has no measured forces (tau1..tau3)"),
        "{err}"
    );
}

/// `excite`'s trajectory starts and ends at home at rest, passes `check`, stays within its
/// limits, and conditions the regressor better than figure-eight (the same measure over 100
/// samples of each); its closed-form rates are the trajectory file's.
#[test]
fn the_excitation_conditions_the_regressor_and_passes_check() {
    use prsviz_core::measured::excite::{
        ExciteSettings, Objective, condition_number, excite, predicted_for,
    };
    use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
    let mech = Mechanism::paper();
    // A short search (debug builds are slow); `prsviz excite`'s default searches longer.
    let settings = ExciteSettings {
        samples: 100,
        starts: 40,
        polishes: 1,
        iterations: 300,
        ..Default::default()
    };
    let found = excite(&mech, &settings).unwrap();
    assert_eq!(found.base.len(), 11);
    let traj = TrajectoryFile::from_toml_str(&found.to_toml("paper"), "excite").unwrap();
    prsviz_core::trajectory::check::validate(&mech, &traj, 0).unwrap();
    let sample = |t: f64| {
        let s = traj.sample(t);
        (s.pose, s.q_dot, s.q_ddot)
    };
    for t in [0.0, settings.duration_secs] {
        let (pose, qd, _) = sample(t);
        assert!((pose.z_m - mech.geometry.home_z_m).abs() < 1e-15 && pose.alpha_rad.abs() < 1e-15);
        assert!(qd.amax() < 1e-12, "{qd}");
    }
    let mut tilt = 0.0f64;
    for k in 0..=1000 {
        let t = settings.duration_secs * k as f64 / 1000.0;
        let (pose, qd, qdd) = found.motion(t);
        let (p2, qd2, qdd2) = sample(t);
        assert!((pose.to_vector() - p2.to_vector()).amax() < 1e-13);
        assert!(
            (qd - qd2).amax() < 1e-9 && (qdd - qdd2).amax() < 1e-6,
            "{t}: {qdd} vs {qdd2}"
        );
        tilt = tilt.max(pose.alpha_rad.abs()).max(pose.beta_rad.abs());
    }
    assert!(
        tilt <= settings.max_tilt_rad + 1e-12,
        "{}",
        tilt.to_degrees()
    );
    let over = |f: &dyn Fn(f64) -> (prsviz_core::model::Pose, Vector3<f64>, Vector3<f64>),
                d: f64| {
        let samples: Vec<_> = (0..200).map(|k| f(d * k as f64 / 200.0)).collect();
        condition_number(&mech, &samples).unwrap()
    };
    let own = over(&|t| found.motion(t), settings.duration_secs);
    assert!(
        (own / found.condition_number - 1.0).abs() < 1e-9,
        "{own} vs {}",
        found.condition_number
    );
    let eight = prsviz_core::trajectory::resolve("figure-eight").unwrap();
    let theirs = over(
        &|t| {
            let s = eight.sample(t);
            (s.pose, s.q_dot, s.q_ddot)
        },
        5.0,
    );
    eprintln!("condition numbers: excitation {own}, figure-eight {theirs}");
    // The condition number is what the search minimised before (`Objective::Condition`): that
    // search finds one well below figure-eight's.
    let conditioned = excite(
        &mech,
        &ExciteSettings {
            objective: Objective::Condition,
            ..settings
        },
    )
    .unwrap();
    assert!(
        conditioned.condition_number < 0.8 * theirs,
        "excitation {}, figure-eight {theirs}",
        conditioned.condition_number
    );
    // The default minimises the predicted relative standard deviations' geometric mean:
    // well below the conditioned excitation's and below figure-eight's (over its 5 s, at the same
    // 10 000 samples), each prediction made again from the trajectory file's samples.
    let geometric = prsviz_core::measured::identify::geometric_mean_relative_std;
    let predicted = |f: &dyn Fn(f64) -> (prsviz_core::model::Pose, Vector3<f64>, Vector3<f64>),
                     d: f64| {
        let samples: Vec<_> = (0..100).map(|k| f(d * k as f64 / 100.0)).collect();
        predicted_for(&mech, &samples, 1e4, 0.01).unwrap()
    };
    let mine = predicted(&|t| found.motion(t), settings.duration_secs);
    assert_eq!(mine.len(), 11);
    for (a, b) in mine.iter().zip(&found.predicted) {
        assert_eq!(a.pivot, b.pivot);
        assert!((a.std / b.std - 1.0).abs() < 1e-9, "{} vs {}", a.std, b.std);
    }
    let of_conditioned = predicted(&|t| conditioned.motion(t), settings.duration_secs);
    let of_eight = predicted(
        &|t| {
            let s = eight.sample(t);
            (s.pose, s.q_dot, s.q_ddot)
        },
        5.0,
    );
    let (g, gc, ge) = (
        geometric(&mine),
        geometric(&of_conditioned),
        geometric(&of_eight),
    );
    eprintln!("geometric mean relative std: {g}, conditioned {gc}, figure-eight {ge}");
    assert!(g < 0.8 * gc && g < ge, "{g}, {gc}, {ge}");
}

/// The predicted standard deviations are what `identify` reports of such a run: `export`'s
/// exact forces of an excitation over 10 s at 1 kHz, with 10 mN of force noise, replayed and
/// identified. For every base parameter predicted within 30 %, the reported standard deviation
/// (for independent residuals; the blocks' agrees) is within 0.8–1.25 of the prediction (which
/// counts the samples `identify` leaves out, slow or at the ends, so it is a little smaller),
/// and the estimate is within four of them of the truth.
#[test]
fn the_predicted_standard_deviations_are_what_identify_reports() {
    use prsviz_core::measured::excite::{ExciteSettings, excite};
    use prsviz_core::measured::identify::{IdentifyOptions, identify, parameters};
    use prsviz_core::trajectory::TrajectoryFile;
    let mech = Mechanism::paper();
    let settings = ExciteSettings {
        samples: 100,
        starts: 40,
        polishes: 1,
        iterations: 300,
        harmonics: 12,
        ..Default::default()
    };
    let found = excite(&mech, &settings).unwrap();
    let traj = TrajectoryFile::from_toml_str(&found.to_toml("paper"), "excite").unwrap();
    let rows = records(&mech, &traj, 10_001).unwrap();
    let run = noisy(
        &mech,
        &rows.iter().map(|r| r.t).collect::<Vec<_>>(),
        &rows
            .iter()
            .map(|r| Vector3::new(r.h1, r.h2, r.h3))
            .collect::<Vec<_>>(),
        &rows
            .iter()
            .map(|r| Vector3::new(r.tau1, r.tau2, r.tau3))
            .collect::<Vec<_>>(),
        7,
        0.0,
        1e-2,
    );
    let replayed = replay(&mech, &run, &ReplayOptions::default()).unwrap();
    let id = identify(&mech, &replayed, &IdentifyOptions::default()).unwrap();
    let pi = parameters(&mech);
    let mut compared = 0;
    for p in found.predicted.iter().filter(|p| p.relative_std() < 0.3) {
        let b = id.base.iter().find(|b| b.pivot == p.pivot).unwrap();
        let ratio = b.std_independent / p.std;
        eprintln!(
            "{}: predicted {:e}, reported {:e}",
            p.describe(),
            p.std,
            b.std_independent
        );
        assert!((0.8..=1.25).contains(&ratio), "{}: {ratio}", p.describe());
        assert!(
            (b.estimate - b.value(&pi)).abs() < 4.0 * b.std,
            "{}: {} vs {}",
            p.describe(),
            b.estimate,
            b.value(&pi)
        );
        compared += 1;
    }
    assert!(compared >= 5, "{compared}");
}

/// `excite` keeps within a built machine's drives (docs/real-machine.md): over 0.5 s, an
/// excitation of the ideal machine (the same search, paper-built without its drive limits)
/// needs more than paper-built's 5 m/s² of slider acceleration, which `check` refuses; the
/// search with the limits finds one `check` passes, with every slider's acceleration, speed
/// and force within 98 % of its limit by the inverse dynamics at 2001 samples.
#[test]
fn the_excitation_keeps_within_the_drives() {
    use prsviz_core::measured::excite::{ExciteSettings, excite};
    use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
    let built = Mechanism::preset("paper-built").unwrap();
    let mut ideal = built.clone();
    ideal.drives = Default::default();
    let settings = ExciteSettings {
        duration_secs: 0.5,
        samples: 100,
        starts: 30,
        polishes: 1,
        iterations: 200,
        ..Default::default()
    };
    let free = excite(&ideal, &settings).unwrap();
    let free_traj = TrajectoryFile::from_toml_str(&free.to_toml("ideal"), "free").unwrap();
    let e = prsviz_core::trajectory::check::validate(&built, &free_traj, 0).unwrap_err();
    assert!(e.to_string().contains("beyond its 5 m/s²"), "{e}");
    let found = excite(&built, &settings).unwrap();
    let traj = TrajectoryFile::from_toml_str(&found.to_toml("paper-built"), "excite").unwrap();
    prsviz_core::trajectory::check::validate(&built, &traj, 0).unwrap();
    let d = &built.drives;
    for k in 0..=2000 {
        let s = traj.sample(0.5 * k as f64 / 2000.0);
        let dynamics =
            prsviz_core::model::inverse_dynamics(&built, s.pose, &s.q_dot, &s.q_ddot, None)
                .unwrap();
        for (values, limit) in [
            (dynamics.forces_n, d.force_max_n.unwrap()),
            (
                dynamics.motion.slider_velocities_mps(),
                d.speed_max_mps.unwrap(),
            ),
            (
                dynamics.motion.slider_accelerations_mps2(),
                d.acceleration_max_mps2.unwrap(),
            ),
        ] {
            assert!(
                values.amax() <= 0.98 * limit * (1.0 + 1e-3),
                "{values} of {limit}"
            );
        }
    }
}

/// `excite`'s settings are checked before the search, and a refused one writes nothing.
#[test]
fn excite_refuses_bad_settings() {
    for (args, expected) in [
        (
            vec!["--harmonics", "0"],
            "the harmonics must be 1 to 12, got 0",
        ),
        (
            vec!["--harmonics", "13"],
            "the harmonics must be 1 to 12, got 13",
        ),
        (
            vec!["--max-tilt", "90deg"],
            "the largest tilt must be above 0° and below 85.9° (1.5 rad), got 90°",
        ),
        (
            vec!["--max-heave", "-0.01"],
            "the largest heave must be 0 or more and below 1 m, got -0.01 m",
        ),
        (
            vec!["--duration", "0"],
            "must be a positive number of seconds",
        ),
        (
            vec!["--force-noise-n", "0"],
            "the force noise must be above 0 and at most 1e6 N, got 0 N",
        ),
        (
            vec!["--rate-hz", "nan"],
            "the sample rate must be above 0 and at most 1e7 Hz, got NaN Hz",
        ),
        (
            vec!["--objective", "fast"],
            "invalid value 'fast' for '--objective",
        ),
        // Six significant digits, not 310 characters; each interval as open or closed as it
        // is.
        (
            vec!["--force-noise-n", "1e308"],
            "the force noise must be above 0 and at most 1e6 N, got 1e308 N",
        ),
        (
            vec!["--max-tilt", "0"],
            "must be above 0° and below 85.9° (1.5 rad), got 0°",
        ),
        (
            vec!["--max-heave", "1"],
            "must be 0 or more and below 1 m, got 1 m",
        ),
    ] {
        let mut all = vec!["excite", "--out", "x.toml"];
        all.extend(args);
        let err = fails(&all);
        assert!(err.contains(expected), "{all:?}: {err}");
    }
}

/// A file written to standard output carries nothing else (issue 38): `identify --out -`
/// (table or `--json`) and `excite --out -` put their reports on standard error, and what
/// standard output holds loads as a mechanism or a trajectory; `replay --out - --trajectory-out
/// -` is refused (two outputs in one stream), writing nothing.
#[test]
fn a_file_on_standard_output_carries_no_report() {
    use prsviz_core::trajectory::TrajectoryFile;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = d.join("e.csv");
    crate::binary::ok(&[
        "export",
        "--trajectory",
        "figure-eight",
        "--samples",
        "2501",
        "--out",
        data.to_str().unwrap(),
    ]);
    let data = data.to_str().unwrap();
    for json in [false, true] {
        let mut args = vec!["identify", "--data", data, "--out", "-"];
        if json {
            args.push("--json");
        }
        let out = crate::binary::prsviz(&args);
        let (stdout, stderr) = (
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        );
        assert!(out.status.success(), "{stderr}");
        let mech = Mechanism::from_toml_str(&stdout, "standard output").unwrap();
        assert!(mech.name.ends_with("(identified)"), "{}", mech.name);
        if json {
            // The JSON report, then the lines about the file written.
            let start = stderr.find('{').unwrap();
            let end = stderr.rfind('}').unwrap();
            let v: serde_json::Value = serde_json::from_str(&stderr[start..=end]).unwrap();
            assert!(v["base"].is_array(), "{stderr}");
        } else {
            assert!(stderr.contains("base parameters"), "{stderr}");
        }
    }
    let out = crate::binary::prsviz(&[
        "excite",
        "--harmonics",
        "1",
        "--duration",
        "4",
        "--out",
        "-",
    ]);
    let (stdout, stderr) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    );
    assert!(out.status.success(), "{stderr}");
    TrajectoryFile::from_toml_str(&stdout, "standard output").unwrap();
    assert!(stderr.contains("predicted standard deviations"), "{stderr}");
    let err = fails(&[
        "replay",
        "--data",
        data,
        "--out",
        "-",
        "--trajectory-out",
        "-",
    ]);
    assert!(
        err.contains("--out - and --trajectory-out - would both write to standard output"),
        "{err}"
    );
    let err = fails(&["excite", "--json", "--out", "-"]);
    assert!(err.contains("--json and --out -"), "{err}");
}
