//! H.264 video of a frame sequence, streamed to the `ffmpeg` program.
//!
//! Frames go to ffmpeg's standard input as raw RGBA as they are rendered (none is held beyond
//! the pipe's buffer), at a fixed rate that is the video's, whatever the render speed. ffmpeg
//! encodes them with libx264 into yuv420p (what every player and browser decodes), padding an
//! odd width or height by one pixel (4:2:0 needs even sides), into a temporary file beside the
//! output that is renamed into place only when ffmpeg succeeds: an error or an interruption
//! leaves no partial video.
//!
//! Why the program and not a Rust encoder: the well-kept pure-Rust encoders write other codecs
//! (rav1e: AV1), and the H.264 crates build Cisco's OpenH264 from C++ sources, a larger and
//! slower dependency than a program that every distribution packages; a missing `ffmpeg` is
//! reported by name, with its package.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{Context, Result, anyhow, bail};

use super::frames::Frame;

/// The program run.
pub const FFMPEG: &str = "ffmpeg";

/// Why ffmpeg (which encodes) or ffprobe (which checks the result) cannot be used, or `None`
/// when `-version` of both runs.
pub fn ffmpeg_missing() -> Option<String> {
    [FFMPEG, FFPROBE].into_iter().find_map(|program| {
        match Command::new(program)
            .arg("-version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
        {
            Ok(s) if s.success() => None,
            Ok(s) => Some(format!("`{program} -version` failed ({s})")),
            Err(e) => Some(format!(
                "--video needs the `{program}` program, which could not be run ({e}): install \
                 the `ffmpeg` package (Debian and Ubuntu: apt-get install ffmpeg)"
            )),
        }
    })
}

/// An H.264 encoder running in ffmpeg, fed frame by frame.
pub struct VideoWriter {
    child: Child,
    /// The registrations that let a signal's backstop end ffmpeg and remove the partial file.
    _registered: (
        prsviz_core::interrupt::ChildProcess,
        prsviz_core::interrupt::TemporaryFile,
    ),
    stdin: Option<ChildStdin>,
    width: u32,
    height: u32,
    temp: PathBuf,
    out: PathBuf,
    frames: usize,
    /// The video is in place: nothing to clean up on drop.
    finished: bool,
}

impl VideoWriter {
    /// Starts ffmpeg for `width` × `height` frames at `fps` frames per second into `out`.
    pub fn start(out: &Path, width: u32, height: u32, fps: f64) -> Result<Self> {
        if !(fps.is_finite() && fps > 0.0) {
            bail!(
                "the video's frame rate must be positive, got {}",
                prsviz_core::human::Num(fps)
            );
        }
        if let Some(why) = ffmpeg_missing() {
            bail!(why);
        }
        let dir = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let name = out
            .file_name()
            .ok_or_else(|| anyhow!("--video {} names no file", out.display()))?
            .to_string_lossy();
        let temp = dir.join(format!(".{name}.{}.part.mp4", std::process::id()));
        let mut child = Command::new(FFMPEG)
            .args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
            .args(["-s", &format!("{width}x{height}")])
            // A rational rate: 30 stays exactly 30, 29.97 becomes 2997/100.
            .args(["-framerate", &rate(fps)])
            .args(["-i", "-"])
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args([
                "-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "medium",
            ])
            .args(["-crf", "18", "-movflags", "+faststart", "-f", "mp4"])
            .arg(&temp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("cannot start {FFMPEG}"))?;
        let stdin = child.stdin.take();
        let registered = (
            prsviz_core::interrupt::ChildProcess::register(child.id()),
            prsviz_core::interrupt::TemporaryFile::register(&temp),
        );
        Ok(Self {
            child,
            _registered: registered,
            stdin,
            width,
            height,
            temp,
            out: out.to_path_buf(),
            frames: 0,
            finished: false,
        })
    }

    /// Sends one frame (it must have the size the writer was started with).
    pub fn push(&mut self, frame: &Frame) -> Result<()> {
        if (frame.width, frame.height) != (self.width, self.height) {
            bail!(
                "a {}×{} frame for a {}×{} video",
                frame.width,
                frame.height,
                self.width,
                self.height
            );
        }
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| anyhow!("the video is already finished"))?;
        if let Err(e) = stdin.write_all(&frame.rgba) {
            // ffmpeg stopped reading: its own message says why.
            self.stdin = None;
            let why = self.wait_message();
            let _ = std::fs::remove_file(&self.temp);
            bail!("{FFMPEG} stopped taking frames ({e}){why}");
        }
        self.frames += 1;
        Ok(())
    }

    /// Frames sent so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    fn wait_message(&mut self) -> String {
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        let status = self.child.wait();
        match status {
            Ok(s) if s.success() => String::new(),
            Ok(s) => format!(": {FFMPEG} {s}: {}", err.trim()),
            Err(e) => format!(": {e}"),
        }
    }

    /// Closes the stream, waits for ffmpeg and moves the video into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        drop(self.stdin.take());
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = std::io::Read::read_to_string(&mut e, &mut err);
        }
        let status = self.child.wait().context("waiting for ffmpeg")?;
        if !status.success() {
            let _ = std::fs::remove_file(&self.temp);
            bail!("{FFMPEG} failed ({status}): {}", err.trim());
        }
        // ffmpeg can exit 0 having written less than it was given (a full disk): the video
        // counts as written only when it holds every frame sent.
        match video_frames(&self.temp) {
            Ok(n) if n == self.frames as u64 => {}
            Ok(n) => {
                let _ = std::fs::remove_file(&self.temp);
                bail!(
                    "the video holds {n} of the {} frames sent ({FFMPEG} exited 0: a full disk?); \
                     nothing was written to {}",
                    self.frames,
                    self.out.display()
                );
            }
            Err(e) => {
                let _ = std::fs::remove_file(&self.temp);
                return Err(e.context(format!(
                    "the video could not be checked; nothing was written to {}",
                    self.out.display()
                )));
            }
        }
        std::fs::rename(&self.temp, &self.out).with_context(|| {
            format!("cannot move the video into place at {}", self.out.display())
        })?;
        self.finished = true;
        Ok(self.out.clone())
    }
}

