use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::model::dynamics;
use crate::model::kinematics::Kinematics;

fn gains() -> PdGains {
    PdGains {
        kp_n_per_m: [2000.0; 3],
        kd_ns_per_m: [4.0; 3],
    }
}

fn poses(mech: &Mechanism) -> Vec<Pose> {
    let z0 = mech.geometry.home_z_m;
    vec![
        Pose::new(0.0, 0.0, z0),
        Pose::new(0.157, -0.279, z0),
        Pose::new(0.349, 0.349, z0 + 0.004),
        Pose::new(-0.2, 0.1, z0 - 0.003),
    ]
}

/// K_geo, analytic, against central differences of G(q) − J(q)ᵀ τ with τ held.
#[test]
fn geometric_stiffness_is_the_derivative_of_the_unbalanced_force() {
    for mech in [
        Mechanism::paper(),
        Mechanism::preset("paper-rails-75deg").unwrap(),
    ] {
        for pose in poses(&mech) {
            let kin = Kinematics::at(&mech, pose).unwrap();
            let tau = Vector3::new(0.31, -0.12, 0.44);
            let k = geometric_stiffness(&mech, &kin, &kin.second_order(&mech), &tau);
            let unbalanced = |q: Vector3<f64>| {
                let kin = Kinematics::at(&mech, Pose::from_vector(&q)).unwrap();
                dynamics::gravity_vector(&mech, &kin) - kin.jacobian.tr_mul(&tau)
            };
            let q = pose.to_vector();
            let h = 1e-5;
            let fd = Matrix3::from_fn(|r, c| {
                let mut dq = Vector3::zeros();
                dq[c] = h;
                (unbalanced(q + dq)[r] - unbalanced(q - dq)[r]) / (2.0 * h)
            });
            let scale = fd.amax();
            assert!(
                (k - fd).amax() <= 1e-7 * scale,
                "{} at {pose:?}: analytic {k} finite differences {fd}",
                mech.name
            );
        }
    }
}

/// As S → 0 the simulated crosstalk tends to the linearised loop's, at first order in S: a
/// step ten times smaller parts them ten times less. (Measured at this pose, leg 1 stepped:
/// the smallest entry, leg 2's 8.4 µm linear, is 16.7 µm simulated at 1 mm, 1.089× at 0.1 mm,
/// 1.0088× at 10 µm, 1.00088× at 1 µm; the larger entries part 0.8 % and 1.8 % at 1 mm.)
#[test]
fn the_simulated_crosstalk_tends_to_the_linear_one_as_the_step_shrinks() {
    let mech = Mechanism::paper();
    let settings = CrosstalkSettings::default();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let lin = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let timing = lin.timing(&settings).unwrap();
    let parting = |step: f64| -> [f64; 3] {
        let nl = nonlinear_row(
            &mech,
            &Controller::Pd,
            pose,
            pose,
            &gains(),
            0,
            step,
            0.0,
            timing,
        )
        .unwrap();
        let li = lin.crosstalk(step, &settings).unwrap();
        let li = [li[(0, 0)], li[(0, 1)], li[(0, 2)]];
        std::array::from_fn(|j| nl[j] / li[j] - 1.0)
    };
    let (coarse, fine, finest) = (parting(1e-4), parting(1e-5), parting(1e-6));
    for j in 0..3 {
        assert!(
            finest[j].abs() < 1e-3,
            "at 1 µm the routes part by {finest:?}"
        );
        for (a, b) in [(coarse[j], fine[j]), (fine[j], finest[j])] {
            let order = a / b;
            assert!(
                (8.0..12.5).contains(&order),
                "leg {j}: parting {coarse:?} at 0.1 mm, {fine:?} at 10 µm, {finest:?} at 1 µm: \
                 not first order"
            );
        }
    }
}

