//! The simulation checked against what it must reproduce: the reference it was driven by, the
//! energy it must keep, closed forms, and the joint-space mass matrix.

use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::model::kinematics::LegLimit;
use crate::model::mechanism::Body;
use crate::model::vibration::natural_modes;
use crate::model::{AnalysisOptions, StaticAnalysis};
use crate::trajectory::{self, Trajectory};

fn paper() -> Mechanism {
    Mechanism::paper()
}

fn home(mech: &Mechanism) -> Pose {
    Pose::new(0.0, 0.0, mech.geometry.home_z_m)
}

/// Slider PD holding `pose`, the same gains on every leg.
fn hold_pd_actuation(
    pose: Pose,
    kp: f64,
    kd: f64,
    ff: Feedforward,
    steps: Vec<SetpointStep>,
) -> Actuation {
    Actuation {
        reference: Reference::Hold(pose),
        control: Control::Pd {
            gains: PdGains {
                kp_n_per_m: [kp; 3],
                kd_ns_per_m: [kd; 3],
            },
            feedforward: ff,
            steps,
        },
    }
}

fn hold_pd(
    mech: &Mechanism,
    pose: Pose,
    kp: f64,
    kd: f64,
    ff: Feedforward,
    steps: Vec<SetpointStep>,
) -> Simulator {
    let actuation = hold_pd_actuation(pose, kp, kd, ff, steps);
    Simulator::from_reference(mech.clone(), actuation, None, SimulationOptions::default()).unwrap()
}

fn open_loop(traj: &crate::trajectory::TrajectoryFile) -> Actuation {
    Actuation {
        reference: Reference::Trajectory(Box::new(traj.clone())),
        control: Control::OpenLoop,
    }
}

/// The round trip inverse → forward over the whole of `paper-eq23`, interval by interval: from
/// the trajectory's state at every sample t_k (every 10 ms), τ(t) of the inverse dynamics
/// integrated forward to t_(k+1) lands on the trajectory again. The bound is 1e-6 m; the
/// integrator's 1e-10 tolerance gives the rounding of h (6e-17 m measured), so the test holds it
/// to 1e-12 m. Every
/// sample's applied force is also the inverse dynamics of the simulated motion.
#[test]
fn open_loop_round_trip_interval_by_interval() {
    let mech = paper();
    let traj = trajectory::resolve("paper-eq23").unwrap();
    let times = traj.sample_times(301);
    let mut worst = 0.0f64;
    for w in times.windows(2) {
        let r = traj.sample(w[0]);
        let initial = State {
            pose: r.pose,
            q_dot: r.q_dot,
        };
        let mut sim = Simulator::new(
            mech.clone(),
            open_loop(&traj),
            initial,
            None,
            Default::default(),
        )
        .unwrap()
        .starting_at(w[0]);
        sim.advance_to(w[1]).unwrap();
        let s = sim.sample().unwrap();
        worst = worst.max(s.tracking_error_m().amax());
        let d = crate::model::inverse_dynamics(&mech, s.pose, &s.q_dot, &s.q_ddot, None).unwrap();
        assert!(
            (d.forces_n - s.forces_n).amax() <= 1e-10 * s.forces_n.amax(),
            "t = {}",
            w[1]
        );
    }
    eprintln!("interval by interval: max |h − h_ref| = {worst:e} m");
    assert!(worst <= 1e-12, "max |h − h_ref| = {worst:e} m");
}

/// The largest growth rate of the open-loop motion about the reference at t: the real part of
/// the eigenvalues of the right-hand side's Jacobian (by central differences) at the reference
/// state, with τ(t) held.
fn open_loop_growth_rate(
    mech: &Mechanism,
    traj: &crate::trajectory::TrajectoryFile,
    t: f64,
) -> f64 {
    let r = traj.sample(t);
    let sim = Simulator::new(
        mech.clone(),
        open_loop(traj),
        State {
            pose: r.pose,
            q_dot: r.q_dot,
        },
        None,
        Default::default(),
    )
    .unwrap()
    .starting_at(t);
    let ctx = sim.context();
    let f = |y: &[f64; 6]| -> [f64; 6] {
        let s = State {
            pose: Pose::new(y[0], y[1], y[2]),
            q_dot: Vector3::new(y[3], y[4], y[5]),
        };
        let e = ctx.evaluate(t, &s, false).unwrap();
        [y[3], y[4], y[5], e.q_ddot.x, e.q_ddot.y, e.q_ddot.z]
    };
    let y0 = [
        r.pose.alpha_rad,
        r.pose.beta_rad,
        r.pose.z_m,
        r.q_dot.x,
        r.q_dot.y,
        r.q_dot.z,
    ];
    let mut jac = nalgebra::Matrix6::<f64>::zeros();
    for c in 0..6 {
        let h = 1e-7;
        let (mut up, mut down) = (y0, y0);
        up[c] += h;
        down[c] -= h;
        let (fu, fd) = (f(&up), f(&down));
        for row in 0..6 {
            jac[(row, c)] = (fu[row] - fd[row]) / (2.0 * h);
        }
    }
    jac.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::MIN, f64::max)
}

