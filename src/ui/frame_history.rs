//! Frame times of the window, for `prsviz view --exit-after SECS` (measurements, not tests of
//! speed).

/// Frame times from the instants at which frames began, leaving out the first second (start-up,
/// shader compilation and the first uploads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTimes {
    /// Frames in the measured part.
    pub frames: usize,
    /// Median time between frames.
    pub median_ms: f64,
    /// 90th-percentile time between frames.
    pub p90_ms: f64,
    /// Mean rate over the measured part.
    pub mean_fps: f64,
}

impl FrameTimes {
    const WARM_UP_SECS: f64 = 1.0;

    pub fn of(starts: &[std::time::Instant]) -> Self {
        let Some(first) = starts.first() else {
            return Self {
                frames: 0,
                median_ms: f64::NAN,
                p90_ms: f64::NAN,
                mean_fps: 0.0,
            };
        };
        let measured: Vec<_> = starts
            .iter()
            .filter(|t| t.duration_since(*first).as_secs_f64() >= Self::WARM_UP_SECS)
            .collect();
        let mut gaps_ms: Vec<f64> = measured
            .windows(2)
            .map(|w| w[1].duration_since(*w[0]).as_secs_f64() * 1e3)
            .collect();
        gaps_ms.sort_by(f64::total_cmp);
        let at = |q: f64| {
            gaps_ms
                .get(((gaps_ms.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        let span_secs = match (measured.first(), measured.last()) {
            (Some(a), Some(b)) => b.duration_since(**a).as_secs_f64(),
            _ => 0.0,
        };
        Self {
            frames: gaps_ms.len(),
            median_ms: at(0.5),
            p90_ms: at(0.9),
            mean_fps: if span_secs > 0.0 {
                gaps_ms.len() as f64 / span_secs
            } else {
                0.0
            },
        }
    }
}

/// How many frames began in the `secs` before the last one (the last left out: it is the frame
/// that reports). An idle window that has settled draws none there, however long its start-up
/// took on a loaded machine (scripts/window-check.sh runs it long enough to have settled).
pub fn frames_before_last(starts: &[std::time::Instant], secs: f64) -> usize {
    let Some((last, earlier)) = starts.split_last() else {
        return 0;
    };
    earlier
        .iter()
        .filter(|t| last.duration_since(**t).as_secs_f64() <= secs)
        .count()
}

impl std::fmt::Display for FrameTimes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Fewer than two frames have no interval between them to take a median of.
        if self.frames < 2 {
            return write!(f, "{} frames after the first second", self.frames);
        }
        write!(
            f,
            "{} frames after the first second: {:.1} frames/s, median frame {:.1} ms \
             ({:.1} frames/s), 90th percentile {:.1} ms",
            self.frames,
            self.mean_fps,
            self.median_ms,
            1e3 / self.median_ms,
            self.p90_ms
        )
    }
}