/// The linear response's peaks against its own closed form sampled every microsecond: the
/// refined peak is at least every sample's value and within rounding of the densest.
#[test]
fn linear_peaks_are_the_continuous_maxima() {
    let mech = Mechanism::paper();
    let settings = CrosstalkSettings::default();
    let pose = Pose::new(0.349, 0.349, mech.geometry.home_z_m);
    let lin = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let step = 1e-3;
    let x = lin.crosstalk(step, &settings).unwrap();
    let row = [x[(1, 0)], x[(1, 1)], x[(1, 2)]];
    let (duration, _) = lin.timing(&settings).unwrap();
    let mut u = Vector3::zeros();
    u[1] = step;
    // The new equilibrium from the parts: δq_∞ = (Jᵀ K_p J + K_geo)⁻¹ Jᵀ K_p δh_ref.
    let parts = lin.parts.unwrap();
    let kp = Matrix3::from_diagonal(&Vector3::from(gains().kp_n_per_m));
    let dq_inf = parts
        .stiffness
        .lu()
        .solve(&(lin.jacobian.transpose() * kp * u))
        .unwrap();
    let mut x_inf = nalgebra::Vector6::zeros();
    x_inf.fixed_rows_mut::<3>(0).copy_from(&dq_inf);
    let mut dense = [0.0f64; 3];
    let n = (duration * 1e6) as usize;
    let phi = (lin.state_matrix * 1e-6).exp();
    let mut d = -x_inf;
    for _ in 0..=n {
        let x = x_inf + d;
        let e = lin.jacobian * x.fixed_rows::<3>(0).into_owned() - u;
        dense[0] = dense[0].max(e[0].abs());
        dense[2] = dense[2].max(e[2].abs());
        dense[1] = dense[1].max(e[1] * step.signum());
        d = phi * d;
    }
    // Samples 1 µs apart miss a peak by at most ½ ω² (0.5 µs)² of it (ω the fastest
    // oscillation): the refined peak may exceed theirs by that, never fall below.
    let resolution = 0.5 * (lin.fastest_oscillation_rad_s() * 0.5e-6).powi(2);
    for j in 0..3 {
        assert!(
            row[j] >= dense[j] - 1e-15 && row[j] - dense[j] <= 2.0 * resolution * row[j].abs(),
            "leg {j}: refined {} dense {}",
            row[j],
            dense[j]
        );
    }
    assert!(row[0] > 1e-6 && row[2] > 1e-6, "{row:?}");
}

/// The simulated peaks are the integrator's continuous maxima: the same whether the run is
/// sampled at the loop's spacing or eight times closer (each refined between its samples).
#[test]
fn simulated_peaks_are_found_between_samples() {
    let mech = Mechanism::paper();
    let settings = CrosstalkSettings::default();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let lin = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let (duration, dt) = lin.timing(&settings).unwrap();
    let row = nonlinear_row(
        &mech,
        &Controller::Pd,
        pose,
        pose,
        &gains(),
        0,
        1e-3,
        0.0,
        (duration, dt),
    )
    .unwrap();
    let fine = nonlinear_row(
        &mech,
        &Controller::Pd,
        pose,
        pose,
        &gains(),
        0,
        1e-3,
        0.0,
        (duration, dt / 8.0),
    )
    .unwrap();
    for j in 0..3 {
        assert!(
            (row[j] - fine[j]).abs() <= 1e-9 * row[j].abs().max(1e-9),
            "leg {j}: {} against {}",
            row[j],
            fine[j]
        );
    }
}

/// At the paper's home the three-fold symmetry makes legs 2 and 3 equally disturbed by leg 1,
/// and every row a rotation of the first.
#[test]
fn the_home_pose_is_symmetric() {
    let mech = Mechanism::paper();
    let report = CrosstalkReport::at(
        &mech,
        Pose::new(0.0, 0.0, mech.geometry.home_z_m),
        &Controller::Pd,
        &gains(),
        1e-3,
        &CrosstalkSettings::default(),
    )
    .unwrap();
    for x in [report.linear_m, report.nonlinear_m] {
        let off = x[0][1];
        assert!(off > 1e-6, "{x:?}");
        for (i, row) in x.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let expected = if i == j { x[0][0] } else { off };
                assert!((v - expected).abs() <= 1e-6 * off, "{x:?}");
            }
        }
    }
    for i in 0..3 {
        assert!((report.kappa[i][i] - 1.0).abs() < 1e-15);
    }
}