/// Integrated from its initial state alone, the open-loop motion of `paper-eq23` is unstable:
/// with its forces held, the platform is a saddle (eigenvalues ±15.7/s at the start), so
/// rounding at 1e-16 grows by e^(λt). The simulated motion stays within 1e-6 m of the trajectory
/// until about 1.6 s, and its error grows at the rate the linearisation predicts: the departure
/// is the mechanism's, not the integrator's.
#[test]
fn open_loop_from_the_start_departs_at_the_linearised_rate() {
    let mech = paper();
    let traj = trajectory::resolve("paper-eq23").unwrap();
    let mut sim =
        Simulator::from_reference(mech.clone(), open_loop(&traj), None, Default::default())
            .unwrap();
    let (samples, stop) = sim.run(3.0, 301);
    // It ends at a singularity well before 3 s, keeping what came before: J singular or
    // unbounded (which, depends on rounding), met in a bounded number of steps (the edge of a
    // leg's reach once took 1.9 million evaluations to end in a step-size underflow).
    let stop = stop.expect("the open-loop motion must leave the trajectory");
    assert!(stop.t_secs().unwrap() > 1.8, "{stop}");
    assert!(
        matches!(
            stop,
            SimulationError::Singular { .. } | SimulationError::ReachEdge { .. }
        ),
        "{stop}"
    );
    assert!(sim.work().0 < 100_000, "{:?}", sim.work());
    let error_at = |t: f64| {
        samples
            .iter()
            .find(|s| (s.t_secs - t).abs() < 1e-9)
            .unwrap()
            .tracking_error_m()
            .amax()
    };
    for s in samples.iter().filter(|s| s.t_secs <= 1.5) {
        assert!(s.tracking_error_m().amax() <= 1e-6, "t = {}", s.t_secs);
    }
    let measured = (error_at(1.4) / error_at(0.6)).ln() / 0.8;
    let predicted = open_loop_growth_rate(&mech, &traj, 1.0);
    eprintln!(
        "open loop: growth {measured}/s against {predicted}/s; start {}/s; stopped: {stop}",
        open_loop_growth_rate(&mech, &traj, 0.0)
    );
    assert!(
        (measured - predicted).abs() <= 0.05 * predicted,
        "measured {measured}/s, linearised {predicted}/s"
    );
}

