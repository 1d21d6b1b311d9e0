//! The command line, in three steps as ripgrep does it: [`args`] defines and parses the raw
//! arguments (every value checked by a parser in [`parse`]); each command module resolves them
//! once into a validated configuration (mechanism loaded, trajectory checked, counts bounded,
//! outputs checked); then the configuration runs. Nothing is written before resolution succeeds.

pub mod args;
mod check;
mod design;
pub mod export;
pub mod mjcf;
pub mod parse;
mod plot;
pub mod pose;
mod render;
pub mod simulate;
mod sweep;

use std::fmt::Write as _;
use std::io::IsTerminal;

use anyhow::Result;

pub use args::{Cli, Command};

use crate::model::Mechanism;
use crate::model::mechanism::PRESETS;
use crate::trajectory::check::CheckOptions;
use crate::trajectory::{self, Trajectory, TrajectoryFile};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => view(&args::ViewArgs::default()),
        Some(Command::View(a)) => view(&a),
        Some(Command::Pose(a)) => pose::PoseConfig::resolve(&a)?.run(),
        Some(Command::Export(a)) => export::ExportConfig::resolve(&a)?.run(),
        Some(Command::Sweep(a)) => sweep::SweepConfig::resolve(&a)?.run(),
        Some(Command::Presets) => {
            for (name, text) in PRESETS {
                let m = Mechanism::from_toml_str(text, name)?;
                println!("{name:<24} {}", m.description);
            }
            Ok(())
        }
        Some(Command::Trajectories) => {
            for t in trajectory::builtins() {
                println!("{:<16} {}", t.name, t.description);
            }
            Ok(())
        }
        Some(Command::Check(a)) => check::CheckConfig::resolve(&a)?.run(),
        Some(Command::Simulate(a)) => simulate::SimulateConfig::resolve(&a)?.run(),
        Some(Command::Mjcf(a)) => mjcf::MjcfConfig::resolve(&a)?.run(),
        Some(Command::Design(args::DesignCommand::Evaluate(a))) => {
            design::EvaluateConfig::resolve(&a)?.run()
        }
        Some(Command::Design(args::DesignCommand::Sweep(a))) => {
            design::SweepConfig::resolve(&a)?.run()
        }
        Some(Command::Design(args::DesignCommand::Optimise(a))) => {
            design::OptimiseConfig::resolve(&a)?.run()
        }
        Some(Command::Render(a)) => render::RenderConfig::resolve(&a)?.run(),
        Some(Command::Plot(a)) => plot::PlotConfig::resolve(&a)?.run(),
        Some(Command::Reproduce(a)) => {
            let written = crate::reproduce::reproduce(&a.out)?;
            eprintln!("wrote {} files to {}", written, a.out.display());
            Ok(())
        }
    }
}

impl args::MechanismArgs {
    /// The preset or file named, or the default preset.
    pub fn load(&self) -> Result<Mechanism> {
        Ok(match (&self.preset, &self.mechanism) {
            (_, Some(path)) => Mechanism::from_file(path)?,
            (Some(name), None) => Mechanism::preset(name)?,
            (None, None) => Mechanism::paper(),
        })
    }
}

impl args::PoseCoords {
    /// The pose, z defaulting to the mechanism's home height.
    pub fn pose(&self, mech: &Mechanism) -> crate::model::Pose {
        crate::model::Pose::new(
            self.alpha,
            self.beta,
            self.z.unwrap_or(mech.geometry.home_z_m),
        )
    }
}

/// Validates a trajectory for `mech` before use, densely (at least 2001 samples, or every one
/// that will be used): errors stop the command with every bad interval listed; warnings are
/// printed and it goes on.
/// A trajectory that the mechanism cannot follow: its message lists every problem found (the
/// Python package raises it as a `PoseError`).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UnusableTrajectory(String);

pub fn validate(mech: &Mechanism, traj: &TrajectoryFile, samples: usize) -> Result<()> {
    let options = CheckOptions {
        samples: samples.max(CheckOptions::default().samples),
        ..CheckOptions::default()
    };
    let report = trajectory::check::check(mech, traj, &options);
    if !report.is_usable() {
        let mut msg = format!(
            "trajectory `{}` cannot be used with mechanism `{}`; nothing was written",
            traj.name(),
            mech.name
        );
        for i in report.errors() {
            let _ = write!(msg, "\n  {i}");
        }
        return Err(UnusableTrajectory(msg).into());
    }
    for w in report.warnings() {
        eprintln!("warning: trajectory `{}`: {w}", traj.name());
    }
    Ok(())
}

/// A progress bar on a terminal, for long jobs.
fn progress_bar(total: u64, unit: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{bar:40}} {{pos}}/{{len}} {unit}  {{per_sec}}  eta {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(bar)
}

fn view(args: &args::ViewArgs) -> Result<()> {
    let mechanism = args.mechanism.load()?;
    let trajectory = args
        .trajectory
        .as_deref()
        .map(trajectory::resolve)
        .transpose()?;
    let mechanism_source = match (&args.mechanism.preset, &args.mechanism.mechanism) {
        (_, Some(path)) => Some(crate::ui::state::MechanismSource::File(
            path.display().to_string(),
        )),
        (Some(name), None) => Some(crate::ui::state::MechanismSource::Preset(name.clone())),
        (None, None) => None,
    };
    crate::ui::run(crate::ui::ViewOptions {
        mechanism,
        mechanism_source,
        trajectory,
        play: args.play,
        exit_after_secs: args.exit_after,
    })
}
