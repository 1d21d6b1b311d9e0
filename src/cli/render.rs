//! `prsviz render`: a still of one pose, or the frames (and a GIF) of a trajectory.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::args::RenderArgs;
use prsviz_core::human::Num;
use prsviz_core::interrupt::Interrupted;
use prsviz_core::limits;
use prsviz_core::model::{Mechanism, Pose};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};
use prsviz_render::frames::{self, FrameStyle, GifWriter};
use prsviz_render::video::VideoWriter;

/// What one render run makes.
enum Job {
    Still {
        pose: Pose,
        out: PathBuf,
    },
    Sequence {
        traj: Box<TrajectoryFile>,
        frames: usize,
        dir: Option<PathBuf>,
        gif: Option<(PathBuf, u32)>,
        video: Option<PathBuf>,
    },
}

/// `render`, resolved: the style, and a still or a bounded sequence into a folder that holds no
/// stale frames.
pub struct RenderConfig {
    mech: Mechanism,
    style: FrameStyle,
    job: Job,
}

impl RenderConfig {
    pub fn resolve(args: &RenderArgs) -> Result<Self> {
        let mut inputs = super::inputs(&args.mechanism, args.trajectory.as_deref());
        if let Some(g) = &args.ghost {
            inputs.push(("--ghost", g.as_path()));
        }
        if let Some(g) = &args.ghost_trajectory
            && prsviz_core::trajectory::builtin(g).is_err()
        {
            inputs.push(("--ghost-trajectory", Path::new(g)));
        }
        let outputs: Vec<(&str, &std::path::Path)> = [
            ("--out", args.out.as_deref()),
            ("--gif", args.gif.as_deref()),
            ("--video", args.video.as_deref()),
        ]
        .into_iter()
        .filter_map(|(what, p)| p.map(|p| (what, p)))
        .collect();
        prsviz_core::output::check_distinct(&inputs, &outputs)?;
        let mech = args.mechanism.load()?;
        let style = FrameStyle {
            width: args.size.0,
            height: args.size.1,
            camera: args.camera.camera(),
            colormap: prsviz_render::IciColormap {
                min: args.ici_range.0,
                max: args.ici_range.1,
            },
            text: !args.no_text,
            ghost: match &args.ghost {
                Some(path) => Some(std::sync::Arc::new(
                    Mechanism::from_file(path).context("--ghost")?,
                )),
                None => None,
            },
            ghost_trajectory: None,
            silhouette: args.silhouette,
            ..Default::default()
        };
        let mut style = style;
        if let Some(name) = &args.ghost_trajectory {
            let motion = prsviz_core::trajectory::resolve(name).context("--ghost-trajectory")?;
            let ghost_mech = style.ghost.as_deref().unwrap_or(&mech);
            super::validate(ghost_mech, &motion, 0)
                .with_context(|| format!("--ghost-trajectory `{name}` on `{}`", ghost_mech.name))?;
            style.ghost_trajectory = Some(std::sync::Arc::new(motion));
        }
        let job = match &args.trajectory {
            None => {
                for (given, name) in [
                    (args.frames.is_some(), "--frames"),
                    (args.gif.is_some(), "--gif"),
                    (args.video.is_some(), "--video"),
                    (args.overwrite, "--overwrite"),
                ] {
                    if given {
                        bail!("{name} applies to a trajectory's frames: give --trajectory too");
                    }
                }
                let pose = args.pose.pose(&mech);
                // A pose that cannot be drawn fails here, before a GPU is asked for.
                prsviz_core::model::Kinematics::at(&mech, pose).map_err(|e| {
                    anyhow::anyhow!(
                        "pose α = {} rad, β = {} rad, z = {} m cannot be drawn: {e}",
                        Num(pose.alpha_rad),
                        Num(pose.beta_rad),
                        Num(pose.z_m)
                    )
                })?;
                let Some(out) = args.out.clone() else {
                    bail!("a still needs --out FILE.png (or `-`)");
                };
                Job::Still { pose, out }
            }
            Some(name) => {
                let traj = prsviz_core::trajectory::resolve(name)?;
                let frames = frame_count(&traj, args.frames)?;
                if let Some(gif) = &args.gif {
                    let gif_height = (args.gif_width as f64 * args.size.1 as f64
                        / args.size.0 as f64)
                        .round()
                        .max(1.0) as u64;
                    limits::check(
                        format!(
                            "the GIF {} would hold {frames} frames of {}×{gif_height} pixels: \
                             its pixels",
                            gif.display(),
                            args.gif_width
                        ),
                        frames as u64 * args.gif_width as u64 * gif_height,
                        limits::MAX_GIF_PIXELS,
                    )
                    .context("give fewer --frames or a smaller --gif-width")?;
                }
                if args.out.is_none() && args.video.is_none() {
                    bail!(
                        "a trajectory's frames need --out DIR (PNG frames), --video FILE.mp4, or both"
                    );
                }
                if let Some(v) = &args.video {
                    if prsviz_core::output::is_stdout(v) {
                        bail!("--video needs a file name, not `-`");
                    }
                    if let Some(why) = prsviz_render::video::ffmpeg_missing() {
                        bail!(why);
                    }
                }
                // Validate before asking for a GPU, so bad input fails fast and clearly.
                super::validate(&mech, &traj, 0)?;
                if let Some(dir) = &args.out {
                    prepare_frames_dir(dir, args.overwrite)?;
                }
                Job::Sequence {
                    traj: Box::new(traj),
                    frames,
                    dir: args.out.clone(),
                    gif: args.gif.clone().map(|g| (g, args.gif_width)),
                    video: args.video.clone(),
                }
            }
        };
        Ok(Self { mech, style, job })
    }

