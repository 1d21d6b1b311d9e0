//! The visualiser under egui_kittest (fixed time steps, wgpu on lavapipe): snapshots of the whole
//! window and of the panel, and an interaction that drags the α slider.
//!
//! Snapshots live in `tests/snapshots/`; `UPDATE_SNAPSHOTS=1` renews them. Like the renderer's
//! golden images they need an adapter (`PRSVIZ_SKIP_GPU_TESTS=1` skips them).

use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use prsviz::ui::{PrsvizApp, ViewOptions};
use prsviz_core::model::Mechanism;

use crate::binary::gpu_tests_skipped as skip;

fn options() -> ViewOptions {
    ViewOptions {
        mechanism: Mechanism::paper(),
        mechanism_source: None,
        trajectory: None,
        trajectory_source: None,
        play: false,
        exit_after_secs: None,
        run: None,
    }
}

fn app_harness(width: f32, height: f32) -> Harness<'static, PrsvizApp> {
    app_harness_with(options(), width, height)
}

/// The α slider's rectangle: it and its number field share the label; the slider is wider.
fn alpha_slider(h: &Harness<'_, PrsvizApp>) -> eframe::egui::Rect {
    h.get_all_by_label("α (°)")
        .map(|n| n.rect())
        .max_by(|a, b| a.width().total_cmp(&b.width()))
        .unwrap()
}

/// A press at `from`, `steps` moves to `to`, a release there: a user's drag.
fn drag(
    h: &mut Harness<'_, PrsvizApp>,
    from: eframe::egui::Pos2,
    to: eframe::egui::Pos2,
    steps: usize,
) {
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for k in 1..=steps {
        h.hover_at(from + (to - from) * (k as f32 / steps as f32));
        h.step();
    }
    h.drop_at(to);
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
    let mut app = PrsvizApp::detached(options());
    app.settings_mut().output_dir = Some("/tmp".into());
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
    let slider = alpha_slider(&h);
    let start = slider.center();
    let end = eframe::egui::pos2(slider.left() + 0.85 * slider.width(), start.y);
    drag(&mut h, start, end, 10);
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
    // The view's top band (below the menu and the pane's tab bar) is the renderer's light
    // background, well away from the panel colour.
    let [r, g, b, a] = at(800, 70);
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
    // 19 of 199 gaps are 40 ms, fewer than a tenth: the 90th percentile is still 20 ms.
    assert!((times.p90_ms - 20.0).abs() < 1e-6, "{times:?}");
    // 199 gaps, 19 of them 40 ms: the span is 180 × 20 + 19 × 40 ms.
    let want_fps = 199.0 / (180.0 * 0.020 + 19.0 * 0.040);
    assert!((times.mean_fps - want_fps).abs() < 1e-6, "{times:?}");
    assert!(times.to_string().contains("frames/s"));
    // With every fifth frame slow (39 of 199 gaps, more than a tenth) it is 40 ms, while the
    // median stays 20 ms.
    let mut starts: Vec<Instant> = vec![start];
    let mut t = Duration::from_millis(1000);
    for k in 0..200 {
        starts.push(start + t);
        t += Duration::from_millis(if k % 5 == 4 { 40 } else { 20 });
    }
    let slow = FrameTimes::of(&starts);
    assert_eq!(slow.frames, 199);
    assert!((slow.median_ms - 20.0).abs() < 1e-6, "{slow:?}");
    assert!((slow.p90_ms - 40.0).abs() < 1e-6, "{slow:?}");
    let none = FrameTimes::of(&[]);
    assert_eq!(none.frames, 0);
    // The frames in the last 5 s before the last one: four start-up frames 0.1 s apart, then
    // nothing until the frame at 15 s that reports: none; with one at 11 s, one.
    use prsviz::ui::frames_before_last;
    let mut idle: Vec<Instant> = (0..4)
        .map(|k| start + Duration::from_millis(100 * k))
        .collect();
    idle.push(start + Duration::from_secs(15));
    assert_eq!(frames_before_last(&idle, 5.0), 0);
    idle.insert(4, start + Duration::from_secs(11));
    assert_eq!(frames_before_last(&idle, 5.0), 1);
    assert_eq!(frames_before_last(&idle, 20.0), 5);
    assert_eq!(frames_before_last(&[], 5.0), 0);
}

/// An in-memory eframe storage, for tests of what the window remembers.
#[derive(Default)]
struct Memory(std::collections::HashMap<String, String>);

impl eframe::Storage for Memory {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

fn with_trajectory(name: &str) -> ViewOptions {
    ViewOptions {
        trajectory: Some(prsviz_core::trajectory::resolve(name).unwrap()),
        ..options()
    }
}

fn app_harness_with(options: ViewOptions, width: f32, height: f32) -> Harness<'static, PrsvizApp> {
    let mut h = Harness::builder()
        .with_size([width, height])
        .wgpu()
        .build_eframe(move |cc| PrsvizApp::new(cc, options).expect("app"));
    // Pictures go to a folder named the same on every machine (the snapshots show it).
    h.state_mut().settings_mut().output_dir = Some("/tmp".into());
    // The workspace map is computed on a worker thread: wait for it, so snapshots are stable.
    step_until(&mut h, "the workspace map", PrsvizApp::map_ready);
    h.run_steps(3);
    h
}

/// How long a test waits for a worker's result before calling it a hang. The slowest, the
/// crosstalk map, takes about 24 s in the tests' debug build on an idle 2-core machine, a few
/// times that with every core busy; only a real hang reaches five minutes.
const HANG: std::time::Duration = std::time::Duration::from_secs(300);

/// Steps the window until `done` holds: a frame whenever the window asks for one, and between
/// frames it blocks until a worker sends something (never a sleep, never a count of frames). It
/// fails after [`HANG`], or at once when nothing is computing and the window asks for no frame
/// (nothing could then make `done` true), saying what it waited for and the window's state.
#[track_caller]
fn step_until(h: &mut Harness<'_, PrsvizApp>, what: &str, done: impl Fn(&PrsvizApp) -> bool) {
    let deadline = std::time::Instant::now() + HANG;
    loop {
        let seen = h.state().waker().rings();
        h.step();
        if done(h.state()) {
            return;
        }
        let wants_frame = h
            .output()
            .viewport_output
            .get(&eframe::egui::ViewportId::ROOT)
            .is_some_and(|v| v.repaint_delay.is_zero());
        let computing = h.state().computing();
        assert!(
            wants_frame || !computing.is_empty(),
            "waiting for {what}: nothing is computing and the window asks for no frame; {}",
            window_state(h.state())
        );
        let woken = wants_frame || h.state().waker().wait_past(seen, deadline);
        assert!(
            woken && std::time::Instant::now() < deadline,
            "waiting for {what}: nothing arrived in {HANG:?}; {}",
            window_state(h.state())
        );
    }
}

/// What a test that waited in vain says of the window.
fn window_state(app: &PrsvizApp) -> String {
    let s = app.session();
    format!(
        "computing {:?}; the map ready {}, of version {:?} (the session's {}); the crosstalk \
         map ready {}; A/B ready {}; replaying {}; simulation at {:?} s, ended {:?}; pose {:?}",
        app.computing(),
        app.map_ready(),
        app.map_version(),
        s.mechanism_version(),
        app.map_crosstalk_ready(),
        app.compare().ready(s),
        app.playback_replaying(),
        app.simulate().latest().map(|l| l.t_secs),
        app.simulate().ended(),
        s.pose(),
    )
}

/// The rectangles of the controls a user clicks while a trajectory plays.
fn control_rects(h: &Harness<'_, PrsvizApp>) -> Vec<eframe::egui::Rect> {
    let play = h
        .query_by_label("▶ play")
        .or_else(|| h.query_by_label("‖ pause"))
        .expect("play/pause button")
        .rect();
    let mut rects = vec![play];
    for label in ["loop", "home pose", "load", "reload"] {
        rects.extend(h.get_all_by_label(label).map(|n| n.rect()));
    }
    rects
}

#[test]
fn controls_stay_put_while_a_trajectory_plays() {
    if skip() {
        return;
    }
    // edge-sweep crosses M_i ≤ 0: warnings come and go while it plays.
    let mut h = app_harness_with(with_trajectory("edge-sweep"), 1024.0, 640.0);
    let before = control_rects(&h);
    // Play/pause is above the fold of a 1024 × 640 screen.
    assert!(before[0].bottom() < 640.0, "{:?}", before[0]);
    h.get_by_label("▶ play").click();
    h.run_steps(2);
    assert!(h.state().session().is_playing());
    for t in [0.5, 3.0, 4.0, 7.5] {
        h.state_mut().session_mut().seek(t);
        h.state_mut().session_mut().set_playing(true);
        h.run_steps(2);
        assert_eq!(control_rects(&h), before, "controls moved at t = {t} s");
    }
    // On a software rasteriser shapes lose their anti-aliasing fringe while playing (a GPU keeps
    // it throughout).
    let software = h.state().software_rasteriser();
    assert_eq!(h.ctx.tessellation_options(|o| o.feathering), !software);
    // The dynamic forces stay when paused on the trajectory, and the fringe comes back.
    h.state_mut().session_mut().set_playing(false);
    h.run_steps(2);
    assert!(h.state().session().view().dynamic_forces_n.is_some());
    assert!(h.ctx.tessellation_options(|o| o.feathering));
}

