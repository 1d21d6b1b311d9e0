//! Headless plots (plotters): the paper's figures made with the corrected model, and workspace
//! maps over (α, β). Every plot writes its data beside it as CSV, with the columns of `export`
//! (trajectory plots) or `sweep` (sweeps and maps).

#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::todo,
    clippy::unimplemented
)]

pub mod crosstalk;
mod draw;
pub mod pareto;
pub mod study;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;

use prsviz_core::choice::Choice;
use prsviz_core::export::ExportRecord;
use prsviz_core::model::{AnalysisOptions, Mechanism};
use prsviz_core::output::{Outputs, Writer};
use prsviz_core::sweep::{self, Axis, SweepRecord};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

pub use draw::{LEG_COLOURS, register_fonts};

/// What to plot; [`Choice::help`] says what each kind draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    Sliders,
    Forces,
    IciZ,
    IciAlpha,
    IciBeta,
    IciMap,
    DetjMap,
    DominanceMap,
    Parasitic,
    Pareto,
    Crosstalk,
    CrosstalkMap,
    FrequencyMap,
    LimitMap,
    ClearanceMap,
}

impl PlotKind {
    pub fn needs_trajectory(self) -> bool {
        matches!(self, PlotKind::Sliders | PlotKind::Forces)
    }

    /// The figure size when none is asked for (pixels): three maps side by side take a wide,
    /// short figure (at 1280 × 720 each map was a fifth of the figure, in a band of white).
    pub fn default_size(self) -> (u32, u32) {
        match self {
            PlotKind::Parasitic | PlotKind::FrequencyMap => (1800, 640),
            PlotKind::CrosstalkMap => (1440, 640),
            _ => (1280, 720),
        }
    }
}

impl Choice for PlotKind {
    const ALL: &'static [PlotKind] = &[
        PlotKind::Sliders,
        PlotKind::Forces,
        PlotKind::IciZ,
        PlotKind::IciAlpha,
        PlotKind::IciBeta,
        PlotKind::IciMap,
        PlotKind::DetjMap,
        PlotKind::DominanceMap,
        PlotKind::Parasitic,
        PlotKind::Pareto,
        PlotKind::Crosstalk,
        PlotKind::CrosstalkMap,
        PlotKind::FrequencyMap,
        PlotKind::LimitMap,
        PlotKind::ClearanceMap,
    ];

    fn help(self) -> &'static str {
        match self {
            PlotKind::Sliders => {
                "h, ḣ, ḧ of the three sliders along a trajectory (the paper's Fig. 2)"
            }
            PlotKind::Forces => "Actuator forces τ_i along a trajectory (Fig. 4)",
            PlotKind::IciZ => {
                "ICI_i and M_i against z at fixed α, β (Fig. 5: flat for vertical rails, see correction 4)"
            }
            PlotKind::IciAlpha => "ICI_i and M_i against α at fixed β, z (Fig. 6)",
            PlotKind::IciBeta => "ICI_i and M_i against β at fixed α, z (Fig. 7)",
            PlotKind::IciMap => "A heatmap over (α, β) of the largest ICI_i, or of one leg's",
            PlotKind::DetjMap => "det J over (α, β)",
            PlotKind::DominanceMap => "min_i M_i over (α, β) with its zero contour",
            PlotKind::Parasitic => "The parasitic motion x, y, γ over (α, β)",
            PlotKind::Pareto => {
                "The designs of a `design sweep` CSV (--designs) on two indices (--x, --y), the non-dominated ones marked"
            }
            PlotKind::Crosstalk => {
                "A set-point step on one slider under PD control (--step, --kp, --kd) at the pose --alpha/--beta/--z: its response and the other two sliders' disturbance, with the ICI"
            }
            PlotKind::CrosstalkMap => {
                "The largest crosstalk of a 1 mm set-point step under slider PD (--kp, --kd) over (α, β), linearised, with simulated values at marked cells, beside the largest ICI"
            }
            PlotKind::FrequencyMap => {
                "The three natural frequencies with actuator stiffness --stiffness over (α, β)"
            }
            PlotKind::LimitMap => {
                "Which limit of a built machine binds over (α, β): each leg's spherical or revolute joint, parts that meet, or drive force (the mechanism file's [joints], [shapes] and [drives]; docs/real-machine.md)"
            }
            PlotKind::ClearanceMap => {
                "The smallest clearance between two parts that are not joined over (α, β) at z, the allowed clearance's contour drawn (needs the mechanism file's [shapes]; docs/real-machine.md)"
            }
        }
    }

    fn name(self) -> &'static str {
        match self {
            PlotKind::Sliders => "sliders",
            PlotKind::Forces => "forces",
            PlotKind::IciZ => "ici-z",
            PlotKind::IciAlpha => "ici-alpha",
            PlotKind::IciBeta => "ici-beta",
            PlotKind::IciMap => "ici-map",
            PlotKind::DetjMap => "detj-map",
            PlotKind::DominanceMap => "dominance-map",
            PlotKind::Parasitic => "parasitic",
            PlotKind::Pareto => "pareto",
            PlotKind::Crosstalk => "crosstalk",
            PlotKind::CrosstalkMap => "crosstalk-map",
            PlotKind::FrequencyMap => "frequency-map",
            PlotKind::LimitMap => "limit-map",
            PlotKind::ClearanceMap => "clearance-map",
        }
    }
}