/// τ = 0 and g = 0: T is conserved (no potential). Over 10 s the relative drift stays below 1e-8.
#[test]
fn free_motion_conserves_energy() {
    let mut mech = paper();
    mech.gravity_mps2 = Vector3::zeros();
    let initial = State {
        pose: home(&mech),
        q_dot: Vector3::new(0.012, -0.009, 0.0004),
    };
    let actuation = Actuation {
        reference: Reference::Hold(home(&mech)),
        control: Control::Zero,
    };
    let mut sim =
        Simulator::new(mech, actuation, initial, None, SimulationOptions::default()).unwrap();
    let (samples, stop) = sim.run(10.0, 101);
    assert!(stop.is_none(), "{stop:?}");
    let e0 = samples[0].energy_j;
    assert!(e0 > 0.0);
    let drift = samples
        .iter()
        .map(|s| ((s.energy_j - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!("relative energy drift over 10 s: {drift:e}");
    assert!(drift <= 1e-8, "relative energy drift {drift:e}");
    // It did move: the tilt changed by far more than the tolerance.
    let last = samples.last().unwrap();
    assert!(last.pose.alpha_rad.abs() > 0.05, "{:?}", last.pose);
}

/// With τ = 0 under gravity at zero tilt the whole mechanism falls freely (vertical rails: every
/// body moves with ż), so the sliders reach the rail's lower end at t = sqrt(2 Δh / g); the run
/// stops there, names the leg and the reason, and keeps what came before.
#[test]
fn free_fall_stops_at_the_rail_end_naming_the_leg() {
    let mech = paper();
    let h0 = Kinematics::at(&mech, home(&mech))
        .unwrap()
        .slider_heights_m()
        .x;
    let drop = h0 - mech.geometry.rail_min_m.unwrap();
    let expected = (2.0 * drop / 9.81).sqrt();
    let actuation = Actuation {
        reference: Reference::Hold(home(&mech)),
        control: Control::Zero,
    };
    let mut sim =
        Simulator::from_reference(mech, actuation, None, SimulationOptions::default()).unwrap();
    let (samples, stop) = sim.run(0.2, 201);
    let stop = stop.expect("the fall must stop at the rail's end");
    let t = stop.t_secs().unwrap();
    assert!(
        (t - expected).abs() < 1e-6,
        "stopped at {t}, expected {expected}"
    );
    match &stop {
        SimulationError::LeftWorkspace { error, .. } => {
            let (leg, limit) = error.first_leg().unwrap();
            assert_eq!(leg, 1);
            assert!(matches!(limit, LegLimit::BelowRail { .. }), "{limit:?}");
        }
        other => panic!("{other}"),
    }
    let msg = stop.to_string();
    assert!(msg.contains("leg 1") && msg.contains("lower end"), "{msg}");
    // Samples every millisecond up to the crossing.
    assert_eq!(samples.len(), (expected / 0.001).floor() as usize + 1);
    assert!((samples.last().unwrap().t_secs - 0.088).abs() < 1e-12);
}

/// PD with the reference's inverse dynamics as feedforward: the model is exact, so the feedback
/// has nothing to correct and the error stays at the integrator's level.
#[test]
fn pd_with_reference_feedforward_tracks_exactly() {
    let mech = paper();
    let traj = trajectory::resolve("tilt-circle").unwrap();
    let actuation = Actuation {
        reference: Reference::Trajectory(Box::new(traj.clone())),
        control: Control::Pd {
            gains: PdGains {
                kp_n_per_m: [2.0e3; 3],
                kd_ns_per_m: [20.0; 3],
            },
            feedforward: Feedforward::Reference,
            steps: Vec::new(),
        },
    };
    let mut sim =
        Simulator::from_reference(mech, actuation, None, SimulationOptions::default()).unwrap();
    // A quarter of the circle (1 s of 8) keeps the debug-build test short.
    let (samples, stop) = sim.run(1.0, 101);
    assert!(stop.is_none(), "{stop:?}");
    let worst = samples
        .iter()
        .map(|s| s.tracking_error_m().amax())
        .fold(0.0, f64::max);
    assert!(worst <= 1e-9, "{worst:e}");
}

/// A step on one slider's set-point: just after it, every slider accelerates as
/// ḧ = M_g⁻¹ τ (velocities are zero, gravity is balanced by the feedforward), so the other legs'
/// early response over the stepped leg's is (M_g⁻¹)_ji / (M_g⁻¹)_ii: the coupling seen in time.
/// (Without damping, so that no velocity term enters.) With damping the stepped leg settles at its new set-point and the others come back.
#[test]
fn setpoint_step_disturbs_the_other_legs_as_m_g_says() {
    let mech = paper();
    let pose = Pose::new(
        6f64.to_radians(),
        -4f64.to_radians(),
        mech.geometry.home_z_m,
    );
    let delta = 1e-3;
    let step = SetpointStep {
        leg: 0,
        delta_m: delta,
        at_secs: 0.01,
        rise_secs: 0.0,
    };
    let mut sim = hold_pd(&mech, pose, 4.0e3, 0.0, Feedforward::Reference, vec![step]);
    let a = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).unwrap();
    let inv = a.joint_mass.try_inverse().unwrap();
    // 20 µs after the step h moves as ½ ḧ t² to a part in a thousand.
    sim.advance_to(0.01 + 2e-5).unwrap();
    let s = sim.sample().unwrap();
    let h0 = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default())
        .unwrap()
        .kinematics
        .slider_heights_m();
    let d = s.heights_m - h0;
    for j in 1..3 {
        let ratio = d[j] / d[0];
        let expected = inv[(j, 0)] / inv[(0, 0)];
        assert!(
            (ratio - expected).abs() <= 2e-3 * expected.abs(),
            "leg {}: {ratio} vs {expected}",
            j + 1
        );
    }
    let mut sim = hold_pd(&mech, pose, 4.0e3, 40.0, Feedforward::Reference, vec![step]);
    sim.advance_to(1.0).unwrap();
    let s = sim.sample().unwrap();
    let d = s.heights_m - h0;
    assert!((d[0] - delta).abs() < 1e-6 * delta.max(1.0), "{d}");
    assert!(d[1].abs() < 1e-6 && d[2].abs() < 1e-6, "{d}");
    assert!((s.reference_heights_m[0] - h0[0] - delta).abs() < 1e-15);
}

/// Springs on the sliders (PD with K_d = 0, no feedforward, g = 0): a small displacement along
/// mode k oscillates at ω_k of det(K − ω² M_g) = 0, measured from the simulated zero crossings.
#[test]
fn springs_oscillate_at_the_natural_frequencies() {
    let mut mech = paper();
    mech.gravity_mps2 = Vector3::zeros();
    let pose = Pose::new(5f64.to_radians(), 3f64.to_radians(), mech.geometry.home_z_m);
    let k = 1.0e4;
    let a = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).unwrap();
    let modes = natural_modes(&a.joint_mass, [k; 3]).unwrap();
    for mode in 0..3 {
        let shape = modes.shapes.column(mode).into_owned();
        // Displace the sliders by 1 µm along the mode: q0 = q0* + J⁻¹ δh to first order, then
        // the exact pose from the forward kinematics.
        let h = a.kinematics.slider_heights_m() + shape * 1e-6;
        let start = crate::model::forward_kinematics(&mech, &h, &Default::default()).unwrap();
        let actuation = Actuation {
            reference: Reference::Hold(pose),
            control: Control::Pd {
                gains: PdGains {
                    kp_n_per_m: [k; 3],
                    kd_ns_per_m: [0.0; 3],
                },
                feedforward: Feedforward::None,
                steps: Vec::new(),
            },
        };
        let initial = State {
            pose: start.pose,
            q_dot: Vector3::zeros(),
        };
        let mut sim = Simulator::new(
            mech.clone(),
            actuation,
            initial,
            None,
            SimulationOptions::default(),
        )
        .unwrap();
        let period = std::f64::consts::TAU / modes.omega_rad_s[mode];
        // 150 samples a period: linear interpolation of a zero crossing is then exact to
        // about 1e-7 of the period (the curvature vanishes there).
        let n = 451;
        let (samples, stop) = sim.run(3.0 * period, n);
        assert!(stop.is_none());
        // Zero crossings of the projection on the mode, interpolated linearly.
        let proj: Vec<(f64, f64)> = samples
            .iter()
            .map(|s| {
                (
                    s.t_secs,
                    (s.heights_m - a.kinematics.slider_heights_m()).dot(&shape),
                )
            })
            .collect();
        let crossings: Vec<f64> = proj
            .windows(2)
            .filter(|w| w[0].1.signum() != w[1].1.signum())
            .map(|w| w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1))
            .collect();
        assert!(crossings.len() >= 5, "{}", crossings.len());
        let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let measured = std::f64::consts::PI / half;
        let w = modes.omega_rad_s[mode];
        assert!(
            (measured - w).abs() <= 1e-5 * w,
            "mode {mode}: {measured} vs {w}"
        );
    }
}

