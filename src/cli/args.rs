//! The command line's definitions (clap). Every argument is turned into a checked value by a
//! value parser from [`super::parse`]; nothing here is interpreted further.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use super::parse;
use prsviz_core::limits;
use prsviz_core::simulate::plan::{ControlKind, FeedforwardKind};
use prsviz_core::sweep::Axis;
use prsviz_plot::PlotKind;

/// prsviz: kinematics, dynamics and inertia coupling of the 3-PRS parallel mechanism.
///
/// Angles are radians; a `deg` suffix gives degrees (`-10deg`). Lengths are metres. Every
/// command that writes one file takes `-` for standard output.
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
    /// With vertical rails everything but the slider heights is independent of z, so each (α, β)
    /// cell is analysed once and reused for every z of the grid; with inclined rails
    /// (`rail_inclination_deg`) every pose is analysed. h is travel along the rail.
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
    /// One self-contained HTML page of a trajectory, to share: the 3D mechanism (three.js)
    /// coloured by the live ICI, the workspace map with the path, the plots of ICI, τ and h,
    /// the readouts, and play/pause/scrub/loop/speed. It opens offline in any current browser
    /// and requests nothing. docs/html.md.
    Html(HtmlArgs),
    /// Plot the paper's figures and workspace maps to PNG or SVG, with the data beside as CSV.
    Plot(PlotArgs),
    /// Regenerate every figure of the paper with the corrected model, plus workspace maps, and
    /// a REPORT.md that sets the paper's numbers beside ours for both presets.
    Reproduce(ReproduceArgs),
    /// Judge designs by their global coupling indices over a workspace region.
    #[command(subcommand)]
    Design(DesignCommand),
    /// Simulate the mechanism forward in time: open loop from a trajectory's inverse dynamics,
    /// or slider PD control with set-point steps; CSV of the simulated motion.
    ///
    /// The state (α, β, z and their rates) is integrated by DOP853 (error-controlled, 8th
    /// order) through M q̈0 = Jᵀτ + Q_e − C q̇0 − G. The CSV has the `export` columns of the
    /// simulated motion (τ the forces applied) and href1..3, err1..3 = h − h_ref, energy_j. A run
    /// that leaves the workspace or meets a singular J stops there: the rows computed so far are
    /// written and the command exits 1 naming the time, the leg and the reason.
    Simulate(SimulateArgs),
    /// The crosstalk matrix at a pose held by slider PD: step each leg's set-point in turn and
    /// report every leg's peak, simulated and from the linearised closed loop.
    ///
    /// Row i is leg i stepped by --step at t = 0 from rest: X_ij (j ≠ i) is the peak of
    /// |h_j − h_ref,j| over the transient, X_ii leg i's overshoot beyond its new set-point.
    /// Beside them the indices that might predict it: ICI, δ and κ_ij = |M_g(i,j)| / M_g(j,j).
    /// docs/crosstalk.md.
    Crosstalk(CrosstalkArgs),
    /// Replay a measured run on the model: the platform's pose at every sample by forward
    /// kinematics from the measured slider travels, rates and accelerations by a smoothing
    /// differentiator, the model's forces along the motion, the residual against the measured
    /// forces, and the ICI.
    ///
    /// The data is a CSV with a time column and the three travels (by default named t, h1..h3
    /// in seconds and metres, as `export` and `simulate` write them), optionally the measured
    /// forces tau1..tau3 and the commanded travels href1..href3. Other names and units come from
    /// --columns or --column/--scale/--offset. The output has `export`'s columns of the measured
    /// motion (τ the model's), hm1..hm3 the travels as measured, tau_meas1..3 and res1..3 =
    /// τ_measured − τ_model where the run has forces, href1..3 and err1..3 = h − h_ref where it
    /// has commanded travels. docs/measured-data.md.
    Replay(ReplayArgs),
    /// Identify the robot's masses, inertias and friction from a measured run with forces, and
    /// write them as a mechanism file.
    ///
    /// The run is replayed on the prior (--preset/--mechanism: the robot's geometry, and the
    /// masses to start from). The inverse dynamics is linear in the twelve parameters, τ = Y π;
    /// QR with column pivoting of the stacked regressor finds which combinations the run
    /// determines (the base parameters), weighted least squares estimates them with their
    /// standard deviations, and a bounded fit regularised toward the prior gives a physically
    /// consistent mechanism (masses positive, inertia positive definite, friction not
    /// negative). docs/measured-data.md, "Identification".
    Identify(IdentifyArgs),
    /// Write an excitation trajectory for identification: a finite Fourier series in α, β and z
    /// from home back to home at rest, within the workspace, clear of singularity and of the
    /// rails' ends, chosen to minimise the condition number of the stacked regressor.
    ///
    /// Run it on the robot, log the travels and forces, and give the log to `identify`. The file
    /// is a trajectory file every command loads; it is checked as `check` does before it is
    /// written. docs/measured-data.md, "Excitation".
    Excite(ExciteArgs),
    /// Write the mechanism as a MuJoCo model (MJCF): the platform on a free joint, a slide and a
    /// hinge per leg, the spherical joints as `connect` equalities, force motors on the slides.
    ///
    /// The reference configuration (qpos0) is the home pose at rest; slide qpos is the travel
    /// from home (h − h_home), hinge qpos the link's turn about t_i from home. docs/simulation.md, "The MuJoCo model".
    Mjcf(MjcfArgs),
    /// Validate a trajectory: sample it densely and report every interval of t where it is not
    /// finite, a leg cannot reach, J is (near-)singular or M_i ≤ 0.
    ///
    /// Exits 1 when the trajectory is unusable (not finite, unreachable, J singular); near-singular
    /// J and M_i ≤ 0 are warnings, since the motion is fine but the ICI means nothing there.
    Check(CheckArgs),
}