#[test]
fn trajectory_files_load_by_path_reload_and_persist() {
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("motion.toml");
    std::fs::write(
        &path,
        "name = \"mine\"\nduration = 2\nalpha = \"0.1*sin(t)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    // The trajectory's file field: the first text field of the panel.
    fn field<'h>(h: &'h Harness<'_, PrsvizApp>) -> egui_kittest::Node<'h> {
        h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
            .next()
            .expect("a text field")
    }
    field(&h).click();
    h.run_steps(1);
    field(&h).type_text(path.to_str().unwrap());
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    let s = h.state().session();
    assert_eq!(
        s.trajectory().map(|t| t.file.name.clone()),
        Some("mine".into())
    );
    assert_eq!(s.trajectory_source(), path.to_str());
    // The field shows what is loaded.
    {
        use egui_kittest::kittest::NodeT;
        assert_eq!(
            field(&h).accesskit_node().value().as_deref(),
            path.to_str(),
            "the field does not show the loaded file"
        );
    }
    // Edit the file and reload: the new duration is taken.
    std::fs::write(
        &path,
        "name = \"mine\"\nduration = 5\nalpha = \"0.1*sin(t)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    h.get_all_by_label("reload").next().unwrap().click();
    h.run_steps(3);
    assert_eq!(
        h.state().session().trajectory().unwrap().file.duration_secs,
        5.0
    );
    // A broken edit is refused beside the field, and the last good trajectory stays.
    std::fs::write(&path, "duration = -1\nalpha = 0\nbeta = 0\nz = 0.08\n").unwrap();
    h.get_all_by_label("reload").next().unwrap().click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("nothing was loaded").is_some());
    assert_eq!(
        h.state().session().trajectory().unwrap().file.duration_secs,
        5.0
    );
    // What the window remembers loads the file again by its path, with the mechanism file.
    let mech = dir.path().join("mech.toml");
    std::fs::write(&mech, prsviz_core::model::mechanism::PRESETS[1].1).unwrap();
    let source = prsviz::ui::session::MechanismSource::File(mech.to_str().unwrap().into());
    h.state_mut()
        .session_mut()
        .load_mechanism(source.clone())
        .unwrap();
    let mut storage = Memory::default();
    eframe::App::save(h.state_mut(), &mut storage);
    std::fs::write(
        &path,
        "name = \"mine\"\nduration = 5\nalpha = \"0.1*sin(t)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let again = PrsvizApp::detached_from(options(), &storage);
    let s = again.session();
    assert_eq!(
        s.trajectory().map(|t| t.file.name.clone()),
        Some("mine".into())
    );
    assert_eq!(s.mechanism().name, "paper-swapped-inertia");
    assert_eq!(s.mechanism_source().cloned(), Some(source));
    assert!(
        s.mechanism_files()
            .contains(&mech.to_str().unwrap().to_owned())
    );
}

#[test]
fn the_edge_message_stays_after_release_and_after_typing() {
    if skip() {
        return;
    }
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    let slider = alpha_slider(&h);
    // Drag α to the slider's right end (60°, beyond the reach at 51.97°) and let go.
    let start = slider.center();
    let end = eframe::egui::pos2(slider.right() - 1.0, start.y);
    drag(&mut h, start, end, 10);
    h.run_steps(5);
    let s = h.state().session();
    assert!(
        (s.pose().alpha_rad.to_degrees() - 51.965).abs() < 0.01,
        "{:?}",
        s.pose()
    );
    let limit = s
        .limit()
        .expect("the edge message after release")
        .to_owned();
    assert!(limit.contains("leg 1 limits it"), "{limit}");
    assert!(h.query_by_label(&limit).is_some());
    // Home, then a typed value beyond the edge: the same stop, the same message, kept.
    h.get_by_label("home pose").click();
    h.run_steps(2);
    assert!(h.state().session().limit().is_none());
    // Type 70 into α's number field (the third number field: the trajectory section's speed and
    // t come first) and press Enter.
    let at = h
        .get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .nth(2)
        .expect("α's number field")
        .rect()
        .center();
    h.get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .nth(2)
        .expect("α's number field")
        .focus();
    h.run_steps(2);
    // Focused, the field edits its text: typing replaces the selected "0" (or follows it).
    let field = h
        .get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .chain(h.get_all_by_role(eframe::egui::accesskit::Role::TextInput))
        .find(|n| n.rect().contains(at))
        .expect("α's field");
    field.type_text("70");
    h.run_steps(2);
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(5);
    let s = h.state().session();
    assert!(
        (s.pose().alpha_rad.to_degrees() - 51.965).abs() < 0.01,
        "{:?}",
        s.pose()
    );
    assert!(
        s.limit().is_some_and(|l| l.contains("leg 1")),
        "{:?}",
        s.limit()
    );
}

#[test]
fn the_pose_stops_at_the_singularity_of_j() {
    let mut s = prsviz::ui::session::Session::new(Mechanism::paper(), Default::default());
    s.move_to(prsviz_core::model::Pose::new(
        (-45f64).to_radians(),
        0.0,
        0.084846,
    ));
    let a = s.pose().alpha_rad.to_degrees();
    // det J changes sign at α ≈ −38.7° (β = 0): the pose stops there, on home's side.
    assert!((a + 38.7).abs() < 0.1, "{a}");
    assert!(s.view().analysis.unwrap().coupling.det_j > 0.0);
    assert!(s.limit().is_some_and(|l| l.contains("singularity")));
}

#[test]
fn the_map_reads_out_on_hover_and_moves_the_pose_on_drag() {
    if skip() {
        return;
    }
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    let square = h.state().map_square().expect("the map is shown");
    // Its centre is home's tilt, α = β = 0.
    h.hover_at(square.center());
    // Tooltips wait for the pointer to rest.
    h.run_steps(60);
    assert!(
        h.query_all_by_label_contains("α = 0.0°, β = 0.0°\nICI 0.316 / 0.316 / 0.316")
            .next()
            .is_some(),
        "no readout at home"
    );
    // Drag from the centre up and right: α and β both grow.
    let from = square.center();
    let to = from + eframe::egui::vec2(30.0, -30.0);
    drag(&mut h, from, to, 5);
    h.run_steps(2);
    let p = h.state().session().pose();
    assert!(p.alpha_rad > 0.1 && p.beta_rad > 0.1, "{p:?}");
}

/// The design panel's logic on a session: an edit applies and keeps the home travel, a bad one
/// is refused with the reason and leaves the design, save writes a file that loads back to the
/// same design, and reset returns to the preset.
#[test]
fn design_edits_apply_refuse_save_and_reset() {
    use prsviz::ui::panels::design::{DesignPanel, Field, home_travel};
    use prsviz::ui::session::MechanismSource;
    let mut s = prsviz::ui::session::Session::new(
        Mechanism::preset("paper-rails-75deg").unwrap(),
        Default::default(),
    );
    s.set_mechanism(
        Mechanism::preset("paper-rails-75deg").unwrap(),
        Some(MechanismSource::Preset("paper-rails-75deg".into())),
    );
    let mut panel = DesignPanel::default();
    let v0 = s.mechanism_version();
    panel.edit(&mut s, Field::Inclination, 70.0);
    assert!(panel.error().is_none(), "{:?}", panel.error());
    assert_eq!(s.mechanism().geometry.rail_inclination_deg, 70.0);
    assert!(s.mechanism_version() > v0);
    assert!((home_travel(s.mechanism()).unwrap() - 0.05).abs() < 1e-12);
    // The ICI at home follows the design (it differs from 75°'s 0.3161).
    let ici = s.view().analysis.unwrap().coupling.ici[0];
    assert!((ici - 0.3161).abs() > 1e-3, "{ici}");
    // A negative radius is refused, naming the field; the design stays.
    let before = s.mechanism().clone();
    panel.edit(&mut s, Field::BaseRadius, -0.005);
    let e = panel.error().expect("refused").to_owned();
    assert!(
        e.contains("R rails = -5 mm refused") && e.contains("geometry.base_radius_m"),
        "{e}"
    );
    assert_eq!(s.mechanism(), &before);
    // Rails too flat for the links to reach the sliders at h₀: refused with the reason.
    panel.edit(&mut s, Field::Inclination, 10.0);
    assert!(
        panel.error().unwrap().contains("no platform height"),
        "{:?}",
        panel.error()
    );
    assert_eq!(s.mechanism(), &before);
    // Masses and inertias apply too.
    panel.edit(&mut s, Field::PlatformIxx, 5.314e-5);
    assert_eq!(s.mechanism().platform.inertia_kgm2[(0, 0)], 5.314e-5);
    // Save as… and load back: the same design.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("design.toml");
    panel.save(&mut s, path.to_str().unwrap());
    let loaded = Mechanism::from_file(&path).unwrap();
    assert_eq!(&loaded, s.mechanism());
    // The design persists as the window's state, and loads again by that route.
    let source = s.mechanism_source().cloned().unwrap();
    assert!(matches!(source, MechanismSource::Design { .. }));
    assert_eq!(&source.load().unwrap(), s.mechanism());
    // Reset: the preset it was edited from.
    panel.reset(&mut s);
    assert_eq!(
        s.mechanism(),
        &Mechanism::preset("paper-rails-75deg").unwrap()
    );
}

/// In the window: dragging θ's slider changes the design, the 3D view's readouts follow, and the
/// workspace map is computed again on its worker while the old one stays up.
#[test]
fn dragging_a_design_slider_recomputes_the_map() {
    if skip() {
        return;
    }
    let mut o = options();
    o.mechanism = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut h = app_harness_with(o, 1280.0, 1400.0);
    h.get_by_label("Design").click();
    h.run_steps(3);
    step_until(&mut h, "the first map", |app| {
        app.map_status() == (false, true)
    });
    let first_map = h.state().map_version();
    let slider = h
        .get_all_by_label("θ rails")
        .map(|n| n.rect())
        .max_by(|a, b| a.width().total_cmp(&b.width()))
        .unwrap();
    // The handle sits at 75° of 0°..180° along the rail (less the handle's radius each end).
    let rail = slider.shrink2(eframe::egui::vec2(slider.height() / 2.0, 0.0));
    let from = eframe::egui::pos2(rail.left() + rail.width() * 75.0 / 180.0, slider.center().y);
    drag(&mut h, from, from - eframe::egui::vec2(6.0, 0.0), 3);
    h.step();
    let theta = h
        .state()
        .session()
        .mechanism()
        .geometry
        .rail_inclination_deg;
    assert!(theta < 75.0 && theta > 55.0, "θ {theta}");
    let version = h.state().session().mechanism_version();
    assert!(
        first_map < Some(version),
        "the design changed the mechanism"
    );
    // A map is up all the while: the last one stays until the next arrives.
    assert!(h.state().map_status().1, "the last map stays up");
    step_until(&mut h, "the map of the edited design", |app| {
        app.map_version() == Some(version)
    });
    assert_eq!(h.state().map_status(), (false, true));
}

/// Typing into a design field applies the value when the field is left, not at each keystroke
/// (82 is not tried as 8 on the way, which the rails could not reach).
#[test]
fn a_typed_design_value_applies_on_enter() {
    if skip() {
        return;
    }
    let mut o = options();
    o.mechanism = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut h = app_harness_with(o, 1280.0, 1400.0);
    h.get_by_label("Design").click();
    h.run_steps(3);
    let field = h
        .get_all_by_label("θ rails")
        .min_by(|a, b| a.rect().width().total_cmp(&b.rect().width()))
        .unwrap()
        .rect()
        .center();
    h.get_all_by_label("θ rails")
        .find(|n| n.rect().contains(field))
        .unwrap()
        .click();
    h.run_steps(2);
    let node = h
        .get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .chain(h.get_all_by_role(eframe::egui::accesskit::Role::TextInput))
        .find(|n| n.rect().contains(field))
        .expect("θ's field");
    node.type_text("82");
    h.run_steps(2);
    // Nothing applies while typing.
    assert_eq!(
        h.state()
            .session()
            .mechanism()
            .geometry
            .rail_inclination_deg,
        75.0
    );
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    let s = h.state().session();
    assert_eq!(s.mechanism().geometry.rail_inclination_deg, 82.0);
    assert!(s.mechanism().name.ends_with("(edited)"));
}

/// Pin as A, edit B: the comparison holds both designs' global indices, as `design::evaluate`
/// gives them, and B − A relative to A.
#[test]
fn a_pinned_design_is_compared_with_the_edited_one() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    use prsviz_core::design::{Region, evaluate};
    let mech = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut s = prsviz::ui::session::Session::new(mech.clone(), Default::default());
    let mut panel = DesignPanel::default();
    assert!(panel.comparison(&s).is_none());
    panel.pin(&mut s);
    panel.edit(&mut s, Field::Inclination, 60.0);
    let rows = panel.comparison(&s).unwrap();
    let (a, b) = (
        evaluate(&mech, &Region::default()),
        evaluate(s.mechanism(), &Region::default()),
    );
    assert_eq!(rows.len(), 7);
    for (name, x, y, change) in rows {
        assert_eq!(x, a.get(name), "{name}");
        assert_eq!(y, b.get(name), "{name}");
        if let (Some(x), Some(y)) = (x, y) {
            assert_eq!(change, Some((y - x) / x.abs()));
        }
    }
    // Leaning the rails further inward lowers the coupling here (0.313 → 0.28).
    assert!(b.ici_mean.unwrap() < a.ici_mean.unwrap());
    panel.unpin(&mut s);
    assert!(panel.comparison(&s).is_none());
}

/// The A/B window: A pinned, B edited, both maps arrive on one colour scale that holds every
/// valid cell of both, each cell is the largest ICI of an independent sweep of that design at
/// the same z, and the difference map's colours say which design couples less.
#[test]
fn the_ab_window_shows_both_maps_on_one_scale_and_their_difference() {
    use prsviz::ui::map_grid::{MAP_CELLS, MAP_HALF_DEG};
    use prsviz::ui::panels::compare::difference_colour;
    use prsviz::ui::panels::design::{DesignPanel, Field};
    use prsviz_core::map::CellClass;
    use prsviz_core::model::AnalysisOptions;
    use prsviz_core::sweep::{Axis, analyse_tilts};
    if skip() {
        return;
    }
    let mut o = options();
    o.mechanism = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut h = app_harness_with(o, 1400.0, 1000.0);
    {
        let (_, s) = h.state_mut().compare_mut();
        let mut panel = DesignPanel::default();
        panel.pin(s);
        panel.edit(s, Field::Inclination, 62.0);
    }
    h.state_mut()
        .settings_mut()
        .layout
        .show(prsviz::ui::workbench::Pane::Compare);
    // Both A/B maps, and the workspace map pane's of B (what the snapshot shows).
    step_until(&mut h, "the A/B maps and B's workspace map", |app| {
        app.compare().ready(app.session())
            && app.map_version() == Some(app.session().mechanism_version())
    });
    h.run_steps(3);
    let app = h.state();
    let s = app.session();
    let (a, b) = (s.design_a().unwrap().clone(), s.mechanism().clone());
    assert_eq!(b.geometry.rail_inclination_deg, 62.0);
    let z = s.pose().z_m;
    let axis = Axis {
        start: -MAP_HALF_DEG.to_radians(),
        stop: MAP_HALF_DEG.to_radians(),
        count: MAP_CELLS,
    };
    let largest = |m: &Mechanism| -> Vec<Option<f64>> {
        analyse_tilts(m, &axis, &axis, z, &AnalysisOptions::default())
            .iter()
            .map(|c| CellClass::of(c, m).ici())
            .collect()
    };
    let (va, vb) = (largest(&a), largest(&b));
    let (scale, diff_max) = app.compare().scale().unwrap();
    // The fixed scale of every other map, not one fitted to these two.
    assert_eq!(scale, prsviz_render::IciColormap::default());
    let (mut both, mut b_less, mut beyond) = (0, 0, 0);
    for i in 0..MAP_CELLS {
        for j in 0..MAP_CELLS {
            let k = i * MAP_CELLS + j;
            let (x, y) = app.compare().values_at(i, j);
            assert_eq!((x, y), (va[k], vb[k]), "cell ({i}, {j})");
            if let (Some(x), Some(y)) = (x, y) {
                both += 1;
                beyond += usize::from((y - x).abs() > diff_max);
                b_less += usize::from(y < x);
                let c = difference_colour(y - x, diff_max);
                if y < x - 0.2 * diff_max {
                    assert!(c.b() > c.r(), "B couples less: blue, got {c:?}");
                } else if y > x + 0.2 * diff_max {
                    assert!(c.r() > c.b(), "B couples more: red, got {c:?}");
                }
            }
        }
    }
    // The difference's scale is the 95th percentile of |B − A|: 5 % of the cells at most lie
    // beyond it.
    assert!(
        diff_max > 0.0 && beyond * 20 <= both,
        "{beyond} of {both} beyond {diff_max}"
    );
    // Leaning the rails further in (62° against 75°) lowers the coupling over most of the map.
    assert!(both > 2000 && b_less > both / 2, "{b_less} of {both}");
    let squares = app.compare().squares();
    assert!(squares.iter().all(Option::is_some), "three squares drawn");
    // The window at this state, for the eye.
    h.snapshot_options("ab-window", &tolerant());
}

/// A designs CSV from `design sweep` loads as a Pareto plot in the A/B window; its
/// non-dominated points are the library's, and clicking a point loads that design as B: A with
/// the row's varied values, whose indices are the row's, bit for bit.
#[test]
fn a_designs_csv_is_a_pareto_plot_whose_points_load_as_b() {
    use prsviz_core::design::table::{DesignTable, lower_is_better, non_dominated};
    use prsviz_core::design::{Region, design, evaluate};
    if skip() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("prsviz-ui-pareto-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("designs.csv");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_prsviz"))
        .args([
            "design",
            "sweep",
            "--preset",
            "paper-rails-75deg",
            "--vary",
            "geometry.rail_inclination_deg=55:95:9",
            "--vary",
            "geometry.base_radius_m=0.045:0.065:3",
            "--out",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut o = options();
    o.mechanism = Mechanism::preset("paper-rails-75deg").unwrap();
    let base = o.mechanism.clone();
    let mut h = app_harness_with(o, 1400.0, 1000.0);
    {
        let (panel, _) = h.state_mut().compare_mut();
        panel.load_csv(csv.to_str().unwrap());
    }
    h.state_mut()
        .settings_mut()
        .layout
        .show(prsviz::ui::workbench::Pane::Compare);
    h.run_steps(4);
    let table = DesignTable::read(&csv).unwrap();
    let (rows, points) = table.points("ici_mean", "detj_min_m2").unwrap();
    let app = h.state();
    assert_eq!(app.compare().pareto_points(), points.as_slice());
    assert_eq!(
        app.compare().pareto_front(),
        non_dominated(
            &points,
            lower_is_better("ici_mean"),
            lower_is_better("detj_min_m2")
        )
        .as_slice()
    );
    assert!(app.compare().message().unwrap().contains("click one"));
    // Click the design of least ici_mean (non-dominated).
    let k = (0..points.len())
        .min_by(|&x, &y| points[x].0.total_cmp(&points[y].0))
        .unwrap();
    assert!(app.compare().pareto_front()[k]);
    let at = app.compare().point_positions()[k];
    // No point lies under the legend (top right): the plot leaves room above the data.
    let positions = app.compare().point_positions().to_vec();
    let top = positions.iter().map(|q| q.y).fold(f32::MAX, f32::min);
    let plot_top = h
        .get_by_label("Pareto plot of a designs CSV")
        .rect()
        .bottom();
    assert!(
        top > plot_top + 90.0,
        "a point at y = {top}, the plot from {plot_top}"
    );
    // Hovering a point names its design: its line, the varied fields and both indices.
    h.hover_at(at);
    h.run_steps(2);
    let line = table.rows[rows[k]].line;
    for wanted in [
        format!("line {line}\n"),
        // The varied field as the design fields name it, in their unit (not its TOML key).
        "θ rails = ".to_owned(),
        "\nmean ICI: ".to_owned(),
        "\nleast |det J| (m²): ".to_owned(),
    ] {
        assert!(
            h.query(egui_kittest::kittest::by().label_contains(&wanted))
                .is_some(),
            "the hover does not say {wanted:?}"
        );
    }
    assert!(
        h.query(egui_kittest::kittest::by().label_contains("geometry."))
            .is_none(),
        "the hover names a field by its TOML key"
    );
    h.drag_at(at);
    h.step();
    h.drop_at(at);
    h.run_steps(3);
    let s = h.state().session();
    let want = design(&base, &table.assignments(rows[k]).unwrap()).unwrap();
    assert_eq!(s.mechanism().geometry, want.geometry);
    assert_eq!(
        s.design_a().unwrap(),
        &base,
        "A is the design the sweep varied"
    );
    let g = evaluate(s.mechanism(), &Region::default());
    let c = table.column("ici_mean").unwrap();
    assert_eq!(g.ici_mean, table.value(rows[k], c).unwrap());
    // Loading B pinned A: wait for both maps (worker threads), so the snapshot is of one state.
    // Both A/B maps, and the workspace map pane's of B (what the snapshot shows).
    step_until(&mut h, "the A/B maps and B's workspace map", |app| {
        app.compare().ready(app.session())
            && app.map_version() == Some(app.session().mechanism_version())
    });
    h.run_steps(3);
    h.snapshot_options("ab-pareto", &tolerant());
    // On the light theme B's marker is dark on the light plot (it was white on white): the
    // ring's four corners, 7 points from B's centre, have dark pixels.
    h.state_mut().settings_mut().theme = prsviz::ui::state::Theme::Light;
    h.run_steps(4);
    let chosen = h.state().compare().chosen().expect("B is chosen");
    let b = h.state().compare().point_positions()[chosen];
    let image = h.render().expect("a frame");
    let ppp = h.ctx.pixels_per_point();
    let darkest = |x: f32, y: f32| {
        let mut least = 255u8;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let (px, py) = ((x * ppp) as i32 + dx, (y * ppp) as i32 + dy);
                let p = image.get_pixel(px as u32, py as u32);
                least = least.min(p[0].max(p[1]).max(p[2]));
            }
        }
        least
    };
    for (dx, dy) in [(-7.0, 0.0), (7.0, 0.0), (0.0, -7.0), (0.0, 7.0)] {
        let v = darkest(b.x + dx, b.y + dy);
        assert!(
            v < 120,
            "B's marker at {b:?} + ({dx}, {dy}) reads {v} of 255: not dark"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The window with its Simulate tab open, simulating at real time. While a simulation runs its
/// worker asks for a frame with every batch of samples, so the window never settles: tests step
/// it until what they wait for has arrived (`step_until`), or a few frames for the window's own
/// response to a click (`run_steps`), never `run` (which fails when the worker's next batch
/// lands within its four frames: CI once saw it).
fn simulate_harness() -> Harness<'static, PrsvizApp> {
    let mut h = app_harness(1280.0, 900.0);
    h.state_mut().simulate_mut().settings_mut().speed = 1.0;
    // The inspector's tab.
    h.get_by_label("Simulate").click();
    h.run();
    h
}

/// Simulate mode under a load set while it runs: at the paper's home (vertical rails) each
/// slider carries a third of a downward force F that the feedforward does not know of, so each
/// settles F/(3 K_p) below its set-point (1 N, K_p = 2000 N/m: 166.67 µm), and a load set
/// before the start applies from t = 0.
#[test]
fn simulate_mode_load_sags_the_sliders_by_the_closed_form() {
    if skip() {
        return;
    }
    let mut h = simulate_harness();
    h.get_by_label("▶ simulate").click();
    h.step();
    step_until(&mut h, "the first sample", |app| {
        app.simulate().latest().is_some()
    });
    h.state_mut().simulate_mut().settings_mut().load_n = 1.0;
    h.state_mut().simulate_mut().set_load(1.0);
    let loaded_at = h.state().simulate().latest().unwrap().t_secs;
    step_until(&mut h, "0.3 s under the load", |app| {
        app.simulate()
            .latest()
            .is_some_and(|s| s.t_secs > loaded_at + 0.3)
    });
    let sag = 1.0 / (3.0 * 2000.0);
    let e = h.state().simulate().latest().unwrap().tracking_error_m();
    for leg in 0..3 {
        // Settled (ζ ≈ 0.4 at ~40 Hz: 0.3 s is many time constants) to within 0.1 µm.
        assert!((e[leg] + sag).abs() < 1e-7, "leg {}: {} m", leg + 1, e[leg]);
    }
    // A new run starts with the session's load.
    h.get_by_label("■ stop").click();
    h.run();
    h.get_by_label("▶ simulate").click();
    h.step();
    step_until(&mut h, "0.3 s of the new run", |app| {
        app.simulate().latest().is_some_and(|s| s.t_secs > 0.3)
    });
    let e = h.state().simulate().latest().unwrap().tracking_error_m();
    assert!((e[0] + sag).abs() < 1e-7, "{} m", e[0]);
    h.get_by_label("■ stop").click();
    h.step();
}

/// Simulate mode: start it, step slider 1's set-point with its button, and watch: the stepped
/// slider settles 1 mm higher, the other two are disturbed on the way (the crosstalk) and come
/// back, the tracking errors are shown, and the pose controls are locked until it stops.
#[test]
fn simulate_mode_steps_a_leg_and_the_others_react() {
    use eframe::egui::accesskit::Role;
    if skip() {
        return;
    }
    let mut h = simulate_harness();
    let held = h
        .state()
        .session()
        .view()
        .kinematics
        .as_ref()
        .unwrap()
        .slider_heights_m();
    h.get_by_label("▶ simulate").click();
    h.run_steps(2);
    assert!(h.state().simulate().running());
    assert!(h.state().session().pose_locked());
    step_until(&mut h, "the first sample", |app| {
        app.simulate().latest().is_some()
    });
    h.get_by_role_and_label(Role::Button, "leg 1").click();
    h.run_steps(2);
    assert_eq!(h.state().simulate().offsets_m(), [1e-3, 0.0, 0.0]);
    let stepped_at = h.state().simulate().latest().unwrap().t_secs;
    let mut peak = [0.0f64; 3];
    step_until(&mut h, "0.25 s after the step", |app| {
        app.simulate()
            .latest()
            .is_some_and(|s| s.t_secs > stepped_at + 0.25)
    });
    for (_, e) in h.state().simulate().history() {
        for leg in 0..3 {
            peak[leg] = peak[leg].max(e[leg].abs());
        }
    }
    // The history is sampled every simulated millisecond, however slowly frames come (a loaded
    // machine once drew the transient from samples 50 ms apart and missed its peak).
    let times: Vec<f64> = h.state().simulate().history().map(|(t, _)| *t).collect();
    assert!(times.len() > 250, "{} samples", times.len());
    for w in times.windows(2) {
        assert!((w[1] - w[0] - 1e-3).abs() < 1e-9, "{} → {}", w[0], w[1]);
    }
    let s = *h.state().simulate().latest().unwrap();
    // Slider 1 stands 1 mm higher (within the few µm by which the static forces of the held
    // pose miss the new one); the others are back within a few µm.
    assert!(
        (s.heights_m[0] - held[0] - 1e-3).abs() < 1e-5,
        "{}",
        s.heights_m[0] - held[0]
    );
    for leg in 1..3 {
        assert!((s.heights_m[leg] - held[leg]).abs() < 1e-5);
        // On the way they moved by tens of micrometres although their set-points stayed.
        assert!(peak[leg] > 10.0, "leg {}: peak {} µm", leg + 1, peak[leg]);
    }
    // What the window shows is what the simulation computed.
    assert_eq!(h.state().session().pose(), s.pose);
    h.get_by_label("■ stop").click();
    h.run_steps(2);
    assert!(!h.state().simulate().running());
    assert!(!h.state().session().pose_locked());
    // Stopping leaves the pose where the last sample shown put it (samples may arrive in the
    // frame that takes the click), and nothing moves it afterwards.
    let last = h.state().simulate().latest().unwrap().pose;
    assert_eq!(h.state().session().pose(), last);
    // Stopping dropped the job and its channels: nothing computes, and no sample can come.
    assert!(
        h.state().computing().is_empty(),
        "{:?}",
        h.state().computing()
    );
    h.run();
    assert_eq!(
        h.state().session().pose(),
        last,
        "stopping leaves the pose where it was"
    );
    // In slow motion (the default speed, 0.05) a turn of the worker covers less than one sample
    // interval: the simulation still advances.
    h.state_mut().simulate_mut().settings_mut().speed = 0.05;
    h.get_by_label("▶ simulate").click();
    h.step();
    step_until(&mut h, "5 ms of slow motion", |app| {
        app.simulate().latest().is_some_and(|s| s.t_secs > 0.005)
    });
}

/// The panes' layout is remembered with the rest of the state, and "reset layout" brings the
/// default back: a closed pane stays closed in the next run, a pane brought to the front stays
/// in front, and the Panes menu's reset undoes both.
#[test]
fn the_layout_persists_and_resets() {
    use prsviz::ui::workbench::{Layout, Pane};
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    assert!(h.state().settings().layout == Layout::default());
    for pane in Pane::ALL {
        assert!(h.state().settings().layout.contains(pane), "{pane:?}");
    }
    // Close the log and bring the A/B comparison to the front, as the menu and a tab do.
    {
        let layout = &mut h.state_mut().settings_mut().layout;
        layout.close(Pane::Log);
        layout.show(Pane::Compare);
    }
    h.run_steps(3);
    let layout = h.state().settings().layout.clone();
    assert!(!layout.contains(Pane::Log) && layout.is_shown(Pane::Compare));
    assert!(
        !layout.is_shown(Pane::View3d),
        "the 3D view is the tab behind"
    );
    assert!(
        h.query_by_label("Log").is_none(),
        "a closed pane has no tab"
    );
    // The panels' own settings are remembered with it.
    h.state_mut().simulate_mut().settings_mut().kp_n_per_m = 3500.0;
    h.state_mut().settings_mut().plot_tab = prsviz::ui::panels::plots::PlotTab::Heights;
    // Saved and loaded again: the same tree, tile for tile, and the same settings.
    let mut memory = Memory::default();
    eframe::App::save(h.state_mut(), &mut memory);
    let again = PrsvizApp::detached_from(options(), &memory);
    assert!(again.settings().layout == layout);
    assert_eq!(again.simulate().settings().kp_n_per_m, 3500.0);
    assert_eq!(
        again.settings().plot_tab,
        prsviz::ui::panels::plots::PlotTab::Heights
    );
    // The menu opens the closed pane again, then resets everything.
    h.get_by_label("Panes").click();
    h.run_steps(2);
    h.get_by_label("Log").click();
    h.run_steps(2);
    assert!(h.state().settings().layout.is_shown(Pane::Log));
    if h.query_by_label("reset layout").is_none() {
        h.get_by_label("Panes").click();
        h.run_steps(2);
    }
    h.get_by_label("reset layout").click();
    h.run_steps(3);
    assert!(h.state().settings().layout == Layout::default());
    // The default layout puts every pane in the window and nothing over the 3D view.
    let view = h.state().settings().layout.rect(Pane::View3d).unwrap();
    let map = h.state().settings().layout.rect(Pane::Map).unwrap();
    assert!(view.width() > 800.0 && view.height() > 350.0, "{view:?}");
    assert!(map.top() >= view.bottom() && !map.intersects(view.shrink(1.0)));
}

/// Notifications come where the user looks (over the 3D view) and stay in the Log pane, whole;
/// no control of the inspector or the timeline moves when one comes or goes.
#[test]
fn notifications_go_to_the_view_and_the_log_and_move_nothing() {
    use prsviz::ui::workbench::Pane;
    if skip() {
        return;
    }
    let mut h = app_harness_with(with_trajectory("edge-sweep"), 1024.0, 640.0);
    let before = control_rects(&h);
    let long = format!(
        "wrote /tmp/{}/prsviz-still.png; the same from the command line:\nprsviz render \
         --alpha=0.1 --out /tmp/x.png",
        "a-long-folder-name".repeat(4)
    );
    h.state_mut().session_mut().notify(long.clone());
    h.run_steps(3);
    assert_eq!(control_rects(&h), before, "a notification moved a control");
    let view = h.state().settings().layout.rect(Pane::View3d).unwrap();
    let toast = h
        .state()
        .session()
        .log
        .toast(h.state().session().changes())
        .map(|(e, _)| e.text.clone());
    assert_eq!(toast.as_deref(), Some(long.as_str()));
    // The Log pane lists it whole, with a copy button.
    h.state_mut().settings_mut().layout.show(Pane::Log);
    h.run_steps(3);
    assert!(
        h.query_by_label(&long).is_some(),
        "the log does not show it whole"
    );
    assert!(h.query_all_by_label("copy").count() >= 1);
    assert_eq!(control_rects(&h), before, "the log pane moved a control");
    assert!(view.width() > 500.0);
    // A design edit that the trajectory does not fit says so in the warning colour, in the log
    // too (the trajectory is kept, paused).
    let entries_before = h.state().session().log.entries().count();
    {
        let s = h.state_mut().session_mut();
        let mut m = s.mechanism().clone();
        m.geometry.link_length_m *= 0.6;
        s.set_design(m);
    }
    h.run_steps(3);
    let log = &h.state().session().log;
    assert!(h.state().session().suspended_trajectory().is_some());
    assert!(log.entries().count() > entries_before);
    let last = log.latest().unwrap();
    assert_eq!(last.level, prsviz::ui::log::Level::Warning);
    assert!(last.text.contains("paused, kept"), "{}", last.text);
    assert_eq!(control_rects(&h), before, "a warning moved a control");
}

/// The timeline runs the width of the window below the panes, with play, loop and speed at its
/// left, at the same place with and without a trajectory.
#[test]
fn the_timeline_is_full_width_at_the_bottom() {
    if skip() {
        return;
    }
    for (w, hgt) in [(1280.0, 800.0), (1024.0, 640.0)] {
        let mut h = app_harness_with(with_trajectory("edge-sweep"), w, hgt);
        let t = h
            .get_all_by_label("t (s)")
            .map(|n| n.rect())
            .max_by(|a, b| a.width().total_cmp(&b.width()))
            .unwrap();
        let play = h.get_by_label("▶ play").rect();
        assert!(
            t.width() > 0.5 * w,
            "the time slider is {} wide of {w}",
            t.width()
        );
        assert!(t.bottom() <= hgt && t.top() > hgt - 40.0, "{t:?}");
        assert!(play.left() < 20.0 && (play.center().y - t.center().y).abs() < 4.0);
        // Without a trajectory the same controls stay where they were, disabled.
        h.state_mut().session_mut().clear_trajectory();
        h.run_steps(2);
        assert_eq!(h.get_by_label("▶ play").rect(), play);
    }
}

/// An idle window stops repainting: once the map has arrived and nothing moves, a frame asks
/// for no other (egui_kittest's `try_run` settles), and it settles again after an edit. (A
/// repaint requested later, e.g. when a notification is due to go, is a timed one.)
#[test]
fn an_idle_window_stops_repainting() {
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    let settled = h.try_run();
    assert!(
        settled.is_ok(),
        "an idle window kept repainting: {settled:?}"
    );
    h.state_mut()
        .session_mut()
        .move_to(prsviz_core::model::Pose::new(0.1, 0.0, 0.084846));
    let settled = h.try_run();
    assert!(
        settled.is_ok(),
        "after a pose edit it kept repainting: {settled:?}"
    );
}

/// The printed `prsviz render` command is in the command line's units (degrees with `deg`, as
/// typed, not the 10.000000000000002 of a round trip through radians), and the command line
/// reads it back to the same pose.
#[test]
fn the_render_command_is_in_degrees_and_reads_back() {
    let mut app = PrsvizApp::detached(options());
    let pose = prsviz_core::model::Pose::new(10f64.to_radians(), (-6f64).to_radians(), 0.08);
    app.session_mut().move_to(pose);
    let cmd = prsviz::ui::render_command(
        app.session(),
        &app.settings().camera,
        std::path::Path::new("/tmp/s.png"),
        None,
    );
    assert!(
        cmd.starts_with(
            "prsviz render --alpha=10deg --beta=-6deg --z=0.08 --azimuth=75 --elevation=24"
        ),
        "{cmd}"
    );
    let (out, _scratch) = crate::binary::prsviz_in_scratch(&[
        "pose",
        "--alpha=10deg",
        "--beta=-6deg",
        "--z=0.08",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((json["alpha_rad"].as_f64().unwrap() - pose.alpha_rad).abs() < 1e-15);
    assert!((json["beta_rad"].as_f64().unwrap() - pose.beta_rad).abs() < 1e-15);
}

/// Dragging a design field away and back returns to exactly the state before: θ of the paper's
/// mechanism dragged 90° → 52° → 124° → 90° ends at the home pose (z = 84.846 mm, every slider
/// at h₀ = 50 mm) and the mechanism is the `paper` preset again, not "(edited)"; a pose the user
/// chose comes back once a design holds it again.
#[test]
fn a_design_dragged_away_and_back_is_the_state_before() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    use prsviz::ui::session::MechanismSource;
    let mut app = PrsvizApp::detached(options());
    let mut panel = DesignPanel::default();
    let before_pose = app.pose();
    let before_source = app.session().mechanism_source().cloned();
    for theta in [52.0, 110.0, 90.0] {
        panel.edit(app.session_mut(), Field::Inclination, theta);
        assert_eq!(panel.error(), None, "θ = {theta}°");
        assert_eq!(
            app.session().mechanism().geometry.rail_inclination_deg,
            theta
        );
    }
    assert_eq!(app.pose(), before_pose);
    assert_eq!(app.session().mechanism(), &Mechanism::paper());
    let h = app
        .session()
        .view()
        .kinematics
        .as_ref()
        .unwrap()
        .slider_heights_m();
    for i in 0..3 {
        assert!((h[i] - 0.05).abs() < 1e-6, "h{} = {}", i + 1, h[i]);
    }
    let source = app.session().mechanism_source().cloned();
    assert!(
        source == before_source || source == Some(MechanismSource::Preset("paper".into())),
        "{source:?}"
    );
    // A chosen pose that a design cannot hold shows home meanwhile, and comes back after.
    let chosen = prsviz_core::model::Pose::new(0.3, -0.2, 0.084846);
    app.session_mut().move_to(chosen);
    assert_eq!(app.pose(), chosen);
    panel.edit(app.session_mut(), Field::LinkLength, 0.03);
    assert_eq!(panel.error(), None);
    let shrunk = app.pose();
    panel.edit(app.session_mut(), Field::LinkLength, 0.04);
    assert_eq!(panel.error(), None);
    assert_eq!(
        app.pose(),
        chosen,
        "the chosen pose did not come back (it was {shrunk:?})"
    );
}

/// A design edit that makes the loaded trajectory unusable keeps it, paused and marked with
/// the reason; the edit undone, it plays again from where it was.
#[test]
fn a_trajectory_a_design_breaks_is_kept_and_comes_back() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    let mut app = PrsvizApp::detached(with_trajectory("edge-sweep"));
    app.session_mut().seek(2.0);
    let mut panel = DesignPanel::default();
    panel.edit(app.session_mut(), Field::LinkLength, 0.03);
    assert_eq!(panel.error(), None);
    assert!(
        app.session().trajectory().is_none(),
        "the design should not fit edge-sweep"
    );
    let (file, why) = app.session().suspended_trajectory().expect("kept, marked");
    assert_eq!(file.name, "edge-sweep");
    assert!(!why.is_empty());
    assert_eq!(app.session().trajectory_source(), Some("edge-sweep"));
    let warned = app.session().log.latest().unwrap();
    assert!(warned.text.contains("kept"), "{}", warned.text);
    panel.edit(app.session_mut(), Field::LinkLength, 0.04);
    assert_eq!(panel.error(), None);
    let back = app.session().trajectory().unwrap_or_else(|| {
        panic!(
            "the trajectory did not come back: {:?}",
            app.session().suspended_trajectory().map(|(_, w)| w)
        )
    });
    assert_eq!(back.file.name, "edge-sweep");
    assert_eq!(app.session().time_secs(), 2.0);
    assert!(app.session().suspended_trajectory().is_none());
}

/// τ dynamic is the trajectory's at its own pose only: a pose moved off the trajectory (typed
/// while it is loaded and paused) shows no dynamic forces.
#[test]
fn dynamic_forces_are_only_the_trajectorys_own_pose() {
    let mut app = PrsvizApp::detached(with_trajectory("tilt-circle"));
    app.session_mut().seek(1.0);
    assert!(app.session().view().dynamic_forces_n.is_some());
    let off = prsviz_core::model::Pose::new(0.05, 0.05, 0.084846);
    app.session_mut().move_to(off);
    assert_eq!(app.pose(), off);
    assert!(app.session().view().dynamic_forces_n.is_none());
}

/// Pictures go to a folder the View section shows, absolute, and the user can change: a folder
/// that does not exist is refused with the reason and the one in force stays; a relative one is
/// taken from the folder in force, and kept absolute (remembered between runs).
#[test]
fn pictures_go_to_a_folder_the_user_sees_and_sets() {
    use prsviz::ui::panels::view::ViewPanel;
    let mut app = PrsvizApp::detached(options());
    let shown = app.settings().output_dir();
    assert!(shown.is_absolute(), "{shown:?}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("shots")).unwrap();
    let mut panel = ViewPanel::default();
    // The panel checks the folder; the app sets what it gives (its action, after the frame).
    let set = |panel: &mut ViewPanel, app: &mut PrsvizApp, typed: &str| {
        if let Some(folder) = panel.set_folder(app.settings(), typed) {
            app.settings_mut().output_dir = Some(folder);
        }
    };
    set(&mut panel, &mut app, &dir.path().display().to_string());
    assert_eq!(panel.error(), None);
    assert_eq!(app.settings().output_dir(), dir.path());
    set(&mut panel, &mut app, "shots");
    assert_eq!(app.settings().output_dir(), dir.path().join("shots"));
    set(&mut panel, &mut app, "/no/such/folder");
    assert!(panel.error().unwrap().contains("/no/such/folder"));
    assert_eq!(app.settings().output_dir(), dir.path().join("shots"));
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    set(&mut panel, &mut app, &file.display().to_string());
    assert!(panel.error().unwrap().contains("not a folder"));
    assert_eq!(
        app.settings().output_dir.as_deref(),
        Some(dir.path().join("shots").display().to_string().as_str())
    );
}

/// A refused design value is explained right under the field that was typed into, the field
/// shows the value in force, the refusal is in the log, and no control moves.
#[test]
fn a_refused_design_value_is_explained_under_its_field() {
    if skip() {
        return;
    }
    let mut o = options();
    o.mechanism = Mechanism::preset("paper-rails-75deg").unwrap();
    let mut h = app_harness_with(o, 1280.0, 1400.0);
    h.get_by_label("Design").click();
    h.run_steps(3);
    let rects = |h: &Harness<'_, PrsvizApp>| {
        ["R rails", "l links", "h₀ home", "save as…", "pin as A"]
            .iter()
            .flat_map(|l| h.get_all_by_label(l).map(|n| n.rect()).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let before = rects(&h);
    let theta = h
        .get_all_by_label("θ rails")
        .min_by(|a, b| a.rect().width().total_cmp(&b.rect().width()))
        .unwrap()
        .rect();
    h.get_all_by_label("θ rails")
        .find(|n| n.rect().contains(theta.center()))
        .unwrap()
        .click();
    h.run_steps(2);
    h.get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .chain(h.get_all_by_role(eframe::egui::accesskit::Role::TextInput))
        .find(|n| n.rect().contains(theta.center()))
        .expect("θ's field")
        .type_text("10");
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    let s = h.state().session();
    assert_eq!(s.mechanism().geometry.rail_inclination_deg, 75.0);
    let note = h.get(egui_kittest::kittest::by().label_contains("θ rails = 10° refused"));
    let r = note.rect();
    assert!(
        r.top() >= theta.bottom() - 1.0 && r.top() < theta.bottom() + 12.0,
        "the note is at {r:?}, the field at {theta:?}"
    );
    assert!(
        h.query(egui_kittest::kittest::by().label_contains("75° stays"))
            .is_some()
    );
    let shown: Vec<String> = h
        .get_all_by_role(eframe::egui::accesskit::Role::SpinButton)
        .chain(h.get_all_by_role(eframe::egui::accesskit::Role::TextInput))
        .filter(|n| n.rect().contains(theta.center()))
        .filter_map(|n| {
            use egui_kittest::kittest::NodeT;
            n.accesskit_node().value().map(|v| v.to_string())
        })
        .collect();
    assert!(
        // Three decimals, fixed for an angle (as the pose's).
        shown.iter().any(|v| v.trim_end_matches('°') == "75.000"),
        "the field shows {shown:?}"
    );
    assert!(s.log.latest().unwrap().text.contains("refused"));
    assert_eq!(rects(&h), before, "a control moved");
}

/// The reason a move stops is the edge's, whichever way the pose got there: typed α = −39° and
/// dragged to −60° both stop at the singularity of J (α ≈ −38.6°) and say so.
#[test]
fn the_stop_reason_is_the_edges_however_the_pose_got_there() {
    let mut reasons = Vec::new();
    for target in [-39.0f64, -60.0, -89.0] {
        let mut app = PrsvizApp::detached(options());
        let z = app.pose().z_m;
        app.session_mut()
            .move_to(prsviz_core::model::Pose::new(target.to_radians(), 0.0, z));
        let stopped = app.pose().alpha_rad.to_degrees();
        assert!((stopped + 38.63).abs() < 0.05, "stopped at {stopped}°");
        reasons.push(app.session().limit().unwrap().to_owned());
    }
    assert!(reasons[0].contains("singularity"), "{}", reasons[0]);
    assert!(reasons.iter().all(|r| r == &reasons[0]), "{reasons:?}");
}

/// The mechanism's field shows what is loaded (the file, by its absolute path); a file that does
/// not load leaves the design and the field's text, says why on a line that is always there
/// (nothing below moves), and goes to the log.
#[test]
fn the_mechanism_field_shows_what_is_loaded() {
    use egui_kittest::kittest::NodeT;
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(&file, prsviz_core::model::mechanism::PRESETS[1].1).unwrap();
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    // The mechanism's file field: the first text field of the Design tab.
    h.get_by_label("Design").click();
    h.run_steps(2);
    fn field<'h>(h: &'h Harness<'_, PrsvizApp>) -> egui_kittest::Node<'h> {
        h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
            .next()
            .expect("the mechanism's field")
    }
    // What stands beside and above the field (nothing is below it in its tab).
    let below = |h: &Harness<'_, PrsvizApp>| {
        h.get_all_by_label("reload")
            .map(|n| n.rect())
            .collect::<Vec<_>>()
    };
    let before = below(&h);
    field(&h).click();
    h.run_steps(1);
    field(&h).type_text(file.to_str().unwrap());
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(
        h.state().session().mechanism().name,
        "paper-swapped-inertia"
    );
    assert_eq!(field(&h).accesskit_node().value().as_deref(), file.to_str());
    assert_eq!(below(&h), before);
    // A file that does not load: the design stays, the text stays to fix, the reason shows.
    field(&h).click();
    h.run_steps(1);
    h.key_press_modifiers(eframe::egui::Modifiers::COMMAND, eframe::egui::Key::A);
    field(&h).type_text("/no/such/mechanism.toml");
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(
        h.state().session().mechanism().name,
        "paper-swapped-inertia"
    );
    assert!(
        h.query(egui_kittest::kittest::by().label_contains("nothing was loaded"))
            .is_some()
    );
    assert!(
        h.state()
            .session()
            .log
            .latest()
            .unwrap()
            .text
            .contains("/no/such/mechanism.toml")
    );
    assert_eq!(below(&h), before, "the error moved what is below it");
}

#[test]
fn a_preset_chosen_after_a_file_clears_the_mechanism_field() {
    use egui_kittest::kittest::NodeT;
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(&file, prsviz_core::model::mechanism::PRESETS[1].1).unwrap();
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    h.get_by_label("Design").click();
    h.run_steps(2);
    fn field<'h>(h: &'h Harness<'_, PrsvizApp>) -> egui_kittest::Node<'h> {
        h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
            .next()
            .expect("the mechanism's field")
    }
    field(&h).click();
    h.run_steps(1);
    field(&h).type_text(file.to_str().unwrap());
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(field(&h).accesskit_node().value().as_deref(), file.to_str());
    // Open the selector as a user does and pick the first preset from its list.
    h.get_by_role_and_label(eframe::egui::accesskit::Role::ComboBox, "mechanism")
        .click();
    h.run_steps(2);
    let preset = prsviz_core::model::mechanism::PRESETS[0].0;
    h.get_all_by_label(preset)
        .find(|n| n.accesskit_node().role() != eframe::egui::accesskit::Role::ComboBox)
        .expect("the preset in the selector's list")
        .click();
    h.run_steps(3);
    let s = h.state().session();
    assert_eq!(s.mechanism().name, preset);
    assert_eq!(
        s.mechanism_source().cloned(),
        Some(prsviz::ui::session::MechanismSource::Preset(preset.into()))
    );
    // The field is empty (the selector names the preset), and the file stays in the list.
    assert_eq!(field(&h).accesskit_node().value().as_deref(), Some(""));
    assert!(s.mechanism_files().contains(&file.display().to_string()));
}

#[test]
fn a_file_named_like_a_builtin_is_the_file() {
    use egui_kittest::kittest::NodeT;
    if skip() {
        return;
    }
    // Typed by a relative name: resolved against the working folder (the crate's, under cargo
    // test), never taken for the built-in of that name.
    let folder = format!("target/ui-test-{}", std::process::id());
    std::fs::create_dir_all(&folder).unwrap();
    let relative = format!("{folder}/tilt-circle");
    std::fs::write(
        &relative,
        "name = \"my-tilt\"\nduration = 3\nalpha = \"0.05*sin(t)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    fn field<'h>(h: &'h Harness<'_, PrsvizApp>) -> egui_kittest::Node<'h> {
        h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
            .next()
            .expect("the trajectory's field")
    }
    // The bare built-in name, with no such file here: a missing file, and nothing loaded.
    field(&h).click();
    h.run_steps(1);
    field(&h).type_text("tilt-circle");
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    assert!(h.state().session().trajectory().is_none());
    assert!(h.query_by_label_contains("nothing was loaded").is_some());
    // The file of that name, typed relative: the file loads, shown by its absolute path.
    field(&h).click();
    h.run_steps(1);
    h.key_press_modifiers(eframe::egui::Modifiers::COMMAND, eframe::egui::Key::A);
    field(&h).type_text(&relative);
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    let absolute = std::path::absolute(&relative)
        .unwrap()
        .display()
        .to_string();
    let s = h.state().session();
    assert_eq!(s.trajectory().unwrap().file.name, "my-tilt");
    assert_eq!(s.trajectory_source(), Some(absolute.as_str()));
    assert_eq!(
        field(&h).accesskit_node().value().as_deref(),
        Some(absolute.as_str())
    );
    std::fs::remove_dir_all(&folder).unwrap();
}

/// The pose the user asked for is what the next run opens at (the session holds it once; the
/// saved state is made from it), and at home the state says home, whatever home then is.
#[test]
fn the_asked_pose_is_what_the_next_run_opens_at() {
    let mut app = PrsvizApp::detached(options());
    let pose = prsviz_core::model::Pose::new(0.2, -0.1, 0.084846);
    app.session_mut().move_to(pose);
    let mut memory = Memory::default();
    eframe::App::save(&mut app, &mut memory);
    let again = PrsvizApp::detached_from(options(), &memory);
    assert_eq!(again.session().pose(), pose);
    assert_eq!(again.remembered(), app.remembered());
    let home = app.session().home();
    app.session_mut().move_to(home);
    assert_eq!(app.remembered().pose, None);
    // A speed outside the slider's range, from a damaged file, comes back within it.
    let text = eframe::Storage::get_string(&memory, eframe::APP_KEY).unwrap();
    assert!(text.contains("speed:1.0"), "{text}");
    for (saved, shown) in [("speed:1e9", 4.0), ("speed:-3.0", 0.1), ("speed:NaN", 1.0)] {
        let mut damaged = Memory::default();
        eframe::Storage::set_string(
            &mut damaged,
            eframe::APP_KEY,
            text.replacen("speed:1.0", saved, 1),
        );
        let app = PrsvizApp::detached_from(options(), &damaged);
        assert_eq!(app.session().speed(), shown, "{saved}");
    }
}

/// A window saved by an older prsviz loads with its settings carried over: the plot tab saved
/// as an index, simulate mode's settings under their old names beside the rest.
#[test]
fn an_older_windows_state_carries_over() {
    use prsviz::ui::panels::plots::PlotTab;
    let mut memory = Memory::default();
    eframe::App::save(&mut PrsvizApp::detached(options()), &mut memory);
    let new = eframe::Storage::get_string(&memory, eframe::APP_KEY).unwrap();
    let simulate = new.find(",simulate:(").expect("the simulate settings");
    let old = format!(
        "{},sim_kp_n_per_m:3500.0,sim_kd_ns_per_m:6.0,sim_step_mm:0.5,sim_speed:0.2,\
         sim_load_n:1.5)",
        &new[..simulate]
    )
    .replacen("plot_tab:\"Ici\"", "plot_tab:2", 1)
    .replacen("azimuth_deg:75.0", "azimuth_deg:33.0", 1);
    let mut storage = Memory::default();
    eframe::Storage::set_string(&mut storage, eframe::APP_KEY, old);
    let state = PrsvizApp::detached_from(options(), &storage).remembered();
    assert_eq!(state.plot_tab, PlotTab::Heights);
    assert_eq!(state.camera.azimuth_deg, 33.0);
    let sim = &state.simulate;
    assert_eq!(
        (
            sim.kp_n_per_m,
            sim.kd_ns_per_m,
            sim.step_mm,
            sim.speed,
            sim.load_n
        ),
        (3500.0, 6.0, 0.5, 0.2, 1.5)
    );
    // Saved again, in today's names only; and a tab saved as a bare name (as windows of
    // 2026-12-16 did) is the default tab, the rest kept.
    let mut again = Memory::default();
    eframe::App::save(
        &mut PrsvizApp::detached_from(options(), &storage),
        &mut again,
    );
    let text = eframe::Storage::get_string(&again, eframe::APP_KEY).unwrap();
    assert!(
        !text.contains("sim_kp") && text.contains("plot_tab:\"Heights\""),
        "{text}"
    );
    assert!(text.contains("kp_n_per_m:3500.0"), "{text}");
    let bare = text.replacen("plot_tab:\"Heights\"", "plot_tab:Forces", 1);
    eframe::Storage::set_string(&mut storage, eframe::APP_KEY, bare);
    let state = PrsvizApp::detached_from(options(), &storage).remembered();
    assert_eq!(state.plot_tab, PlotTab::Ici);
    assert_eq!(state.simulate.kp_n_per_m, 3500.0);
    // A state that does not parse: the defaults, and the log says why.
    eframe::Storage::set_string(&mut storage, eframe::APP_KEY, "(pose:".into());
    let app = PrsvizApp::detached_from(options(), &storage);
    assert_eq!(app.remembered(), prsviz::ui::state::State::default());
    assert!(
        app.session()
            .log
            .latest()
            .unwrap()
            .text
            .contains("could not be read")
    );
}

/// At 1024×640 every primary control is on screen without scrolling: the pose, the timeline,
/// the inspector's tabs and, in each tab, the controls it is opened for.
#[test]
fn every_primary_control_is_in_view_at_1024_by_640() {
    if skip() {
        return;
    }
    let mut h = app_harness_with(with_trajectory("tilt-circle"), 1024.0, 640.0);
    h.run_steps(3);
    let above_timeline = 640.0 - prsviz::ui::panels::playback::TIMELINE_HEIGHT;
    let in_view = |h: &Harness<'_, PrsvizApp>, label: &str, bottom: f32| {
        let r = h
            .get_all_by_label(label)
            .map(|n| n.rect())
            .min_by(|a, b| a.left().total_cmp(&b.left()))
            .unwrap_or_else(|| panic!("no `{label}`"));
        assert!(
            r.top() >= 0.0 && r.bottom() <= bottom && r.right() <= 1024.0,
            "`{label}` at {r:?} is out of view"
        );
    };
    for label in ["α (°)", "β (°)", "z (mm)", "home pose", "Readouts"] {
        in_view(&h, label, above_timeline);
    }
    for label in ["▶ play", "loop", "t (s)"] {
        in_view(&h, label, 640.0);
    }
    let tabs: [(&str, &[&str]); 4] = [
        ("Trajectory", &["trajectory", "load", "reload"]),
        (
            "Design",
            &["mechanism", "save as…", "reset", "pin as A", "A/B maps"],
        ),
        ("Simulate", &["K_p (N/m)", "▶ simulate", "leg 3", "reset"]),
        ("View", &["front", "render this view", "pictures to"]),
    ];
    for (tab, controls) in tabs {
        h.get_by_label(tab).click();
        h.run_steps(2);
        in_view(&h, tab, above_timeline);
        for label in controls {
            in_view(&h, label, above_timeline);
        }
    }
}

/// Simulate mode's controllers: under PD a step of leg 1 at α = 9°, β = −16° moves leg 3 by
/// over a hundred micrometres (the window's own X, shown in the Simulation pane); under
/// computed torque with the exact model it moves no other leg; with a 5 % payload error in the
/// model, a little.
#[test]
fn simulate_mode_chooses_the_controller_and_shows_the_crosstalk() {
    use eframe::egui::accesskit::Role;
    if skip() {
        return;
    }
    let run = |controller: &str, payload_pct: f64| {
        let mut h = simulate_harness();
        h.state_mut()
            .session_mut()
            .move_to(prsviz_core::model::Pose::new(0.157, -0.279, 0.084846));
        h.state_mut()
            .simulate_mut()
            .settings_mut()
            .payload_error_pct = payload_pct;
        h.get_by_label(controller).click();
        h.run();
        h.get_by_label("▶ simulate").click();
        h.run_steps(2);
        step_until(&mut h, "the first sample", |app| {
            app.simulate().latest().is_some()
        });
        h.get_by_role_and_label(Role::Button, "leg 1").click();
        h.run_steps(2);
        let stepped_at = h.state().simulate().latest().unwrap().t_secs;
        step_until(&mut h, "0.15 s after the step", |app| {
            app.simulate()
                .latest()
                .is_some_and(|s| s.t_secs > stepped_at + 0.15)
        });
        let w = *h.state().simulate().watch().expect("the step's crosstalk");
        assert_eq!(w.leg, 0);
        // The Simulation pane says it.
        h.get_all_by_label("Simulation")
            .max_by(|a, b| a.rect().left().total_cmp(&b.rect().left()))
            .unwrap()
            .click();
        h.run_steps(2);
        assert!(h.query_by_label_contains("leg 1's step: peaks").is_some());
        w.peaks_m
    };
    let pd = run("PD", 0.0);
    assert!(pd[2] > 1.4e-4, "PD: {pd:?}");
    let exact = run("computed torque", 0.0);
    assert!(
        exact[1] < 1e-9 && exact[2] < 1e-9,
        "computed torque: {exact:?}"
    );
    let wrong = run("computed torque", 5.0);
    assert!(
        wrong[2] > 1e-7 && wrong[2] < 0.05 * pd[2],
        "5 % payload error: {wrong:?}"
    );
}

/// The map's quantity: κ reads on [0, 1] at once (from the sweep's M_g); the crosstalk arrives
/// from its worker for the Simulate tab's gains, is computed again when they change, and the
/// hover then reads both; the choice is remembered.
#[test]
fn the_map_shows_ici_crosstalk_or_kappa() {
    if skip() {
        return;
    }
    use prsviz::ui::state::MapQuantity;
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    h.get_by_label("κ").click();
    h.run_steps(3);
    assert_eq!(h.state().map_quantity(), MapQuantity::Kappa);
    assert!(h.query_by_label_contains("largest κ_ij").is_some());
    h.get_by_label("crosstalk").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("computing").is_some());
    // About 0.1 s in a release build, tens of seconds in the tests' debug build.
    step_until(&mut h, "the crosstalk map", PrsvizApp::map_crosstalk_ready);
    h.run_steps(3);
    assert!(h.query_by_label_contains("largest X_ij, µm").is_some());
    // At home the linearised X is 105.7 µm for the default gains (docs/crosstalk.md).
    let square = h.state().map_square().expect("the map is shown");
    h.hover_at(square.center());
    h.run_steps(60);
    assert!(
        h.query_all_by_label_contains("largest κ_ij 0.")
            .next()
            .is_some(),
        "no κ in the readout"
    );
    assert!(
        h.query_all_by_label_contains("largest crosstalk 10")
            .next()
            .is_some(),
        "no crosstalk in the readout"
    );
    // Other gains: the map is of them, once computed again.
    h.state_mut().simulate_mut().settings_mut().kd_ns_per_m = 8.0;
    h.run_steps(2);
    assert!(!h.state().map_crosstalk_ready());
    step_until(
        &mut h,
        "the crosstalk map for K_d = 8",
        PrsvizApp::map_crosstalk_ready,
    );
}

/// While a crosstalk map computes, a design edit's workspace map and the A/B maps still
/// arrive, not queued behind it (each job has a pool of its own; in rayon's one global pool
/// they waited for its end, and a window beside it in another test lost its map:
/// docs/visualiser.md, "Worker threads"). The map is made slow on purpose: with the core
/// optimised in dev builds it takes about 0.1 s at the default gains, which a busy machine's
/// A/B maps could outlast; at K_p = 2e6 N/m (thirty times the step response's frequency, so
/// many more integration steps) it takes some 2 s beyond the A/B maps (measured: 0.13 s at the
/// default gains, 0.9 s at 2e5).
#[test]
fn a_crosstalk_map_in_progress_holds_back_no_other_map() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    if skip() {
        return;
    }
    let mut h = app_harness_with(options(), 1280.0, 800.0);
    h.state_mut().simulate_mut().settings_mut().kp_n_per_m = 2e6;
    h.run_steps(2);
    h.get_by_label("crosstalk").click();
    h.run_steps(2);
    assert!(h.state().computing().contains(&"the crosstalk map"));
    let version = h.state().session().mechanism_version();
    // Pinning the design as A starts the A/B maps (A and B the same design as yet) and leaves
    // the crosstalk map's job as it is: they arrive while it still computes.
    {
        let (_, s) = h.state_mut().compare_mut();
        DesignPanel::default().pin(s);
    }
    h.state_mut()
        .settings_mut()
        .layout
        .show(prsviz::ui::workbench::Pane::Compare);
    step_until(&mut h, "the A/B maps", |app| {
        app.compare().ready(app.session())
    });
    assert_eq!(h.state().session().mechanism_version(), version);
    assert!(
        h.state().computing().contains(&"the crosstalk map") && !h.state().map_crosstalk_ready(),
        "{}",
        window_state(h.state())
    );
    // A design edit: its workspace map and B's arrive while the crosstalk map (now of the
    // edited design: the edit cancelled the old one) is computed.
    {
        let (_, s) = h.state_mut().compare_mut();
        DesignPanel::default().edit(s, Field::Inclination, 80.0);
        assert_eq!(s.mechanism().geometry.rail_inclination_deg, 80.0);
    }
    step_until(&mut h, "the edited design's maps", |app| {
        app.compare().ready(app.session())
            && app.map_version() == Some(app.session().mechanism_version())
    });
    assert!(
        h.state().computing().contains(&"the crosstalk map"),
        "{}",
        window_state(h.state())
    );
    assert!(!h.state().map_crosstalk_ready());
}

