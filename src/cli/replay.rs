//! `prsviz replay`: a measured run replayed on the model.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow};

use super::args::{ReplayArgs, RunArgs};
use prsviz_core::measured::replay::{Motion, Replay, ReplayOptions, replay};
use prsviz_core::measured::smooth::LocalPolynomial;
use prsviz_core::measured::{ColumnMap, MeasuredRun};
use prsviz_core::model::Mechanism;
use prsviz_core::output::{describe, is_stdout};

/// `replay`, resolved: the run read and checked, the settings valid.
pub struct ReplayConfig {
    mech: Mechanism,
    run: MeasuredRun,
    options: ReplayOptions,
    data: PathBuf,
    out: PathBuf,
    plot: Option<(PathBuf, (u32, u32))>,
    trajectory_out: Option<PathBuf>,
    commanded_out: Option<PathBuf>,
}

/// KEY=VALUE of a repeatable flag, or an error naming it.
fn pair<'a>(flag: &str, text: &'a str) -> Result<(&'a str, &'a str)> {
    text.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| anyhow!("{flag} `{text}`: expected KEY=VALUE"))
}

fn number(flag: &str, text: &str, value: &str) -> Result<f64> {
    value
        .parse()
        .map_err(|_| anyhow!("{flag} `{text}`: `{value}` is not a number"))
}

/// A measured run read through its column map and checked, with its smoothing: what
/// `replay` and `identify` both start from.
pub(super) struct LoadedRun {
    pub run: MeasuredRun,
    pub options: ReplayOptions,
}

impl LoadedRun {
    /// Reads `args`' run for `mech`; `outputs` are the command's outputs, which must be
    /// distinct from the inputs and from each other.
    pub fn resolve(
        args: &RunArgs,
        mechanism: &super::args::MechanismArgs,
        outputs: &[(&str, &Path)],
    ) -> Result<(Mechanism, Self)> {
        let mut inputs = super::inputs(mechanism, None);
        if !is_stdout(&args.data) {
            inputs.push(("--data", args.data.as_path()));
        }
        // Without --columns, the map beside the data (`run.columns.toml`) where there is one.
        let data = (!is_stdout(&args.data)).then_some(args.data.as_path());
        let (mut map, columns) = ColumnMap::for_run(data, args.columns.as_deref())?;
        if let Some(c) = &columns {
            if args.columns.is_none() {
                eprintln!("column map {} (beside the data)", c.display());
            }
            inputs.push(("--columns", c.as_path()));
        }
        prsviz_core::output::check_distinct(&inputs, outputs)?;
        let mech = mechanism.load()?;
        for text in &args.column {
            let (k, v) = pair("--column", text)?;
            map.set_name(k, v, &format!("--column `{text}`"))?;
        }
        for text in &args.scale {
            let (k, v) = pair("--scale", text)?;
            map.set_scale(k, number("--scale", text, v)?, &format!("--scale `{text}`"))?;
        }
        for text in &args.offset {
            let (k, v) = pair("--offset", text)?;
            map.set_offset(
                k,
                number("--offset", text, v)?,
                &format!("--offset `{text}`"),
            )?;
        }
        let options = ReplayOptions {
            smoothing: LocalPolynomial {
                window_secs: args.window,
                degree: args.degree,
            },
            ..Default::default()
        };
        options
            .smoothing
            .validate()
            .map_err(|e| anyhow!("--degree/--window: {e}"))?;
        let run = read_run(&args.data, &map, &mech)?;
        Ok((mech, Self { run, options }))
    }
}

