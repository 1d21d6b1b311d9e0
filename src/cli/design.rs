//! `prsviz design evaluate` and `prsviz design sweep`: global coupling indices of one design, and
//! of every combination of varied fields.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;

use super::args::{DesignEvaluateArgs, DesignSweepArgs, RegionArgs};
use crate::design::{self, GlobalIndices, INDEX_NAMES, Region, Vary};
use crate::limits;
use crate::model::Mechanism;
use crate::output::write_atomically;

impl RegionArgs {
    /// The region, its cell count bounded.
    fn resolve(&self) -> Result<Region> {
        let region = Region {
            alpha: self.alpha,
            beta: self.beta,
            z: self.z,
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
        "usable cells      {} of {} (reachable, J regular, every M_i > 0)",
        g.usable_cells, g.cells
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
    s
}

/// `design sweep`, resolved.
pub struct SweepConfig {
    mech: Mechanism,
    vary: Vec<Vary>,
    region: Region,
    out: PathBuf,
}

impl SweepConfig {
    pub fn resolve(args: &DesignSweepArgs) -> Result<Self> {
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
        Ok(Self {
            mech: args.mechanism.load()?,
            vary: args.vary.clone(),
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
        crate::interrupt::check(|| {
            format!(
                "interrupted: nothing was written to {}",
                crate::output::describe(&self.out)
            )
        })?;
        let valid = rows.iter().filter(|r| r.result.is_ok()).count();
        write_atomically(&self.out, |out| {
            let mut w = csv::Writer::from_writer(out);
            let mut header: Vec<&str> = self.vary.iter().map(|v| v.path.as_str()).collect();
            header.extend(INDEX_NAMES);
            header.push("error");
            w.write_record(&header)?;
            for row in &rows {
                let mut record: Vec<String> = row.values.iter().map(|v| v.to_string()).collect();
                match &row.result {
                    Ok(g) => {
                        for name in INDEX_NAMES {
                            record.push(g.get(name).map_or_else(String::new, |x| x.to_string()));
                        }
                        record.push(String::new());
                    }
                    Err(e) => {
                        record.extend(INDEX_NAMES.iter().map(|_| String::new()));
                        record.push(e.to_string());
                    }
                }
                w.write_record(&record)?;
            }
            w.flush()?;
            Ok(())
        })?;
        eprintln!(
            "wrote {} designs ({} valid) to {} in {:.2} s",
            rows.len(),
            valid,
            crate::output::describe(&self.out),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    }
}
