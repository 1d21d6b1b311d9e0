//! The renderer: shaders validated by naga (no GPU), golden images, colours that follow ICI.
//!
//! The GPU tests need an adapter; `scripts/test.sh` installs Mesa's lavapipe and pins
//! `WGPU_BACKEND=vulkan`, so every machine renders the same way. Without any adapter they fail,
//! unless `PRSVIZ_SKIP_GPU_TESTS=1` says to skip them (they then print that they were skipped).

use std::path::{Path, PathBuf};

use eframe::egui_wgpu::wgpu::naga;
use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
use prsviz_core::trajectory::{self, Trajectory};
use prsviz_render::frames::{self, FrameStyle};
use prsviz_render::gpu::project;
use prsviz_render::scene::Role;
use prsviz_render::{Antialiasing, Camera, Headless, IciColormap, Shading};

#[test]
fn every_shader_validates_with_naga() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        let source = std::fs::read_to_string(&path).unwrap();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
        count += 1;
    }
    assert!(count >= 1, "no shaders found in {}", dir.display());
}

fn headless() -> Option<Headless> {
    if crate::binary::gpu_tests_skipped() {
        return None;
    }
    Some(Headless::new().unwrap_or_else(|e| panic!("{e}")))
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Compares a frame with its stored image, or stores it when `UPDATE_GOLDEN=1`.
///
/// Tolerance: the images were made with lavapipe (Mesa's Vulkan rasteriser). Another Mesa
/// version or CPU moves antialiased edges and text by a pixel and shaded colours by a level or
/// two; the geometry, colours and layout cannot change without moving far more. So: at most 2 %
/// of pixels may differ by more than 24 levels in any channel, and the mean difference over all
/// channels must stay under 1.5 levels.
fn check_golden(name: &str, frame: &frames::Frame) {
    let path = golden_dir().join(format!("{name}.png"));
    if std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        frames::write_png(frame, &path).unwrap();
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 makes it)", path.display()))
        .to_rgba8();
    assert_eq!(
        (golden.width(), golden.height()),
        (frame.width, frame.height)
    );
    let mut far = 0usize;
    let mut sum = 0u64;
    for (a, b) in golden.as_raw().chunks(4).zip(frame.rgba.chunks(4)) {
        let d: Vec<u32> = (0..3)
            .map(|c| (a[c] as i32 - b[c] as i32).unsigned_abs())
            .collect();
        sum += d.iter().map(|&x| x as u64).sum::<u64>();
        if d.iter().any(|&x| x > 24) {
            far += 1;
        }
    }
    let pixels = (frame.width * frame.height) as usize;
    let mean = sum as f64 / (3 * pixels) as f64;
    let share = far as f64 / pixels as f64;
    if share > 0.02 || mean > 1.5 {
        let out = std::env::temp_dir().join(format!("prsviz-{name}-actual.png"));
        let _ = frames::write_png(frame, &out);
        panic!(
            "{name}: {:.2} % of pixels far off, mean difference {mean:.2} levels (actual: {})",
            100.0 * share,
            out.display()
        );
    }
}

fn small_style() -> FrameStyle {
    FrameStyle {
        width: 480,
        height: 270,
        ..Default::default()
    }
}

#[test]
fn golden_images_of_home_tilt_and_paper_eq23() {
    let Some(mut gpu) = headless() else { return };
    let mech = Mechanism::paper();
    let style = small_style();
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let frame = frames::render_pose(&mut gpu.gpu(), &mech, home, None, &style).unwrap();
    check_golden("home", &frame);
    let tilted = Pose::new(12f64.to_radians(), -8f64.to_radians(), 0.095);
    let frame = frames::render_pose(&mut gpu.gpu(), &mech, tilted, None, &style).unwrap();
    check_golden("tilted", &frame);
    let eq23 = trajectory::builtin("paper-eq23").unwrap();
    let s = eq23.sample(2.0);
    let frame = frames::render_pose(&mut gpu.gpu(), &mech, s.pose, Some(2.0), &style).unwrap();
    check_golden("paper-eq23-t2", &frame);
}

