//! The command line, in three steps as ripgrep does it: [`args`] defines and parses the raw
//! arguments (every value checked by a parser in [`parse`]); each command module resolves them
//! once into a validated configuration (mechanism loaded, trajectory checked, counts bounded,
//! outputs checked); then the configuration runs. Nothing is written before resolution succeeds.

pub mod args;
mod check;
mod crosstalk;
mod design;
mod excite;
pub mod export;
mod html;
mod identify;
pub mod mjcf;
pub mod parse;
mod plot;
pub mod pose;
mod render;
mod replay;
pub mod simulate;
mod sweep;

use std::io::IsTerminal;

use anyhow::Result;

pub use args::{Cli, Command};

use prsviz_core::model::Mechanism;
use prsviz_core::model::mechanism::PRESETS;
use prsviz_core::trajectory::{self, TrajectoryFile};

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
            for t in trajectory::builtins()? {
                println!("{:<16} {}", t.name, t.description);
            }
            Ok(())
        }
        Some(Command::Check(a)) => check::CheckConfig::resolve(&a)?.run(),
        Some(Command::Simulate(a)) => simulate::SimulateConfig::resolve(&a)?.run(),
        Some(Command::Crosstalk(a)) => crosstalk::CrosstalkConfig::resolve(&a)?.run(),
        Some(Command::Html(a)) => html::HtmlConfig::resolve(&a)?.run(),
        Some(Command::Replay(a)) => replay::ReplayConfig::resolve(&a)?.run(),
        Some(Command::Identify(a)) => identify::IdentifyConfig::resolve(&a)?.run(),
        Some(Command::Excite(a)) => excite::ExciteConfig::resolve(&a)?.run(),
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
            let study = if a.quick {
                crate::reproduce::StudySize::QUICK
            } else {
                crate::reproduce::StudySize::REPORT
            };
            let written = crate::reproduce::reproduce(&a.out, &study)?;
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
    pub fn pose(&self, mech: &Mechanism) -> prsviz_core::model::Pose {
        prsviz_core::model::Pose::new(
            self.alpha,
            self.beta,
            self.z.unwrap_or(mech.geometry.home_z_m),
        )
    }
}

/// Validates a trajectory for `mech` (the library's `trajectory::check::validate`) and prints its
/// warnings; an unusable one is the error.
pub(crate) fn validate(mech: &Mechanism, traj: &TrajectoryFile, samples: usize) -> Result<()> {
    print_warnings(&trajectory::check::validate(mech, traj, samples)?);
    Ok(())
}

/// Prints what the library warns of, a line each.
pub(crate) fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// The files a command reads, named by their options, for `output::check_distinct`: the
/// mechanism file, and the trajectory when it is a file rather than a built-in's name.
pub(crate) fn inputs<'a>(
    mechanism: &'a args::MechanismArgs,
    trajectory: Option<&'a str>,
) -> Vec<(&'static str, &'a std::path::Path)> {
    let mut files = Vec::new();
    if let Some(m) = &mechanism.mechanism {
        files.push(("--mechanism", m.as_path()));
    }
    if let Some(t) = trajectory
        && trajectory::builtin(t).is_err()
    {
        files.push(("--trajectory", std::path::Path::new(t)));
    }
    files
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
        (_, Some(path)) => Some(crate::ui::session::MechanismSource::File(
            path.display().to_string(),
        )),
        (Some(name), None) => Some(crate::ui::session::MechanismSource::Preset(name.clone())),
        (None, None) => None,
    };
    // A run is replayed before the window opens: its errors are the command's.
    let run = match &args.replay {
        Some(data) => {
            let loaded = crate::ui::measured::load(&mechanism, data, args.columns.as_deref())
                .map_err(|e| anyhow::anyhow!("--replay: {e}"))?;
            if let Some(map) = &loaded.column_map {
                eprintln!("column map {map}");
            }
            let source = std::path::absolute(data).unwrap_or_else(|_| data.clone());
            Some((loaded, source.display().to_string()))
        }
        None => None,
    };
    // A built-in by its name (which `resolve` takes first); a file by its absolute path (the
    // window reloads it from any folder).
    let trajectory_source = args.trajectory.as_deref().map(|t| {
        if trajectory::is_builtin(t) {
            t.to_owned()
        } else {
            std::path::absolute(t).map_or_else(|_| t.to_owned(), |p| p.display().to_string())
        }
    });
    crate::ui::run(crate::ui::ViewOptions {
        mechanism,
        mechanism_source,
        trajectory,
        trajectory_source,
        run,
        play: args.play,
        exit_after_secs: args.exit_after,
    })
}
