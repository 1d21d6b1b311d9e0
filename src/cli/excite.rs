//! `prsviz excite`: an excitation trajectory for identification.

use std::path::PathBuf;

use anyhow::{Result, anyhow};

use super::args::ExciteArgs;
use prsviz_core::human::Num;
use prsviz_core::measured::excite::{ExciteSettings, Objective, excite};
use prsviz_core::measured::identify::{PARAMETERS, geometric_mean_relative_std};
use prsviz_core::model::Mechanism;
use prsviz_core::output::{describe, write_atomically};
use prsviz_core::trajectory::TrajectoryFile;

/// `excite`, resolved.
pub struct ExciteConfig {
    mech: Mechanism,
    settings: ExciteSettings,
    out: PathBuf,
    json: bool,
}

/// One base parameter's prediction, as `--json` reports it.
#[derive(serde::Serialize)]
struct PredictedReport {
    combination: String,
    pivot: &'static str,
    unit: &'static str,
    value: f64,
    size: f64,
    std: f64,
    relative_std: f64,
}

/// `excite --json`'s report.
#[derive(serde::Serialize)]
struct ExciteReport {
    condition_number: f64,
    /// The geometric mean of the predicted relative standard deviations (what `rsd`
    /// minimises).
    geometric_mean_relative_std: f64,
    objective: &'static str,
    force_noise_n: f64,
    rate_hz: f64,
    duration_secs: f64,
    predicted: Vec<PredictedReport>,
}

impl ExciteConfig {
    pub fn resolve(args: &ExciteArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out)],
        )?;
        if args.json && args.out.as_os_str() == "-" {
            anyhow::bail!(
                "--json and --out - would both write to standard output: write the excitation \
                 to a file"
            );
        }
        let mech = args.mechanism.load()?;
        let settings = ExciteSettings {
            duration_secs: args.duration,
            harmonics: args.harmonics,
            max_tilt_rad: args.max_tilt,
            max_heave_m: args.max_heave,
            seed: args.seed,
            objective: if args.objective == "condition" {
                Objective::Condition
            } else {
                Objective::Identifiability
            },
            force_noise_n: args.force_noise_n,
            rate_hz: args.rate_hz,
            ..Default::default()
        };
        Ok(Self {
            mech,
            settings,
            out: args.out.clone(),
            json: args.json,
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            settings,
            out,
            json,
        } = self;
        let found = excite(&mech, &settings)?;
        let text = found.to_toml(&mech.name);
        // Checked as `check` checks a trajectory, before it is written.
        let traj = TrajectoryFile::from_toml_str(&text, "the excitation")?;
        let warnings = prsviz_core::trajectory::check::validate(&mech, &traj, 0)
            .map_err(|e| anyhow!("the excitation found is not usable: {e}"))?;
        write_atomically(&out, |w| Ok(w.write_all(text.as_bytes())?))?;
        let geometric = geometric_mean_relative_std(&found.predicted);
        if json {
            let report = ExciteReport {
                condition_number: found.condition_number,
                geometric_mean_relative_std: geometric,
                objective: match settings.objective {
                    Objective::Identifiability => "rsd",
                    Objective::Condition => "condition",
                },
                force_noise_n: settings.force_noise_n,
                rate_hz: settings.rate_hz,
                duration_secs: settings.duration_secs,
                predicted: found
                    .predicted
                    .iter()
                    .map(|b| PredictedReport {
                        combination: b.describe(),
                        pivot: PARAMETERS[b.pivot].0,
                        unit: PARAMETERS[b.pivot].1,
                        value: b.value,
                        size: b.size,
                        std: b.std,
                        relative_std: b.relative_std(),
                    })
                    .collect(),
            };
            println!("{}", serde_json::to_string_pretty(&report)?);
            for w in warnings {
                eprintln!("warning: {w}");
            }
            eprintln!("wrote the excitation to {}", describe(&out));
            return Ok(());
        }
        // The report on standard error when the file goes to standard output.
        let report = |line: String| {
            if out.as_os_str() == "-" {
                eprintln!("{line}");
            } else {
                println!("{line}");
            }
        };
        let names: Vec<&str> = found.base.iter().map(|&k| PARAMETERS[k].0).collect();
        report(format!(
            "condition number {} of the column-scaled base regressor over {} samples of {} s \
             ({} base parameters: {})",
            Num(found.condition_number),
            settings.samples,
            Num(settings.duration_secs),
            names.len(),
            names.join(", ")
        ));
        report(format!(
            "geometric mean {} % of the base parameters' predicted relative standard \
             deviations (what --objective rsd minimises)",
            Num(100.0 * geometric)
        ));
        report(format!(
            "predicted standard deviations for a run of it at {} Hz with {} N of force noise \
             on each leg (force noise only; identify leaves out slow samples, so a little \
             optimistic):",
            Num(settings.rate_hz),
            Num(settings.force_noise_n)
        ));
        let width = found
            .predicted
            .iter()
            .map(|b| b.describe().chars().count())
            .max()
            .unwrap_or(0);
        for b in &found.predicted {
            let name = b.describe();
            let unit = PARAMETERS[b.pivot].1;
            let of = if b.size == b.value.abs() {
                String::new()
            } else {
                format!(" of {:.1e} {unit}", b.size)
            };
            report(format!(
                "  {name}{}  {:>13.6e} ± {:.2e} {unit} ({} %{of})",
                " ".repeat(width - name.chars().count()),
                b.value,
                b.std,
                percent(100.0 * b.relative_std())
            ));
        }
        for w in warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("wrote the excitation to {}", describe(&out));
        Ok(())
    }
}

/// A percentage to two decimals, or in exponent form past 10 000 % (a run at 1e-300 Hz
/// predicts standard deviations of 1e150 %, not 150 digits).
fn percent(x: f64) -> String {
    if x.abs() < 1e4 {
        format!("{x:.2}")
    } else {
        format!("{x:.2e}")
    }
}