/// The inverse of the colour map: the ICI whose colour is nearest to `rgb`.
fn ici_of(colormap: &IciColormap, rgb: [u8; 3]) -> f64 {
    let steps = 2000;
    (0..=steps)
        .map(|k| colormap.min + (colormap.max - colormap.min) * k as f64 / steps as f64)
        .min_by_key(|&ici| {
            let c = colormap.srgb8(ici);
            (0..3)
                .map(|i| (c[i] as i32 - rgb[i] as i32).pow(2))
                .sum::<i32>()
        })
        .unwrap()
}

/// Pixels at the middle of each link, rendered without lighting, map back through the colour
/// map to that leg's ICI. Tolerance 0.005: viridis changes by at least about one 8-bit level per
/// 1/256 of its range, so byte rounding (±1 level) moves the recovered value by at most about
/// 0.6/256 ≈ 0.0024 over the default range [0, 0.6]; 0.005 doubles that.
#[test]
fn link_colours_follow_ici() {
    let Some(mut gpu) = headless() else { return };
    let mech = Mechanism::paper();
    let style = FrameStyle {
        width: 640,
        height: 640,
        shading: Shading::Albedo,
        text: false,
        camera: Camera {
            azimuth_deg: -90.0,
            elevation_deg: 89.0,
            orthographic: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let poses = [
        Pose::new(0.0, 0.0, mech.geometry.home_z_m),
        Pose::new(-20f64.to_radians(), 14f64.to_radians(), 0.09),
    ];
    let mut seen = Vec::new();
    // Both ways of sampling: the window plays single-sampled on a software rasteriser.
    for (pose, antialiasing) in poses
        .iter()
        .flat_map(|p| [Antialiasing::Msaa4, Antialiasing::Off].map(|a| (*p, a)))
    {
        let style = FrameStyle {
            antialiasing,
            ..style.clone()
        };
        let a = StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).unwrap();
        let (scene, _) = frames::compose(&mech, pose, None, &style).unwrap();
        let frame = frames::render_pose(&mut gpu.gpu(), &mech, pose, None, &style).unwrap();
        for i in 0..3 {
            let link = scene
                .parts
                .iter()
                .find(|p| p.role == Role::Link(i))
                .unwrap();
            // The unit cylinder's axis runs along z from 0 to 1: its middle is (0, 0, 0.5).
            let mid = link
                .world_from_part
                .transform_point3(glam::Vec3::new(0.0, 0.0, 0.5));
            let (x, y) = project(&scene, &style.camera, (style.width, style.height), mid).unwrap();
            let k = ((y.round() as u32 * style.width + x.round() as u32) * 4) as usize;
            let rgb = [frame.rgba[k], frame.rgba[k + 1], frame.rgba[k + 2]];
            let got = ici_of(&style.colormap, rgb);
            let want = a.coupling.ici[i].clamp(style.colormap.min, style.colormap.max);
            assert!(
                (got - want).abs() < 0.005,
                "pose {pose:?} ({antialiasing:?}) leg {}: pixel {rgb:?} reads ICI {got:.4}, \
                 model says {want:.4}",
                i + 1
            );
            seen.push(want);
        }
    }
    // The two poses really differ in ICI, so the test tells colours apart.
    assert!((seen[0] - seen[6]).abs() > 0.05, "{seen:?}");
}

/// One sample a pixel draws the same picture as 4× multisampling except along edges: the two
/// differ, so multisampling really is on, but in few pixels. Bound: in the 480×270 tilted frame
/// 1.1 % of the pixels differ by more than 8 levels (lavapipe, Mesa 22.3); 4 % leaves room for
/// other drivers, while a wrong pose, camera or colour (which moves far more) still fails.
#[test]
fn single_sampled_frames_differ_only_at_edges() {
    let Some(mut gpu) = headless() else { return };
    let mech = Mechanism::paper();
    let tilted = Pose::new(12f64.to_radians(), -8f64.to_radians(), 0.095);
    let render = |gpu: &mut Headless, antialiasing| {
        let style = FrameStyle {
            antialiasing,
            text: false,
            ..small_style()
        };
        frames::render_pose(&mut gpu.gpu(), &mech, tilted, None, &style).unwrap()
    };
    let msaa = render(&mut gpu, Antialiasing::Msaa4);
    let single = render(&mut gpu, Antialiasing::Off);
    let pixels = msaa.rgba.len() / 4;
    let differing = msaa
        .rgba
        .chunks(4)
        .zip(single.rgba.chunks(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count();
    let share = differing as f64 / pixels as f64;
    assert!(differing > 0, "multisampling changed nothing");
    assert!(share < 0.04, "{:.2} % of the pixels differ", 100.0 * share);
}

/// A frame drawn in bands of rows (as a frame over [`prsviz_render::gpu::BAND_PIXELS`] is, so
/// that a stop is seen between bands) is the frame drawn whole: each band's projection puts its
/// pixels where the frame's are. Bands of 37 rows (not dividing 270, so the last is short) and
/// of one row; with shadows, lit and 4× multisampled. Measured here (lavapipe): 6 and 7 of the
/// 129 600 pixels differ by more than 2 levels, 3 and 4 by more than 8 (at most 40: an edge's
/// sample moved across by the float rounding of the band's scale). Bound: 0.1 % of pixels
/// (130) past 8 levels, 30 times what is seen, while a band misplaced by one row moves every
/// edge of the frame (thousands of pixels).
#[test]
fn a_frame_drawn_in_bands_is_the_frame_drawn_whole() {
    let Some(mut gpu) = headless() else { return };
    let mech = Mechanism::paper();
    let tilted = Pose::new(12f64.to_radians(), -8f64.to_radians(), 0.095);
    let style = FrameStyle {
        text: false,
        ..small_style()
    };
    let (scene, _) = frames::compose(&mech, tilted, None, &style).unwrap();
    let size = (style.width, style.height);
    let mut draw = |band_pixels| {
        gpu.gpu()
            .render_rgba_in_bands(
                &scene,
                &style.camera,
                size,
                Shading::Lit,
                Antialiasing::Msaa4,
                band_pixels,
            )
            .unwrap()
    };
    let whole = draw(u32::MAX);
    for rows in [37, 1] {
        let banded = draw(rows * size.0);
        assert_eq!(banded.len(), whole.len());
        let diffs: Vec<u8> = whole
            .iter()
            .zip(&banded)
            .map(|(a, b)| a.abs_diff(*b))
            .collect();
        let worst = diffs.iter().copied().max().unwrap_or(0);
        let far = diffs.chunks(4).filter(|p| p.iter().any(|&d| d > 8)).count();
        let share = far as f64 / (diffs.len() / 4) as f64;
        let past2 = diffs.chunks(4).filter(|p| p.iter().any(|&d| d > 2)).count();
        eprintln!(
            "bands of {rows} rows: worst {worst} levels, {far} pixels past 8, {past2} past 2"
        );
        assert!(
            share < 0.001,
            "bands of {rows} rows: {:.2} % past 8 levels",
            100.0 * share
        );
    }
    // The interrupt between bands is tested where a signal can be sent without stopping
    // the other tests of this process: python/tests (render) and the command line.
    assert_eq!(draw(u32::MAX), whole);
}

#[test]
fn readback_rows_are_padded_to_256_bytes() {
    use prsviz_render::gpu::padded_bytes_per_row;
    assert_eq!(padded_bytes_per_row(64), 256);
    assert_eq!(padded_bytes_per_row(65), 512);
    assert_eq!(padded_bytes_per_row(1280), 5120);
    // An odd width renders and reads back whole rows.
    let Some(mut gpu) = headless() else { return };
    let mech = Mechanism::paper();
    let style = FrameStyle {
        width: 333,
        height: 101,
        ..Default::default()
    };
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let frame = frames::render_pose(&mut gpu.gpu(), &mech, home, None, &style).unwrap();
    assert_eq!(frame.rgba.len(), 333 * 101 * 4);
    // Not blank: the frame holds the dark base plate and the light background.
    let lum: Vec<u32> = frame
        .rgba
        .chunks(4)
        .map(|p| p[0] as u32 + p[1] as u32 + p[2] as u32)
        .collect();
    assert!(lum.iter().any(|&l| l < 200) && lum.iter().any(|&l| l > 600));
}

/// A ghost along its own trajectory (`render --ghost-trajectory`, a run's commanded motion):
/// at each frame's time its parts are the frame's design at that trajectory's pose, not at the
/// frame's; past the trajectory's end it rests at its last pose; its caption is the
/// trajectory's name (and the design's, when the ghost is another design).
#[test]
fn a_ghost_trajectory_puts_the_ghost_at_its_own_pose_at_the_frames_time() {
    use prsviz_render::scene::build_scene;
    use std::sync::Arc;
    let mech = Mechanism::paper();
    let motion = trajectory::resolve("tilt-circle").unwrap();
    let style = FrameStyle {
        text: false,
        ghost_trajectory: Some(Arc::new(motion.clone())),
        ..small_style()
    };
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let end = motion.duration_secs();
    for (t, at) in [(1.3, 1.3), (0.4 * end, 0.4 * end), (end + 5.0, end)] {
        let (scene, info) = frames::compose(&mech, home, Some(t), &style).unwrap();
        assert_eq!(info.ghost.as_deref(), Some("tilt-circle"));
        let ghost_pose = motion.sample(at).pose;
        assert_ne!(ghost_pose, home);
        let own = build_scene(
            &mech,
            &prsviz_core::model::Kinematics::at(&mech, ghost_pose).unwrap(),
            None,
            &style.colormap,
            &style.palette,
            None,
        );
        let expected: Vec<_> = own
            .parts
            .iter()
            .filter(|p| !matches!(p.role, Role::Floor | Role::Base))
            .map(|p| p.world_from_part)
            .collect();
        let drawn: Vec<_> = scene
            .parts
            .iter()
            .filter(|p| p.role == Role::Ghost)
            .map(|p| p.world_from_part)
            .collect();
        assert_eq!(drawn, expected, "t = {t}");
        // The frame's own parts stay at the frame's pose.
        let (plain, _) = frames::compose(&mech, home, Some(t), &small_style()).unwrap();
        let own_parts = |s: &prsviz_render::scene::Scene| -> Vec<_> {
            s.parts
                .iter()
                .filter(|p| p.role != Role::Ghost)
                .map(|p| p.world_from_part)
                .collect()
        };
        assert_eq!(own_parts(&scene), own_parts(&plain));
    }
    // Another design along the trajectory: captioned with both names.
    let other = Mechanism::preset("paper-rails-75deg").unwrap();
    let both = FrameStyle {
        ghost: Some(Arc::new(other.clone())),
        ..style.clone()
    };
    let (_, info) = frames::compose(&mech, home, Some(0.0), &both).unwrap();
    assert_eq!(
        info.ghost.as_deref(),
        Some(format!("tilt-circle ({})", other.name).as_str())
    );
}

/// A ghost (the window's design A, `render --ghost`): its parts are A's own at B's pose, so it
/// moves with B along a trajectory; it is drawn translucent (between the frame without it and
/// the same parts drawn opaque) and casts no shadow; where A cannot stand, the frame says so.
#[test]
fn a_ghost_is_the_other_design_at_the_same_pose_drawn_translucent() {
    use prsviz_core::design::{DesignField, design};
    use prsviz_render::scene::{Material, Role, build_scene};
    use std::sync::Arc;
    let b = Mechanism::preset("paper-rails-75deg").unwrap();
    let a = design(&b, &[(DesignField::RailInclination, 62.0)]).unwrap();
    let style = FrameStyle {
        text: false,
        ghost: Some(Arc::new(a.clone())),
        ..small_style()
    };
    let poses = [
        Pose::new(0.0, 0.0, b.geometry.home_z_m),
        Pose::new(
            6f64.to_radians(),
            -4f64.to_radians(),
            b.geometry.home_z_m + 0.004,
        ),
    ];
    let mut first = None;
    for pose in poses {
        let (scene, info) = frames::compose(&b, pose, None, &style).unwrap();
        assert!(info.warnings.is_empty(), "{:?}", info.warnings);
        let ghost: Vec<_> = scene
            .parts
            .iter()
            .filter(|p| p.role == Role::Ghost)
            .collect();
        let own = build_scene(
            &a,
            &prsviz_core::model::Kinematics::at(&a, pose).unwrap(),
            None,
            &style.colormap,
            &style.palette,
            None,
        );
        let moving: Vec<_> = own
            .parts
            .iter()
            .filter(|p| !matches!(p.role, Role::Floor | Role::Base))
            .collect();
        assert_eq!(ghost.len(), moving.len());
        for (g, p) in ghost.iter().zip(&moving) {
            assert_eq!(g.material, Material::Ghost);
            assert_eq!(g.world_from_part, p.world_from_part, "{:?}", p.role);
        }
        let placed: Vec<_> = ghost.iter().map(|g| g.world_from_part).collect();
        if let Some(before) = &first {
            assert_ne!(before, &placed, "the ghost follows the pose");
        }
        first = Some(placed);
    }
    // Where A cannot stand and B can (a tilt found along α), the frame says so and draws B
    // alone.
    let kin = prsviz_core::model::Kinematics::at;
    let far = (0..90)
        .map(|d| Pose::new((d as f64).to_radians(), 0.0, b.geometry.home_z_m))
        .find(|p| kin(&b, *p).is_ok() && kin(&a, *p).is_err())
        .expect("a tilt B reaches and A does not");
    let (scene, info) = frames::compose(&b, far, None, &style).unwrap();
    assert_eq!(
        scene.parts.iter().filter(|p| p.role == Role::Ghost).count(),
        0
    );
    assert!(
        info.warnings
            .iter()
            .any(|w| w.starts_with("the ghost") && w.contains("cannot stand")),
        "{:?}",
        info.warnings
    );
    // No ghost drawn: no ghost label (the reason is among the warnings instead).
    assert_eq!(info.ghost, None);
    // Translucent: over the parts and the floor the ghost's pixels lie between the frame without
    // it and the frame with its parts drawn opaque.
    let Some(mut gpu) = headless() else { return };
    let pose = poses[1];
    let (with, info) = frames::compose(&b, pose, None, &style).unwrap();
    let plain = FrameStyle {
        ghost: None,
        ..style.clone()
    };
    let (without, _) = frames::compose(&b, pose, None, &plain).unwrap();
    let mut opaque = with.clone();
    for p in &mut opaque.parts {
        if p.material == Material::Ghost {
            p.material = Material::Lit;
        }
    }
    let mut render = |scene| {
        frames::render_composed(&mut gpu.gpu(), scene, &info, &plain)
            .unwrap()
            .rgba
    };
    let (t, n, o) = (render(&with), render(&without), render(&opaque));
    let far_from =
        |x: &[u8], y: &[u8], by: u8| x.iter().zip(y).take(3).any(|(u, v)| u.abs_diff(*v) > by);
    let (mut covered, mut between) = (0, 0);
    for ((t, n), o) in t.chunks(4).zip(n.chunks(4)).zip(o.chunks(4)) {
        if far_from(o, n, 40) {
            covered += 1;
            between += usize::from(far_from(t, n, 8) && far_from(t, o, 8));
        }
    }
    assert!(covered > 500, "the ghost covers {covered} pixels");
    assert!(
        between * 10 >= covered * 8,
        "{between} of {covered} ghost pixels are translucent"
    );
}