/// A simulated run under weak PD control without feedforward (the sliders sag millimetres
/// below their set-points): its CSV, with the forces applied and the commanded travels, as a
/// rig's log would have them.
fn sagging_run(dir: &std::path::Path) -> std::path::PathBuf {
    let data = dir.join("sag.csv");
    crate::binary::ok(&[
        "simulate",
        "--trajectory",
        "tilt-circle",
        "--duration",
        "4",
        "--control",
        "pd",
        "--kp",
        "60",
        "--kd",
        "1",
        "--feedforward",
        "none",
        "--samples",
        "801",
        "--out",
        data.to_str().unwrap(),
    ]);
    data
}

/// A measured run in the window: `view --replay` loads its motion into the timeline, and its
/// measured forces, commanded travels and residual go beside the model's, one value per row.
/// The window's model forces (the smoothed motion's keyframes) and `prsviz replay`'s (its
/// local polynomial) are one quantity by two differentiators: they agree to a small part of
/// the forces' range. Loaded from the trajectory field, the run is replayed on a worker while
/// the window stays live; a bad run is refused with its reason, the loaded one kept; a mass
/// edit recomputes the model's side, the run kept.
#[test]
fn a_measured_run_loads_into_the_timeline_with_its_plots_beside_the_models() {
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let data = sagging_run(dir.path());
    let replay_csv = dir.path().join("replay.csv");
    crate::binary::ok(&[
        "replay",
        "--data",
        data.to_str().unwrap(),
        "--out",
        replay_csv.to_str().unwrap(),
    ]);
    let mech = Mechanism::paper();
    let run = prsviz::ui::measured::load(&mech, &data, None).unwrap();
    let source = data.display().to_string();
    let mut h = app_harness_with(
        ViewOptions {
            run: Some((run, source.clone())),
            ..options()
        },
        1280.0,
        800.0,
    );
    h.run_steps(4);
    let traj = h.state().session().trajectory().expect("the run's motion");
    let m = traj.measured.as_ref().expect("its measured values");
    assert_eq!(m.times_s.len(), traj.rows.len());
    assert_eq!(m.samples, 801);
    assert!(m.forces_n.is_some() && m.commanded_m.is_some());
    assert_eq!(
        h.state().session().trajectory_source(),
        Some(source.as_str())
    );
    h.get_by_label("thin: measured · dashed: commanded · hover: values · click: jump");
    // The window's τ_model against replay's, sample by sample.
    let mut r = csv::Reader::from_path(&replay_csv).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let col = |n: &str| header.iter().position(|x| x == n).unwrap();
    let rows: Vec<Vec<f64>> = r
        .records()
        .map(|x| x.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    let (mut worst, mut range, mut worst_h): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (k, row) in traj.rows.iter().enumerate() {
        let cli = &rows[k];
        assert!((row.t - cli[col("t")]).abs() < 1e-12);
        // Away from the ends, where both smoothers are one-sided, and from the controller's
        // first transient (a 5 Hz ring that the 80 ms smoothing window blurs, each smoother
        // its own way).
        if !(0.5..=3.8).contains(&row.t) {
            continue;
        }
        for (w, c) in [(row.tau1, "tau1"), (row.tau2, "tau2"), (row.tau3, "tau3")] {
            worst = worst.max((w - cli[col(c)]).abs());
            range = range.max(cli[col(c)].abs());
        }
        worst_h = worst_h.max((row.h1 - cli[col("h1")]).abs());
    }
    // Measured here: 1.0e-7 m and 4.8e-5 N (1.4e-4 of the range).
    assert!(worst_h < 1e-6, "h: {worst_h:e} m apart");
    assert!(
        worst < 1e-3 * range,
        "τ_model: {worst:e} N apart, |τ| up to {range}"
    );
    // A design edit (a heavier platform) recomputes the model's forces; the run stays.
    let before = h.state().session().trajectory().unwrap().rows[200].tau1;
    let mut heavier = mech.clone();
    heavier.platform.mass_kg *= 2.0;
    h.state_mut().session_mut().set_design(heavier);
    h.run_steps(2);
    let traj = h.state().session().trajectory().unwrap();
    assert!(traj.measured.is_some());
    assert!((traj.rows[200].tau1 - before).abs() > 1e-3 * before.abs());
    // From the field: a bad run is refused, the loaded one kept.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t,h1,h2,h3\n0,0.04,0.04,x\n").unwrap();
    {
        let (panel, session) = h.state_mut().playback_mut();
        panel.load(session, bad.display().to_string());
    }
    step_until(&mut h, "the replay", |app| !app.playback_replaying());
    h.run_steps(2);
    let log: Vec<String> = h
        .state()
        .session()
        .log
        .entries()
        .map(|e| e.text.clone())
        .collect();
    assert!(
        log.iter()
            .any(|l| l.contains("bad.csv:2") && l.contains("`h3`")),
        "{log:?}"
    );
    assert!(h.state().session().trajectory().unwrap().measured.is_some());
    // And a good one loads after its replay.
    h.state_mut().session_mut().clear_trajectory();
    {
        let (panel, session) = h.state_mut().playback_mut();
        panel.load(session, source.clone());
    }
    step_until(&mut h, "the replay", |app| !app.playback_replaying());
    h.run_steps(2);
    let traj = h
        .state()
        .session()
        .trajectory()
        .expect("loaded from the field");
    assert!(traj.measured.is_some());
}

/// The walk's bug 1: a pose the user set by hand while a trajectory is loaded (edge-sweep at
/// t = 2 s, then "home pose") stays through a design edit the trajectory does not fit (θ =
/// 105°) and its undoing (θ = 90°): it does not jump to the trajectory's pose at t, and τ
/// dynamic (the trajectory's own) does not come back. A seek makes the pose the trajectory's.
#[test]
fn a_pose_set_by_hand_stays_through_a_design_edit_and_back() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    let mut app = PrsvizApp::detached(with_trajectory("edge-sweep"));
    app.session_mut().seek(2.0);
    let on_track = app.pose();
    assert!(app.session().view().dynamic_forces_n.is_some());
    let home = app.session().home();
    assert_ne!(on_track, home, "edge-sweep is off home at t = 2 s");
    app.session_mut().move_to(home);
    assert!(app.session().pose_by_hand());
    let mut panel = DesignPanel::default();
    panel.edit(app.session_mut(), Field::Inclination, 105.0);
    assert_eq!(panel.error(), None);
    assert!(
        app.session().suspended_trajectory().is_some(),
        "θ = 105° pauses edge-sweep"
    );
    panel.edit(app.session_mut(), Field::Inclination, 90.0);
    assert!(
        app.session().trajectory().is_some(),
        "θ = 90° takes it back"
    );
    assert_eq!(app.session().time_secs(), 2.0);
    assert_eq!(
        app.pose(),
        app.session().home(),
        "the pose the user set stays"
    );
    assert!(app.session().view().dynamic_forces_n.is_none());
    // A pose off home, through an edit the trajectory fits: it stays too.
    let off = prsviz_core::model::Pose::new(0.05, -0.03, app.session().home().z_m);
    app.session_mut().move_to(off);
    panel.edit(app.session_mut(), Field::PlatformMass, 0.09);
    assert!(app.session().trajectory().is_some());
    assert_eq!(app.pose(), off);
    // A seek is the trajectory's again.
    app.session_mut().seek(2.0);
    assert!(!app.session().pose_by_hand());
    assert!(app.session().view().dynamic_forces_n.is_some());
    panel.edit(app.session_mut(), Field::PlatformMass, 0.085);
    assert!(
        app.session().view().dynamic_forces_n.is_some(),
        "on the trajectory it stays on it"
    );
}

