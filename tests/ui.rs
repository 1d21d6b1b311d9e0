//! The visualiser under egui_kittest (fixed time steps, wgpu on lavapipe): snapshots of the whole
//! window and of the panel, and an interaction that drags the α slider.
//!
//! Snapshots live in `tests/snapshots/`; `UPDATE_SNAPSHOTS=1` renews them. Like the renderer's
//! golden images they need an adapter (`PRSVIZ_SKIP_GPU_TESTS=1` skips them).

use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use prsviz::model::Mechanism;
use prsviz::ui::{PrsvizApp, ViewOptions};

fn skip() -> bool {
    let skip = std::env::var("PRSVIZ_SKIP_GPU_TESTS").is_ok_and(|v| v == "1");
    if skip {
        eprintln!("skipped (PRSVIZ_SKIP_GPU_TESTS=1)");
    }
    skip
}

fn options() -> ViewOptions {
    ViewOptions {
        mechanism: Mechanism::paper(),
        trajectory: None,
        play: false,
        exit_after_secs: None,
    }
}

fn app_harness(width: f32, height: f32) -> Harness<'static, PrsvizApp> {
    let mut h = Harness::builder()
        .with_size([width, height])
        .wgpu()
        .build_eframe(|cc| PrsvizApp::new(cc, options()).expect("app"));
    // The workspace map is computed on a worker thread: wait for it, so snapshots are stable.
    for _ in 0..600 {
        h.step();
        if h.state().map_ready() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(h.state().map_ready(), "the workspace map never arrived");
    h.run_steps(3);
    h
}

/// Tolerance: the same lavapipe renders the same pixels; a different Mesa or CPU moves
/// antialiased edges and glyph coverage a little. 0.6 (of 255, per channel, kittest's metric)
/// on at most 0.5 % of the pixels absorbs that and nothing a layout or colour change would do.
fn tolerant() -> SnapshotOptions {
    SnapshotOptions::new()
        .threshold(0.6)
        .max_failed_pixels(6000)
}

#[test]
fn window_snapshot() {
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    h.snapshot_options("window", &tolerant());
}

#[test]
fn panel_snapshot() {
    if skip() {
        return;
    }
    let app = PrsvizApp::detached(options());
    let mut panel = Harness::builder()
        .with_size([380.0, 900.0])
        .wgpu()
        .with_context_setup(prsviz::ui::install_fonts)
        .build_ui_state(|ui, app: &mut PrsvizApp| app.panel(ui), app);
    panel.run_steps(3);
    panel.snapshot_options("panel", &tolerant());
}

#[test]
fn dragging_the_alpha_slider_changes_readouts_and_link_colours() {
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    let before_pose = h.state().pose();
    let before_ici = h.state().ici().unwrap();
    let before_colours = h.state().link_colours().unwrap();
    // Drag the α slider's handle two thirds of the way to the right.
    // The slider and its number field share the label; the slider is the wider.
    let slider = h
        .get_all_by_label("α (°)")
        .map(|n| n.rect())
        .max_by(|a, b| a.width().total_cmp(&b.width()))
        .unwrap();
    let start = slider.center();
    let end = eframe::egui::pos2(slider.left() + 0.85 * slider.width(), start.y);
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    for k in 1..=10 {
        h.hover_at(start + (end - start) * (k as f32 / 10.0));
        h.step();
    }
    h.drop_at(end);
    h.run_steps(3);
    let after = h.state().pose();
    assert!(
        after.alpha_rad > before_pose.alpha_rad + 5f64.to_radians(),
        "{after:?}"
    );
    assert_eq!(after.beta_rad, before_pose.beta_rad);
    let after_ici = h.state().ici().unwrap();
    assert!(
        (after_ici[0] - before_ici[0]).abs() > 1e-3,
        "{before_ici:?} → {after_ici:?}"
    );
    let after_colours = h.state().link_colours().unwrap();
    assert_ne!(before_colours, after_colours);
    // The readout shows the new ICI of leg 1.
    let text = format!("{:.4}", after_ici[0]);
    assert!(h.query_by_label(&text).is_some(), "no readout {text}");
}

/// The panel backgrounds and the 3D view are drawn by paint callbacks with the project's own
/// pipelines (`shaders/window.wgsl`), not by egui: check that both land where they should.
#[test]
fn panels_and_view_are_painted_by_the_window_pipelines() {
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    let image = h.render().expect("render");
    let panel_fill = h.ctx.global_style().visuals.panel_fill;
    let at = |x: u32, y: u32| image.get_pixel(x, y).0;
    // Empty corners of the control panel (left) and of the plot strip (bottom right, between
    // the last plot and the window's edge is padding only).
    for (x, y) in [(350, 790), (350, 740)] {
        let [r, g, b, a] = at(x, y);
        let want = panel_fill.to_array();
        assert!(
            a == 255
                && r.abs_diff(want[0]) <= 1
                && g.abs_diff(want[1]) <= 1
                && b.abs_diff(want[2]) <= 1,
            "panel at ({x}, {y}) is {:?}, want {:?}",
            [r, g, b, a],
            want
        );
    }
    // The view's top band is the renderer's light background, well away from the panel colour.
    let [r, g, b, a] = at(800, 20);
    assert!(
        a == 255 && r > 200 && g > 200 && b > 200,
        "view background {r} {g} {b} {a}"
    );
    // The view shows the mechanism: its centre column holds darker and coloured pixels.
    let column: Vec<[u8; 4]> = (60..560).map(|y| at(830, y)).collect();
    assert!(
        column
            .iter()
            .any(|p| p[0] < 120 && p[1] < 120 && p[2] < 120),
        "no mechanism in the view's centre column"
    );
}

#[test]
fn frame_times_leave_out_the_first_second() {
    use prsviz::ui::FrameTimes;
    use std::time::{Duration, Instant};
    let start = Instant::now();
    // Ten slow frames (start-up), then 200 frames 20 ms apart, with every tenth taking 40 ms.
    let mut starts: Vec<Instant> = (0..10)
        .map(|k| start + Duration::from_millis(100 * k))
        .collect();
    let mut t = Duration::from_millis(1000);
    for k in 0..200 {
        starts.push(start + t);
        t += Duration::from_millis(if k % 10 == 9 { 40 } else { 20 });
    }
    let times = FrameTimes::of(&starts);
    assert_eq!(times.frames, 199);
    assert!((times.median_ms - 20.0).abs() < 1e-6, "{times:?}");
    assert!((times.p90_ms - 20.0).abs() < 1e-6 || (times.p90_ms - 40.0).abs() < 1e-6);
    // 199 gaps, 19 of them 40 ms: the span is 180 × 20 + 19 × 40 ms.
    let want_fps = 199.0 / (180.0 * 0.020 + 19.0 * 0.040);
    assert!((times.mean_fps - want_fps).abs() < 1e-6, "{times:?}");
    assert!(times.to_string().contains("frames/s"));
    let none = FrameTimes::of(&[]);
    assert_eq!(none.frames, 0);
}