impl Command {
    /// Whether the command starts a GPU (and so wants a runtime folder for Mesa).
    pub fn uses_gpu(command: Option<&Self>) -> bool {
        matches!(command, None | Some(Command::View(_) | Command::Render(_)))
    }
}

/// `prsviz design …`.
#[derive(Subcommand, Debug)]
pub enum DesignCommand {
    /// The global indices of one design over a region: ici_mean, ici_max, dominance_min_kg,
    /// detj_min_m2, usable_fraction, rho_mean, cond_mean (docs/design-study.md).
    Evaluate(DesignEvaluateArgs),
    /// Every combination of the varied fields, each design's indices a row of CSV; invalid
    /// designs are rows with the reason. In parallel.
    Sweep(DesignSweepArgs),
    /// The design in a box of fields that minimises (or maximises) one index, with requirements
    /// on others: seeded samples, then Nelder–Mead. Writes the design as a mechanism file and a
    /// convergence log beside it.
    Optimise(DesignOptimiseArgs),
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("goal").required(true).args(["minimise", "maximise"])))]
pub struct DesignOptimiseArgs {
    /// A field and its range, NAME=MIN:MAX (`geometry.rail_inclination_deg=50:110`); repeat for
    /// more. Fields as for `design sweep`.
    #[arg(long, required = true, value_parser = parse::bound)]
    pub vary: Vec<prsviz_core::design::optimise::Bound>,
    /// The index to minimise (`ici_mean`, `ici_max`, `rho_mean`, `cond_mean`, …).
    #[arg(long, value_parser = parse::index)]
    pub minimise: Option<String>,
    /// The index to maximise (`dominance_min_kg`, `detj_min_m2`, `usable_fraction`, …).
    #[arg(long, value_parser = parse::index)]
    pub maximise: Option<String>,
    /// A requirement, INDEX>=VALUE or INDEX<=VALUE (`usable_fraction>=1`); repeat for more.
    #[arg(long, value_parser = parse::requirement)]
    pub require: Vec<prsviz_core::design::optimise::Requirement>,
    /// Seeds the samples: the same seed gives the same result.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seeded samples of the box before the polish (at most 100000).
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u64).range(0..=100_000))]
    pub samples: u64,
    /// Nelder–Mead runs, from the best samples (1 to 64).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=64))]
    pub starts: u64,
    #[command(flatten)]
    pub region: RegionArgs,
    /// The best design, as a mechanism file (`--mechanism` loads it).
    #[arg(long)]
    pub out: PathBuf,
    /// The convergence log (CSV); default beside --out, `.csv`.
    #[arg(long)]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

