//! Headless frames: one pose to a PNG, or a trajectory to numbered PNGs (and a GIF), with PNG
//! encoding on a worker pool beside the rendering.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;

use anyhow::{Context, Result, anyhow};

use super::camera::Camera;
use super::gpu::{Antialiasing, Gpu, Headless, Shading, project};
use super::overlay::{self, Canvas, OverlayInfo};
use super::scene::{IciColormap, Palette, Role, Scene, build_scene};
use prsviz_core::model::coupling::JointMass;
use prsviz_core::model::{AnalysisOptions, Coupling, Kinematics, Mechanism, Pose};
use prsviz_core::output::{write_atomically, write_whole};
use prsviz_core::trajectory::{Trajectory, TrajectoryFile};

/// How frames look.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStyle {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub colormap: IciColormap,
    pub palette: Palette,
    /// Draw t, α, β, z and the per-leg values as text (the colour bar is always drawn).
    pub text: bool,
    pub shading: Shading,
    pub antialiasing: Antialiasing,
    /// The highest slider over the whole motion shown, so the rails stay the same length in
    /// every frame of a sequence (set by [`render_sequence`]).
    pub highest_slider_m: Option<f64>,
    /// A second design drawn as a translucent ghost at the same pose (the window's design A,
    /// `render --ghost`); where it cannot stand there, the frame says so.
    pub ghost: Option<std::sync::Arc<Mechanism>>,
    /// The ghost moves along this trajectory, at the frame's time, instead of standing at the
    /// frame's pose (`render --ghost-trajectory`: a measured run's commanded motion beside the
    /// measured one). It is drawn with [`FrameStyle::ghost`]'s design, or the frame's own.
    pub ghost_trajectory: Option<std::sync::Arc<TrajectoryFile>>,
    /// The mechanism's silhouette only: its parts black on white, no floor, ghost, text or
    /// colour bar (`render --silhouette`: what the HTML page's test compares with the page's).
    pub silhouette: bool,
}

impl Default for FrameStyle {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            camera: Camera::default(),
            colormap: IciColormap::default(),
            palette: Palette::default(),
            text: true,
            shading: Shading::Lit,
            antialiasing: Antialiasing::Msaa4,
            highest_slider_m: None,
            ghost: None,
            ghost_trajectory: None,
            silhouette: false,
        }
    }
}

/// A rendered frame: RGBA rows, top to bottom.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// The scene and overlay of one pose.
pub fn compose(
    mech: &Mechanism,
    pose: Pose,
    time_secs: Option<f64>,
    style: &FrameStyle,
) -> Result<(Scene, OverlayInfo)> {
    let kin = Kinematics::at(mech, pose).map_err(|e| anyhow!("{e}"))?;
    let coupling = JointMass::of(mech, &kin, &AnalysisOptions::default())
        .ok()
        .map(|j| j.coupling);
    Ok(compose_analysed(mech, &kin, coupling, time_secs, style))
}

/// The scene and overlay of a pose already analysed (`coupling` is `None` where J is
/// singular): the window builds its view from its per-pose view model this way.
pub fn compose_analysed(
    mech: &Mechanism,
    kin: &Kinematics,
    coupling: Option<Coupling>,
    time_secs: Option<f64>,
    style: &FrameStyle,
) -> (Scene, OverlayInfo) {
    let pose = kin.pose;
    let mut scene = build_scene(
        mech,
        kin,
        coupling.as_ref(),
        &style.colormap,
        &style.palette,
        style.highest_slider_m,
    );
    let mut warnings: Vec<String> = match &coupling {
        Some(c) => c.warnings().map(|w| w.to_string()).collect(),
        None => vec!["J is singular: no coupling index".into()],
    };
    // The ghost's label only when the ghost is drawn; where it cannot stand, the reason.
    let mut ghost_drawn = None;
    let ghost_mech = match (&style.ghost, &style.ghost_trajectory) {
        (Some(other), _) => Some(other.as_ref()),
        (None, Some(_)) => Some(mech),
        (None, None) => None,
    };
    if let Some(other) = ghost_mech {
        let (ghost_pose, label) = match &style.ghost_trajectory {
            Some(motion) => {
                let label = if style.ghost.is_some() {
                    format!("{} ({})", motion.name(), other.name)
                } else {
                    motion.name().to_owned()
                };
                // Past its end the ghost rests at its last pose.
                let t = time_secs.unwrap_or(0.0).clamp(0.0, motion.duration_secs());
                (motion.sample(t).pose, label)
            }
            None => (pose, other.name.clone()),
        };
        match Kinematics::at(other, ghost_pose) {
            Ok(k) => {
                let ghost = build_scene(other, &k, None, &style.colormap, &style.palette, None);
                super::scene::add_ghost(&mut scene, &ghost);
                ghost_drawn = Some(label);
            }
            Err(e) => warnings.push(format!("the ghost ({label}) cannot stand here: {e}")),
        }
    }
    if style.silhouette {
        scene
            .parts
            .retain(|p| !matches!(p.role, Role::Floor | Role::Ghost));
        for p in &mut scene.parts {
            p.colour = glam::Vec3::ZERO;
        }
    }
    let size = (style.width, style.height);
    let leg_labels = std::array::from_fn(|i| {
        scene
            .parts
            .iter()
            .find(|p| p.role == Role::Slider(i))
            .and_then(|p| {
                project(
                    &scene,
                    &style.camera,
                    size,
                    p.world_from_part.w_axis.truncate(),
                )
            })
    });
    let marks = limit_marks(mech, kin, &|world| {
        project(&scene, &style.camera, size, world)
    });
    let info = OverlayInfo {
        time_secs,
        alpha_rad: pose.alpha_rad,
        beta_rad: pose.beta_rad,
        z_m: pose.z_m,
        coupling: coupling.map(|c| (c.ici, c.dominance_kg)),
        warnings,
        leg_labels,
        show_text: style.text,
        ghost: ghost_drawn,
        marks,
    };
    (scene, info)
}