impl ReplayConfig {
    pub fn resolve(args: &ReplayArgs) -> Result<Self> {
        if let Some(p) = &args.plot {
            prsviz_plot::Format::of(p)?;
        }
        let outputs: Vec<(&str, &Path)> = [
            ("--out", Some(args.out.as_path())),
            ("--plot", args.plot.as_deref()),
            ("--trajectory-out", args.trajectory_out.as_deref()),
            ("--commanded-out", args.commanded_out.as_deref()),
        ]
        .into_iter()
        .filter_map(|(what, p)| p.map(|p| (what, p)))
        .collect();
        let (mech, loaded) = LoadedRun::resolve(&args.run, &args.mechanism, &outputs)?;
        Ok(Self {
            mech,
            run: loaded.run,
            options: loaded.options,
            data: args.run.data.clone(),
            out: args.out.clone(),
            plot: args.plot.clone().map(|p| (p, args.size)),
            trajectory_out: args.trajectory_out.clone(),
            commanded_out: args.commanded_out.clone(),
        })
    }

    pub fn run(self) -> Result<()> {
        let Self {
            mech,
            run,
            options,
            data,
            out,
            plot,
            trajectory_out,
            commanded_out,
        } = self;
        // Every row is computed, and the figure drawn, before anything is written: a sample
        // that fails leaves no file, and the CSV and the figure are written together.
        let replayed = replay(&mech, &run, &options)?;
        let header = replayed.header();
        // The rows are written from the replay itself, not from a copy of them (a long run's
        // rows are gigabytes).
        let rows = &replayed.rows;
        let mut outputs = prsviz_core::output::Outputs::new();
        outputs.add(
            &out,
            Box::new(move |w: &mut dyn std::io::Write| {
                let mut w = csv::Writer::from_writer(w);
                w.write_record(&header)?;
                for row in rows {
                    w.write_record(Replay::values(row).iter().map(|v| v.to_string()))?;
                }
                w.flush()?;
                Ok(())
            }),
        );
        if let Some((path, (width, height))) = &plot {
            let file = data
                .file_name()
                .map_or_else(|| describe(&data), |f| f.to_string_lossy().into_owned());
            let subtitle = format!("`{}`, {file}", mech.name);
            outputs.add(
                path,
                prsviz_plot::replay_picture(&replayed, &subtitle, *width, *height, path)?,
            );
        }
        let stem = data.file_stem().map_or_else(
            || "measured".to_owned(),
            |f| f.to_string_lossy().into_owned(),
        );
        for (path, motion, name) in [
            (&trajectory_out, Motion::Measured, stem.clone()),
            (
                &commanded_out,
                Motion::Commanded,
                format!("{stem} commanded"),
            ),
        ] {
            let Some(path) = path else { continue };
            let text = replayed.to_trajectory_toml(&mech, motion, &name, &describe(&data))?;
            // It must load as every command will load it.
            prsviz_core::trajectory::TrajectoryFile::from_toml_str(&text, "the measured motion")?;
            outputs.add(
                path,
                Box::new(move |w: &mut dyn std::io::Write| Ok(w.write_all(text.as_bytes())?)),
            );
        }
        outputs.write()?;
        let mut summary = format!(
            "replayed {} samples of {} (smoothing window {} s, degree {})",
            replayed.rows.len(),
            describe(&data),
            prsviz_core::human::Num(replayed.window_secs),
            options.smoothing.degree
        );
        if let Some(rms) = replayed.residual_rms_n() {
            summary += &format!(
                "; residual τ_measured − τ_model RMS {:.4e}, {:.4e}, {:.4e} N",
                rms.x, rms.y, rms.z
            );
        }
        let also: String = plot
            .map(|(p, _)| p)
            .into_iter()
            .chain(trajectory_out)
            .chain(commanded_out)
            .map(|p| format!(" and {}", describe(&p)))
            .collect();
        eprintln!("{summary}; wrote {}{also}", describe(&out));
        Ok(())
    }
}

fn read_run(path: &Path, map: &ColumnMap, mech: &Mechanism) -> Result<MeasuredRun> {
    if is_stdout(path) {
        return Ok(MeasuredRun::read_csv(
            std::io::stdin().lock(),
            "<stdin>",
            map,
            mech,
        )?);
    }
    Ok(MeasuredRun::read_file(path, map, mech)?)
}
