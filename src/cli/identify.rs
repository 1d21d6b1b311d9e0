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
}

impl IdentifyConfig {
    pub fn resolve(args: &IdentifyArgs) -> Result<Self> {
        let (prior, loaded) =
            LoadedRun::resolve(&args.run, &args.mechanism, &[("--out", args.out.as_path())])?;
        Ok(Self {
            prior,
            loaded,
            data: args.run.data.clone(),
            out: args.out.clone(),
            json: args.json,
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            prior,
            loaded,
            data,
            out,
            json,
        } = self;
        let replayed = replay(&prior, &loaded.run, &loaded.options)?;
        let id = identify(&prior, &replayed, &IdentifyOptions::default())?;
        let mut mech = id.mechanism.clone();
        mech.name = format!("{} (identified)", prior.name);
        mech.description = format!(
            "{}'s geometry with masses, inertias and friction identified by prsviz from {}",
            prior.name,
            describe(&data)
        );
        let text = mech.to_toml();
        write_atomically(&out, |w| Ok(w.write_all(text.as_bytes())?))?;
        let report = id.report();
        if json {
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", table(&report, replayed.window_secs));
        }
        eprintln!("wrote the identified mechanism to {}", describe(&out));
        Ok(())
    }
}

/// The report as text.
fn table(r: &IdentifyReport, window_secs: f64) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let legs = |v: &[f64; 3]| format!("{:.4e}, {:.4e}, {:.4e}", v[0], v[1], v[2]);
    let _ = writeln!(
        s,
        "{} samples (a half smoothing window, {:.4} s, from either end left out)",
        r.samples,
        0.5 * window_secs
    );
    let _ = writeln!(
        s,
        "each leg's noise (first, unweighted fit): {} N",
        legs(&r.leg_sigma_n)
    );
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
        let _ = writeln!(
            s,
            "  {}{}  {:>13.6e} ± {:.2e} {}  (prior {:.6e}, identified {:.6e})",
            b.combination,
            " ".repeat(pad),
            b.estimate,
            b.std,
            b.unit,
            b.prior,
            b.identified
        );
    }
    if !r.unidentifiable.is_empty() {
        let _ = writeln!(
            s,
            "not identifiable on their own (absorbed above, or not moved by the run; kept near \
             the prior): {}",
            r.unidentifiable.join(", ")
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