/// How near its limit a joint is marked (degrees).
pub const NEAR_LIMIT_DEG: f64 = 3.0;

/// A built machine's marks at the pose `kin` is of (docs/real-machine.md): each joint within
/// [`NEAR_LIMIT_DEG`] of its limit or beyond it, at the joint, with its angle; and with
/// `[shapes]` the two parts that come closest, a line between their closest points with the
/// clearance. None for a mechanism without limits.
pub fn limit_marks(
    mech: &Mechanism,
    kin: &Kinematics,
    project: &dyn Fn(glam::Vec3) -> Option<(f32, f32)>,
) -> Vec<crate::overlay::Mark> {
    use crate::overlay::Mark;
    let Some(real) = prsviz_core::model::RealLimits::of(mech) else {
        return Vec::new();
    };
    let v = |p: &nalgebra::Vector3<f64>| glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32);
    let l = real.at(mech, kin, None);
    let j = &mech.joints;
    let mut marks = Vec::new();
    for i in 0..3 {
        let leg = &kin.legs[i];
        let spherical = l.angles.spherical_deg[i];
        if let Some(cone) = j.spherical_max_deg
            && spherical >= cone - NEAR_LIMIT_DEG
            && let Some(at) = project(v(&leg.platform_point_m))
        {
            marks.push(Mark {
                at,
                to: None,
                text: format!("{spherical:.1}°"),
                broken: spherical > cone,
            });
        }
        let revolute = l.angles.revolute_deg[i];
        let ends = [j.revolute_min_deg, j.revolute_max_deg];
        let beyond =
            ends[0].is_some_and(|lo| revolute < lo) || ends[1].is_some_and(|hi| revolute > hi);
        let near = ends
            .iter()
            .flatten()
            .any(|end| (revolute - end).abs() <= NEAR_LIMIT_DEG);
        if (near || beyond)
            && let Some(at) = project(v(&leg.slider_m))
        {
            marks.push(Mark {
                at,
                to: None,
                text: format!("{revolute:.1}°"),
                broken: beyond,
            });
        }
    }
    if let (Some(shapes), Some(c)) = (real.shapes(), l.clearance) {
        let solids = prsviz_core::model::interference::Solids::at(mech, shapes, kin);
        if let Some((p, q)) = solids.witness(c.pair)
            && let (Some(at), Some(to)) = (project(v(&p)), project(v(&q)))
        {
            marks.push(Mark {
                at,
                to: Some(to),
                text: format!("{:.2} mm", 1e3 * c.distance_m),
                broken: c.distance_m < shapes.clearance_m,
            });
        }
    }
    marks
}

/// Renders one pose, on the headless device or the window's.
pub fn render_pose(
    gpu: &mut Gpu<'_>,
    mech: &Mechanism,
    pose: Pose,
    time_secs: Option<f64>,
    style: &FrameStyle,
) -> Result<Frame> {
    let (scene, info) = compose(mech, pose, time_secs, style)?;
    Ok(render_composed(gpu, &scene, &info, style)?)
}