/// The walk's bug 2: every refused trajectory load (a file no leg can follow, a built-in the
/// design does not fit, a reload with nothing loaded) is told as a refused mechanism is: in the
/// warning colour over the view and whole in the Log, beside the line under the field.
#[test]
fn every_refused_trajectory_load_is_in_the_log_whole() {
    use prsviz::ui::log::Level;
    use prsviz::ui::panels::design::{DesignPanel, Field};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("far.toml");
    std::fs::write(
        &file,
        "name = \"far\"\nduration = 2\nalpha = 1.2\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let mut app = PrsvizApp::detached(options());
    let refused = |app: &PrsvizApp, what: &str| {
        let s = app.session();
        let last = s.log.latest().expect("a log entry");
        assert_eq!(last.level, Level::Warning, "{}", last.text);
        assert!(last.text.contains(what), "{what:?} not in {:?}", last.text);
        assert!(last.text.contains("nothing was loaded"), "{}", last.text);
        let (toast, _) = s.log.toast(s.changes()).expect("told over the view");
        assert_eq!(toast.text, last.text);
    };
    {
        let (panel, session) = app.playback_mut();
        panel.load(session, file.display().to_string());
    }
    assert!(app.session().trajectory().is_none());
    // The whole reason: the leg, and why it cannot reach.
    refused(&app, "cannot reach");
    DesignPanel::default().edit(app.session_mut(), Field::LinkLength, 0.03);
    {
        let (panel, session) = app.playback_mut();
        panel.load(session, "edge-sweep".into());
    }
    assert!(app.session().trajectory().is_none());
    refused(&app, "`edge-sweep`");
}

/// The walk's bug 3: a drag of θ beyond what the design allows is refused at every frame, but
/// it is one Log entry, counted (it was about 30 identical ones).
#[test]
fn a_drag_into_a_refused_range_is_one_log_entry() {
    if skip() {
        return;
    }
    let mut h = app_harness(1280.0, 800.0);
    h.get_by_label("Design").click();
    h.run_steps(2);
    let slider = h
        .get_all_by_label("θ rails")
        .map(|n| n.rect())
        .max_by(|a, b| a.width().total_cmp(&b.width()))
        .unwrap();
    let before = h.state().session().log.entries().count();
    drag(
        &mut h,
        slider.center(),
        slider.center() + eframe::egui::vec2(400.0, 0.0),
        30,
    );
    h.run_steps(3);
    let log = &h.state().session().log;
    let refusals: Vec<_> = log
        .entries()
        .skip(before)
        .filter(|e| e.text.contains("refused"))
        .collect();
    assert_eq!(
        refusals.len(),
        1,
        "{:?}",
        refusals.iter().map(|e| &e.text).collect::<Vec<_>>()
    );
    assert!(
        refusals[0].repeats > 1,
        "the drag was refused once only: {}",
        refusals[0].repeats
    );
    assert!(
        refusals[0]
            .shown()
            .ends_with(&format!("(×{})", refusals[0].repeats))
    );
    // Its note under the field stands alone: the field's tooltip waits while it is shown.
    h.hover_at(slider.center());
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("the rails' angle from the base plane")
            .is_none()
    );
}

