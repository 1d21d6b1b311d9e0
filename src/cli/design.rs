//! `prsviz design evaluate` and `prsviz design sweep`: global coupling indices of one design, and
//! of every combination of varied fields.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;

use super::args::{DesignEvaluateArgs, DesignOptimiseArgs, DesignSweepArgs, RegionArgs};
use prsviz_core::design::{self, GlobalIndices, Region, Vary};
use prsviz_core::limits;
use prsviz_core::model::Mechanism;
use prsviz_core::output::{Outputs, write_atomically};

impl RegionArgs {
    /// The region, its cell count bounded.
    fn resolve(&self) -> Result<Region> {
        let crosstalk_gains =
            if self.crosstalk || self.crosstalk_kp.is_some() || self.crosstalk_kd.is_some() {
                let defaults = design::CROSSTALK_GAINS;
                let gains = prsviz_core::simulate::PdGains {
                    kp_n_per_m: self.crosstalk_kp.unwrap_or(defaults.kp_n_per_m),
                    kd_ns_per_m: self.crosstalk_kd.unwrap_or(defaults.kd_ns_per_m),
                };
                use prsviz_core::limits::physical;
                prsviz_core::simulate::plan::check_gains(
                    "--crosstalk-kp",
                    Some(gains.kp_n_per_m),
                    physical::MAX_STIFFNESS_N_PER_M,
                )?;
                prsviz_core::simulate::plan::check_gains(
                    "--crosstalk-kd",
                    Some(gains.kd_ns_per_m),
                    physical::MAX_DAMPING_NS_PER_M,
                )?;
                Some(gains)
            } else {
                None
            };
        let region = Region {
            alpha: self.alpha,
            beta: self.beta,
            z: self.z,
            crosstalk_gains,
        };
        limits::check(
            "the region's cells (α × β × z)",
            region.cells() as u64,
            limits::MAX_REGION_CELLS,
        )?;
        Ok(region)
    }
}

/// `design evaluate`, resolved.
pub struct EvaluateConfig {
    mech: Mechanism,
    region: Region,
    json: bool,
}

impl EvaluateConfig {
    pub fn resolve(args: &DesignEvaluateArgs) -> Result<Self> {
        Ok(Self {
            mech: args.mechanism.load()?,
            region: args.region.resolve()?,
            json: args.json,
        })
    }

    pub fn run(self) -> Result<()> {
        let g = design::evaluate(&self.mech, &self.region);
        // Stopped by a signal, the indices are of the rows done: not printed.
        prsviz_core::interrupt::check(|| "nothing was printed".to_owned())?;
        if self.json {
            #[derive(serde::Serialize)]
            struct Report<'a> {
                mechanism: &'a str,
                #[serde(flatten)]
                indices: &'a GlobalIndices,
            }
            let report = Report {
                mechanism: &self.mech.name,
                indices: &g,
            };
            println!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            print!("{}", table(&self.mech, &self.region, &g));
        }
        Ok(())
    }
}