/// A writer dropped before [`VideoWriter::finish`] (an error, an interruption) stops ffmpeg and
/// removes the partial file.
impl Drop for VideoWriter {
    fn drop(&mut self) {
        if !self.finished {
            drop(self.stdin.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// The program that counts a video's frames.
pub const FFPROBE: &str = "ffprobe";

/// The number of video frames (packets) in the file at `path`, as ffprobe counts them.
fn video_frames(path: &Path) -> Result<u64> {
    let out = Command::new(FFPROBE)
        .args(["-v", "error", "-select_streams", "v:0", "-count_packets"])
        .args(["-show_entries", "stream=nb_read_packets", "-of", "csv=p=0"])
        .arg(path)
        .stdin(Stdio::null())
        .output()
        .with_context(|| {
            format!("cannot run `{FFPROBE}` (it comes with ffmpeg: apt-get install ffmpeg)")
        })?;
    // A file ffprobe cannot read holds no frames.
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(if out.status.success() {
        text.trim().parse().unwrap_or(0)
    } else {
        0
    })
}

/// fps as ffmpeg's rational `N/D` with D a power of ten up to 1000.
fn rate(fps: f64) -> String {
    for d in [1u64, 10, 100, 1000] {
        let n = fps * d as f64;
        if (n - n.round()).abs() < 1e-9 * n.max(1.0) {
            return format!("{}/{d}", n.round() as u64);
        }
    }
    format!("{}/1000", (fps * 1000.0).round() as u64)
}

#[cfg(test)]
mod tests {
    #[test]
    fn rates_are_exact_rationals() {
        assert_eq!(super::rate(30.0), "30/1");
        assert_eq!(super::rate(29.97), "2997/100");
        assert_eq!(super::rate(12.5), "125/10");
    }
}
