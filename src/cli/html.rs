//! `prsviz html`: one self-contained page of a trajectory (docs/html.md).

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::args::HtmlArgs;
use prsviz_core::model::Mechanism;
use prsviz_core::output::{describe, write_atomically};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
use prsviz_render::html::{PageOptions, page};

/// `html`, resolved: the mechanism, the trajectory checked against it, the page's settings.
pub struct HtmlConfig {
    mech: Mechanism,
    traj: TrajectoryFile,
    options: PageOptions,
    out: PathBuf,
}

impl HtmlConfig {
    pub fn resolve(args: &HtmlArgs) -> Result<Self> {
        let mut inputs = super::inputs(&args.mechanism, Some(&args.trajectory));
        if let Some(g) = &args.ghost {
            inputs.push(("--ghost", g.as_path()));
        }
        prsviz_core::output::check_distinct(&inputs, &[("--out", args.out.as_path())])?;
        let mech = args.mechanism.load()?;
        let traj = prsviz_core::trajectory::resolve(&args.trajectory)?;
        let samples = args
            .samples
            .or(traj.samples_hint())
            .unwrap_or(301)
            .min(prsviz_render::html::MAX_PAGE_SAMPLES as u64) as usize;
        super::validate(&mech, &traj, samples)?;
        let ghost = match &args.ghost {
            Some(path) => Some(std::sync::Arc::new(
                Mechanism::from_file(path).context("--ghost")?,
            )),
            None => None,
        };
        let options = PageOptions {
            samples,
            width: args.size.0,
            height: args.size.1,
            camera: args.camera.camera(),
            colormap: prsviz_render::IciColormap {
                min: args.ici_range.0,
                max: args.ici_range.1,
            },
            ghost,
            title: None,
        };
        Ok(Self {
            mech,
            traj,
            options,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            traj,
            options,
            out,
        } = self;
        let text = page(&mech, &traj, &options)?;
        write_atomically(&out, |w| Ok(w.write_all(text.as_bytes())?))?;
        eprintln!(
            "wrote {} ({:.2} MB: `{}` on `{}`, {} samples over {} s)",
            describe(&out),
            text.len() as f64 / 1e6,
            traj.name(),
            mech.name,
            options.samples,
            traj.duration_secs()
        );
        Ok(())
    }
}
