//! `prsviz sweep`: a grid of poses analysed into CSV.

use std::path::PathBuf;

use anyhow::Result;

use super::args::SweepArgs;
use prsviz_core::limits;
use prsviz_core::model::{AnalysisOptions, Mechanism};
use prsviz_core::output::write_atomically;
use prsviz_core::sweep::{self, Axis};

/// `sweep`, resolved: three bounded axes.
pub struct SweepConfig {
    mech: Mechanism,
    alpha: Axis,
    beta: Axis,
    z: Axis,
    out: PathBuf,
}

impl SweepConfig {
    pub fn resolve(args: &SweepArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out)],
        )?;
        let mech = args.mechanism.load()?;
        let z = args
            .z
            .unwrap_or_else(|| Axis::single(mech.geometry.home_z_m));
        // Each axis is at most 1e6 (its parser), so this product does not overflow. Memory does
        // not grow with the grid's shape: it is computed and written a task of poses at a time.
        limits::check(
            "the grid's poses (α × β × z)",
            (args.alpha.count * args.beta.count * z.count) as u64,
            limits::MAX_SWEEP_POSES,
        )?;
        Ok(Self {
            mech,
            alpha: args.alpha,
            beta: args.beta,
            z,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let total = (self.alpha.count * self.beta.count * self.z.count) as u64;
        let bar = if total >= 100_000 {
            super::progress_bar(total, "poses")
        } else {
            None
        };
        let started = std::time::Instant::now();
        let mut summary = sweep::SweepSummary::default();
        write_atomically(&self.out, |out| {
            summary = sweep::write_sweep(
                &self.mech,
                &self.alpha,
                &self.beta,
                &self.z,
                &AnalysisOptions::default(),
                out,
                &|done| {
                    if let Some(b) = &bar {
                        b.set_position(done);
                    }
                },
            )?;
            Ok(())
        })?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        eprintln!(
            "wrote {} poses ({} reachable) to {} in {:.2} s",
            summary.poses,
            summary.reachable,
            prsviz_core::output::describe(&self.out),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}