/// The region a design is judged over.
#[derive(Args, Debug)]
pub struct RegionArgs {
    /// α: a value or START:STOP:COUNT (rad, or with `deg`).
    #[arg(long, default_value = "-10deg:10deg:21", allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub alpha: Axis,
    /// β: a value or START:STOP:COUNT.
    #[arg(long, default_value = "-10deg:10deg:21", allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub beta: Axis,
    /// z (m): a value or START:STOP:COUNT; default each design's home height.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::length_axis)]
    pub z: Option<Axis>,
    /// Also judge the crosstalk: crosstalk_mean_m and crosstalk_max_m, the linearised
    /// crosstalk of a 1 mm set-point step under slider PD (about 26 µs a cell, ten to twenty
    /// times the other indices). Implied by --crosstalk-kp/--crosstalk-kd, and by an
    /// optimiser's objective or requirement on them.
    #[arg(long)]
    pub crosstalk: bool,
    /// The crosstalk's PD gain K_p (N/m), one value or K1,K2,K3 (default 2000).
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub crosstalk_kp: Option<[f64; 3]>,
    /// The crosstalk's PD gain K_d (N·s/m), one value or K1,K2,K3 (default 4).
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub crosstalk_kd: Option<[f64; 3]>,
}

#[derive(Args, Debug)]
pub struct DesignEvaluateArgs {
    #[command(flatten)]
    pub region: RegionArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct DesignSweepArgs {
    /// A field of the mechanism file by its TOML path and its values, NAME=START:STOP:COUNT
    /// (`geometry.rail_inclination_deg=60:90:31`); repeat for more fields (the first varies
    /// slowest). Fields: geometry.{base_radius_m, platform_radius_m, link_length_m,
    /// rail_inclination_deg, home_z_m, rail_min_m, rail_max_m}, platform.mass_kg,
    /// platform.inertia_kgm2[0..2], link.mass_kg, link.inertia_kgm2[0..2], slider.mass_kg,
    /// gravity_mps2[0..2].
    #[arg(long, required = true, value_parser = parse::vary)]
    pub vary: Vec<prsviz_core::design::Vary>,
    /// Keep only the designs that meet a requirement, INDEX>=VALUE or INDEX<=VALUE
    /// (`real_fraction>=0.6`), as `design optimise` takes it; repeat for more. The rows left out
    /// (and the invalid designs) are counted on standard error.
    #[arg(long, value_parser = parse::requirement)]
    pub require: Vec<prsviz_core::design::optimise::Requirement>,
    #[command(flatten)]
    pub region: RegionArgs,
    /// Output CSV file (`-` for standard output); written whole or not at all.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// A built-in trajectory or a trajectory file; without it, one still of a pose.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Frames over [0, duration], both ends included; default duration × the file's fps
    /// (at most 100000).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=limits::MAX_FRAMES))]
    pub frames: Option<u64>,
    /// The pose of the still.
    #[command(flatten)]
    pub pose: PoseCoords,
    /// Frame size in pixels.
    #[arg(long, default_value = "1280x720", value_parser = parse::size)]
    pub size: (u32, u32),
    /// The still's PNG file (`-` for standard output), or the folder of a trajectory's frames
    /// (optional with --video).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the frames already in the --out folder (they are removed first).
    #[arg(long)]
    pub overwrite: bool,
    /// Also write an animated GIF of the trajectory.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Also write an H.264 video (MP4, yuv420p) of the trajectory at its fps, streamed to the
    /// `ffmpeg` program as the frames render.
    #[arg(long, value_name = "FILE.mp4")]
    pub video: Option<PathBuf>,
    /// Width of the GIF in pixels (its height follows the frame's aspect).
    #[arg(long, default_value = "640", value_parser = parse::width)]
    pub gif_width: u32,
    #[command(flatten)]
    pub camera: CameraArgs,
    /// The ICI range of the colour map, `MIN:MAX`.
    #[arg(long, default_value = "0:0.6", value_parser = parse::ici_range, allow_hyphen_values = true)]
    pub ici_range: (f64, f64),
    /// Leave out the text (t, α, β, z, per-leg values); the colour bar stays.
    #[arg(long)]
    pub no_text: bool,
    /// A second design (mechanism file) drawn as a translucent ghost at the same pose, as the
    /// window shows design A beside B.
    #[arg(long, value_name = "FILE")]
    pub ghost: Option<PathBuf>,
    /// With --trajectory: the ghost moves along this second trajectory at the same times (a
    /// built-in or a file; past its end it rests at its last pose), drawn with the --ghost
    /// design or this one: a measured run with its commanded motion (`replay --commanded-out`).
    #[arg(long, value_name = "NAME|FILE", requires = "trajectory")]
    pub ghost_trajectory: Option<String>,
    /// The mechanism's silhouette only, black on white (no floor, shadows, ghost or text): to
    /// compare with another renderer's (the HTML page's test does).
    #[arg(long)]
    pub silhouette: bool,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

/// Where the camera is: `render`'s and `html`'s.
#[derive(Args, Debug, Clone, Copy)]
pub struct CameraArgs {
    /// Camera azimuth about +Z from +X, degrees.
    #[arg(long, default_value = "75", allow_hyphen_values = true, value_parser = parse::azimuth_deg)]
    pub azimuth: f32,
    /// Camera elevation above the base plane, degrees (−89 to 89).
    #[arg(long, default_value = "24", allow_hyphen_values = true, value_parser = parse::elevation_deg)]
    pub elevation: f32,
    /// Camera distance from the target (m, positive); default frames the mechanism.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::distance_m)]
    pub distance: Option<f32>,
    /// The point looked at, `X,Y,Z` in metres; default the mechanism's middle.
    #[arg(long, value_parser = parse::point, allow_hyphen_values = true)]
    pub target: Option<[f32; 3]>,
    /// Orthographic projection instead of perspective.
    #[arg(long)]
    pub ortho: bool,
}

impl CameraArgs {
    pub fn camera(&self) -> prsviz_render::Camera {
        prsviz_render::Camera {
            azimuth_deg: self.azimuth,
            elevation_deg: self.elevation,
            distance_m: self.distance,
            target_m: self.target.map(glam::Vec3::from),
            orthographic: self.ortho,
            ..Default::default()
        }
    }
}

#[derive(Args, Debug)]
pub struct HtmlArgs {
    /// A built-in trajectory or a file.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: String,
    /// Samples over [0, duration], both ends included (default: the file's `samples`, else
    /// 301; at most 20001): the page shows these and nothing between them.
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=prsviz_render::html::MAX_PAGE_SAMPLES as u64))]
    pub samples: Option<u64>,
    /// A second design (mechanism file) drawn as a translucent ghost at the same pose.
    #[arg(long, value_name = "FILE")]
    pub ghost: Option<PathBuf>,
    /// The 3D view's size in CSS pixels.
    #[arg(long, default_value = "800x500", value_parser = parse::size)]
    pub size: (u32, u32),
    #[command(flatten)]
    pub camera: CameraArgs,
    /// The ICI range of the colour map, `MIN:MAX`.
    #[arg(long, default_value = "0:0.6", value_parser = parse::ici_range, allow_hyphen_values = true)]
    pub ici_range: (f64, f64),
    /// The page (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// What to plot.
    #[arg(value_parser = parse::choice::<PlotKind>())]
    pub kind: PlotKind,
    /// The figure: `.png` or `.svg`; its data goes beside it as `.csv`.
    #[arg(long)]
    pub out: PathBuf,
    /// For `sliders` and `forces`: a built-in trajectory or a file.
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Trajectory samples (default: the file's `samples`, else 301).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=limits::MAX_PLOT_SAMPLES))]
    pub samples: Option<u64>,
    /// α: a value or START:STOP:COUNT (rad, or with `deg`); default per kind (docs/cli.md).
    #[arg(long, allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub alpha: Option<Axis>,
    /// β: a value or START:STOP:COUNT.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub beta: Option<Axis>,
    /// z (m): a value or START:STOP:COUNT.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::length_axis)]
    pub z: Option<Axis>,
    /// `ici-map` of one leg (1–3) instead of the largest ICI.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub leg: Option<u8>,
    /// For `pareto`: the CSV of `prsviz design sweep`.
    #[arg(long)]
    pub designs: Option<PathBuf>,
    /// For `pareto`: the index on the x axis.
    #[arg(long, value_parser = parse::index)]
    pub x: Option<String>,
    /// For `pareto`: the index on the y axis.
    #[arg(long, value_parser = parse::index)]
    pub y: Option<String>,
    /// For `crosstalk`: the set-point step, LEG=DH@T (default `1=1mm@0.01`).
    #[arg(long, value_parser = parse::setpoint_step, allow_hyphen_values = true)]
    pub step: Option<prsviz_core::simulate::SetpointStep>,
    /// For `crosstalk`: the PD proportional gain K_p (N/m), one value or three (default 2000).
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kp: Option<[f64; 3]>,
    /// For `crosstalk`: the PD derivative gain K_d (N·s/m), one value or three (default 4).
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kd: Option<[f64; 3]>,
    /// For `crosstalk`: the simulated time (s, default 0.12).
    #[arg(long, value_parser = parse::seconds)]
    pub duration: Option<f64>,
    /// For `frequency-map`: the actuator stiffness (N/m), one value or three; default the
    /// mechanism's `slider.stiffness_n_per_m`.
    #[arg(long, value_parser = parse::stiffness, allow_hyphen_values = true)]
    pub stiffness: Option<[f64; 3]>,
    /// Figure size in pixels (SVG too: its user units); default 1280x720, or 1800x640 for the
    /// three maps of `parasitic` and `frequency-map`.
    #[arg(long, value_parser = parse::size)]
    pub size: Option<(u32, u32)>,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// The folder for the figures, their CSVs and REPORT.md.
    #[arg(long)]
    pub out: PathBuf,
    /// Coarse grids for the crosstalk study's simulated part (3 × 3 poses a preset, two
    /// designs): a quick check that everything runs, whose study figures are not the report's.
    #[arg(long)]
    pub quick: bool,
}