/// The walk's bug 4: the selector names what is loaded as the mechanism's does: a file by its
/// file name (even when its trajectory has a built-in's name, which is not then selected), and
/// after a refused built-in the field shows what is still loaded, not an old path.
#[test]
fn the_trajectory_selector_and_field_say_what_is_loaded() {
    use egui_kittest::kittest::NodeT;
    use prsviz::ui::panels::design::{DesignPanel, Field};
    if skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mine.toml");
    std::fs::write(
        &file,
        "name = \"tilt-circle\"\nduration = 3\nalpha = \"0.05*sin(t)\"\nbeta = 0\nz = 0.084846\n",
    )
    .unwrap();
    let path = file.display().to_string();
    let mut h = app_harness(1280.0, 800.0);
    {
        let (panel, session) = h.state_mut().playback_mut();
        panel.load(session, path.clone());
    }
    h.run_steps(3);
    // The selectors' shown values (the trajectory's is the one in the Trajectory tab).
    fn selectors(h: &Harness<'_, PrsvizApp>) -> Vec<String> {
        h.get_all_by_role(eframe::egui::accesskit::Role::ComboBox)
            .filter_map(|n| n.accesskit_node().value())
            .collect()
    }
    assert_eq!(
        selectors(&h),
        ["mine.toml — tilt-circle"],
        "the selector names the file"
    );
    assert!(h.state().session().trajectory_files().contains(&path));
    fn field_text(h: &Harness<'_, PrsvizApp>) -> Option<String> {
        h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
            .next()
            .and_then(|n| n.accesskit_node().value())
    }
    assert_eq!(field_text(&h).as_deref(), Some(path.as_str()));
    // "none" chosen in the selector, a typed file that fails (kept in the field to fix), then
    // a built-in the design refuses: the field shows what is loaded (nothing), as the selector.
    h.get_all_by_role(eframe::egui::accesskit::Role::ComboBox)
        .next()
        .unwrap()
        .click();
    h.run_steps(2);
    h.get_by_label("none").click();
    h.run_steps(2);
    assert!(h.state().session().trajectory().is_none());
    assert_eq!(field_text(&h).unwrap_or_default(), "");
    DesignPanel::default().edit(h.state_mut().session_mut(), Field::LinkLength, 0.03);
    h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
        .next()
        .unwrap()
        .click();
    h.run_steps(1);
    h.get_all_by_role(eframe::egui::accesskit::Role::TextInput)
        .next()
        .unwrap()
        .type_text("/no/such/trajectory.toml");
    h.key_press(eframe::egui::Key::Enter);
    h.run_steps(3);
    assert!(h.query_by_label_contains("nothing was loaded").is_some());
    assert_eq!(field_text(&h).as_deref(), Some("/no/such/trajectory.toml"));
    {
        let (panel, session) = h.state_mut().playback_mut();
        panel.load(session, "edge-sweep".into());
    }
    h.run_steps(2);
    assert!(h.state().session().trajectory().is_none());
    assert_eq!(field_text(&h).unwrap_or_default(), "");
    assert_eq!(selectors(&h), ["none"], "the selector says what is loaded");
}