/// A design whose only mass is on the sliders has M_g = m_b I, so ω_i = sqrt(k_i / m_b).
#[test]
fn diagonal_joint_mass_gives_the_closed_form_frequencies() {
    let paper = paper();
    let massless = Body {
        mass_kg: 0.0,
        inertia_kgm2: Matrix3::zeros(),
    };
    let mb = 0.25;
    let mech = Mechanism::new(
        "sliders only",
        paper.geometry.clone(),
        massless.clone(),
        massless,
        mb,
        Vector3::zeros(),
    );
    let pose = Pose::new(0.1, -0.05, mech.geometry.home_z_m);
    let a = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).unwrap();
    let off = (0..3)
        .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| a.joint_mass[(i, j)].abs())
        .fold(0.0, f64::max);
    assert!(off <= 1e-14, "M_g off-diagonal {off:e}");
    let k = [1.0e4, 4.0e4, 9.0e4];
    let modes = natural_modes(&a.joint_mass, k).unwrap();
    for (i, w) in modes.omega_rad_s.iter().enumerate() {
        let expected = (k[i] / mb).sqrt();
        assert!(
            (w - expected).abs() <= 1e-12 * expected,
            "{w} vs {expected}"
        );
        // Mode i moves slider i alone.
        let shape = modes.shape(i);
        assert!(
            (shape[i] - 1.0).abs() < 1e-12
                && shape.iter().map(|x| x.abs()).sum::<f64>() < 1.0 + 1e-9
        );
    }
}