    pub fn run(self) -> Result<()> {
        let Self { mech, style, job } = self;
        let mut headless = prsviz_render::Headless::new()?;
        match job {
            Job::Still { pose, out } => {
                let frame = frames::render_pose(&mut headless.gpu(), &mech, pose, None, &style)?;
                frames::write_png(&frame, &out)?;
                eprintln!(
                    "wrote {} ({})",
                    prsviz_core::output::describe(&out),
                    headless.adapter_description()
                );
            }
            Job::Sequence {
                traj,
                frames: count,
                dir,
                gif,
                video,
            } => {
                let bar = super::progress_bar(count as u64, "frames");
                // The sequence's own rate: the trajectory's fps with the default frame count.
                let fps = if count > 1 {
                    (count - 1) as f64 / traj.duration_secs()
                } else {
                    traj.fps.unwrap_or(30.0)
                };
                let mut gif_writer = gif.as_ref().map(|(_, width)| GifWriter::new(*width, fps));
                let mut video_writer = video
                    .as_ref()
                    .map(|path| VideoWriter::start(path, style.width, style.height, fps))
                    .transpose()?;
                let workers = std::thread::available_parallelism().map_or(2, |n| n.get());
                let stats = frames::render_sequence(
                    &mut headless,
                    &mech,
                    traj.as_ref(),
                    count,
                    &style,
                    dir.as_deref(),
                    workers,
                    gif_writer.as_mut(),
                    video_writer.as_mut(),
                    &|n| {
                        if let Some(b) = &bar {
                            b.set_position(n as u64);
                        }
                    },
                )?;
                if let Some(b) = bar {
                    b.finish_and_clear();
                }
                if stats.interrupted {
                    // Dropping the video writer stops ffmpeg and removes its partial file.
                    drop(video_writer);
                    let skipped: Vec<&str> = [(gif.is_some(), "GIF"), (video.is_some(), "video")]
                        .into_iter()
                        .filter_map(|(given, what)| given.then_some(what))
                        .collect();
                    return Err(Interrupted::new(format!(
                        "{} whole frame{} of {count} written{}{}",
                        stats.frames,
                        if stats.frames == 1 { "" } else { "s" },
                        dir.as_ref()
                            .map(|d| format!(" to {}", d.display()))
                            .unwrap_or_default(),
                        if skipped.is_empty() {
                            String::new()
                        } else {
                            format!("; no {} was written", skipped.join(" or "))
                        }
                    ))
                    .into());
                }
                if let (Some(g), Some((path, _))) = (gif_writer, &gif) {
                    g.finish(path)?;
                    eprintln!("wrote {}", path.display());
                }
                if let Some(v) = video_writer {
                    let n = v.frames();
                    let path = v.finish()?;
                    eprintln!(
                        "wrote {} (H.264, {n} frames at {} frames/s, {:.3} s)",
                        path.display(),
                        Num(fps),
                        n as f64 / fps
                    );
                }
                eprintln!(
                    "rendered {} frames of `{}`{} in {:.2} s ({:.1} frames/s end to end, {:.1} \
                     render-only) on {}",
                    stats.frames,
                    traj.name(),
                    dir.as_ref()
                        .map(|d| format!(" to {}", d.display()))
                        .unwrap_or_default(),
                    stats.total_secs,
                    stats.frames as f64 / stats.total_secs,
                    stats.frames as f64 / stats.render_secs.max(1e-9),
                    headless.adapter_description()
                );
            }
        }
        Ok(())
    }
}