#[derive(Args, Debug, Default)]
pub struct ViewArgs {
    /// Start with this trajectory loaded (a built-in name or a file).
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// Start with this measured run loaded (CSV, as `replay --data`): its motion in the
    /// timeline, its measured forces, commanded travels and residual in the plots beside the
    /// model's.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "trajectory")]
    pub replay: Option<PathBuf>,
    /// The run's column map (TOML, as `replay --columns`); default the one beside it
    /// (`run.columns.toml`), else prsviz's own names.
    #[arg(long, value_name = "FILE", requires = "replay")]
    pub columns: Option<PathBuf>,
    /// Start playing the trajectory at once.
    #[arg(long)]
    pub play: bool,
    /// Close after SECS seconds and print the frame rate (measurements, tests).
    #[arg(long, value_name = "SECS", value_parser = parse::wall_seconds)]
    pub exit_after: Option<f64>,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// A trajectory file (or a built-in name).
    pub trajectory: String,
    /// Samples over [0, duration], both ends included (at most 10000000).
    #[arg(long, default_value = "2001", value_parser = clap::value_parser!(u64).range(2..=limits::MAX_CHECK_SAMPLES))]
    pub samples: u64,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug, Clone, Default)]
pub struct MechanismArgs {
    /// A shipped mechanism (see `prsviz presets`); default `paper`.
    #[arg(long, value_name = "NAME", conflicts_with = "mechanism")]
    pub preset: Option<String>,
    /// A mechanism TOML file (format: docs/file-formats.md).
    #[arg(long, value_name = "FILE")]
    pub mechanism: Option<PathBuf>,
}