/// The walk's bug 5: a refusal's notification goes as soon as the model changes (it said "90°
/// stays" after another edit had changed the design), and notifications stand above the 3D
/// view's warnings, never over them.
#[test]
fn notifications_go_stale_and_stand_above_the_views_warnings() {
    use prsviz::ui::panels::design::{DesignPanel, Field};
    if skip() {
        return;
    }
    let mut h = app_harness_with(with_trajectory("edge-sweep"), 1280.0, 800.0);
    // At t = 4 s edge-sweep has two legs with M_i ≤ 0: two warnings in the view.
    h.state_mut().session_mut().seek(4.0);
    let mut panel = DesignPanel::default();
    panel.edit(h.state_mut().session_mut(), Field::Inclination, 180.0);
    assert!(panel.error().is_some(), "θ = 180° is refused");
    h.run_steps(3);
    let s = h.state().session();
    assert!(s.log.toast(s.changes()).is_some());
    assert!(s.view().warnings.len() >= 2, "{:?}", s.view().warnings);
    let view = h
        .state()
        .settings()
        .layout
        .rect(prsviz::ui::workbench::Pane::View3d)
        .unwrap();
    let (top, toast_bottom) = h.state().overlay();
    let top = top.expect("the view drew its warnings");
    // Two wrapped lines of 15-point text at least, above the view's bottom margin.
    assert!(
        top < view.bottom() - 12.0 - 2.0 * 15.0,
        "warnings from {top}, view {view:?}"
    );
    assert!(
        toast_bottom < top,
        "the notification ends at {toast_bottom}, over the warnings from {top}"
    );
    // Another edit changes the design: the refusal no longer applies, and goes (the Log keeps it).
    panel.edit(h.state_mut().session_mut(), Field::PlatformMass, 0.09);
    let s = h.state().session();
    assert!(
        s.log.toast(s.changes()).is_none(),
        "a stale refusal is still shown"
    );
    assert!(
        s.log
            .entries()
            .any(|e| e.text.contains("θ rails = 180° refused"))
    );
}