/// The paper's mechanism without gravity, its sliders with friction `f`, moving in pure heave
/// at v0 from home under τ = 0: by symmetry it stays in heave, a mass M_zz under
/// −3 (F_c tanh(ż / v_s) + b ż).
fn heave_with_friction(f: crate::model::SliderFriction, v0: f64) -> (Mechanism, Simulator) {
    let mut mech = paper();
    mech.gravity_mps2 = Vector3::zeros();
    mech.slider_friction = f;
    let initial = State {
        pose: home(&mech),
        q_dot: Vector3::new(0.0, 0.0, v0),
    };
    let actuation = Actuation {
        reference: Reference::Hold(home(&mech)),
        control: Control::Zero,
    };
    let sim = Simulator::new(
        mech.clone(),
        actuation,
        initial,
        None,
        SimulationOptions::default(),
    )
    .unwrap();
    (mech, sim)
}

/// Viscous friction alone: ż = v0 e^(−3bt/M_zz), z − z0 = v0 M_zz (1 − e^(−3bt/M_zz)) / (3b),
/// the closed form, to 1e-9 of the travel.
#[test]
fn viscous_slider_friction_decays_heave_as_the_closed_form() {
    let f = crate::model::SliderFriction {
        viscous_n_s_per_m: 0.8,
        ..Default::default()
    };
    let v0 = 0.05;
    let (mech, mut sim) = heave_with_friction(f, v0);
    let m_zz =
        crate::model::dynamics::mass_matrix(&mech, &Kinematics::at(&mech, home(&mech)).unwrap())
            [(2, 2)];
    let (samples, stop) = sim.run(0.2, 21);
    assert!(stop.is_none(), "{stop:?}");
    let z0 = mech.geometry.home_z_m;
    let rate = 3.0 * 0.8 / m_zz;
    for s in &samples {
        let expected = v0 / rate * (1.0 - (-rate * s.t_secs).exp());
        let travel = s.pose.z_m - z0;
        assert!(
            (travel - expected).abs() <= 1e-9 * v0 / rate,
            "t = {}: {travel} against {expected}",
            s.t_secs
        );
        assert!(s.pose.alpha_rad.abs() < 1e-12 && s.pose.beta_rad.abs() < 1e-12);
    }
}

/// Coulomb friction alone (smoothed over 1e-6 m/s): the heave decelerates at 3 F_c / M_zz and
/// stops after v0² M_zz / (6 F_c), to 1e-6 of it (sharp friction's closed form; the smoothing's
/// share is of order M_zz v_s² / F_c).
#[test]
fn coulomb_slider_friction_stops_heave_as_the_closed_form() {
    let f = crate::model::SliderFriction {
        coulomb_n: 0.05,
        smoothing_mps: 1e-6,
        ..Default::default()
    };
    let v0 = 0.05;
    let (mech, mut sim) = heave_with_friction(f, v0);
    let m_zz =
        crate::model::dynamics::mass_matrix(&mech, &Kinematics::at(&mech, home(&mech)).unwrap())
            [(2, 2)];
    let t_stop = m_zz * v0 / (3.0 * 0.05);
    let travel = v0 * v0 * m_zz / (6.0 * 0.05);
    let (samples, stop) = sim.run(2.0 * t_stop, 41);
    assert!(stop.is_none(), "{stop:?}");
    let z0 = mech.geometry.home_z_m;
    // Halfway the speed is v0/2 exactly.
    let mid = &samples[10];
    assert!((mid.q_dot.z - (v0 - 3.0 * 0.05 / m_zz * mid.t_secs)).abs() <= 1e-6 * v0);
    let end = samples.last().unwrap();
    assert!(
        ((end.pose.z_m - z0) - travel).abs() <= 1e-6 * travel,
        "stopped after {} m, the closed form {travel}",
        end.pose.z_m - z0
    );
    assert!(end.q_dot.z.abs() < 1e-6);
}