/// The output format, from the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    pub fn of(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => bail!("{}: the plot file must end in .png or .svg", path.display()),
        }
    }
}

/// Everything a plot needs.
#[derive(Clone, Debug)]
pub struct PlotSpec {
    pub kind: PlotKind,
    pub width: u32,
    pub height: u32,
    /// For `sliders` and `forces`.
    pub trajectory: Option<TrajectoryFile>,
    /// Trajectory samples.
    pub samples: usize,
    /// The swept or mapped coordinates (angles in radians); unused ones hold a single value.
    pub alpha: Axis,
    pub beta: Axis,
    pub z: Axis,
    /// `ici-map` of one leg (0-based) instead of the largest.
    pub leg: Option<usize>,
    /// A line in the title naming the mechanism.
    pub subtitle: String,
    /// The |det J| below which the maps outline a cell as near-singular (m²): the mechanism's
    /// own threshold, `AnalysisOptions::singular_threshold_m2`.
    pub singular_threshold_m2: f64,
    /// For `crosstalk`.
    pub crosstalk: Option<crosstalk::CrosstalkSpec>,
    /// For `frequency-map`: k_i (N/m).
    pub stiffness: Option<[f64; 3]>,
    /// For `clearance-map`: the clearance the mechanism allows (m, `shapes.clearance_m`).
    pub clearance_allowed_m: f64,
}

/// A cell of `frequency-map`'s CSV: the natural frequencies at a pose, empty where the pose
/// cannot be reached or J is singular.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FrequencyRecord {
    pub alpha: f64,
    pub beta: f64,
    pub z: f64,
    pub f1_hz: Option<f64>,
    pub f2_hz: Option<f64>,
    pub f3_hz: Option<f64>,
    #[serde(rename = "detJ")]
    pub det_j: Option<f64>,
}

/// The natural frequencies over α × β at the axis's first z, in parallel (α outer).
pub fn frequency_rows(
    mech: &Mechanism,
    alpha: &Axis,
    beta: &Axis,
    z: f64,
    stiffness: [f64; 3],
) -> Vec<FrequencyRecord> {
    let betas = beta.values();
    alpha
        .values()
        .par_iter()
        .flat_map_iter(|&a| {
            let betas = &betas;
            betas.iter().map(move |&b| {
                let pose = prsviz_core::model::Pose::new(a, b, z);
                let analysis =
                    prsviz_core::model::StaticAnalysis::at(mech, pose, &AnalysisOptions::default())
                        .ok();
                let modes = analysis.as_ref().and_then(|s| {
                    prsviz_core::model::vibration::natural_modes(&s.joint_mass, stiffness).ok()
                });
                let f = modes.map(|m| m.frequencies_hz());
                FrequencyRecord {
                    alpha: a,
                    beta: b,
                    z,
                    f1_hz: f.map(|f| f[0]),
                    f2_hz: f.map(|f| f[1]),
                    f3_hz: f.map(|f| f[2]),
                    det_j: analysis.map(|s| s.coupling.det_j),
                }
            })
        })
        .collect()
}