#[test]
fn bad_steps_and_unstable_loops_are_refused() {
    let mech = Mechanism::paper();
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let s = CrosstalkSettings::default();
    for step in [0.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            CrosstalkReport::at(&mech, home, &Controller::Pd, &gains(), step, &s),
            Err(CrosstalkError::Step { .. })
        ));
    }
    let undamped = PdGains {
        kp_n_per_m: [2000.0; 3],
        kd_ns_per_m: [0.0; 3],
    };
    let err = CrosstalkReport::at(&mech, home, &Controller::Pd, &undamped, 1e-3, &s).unwrap_err();
    assert!(
        matches!(
            err,
            CrosstalkError::Unstable { .. } | CrosstalkError::TooSlow { .. }
        ),
        "{err}"
    );
}

/// The mechanism with its platform (the payload, what a controller's model most often gets
/// wrong) `factor` times as heavy, inertia included.
fn payload_scaled(mech: &Mechanism, factor: f64) -> Mechanism {
    let mut m = mech.clone();
    m.name = format!("{} with the platform ×{factor}", mech.name);
    m.platform.mass_kg *= factor;
    m.platform.inertia_kgm2 *= factor;
    m
}

/// The numerical linearisation of the PD loop (central differences of the forward dynamics)
/// against the analytic one: A and B agree to 1e-6 of their largest entries.
#[test]
fn the_numerical_linearisation_is_the_analytic_one() {
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let pose = Pose::new(0.12, -0.2, mech.geometry.home_z_m + 0.002);
    let analytic = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let actuation = Actuation {
        reference: Reference::Hold(pose),
        control: Controller::Pd.control(pose, &gains(), Vec::new()).unwrap(),
    };
    let numeric = linearise(&mech, &actuation, pose).unwrap();
    let a = (numeric.state_matrix - analytic.state_matrix).amax();
    let b = (numeric.input_matrix - analytic.input_matrix).amax();
    assert!(a <= 1e-6 * analytic.state_matrix.amax(), "A parts by {a}");
    assert!(b <= 1e-6 * analytic.input_matrix.amax(), "B parts by {b}");
}

/// Computed torque with the exact model: no crosstalk (the integrator's tolerance), and each
/// stepped leg overshoots as a lone second-order loop, S·exp(−πζ/√(1−ζ²)) with
/// ζ = K_d / (2 √(K_p M_g,ii)).
#[test]
fn computed_torque_with_the_exact_model_leaves_no_crosstalk() {
    let mech = Mechanism::paper();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let controller = Controller::ComputedTorque {
        model: Box::new(mech.clone()),
    };
    let step = 1e-3;
    let r = CrosstalkReport::at(
        &mech,
        pose,
        &controller,
        &gains(),
        step,
        &CrosstalkSettings::default(),
    )
    .unwrap();
    let m_g = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default())
        .unwrap()
        .joint_mass;
    for i in 0..3 {
        let zeta = gains().kd_ns_per_m[i] / (2.0 * (gains().kp_n_per_m[i] * m_g[(i, i)]).sqrt());
        let overshoot = step * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        for (name, x) in [("simulated", r.nonlinear_m), ("linearised", r.linear_m)] {
            // The linearised loop is differenced numerically (to about 1e-8 of its entries).
            let tolerance = if name == "simulated" { 1e-9 } else { 1e-8 };
            assert!(
                (x[i][i] - overshoot).abs() <= tolerance * step,
                "{name} leg {i}: overshoot {} against {overshoot}",
                x[i][i]
            );
            for j in (0..3).filter(|&j| j != i) {
                assert!(x[i][j].abs() <= 1e-9, "{name}: X[{i}][{j}] = {}", x[i][j]);
            }
        }
    }
}

