//! `prsviz export`: a trajectory sampled into CSV.

use std::path::PathBuf;

use anyhow::Result;

use super::args::ExportArgs;
use prsviz_core::export::records;
use prsviz_core::limits;
use prsviz_core::model::Mechanism;
use prsviz_core::output::write_atomically;
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

/// `export`, resolved: a validated trajectory and a bounded row count.
pub struct ExportConfig {
    mech: Mechanism,
    traj: TrajectoryFile,
    samples: usize,
    out: PathBuf,
}

impl ExportConfig {
    pub fn resolve(args: &ExportArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, Some(&args.trajectory)),
            &[("--out", &args.out)],
        )?;
        let mech = args.mechanism.load()?;
        let traj = prsviz_core::trajectory::resolve(&args.trajectory)?;
        let samples = limits::check(
            "export rows",
            args.samples.unwrap_or(traj.samples_or_default()),
            limits::MAX_EXPORT_ROWS,
        )? as usize;
        super::validate(&mech, &traj, samples)?;
        Ok(Self {
            mech,
            traj,
            samples,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            traj,
            samples,
            out,
        } = self;
        // Every sample is computed before anything is written, so a bad one leaves no file.
        let good = records(&mech, &traj, samples)?;
        write_atomically(&out, |w| {
            let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(w);
            w.write_record(prsviz_core::export::header(&mech).split(','))?;
            for r in &good {
                r.write_to(&mut w)?;
            }
            w.flush()?;
            Ok(())
        })?;
        eprintln!(
            "wrote {} rows of `{}` to {}",
            good.len(),
            traj.name(),
            prsviz_core::output::describe(&out)
        );
        Ok(())
    }
}