/// The step of `crosstalk-map` (m): the linearised X is proportional to it, so the map reads as
/// per millimetre; the marked cells are simulated at this step.
pub const CROSSTALK_MAP_STEP_M: f64 = 1e-3;

/// A crosstalk map's cells, its simulated marks, (cell index, largest simulated X), and each
/// cell's binding limit's colour (empty without limits; the figure's `limited`).
pub type CrosstalkCells = (
    Vec<prsviz_core::crosstalk::map::MapCell>,
    Vec<(usize, f64)>,
    Vec<Option<plotters::style::RGBColor>>,
);

/// The cells of `crosstalk-map` at the axis's first z, and the simulated largest X at up to
/// nine marked cells (a 3 × 3 lattice at 1/6, 1/2 and 5/6 of each axis; those where the
/// linearised loop exists and, on a built machine, no limit binds), as (cell index, X). A
/// marked cell whose simulated step reaches a limit of the machine on its way has no simulated
/// value (its linearised one stands).
pub fn crosstalk_map(
    mech: &Mechanism,
    spec: &PlotSpec,
    gains: &prsviz_core::simulate::PdGains,
) -> Result<CrosstalkCells> {
    use prsviz_core::crosstalk::{self, CrosstalkSettings, LinearLoop, map};
    let settings = CrosstalkSettings::default();
    let (alphas, betas) = (spec.alpha.values(), spec.beta.values());
    let cells = map::linear_map(
        mech,
        &alphas,
        &betas,
        spec.z.start,
        gains,
        CROSSTALK_MAP_STEP_M,
        &settings,
    )?;
    let poses: Vec<_> = cells.iter().map(|c| c.pose).collect();
    let limited = draw::limited_at_poses(mech, &poses);
    let at = |n: usize, f: usize| (n * f / 6).min(n.saturating_sub(1));
    let mut marked: Vec<usize> = [1, 3, 5]
        .iter()
        .flat_map(|&fa| {
            [1, 3, 5].map(|fb| at(alphas.len(), fa) * betas.len() + at(betas.len(), fb))
        })
        .filter(|&k| cells[k].linear_m.is_some())
        .filter(|&k| limited.get(k).is_none_or(Option::is_none))
        .collect();
    // On a small grid two lattice points can be one cell: simulate each cell once.
    marked.sort_unstable();
    marked.dedup();
    let simulated = marked
        .par_iter()
        .filter_map(|&k| {
            let pose = cells[k].pose;
            let x = LinearLoop::at(mech, pose, gains).and_then(|lin| {
                crosstalk::nonlinear(
                    mech,
                    &crosstalk::Controller::Pd,
                    pose,
                    &lin,
                    gains,
                    CROSSTALK_MAP_STEP_M,
                    &settings,
                )
            });
            match x {
                Ok(x) => Some(Ok((k, map::off_diagonal(&x).fold(0.0, f64::max)))),
                Err(crosstalk::CrosstalkError::Simulation(
                    prsviz_core::simulate::SimulationError::MachineLimit { .. },
                )) => None,
                Err(e) => Some(Err(e)),
            }
        })
        .collect::<Result<Vec<_>, crosstalk::CrosstalkError>>()?;
    Ok((cells, simulated, limited))
}

/// The default sweep of each kind: the paper's ranges (±10°, ±24 mm about the home pose) for the
/// line plots, ±45° for the maps so they reach where coupling and dominance fail.
pub fn default_axes(kind: PlotKind, mech: &Mechanism) -> (Axis, Axis, Axis) {
    let z0 = mech.geometry.home_z_m;
    let ten = 10f64.to_radians();
    let wide = 45f64.to_radians();
    let span = |a: f64, count| Axis {
        start: -a,
        stop: a,
        count,
    };
    match kind {
        PlotKind::IciZ => (
            Axis::single(0.0),
            Axis::single(0.0),
            Axis {
                start: z0 - 0.024,
                stop: z0 + 0.024,
                count: 97,
            },
        ),
        PlotKind::IciAlpha => (span(ten, 201), Axis::single(0.0), Axis::single(z0)),
        PlotKind::IciBeta => (Axis::single(0.0), span(ten, 201), Axis::single(z0)),
        PlotKind::Crosstalk => (Axis::single(0.0), Axis::single(0.0), Axis::single(z0)),
        _ => (span(wide, 121), span(wide, 121), Axis::single(z0)),
    }
}