/// Computed torque with a model whose payload (the platform's mass and inertia) is off by ε:
/// the crosstalk grows in proportion to ε (first-order perturbation: doubling ε doubles it),
/// and the linearised loop follows the simulation. (Every mass off by the same factor would
/// leave M̂_g ∝ M_g, which computed torque still decouples: only gravity's static error and
/// second-order terms remain, 0.09 µm at 2 %.)
#[test]
fn computed_torque_crosstalk_grows_with_the_models_error_at_first_order() {
    let mech = Mechanism::paper();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let largest = |eps: f64| {
        let controller = Controller::ComputedTorque {
            model: Box::new(payload_scaled(&mech, 1.0 + eps)),
        };
        let r = CrosstalkReport::at(
            &mech,
            pose,
            &controller,
            &gains(),
            1e-3,
            &CrosstalkSettings::default(),
        )
        .unwrap();
        let off = |x: [[f64; 3]; 3]| {
            map::off_diagonal(&Matrix3::from_fn(|i, j| x[i][j])).fold(0.0, f64::max)
        };
        (off(r.nonlinear_m), off(r.linear_m))
    };
    let (small, small_lin) = largest(0.02);
    let (large, large_lin) = largest(0.04);
    let slope = large / small;
    // Measured: 0.449 µm at 2 %, 0.884 µm at 4 % (PD: 155.7 µm at this pose); linearised
    // 0.443 and 0.873 µm.
    assert!(small > 1e-7, "2 % of model error left {small} m");
    assert!(
        (1.8..2.2).contains(&slope),
        "X {small} at 2 %, {large} at 4 %"
    );
    for (nl, li) in [(small, small_lin), (large, large_lin)] {
        assert!(
            (nl / li - 1.0).abs() < 0.1,
            "simulated {nl}, linearised {li}"
        );
    }
}

/// The minimum-jerk profile: its derivatives are the profile's (central differences), and it
/// starts and ends at rest (s = 0, 1; s′ = s″ = 0).
#[test]
fn the_minimum_jerk_profile_has_its_derivatives_and_rests_at_both_ends() {
    use crate::simulate::minimum_jerk;
    let h = 1e-6;
    for k in 1..20 {
        let u = k as f64 / 20.0;
        let [_, ds, dds] = minimum_jerk(u);
        let fd1 = (minimum_jerk(u + h)[0] - minimum_jerk(u - h)[0]) / (2.0 * h);
        let fd2 = (minimum_jerk(u + h)[1] - minimum_jerk(u - h)[1]) / (2.0 * h);
        assert!((ds - fd1).abs() <= 1e-8, "s′({u}) {ds} against {fd1}");
        assert!((dds - fd2).abs() <= 1e-7, "s″({u}) {dds} against {fd2}");
    }
    assert_eq!(minimum_jerk(0.0), [0.0, 0.0, 0.0]);
    assert_eq!(minimum_jerk(1.0), [1.0, 0.0, 0.0]);
    assert_eq!(minimum_jerk(0.5)[0], 0.5);
}