/// The walk's bug 6: a trajectory the design paused keeps its plots (greyed, with the reason)
/// and its place on the timeline: the thumb stays at t, on the trajectory's own length.
#[test]
fn a_paused_trajectory_keeps_its_plots_and_its_place() {
    use egui_kittest::kittest::NodeT;
    use prsviz::ui::panels::design::{DesignPanel, Field};
    if skip() {
        return;
    }
    let mut h = app_harness_with(with_trajectory("edge-sweep"), 1280.0, 800.0);
    h.state_mut().session_mut().seek(4.984);
    DesignPanel::default().edit(h.state_mut().session_mut(), Field::LinkLength, 0.03);
    assert!(h.state().session().suspended_trajectory().is_some());
    h.run_steps(3);
    assert!(h.query_by_label_contains("Pick a trajectory").is_none());
    assert!(
        h.query_by_label_contains("the plots are of the last design that fitted it")
            .is_some()
    );
    let t = h
        .get_all_by_label("t (s)")
        .find_map(|n| {
            let node = n.accesskit_node();
            node.numeric_value().map(|v| (v, node.max_numeric_value()))
        })
        .expect("the time slider");
    assert_eq!(
        t,
        (4.984, Some(8.0)),
        "the thumb is where t is, on edge-sweep's 8 s"
    );
}

