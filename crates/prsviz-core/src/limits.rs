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
/// Poses of one α row of a sweep (β × z), the unit it is computed and formatted in.
pub const MAX_SWEEP_ROW: u64 = 1_000_000;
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

/// Poses of a sweep held in memory at once (the Python package's `sweep`: 15 columns of 8 bytes
/// or less per pose, 6 GB at this bound).
pub const MAX_IN_MEMORY_POSES: u64 = 50_000_000;
