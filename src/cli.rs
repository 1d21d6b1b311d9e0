//! The command line: raw arguments become a validated configuration, then a command runs.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Args, Parser, Subcommand};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::export::ExportRecord;
use crate::model::mechanism::PRESETS;
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use crate::output::write_atomically;
use crate::sweep::{self, Axis};
use crate::trajectory::check::CheckOptions;
use crate::trajectory::{self, Trajectory, TrajectoryFile};

/// prsviz: kinematics, dynamics and inertia coupling of the 3-PRS parallel mechanism.
///
/// Angles are radians; a `deg` suffix gives degrees (`-10deg`). Lengths are metres.
#[derive(Parser, Debug)]
#[command(name = "prsviz", version, about, long_about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the interactive visualiser (also what `prsviz` alone does).
    View(ViewArgs),
    /// Everything at one pose: parasitic motion, slider heights, J, det J, M, M_g, ICI, M_i.
    Pose(PoseArgs),
    /// Sample a trajectory into CSV: positions, slider motion, forces, coupling.
    Export(ExportArgs),
    /// Analyse a grid of poses into CSV, in parallel.
    ///
    /// Everything but the slider heights is independent of z (the rails are vertical), so each
    /// (α, β) cell is analysed once and reused for every z of the grid.
    Sweep(SweepArgs),
    /// List the shipped mechanism presets.
    Presets,
    /// List the built-in trajectories with their descriptions.
    Trajectories,
    /// Render the mechanism to PNG: one still of a pose, or the frames of a trajectory.
    ///
    /// With --trajectory, writes DIR/frame_00000.png, … (each atomically; PNG encoding runs on
    /// worker threads beside the rendering) and optionally an animated GIF. Without it, renders
    /// the pose --alpha/--beta/--z to the file --out. Links and sliders are coloured by their
    /// leg's live ICI (viridis, with a colour bar). Needs a GPU or Mesa's lavapipe.
    Render(RenderArgs),
    /// Plot the paper's figures and workspace maps to PNG or SVG, with the data beside as CSV.
    Plot(PlotArgs),
    /// Regenerate every figure of the paper with the corrected model, plus workspace maps, and
    /// a REPORT.md that sets the paper's numbers beside ours for both presets.
    Reproduce(ReproduceArgs),
    /// Validate a trajectory: sample it densely and report every interval of t where it is not
    /// finite, a leg cannot reach, J is (near-)singular or M_i ≤ 0.
    ///
    /// Exits 1 when the trajectory is unusable (not finite, unreachable, J singular); near-singular
    /// J and M_i ≤ 0 are warnings, since the motion is fine but the ICI means nothing there.
    Check(CheckArgs),
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A built-in trajectory or a trajectory file; without it, one still of a pose.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Frames over [0, duration], both ends included; default duration × the file's fps.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub frames: Option<u64>,
    /// The pose of the still.
    #[command(flatten)]
    pub pose: PoseCoords,
    /// Frame size in pixels.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// The still's PNG file, or the folder of a trajectory's frames.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write an animated GIF of the trajectory.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Width of the GIF in pixels (its height follows the frame's aspect).
    #[arg(long, default_value = "640")]
    pub gif_width: u32,
    /// Camera azimuth about +Z from +X, degrees.
    #[arg(long, default_value = "75", allow_hyphen_values = true)]
    pub azimuth: f32,
    /// Camera elevation above the base plane, degrees.
    #[arg(long, default_value = "24", allow_hyphen_values = true)]
    pub elevation: f32,
    /// Camera distance from the target (m); default frames the mechanism.
    #[arg(long)]
    pub distance: Option<f32>,
    /// The point looked at, `X,Y,Z` in metres; default the mechanism's middle.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub target: Option<[f32; 3]>,
    /// Orthographic projection instead of perspective.
    #[arg(long)]
    pub ortho: bool,
    /// The ICI range of the colour map, `MIN:MAX`.
    #[arg(long, default_value = "0:0.6", value_parser = parse_range)]
    pub ici_range: (f64, f64),
    /// Leave out the text (t, α, β, z, per-leg values); the colour bar stays.
    #[arg(long)]
    pub no_text: bool,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

