//! Bounds on every count that sizes memory or output, checked before anything is allocated.
//!
//! Each limit is far above what the tool is for (the paper's figures use a few hundred samples;
//! a dense map is 1001 × 1001 cells) and far below what would exhaust a workstation. A request
//! beyond one is refused with an error that names the quantity, the value and the limit.

/// Bytes of a mechanism or trajectory file.
pub const MAX_SOURCE_BYTES: u64 = 16 << 20;
/// Bytes of one line of a CSV that is read (a run's, a designs table's): a row of numbers is a
/// few hundred bytes, a designs table's a few kB; a file with no line ends (`/dev/zero`) is one
/// line, refused at this length instead of read whole.
pub const MAX_LINE_BYTES: u64 = 1 << 20;
/// Bytes of a designs CSV, which is read whole (a million designs of 30 columns are about
/// 300 MB).
pub const MAX_TABLE_BYTES: u64 = 1 << 30;

/// A reader that fails (an `InvalidData` error naming the line) once a line is longer than
/// `max_line` bytes, or the whole longer than `max_total`: what every CSV reader reads through,
/// so that no input can make it allocate without bound. It also reads a CRLF line end as LF
/// (the `\r` dropped), so that the CSV reader's line numbers are the file's whichever line
/// ends it has (the csv crate counts a CRLF file's lines one short).
pub struct Bounded<R> {
    inner: R,
    max_line: u64,
    max_total: u64,
    line: u64,
    in_line: u64,
    total: u64,
    /// Read ahead from `inner`: `buffer[pos..len]` is still to be handed out.
    buffer: Box<[u8]>,
    pos: usize,
    len: usize,
}

impl<R> Bounded<R> {
    /// `inner` read through the bounds: lines of at most `max_line` bytes, `max_total` in all.
    pub fn new(inner: R, max_line: u64, max_total: u64) -> Self {
        Self {
            inner,
            max_line,
            max_total,
            line: 1,
            in_line: 0,
            total: 0,
            buffer: vec![0; 8192].into_boxed_slice(),
            pos: 0,
            len: 0,
        }
    }

    fn too_long(&self, message: String) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::InvalidData, message)
    }
}

impl<R: std::io::Read> std::io::Read for Bounded<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let mut k = 0;
        while k < out.len() {
            if self.pos == self.len {
                if k > 0 {
                    break;
                }
                self.pos = 0;
                self.len = self.inner.read(&mut self.buffer)?;
                if self.len == 0 {
                    break;
                }
            }
            if self.buffer[self.pos] == b'\r' && self.pos + 1 == self.len {
                // A `\r` last in the buffer: hand out what is ready first; then read on after
                // it to see whether `\n` follows (the buffer changed only once that read is
                // done, so a failed read can be retried).
                if k > 0 {
                    break;
                }
                let mut ahead = [0u8; 1024];
                let n = self.inner.read(&mut ahead)?;
                self.buffer[0] = b'\r';
                self.buffer[1..=n].copy_from_slice(&ahead[..n]);
                self.pos = 0;
                self.len = 1 + n;
            }
            let b = self.buffer[self.pos];
            self.pos += 1;
            if b == b'\r' && self.pos < self.len && self.buffer[self.pos] == b'\n' {
                continue;
            }
            out[k] = b;
            k += 1;
            self.total += 1;
            // A lone `\r` ends a line too (old Mac files; the CSV reader splits records
            // there), for the length bound.
            if b == b'\n' || b == b'\r' {
                self.line += 1;
                self.in_line = 0;
            } else {
                self.in_line += 1;
                if self.in_line > self.max_line {
                    return Err(self.too_long(format!(
                        "line {} is longer than {} bytes (not a CSV of numbers)",
                        self.line, self.max_line
                    )));
                }
            }
            if self.total > self.max_total {
                return Err(
                    self.too_long(format!("the file is larger than {} bytes", self.max_total))
                );
            }
        }
        Ok(k)
    }
}

#[cfg(test)]
mod tests {
    use super::Bounded;
    use std::io::Read;

    /// A reader handing out at most `chunk` bytes a read, so that a CRLF can straddle reads.
    struct Chunked<'a>(&'a [u8], usize);

    impl Read for Chunked<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.1.min(buf.len()).min(self.0.len());
            buf[..n].copy_from_slice(&self.0[..n]);
            self.0 = &self.0[n..];
            Ok(n)
        }
    }

    /// CRLF reads as LF whatever the reads' sizes (a CRLF split across two reads included); a
    /// lone `\r` is kept, a trailing one too, and ends a line for the bound; a line or a whole
    /// too long is refused naming its line.
    #[test]
    fn crlf_reads_as_lf_and_lines_are_bounded() {
        let text = b"a,b\r\n1,2\r\n3\r4\r\n\r";
        for chunk in 1..=text.len() {
            for buf_len in [1usize, 2, 3, 7, 64] {
                let mut r = Bounded::new(Chunked(text, chunk), 100, 1000);
                let mut out = Vec::new();
                let mut buf = vec![0u8; buf_len];
                loop {
                    let n = r.read(&mut buf).unwrap();
                    if n == 0 {
                        break;
                    }
                    out.extend_from_slice(&buf[..n]);
                }
                assert_eq!(
                    out, b"a,b\n1,2\n3\r4\n\r",
                    "chunk {chunk}, buffer {buf_len}"
                );
            }
        }
        let mut out = String::new();
        let err = Bounded::new(&b"ab\ncdef\n"[..], 3, 100)
            .read_to_string(&mut out)
            .unwrap_err();
        assert!(
            err.to_string().contains("line 2 is longer than 3 bytes"),
            "{err}"
        );
        // Lines that end in CR alone are lines too.
        let mut cr_only = String::new();
        Bounded::new(&b"abc\rdef\rghi\r"[..], 3, 100)
            .read_to_string(&mut cr_only)
            .unwrap();
        assert_eq!(cr_only, "abc\rdef\rghi\r");
        let err = Bounded::new(&b"ab\ncd\nef\n"[..], 3, 5)
            .read_to_string(&mut out)
            .unwrap_err();
        assert!(err.to_string().contains("larger than 5 bytes"), "{err}");
    }
}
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