/// The walk's bug 7: the Simulate tab says what a run does (holds the pose, or follows the
/// loaded trajectory), beside its button.
#[test]
fn the_simulate_tab_says_what_a_run_follows() {
    if skip() {
        return;
    }
    let mut h = app_harness(1024.0, 640.0);
    h.get_by_label("Simulate").click();
    h.run_steps(2);
    assert!(h.query_by_label("holds the pose").is_some());
    let outcome = h.state_mut().session_mut().load_trajectory("tilt-circle");
    assert!(outcome.is_ok());
    h.run_steps(2);
    assert!(h.query_by_label("follows `tilt-circle`").is_some());
}

/// The walk's bug 10, the smaller ones: a mechanism that loads is logged; picture names are a
/// readable UTC time; M_i in a warning reads as in the table.
#[test]
fn loads_are_logged_and_names_and_numbers_read_as_elsewhere() {
    let mut app = PrsvizApp::detached(options());
    app.session_mut()
        .load_mechanism(prsviz::ui::session::MechanismSource::Preset(
            "paper-rails-75deg".into(),
        ))
        .unwrap();
    let last = app.session().log.latest().unwrap();
    assert!(
        last.text.contains("mechanism") && last.text.contains("paper-rails-75deg"),
        "{}",
        last.text
    );
    // 2026-12-22T04-55-15.123Z
    let stamp = prsviz::ui::stamp();
    let b = stamp.as_bytes();
    assert_eq!(stamp.len(), 24, "{stamp}");
    for (k, c) in [
        (4, b'-'),
        (7, b'-'),
        (10, b'T'),
        (13, b'-'),
        (16, b'-'),
        (19, b'.'),
        (23, b'Z'),
    ] {
        assert_eq!(b[k], c, "{stamp}");
    }
    let w = prsviz_core::model::coupling::Warning::DominanceFails {
        leg: 1,
        dominance_kg: -0.190612,
    };
    assert!(w.to_string().contains("M_1 = -0.19061 kg"), "{w}");
    assert_eq!(
        prsviz_core::human::fit(-0.190612, 5, 8),
        "-0.19061",
        "the table's"
    );
}

/// A built machine's limits in the window (paper-built: 30° ball joints): α dragged or typed
/// past where a ball joint reaches its cone stops there and names it, as the rails' ends and
/// the singularity do; the readouts give each joint's angle, and the 3D view's warnings a
/// pose beyond (set by the session's edge, never past it).
#[test]
fn the_pose_stops_at_a_joint_limit_and_names_it() {
    use prsviz::ui::session::MechanismSource;
    let mut app = PrsvizApp::detached(options());
    app.session_mut()
        .load_mechanism(MechanismSource::Preset("paper-built".into()))
        .unwrap();
    let z0 = app.session().home().z_m;
    app.session_mut()
        .move_to(prsviz_core::model::Pose::new(50f64.to_radians(), 0.0, z0));
    let s = app.session();
    let limit = s.limit().expect("the move stopped");
    assert_eq!(
        limit,
        "stopped at a limit of the machine: leg 2's spherical joint at its 30° cone"
    );
    let angles = s.view().limits.as_ref().expect("the joints' angles").angles;
    // At the edge: ball joint 2 at its cone, to the bisection's resolution.
    assert!((angles.spherical_deg[1] - 30.0).abs() < 1e-6, "{angles:?}");
    assert!(s.pose().alpha_rad > 20f64.to_radians() && s.pose().alpha_rad < 50f64.to_radians());
    assert!(s.view().warnings.is_empty(), "{:?}", s.view().warnings);
    // The paper's mechanism has no limits: the same move goes on to its singularity or edge.
    let mut paper = PrsvizApp::detached(options());
    paper
        .session_mut()
        .move_to(prsviz_core::model::Pose::new(30f64.to_radians(), 0.0, z0));
    assert_eq!(paper.pose().alpha_rad, 30f64.to_radians());
    assert!(paper.session().view().limits.is_none());
}

/// With a built machine's limits the joints' angles are in a fold of their own under the
/// readouts, closed at first, so that at 1024×640 the Design tab's first field stays in view
/// (in the readouts' table they pushed it below the fold); opened, it lists both joints and,
/// with `[shapes]`, the two parts that come closest.
#[test]
fn a_built_machines_joints_fold_keeps_the_tabs_in_view() {
    if skip() {
        return;
    }
    let o = ViewOptions {
        mechanism: Mechanism::preset("paper-built").unwrap(),
        mechanism_source: Some(prsviz::ui::session::MechanismSource::Preset(
            "paper-built".into(),
        )),
        ..options()
    };
    let mut h = app_harness_with(o, 1024.0, 640.0);
    assert!(
        h.query_by_label("spherical (°)").is_none(),
        "the fold starts closed"
    );
    h.get_by_label("Design").click();
    h.run_steps(2);
    let above_timeline = 640.0 - prsviz::ui::panels::playback::TIMELINE_HEIGHT;
    let field = h
        .get_all_by_label("R rails")
        .map(|n| n.rect())
        .min_by(|a, b| a.top().total_cmp(&b.top()))
        .expect("R rails");
    assert!(field.bottom() <= above_timeline, "R rails at {field:?}");
    // paper-built has [shapes] too: the fold says so, and shows the closest parts.
    h.get_by_label("Joints (°) and clearance").click();
    h.run_steps(2);
    assert!(h.query_by_label("spherical (°)").is_some());
    assert!(h.query_by_label("revolute (°)").is_some());
    assert!(
        h.query_by_label("clearance 3.90 mm, link 1 to the platform")
            .is_some()
    );
}
