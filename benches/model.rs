//! Criterion benchmarks of the model core and the sweep. `cargo bench --bench model`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector3;
use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis, inverse_dynamics};
use prsviz_core::sweep::{self, Axis};

/// 1024 poses spread over ±10° tilt and ±24 mm heave, each with its own z, so nothing is reused
/// between calls (the per-pose figures must not exploit z-invariance).
fn poses(mech: &Mechanism, count: usize) -> Vec<(Pose, Vector3<f64>, Vector3<f64>)> {
    (0..count)
        .map(|k| {
            let u = k as f64 / count as f64;
            let a = (10.0 * (u * 37.0).sin()).to_radians();
            let b = (10.0 * (u * 53.0).cos()).to_radians();
            let z = mech.geometry.home_z_m + 0.024 * (u * 71.0).sin();
            let qd = Vector3::new(0.3 * (u * 5.0).cos(), -0.2 * u, 0.05);
            let qdd = Vector3::new(-0.5 * u, 0.4, 0.03 * (u * 3.0).sin());
            (Pose::new(a, b, z), qd, qdd)
        })
        .collect()
}

fn per_pose(c: &mut Criterion) {
    let mech = Mechanism::paper();
    let set = poses(&mech, 1024);
    let opts = AnalysisOptions::default();
    let mut g = c.benchmark_group("per_pose");
    g.throughput(Throughput::Elements(set.len() as u64));
    g.bench_function("static_analysis", |b| {
        b.iter(|| {
            for (pose, _, _) in &set {
                black_box(StaticAnalysis::at(&mech, black_box(*pose), &opts).ok());
            }
        })
    });
    g.bench_function("inverse_dynamics", |b| {
        b.iter(|| {
            for (pose, qd, qdd) in &set {
                black_box(
                    inverse_dynamics(&mech, black_box(*pose), qd, qdd, None)
                        .map(|d| d.forces_n)
                        .ok(),
                );
            }
        })
    });
    // The parts of one evaluation of the simulation's right-hand side, 1024 poses each.
    use prsviz_core::model::{Kinematics, dynamics};
    let kins: Vec<(Kinematics, Vector3<f64>)> = set
        .iter()
        .map(|(pose, qd, _)| (Kinematics::at(&mech, *pose).unwrap(), *qd))
        .collect();
    g.bench_function("rhs_kinematics", |b| {
        b.iter(|| {
            for (pose, _, _) in &set {
                black_box(
                    Kinematics::at(&mech, black_box(*pose))
                        .map(|k| k.jacobian)
                        .ok(),
                );
            }
        })
    });
    g.bench_function("rhs_mass_matrix", |b| {
        b.iter(|| {
            for (kin, _) in &kins {
                black_box(dynamics::mass_matrix(&mech, black_box(kin)));
            }
        })
    });
    g.bench_function("rhs_velocity_and_gravity_force", |b| {
        b.iter(|| {
            for (kin, qd) in &kins {
                black_box(dynamics::velocity_and_gravity_force(
                    &mech,
                    black_box(kin),
                    qd,
                ));
            }
        })
    });
    // 8192 samples spread over every core, as `export` runs a long trajectory (a batch of 1024
    // spends a visible share of its time in rayon's fork and join).
    let big = poses(&mech, 8192);
    g.throughput(Throughput::Elements(big.len() as u64));
    g.bench_function("inverse_dynamics_parallel", |b| {
        use rayon::prelude::*;
        b.iter(|| {
            big.par_iter()
                .with_min_len(64)
                .map(|(pose, qd, qdd)| {
                    inverse_dynamics(&mech, *pose, qd, qdd, None).map_or(0.0, |d| d.forces_n.x)
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

fn sweep_grid(c: &mut Criterion) {
    let mech = Mechanism::paper();
    let opts = AnalysisOptions::default();
    let axis = Axis {
        start: (-10f64).to_radians(),
        stop: 10f64.to_radians(),
        count: 1001,
    };
    let z = Axis::single(mech.geometry.home_z_m);
    let mut g = c.benchmark_group("sweep_1001x1001");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1001 * 1001));
    // The cells land in one buffer reused between iterations, as a UI that re-sweeps would.
    let mut cells = Vec::new();
    g.bench_function("analyse", |b| {
        b.iter(|| {
            sweep::analyse_tilts_into(
                &mech,
                &axis,
                &axis,
                mech.geometry.home_z_m,
                &opts,
                &mut cells,
                &Default::default(),
            );
            black_box(cells.len())
        })
    });
    // What the Python package's `sweep` runs: the CSV's columns in memory, allocated per call.
    let values = axis.values();
    g.bench_function("columns", |b| {
        b.iter(|| {
            let cols =
                sweep::sweep_columns(&mech, &values, &values, &[mech.geometry.home_z_m], &opts);
            black_box(cols.floats.len())
        })
    });
    // The same number of poses as one line of α, then of β (one task of poses after another,
    // whatever the shape): as fast per pose as the grid.
    let line: Vec<f64> = Axis {
        count: 1001 * 1001,
        ..axis
    }
    .values();
    let home = [mech.geometry.home_z_m];
    g.bench_function("columns_alpha_line", |b| {
        b.iter(|| {
            black_box(
                sweep::sweep_columns(&mech, &line, &[0.01], &home, &opts)
                    .floats
                    .len(),
            )
        })
    });
    g.bench_function("columns_beta_line", |b| {
        b.iter(|| {
            black_box(
                sweep::sweep_columns(&mech, &[0.01], &line, &home, &opts)
                    .floats
                    .len(),
            )
        })
    });
    g.bench_function("analyse_and_write_csv", |b| {
        b.iter(|| {
            let mut sink = std::io::sink();
            black_box(sweep::write_sweep(&mech, &axis, &axis, &z, &opts, &mut sink, &|_| {}).ok())
        })
    });
    // The same grid with the rails at 75°: the kernel's inclined pass (the z column formed).
    let inclined = Mechanism::preset("paper-rails-75deg").expect("preset");
    g.bench_function("analyse_inclined", |b| {
        b.iter(|| {
            sweep::analyse_tilts_into(
                &inclined,
                &axis,
                &axis,
                inclined.geometry.home_z_m,
                &opts,
                &mut cells,
                &Default::default(),
            );
            black_box(cells.len())
        })
    });
    g.finish();

    // A grid over z as well: 201 × 201 tilts × 25 heights. Vertical rails analyse each tilt
    // once for every z; inclined rails analyse every pose.
    let small = Axis { count: 201, ..axis };
    let heights = |m: &Mechanism| Axis {
        start: m.geometry.home_z_m - 0.012,
        stop: m.geometry.home_z_m + 0.012,
        count: 25,
    };
    let mut g = c.benchmark_group("sweep_201x201x25_csv");
    g.sample_size(10);
    g.throughput(Throughput::Elements(201 * 201 * 25));
    for (name, m) in [("vertical", &mech), ("inclined", &inclined)] {
        let zs = heights(m);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut sink = std::io::sink();
                black_box(
                    sweep::write_sweep(m, &small, &small, &zs, &opts, &mut sink, &|_| {}).ok(),
                )
            })
        });
    }
    g.finish();
}

/// A built machine's limits (docs/real-machine.md): the window's map (121 × 121 tilts at home,
/// analysed and classified) and a 201 × 201 sweep CSV, of the paper's mechanism (no limits) and
/// of paper-built (30° ball joints, a clevis's range, 5 N drives), side by side: the cost of the
/// limits is the ratio.
fn real_limits(c: &mut Criterion) {
    use prsviz_core::map::CellClass;
    use prsviz_core::model::RealLimits;
    let opts = AnalysisOptions::default();
    let paper = Mechanism::paper();
    let built = Mechanism::preset("paper-built").expect("preset");
    // Its joints and drives alone, no parts checked: what interference adds.
    let mut joints_only = built.clone();
    joints_only.shapes = None;
    let axis = |count| Axis {
        start: -60f64.to_radians(),
        stop: 60f64.to_radians(),
        count,
    };
    let mut g = c.benchmark_group("map_121x121_classes");
    g.sample_size(20);
    g.throughput(Throughput::Elements(121 * 121));
    for (name, m) in [
        ("paper", &paper),
        ("paper_built_no_shapes", &joints_only),
        ("paper_built", &built),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let z = m.geometry.home_z_m;
                let cells = sweep::analyse_tilts(m, &axis(121), &axis(121), z, &opts);
                let real = RealLimits::of(m);
                let classes: Vec<CellClass> = {
                    use rayon::prelude::*;
                    cells
                        .par_iter()
                        .map(|c| CellClass::of_real(c, m, real.as_ref()))
                        .collect()
                };
                black_box(classes)
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("sweep_201x201_csv_limits");
    g.sample_size(10);
    g.throughput(Throughput::Elements(201 * 201));
    for (name, m) in [
        ("paper", &paper),
        ("paper_built_no_shapes", &joints_only),
        ("paper_built", &built),
    ] {
        let z = Axis::single(m.geometry.home_z_m);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut sink = std::io::sink();
                black_box(
                    sweep::write_sweep(m, &axis(201), &axis(201), &z, &opts, &mut sink, &|_| {})
                        .ok(),
                )
            })
        });
    }
    g.finish();
}