/// Renders a scene with its overlay.
pub fn render_composed(
    gpu: &mut Gpu<'_>,
    scene: &Scene,
    info: &OverlayInfo,
    style: &FrameStyle,
) -> Result<Frame, super::RenderError> {
    let shading = if style.silhouette {
        Shading::Albedo
    } else {
        style.shading
    };
    let mut rgba = gpu.render_rgba(
        scene,
        &style.camera,
        style.width,
        style.height,
        shading,
        style.antialiasing,
    )?;
    if style.silhouette {
        // Black parts on the light background: a pixel is the mechanism's where it is darker
        // than halfway (the antialiased edge decides by its coverage).
        for px in rgba.chunks_exact_mut(4) {
            let dark = (px[0] as u32 + px[1] as u32 + px[2] as u32) < 3 * 100;
            let v = if dark { 0 } else { 255 };
            px[..3].fill(v);
            px[3] = 255;
        }
    } else if style.shading == Shading::Lit {
        let mut canvas = Canvas {
            pixels: &mut rgba,
            width: style.width,
            height: style.height,
        };
        overlay::draw(&mut canvas, &style.colormap, info);
    }
    Ok(Frame {
        width: style.width,
        height: style.height,
        rgba,
    })
}

/// PNG bytes of a frame. Fast compression: a 1280×720 frame encodes in a few milliseconds.
pub fn encode_png(frame: &Frame, out: &mut dyn Write) -> Result<()> {
    use image::ImageEncoder;
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    );
    encoder.write_image(
        &frame.rgba,
        frame.width,
        frame.height,
        image::ExtendedColorType::Rgba8,
    )?;
    Ok(())
}

/// PNG bytes of a frame for where size counts more than time (a notebook stores it): the
/// colour alone (every pixel is opaque) at the best compression, two thirds of
/// [`encode_png`]'s bytes (48 kB for a 480×300 still) in a few times its time.
pub fn encode_png_compact(frame: &Frame, out: &mut dyn Write) -> Result<()> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = frame
        .rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        out,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    );
    encoder.write_image(
        &rgb,
        frame.width,
        frame.height,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(())
}

/// Writes one frame as a PNG, atomically (a signal lets it finish: frames are small).
pub fn write_png(frame: &Frame, path: &Path) -> Result<()> {
    write_whole(path, |out| encode_png(frame, out))
}

/// Where frame k of a sequence goes.
pub fn frame_path(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("frame_{k:05}.png"))
}

/// Timings of a sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SequenceStats {
    /// Frames written whole (all of them, unless interrupted).
    pub frames: usize,
    pub render_secs: f64,
    pub total_secs: f64,
    /// A signal stopped the sequence early (see `prsviz_core::interrupt`); the frames written are
    /// `frame_00000.png` up to `frames − 1`.
    pub interrupted: bool,
}