/// `--frames`, or duration × the file's fps (30 by default) + 1, within [`limits::MAX_FRAMES`].
fn frame_count(traj: &TrajectoryFile, frames: Option<u64>) -> Result<usize> {
    if let Some(n) = frames {
        return Ok(n as usize);
    }
    let fps = traj.fps.unwrap_or(30.0);
    let wanted = (traj.duration_secs() * fps).round() + 1.0;
    if wanted > limits::MAX_FRAMES as f64 {
        bail!(
            "trajectory `{}` lasts {} s at {} frames/s: {} frames, more than the limit of {}; \
             give --frames N",
            traj.name(),
            Num(traj.duration_secs()),
            Num(fps),
            Num(wanted),
            limits::MAX_FRAMES
        );
    }
    Ok(wanted as usize)
}

/// Whether a file name is one a frame sequence writes (`frame_00000.png`) or leaves while
/// writing (`.prsviz-….tmp`).
fn is_frame_file(name: &str) -> bool {
    let frame = name
        .strip_prefix("frame_")
        .and_then(|n| n.strip_suffix(".png"))
        .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()));
    frame || (name.starts_with(".prsviz-") && name.ends_with(".tmp"))
}

/// A frames folder must be new or empty; with `overwrite`, the frames already in it are removed
/// first (other files stay).
fn prepare_frames_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if prsviz_core::output::is_stdout(dir) {
        bail!("a trajectory's frames go to a folder: --out needs a folder, not `-`");
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) if dir.exists() && !dir.is_dir() => {
            return Err(e).with_context(|| {
                format!("--out {} is a file; frames go to a folder", dir.display())
            });
        }
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", dir.display())),
    };
    let names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if names.is_empty() {
        return Ok(());
    }
    if !overwrite {
        let frames = names.iter().filter(|n| is_frame_file(n)).count();
        bail!(
            "{} is not empty ({} files, {frames} of them frames of an earlier run): give \
             --overwrite to replace its frames, or choose a new folder",
            dir.display(),
            names.len()
        );
    }
    for name in names.iter().filter(|n| is_frame_file(n)) {
        let path = dir.join(name);
        std::fs::remove_file(&path)
            .with_context(|| format!("cannot remove the old frame {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn frame_files_are_recognised() {
        assert!(super::is_frame_file("frame_00000.png"));
        assert!(super::is_frame_file("frame_123456.png"));
        assert!(super::is_frame_file(".prsviz-abc.tmp"));
        assert!(!super::is_frame_file("frame_.png"));
        assert!(!super::is_frame_file("frame_0001.jpg"));
        assert!(!super::is_frame_file("notes.txt"));
    }
}
