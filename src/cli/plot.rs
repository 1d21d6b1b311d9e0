//! `prsviz plot`: one figure, with its data beside it.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::args::PlotArgs;
use crate::limits;
use crate::model::Mechanism;
use crate::plot::{PlotKind, PlotSpec, default_axes};
use crate::trajectory::{self, Trajectory};

/// `plot`, resolved: the full specification of the figure.
pub struct PlotConfig {
    mech: Mechanism,
    spec: PlotSpec,
    out: PathBuf,
    /// `pareto`: the designs CSV and the two indices.
    pareto: Option<(PathBuf, String, String)>,
}

impl PlotConfig {
    pub fn resolve(args: &PlotArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        if crate::output::is_stdout(&args.out) {
            bail!("plot writes a figure and its CSV beside it: --out needs a file name, not `-`");
        }
        let pareto = match (args.kind, &args.designs, &args.x, &args.y) {
            (PlotKind::Pareto, Some(d), Some(x), Some(y)) => {
                if args.out.extension().is_none_or(|e| e != "png") {
                    bail!(
                        "plot pareto draws PNG: --out {} needs `.png`",
                        args.out.display()
                    );
                }
                Some((d.clone(), x.clone(), y.clone()))
            }
            (PlotKind::Pareto, ..) => {
                bail!(
                    "plot pareto needs --designs FILE.csv (of `design sweep`), --x INDEX and --y INDEX"
                )
            }
            (_, None, None, None) => None,
            _ => bail!("--designs, --x and --y are for `plot pareto`"),
        };
        let (alpha, beta, z) = default_axes(args.kind, &mech);
        let alpha = args.alpha.unwrap_or(alpha);
        let beta = args.beta.unwrap_or(beta);
        let z = args.z.unwrap_or(z);
        // Each axis is at most 1e6 (its parser): the product fits in a u64.
        limits::check(
            "the plot's cells (α × β × z)",
            alpha.count as u64 * beta.count as u64 * z.count as u64,
            limits::MAX_PLOT_CELLS,
        )?;
        let trajectory = match (&args.trajectory, args.kind.needs_trajectory()) {
            (Some(name), true) => Some(trajectory::resolve(name)?),
            (None, true) => bail!(
                "plot `{}` needs --trajectory (built-in trajectories: {})",
                args.kind.name(),
                trajectory::builtin_names()
            ),
            (Some(_), false) => bail!("plot `{}` takes no --trajectory", args.kind.name()),
            (None, false) => None,
        };
        let samples = limits::check(
            "plot samples",
            args.samples
                .or(trajectory.as_ref().and_then(|t| t.samples_hint()))
                .unwrap_or(301),
            limits::MAX_PLOT_SAMPLES,
        )? as usize;
        if let Some(t) = &trajectory {
            super::validate(&mech, t, samples)?;
        }
        let spec = PlotSpec {
            kind: args.kind,
            width: args.size.0,
            height: args.size.1,
            trajectory,
            samples,
            alpha,
            beta,
            z,
            leg: args.leg.map(|l| l as usize - 1),
            subtitle: format!("mechanism `{}`", mech.name),
            home_det_j: mech.home_det_j(),
        };
        Ok(Self {
            mech,
            spec,
            out: args.out.clone(),
            pareto,
        })
    }

    pub fn run(self) -> Result<()> {
        if let Some((designs, x, y)) = &self.pareto {
            let (n, front) = crate::plot::pareto::pareto(
                designs,
                x,
                y,
                &self.out,
                (self.spec.width, self.spec.height),
            )?;
            eprintln!(
                "wrote {} ({n} designs, {front} non-dominated) and {}",
                self.out.display(),
                crate::plot::data_path(&self.out).display()
            );
            return Ok(());
        }
        crate::plot::plot(&self.mech, &self.spec, &self.out)?;
        eprintln!(
            "wrote {} and {}",
            self.out.display(),
            crate::plot::data_path(&self.out).display()
        );
        Ok(())
    }
}
