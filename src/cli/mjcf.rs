//! `prsviz mjcf`: the mechanism as a MuJoCo model.

use std::path::PathBuf;

use anyhow::Result;

use super::args::MjcfArgs;
use prsviz_core::mjcf::model_text;
use prsviz_core::model::Mechanism;
use prsviz_core::output::write_atomically;

/// `mjcf`, resolved: the model's text, made before anything is written.
pub struct MjcfConfig {
    mech: Mechanism,
    text: String,
    out: PathBuf,
}

impl MjcfConfig {
    pub fn resolve(args: &MjcfArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out)],
        )?;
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
            prsviz_core::output::describe(&self.out)
        );
        Ok(())
    }
}
