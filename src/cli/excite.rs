//! `prsviz excite`: an excitation trajectory for identification.

use std::path::PathBuf;

use anyhow::{Result, anyhow};

use super::args::ExciteArgs;
use prsviz_core::measured::excite::{ExciteSettings, excite};
use prsviz_core::measured::identify::PARAMETERS;
use prsviz_core::model::Mechanism;
use prsviz_core::output::{describe, write_atomically};
use prsviz_core::trajectory::TrajectoryFile;

/// `excite`, resolved.
pub struct ExciteConfig {
    mech: Mechanism,
    settings: ExciteSettings,
    out: PathBuf,
}

impl ExciteConfig {
    pub fn resolve(args: &ExciteArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out)],
        )?;
        let mech = args.mechanism.load()?;
        let settings = ExciteSettings {
            duration_secs: args.duration,
            harmonics: args.harmonics,
            max_tilt_rad: args.max_tilt,
            max_heave_m: args.max_heave,
            seed: args.seed,
            ..Default::default()
        };
        Ok(Self {
            mech,
            settings,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            settings,
            out,
        } = self;
        let found = excite(&mech, &settings)?;
        let text = found.to_toml(&mech.name);
        // Checked as `check` checks a trajectory, before it is written.
        let traj = TrajectoryFile::from_toml_str(&text, "the excitation")?;
        let warnings = prsviz_core::trajectory::check::validate(&mech, &traj, 0)
            .map_err(|e| anyhow!("the excitation found is not usable: {e}"))?;
        write_atomically(&out, |w| Ok(w.write_all(text.as_bytes())?))?;
        let names: Vec<&str> = found.base.iter().map(|&k| PARAMETERS[k].0).collect();
        println!(
            "condition number {:.3} of the column-scaled base regressor over {} samples of {} s \
             ({} base parameters: {})",
            found.condition_number,
            settings.samples,
            settings.duration_secs,
            names.len(),
            names.join(", ")
        );
        for w in warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("wrote the excitation to {}", describe(&out));
        Ok(())
    }
}