fn table(mech: &Mechanism, region: &Region, g: &GlobalIndices) -> String {
    let mut s = String::new();
    let deg = |a: f64| a.to_degrees();
    let z = region.z_axis(mech);
    let _ = writeln!(s, "mechanism         {}", mech.name);
    let _ = writeln!(
        s,
        "region            α {:.2}° … {:.2}° ({}), β {:.2}° … {:.2}° ({}), z {:.6} … {:.6} m ({})",
        deg(region.alpha.start),
        deg(region.alpha.stop),
        region.alpha.count,
        deg(region.beta.start),
        deg(region.beta.stop),
        region.beta.count,
        z.start,
        z.stop,
        z.count
    );
    let _ = writeln!(
        s,
        "usable cells      {} of {} (reachable, J regular, every M_i > 0{})",
        g.usable_cells,
        g.cells,
        if prsviz_core::model::RealLimits::apply_to(mech) {
            ", within every limit"
        } else {
            ""
        }
    );
    let v =
        |x: Option<f64>| x.map_or_else(|| "— (no usable cell)".to_owned(), |x| format!("{x:.6e}"));
    let _ = writeln!(s, "usable_fraction   {:.6}", g.usable_fraction);
    let _ = writeln!(s, "ici_mean          {}", v(g.ici_mean));
    let _ = writeln!(s, "ici_max           {}", v(g.ici_max));
    let _ = writeln!(s, "dominance_min_kg  {}", v(g.dominance_min_kg));
    let _ = writeln!(s, "detj_min_m2       {}", v(g.detj_min_m2));
    let _ = writeln!(s, "rho_mean          {}", v(g.rho_mean));
    let _ = writeln!(s, "cond_mean         {}", v(g.cond_mean));
    // A built machine's limits (docs/real-machine.md): the region they allow, over the ideal's.
    if prsviz_core::model::RealLimits::apply_to(mech) {
        let _ = writeln!(
            s,
            "real_fraction     {}",
            g.real_fraction.map_or_else(
                || "— (the ideal machine has no usable cell)".to_owned(),
                |x| format!("{x:.6}")
            )
        );
        let _ = writeln!(
            s,
            "                  (the area every limit allows; removed most by: {})",
            g.limit_removing_most.unwrap_or("none")
        );
    }
    if let Some(gains) = region.crosstalk_gains {
        let x = |x: Option<f64>| {
            x.map_or_else(
                || "— (no usable cell, or a loop that does not settle)".to_owned(),
                |x| format!("{x:.6e}"),
            )
        };
        let _ = writeln!(s, "crosstalk_mean_m  {}", x(g.crosstalk_mean_m));
        let _ = writeln!(s, "crosstalk_max_m   {}", x(g.crosstalk_max_m));
        let _ = writeln!(
            s,
            "                  (linearised, a 1 mm step under slider PD, K_p {} N/m, K_d {} N·s/m)",
            prsviz_core::human::per_leg(&gains.kp_n_per_m, ","),
            prsviz_core::human::per_leg(&gains.kd_ns_per_m, ",")
        );
    }
    s
}

/// `design sweep`, resolved.
pub struct SweepConfig {
    mech: Mechanism,
    vary: Vec<Vary>,
    /// Only the designs that meet every one are written (`--require`).
    requirements: Vec<design::optimise::Requirement>,
    region: Region,
    out: PathBuf,
}

/// Refuses `real_fraction` (`what`: where it was named) for a mechanism without limits: every
/// pose it reaches is allowed, so the index does not apply.
fn real_fraction_applies<'a>(
    mech: &Mechanism,
    names: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Result<()> {
    if prsviz_core::model::RealLimits::apply_to(mech) {
        return Ok(());
    }
    for (what, name) in names {
        if name == design::REAL_FRACTION {
            anyhow::bail!(
                "{what} {name}: mechanism `{}` sets no joint, part or drive limits, so every \
                 pose it reaches is allowed and real_fraction does not apply \
                 (docs/real-machine.md)",
                mech.name
            );
        }
    }
    Ok(())
}

