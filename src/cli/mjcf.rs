//! `prsviz mjcf`: the mechanism as a MuJoCo model.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::args::MjcfArgs;
use crate::model::Mechanism;
use crate::output::write_atomically;

/// The MJCF text of `mech` (the command's and the Python package's), or why there is none.
pub fn model_text(mech: &Mechanism, timestep_secs: f64) -> Result<String> {
    crate::mjcf::mjcf(mech, timestep_secs)
        .with_context(|| format!("mechanism `{}`: the home pose is not reachable", mech.name))
}

/// `mjcf`, resolved: the model's text, made before anything is written.
pub struct MjcfConfig {
    mech: Mechanism,
    text: String,
    out: PathBuf,
}

impl MjcfConfig {
    pub fn resolve(args: &MjcfArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let text = model_text(&mech, args.timestep)?;
        Ok(Self {
            mech,
            text,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        write_atomically(&self.out, |w| Ok(w.write_all(self.text.as_bytes())?))?;
        eprintln!(
            "wrote the MuJoCo model of `{}` to {}",
            self.mech.name,
            crate::output::describe(&self.out)
        );
        Ok(())
    }
}