/// One design's global indices on a 101 × 101 grid, vertical and inclined; and a sweep of
/// 10 000 designs on the default 21 × 21 grid.
fn design_study(c: &mut Criterion) {
    use prsviz_core::design::{self, DesignField, Region, Vary};
    let ten = 10f64.to_radians();
    let fine = Axis {
        start: -ten,
        stop: ten,
        count: 101,
    };
    let region = Region {
        alpha: fine,
        beta: fine,
        z: None,
        crosstalk_gains: None,
    };
    let mut g = c.benchmark_group("design_evaluate_101x101");
    g.throughput(Throughput::Elements(101 * 101));
    for preset in ["paper", "paper-rails-75deg"] {
        let mech = Mechanism::preset(preset).expect("preset");
        g.bench_function(preset, |b| {
            b.iter(|| black_box(design::evaluate(&mech, &region)))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("design_sweep_10000");
    g.sample_size(10);
    g.throughput(Throughput::Elements(10_000));
    let base = Mechanism::preset("paper-rails-75deg").expect("preset");
    let vary = [
        Vary {
            path: "geometry.rail_inclination_deg".into(),
            field: DesignField::RailInclination,
            values: Axis {
                start: 60.0,
                stop: 100.0,
                count: 100,
            },
        },
        Vary {
            path: "platform.mass_kg".into(),
            field: DesignField::PlatformMass,
            values: Axis {
                start: 0.05,
                stop: 0.15,
                count: 100,
            },
        },
    ];
    g.bench_function("inclined_21x21", |b| {
        b.iter(|| black_box(design::sweep_designs(&base, &vary, &Region::default(), &|_| {}).len()))
    });
    g.finish();
}

/// Simulated seconds per wall second: one simulated second of each run per iteration, sampled
/// every millisecond (the `simulate` default), so each figure's reciprocal is the run's cost.
fn simulation(c: &mut Criterion) {
    use prsviz_core::simulate::{
        Actuation, Control, Feedforward, PdGains, Reference, SetpointStep, SimulationOptions,
        Simulator,
    };
    let mech = Mechanism::paper();
    let traj = prsviz_core::trajectory::resolve("paper-eq23").unwrap();
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let runs = [
        (
            "open_loop_paper_eq23",
            Actuation {
                reference: Reference::Trajectory(Box::new(traj.clone())),
                control: Control::OpenLoop,
            },
        ),
        (
            "pd_tracking_paper_eq23",
            Actuation {
                reference: Reference::Trajectory(Box::new(traj)),
                control: Control::Pd {
                    gains: PdGains {
                        kp_n_per_m: [2000.0; 3],
                        kd_ns_per_m: [4.0; 3],
                    },
                    feedforward: Feedforward::Reference,
                    steps: Vec::new(),
                },
            },
        ),
        (
            "pd_step_at_home",
            Actuation {
                reference: Reference::Hold(home),
                control: Control::Pd {
                    gains: PdGains {
                        kp_n_per_m: [2000.0; 3],
                        kd_ns_per_m: [4.0; 3],
                    },
                    feedforward: Feedforward::Reference,
                    steps: vec![SetpointStep {
                        leg: 0,
                        delta_m: 1e-3,
                        at_secs: 0.01,
                        rise_secs: 0.0,
                    }],
                },
            },
        ),
    ];
    let mut g = c.benchmark_group("simulation_1s");
    g.sample_size(10);
    for (name, actuation) in &runs {
        g.bench_function(*name, |b| {
            b.iter(|| {
                let mut sim = Simulator::from_reference(
                    mech.clone(),
                    actuation.clone(),
                    None,
                    SimulationOptions::default(),
                )
                .unwrap();
                let (samples, stop) = sim.run(1.0, 1001);
                assert!(stop.is_none());
                black_box(samples.len())
            })
        });
    }
    // The held step's second with only its two ends as rows: the integration alone (its
    // 1001-row run adds one evaluation of the model a row).
    let held_step = runs
        .iter()
        .find(|(name, _)| *name == "pd_step_at_home")
        .map(|(_, a)| a.clone())
        .expect("the held step");
    g.bench_function("pd_step_at_home_2_samples", |b| {
        b.iter(|| {
            let mut sim = Simulator::from_reference(
                mech.clone(),
                held_step.clone(),
                None,
                SimulationOptions::default(),
            )
            .unwrap();
            black_box(sim.run(1.0, 2).0.len())
        })
    });
    // The same open-loop second sampled every 10 ms: the integrator's own steps, not the
    // output grid, then set the cost.
    let traj = prsviz_core::trajectory::resolve("paper-eq23").unwrap();
    g.bench_function("open_loop_paper_eq23_100_samples", |b| {
        b.iter(|| {
            let actuation = Actuation {
                reference: Reference::Trajectory(Box::new(traj.clone())),
                control: Control::OpenLoop,
            };
            let mut sim = Simulator::from_reference(
                mech.clone(),
                actuation,
                None,
                SimulationOptions::default(),
            )
            .unwrap();
            black_box(sim.run(1.0, 101).0.len())
        })
    });
    g.finish();
}

/// The crosstalk matrix: one pose by both routes, and the linearised 121 × 121 map (the
/// issue's bound: at most 1 s on the 2-core machine).
fn crosstalk(c: &mut Criterion) {
    use prsviz_core::crosstalk::{CrosstalkSettings, LinearLoop, map};
    use prsviz_core::simulate::PdGains;
    let mech = Mechanism::paper();
    let gains = PdGains {
        kp_n_per_m: [2000.0; 3],
        kd_ns_per_m: [4.0; 3],
    };
    let settings = CrosstalkSettings::default();
    let pose = Pose::new(0.157, -0.279, mech.geometry.home_z_m);
    let mut g = c.benchmark_group("crosstalk");
    g.sample_size(10);
    g.bench_function("linear_one_pose", |b| {
        b.iter(|| {
            let lin = LinearLoop::at(&mech, black_box(pose), &gains).unwrap();
            black_box(lin.crosstalk(1e-3, &settings).unwrap())
        })
    });
    g.bench_function("simulated_one_pose", |b| {
        let lin = LinearLoop::at(&mech, pose, &gains).unwrap();
        b.iter(|| {
            black_box(
                prsviz_core::crosstalk::nonlinear(
                    &mech,
                    &prsviz_core::crosstalk::Controller::Pd,
                    pose,
                    &lin,
                    &gains,
                    1e-3,
                    &settings,
                )
                .unwrap(),
            )
        })
    });
    let tilts: Vec<f64> = (0..121)
        .map(|k| (-45.0 + 0.75 * k as f64).to_radians())
        .collect();
    g.throughput(Throughput::Elements(121 * 121));
    g.bench_function("linear_map_121x121", |b| {
        b.iter(|| {
            let cells = map::linear_map(
                &mech,
                &tilts,
                &tilts,
                mech.geometry.home_z_m,
                &gains,
                1e-3,
                &settings,
            )
            .unwrap();
            black_box(cells.len())
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    per_pose,
    sweep_grid,
    real_limits,
    design_study,
    simulation,
    crosstalk
);
criterion_main!(benches);
