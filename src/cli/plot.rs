//! `prsviz plot`: one figure, with its data beside it.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::args::PlotArgs;
use prsviz_core::choice::Choice as _;
use prsviz_core::limits;
use prsviz_core::model::{AnalysisOptions, Mechanism};
use prsviz_core::trajectory::{self, Trajectory};
use prsviz_plot::{PlotKind, PlotSpec, default_axes};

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
        if prsviz_core::output::is_stdout(&args.out) {
            bail!("plot writes a figure and its CSV beside it: --out needs a file name, not `-`");
        }
        let mut inputs = super::inputs(&args.mechanism, args.trajectory.as_deref());
        if let Some(d) = &args.designs {
            inputs.push(("--designs", d.as_path()));
        }
        let data = prsviz_plot::data_path(&args.out);
        prsviz_core::output::check_distinct(
            &inputs,
            &[("--out", &args.out), ("its data CSV", &data)],
        )?;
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
                .unwrap_or(trajectory::DEFAULT_SAMPLES),
            limits::MAX_PLOT_SAMPLES,
        )? as usize;
        if let Some(t) = &trajectory {
            super::validate(&mech, t, samples)?;
        }
        let crosstalk_args = args.step.is_some()
            || args.kp.is_some()
            || args.kd.is_some()
            || args.duration.is_some();
        if crosstalk_args && args.kind == PlotKind::CrosstalkMap {
            if args.step.is_some() || args.duration.is_some() {
                bail!(
                    "plot crosstalk-map steps each leg by 1 mm (its X is proportional to the \
                     step): --step and --duration are for `plot crosstalk`"
                );
            }
        } else if crosstalk_args && args.kind != PlotKind::Crosstalk {
            bail!(
                "--step, --kp, --kd and --duration are for `plot crosstalk` (--kp and --kd \
                 for `plot crosstalk-map` too)"
            );
        }
        if args.stiffness.is_some() && args.kind != PlotKind::FrequencyMap {
            bail!("--stiffness is for `plot frequency-map`");
        }
        let crosstalk = if args.kind == PlotKind::CrosstalkMap {
            if z.count != 1 {
                bail!("plot crosstalk-map is at one height: give --z a single value");
            }
            use prsviz_core::limits::physical;
            use prsviz_core::simulate::plan::check_gains;
            check_gains("--kp", args.kp, physical::MAX_STIFFNESS_N_PER_M)?;
            check_gains("--kd", args.kd, physical::MAX_DAMPING_NS_PER_M)?;
            let home = prsviz_core::model::Pose::new(0.0, 0.0, z.start);
            let mut c = prsviz_plot::crosstalk::CrosstalkSpec::default_at(home);
            if let Some(kp) = args.kp {
                c.gains.kp_n_per_m = kp;
            }
            if let Some(kd) = args.kd {
                c.gains.kd_ns_per_m = kd;
            }
            Some(c)
        } else if args.kind == PlotKind::Crosstalk {
            if alpha.count != 1 || beta.count != 1 || z.count != 1 {
                bail!("plot crosstalk is at one pose: give --alpha, --beta and --z single values");
            }
            let pose = prsviz_core::model::Pose::new(alpha.start, beta.start, z.start);
            let mut c = prsviz_plot::crosstalk::CrosstalkSpec::default_at(pose);
            if let Some(s) = args.step {
                c.step = s;
            }
            use prsviz_core::limits::physical;
            use prsviz_core::simulate::plan::check_gains;
            check_gains("--kp", args.kp, physical::MAX_STIFFNESS_N_PER_M)?;
            check_gains("--kd", args.kd, physical::MAX_DAMPING_NS_PER_M)?;
            if let Some(kp) = args.kp {
                c.gains.kp_n_per_m = kp;
            }
            if let Some(kd) = args.kd {
                c.gains.kd_ns_per_m = kd;
            }
            if let Some(d) = args.duration {
                if d > limits::MAX_SIMULATED_SECS {
                    bail!("--duration {d} s: at most {} s", limits::MAX_SIMULATED_SECS);
                }
                c.duration_secs = d;
            }
            c.samples = limits::check(
                "plot samples",
                args.samples.unwrap_or(c.samples as u64),
                limits::MAX_PLOT_SAMPLES,
            )? as usize;
            if c.step.at_secs >= c.duration_secs {
                bail!(
                    "--step at t = {} s comes after the end of the run (--duration {} s)",
                    c.step.at_secs,
                    c.duration_secs
                );
            }
            Some(c)
        } else {
            None
        };
        let stiffness = args
            .stiffness
            .or(mech.actuator_stiffness_n_per_m.map(|k| [k; 3]));
        let (width, height) = args.size.unwrap_or(args.kind.default_size());
        let spec = PlotSpec {
            crosstalk,
            stiffness,
            kind: args.kind,
            width,
            height,
            trajectory,
            samples,
            alpha,
            beta,
            z,
            leg: args.leg.map(|l| l as usize - 1),
            subtitle: format!("mechanism `{}`", mech.name),
            singular_threshold_m2: AnalysisOptions::default().singular_threshold_m2(&mech),
            clearance_allowed_m: prsviz_core::model::shapes::Shapes::of(&mech).clearance_m,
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
            let (n, front) = prsviz_plot::pareto::pareto(
                designs,
                x,
                y,
                &self.out,
                (self.spec.width, self.spec.height),
            )?;
            eprintln!(
                "wrote {} ({n} designs, {front} non-dominated) and {}",
                self.out.display(),
                prsviz_plot::data_path(&self.out).display()
            );
            return Ok(());
        }
        prsviz_plot::plot(&self.mech, &self.spec, &self.out)?;
        eprintln!(
            "wrote {} and {}",
            self.out.display(),
            prsviz_plot::data_path(&self.out).display()
        );
        Ok(())
    }
}