/// The trajectory rows of a plot, computed in parallel; a bad sample fails naming its t.
pub fn trajectory_rows(
    mech: &Mechanism,
    traj: &TrajectoryFile,
    samples: usize,
) -> Result<Vec<ExportRecord>> {
    let real = prsviz_core::model::RealLimits::of(mech);
    traj.sample_times(samples)
        .par_iter()
        .map(|&t| ExportRecord::with_limits(mech, traj, t, real.as_ref()))
        .collect()
}

/// What writes a trajectory's rows as the CSV `prsviz export` writes (its header, and with
/// limits their columns after it).
fn export_csv(mech: &Mechanism, rows: Vec<ExportRecord>) -> Writer<'static> {
    rows_csv(prsviz_core::export::header(mech), rows, |r, w| {
        r.write_to(w)
    })
}

/// What writes `rows` under `header` (comma-separated), each row by `write`.
fn rows_csv<R: 'static>(
    header: String,
    rows: Vec<R>,
    write: fn(&R, &mut csv::Writer<&mut dyn std::io::Write>) -> csv::Result<()>,
) -> Writer<'static> {
    Box::new(move |out: &mut dyn std::io::Write| {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(out);
        w.write_record(header.split(','))?;
        for r in &rows {
            write(r, &mut w)?;
        }
        w.flush()?;
        Ok(())
    })
}

/// The sweep rows of a plot, α outer, then β, then z: with vertical rails the (α, β) cells are
/// analysed once for every z (z-invariance), with inclined rails once per z.
pub fn sweep_rows(mech: &Mechanism, alpha: &Axis, beta: &Axis, z: &Axis) -> Vec<SweepRecord> {
    let options = AnalysisOptions::default();
    let zs = z.values();
    // A built machine's limits, made once (docs/real-machine.md); `None` without.
    let real = prsviz_core::model::RealLimits::of(mech);
    let real = real.as_ref();
    if mech.geometry.rails_vertical() {
        let cells = sweep::analyse_tilts(mech, alpha, beta, 0.0, &options);
        return cells
            .par_iter()
            .flat_map_iter(|c| {
                zs.iter()
                    .map(move |&z| SweepRecord::with_limits(mech, c, z, real))
            })
            .collect();
    }
    let per_z: Vec<Vec<sweep::TiltCell>> = zs
        .iter()
        .map(|&z| sweep::analyse_tilts(mech, alpha, beta, z, &options))
        .collect();
    let cells = alpha.count * beta.count;
    (0..cells)
        .flat_map(|c| {
            let per_z = &per_z;
            zs.iter()
                .enumerate()
                .map(move |(kz, &z)| SweepRecord::with_limits(mech, &per_z[kz][c], z, real))
        })
        .collect()
}

/// What writes a sweep's rows as the CSV `prsviz sweep` writes (its header, and with limits
/// their columns after it).
fn sweep_csv(mech: &Mechanism, rows: Vec<SweepRecord>) -> Writer<'static> {
    rows_csv(sweep::header(mech), rows, |r, w| r.write_to(w))
}

/// The CSV written beside `plot`: same folder and stem, `.csv`.
pub fn data_path(plot: &Path) -> PathBuf {
    plot.with_extension("csv")
}

/// What writes `rows` as CSV (the data beside a figure), owning them until it runs.
fn csv_of<T: serde::Serialize + 'static>(rows: Vec<T>) -> Writer<'static> {
    Box::new(move |out: &mut dyn std::io::Write| {
        let mut w = csv::Writer::from_writer(out);
        for r in &rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    })
}