/// With friction the energy lost is the work friction did: T + V at the end less at the start
/// equals ∫ ḣ·(τ + f) dt (actuator and friction power, Simpson's rule over 4001 samples of the
/// 0.1 s transient with Richardson's extrapolation), to 1e-7 of the energy moved. (The smoothing is 5 mm/s here so that the friction force is smooth
/// on the samples' scale.)
#[test]
fn friction_dissipates_the_energy_it_does_work_on() {
    let mut mech = paper();
    mech.slider_friction = crate::model::SliderFriction {
        coulomb_n: 0.05,
        viscous_n_s_per_m: 0.5,
        smoothing_mps: 5e-3,
    };
    let f = mech.slider_friction;
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let step = SetpointStep {
        leg: 0,
        delta_m: 1e-3,
        at_secs: 0.0,
        rise_secs: 0.0,
    };
    let actuation = hold_pd_actuation(pose, 2000.0, 4.0, Feedforward::Reference, vec![step]);
    let rest = State {
        pose,
        q_dot: Vector3::zeros(),
    };
    let mut sim =
        Simulator::new(mech, actuation, rest, None, SimulationOptions::default()).unwrap();
    let n = 4001;
    let (samples, stop) = sim.run(0.1, n);
    assert!(stop.is_none(), "{stop:?}");
    let power = |s: &SimulationSample| s.rates_mps.dot(&(s.forces_n + f.forces_n(&s.rates_mps)));
    let dissipated = |s: &SimulationSample| s.rates_mps.dot(&f.forces_n(&s.rates_mps));
    // Simpson's rule on every sample and on every other one, extrapolated (Richardson: its
    // error is O(h⁴), so S_h + (S_h − S_2h) / 15 leaves O(h⁶)). Over 0.2 s, Simpson alone
    // missed by 1.5e-5 at 2001 samples and 1.3e-6 at 4001: the rule's error, not the model's.
    let simpson = |g: &dyn Fn(&SimulationSample) -> f64, stride: usize| {
        let h = samples[stride].t_secs - samples[0].t_secs;
        (0..n - 1)
            .step_by(2 * stride)
            .map(|k| {
                h / 3.0
                    * (g(&samples[k]) + 4.0 * g(&samples[k + stride]) + g(&samples[k + 2 * stride]))
            })
            .sum::<f64>()
    };
    let extrapolated = |g: &dyn Fn(&SimulationSample) -> f64| {
        let (fine, coarse) = (simpson(g, 1), simpson(g, 2));
        fine + (fine - coarse) / 15.0
    };
    let simpson = |g: &dyn Fn(&SimulationSample) -> f64| extrapolated(g);
    let work = simpson(&power);
    let lost = simpson(&dissipated);
    let change = samples[n - 1].energy_j - samples[0].energy_j;
    assert!(lost < -1e-6, "friction did {lost} J");
    assert!(
        (change - work).abs() <= 1e-7 * work.abs().max(lost.abs()),
        "ΔE {change} J against the work {work} J (friction's {lost} J)"
    );
}

/// A set-point move over a rise time: the reference follows the minimum-jerk profile (half
/// way at half the rise time, its rate 15/8 S/T there), and the move is complete after it.
#[test]
fn a_set_point_move_follows_the_minimum_jerk_profile() {
    let mech = Mechanism::paper();
    let pose = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let (delta, at, rise) = (1e-3, 0.01, 0.02);
    let actuation = Actuation {
        reference: Reference::Hold(pose),
        control: Control::Pd {
            gains: PdGains {
                kp_n_per_m: [2000.0; 3],
                kd_ns_per_m: [4.0; 3],
            },
            feedforward: Feedforward::Reference,
            steps: vec![SetpointStep {
                leg: 1,
                delta_m: delta,
                at_secs: at,
                rise_secs: rise,
            }],
        },
    };
    let mut sim =
        Simulator::from_reference(mech.clone(), actuation, None, SimulationOptions::default())
            .unwrap();
    let h0 = sim.sample().unwrap().reference_heights_m;
    sim.advance_to(at + rise / 2.0).unwrap();
    let mid = sim.sample().unwrap();
    assert!((mid.reference_heights_m[1] - h0[1] - delta / 2.0).abs() <= 1e-15);
    assert!((mid.reference_rates_mps[1] - 15.0 / 8.0 * delta / rise).abs() <= 1e-12);
    assert!(sim.is_moving());
    sim.advance_to(at + rise + 1e-3).unwrap();
    let after = sim.sample().unwrap();
    assert!(!sim.is_moving());
    assert!((after.reference_heights_m[1] - h0[1] - delta).abs() <= 1e-15);
    assert_eq!(after.reference_rates_mps[1], 0.0);
}