/// Parses `WxH`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not a size WIDTHxHEIGHT such as 1280x720");
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(format!("`{s}`: each side must be 16 to 8192 pixels"));
    }
    Ok((w, h))
}

/// Parses `X,Y,Z`.
pub fn parse_point(s: &str) -> Result<[f32; 3], String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{s}` is not a point X,Y,Z"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(format!("`{s}` is not a point X,Y,Z")),
    }
}

/// Parses `MIN:MAX` with MIN < MAX.
pub fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("`{s}` is not a range MIN:MAX");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(format!("`{s}`: MIN must be below MAX"));
    }
    Ok((a, b))
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// What to plot.
    #[arg(value_enum)]
    pub kind: crate::plot::PlotKind,
    /// The figure: `.png` or `.svg`; its data goes beside it as `.csv`.
    #[arg(long)]
    pub out: PathBuf,
    /// For `sliders` and `forces`: a built-in trajectory or a file.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Trajectory samples (default: the file's `samples`, else 301).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
    pub samples: Option<u64>,
    /// α: a value or START:STOP:COUNT (rad, or with `deg`); default per kind (README).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// β: a value or START:STOP:COUNT.
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// z (m): a value or START:STOP:COUNT.
    #[arg(long, allow_hyphen_values = true)]
    pub z: Option<String>,
    /// `ici-map` of one leg (1–3) instead of the largest ICI.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub leg: Option<u8>,
    /// Figure size in pixels (SVG too: its user units).
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// The folder for the figures, their CSVs and REPORT.md.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug, Default)]
pub struct ViewArgs {
    /// Start with this trajectory loaded (a built-in name or a file).
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Start playing the trajectory at once.
    #[arg(long)]
    pub play: bool,
    /// Close after SECS seconds and print the frame rate (measurements, tests).
    #[arg(long, value_name = "SECS")]
    pub exit_after: Option<f64>,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// A trajectory file (or a built-in name).
    pub trajectory: String,
    /// Samples over [0, duration], both ends included.
    #[arg(long, default_value = "2001", value_parser = clap::value_parser!(u64).range(2..=100_000_000))]
    pub samples: u64,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug, Clone, Default)]
pub struct MechanismArgs {
    /// A shipped mechanism (see `prsviz presets`); default `paper`.
    #[arg(long, value_name = "NAME", conflicts_with = "mechanism")]
    pub preset: Option<String>,
    /// A mechanism TOML file (format: README, "Mechanism files").
    #[arg(long, value_name = "FILE")]
    pub mechanism: Option<PathBuf>,
}

impl MechanismArgs {
    pub fn load(&self) -> Result<Mechanism> {
        Ok(match (&self.preset, &self.mechanism) {
            (_, Some(path)) => Mechanism::from_file(path)?,
            (Some(name), None) => Mechanism::preset(name)?,
            (None, None) => Mechanism::paper(),
        })
    }
}

/// α, β and z on the command line.
#[derive(Args, Debug, Clone, Copy)]
pub struct PoseCoords {
    /// Tilt α about X (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse_angle)]
    pub alpha: f64,
    /// Tilt β about Y (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse_angle)]
    pub beta: f64,
    /// Platform height z (m); default the mechanism's home height.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_length)]
    pub z: Option<f64>,
}

impl PoseCoords {
    pub fn pose(&self, mech: &Mechanism) -> Pose {
        Pose::new(
            self.alpha,
            self.beta,
            self.z.unwrap_or(mech.geometry.home_z_m),
        )
    }
}

#[derive(Args, Debug)]
pub struct PoseArgs {
    #[command(flatten)]
    pub pose: PoseCoords,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// A built-in trajectory (see `prsviz trajectories`) or a trajectory file.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: String,
    /// Number of rows over [0, duration], both ends included; default the file's `samples`, or 301.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub samples: Option<u64>,
    /// Output CSV file; written whole or not at all.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// α: a value or START:STOP:COUNT, both ends included (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub alpha: String,
    /// β: a value or START:STOP:COUNT.
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub beta: String,
    /// z (m): a value or START:STOP:COUNT; default the home height.
    #[arg(long, allow_hyphen_values = true)]
    pub z: Option<String>,
    /// Output CSV file; written whole or not at all.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

/// Parses an angle: radians, or degrees with a `deg` suffix.
pub fn parse_angle(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (number, degrees) = match t.strip_suffix("deg") {
        Some(n) => (n.trim(), true),
        None => (t.strip_suffix("rad").unwrap_or(t).trim(), false),
    };
    let v: f64 = number
        .parse()
        .map_err(|_| format!("`{s}` is not an angle (radians, or degrees as `10deg`)"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite angle"));
    }
    Ok(if degrees { v.to_radians() } else { v })
}

/// Parses a length in metres.
pub fn parse_length(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v: f64 = t
        .strip_suffix('m')
        .unwrap_or(t)
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a length in metres"))?;
    if !v.is_finite() {
        return Err(format!("`{s}` is not a finite length"));
    }
    Ok(v)
}

/// Parses a sweep axis `VALUE` or `START:STOP:COUNT`.
pub fn parse_axis(name: &str, spec: &str, value: fn(&str) -> Result<f64, String>) -> Result<Axis> {
    let parts: Vec<&str> = spec.split(':').collect();
    let bad = |why: String| anyhow!("--{name} `{spec}`: {why}");
    match parts.as_slice() {
        [v] => Ok(Axis::single(value(v).map_err(bad)?)),
        [a, b, n] => {
            let count: usize = n
                .trim()
                .parse()
                .map_err(|_| bad(format!("COUNT `{n}` is not a whole number")))?;
            if count == 0 {
                return Err(bad("COUNT must be at least 1".into()));
            }
            let start = value(a).map_err(bad)?;
            let stop = value(b).map_err(bad)?;
            if count == 1 && start != stop {
                return Err(bad("COUNT 1 needs START = STOP".into()));
            }
            Ok(Axis { start, stop, count })
        }
        _ => Err(bad("expected a value or START:STOP:COUNT".into())),
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => view(&ViewArgs::default()),
        Some(Command::View(args)) => view(&args),
        Some(Command::Pose(args)) => pose(&args),
        Some(Command::Export(args)) => export(&args),
        Some(Command::Sweep(args)) => run_sweep(&args),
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
        Some(Command::Check(args)) => check(&args),
        Some(Command::Render(args)) => render(&args),
        Some(Command::Plot(args)) => plot(&args),
        Some(Command::Reproduce(args)) => {
            let written = crate::reproduce::reproduce(&args.out)?;
            eprintln!("wrote {} files to {}", written, args.out.display());
            Ok(())
        }
    }
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Everything `pose` reports, for JSON.
#[derive(Serialize)]
struct PoseReport {
    mechanism: String,
    alpha_rad: f64,
    beta_rad: f64,
    z_m: f64,
    x_m: f64,
    y_m: f64,
    gamma_rad: f64,
    slider_heights_m: [f64; 3],
    link_angles_rad: [f64; 3],
    platform_points_m: [[f64; 3]; 3],
    sliders_m: [[f64; 3]; 3],
    jacobian: [[f64; 3]; 3],
    det_j: f64,
    mass_matrix: [[f64; 3]; 3],
    joint_mass_matrix: [[f64; 3]; 3],
    gravity: [f64; 3],
    static_forces_n: [f64; 3],
    delta: [f64; 3],
    ici: [f64; 3],
    dominance_kg: [f64; 3],
    near_singular: bool,
    dominance_fails: [bool; 3],
    ici_valid: bool,
}

impl PoseReport {
    fn new(mech: &Mechanism, a: &StaticAnalysis) -> Self {
        let k = &a.kinematics;
        let c = &a.coupling;
        Self {
            mechanism: mech.name.clone(),
            alpha_rad: k.pose.alpha_rad,
            beta_rad: k.pose.beta_rad,
            z_m: k.pose.z_m,
            // `+ 0.0` turns the −0 of the home pose into 0.
            x_m: k.platform.x_m + 0.0,
            y_m: k.platform.y_m + 0.0,
            gamma_rad: k.platform.gamma_rad + 0.0,
            slider_heights_m: arr(&k.slider_heights_m()),
            link_angles_rad: std::array::from_fn(|i| k.legs[i].link_angle_rad(&mech.legs()[i])),
            platform_points_m: k.legs.map(|l| arr(&l.platform_point_m)),
            sliders_m: k.legs.map(|l| arr(&l.slider_m)),
            jacobian: rows(&k.jacobian),
            det_j: c.det_j,
            mass_matrix: rows(&a.mass_matrix),
            joint_mass_matrix: rows(&a.joint_mass),
            gravity: arr(&a.gravity),
            static_forces_n: arr(&a.joint_gravity),
            delta: c.delta,
            ici: c.ici,
            dominance_kg: c.dominance_kg,
            near_singular: c.near_singular,
            dominance_fails: std::array::from_fn(|i| c.dominance_fails(i)),
            ici_valid: c.is_valid(),
        }
    }
}

fn pose(args: &PoseArgs) -> Result<()> {
    let mech = args.mechanism.load()?;
    let pose = args.pose.pose(&mech);
    let analysis =
        StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).with_context(|| {
            format!(
                "pose α = {} rad ({:.4}°), β = {} rad ({:.4}°), z = {} m is not usable",
                pose.alpha_rad,
                pose.alpha_rad.to_degrees(),
                pose.beta_rad,
                pose.beta_rad.to_degrees(),
                pose.z_m
            )
        })?;
    let report = PoseReport::new(&mech, &analysis);
    let text = if args.json {
        serde_json::to_string_pretty(&report)? + "\n"
    } else {
        pose_table(&mech, &report)
    };
    std::io::stdout().write_all(text.as_bytes())?;
    Ok(())
}

fn matrix_lines(out: &mut String, title: &str, m: &[[f64; 3]; 3]) {
    let _ = writeln!(out, "{title}");
    for row in m {
        let _ = writeln!(
            out,
            "  [{:>14.6e} {:>14.6e} {:>14.6e} ]",
            row[0], row[1], row[2]
        );
    }
}

fn pose_table(mech: &Mechanism, r: &PoseReport) -> String {
    let mut s = String::new();
    let deg = f64::to_degrees;
    let _ = writeln!(s, "mechanism  {}", mech.name);
    let _ = writeln!(
        s,
        "pose       α = {:.9} rad ({:.4}°)   β = {:.9} rad ({:.4}°)   z = {:.9} m",
        r.alpha_rad,
        deg(r.alpha_rad),
        r.beta_rad,
        deg(r.beta_rad),
        r.z_m
    );
    let _ = writeln!(
        s,
        "parasitic  x = {:.6e} m   y = {:.6e} m   γ = {:.6e} rad ({:.4}°)",
        r.x_m,
        r.y_m,
        r.gamma_rad,
        deg(r.gamma_rad)
    );
    let _ = writeln!(s, "\n{:<22}{:>16}{:>16}{:>16}", "leg", 1, 2, 3);
    let row = |s: &mut String, name: &str, v: [f64; 3]| {
        let _ = writeln!(s, "{name:<22}{:>16.9}{:>16.9}{:>16.9}", v[0], v[1], v[2]);
    };
    row(&mut s, "slider h (m)", r.slider_heights_m);
    row(&mut s, "link angle (°)", r.link_angles_rad.map(deg));
    row(&mut s, "static force τ (N)", r.static_forces_n);
    row(&mut s, "δ", r.delta);
    row(&mut s, "ICI", r.ici);
    row(&mut s, "M_i (kg)", r.dominance_kg);
    s.push('\n');
    matrix_lines(&mut s, "J = ∂h/∂(α, β, z)  (m/rad, m/rad, 1)", &r.jacobian);
    let _ = writeln!(
        s,
        "det J = {:.9e} m²   (home value (3√3/2) r² = {:.9e})\n",
        r.det_j,
        mech.home_det_j()
    );
    matrix_lines(
        &mut s,
        "M  (generalised mass matrix, q0 = α, β, z)",
        &r.mass_matrix,
    );
    s.push('\n');
    matrix_lines(
        &mut s,
        "M_g = J⁻ᵀ M J⁻¹  (joint space, kg)",
        &r.joint_mass_matrix,
    );
    s.push('\n');
    if r.ici_valid {
        let _ = writeln!(
            s,
            "status     ICI valid: J regular and M_i > 0 for every leg"
        );
    } else {
        if r.near_singular {
            let _ = writeln!(
                s,
                "WARNING    J is near-singular: the ICI is not meaningful here"
            );
        }
        for (i, fails) in r.dominance_fails.iter().enumerate() {
            if *fails {
                let _ = writeln!(
                    s,
                    "WARNING    leg {}: M_{} = {:.6e} ≤ 0, M_g is not diagonally dominant",
                    i + 1,
                    i + 1,
                    r.dominance_kg[i]
                );
            }
        }
    }
    s
}

fn export(args: &ExportArgs) -> Result<()> {
    use rayon::prelude::*;
    let mech = args.mechanism.load()?;
    let traj = trajectory::resolve(&args.trajectory)?;
    let samples = args.samples.or(traj.samples_hint()).unwrap_or(301) as usize;
    validate(&mech, &traj, samples)?;
    let times = traj.sample_times(samples);
    // Every sample is computed before anything is written, so a bad one leaves no file.
    let records: Vec<Result<ExportRecord>> = times
        .par_iter()
        .map(|&t| ExportRecord::at(&mech, &traj, t))
        .collect();
    let mut good = Vec::with_capacity(records.len());
    for r in records {
        good.push(r.with_context(|| {
            format!(
                "trajectory `{}` leaves the workspace; nothing was written",
                traj.name()
            )
        })?);
    }
    write_atomically(&args.out, |out| {
        let mut w = csv::Writer::from_writer(out);
        for r in &good {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    })?;
    eprintln!(
        "wrote {} rows of `{}` to {}",
        good.len(),
        traj.name(),
        args.out.display()
    );
    Ok(())
}

/// Validates a trajectory before use, densely (at least 2001 samples, or every exported one):
/// errors stop the command with every bad interval listed; warnings are printed and it goes on.
fn validate(mech: &Mechanism, traj: &TrajectoryFile, samples: usize) -> Result<()> {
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
        bail!(msg);
    }
    for w in report.warnings() {
        eprintln!("warning: trajectory `{}`: {w}", traj.name());
    }
    Ok(())
}

fn check(args: &CheckArgs) -> Result<()> {
    let mech = args.mechanism.load()?;
    let traj = trajectory::resolve(&args.trajectory)?;
    let report = trajectory::check::check(
        &mech,
        &traj,
        &CheckOptions {
            samples: args.samples as usize,
            ..CheckOptions::default()
        },
    );
    print!("{report}");
    if report.is_usable() {
        Ok(())
    } else {
        bail!(
            "trajectory `{}` is not usable with mechanism `{}`",
            traj.name(),
            mech.name
        )
    }
}

fn run_sweep(args: &SweepArgs) -> Result<()> {
    let mech = args.mechanism.load()?;
    let alpha = parse_axis("alpha", &args.alpha, parse_angle)?;
    let beta = parse_axis("beta", &args.beta, parse_angle)?;
    let z = match &args.z {
        Some(spec) => parse_axis("z", spec, parse_length)?,
        None => Axis::single(mech.geometry.home_z_m),
    };
    let total = (alpha.count as u64)
        .checked_mul(beta.count as u64)
        .and_then(|n| n.checked_mul(z.count as u64))
        .filter(|&n| n <= 2_000_000_000)
        .ok_or_else(|| anyhow!("the grid has too many poses (at most 2e9)"))?;
    let bar = if total >= 100_000 {
        progress_bar(total, "poses")
    } else {
        None
    };
    let started = std::time::Instant::now();
    let mut summary = sweep::SweepSummary::default();
    write_atomically(&args.out, |out| {
        summary = sweep::write_sweep(
            &mech,
            &alpha,
            &beta,
            &z,
            &AnalysisOptions::default(),
            out,
            &|done| {
                if let Some(b) = &bar {
                    b.set_position(done);
                }
            },
        )?;
        Ok(())
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    eprintln!(
        "wrote {} poses ({} reachable) to {} in {:.2} s",
        summary.poses,
        summary.reachable,
        args.out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn render(args: &RenderArgs) -> Result<()> {
    use crate::render::frames::{self, FrameStyle, GifWriter};
    let mech = args.mechanism.load()?;
    let style = FrameStyle {
        width: args.size.0,
        height: args.size.1,
        camera: crate::render::Camera {
            azimuth_deg: args.azimuth,
            elevation_deg: args.elevation,
            distance_m: args.distance,
            target_m: args.target.map(glam::Vec3::from),
            orthographic: args.ortho,
            ..Default::default()
        },
        colormap: crate::render::IciColormap {
            min: args.ici_range.0,
            max: args.ici_range.1,
        },
        text: !args.no_text,
        ..Default::default()
    };
    // Validate the trajectory before asking for a GPU, so bad input fails fast and clearly.
    let traj = match &args.trajectory {
        Some(name) => {
            let t = trajectory::resolve(name)?;
            validate(&mech, &t, 0)?;
            Some(t)
        }
        None => None,
    };
    let mut headless = crate::render::Headless::new()?;
    match traj {
        None => {
            let pose = args.pose.pose(&mech);
            let frame = frames::render_pose(&mut headless, &mech, pose, None, &style)?;
            frames::write_png(&frame, &args.out)?;
            eprintln!(
                "wrote {} ({})",
                args.out.display(),
                headless.adapter_description()
            );
        }
        Some(traj) => {
            let fps = traj.fps.unwrap_or(30.0);
            let count = args
                .frames
                .map(|f| f as usize)
                .unwrap_or_else(|| (traj.duration_secs() * fps).round() as usize + 1);
            let bar = progress_bar(count as u64, "frames");
            let mut gif = args.gif.as_ref().map(|_| {
                let gif_fps = if count > 1 {
                    (count - 1) as f64 / traj.duration_secs()
                } else {
                    fps
                };
                GifWriter::new(args.gif_width, gif_fps)
            });
            let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
            let stats = frames::render_sequence(
                &mut headless,
                &mech,
                &traj,
                count,
                &style,
                &args.out,
                workers,
                gif.as_mut(),
                &|n| {
                    if let Some(b) = &bar {
                        b.set_position(n as u64);
                    }
                },
            )?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            if let (Some(g), Some(path)) = (gif, &args.gif) {
                g.finish(path)?;
                eprintln!("wrote {}", path.display());
            }
            eprintln!(
                "wrote {} frames of `{}` to {} in {:.2} s ({:.1} frames/s end to end, {:.1} \
                 render-only) on {}",
                stats.frames,
                traj.name(),
                args.out.display(),
                stats.total_secs,
                stats.frames as f64 / stats.total_secs,
                stats.frames as f64 / stats.render_secs.max(1e-9),
                headless.adapter_description()
            );
        }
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

fn plot(args: &PlotArgs) -> Result<()> {
    use crate::plot::{PlotSpec, default_axes};
    let mech = args.mechanism.load()?;
    let (alpha, beta, z) = default_axes(args.kind, &mech);
    let alpha = match &args.alpha {
        Some(spec) => parse_axis("alpha", spec, parse_angle)?,
        None => alpha,
    };
    let beta = match &args.beta {
        Some(spec) => parse_axis("beta", spec, parse_angle)?,
        None => beta,
    };
    let z = match &args.z {
        Some(spec) => parse_axis("z", spec, parse_length)?,
        None => z,
    };
    let trajectory = match (&args.trajectory, args.kind.needs_trajectory()) {
        (Some(name), true) => {
            let t = trajectory::resolve(name)?;
            validate(&mech, &t, 0)?;
            Some(t)
        }
        (None, true) => bail!(
            "plot `{}` needs --trajectory (built-in trajectories: {})",
            args.kind.name(),
            trajectory::builtin_names()
        ),
        (Some(_), false) => bail!("plot `{}` takes no --trajectory", args.kind.name()),
        (None, false) => None,
    };
    let samples = args
        .samples
        .or(trajectory.as_ref().and_then(|t| t.samples_hint()))
        .unwrap_or(301) as usize;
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
    crate::plot::plot(&mech, &spec, &args.out)?;
    eprintln!(
        "wrote {} and {}",
        args.out.display(),
        crate::plot::data_path(&args.out).display()
    );
    Ok(())
}

fn view(args: &ViewArgs) -> Result<()> {
    let mechanism = args.mechanism.load()?;
    let trajectory = args
        .trajectory
        .as_deref()
        .map(trajectory::resolve)
        .transpose()?;
    crate::ui::run(crate::ui::ViewOptions {
        mechanism,
        trajectory,
        play: args.play,
        exit_after_secs: args.exit_after,
    })
}
