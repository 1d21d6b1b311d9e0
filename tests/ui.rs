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
