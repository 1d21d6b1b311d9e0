//! `prsviz simulate`: the forward simulation of a trajectory or a held pose, into CSV.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use super::args::{ControlKind, FeedforwardKind, SimulateArgs};
use crate::export::SimulationRecord;
use crate::human::Num;
use crate::limits;
use crate::model::{AnalysisOptions, Mechanism, StaticAnalysis, Wrench};
use crate::output::write_atomically;
use crate::simulate::{
    Actuation, Control, Feedforward, PdGains, Reference, SimulationOptions, Simulator,
};
use crate::trajectory::{self, Trajectory};

/// `simulate`, resolved: the mechanism, what drives it, for how long, and where the rows go.
pub struct SimulateConfig {
    mech: Mechanism,
    actuation: Actuation,
    wrench: Option<Wrench>,
    duration_secs: f64,
    samples: usize,
    out: PathBuf,
}

impl SimulateConfig {
    pub fn resolve(args: &SimulateArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let trajectory = args
            .trajectory
            .as_deref()
            .map(trajectory::resolve)
            .transpose()?;
        let control = match (args.control, &trajectory) {
            (Some(c), _) => c,
            (None, Some(_)) => ControlKind::OpenLoop,
            (None, None) => bail!(
                "simulate needs --trajectory (open loop or PD tracking), or --control pd/none to \
                 hold the pose --alpha/--beta/--z"
            ),
        };
        let reference = match &trajectory {
            Some(t) => Reference::Trajectory(Box::new(t.clone())),
            None if control == ControlKind::OpenLoop => {
                bail!("--control open-loop needs --trajectory: its forces come from a motion")
            }
            None => {
                let pose = args.pose.pose(&mech);
                StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).with_context(
                    || {
                        format!(
                            "the held pose α = {} rad, β = {} rad, z = {} m is not usable",
                            Num(pose.alpha_rad),
                            Num(pose.beta_rad),
                            Num(pose.z_m)
                        )
                    },
                )?;
                Reference::Hold(pose)
            }
        };
        let duration_secs = match (args.duration, &trajectory) {
            (Some(d), Some(t)) if d > t.duration_secs() * (1.0 + 1e-12) => bail!(
                "--duration {} s is longer than trajectory `{}` ({} s)",
                Num(d),
                t.name(),
                Num(t.duration_secs())
            ),
            (Some(d), _) => d,
            (None, Some(t)) => t.duration_secs(),
            (None, None) => 0.5,
        };
        if duration_secs > limits::MAX_SIMULATED_SECS {
            bail!(
                "--duration {} s: at most {} s can be simulated",
                Num(duration_secs),
                Num(limits::MAX_SIMULATED_SECS)
            );
        }
        let samples = limits::check(
            "simulate rows",
            args.samples
                .or(trajectory
                    .as_ref()
                    .filter(|t| args.duration.is_none() || args.duration == Some(t.duration_secs()))
                    .and_then(|t| t.samples_hint()))
                .unwrap_or_else(|| (duration_secs * 1000.0).round() as u64 + 1),
            limits::MAX_EXPORT_ROWS,
        )? as usize;
        if let Some(t) = &trajectory {
            super::validate(&mech, t, samples)?;
        }
        let pd = control == ControlKind::Pd;
        if !pd && (args.kp.is_some() || args.kd.is_some() || !args.step.is_empty()) {
            bail!("--kp, --kd and --step are for --control pd");
        }
        for s in &args.step {
            if s.at_secs > duration_secs {
                bail!(
                    "--step {}={} m@{} s comes after the end of the run ({} s)",
                    s.leg + 1,
                    Num(s.delta_m),
                    Num(s.at_secs),
                    Num(duration_secs)
                );
            }
        }
        let control = match control {
            ControlKind::OpenLoop => Control::OpenLoop,
            ControlKind::None => Control::Zero,
            ControlKind::Pd => {
                let (Some(kp), Some(kd)) = (args.kp, args.kd) else {
                    bail!("--control pd needs --kp K (N/m) and --kd D (N·s/m), one value or three");
                };
                Control::Pd {
                    gains: PdGains {
                        kp_n_per_m: kp,
                        kd_ns_per_m: kd,
                    },
                    feedforward: match args.feedforward {
                        FeedforwardKind::Reference => Feedforward::Reference,
                        FeedforwardKind::Gravity => Feedforward::Gravity,
                        FeedforwardKind::None => Feedforward::None,
                    },
                    steps: args.step.clone(),
                }
            }
        };
        Ok(Self {
            mech,
            actuation: Actuation { reference, control },
            wrench: args.wrench,
            duration_secs,
            samples,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            actuation,
            wrench,
            duration_secs,
            samples,
            out,
        } = self;
        let open_loop = matches!(actuation.control, Control::OpenLoop);
        let started = std::time::Instant::now();
        let mut sim = Simulator::from_reference(
            mech.clone(),
            actuation,
            wrench,
            SimulationOptions::default(),
        )?;
        let (rows, stop) = sim.run(duration_secs, samples);
        let wall = started.elapsed().as_secs_f64();
        let records: Vec<SimulationRecord> = rows
            .iter()
            .map(|s| SimulationRecord::of(&mech, s))
            .collect::<Result<_>>()?;
        if !records.is_empty() {
            write_atomically(&out, |w| {
                let mut w = csv::Writer::from_writer(w);
                for r in &records {
                    w.serialize(r)?;
                }
                w.flush()?;
                Ok(())
            })?;
        }
        let worst = rows
            .iter()
            .map(|s| s.tracking_error_m().amax())
            .fold(0.0, f64::max);
        let simulated = rows.last().map_or(0.0, |s| s.t_secs);
        let (evaluations, steps) = sim.work();
        eprintln!(
            "simulated {} s in {} s of computing ({steps} steps, {evaluations} evaluations); \
             largest |h − h_ref| {} m",
            Num(simulated),
            Num(wall),
            Num(worst)
        );
        match stop {
            None => {
                eprintln!(
                    "wrote {} rows to {}",
                    records.len(),
                    crate::output::describe(&out)
                );
                Ok(())
            }
            Some(e) if records.is_empty() => bail!("the simulation stopped at once: {e}"),
            Some(e) => bail!(
                "the simulation stopped: {e}; wrote the {} rows before it (t = 0 to {} s) to {}{}",
                records.len(),
                Num(simulated),
                crate::output::describe(&out),
                if open_loop {
                    " (open loop has no feedback, and with its forces held the mechanism is \
                     unstable: rounding grows by e^(λt), λ ≈ 16/s for the paper's design; \
                     `--control pd` follows the trajectory, docs/simulation.md)"
                } else {
                    ""
                }
            ),
        }
    }
}