/// A move begun at one sample time that ends a rounding error after another sample (as the
/// window's 1 ms samples meet a 20 ms move begun at 0.068 s: 0.068 + 0.02 is a rounding error
/// past 88 × 0.001), or before it (begun at 0.121 s: 0.141 is then reached as 0.121 + 0.02
/// and the sample asked for lies 1e-17 s on), is complete there: no interval of 1e-17 s is
/// integrated (that was a step-size underflow).
#[test]
fn a_move_ending_a_rounding_error_after_a_sample_is_complete_there() {
    let mech = Mechanism::paper();
    let pose = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let dt = 1e-3;
    for start in [68, 121] {
        let mut sim = hold_pd(&mech, pose, 2.0e3, 4.0, Feedforward::Reference, Vec::new());
        for k in 0..=start {
            sim.advance_to(k as f64 * dt).unwrap();
        }
        sim.move_now(0, 1e-3, 0.02);
        for k in start + 1..=start + 40 {
            sim.advance_to(k as f64 * dt).unwrap();
        }
        assert!(!sim.is_moving());
    }
}

/// A run read off the dense output against the same run stopped at every sample and against
/// one a thousand times tighter (rtol 1e-13, atol 1e-15), for PD tracking a trajectory with a
/// step and a held pose with a step and a move: the dense run's poses within 1e-12 (rad, m)
/// of the tight run's and its rates within 1e-9 (rad/s, m/s), the end included (ode_solvers
/// extrapolates a dense end point that falls on the grid: 9e-6 m off before the run was kept
/// off it). Measured: 7e-14 and 2.3e-13 for the poses, 7.6e-11 and 2.2e-10 for the rates,
/// twenty times the errors of stopping at each sample (its steps are then shorter), and far
/// below anything the tools read.
#[test]
fn dense_samples_are_the_samples_of_stopping_at_each() {
    let mech = paper();
    let gains = PdGains {
        kp_n_per_m: [2.0e3; 3],
        kd_ns_per_m: [20.0; 3],
    };
    let traj = trajectory::resolve("tilt-circle").unwrap();
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let runs = [
        Actuation {
            reference: Reference::Trajectory(Box::new(traj)),
            control: Control::Pd {
                gains,
                feedforward: Feedforward::Reference,
                steps: vec!["2=0.5mm@0.013".parse().unwrap()],
            },
        },
        Actuation {
            reference: Reference::Hold(home),
            control: Control::Pd {
                gains,
                feedforward: Feedforward::Reference,
                steps: vec![
                    "1=1mm@0.01".parse().unwrap(),
                    "3=-1mm@0.0205~17ms".parse().unwrap(),
                ],
            },
        },
    ];
    for actuation in runs {
        let sim =
            Simulator::from_reference(mech.clone(), actuation, None, SimulationOptions::default())
                .unwrap();
        let (dense, stop) = sim.clone().run(0.1, 41);
        assert!(stop.is_none(), "{stop:?}");
        // Stopping at each sample, at the default tolerance and at a thousand times tighter.
        let mut each = sim.clone();
        let mut exact = sim.clone();
        exact.options.relative_tolerance = 1e-13;
        exact.options.absolute_tolerance = 1e-15;
        let (mut worst_dense, mut worst_each) = ([0.0f64; 2], [0.0f64; 2]);
        for s in &dense {
            each.advance_to(s.t_secs).unwrap();
            exact.advance_to(s.t_secs).unwrap();
            let (e, x) = (each.sample().unwrap(), exact.sample().unwrap());
            let off = |a: &SimulationSample| {
                [
                    (a.pose.to_vector() - x.pose.to_vector()).amax(),
                    (a.q_dot - x.q_dot).amax(),
                ]
            };
            for (w, v) in [(&mut worst_dense, off(s)), (&mut worst_each, off(&e))] {
                w[0] = w[0].max(v[0]);
                w[1] = w[1].max(v[1]);
            }
        }
        assert!(
            worst_dense[0] <= 1e-12 && worst_dense[1] <= 1e-9,
            "dense {worst_dense:?}, stopping at each {worst_each:?}"
        );
        assert_eq!(dense.len(), 41);
    }
}

