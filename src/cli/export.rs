//! `prsviz export`: a trajectory sampled into CSV.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rayon::prelude::*;

use super::args::ExportArgs;
use crate::export::ExportRecord;
use crate::limits;
use crate::model::Mechanism;
use crate::output::write_atomically;
use crate::trajectory::{Trajectory, TrajectoryFile};

/// The rows of `export`: `samples` samples of a validated trajectory, computed in parallel.
/// (The Python package's `export` is this.)
pub fn records(
    mech: &Mechanism,
    traj: &TrajectoryFile,
    samples: usize,
) -> Result<Vec<ExportRecord>> {
    let times = traj.sample_times(samples);
    let records: Vec<Result<ExportRecord>> = times
        .par_iter()
        .map(|&t| ExportRecord::at(mech, traj, t))
        .collect();
    let mut good = Vec::with_capacity(records.len());
    for r in records {
        good.push(r.with_context(|| {
            format!(
                "trajectory `{}` leaves the workspace; nothing was written",
                traj.name()
            )
        })?);
    }
    Ok(good)
}

/// `export`, resolved: a validated trajectory and a bounded row count.
pub struct ExportConfig {
    mech: Mechanism,
    traj: TrajectoryFile,
    samples: usize,
    out: PathBuf,
}

impl ExportConfig {
    pub fn resolve(args: &ExportArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let traj = crate::trajectory::resolve(&args.trajectory)?;
        let samples = limits::check(
            "export rows",
            args.samples.or(traj.samples_hint()).unwrap_or(301),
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
            let mut w = csv::Writer::from_writer(w);
            for r in &good {
                w.serialize(r)?;
            }
            w.flush()?;
            Ok(())
        })?;
        eprintln!(
            "wrote {} rows of `{}` to {}",
            good.len(),
            traj.name(),
            crate::output::describe(&out)
        );
        Ok(())
    }
}