/// Decoupled control's loop, linearised numerically, against its law written out: the same A
/// as slider PD's (its feedforward is constant at rest), and B's acceleration columns
/// M⁻¹ Jᵀ O with O the off-diagonal of M_g (its height and rate columns PD's).
#[test]
fn decoupled_control_feeds_the_off_diagonal_inertia_forward() {
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let pose = Pose::new(0.12, -0.2, mech.geometry.home_z_m + 0.002);
    let pd = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let controller = Controller::Decoupled {
        model: Box::new(mech.clone()),
    };
    let actuation = Actuation {
        reference: Reference::Hold(pose),
        control: controller.control(pose, &gains(), Vec::new()).unwrap(),
    };
    let numeric = linearise(&mech, &actuation, pose).unwrap();
    let parts = pd.parts.unwrap();
    let mut o = parts.joint_mass;
    o.fill_diagonal(0.0);
    let m_inv = parts.mass_matrix.try_inverse().unwrap();
    let b_a = m_inv * pd.jacobian.transpose() * o;
    let mut expected = pd.input_matrix;
    for r in 0..3 {
        for c in 0..3 {
            expected[(3 + r, 6 + c)] = b_a[(r, c)];
        }
    }
    let a = (numeric.state_matrix - pd.state_matrix).amax();
    let b = (numeric.input_matrix - expected).amax();
    assert!(a <= 1e-6 * pd.state_matrix.amax(), "A parts by {a}");
    assert!(b <= 1e-6 * expected.amax(), "B parts by {b}");
    assert!(b_a.amax() > 1e-3, "the feedforward is there: {b_a}");
}

/// A move over a rise time: the linearised matrix tends to the step's as the rise time
/// shrinks (the augmented exponential and the step's closed form, two routes; for a loop whose
/// derivative acts on the measured rate alone, since PD's K_d ḣ_ref turns a vanishing rise
/// into an impulse K_d S that a step does not have), and the simulation agrees with it at a
/// small move (0.1 µm: measured, the entries of 10 nm and more part by at most 3e-6, the
/// smallest, 0.7 nm, by 3.5e-4, first order in S as for steps) for slider PD and decoupled
/// control. Decoupled control lowers the
/// crosstalk of a move, and leaves a step's unchanged (a step has no acceleration to feed
/// forward after t = 0).
#[test]
fn moves_over_a_rise_time_agree_by_both_routes() {
    let mech = Mechanism::paper();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let lin = LinearLoop::at(&mech, pose, &gains()).unwrap();
    let mut b = lin.input_matrix;
    b.fixed_columns_mut::<3>(3).fill(0.0);
    let measured = LinearLoop::from_state_space(pose, lin.jacobian, lin.state_matrix, b);
    let s = CrosstalkSettings::default();
    let step = measured.crosstalk(1e-3, &s).unwrap();
    let short = measured.crosstalk(1e-3, &s.with_rise(1e-6)).unwrap();
    assert!(
        (short - step).amax() <= 1e-4 * step.amax(),
        "1 µs rise {short} against the step {step}"
    );
    let decoupled = Controller::Decoupled {
        model: Box::new(mech.clone()),
    };
    let rise = s.with_rise(0.02);
    let off = |c: &Controller, settings: &CrosstalkSettings| {
        let r = CrosstalkReport::at(&mech, pose, c, &gains(), 1e-7, settings).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let (nl, li) = (r.nonlinear_m[i][j], r.linear_m[i][j]);
                if li > 1e-10 {
                    assert!(
                        (nl / li - 1.0).abs() <= 1e-3,
                        "{} rise {} s X[{i}][{j}]: simulated {nl} linearised {li}",
                        c.name(),
                        settings.rise_secs
                    );
                }
            }
        }
        (0..3)
            .flat_map(|i| (0..3).filter(move |j| *j != i).map(move |j| (i, j)))
            .map(|(i, j)| r.linear_m[i][j])
            .fold(0.0, f64::max)
    };
    let (pd_move, dec_move) = (off(&Controller::Pd, &rise), off(&decoupled, &rise));
    let (pd_step, dec_step) = (off(&Controller::Pd, &s), off(&decoupled, &s));
    assert!(
        dec_move < 0.8 * pd_move,
        "decoupled {dec_move} PD {pd_move}"
    );
    assert!(
        (dec_step / pd_step - 1.0).abs() <= 1e-6,
        "a step: decoupled {dec_step} PD {pd_step}"
    );
}
