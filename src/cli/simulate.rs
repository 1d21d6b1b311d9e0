//! `prsviz simulate`: the forward simulation of a trajectory or a held pose, into CSV. The
//! library's [`SimulationPlan`] does the work; this module parses, writes and prints.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::args::SimulateArgs;
use prsviz_core::human::Num;
use prsviz_core::output::write_atomically;
use prsviz_core::simulate::plan::{SimulateRequest, SimulationPlan, Spelling};
use prsviz_core::trajectory;

/// `simulate`, resolved: the plan, and where its rows go.
pub struct SimulateConfig {
    plan: SimulationPlan,
    out: PathBuf,
}

impl SimulateConfig {
    pub fn resolve(args: &SimulateArgs) -> Result<Self> {
        let mut inputs = super::inputs(&args.mechanism, args.trajectory.as_deref());
        if let Some(c) = &args.controller_mechanism {
            inputs.push(("--controller-mechanism", c.as_path()));
        }
        prsviz_core::output::check_distinct(&inputs, &[("--out", &args.out)])?;
        let mech = args.mechanism.load()?;
        let trajectory = args
            .trajectory
            .as_deref()
            .map(trajectory::resolve)
            .transpose()?;
        let request = SimulateRequest {
            trajectory,
            pose: args.pose.pose(&mech),
            control: args.control,
            kp_n_per_m: args.kp,
            kd_ns_per_m: args.kd,
            feedforward: args.feedforward,
            steps: args.step.clone(),
            duration_secs: args.duration,
            samples: args.samples,
            wrench: args.wrench,
            controller: args
                .controller_mechanism
                .as_deref()
                .map(prsviz_core::model::Mechanism::from_file)
                .transpose()?,
        };
        let plan = SimulationPlan::new(mech, request, Spelling::Options)?;
        super::print_warnings(plan.warnings());
        Ok(Self {
            plan,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self { plan, out } = self;
        let outcome = plan.run()?;
        // A signal stopped the run: nothing is written.
        prsviz_core::interrupt::check(|| {
            format!(
                "the simulation stopped at t = {} s; nothing was written",
                Num(outcome.simulated_secs())
            )
        })?;
        let records = &outcome.records;
        if !records.is_empty() {
            write_atomically(&out, |w| {
                let mut w = csv::Writer::from_writer(w);
                for r in records {
                    w.serialize(r)?;
                }
                w.flush()?;
                Ok(())
            })?;
        }
        eprintln!(
            "simulated {} s in {} s of computing ({} steps, {} evaluations); \
             largest |h − h_ref| {} m",
            Num(outcome.simulated_secs()),
            Num(outcome.wall_secs),
            outcome.steps,
            outcome.evaluations,
            Num(outcome.largest_error_m())
        );
        let described = prsviz_core::output::describe(&out);
        match outcome.stop_message(&format!("are written to {described}")) {
            None => {
                eprintln!("wrote {} rows to {described}", records.len());
                Ok(())
            }
            Some(message) => bail!(message),
        }
    }
}