impl SweepConfig {
    pub fn resolve(args: &DesignSweepArgs) -> Result<Self> {
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out)],
        )?;
        let region = args.region.resolve()?;
        let mut designs: u64 = 1;
        for v in &args.vary {
            designs = designs.saturating_mul(v.values.count as u64);
        }
        limits::check(
            "the designs (the product of the counts)",
            designs,
            limits::MAX_DESIGNS,
        )?;
        limits::check(
            "the cells of the whole sweep (designs × region cells)",
            designs.saturating_mul(region.cells() as u64),
            limits::MAX_DESIGN_POSES,
        )?;
        for (i, v) in args.vary.iter().enumerate() {
            if args.vary[..i].iter().any(|w| w.field == v.field) {
                anyhow::bail!("--vary {}: the field is varied twice", v.path);
            }
        }
        let mech = args.mechanism.load()?;
        real_fraction_applies(
            &mech,
            args.require.iter().map(|r| ("--require", r.index.as_str())),
        )?;
        // A requirement on the crosstalk computes it, as the optimiser does.
        let mut region = region;
        if region.crosstalk_gains.is_none()
            && args
                .require
                .iter()
                .any(|r| design::is_crosstalk_index(&r.index))
        {
            region.crosstalk_gains = Some(design::CROSSTALK_GAINS);
        }
        Ok(Self {
            mech,
            vary: args.vary.clone(),
            requirements: args.require.clone(),
            region,
            out: args.out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let total: u64 = self.vary.iter().map(|v| v.values.count as u64).product();
        let bar = if total >= 200 {
            super::progress_bar(total, "designs")
        } else {
            None
        };
        let started = std::time::Instant::now();
        let rows = design::sweep_designs(&self.mech, &self.vary, &self.region, &|done| {
            if let Some(b) = &bar {
                b.set_position(done);
            }
        });
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        prsviz_core::interrupt::check(|| {
            format!(
                "nothing was written to {}",
                prsviz_core::output::describe(&self.out)
            )
        })?;
        let valid = rows.iter().filter(|r| r.result.is_ok()).count();
        // With --require, a design is written where it is valid and meets every requirement.
        let kept = |row: &&design::DesignRow| {
            self.requirements.is_empty()
                || row
                    .result
                    .as_ref()
                    .is_ok_and(|g| self.requirements.iter().all(|r| r.met(g)))
        };
        let written: Vec<&design::DesignRow> = rows.iter().filter(kept).collect();
        write_atomically(&self.out, |out| {
            let mut w = csv::Writer::from_writer(out);
            let names = design::index_names(&self.mech);
            let mut header: Vec<&str> = self.vary.iter().map(|v| v.path.as_str()).collect();
            header.extend(&names);
            header.push("error");
            w.write_record(&header)?;
            for row in &written {
                let mut record: Vec<String> = row.values.iter().map(|v| v.to_string()).collect();
                match &row.result {
                    Ok(g) => {
                        for name in &names {
                            record.push(g.get(name).map_or_else(String::new, |x| x.to_string()));
                        }
                        record.push(String::new());
                    }
                    Err(e) => {
                        record.extend(names.iter().map(|_| String::new()));
                        record.push(e.to_string());
                    }
                }
                w.write_record(&record)?;
            }
            w.flush()?;
            Ok(())
        })?;
        let left_out = if self.requirements.is_empty() {
            String::new()
        } else {
            format!(
                "; {} of the {valid} valid met every --require, the others left out",
                written.len(),
            )
        };
        eprintln!(
            "wrote {} of {} designs ({} valid{left_out}) to {} in {:.2} s",
            written.len(),
            rows.len(),
            valid,
            prsviz_core::output::describe(&self.out),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}

/// `design optimise`, resolved.
pub struct OptimiseConfig {
    mech: Mechanism,
    bounds: Vec<design::optimise::Bound>,
    index: String,
    maximise: bool,
    requirements: Vec<design::optimise::Requirement>,
    options: design::optimise::OptimiseOptions,
    region: Region,
    out: PathBuf,
    log: PathBuf,
}

impl OptimiseConfig {
    pub fn resolve(args: &DesignOptimiseArgs) -> Result<Self> {
        let region = args.region.resolve()?;
        for (i, b) in args.vary.iter().enumerate() {
            if args.vary[..i].iter().any(|c| c.field == b.field) {
                anyhow::bail!("--vary {}: the field is varied twice", b.path);
            }
        }
        let (index, maximise) = match (&args.minimise, &args.maximise) {
            (Some(i), None) => (i.clone(), false),
            (None, Some(i)) => (i.clone(), true),
            _ => anyhow::bail!("give one of --minimise INDEX or --maximise INDEX"),
        };
        let log = match &args.log {
            Some(log) => log.clone(),
            None if prsviz_core::output::is_stdout(&args.out) => anyhow::bail!(
                "--out - writes the design to standard output: give its convergence log a file \
                 with --log FILE"
            ),
            None => args.out.with_extension("csv"),
        };
        prsviz_core::output::check_distinct(
            &super::inputs(&args.mechanism, None),
            &[("--out", &args.out), ("--log", &log)],
        )?;
        let mech = args.mechanism.load()?;
        // real_fraction is an index only of a mechanism with limits.
        real_fraction_applies(
            &mech,
            std::iter::once(("the objective", index.as_str()))
                .chain(args.require.iter().map(|r| ("--require", r.index.as_str()))),
        )?;
        Ok(Self {
            mech,
            bounds: args.vary.clone(),
            index,
            maximise,
            requirements: args.require.clone(),
            options: design::optimise::OptimiseOptions {
                seed: args.seed,
                samples: args.samples as usize,
                starts: args.starts as usize,
                ..Default::default()
            },
            region,
            out: args.out.clone(),
            log,
        })
    }

    pub fn run(self) -> Result<()> {
        let started = std::time::Instant::now();
        let problem = design::optimise::Problem {
            base: &self.mech,
            bounds: &self.bounds,
            region: &self.region,
            index: &self.index,
            maximise: self.maximise,
            requirements: &self.requirements,
        };
        let best = design::optimise::optimise(&problem, &self.options);
        // A signal ends the optimiser at its next evaluation: nothing is written.
        prsviz_core::interrupt::check(|| "nothing was written".to_owned())?;
        let best = best.map_err(|e| anyhow::anyhow!("design optimise: {e}"))?;
        if !best.feasible {
            anyhow::bail!(
                "no design in the box meets every --require (the closest: {}); nothing was \
                 written",
                assignments(&self.bounds, &best.values)
            );
        }
        let mut m = best.mechanism.clone();
        let goal = if self.maximise {
            "maximises"
        } else {
            "minimises"
        };
        m.name = format!("{} (optimised)", self.mech.name);
        m.description = format!(
            "{goal} {} = {} over the region; {}",
            self.index,
            prsviz_core::human::Num(best.indices.get(&self.index).unwrap_or(f64::NAN)),
            assignments(&self.bounds, &best.values)
        );
        // The design and its log are written together, or neither is.
        let mut outputs = Outputs::new();
        outputs.add(&self.out, |out| {
            out.write_all(m.to_toml().as_bytes())?;
            Ok(())
        });
        outputs.add(&self.log, |out| {
            let mut w = csv::Writer::from_writer(out);
            let mut header = vec!["evaluation".to_owned(), "phase".to_owned()];
            header.extend(self.bounds.iter().map(|b| b.path.clone()));
            header.extend(["cost".to_owned(), "best_cost".to_owned()]);
            w.write_record(&header)?;
            for row in &best.log {
                let mut r = vec![row.evaluation.to_string(), row.phase.clone()];
                r.extend(row.values.iter().map(|v| v.to_string()));
                r.extend([row.cost.to_string(), row.best_cost.to_string()]);
                w.write_record(&r)?;
            }
            w.flush()?;
            Ok(())
        });
        outputs.write()?;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "best design ({} evaluations, {:.2} s):",
            best.log.len(),
            started.elapsed().as_secs_f64(),
        );
        for (b, v) in self.bounds.iter().zip(&best.values) {
            let _ = writeln!(s, "  {} = {}", b.path, prsviz_core::human::Num(*v));
        }
        for name in design::index_names(&self.mech) {
            let v = best.indices.get(name);
            let _ = writeln!(
                s,
                "  {name:<17} {}",
                v.map_or_else(|| "—".to_owned(), |x| format!("{x:.6e}"))
            );
        }
        let _ = write!(
            s,
            "wrote {} and the convergence log {}",
            prsviz_core::output::describe(&self.out),
            prsviz_core::output::describe(&self.log)
        );
        eprintln!("{s}");
        Ok(())
    }
}

/// `path = value, …` of the fields and the values found for them.
fn assignments(bounds: &[design::optimise::Bound], values: &[f64]) -> String {
    bounds
        .iter()
        .zip(values)
        .map(|(b, v)| format!("{} = {}", b.path, prsviz_core::human::Num(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}
