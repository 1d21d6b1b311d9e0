//! `prsviz mjcf`: the mechanism as a MuJoCo model.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::args::MjcfArgs;
use crate::model::Mechanism;
use crate::output::write_atomically;

/// `mjcf`, resolved: the model's text, made before anything is written.
pub struct MjcfConfig {
    mech: Mechanism,
    text: String,
    out: PathBuf,
}

impl MjcfConfig {
    pub fn resolve(args: &MjcfArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let text = crate::mjcf::mjcf(&mech, args.timestep).with_context(|| {
            format!("mechanism `{}`: the home pose is not reachable", mech.name)
        })?;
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
