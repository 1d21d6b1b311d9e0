//! `prsviz check`: a trajectory validated alone.

use anyhow::{Result, bail};

use super::args::CheckArgs;
use prsviz_core::model::Mechanism;
use prsviz_core::trajectory::check::CheckOptions;
use prsviz_core::trajectory::{self, TrajectoryFile};

/// `check`, resolved.
pub struct CheckConfig {
    mech: Mechanism,
    traj: TrajectoryFile,
    samples: usize,
}

impl CheckConfig {
    pub fn resolve(args: &CheckArgs) -> Result<Self> {
        Ok(Self {
            mech: args.mechanism.load()?,
            traj: trajectory::resolve(&args.trajectory)?,
            // Bounded by the argument's parser.
            samples: args.samples as usize,
        })
    }

    pub fn run(self) -> Result<()> {
        let report = trajectory::check::check(
            &self.mech,
            &self.traj,
            &CheckOptions {
                samples: self.samples,
                ..CheckOptions::default()
            },
        );
        if report.interrupted {
            return Err(prsviz_core::interrupt::Interrupted::new("").into());
        }
        print!("{report}");
        if report.is_usable() {
            Ok(())
        } else {
            bail!(
                "trajectory `{}` is not usable with mechanism `{}`",
                self.traj.name,
                self.mech.name
            )
        }
    }
}
