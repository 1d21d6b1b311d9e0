//! Bounds on every count that sizes memory or output, checked before anything is allocated.
//!
//! Each limit is far above what the tool is for (the paper's figures use a few hundred samples;
//! a dense map is 1001 × 1001 cells) and far below what would exhaust a workstation. A request
//! beyond one is refused with an error that names the quantity, the value and the limit.

/// Bytes of a mechanism or trajectory file.
pub const MAX_SOURCE_BYTES: u64 = 16 << 20;
/// Rows of `export` (each row is held in memory before the file is written: about 1 KB).
pub const MAX_EXPORT_ROWS: u64 = 1_000_000;
/// Samples of a trajectory check (`check --samples`, and the validation before every use).
pub const MAX_CHECK_SAMPLES: u64 = 10_000_000;
/// Samples of a trajectory plot.
pub const MAX_PLOT_SAMPLES: u64 = 1_000_000;
/// Frames of one `render --trajectory` run.
pub const MAX_FRAMES: u64 = 100_000;
/// Pixels of all the frames an animated GIF holds before it is encoded (1 GiB of RGBA).
pub const MAX_GIF_PIXELS: u64 = 1 << 28;
/// Pixels on each side of a rendered frame or a plot.
pub const MAX_IMAGE_SIDE: u32 = 8192;
/// Smallest side of a rendered frame or a plot.
pub const MIN_IMAGE_SIDE: u32 = 16;
/// Values on one sweep or plot axis.
pub const MAX_AXIS_COUNT: u64 = 1_000_000;
/// Poses of a whole sweep (its CSV is streamed: about 230 bytes a pose).
pub const MAX_SWEEP_POSES: u64 = 1_000_000_000;
/// Cells of a plotted map or line sweep (held in memory while the figure is drawn).
pub const MAX_PLOT_CELLS: u64 = 4_000_000;
/// Designs of a design sweep (a row each, held until written).
pub const MAX_DESIGNS: u64 = 1_000_000;
/// Cells of the region one design is judged over (α × β × z).
pub const MAX_REGION_CELLS: u64 = 4_000_000;
/// Cells evaluated by a whole design sweep (designs × region cells).
pub const MAX_DESIGN_POSES: u64 = 10_000_000_000;

/// A count over its limit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{what}: {value} is more than the limit of {limit}")]
pub struct LimitError {
    pub what: String,
    pub value: u64,
    pub limit: u64,
}

/// `value` if it is at most `limit`, else an error naming `what`.
pub fn check(what: impl Into<String>, value: u64, limit: u64) -> Result<u64, LimitError> {
    if value <= limit {
        Ok(value)
    } else {
        Err(LimitError {
            what: what.into(),
            value,
            limit,
        })
    }
}

/// The longest simulated time `simulate` and `plot crosstalk` accept (s).
pub const MAX_SIMULATED_SECS: f64 = 3600.0;

/// Bytes a call's results may hold in memory (the Python package's `sweep` and `pose`, whose
/// arrays are allocated whole): 6 GB, a quarter of a 24 GB workstation, so that a call that
/// passes cannot take the interpreter down with it. A sweep's plain columns take 106 bytes a
/// pose (5.7·10⁷ poses at this bound), whatever the grid's shape.
pub const MAX_IN_MEMORY_BYTES: u64 = 6_000_000_000;

/// `poses` results of `bytes_per_pose` bytes each (`what` names the poses, e.g. "alpha × beta ×
/// z"), within [`MAX_IN_MEMORY_BYTES`]: the limit it breaks is stated in poses, for this shape
/// of result.
pub fn in_memory(what: &str, poses: u64, bytes_per_pose: u64) -> Result<u64, LimitError> {
    check(
        format!("{what}: poses held in memory at {bytes_per_pose} bytes each"),
        poses,
        MAX_IN_MEMORY_BYTES / bytes_per_pose.max(1),
    )
}

/// The physical range of every number a user gives: far wider than any 3-PRS on a bench (the
/// paper's is 35 mm across, 0.3 kg, driven by forces under 1 N), and far narrower than the
/// numbers whose arithmetic overflows or whose messages would mislead (a stiffness of 1e308 N/m,
/// a time step of 1e300 s). A value outside is refused with its name, value and range.
pub mod physical {
    /// An angle (α, β, a grid's ends): within one turn either way (rad).
    pub const MAX_ANGLE_RAD: f64 = std::f64::consts::TAU;
    /// A length or a height (m): the size of a building.
    pub const MAX_LENGTH_M: f64 = 1000.0;
    /// A mass (kg).
    pub const MAX_MASS_KG: f64 = 1.0e6;
    /// An entry of an inertia tensor (kg·m²).
    pub const MAX_INERTIA_KGM2: f64 = 1.0e6;
    /// A gravity component (m/s²): a hundred g.
    pub const MAX_GRAVITY_MPS2: f64 = 1000.0;
    /// An actuator stiffness or a PD gain K_p (N/m).
    pub const MAX_STIFFNESS_N_PER_M: f64 = 1.0e12;
    /// A PD damping gain K_d (N·s/m).
    pub const MAX_DAMPING_NS_PER_M: f64 = 1.0e9;
    /// A force (N) or a moment (N·m) on the platform.
    pub const MAX_FORCE_N: f64 = 1.0e6;
    /// A drive's top speed (m/s): a rifle bullet's.
    pub const MAX_SPEED_MPS: f64 = 1000.0;
    /// A drive's top acceleration (m/s²): ten thousand g.
    pub const MAX_ACCELERATION_MPS2: f64 = 1.0e5;
    /// The integrator time step of an MJCF model (s): MuJoCo's own default is 2e-3.
    pub const TIMESTEP_RANGE_S: (f64, f64) = (1.0e-7, 0.1);
    /// A duration the window runs for before it closes (`view --exit-after`, s).
    pub const MAX_WALL_SECS: f64 = 1.0e6;
}

/// `value` if it lies in [`lo`, `hi`], else a message that names `what` with both ends and the
/// value's unit.
pub fn within(what: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(format!(
            "{what} {} {unit}: must be from {} to {} {unit}",
            crate::human::Num(value),
            crate::human::Num(lo),
            crate::human::Num(hi)
        ))
    }
}