/// Renders `frames` frames of `traj` over [0, duration]: into `dir` as `frame_00000.png`, …
/// when given (the PNGs are encoded and written by `workers` threads while the next frames
/// render; each is written atomically), into `gif` (downscaled) and into `video` (streamed to
/// its encoder as it is rendered) when given. A signal (SIGINT, SIGTERM) stops it after the
/// frames already rendered are written.
#[allow(clippy::too_many_arguments)]
pub fn render_sequence(
    headless: &mut Headless,
    mech: &Mechanism,
    traj: &dyn Trajectory,
    frames: usize,
    style: &FrameStyle,
    dir: Option<&Path>,
    workers: usize,
    mut gif: Option<&mut GifWriter>,
    mut video: Option<&mut super::video::VideoWriter>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SequenceStats> {
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let times = traj.sample_times(frames);
    let highest = times
        .iter()
        .filter_map(|&t| Kinematics::at(mech, traj.sample(t).pose).ok())
        .flat_map(|k| k.legs.map(|l| l.slider_height_m))
        .fold(f64::MIN, f64::max);
    let style = &FrameStyle {
        highest_slider_m: Some(highest),
        ..style.clone()
    };
    let started = std::time::Instant::now();
    let mut render_secs = 0.0;
    let mut interrupted = false;
    let done = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    std::thread::scope(|scope| -> Result<()> {
        let (tx, rx) = mpsc::sync_channel::<(usize, Frame)>(workers * 2);
        let rx = std::sync::Arc::new(std::sync::Mutex::new(rx));
        let (err_tx, err_rx) = mpsc::channel::<anyhow::Error>();
        // Without a folder no PNG is written: the workers only count the frames.
        let handles: Vec<_> = (0..workers.max(1))
            .map(|_| {
                let rx = rx.clone();
                let err_tx = err_tx.clone();
                let done = done.clone();
                scope.spawn(move || {
                    loop {
                        let job = match rx.lock() {
                            Ok(guard) => guard.recv(),
                            Err(_) => return,
                        };
                        let Ok((k, frame)) = job else { return };
                        if let Some(dir) = dir
                            && let Err(e) = write_png(&frame, &frame_path(dir, k))
                        {
                            let _ = err_tx.send(e);
                            return;
                        }
                        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        progress(n);
                    }
                })
            })
            .collect();
        drop(err_tx);
        for (k, &t) in times.iter().enumerate() {
            if let Ok(e) = err_rx.try_recv() {
                return Err(e);
            }
            if prsviz_core::interrupt::requested() {
                interrupted = true;
                break;
            }
            let s = traj.sample(t);
            let t0 = std::time::Instant::now();
            let frame = match render_pose(&mut headless.gpu(), mech, s.pose, Some(t), style) {
                Ok(frame) => frame,
                // A frame over a megapixel stopped between its bands: the frames before it
                // are whole, as for a stop between frames.
                Err(e)
                    if matches!(
                        e.downcast_ref::<super::RenderError>(),
                        Some(super::RenderError::Interrupted)
                    ) =>
                {
                    interrupted = true;
                    break;
                }
                Err(e) => {
                    return Err(
                        e.context(format!("frame {k} (t = {} s)", prsviz_core::human::Num(t)))
                    );
                }
            };
            render_secs += t0.elapsed().as_secs_f64();
            if let Some(g) = gif.as_deref_mut() {
                g.push(&frame)?;
            }
            if let Some(v) = video.as_deref_mut() {
                v.push(&frame).with_context(|| {
                    format!(
                        "frame {k} (t = {} s) into the video",
                        prsviz_core::human::Num(t)
                    )
                })?;
            }
            if tx.send((k, frame)).is_err() {
                break;
            }
        }
        drop(tx);
        for h in handles {
            let _ = h.join();
        }
        if let Ok(e) = err_rx.try_recv() {
            return Err(e);
        }
        Ok(())
    })?;
    Ok(SequenceStats {
        frames: done.load(std::sync::atomic::Ordering::Relaxed),
        render_secs,
        total_secs: started.elapsed().as_secs_f64(),
        interrupted,
    })
}

/// Collects frames into an animated GIF, downscaled to a width.
pub struct GifWriter {
    frames: Vec<image::Frame>,
    width: u32,
    delay_ms: u32,
}

impl GifWriter {
    pub fn new(width: u32, fps: f64) -> Self {
        Self {
            frames: Vec::new(),
            width,
            delay_ms: (1000.0 / fps.max(1.0)).round() as u32,
        }
    }

    pub fn push(&mut self, frame: &Frame) -> Result<()> {
        let img = image::RgbaImage::from_raw(frame.width, frame.height, frame.rgba.clone())
            .ok_or_else(|| anyhow!("frame buffer has the wrong size"))?;
        let h = (self.width as f64 * frame.height as f64 / frame.width as f64).round() as u32;
        let small = image::imageops::resize(
            &img,
            self.width,
            h.max(1),
            image::imageops::FilterType::Triangle,
        );
        self.frames.push(image::Frame::from_parts(
            small,
            0,
            0,
            image::Delay::from_numer_denom_ms(self.delay_ms, 1),
        ));
        Ok(())
    }

    /// Encodes the collected frames into `path`, atomically, looping forever.
    pub fn finish(self, path: &Path) -> Result<()> {
        write_atomically(path, |out| {
            let mut enc = image::codecs::gif::GifEncoder::new_with_speed(out, 10);
            enc.set_repeat(image::codecs::gif::Repeat::Infinite)?;
            enc.encode_frames(self.frames)?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The marks of paper-built (projected by x, y alone): at home only the clearance, between
    /// link 1 and the platform's rim; at the stop α = 33.2° the ball joints of legs 2 and 3 at
    /// their 30° cone, near (not beyond); past the cone, beyond; the paper, without limits,
    /// none.
    #[test]
    fn marks_show_the_joints_near_their_limits_and_the_closest_parts() {
        let built = Mechanism::preset("paper-built").unwrap();
        let flat = |p: glam::Vec3| Some((p.x, p.y));
        let at = |a_deg: f64| {
            let pose = Pose::new(a_deg.to_radians(), 0.0, built.geometry.home_z_m);
            limit_marks(&built, &Kinematics::at(&built, pose).unwrap(), &flat)
        };
        let home = at(0.0);
        assert_eq!(home.len(), 1, "{home:?}");
        assert!(home[0].to.is_some() && home[0].text == "3.90 mm" && !home[0].broken);
        let stop = at(33.2);
        let rings: Vec<_> = stop.iter().filter(|m| m.to.is_none()).collect();
        assert_eq!(rings.len(), 2, "{stop:?}");
        assert!(
            rings
                .iter()
                .all(|m| m.text.starts_with("30.0") || m.text.starts_with("29.9"))
        );
        assert!(rings.iter().all(|m| !m.broken));
        let past = at(36.0);
        let rings: Vec<_> = past.iter().filter(|m| m.to.is_none()).collect();
        assert!(
            rings.len() >= 2 && rings.iter().all(|m| m.broken),
            "{past:?}"
        );
        let paper = Mechanism::paper();
        let k = Kinematics::at(&paper, Pose::new(0.6, 0.0, paper.geometry.home_z_m)).unwrap();
        assert!(limit_marks(&paper, &k, &flat).is_empty());
    }
}