/// α, β and z on the command line.
#[derive(Args, Debug, Clone, Copy)]
pub struct PoseCoords {
    /// Tilt α about X (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse::angle)]
    pub alpha: f64,
    /// Tilt β about Y (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse::angle)]
    pub beta: f64,
    /// Platform height z (m); default the mechanism's home height.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::length)]
    pub z: Option<f64>,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// The reference motion: a built-in trajectory or a file. Without it the pose
    /// --alpha/--beta/--z is held (with --control pd or none).
    #[arg(long, value_name = "NAME|FILE")]
    pub trajectory: Option<String>,
    /// The held pose (without --trajectory).
    #[command(flatten)]
    pub pose: PoseCoords,
    /// open-loop (the default with --trajectory), pd, computed-torque, or none.
    #[arg(long, value_parser = parse::choice::<ControlKind>())]
    pub control: Option<ControlKind>,
    /// PD proportional gain K_p (N/m): one value or K1,K2,K3.
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kp: Option<[f64; 3]>,
    /// PD derivative gain K_d (N·s/m): one value or K1,K2,K3.
    #[arg(long, value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kd: Option<[f64; 3]>,
    /// The PD controller's feedforward.
    #[arg(long, value_parser = parse::choice::<FeedforwardKind>(), default_value = "reference")]
    pub feedforward: FeedforwardKind,
    /// A set-point step with --control pd, LEG=DH@T (`1=2mm@0.05`: slider 1's set-point 2 mm
    /// higher from t = 0.05 s); repeat for more.
    #[arg(long, value_parser = parse::setpoint_step, allow_hyphen_values = true)]
    pub step: Vec<prsviz_core::simulate::SetpointStep>,
    /// Simulated time (s); default the trajectory's duration, or 0.5 s at a held pose.
    #[arg(long, value_parser = parse::seconds)]
    pub duration: Option<f64>,
    /// Rows over [0, duration], both ends included; default the trajectory's `samples`, or one
    /// every millisecond (at most 1000000).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=limits::MAX_EXPORT_ROWS))]
    pub samples: Option<u64>,
    /// A constant wrench on the platform, FX,FY,FZ,MX,MY,MZ (N, N·m, base frame, at its centre).
    #[arg(long, value_parser = parse::wrench, allow_hyphen_values = true)]
    pub wrench: Option<prsviz_core::model::Wrench>,
    /// With --control computed-torque: the controller's model of the mechanism (its masses and
    /// inertias may differ from the plant's); default the plant's own.
    #[arg(long, value_name = "FILE")]
    pub controller_mechanism: Option<PathBuf>,
    /// Output CSV file (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

/// A measured run and how to read it (`replay`, `identify`).
#[derive(Args, Debug)]
pub struct RunArgs {
    /// The measured run (CSV; `-` for standard input).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// A column map (TOML: `[columns]` names, `[scale]` and `[offset]`; docs/measured-data.md).
    #[arg(long, value_name = "FILE")]
    pub columns: Option<PathBuf>,
    /// A channel's column, KEY=NAME (`t=time_s`, `h1=enc1`); repeat for more. Over --columns.
    #[arg(long = "column", value_name = "KEY=NAME")]
    pub column: Vec<String>,
    /// A channel's scale to SI, KEY=FACTOR (`t=0.001` for milliseconds, `h=1e-6` for all three
    /// travels in micrometres); repeat for more. Over --columns.
    #[arg(long, value_name = "KEY=FACTOR", allow_hyphen_values = true)]
    pub scale: Vec<String>,
    /// A channel's offset in SI units after scaling, KEY=VALUE (`h2=0.0502`: encoder 2's zero
    /// is 50.2 mm up its rail); repeat for more. Over --columns.
    #[arg(long, value_name = "KEY=VALUE", allow_hyphen_values = true)]
    pub offset: Vec<String>,
    /// The smoothing window (s); default 20 median sample spacings.
    #[arg(long, value_parser = parse::seconds)]
    pub window: Option<f64>,
    /// The smoothing polynomial's degree, 2 to 5.
    #[arg(long, default_value_t = 3)]
    pub degree: usize,
}

#[derive(Args, Debug)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Output CSV file (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    /// Also a figure of the run (PNG or SVG): the tracking error (or the travels), the measured
    /// forces beside the model's, the residual, the ICI.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// The figure's size in pixels, WxH.
    #[arg(long, default_value = "1280x1100", value_parser = parse::size)]
    pub size: (u32, u32),
    /// Also the measured motion as a trajectory file (TOML: α, β, z as cubic keyframes of the
    /// smoothed travels' pose), which `render`, `export`, `plot` and the window load.
    #[arg(long, value_name = "FILE")]
    pub trajectory_out: Option<PathBuf>,
    /// Also the commanded motion as a trajectory file (the pose of href1..href3 as cubic
    /// keyframes at the same times): `render --trajectory MEASURED --ghost-trajectory THIS`
    /// draws it as the ghost of the measured motion.
    #[arg(long, value_name = "FILE")]
    pub commanded_out: Option<PathBuf>,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct IdentifyArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Fit only the samples at or after T (s, the run's clock). Without it, the run's start
    /// less a start-up transient the residual shows (docs/measured-data.md).
    #[arg(long = "from", value_name = "T", value_parser = parse::time, allow_hyphen_values = true)]
    pub from_secs: Option<f64>,
    /// Fit only the samples at or before T (s). Without it, the run's end less a closing
    /// transient the residual shows.
    #[arg(long = "to", value_name = "T", value_parser = parse::time, allow_hyphen_values = true)]
    pub to_secs: Option<f64>,
    /// The identified mechanism file (TOML), which every command loads (`-` for standard
    /// output).
    #[arg(long)]
    pub out: PathBuf,
    /// The report as JSON on standard output instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The prior: the mechanism whose geometry the run's robot has, and whose masses, inertias
    /// and friction the identification starts from and keeps where the run cannot tell.
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct ExciteArgs {
    /// The period and duration (s).
    #[arg(long, default_value = "10", value_parser = parse::seconds)]
    pub duration: f64,
    /// Harmonics per coordinate, 1 to 12.
    #[arg(long, default_value_t = 4)]
    pub harmonics: usize,
    /// The largest tilt |α|, |β| from home (rad, or with `deg`).
    #[arg(long, default_value = "15deg", value_parser = parse::angle, allow_hyphen_values = true)]
    pub max_tilt: f64,
    /// The largest heave |z − z_home| (m).
    #[arg(long, default_value = "0.01", value_parser = parse::length, allow_hyphen_values = true)]
    pub max_heave: f64,
    /// The seed of the search's random starts (the same seed, the same trajectory).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// What the search minimises: `rsd`, the geometric mean of the base parameters' predicted
    /// relative standard deviations; `condition`, the column-scaled base regressor's
    /// condition number (as before 2026-12-22).
    #[arg(long, default_value = "rsd", value_parser = ["rsd", "condition"])]
    pub objective: String,
    /// The force noise (N, standard deviation on each leg) the predicted standard deviations
    /// are for.
    #[arg(long, default_value_t = 0.01)]
    pub force_noise_n: f64,
    /// The sample rate (Hz) of the run the predicted standard deviations are for.
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// The report (condition number, predicted standard deviations) as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Output trajectory file (TOML; `-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct CrosstalkArgs {
    /// The held pose.
    #[command(flatten)]
    pub pose: PoseCoords,
    /// PD proportional gain K_p (N/m): one value or K1,K2,K3.
    #[arg(long, default_value = "2000", value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kp: [f64; 3],
    /// PD derivative gain K_d (N·s/m): one value or K1,K2,K3.
    #[arg(long, default_value = "4", value_parser = parse::per_leg, allow_hyphen_values = true)]
    pub kd: [f64; 3],
    /// The set-point step S (m, or with `mm`), each leg in turn.
    #[arg(long, default_value = "1mm", value_parser = parse::travel, allow_hyphen_values = true)]
    pub step: f64,
    /// The set-point's rise time (s, or with `ms`): 0 steps it at once; otherwise it moves
    /// along the minimum-jerk profile over this time (where feedforward of the set-points'
    /// accelerations acts: decoupled, computed torque).
    #[arg(long, default_value = "0", value_parser = parse::rise_time)]
    pub rise_time: f64,
    /// The controller: pd (static feedforward), computed-torque (gains K_p / M_g,ii and
    /// K_d / M_g,ii) or decoupled (PD plus the off-diagonal inertia times the set-points'
    /// accelerations), the last two with --controller-mechanism's model.
    #[arg(long, default_value = "pd", value_parser = parse::choice::<ControlKind>())]
    pub control: ControlKind,
    /// With --control computed-torque or decoupled: the controller's model of the mechanism
    /// (its masses and inertias may differ from the plant's); default the plant's own.
    #[arg(long, value_name = "FILE")]
    pub controller_mechanism: Option<PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct MjcfArgs {
    /// The MJCF file to write (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
    /// The integrator time step written into the model (s).
    #[arg(long, default_value = "0.0001", value_parser = parse::timestep)]
    pub timestep: f64,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct PoseArgs {
    #[command(flatten)]
    pub pose: PoseCoords,
    /// Actuator stiffness (N/m), one value or K1,K2,K3: adds the natural frequencies and mode
    /// shapes of det(K − ω² M_g) = 0. Default the mechanism's `slider.stiffness_n_per_m`.
    #[arg(long, value_parser = parse::stiffness, allow_hyphen_values = true)]
    pub stiffness: Option<[f64; 3]>,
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
    /// Number of rows over [0, duration], both ends included; default the file's `samples`, or
    /// 301 (at most 1000000).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=limits::MAX_EXPORT_ROWS))]
    pub samples: Option<u64>,
    /// Output CSV file (`-` for standard output); written whole or not at all.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// α: a value or START:STOP:COUNT, both ends included (rad, or with `deg`).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub alpha: Axis,
    /// β: a value or START:STOP:COUNT.
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = parse::angle_axis)]
    pub beta: Axis,
    /// z (m): a value or START:STOP:COUNT; default the home height.
    #[arg(long, allow_hyphen_values = true, value_parser = parse::length_axis)]
    pub z: Option<Axis>,
    /// Output CSV file (`-` for standard output); written whole or not at all.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub mechanism: MechanismArgs,
}
