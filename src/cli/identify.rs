//! `prsviz identify`: the robot's dynamic parameters from a measured run.

use std::path::PathBuf;

use anyhow::Result;

use super::args::IdentifyArgs;
use super::replay::LoadedRun;
use prsviz_core::measured::identify::{IdentifyOptions, IdentifyReport, PARAMETERS, identify};
use prsviz_core::measured::replay::replay;
use prsviz_core::model::Mechanism;
use prsviz_core::output::{describe, write_atomically};

/// `identify`, resolved: the prior loaded, the run read and checked.
pub struct IdentifyConfig {
    prior: Mechanism,
    loaded: LoadedRun,
    data: PathBuf,
    out: PathBuf,
    json: bool,
    options: IdentifyOptions,
    /// The window as the user gave it (`--window`), to print as given.
    window_given: Option<f64>,
}

impl IdentifyConfig {
    pub fn resolve(args: &IdentifyArgs) -> Result<Self> {
        if let (Some(from), Some(to)) = (args.from_secs, args.to_secs)
            && from >= to
        {
            anyhow::bail!("--from {from} --to {to}: the span ends before it starts");
        }
        let (prior, loaded) =
            LoadedRun::resolve(&args.run, &args.mechanism, &[("--out", args.out.as_path())])?;
        Ok(Self {
            prior,
            loaded,
            data: args.run.data.clone(),
            out: args.out.clone(),
            json: args.json,
            options: IdentifyOptions {
                from_secs: args.from_secs,
                to_secs: args.to_secs,
                ..Default::default()
            },
            window_given: args.run.window,
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            prior,
            loaded,
            data,
            out,
            json,
            options,
            window_given,
        } = self;
        let replayed = replay(&prior, &loaded.run, &loaded.options)?;
        let id = identify(&prior, &replayed, &options)?;
        let mut mech = id.mechanism.clone();
        mech.name = format!("{} (identified)", prior.name);
        mech.description = format!(
            "{}'s geometry with masses, inertias and friction identified by prsviz from {}",
            prior.name,
            describe(&data)
        );
        let report = id.report();
        let warnings = warnings(&report);
        let mut text: String = warnings.iter().map(|w| format!("# {w}\n")).collect();
        text += &mech.to_toml();
        write_atomically(&out, |w| Ok(w.write_all(text.as_bytes())?))?;
        let text = if json {
            serde_json::to_string_pretty(&report)? + "\n"
        } else {
            table(&report, window_given)
        };
        // The report on standard error when the mechanism goes to standard output.
        if prsviz_core::output::is_stdout(&out) {
            eprint!("{text}");
        } else {
            print!("{text}");
        }
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("wrote the identified mechanism to {}", describe(&out));
        Ok(())
    }
}

/// A number of seconds as a person wrote it: the shortest text that reads back as the value,
/// of the value rounded to 12 significant digits (a window of 20 spacings of 1 ms, computed
/// as 0.019999999999999997, reads 0.02).
fn seconds(x: f64) -> String {
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    let plain = format!("{rounded}");
    // 1e-300 s is not written as three hundred zeros.
    if plain.len() > 20 {
        format!("{rounded:e}")
    } else {
        plain
    }
}

/// A ratio as "9.60" or, below a hundredth, "1.0e-3" (never "0.00").
fn times(ratio: f64) -> String {
    if ratio.abs() >= 0.01 {
        format!("{ratio:.2}")
    } else {
        format!("{ratio:.1e}")
    }
}

/// What the written mechanism must be read with: the base parameters the run does not
/// determine (written as the prior's) and the parameters written far from the prior. Each is
/// a comment at the top of the file written and a warning on standard error.
fn warnings(r: &IdentifyReport) -> Vec<String> {
    let mut out = Vec::new();
    if !r.not_identified.is_empty() {
        out.push(format!(
            "not identified by this run (relative standard deviation above 30 %), written as \
             the prior's: {}",
            r.not_identified.join(", ")
        ));
    }
    for f in &r.far_from_prior {
        out.push(format!(
            "{} written {:.3e}, {}× the prior's {:.3e} (more than 3× or under a third of it): \
             check that the prior's geometry is the robot's (docs/measured-data.md)",
            f.parameter,
            f.written,
            times(f.ratio),
            f.prior
        ));
    }
    out
}

/// The report as text; `window_given`, the window as `--window` gave it.
fn table(r: &IdentifyReport, window_given: Option<f64>) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let legs = |v: &[f64; 3]| format!("{:.4e}, {:.4e}, {:.4e}", v[0], v[1], v[2]);
    let window = match window_given {
        Some(w) => format!("smoothing window {} s, as given", seconds(w)),
        None => format!(
            "smoothing window {} s, 20 median sample spacings",
            seconds(r.window_secs)
        ),
    };
    let _ = writeln!(
        s,
        "{} samples, t = {} to {} s ({window}; a half window from either end left out)",
        r.samples,
        seconds(r.span_secs[0]),
        seconds(r.span_secs[1]),
    );
    if let Some(t) = r.transient_until_secs {
        let _ = writeln!(
            s,
            "a start-up transient: the samples before t = {} s left out (residual above 10× its \
             median; --from T to choose)",
            seconds(t)
        );
    }
    if let Some(t) = r.transient_from_secs {
        let _ = writeln!(
            s,
            "a closing transient: the samples after t = {} s left out (residual above 10× its \
             median; --to T to choose)",
            seconds(t)
        );
    }
    if r.slow_left_out > 0 {
        let _ = writeln!(
            s,
            "{} samples where a slider moved slower than 5 × the friction's smoothing speed left \
             out (Coulomb's term turns with the speed there)",
            r.slow_left_out
        );
    }
    let _ = writeln!(
        s,
        "each leg's noise (first, unweighted fit): {} N",
        legs(&r.leg_sigma_n)
    );
    let _ = match r.uncertainty.block_secs {
        Some(secs) => writeln!(
            s,
            "standard deviations from {} blocks of {} s (CR2; they hold for residuals \
             correlated within a block)",
            r.uncertainty.blocks,
            seconds(secs)
        ),
        None => writeln!(
            s,
            "standard deviations as for independent residuals: the run's {} blocks of 4 \
             windows are too few (under twice the base parameters), or one alone determines a \
             combination",
            r.uncertainty.blocks
        ),
    };
    let _ = writeln!(
        s,
        "{} base parameters (condition number {:.1} of the column-scaled regressor):",
        r.base.len(),
        r.condition_number
    );
    let width = r
        .base
        .iter()
        .map(|b| b.combination.chars().count())
        .max()
        .unwrap_or(0);
    for b in &r.base {
        let pad = width - b.combination.chars().count();
        let verdict = if b.identified_by_run {
            String::new()
        } else {
            " — not identified by this run, written as the prior's".to_owned()
        };
        // Relative to the estimate, or (a product of inertia, a friction coefficient, whose
        // value may be zero) to a size of its kind, named.
        let of = if b.size == b.estimate.abs() {
            String::new()
        } else {
            format!(" of {:.1e} {}", b.size, b.unit)
        };
        let _ = writeln!(
            s,
            "  {}{}  {:>13.6e} ± {:.2e} {} ({:.1} %{of})  (prior {:.6e}, written {:.6e}){verdict}",
            b.combination,
            " ".repeat(pad),
            b.estimate,
            b.std,
            b.unit,
            100.0 * b.relative_std,
            b.prior,
            b.identified
        );
    }
    if !r.unidentifiable.is_empty() {
        let said: Vec<String> = r
            .unidentifiable
            .iter()
            .map(|&name| {
                let (prior, written) = (r.prior[name], r.identified[name]);
                if prior == 0.0 {
                    format!("{name} written {written:.3e} (prior 0)")
                } else if ((written / prior) - 1.0).abs() <= 0.01 {
                    format!("{name} written at the prior's value (within 1 %)")
                } else {
                    format!("{name} written {}× the prior's", times(written / prior))
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "not identifiable on their own (absorbed into the combinations above, or not moved \
             by the run; the prior decides them with what the combinations need): {}",
            said.join("; ")
        );
    }
    let _ = writeln!(
        s,
        "the least-squares optimum {} physically consistent{}",
        if r.optimum_consistent { "is" } else { "is not" },
        if r.optimum_consistent {
            ""
        } else {
            "; the mechanism written is the consistent fit nearest it"
        }
    );
    if !r.at_floor.is_empty() {
        let _ = writeln!(
            s,
            "at their floor (a thousandth of the prior's): {}: the run pulls them toward zero",
            r.at_floor.join(", ")
        );
    }
    if r.inertia_raised {
        let _ = writeln!(
            s,
            "the platform's inertia was not positive definite; its eigenvalues were raised to a \
             floor and the rest fitted again"
        );
    }
    let _ = writeln!(
        s,
        "residual RMS per leg: prior {} N",
        legs(&r.residual_rms_prior_n)
    );
    let _ = writeln!(
        s,
        "                      identified {} N (least-squares optimum {} N)",
        legs(&r.residual_rms_identified_n),
        legs(&r.residual_rms_base_n)
    );
    let _ = writeln!(s, "parameters (prior → identified):");
    for (name, unit) in PARAMETERS {
        let _ = writeln!(
            s,
            "  {name:<36} {:>13.6e} → {:>13.6e} {unit}",
            r.prior[name], r.identified[name]
        );
    }
    s
}