/// A free tilt that carries a leg to the edge of its reach (its link turning perpendicular to
/// its rail, where J is unbounded) stops there with that reason, at once, not after the
/// integrator's steps have shrunk to nothing; the link is then within the option's 0.06°.
#[test]
fn the_edge_of_a_legs_reach_stops_the_run() {
    let mut mech = paper();
    mech.gravity_mps2 = Vector3::zeros();
    let start = State {
        pose: home(&mech),
        q_dot: Vector3::new(3.0, 0.0, 0.0),
    };
    let actuation = Actuation {
        reference: Reference::Hold(home(&mech)),
        control: Control::Zero,
    };
    let mut sim = Simulator::new(
        mech.clone(),
        actuation,
        start,
        None,
        SimulationOptions::default(),
    )
    .unwrap();
    let (samples, stop) = sim.run(1.0, 101);
    let stop = stop.expect("the tilt must reach a leg's edge");
    eprintln!("{stop}; {:?}", sim.work());
    let SimulationError::ReachEdge {
        t_secs,
        leg,
        angle_deg,
    } = stop
    else {
        panic!("{stop}")
    };
    assert!((89.9..90.0).contains(&angle_deg), "{angle_deg}");
    assert!(samples.last().unwrap().t_secs < t_secs);
    // Where it stopped, the link is within the option of perpendicular, and it was not at the
    // last sample.
    let cos = |pose: Pose| {
        let kin = Kinematics::at(&mech, pose).unwrap();
        (kin.legs[leg - 1].inverse_link_along_rail * mech.geometry.link_length_m)
            .recip()
            .abs()
    };
    assert!(cos(samples.last().unwrap().pose) > 1e-3);
    assert!(sim.work().0 < 20_000, "{:?}", sim.work());
}

/// How many rows are asked for does not decide whether a run succeeds (issue 38): a held pose
/// under PD whose steps are about 9 ms, over 60 s with at most 2000 steps between rows, would
/// need some 6700 in one span (before the chunks of a second, 2 rows failed so); 2 rows and 13
/// rows both succeed and end in the same
/// state (to the integrator's tolerance), and a run that cannot keep within its steps names
/// the time it could not reach, not the solver's "x".
#[test]
fn the_rows_asked_for_do_not_decide_success() {
    let mech = paper();
    let pose = Pose::new(0.05, 0.0, mech.geometry.home_z_m);
    let run = |rows: usize, max_steps: u32| {
        let actuation = hold_pd_actuation(pose, 2000.0, 4.0, Feedforward::Reference, Vec::new());
        let options = SimulationOptions {
            max_steps_per_sample: max_steps,
            ..Default::default()
        };
        let mut sim = Simulator::from_reference(mech.clone(), actuation, None, options).unwrap();
        sim.run(60.0, rows)
    };
    let (two, stopped) = run(2, 2000);
    assert!(stopped.is_none(), "{stopped:?}");
    let (thirteen, stopped) = run(13, 2000);
    assert!(stopped.is_none(), "{stopped:?}");
    let (a, b) = (two.last().unwrap(), thirteen.last().unwrap());
    assert_eq!((a.t_secs, b.t_secs), (60.0, 60.0));
    assert!(
        (a.heights_m - b.heights_m).amax() < 1e-12,
        "{} vs {}",
        a.heights_m,
        b.heights_m
    );
    // Too few steps for even a second: refused in the model's words.
    let (_, stopped) = run(2, 20);
    let message = stopped.unwrap().to_string();
    assert!(
        message.contains("it took more than 20 steps without reaching t = 1 s")
            && !message.contains("x ="),
        "{message}"
    );
}