/// Makes one plot: computes its data, writes the CSV beside `out`, draws the figure.
pub fn plot(mech: &Mechanism, spec: &PlotSpec, out: &Path) -> Result<()> {
    let format = Format::of(out)?;
    if !(64..=8192).contains(&spec.width) || !(64..=8192).contains(&spec.height) {
        bail!(
            "plot size {}x{}: each side must be 64 to 8192 pixels",
            spec.width,
            spec.height
        );
    }
    register_fonts();
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    let (figure, csv) = if spec.kind == PlotKind::Crosstalk {
        let Some(c) = &spec.crosstalk else {
            bail!("plot crosstalk needs its step and gains");
        };
        let run = crosstalk::crosstalk(mech, c)?;
        let rows: Vec<prsviz_core::export::SimulationRecord> = run
            .samples
            .iter()
            .map(|s| prsviz_core::export::SimulationRecord::of(mech, s))
            .collect::<Result<_>>()?;
        (draw::crosstalk_figure(&run, &spec.subtitle), csv_of(rows))
    } else if spec.kind == PlotKind::CrosstalkMap {
        let Some(c) = &spec.crosstalk else {
            bail!("plot crosstalk-map needs its gains");
        };
        let (cells, simulated, limited) = crosstalk_map(mech, spec, &c.gains)?;
        let rows: Vec<prsviz_core::crosstalk::map::MapRecord> = cells
            .iter()
            .enumerate()
            .map(|(k, cell)| {
                let sim = simulated.iter().find(|(i, _)| *i == k).map(|(_, v)| *v);
                prsviz_core::crosstalk::map::MapRecord::of(cell, sim)
            })
            .collect();
        (
            draw::crosstalk_map_figure(spec, &cells, &simulated, &c.gains, &limited),
            csv_of(rows),
        )
    } else if spec.kind == PlotKind::FrequencyMap {
        let Some(k) = spec.stiffness else {
            bail!(
                "plot frequency-map needs --stiffness K (N/m) or a mechanism with slider.stiffness_n_per_m"
            );
        };
        let rows = frequency_rows(mech, &spec.alpha, &spec.beta, spec.z.start, k);
        let poses: Vec<_> = rows
            .iter()
            .map(|r| prsviz_core::model::Pose::new(r.alpha, r.beta, r.z))
            .collect();
        let limited = draw::limited_at_poses(mech, &poses);
        let figure = draw::frequency_figure(spec, &rows, k, &limited);
        (figure, csv_of(rows))
    } else if spec.kind == PlotKind::ClearanceMap && mech.shapes.is_none() {
        bail!(
            "plot clearance-map: mechanism `{}` has no [shapes] section, so no part is checked \
             for interference; add one (docs/real-machine.md; every field may be left to its \
             default) or use --preset paper-built",
            mech.name
        );
    } else if spec.kind.needs_trajectory() {
        let Some(traj) = &spec.trajectory else {
            bail!("plot `{}` needs --trajectory", spec.kind.name());
        };
        let rows = trajectory_rows(mech, traj, spec.samples)
            .with_context(|| format!("trajectory `{}` leaves the workspace", traj.name()))?;
        let figure = draw::trajectory_figure(spec, traj, &rows);
        (figure, export_csv(mech, rows))
    } else {
        let rows = sweep_rows(mech, &spec.alpha, &spec.beta, &spec.z);
        let figure = draw::sweep_figure(spec, &rows)?;
        (figure, sweep_csv(mech, rows))
    };
    let picture = picture(&figure, format, spec.width, spec.height)?;
    // The data and the figure are written together, or neither is.
    let mut outputs = Outputs::new();
    outputs.add(&data_path(out), csv).add(out, picture);
    outputs.write()
}

/// The figure of a replayed run (`replay --plot`), `width` × `height`, drawn now and written
/// (PNG or SVG, by `out`'s extension) when the writer runs: the replay CSV is its data.
pub fn replay_picture(
    replay: &prsviz_core::measured::replay::Replay,
    subtitle: &str,
    width: u32,
    height: u32,
    out: &Path,
) -> Result<Writer<'static>> {
    register_fonts();
    picture(
        &draw::replay_figure(replay, subtitle),
        Format::of(out)?,
        width,
        height,
    )
}

/// `figure` drawn now, written when the writer runs.
fn picture(
    figure: &draw::Figure,
    format: Format,
    width: u32,
    height: u32,
) -> Result<Writer<'static>> {
    Ok(match format {
        Format::Png => {
            let rgb = draw::render_png(figure, width, height)?;
            Box::new(move |w: &mut dyn std::io::Write| draw::write_png(w, &rgb, width, height))
        }
        Format::Svg => {
            let svg = draw::render_svg(figure, width, height)?;
            Box::new(move |w: &mut dyn std::io::Write| Ok(w.write_all(svg.as_bytes())?))
        }
    })
}
