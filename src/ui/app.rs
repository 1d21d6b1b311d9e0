//! The eframe application.

use std::sync::mpsc;

use eframe::egui::{self, Color32, Key, Sense, Vec2};
use eframe::egui_wgpu::wgpu;
use egui_plot::{Line, Plot, PlotPoints, VLine};
use serde::{Deserialize, Serialize};

use crate::export::ExportRecord;
use crate::model::mechanism::PRESETS;
use crate::model::{
    AnalysisOptions, Kinematics, Mechanism, Pose, StaticAnalysis, inverse_dynamics,
};
use crate::plot::LEG_COLOURS;
use crate::render::frames::{self, FrameStyle};
use crate::render::gpu::{Antialiasing, FrameTarget, Renderer, TARGET_FORMAT};
use crate::render::{Camera, Headless, IciColormap, Shading};
use crate::sweep::{self, Axis, TiltCell};
use crate::trajectory::{self, Trajectory, TrajectoryFile};

use super::paint::{self, WindowPipelines};

/// What the window opens with.
pub struct ViewOptions {
    pub mechanism: Mechanism,
    pub trajectory: Option<TrajectoryFile>,
    /// Start playing the trajectory.
    pub play: bool,
    /// Close after this many seconds and print the frame rate (for measurements and tests).
    pub exit_after_secs: Option<f64>,
}

/// What survives between runs (eframe's storage).
#[derive(Serialize, Deserialize)]
struct Persisted {
    alpha_deg: f64,
    beta_deg: f64,
    z_m: f64,
    azimuth_deg: f32,
    elevation_deg: f32,
    distance_m: Option<f32>,
    trajectory: Option<String>,
    speed: f64,
    looping: bool,
}

/// The workspace map's range: ±45° in α and β.
const MAP_HALF_DEG: f64 = 45.0;
const MAP_CELLS: usize = 121;

struct ViewTexture {
    size: (u32, u32),
    /// What the texture shows now; it is drawn again only when this changes.
    shows: Option<(Pose, Camera, u64)>,
    /// Kept alive while the window shows its view.
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    /// Binds the texture for [`paint::show_view`].
    bind_group: wgpu::BindGroup,
}

/// The interactive visualiser.
pub struct PrsvizApp {
    mech: Mechanism,
    mechanism_path: String,
    pose: Pose,
    /// Why the last slider move stopped where it did.
    limit: Option<String>,
    camera: Camera,
    traj: Option<TrajectoryFile>,
    traj_input: String,
    traj_rows: Vec<ExportRecord>,
    playing: bool,
    looping: bool,
    speed: f64,
    t_secs: f64,
    renderer: Option<Renderer>,
    /// The adapter is a CPU (lavapipe, llvmpipe): the view is drawn cheaper while playing.
    software_rasteriser: bool,
    view: Option<ViewTexture>,
    map: Option<egui::TextureHandle>,
    map_job: Option<mpsc::Receiver<Vec<TiltCell>>>,
    headless: Option<Headless>,
    status: String,
    colormap: IciColormap,
    exit_after_secs: Option<f64>,
    /// Counts mechanism changes, so the 3D view knows to redraw.
    mech_version: u64,
    started: std::time::Instant,
    /// When each frame began, for the `--exit-after` report.
    frame_starts: Vec<std::time::Instant>,
}

fn analysis(mech: &Mechanism, pose: Pose) -> Option<StaticAnalysis> {
    StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).ok()
}

impl PrsvizApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: ViewOptions) -> anyhow::Result<Self> {
        let renderer = cc.wgpu_render_state.as_ref().map(|rs| {
            WindowPipelines::install(rs);
            Renderer::new(&rs.device)
        });
        install_fonts(&cc.egui_ctx);
        let mut app = Self::build(options, renderer, cc.storage);
        app.software_rasteriser = cc
            .wgpu_render_state
            .as_ref()
            .is_some_and(|rs| rs.adapter.get_info().device_type == wgpu::DeviceType::Cpu);
        Ok(app)
    }

    /// The app without a window or renderer: its panel and state, for tests.
    pub fn detached(options: ViewOptions) -> Self {
        Self::build(options, None, None)
    }

    fn build(
        options: ViewOptions,
        renderer: Option<Renderer>,
        storage: Option<&dyn eframe::Storage>,
    ) -> Self {
        let home = Pose::new(0.0, 0.0, options.mechanism.geometry.home_z_m);
        let mut app = Self {
            mech: options.mechanism,
            mechanism_path: String::new(),
            pose: home,
            limit: None,
            camera: Camera::default(),
            traj: None,
            traj_input: String::new(),
            traj_rows: Vec::new(),
            playing: false,
            looping: true,
            speed: 1.0,
            t_secs: 0.0,
            renderer,
            software_rasteriser: false,
            view: None,
            map: None,
            map_job: None,
            headless: None,
            status: String::new(),
            colormap: IciColormap::default(),
            exit_after_secs: options.exit_after_secs,
            mech_version: 0,
            started: std::time::Instant::now(),
            frame_starts: Vec::new(),
        };
        if let Some(p) = storage.and_then(|s| eframe::get_value::<Persisted>(s, eframe::APP_KEY)) {
            app.camera.azimuth_deg = p.azimuth_deg;
            app.camera.elevation_deg = p.elevation_deg;
            app.camera.distance_m = p.distance_m;
            app.speed = p.speed;
            app.looping = p.looping;
            let pose = Pose::new(p.alpha_deg.to_radians(), p.beta_deg.to_radians(), p.z_m);
            if Kinematics::at(&app.mech, pose).is_ok() {
                app.pose = pose;
            }
            if options.trajectory.is_none()
                && let Some(name) = p.trajectory
            {
                app.load_trajectory(&name);
            }
        }
        if let Some(t) = options.trajectory {
            app.set_trajectory(t);
        }
        app.playing = options.play && app.traj.is_some();
        app.start_map();
        app
    }

    /// Whether the workspace map has been computed.
    pub fn map_ready(&self) -> bool {
        self.map.is_some()
    }

    /// The colours (linear RGB) the links have in the 3D view now.
    pub fn link_colours(&self) -> Option<[[f32; 3]; 3]> {
        let (scene, _) =
            frames::compose(&self.mech, self.pose, None, &FrameStyle::default()).ok()?;
        let colour = |i| {
            scene
                .parts
                .iter()
                .find(|p| p.role == crate::render::scene::Role::Link(i))
                .map(|p| p.colour.to_array())
        };
        Some([colour(0)?, colour(1)?, colour(2)?])
    }

    fn set_mechanism(&mut self, mech: Mechanism) {
        let z = mech.geometry.home_z_m;
        self.mech = mech;
        self.mech_version += 1;
        self.pose = Pose::new(0.0, 0.0, z);
        self.limit = None;
        if let Some(t) = self.traj.take() {
            self.set_trajectory(t);
        }
        self.start_map();
    }

    fn load_trajectory(&mut self, name: &str) {
        match trajectory::resolve(name) {
            Ok(t) => self.set_trajectory(t),
            Err(e) => self.status = format!("{e}"),
        }
    }

    /// Takes a trajectory after validating it against the mechanism.
    fn set_trajectory(&mut self, traj: TrajectoryFile) {
        let report = trajectory::check::check(&self.mech, &traj, &Default::default());
        if !report.is_usable() {
            self.status = report.first_error().map_or_else(
                || "trajectory not usable".into(),
                |i| format!("`{}`: {i}", traj.name()),
            );
            return;
        }
        let samples = traj.samples_hint().unwrap_or(301).clamp(2, 4001) as usize;
        self.traj_rows = traj
            .sample_times(samples)
            .iter()
            .filter_map(|&t| ExportRecord::at(&self.mech, &traj, t).ok())
            .collect();
        self.traj_input = traj.name().to_owned();
        self.status = format!("trajectory `{}`: {}", traj.name(), traj.description());
        self.t_secs = 0.0;
        self.traj = Some(traj);
        self.apply_time();
    }

    fn apply_time(&mut self) {
        if let Some(t) = &self.traj {
            self.pose = t.sample(self.t_secs).pose;
            self.limit = None;
        }
    }

    /// The ICI map over (α, β), computed on a worker thread; it does not depend on z.
    fn start_map(&mut self) {
        let mech = self.mech.clone();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let axis = Axis {
                start: -MAP_HALF_DEG.to_radians(),
                stop: MAP_HALF_DEG.to_radians(),
                count: MAP_CELLS,
            };
            let _ = tx.send(sweep::analyse_tilts(
                &mech,
                &axis,
                &axis,
                &AnalysisOptions::default(),
            ));
        });
        self.map = None;
        self.map_job = Some(rx);
    }

    fn poll_map(&mut self, ctx: &egui::Context) {
        let Some(rx) = &self.map_job else { return };
        let Ok(cells) = rx.try_recv() else { return };
        self.map_job = None;
        // Image rows run top to bottom: β from +45° down; columns α from −45°.
        let mut rgba = Vec::with_capacity(MAP_CELLS * MAP_CELLS * 4);
        for row in 0..MAP_CELLS {
            let j = MAP_CELLS - 1 - row;
            for i in 0..MAP_CELLS {
                let r = &cells[i * MAP_CELLS + j].result;
                let c = if r.reachable && r.regular {
                    self.colormap.srgb8(r.ici[0].max(r.ici[1]).max(r.ici[2]))
                } else {
                    [0xd5, 0xd7, 0xdb]
                };
                rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
            }
        }
        let image = egui::ColorImage::from_rgba_unmultiplied([MAP_CELLS, MAP_CELLS], &rgba);
        self.map = Some(ctx.load_texture("workspace-map", image, egui::TextureOptions::NEAREST));
    }

    /// Moves one coordinate; where the new pose is unreachable, stops at the edge (bisection
    /// between the last good value and the asked one) and says which leg limits it.
    fn move_to(&mut self, target: Pose) {
        match Kinematics::at(&self.mech, target) {
            Ok(_) => {
                self.pose = target;
                self.limit = None;
            }
            Err(e) => {
                let (mut good, mut bad) = (self.pose.to_vector(), target.to_vector());
                for _ in 0..40 {
                    let mid = (good + bad) * 0.5;
                    if Kinematics::at(&self.mech, Pose::from_vector(&mid)).is_ok() {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                self.pose = Pose::from_vector(&good);
                self.limit = Some(match e.first_leg() {
                    Some((leg, why)) => format!("stopped at the edge: leg {leg} limits it ({why})"),
                    None => format!("stopped at the edge: {e}"),
                });
            }
        }
    }

    fn screenshot(&mut self) {
        if self.headless.is_none() {
            match Headless::new() {
                Ok(h) => self.headless = Some(h),
                Err(e) => {
                    self.status = format!("screenshot failed: {e}");
                    return;
                }
            }
        }
        let Some(h) = self.headless.as_mut() else {
            return;
        };
        let style = FrameStyle {
            camera: self.camera,
            colormap: self.colormap,
            ..Default::default()
        };
        let t = self.traj.as_ref().map(|_| self.t_secs);
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let path = std::path::PathBuf::from(format!("prsviz-screenshot-{stamp}.png"));
        self.status = match frames::render_pose(h, &self.mech, self.pose, t, &style)
            .and_then(|f| frames::write_png(&f, &path))
        {
            Ok(()) => format!("screenshot written to {}", path.display()),
            Err(e) => format!("screenshot failed: {e:#}"),
        };
    }

    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, left, right, r, s) = ctx.input(|i| {
            (
                i.key_pressed(Key::Space),
                i.key_pressed(Key::ArrowLeft),
                i.key_pressed(Key::ArrowRight),
                i.key_pressed(Key::R),
                i.key_pressed(Key::S),
            )
        });
        if space && self.traj.is_some() {
            self.playing = !self.playing;
        }
        if let Some(t) = &self.traj {
            let step = t.duration_secs() / 100.0;
            if left || right {
                self.playing = false;
                let d = t.duration_secs();
                self.t_secs = (self.t_secs + if right { step } else { -step }).clamp(0.0, d);
                self.apply_time();
            }
        }
        if r {
            self.camera = Camera::default();
        }
        if s {
            self.screenshot();
        }
    }

    fn advance(&mut self, ctx: &egui::Context) {
        if !self.playing {
            return;
        }
        let Some(t) = &self.traj else { return };
        let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64 * self.speed;
        let d = t.duration_secs();
        self.t_secs += dt;
        if self.t_secs > d {
            if self.looping {
                self.t_secs %= d;
            } else {
                self.t_secs = d;
                self.playing = false;
            }
        }
        self.apply_time();
        ctx.request_repaint();
    }

    /// The control panel (public so tests can show it alone).
    pub fn panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("prsviz");
        ui.label("3-PRS kinematics, dynamics and inertia coupling (Ni & Tian 2021, corrected)");
        ui.separator();
        // Mechanism.
        ui.horizontal(|ui| {
            let mut chosen = None;
            egui::ComboBox::from_label("mechanism")
                .selected_text(self.mech.name.clone())
                .show_ui(ui, |ui| {
                    for (name, _) in PRESETS {
                        if ui
                            .selectable_label(self.mech.name == *name, *name)
                            .clicked()
                        {
                            chosen = Some(*name);
                        }
                    }
                });
            if let Some(name) = chosen
                && let Ok(m) = Mechanism::preset(name)
            {
                self.set_mechanism(m);
            }
        });
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.mechanism_path).hint_text("mechanism.toml"),
            );
            if ui.button("load").clicked() {
                match Mechanism::from_file(std::path::Path::new(&self.mechanism_path)) {
                    Ok(m) => self.set_mechanism(m),
                    Err(e) => self.status = e.to_string(),
                }
            }
        });
        ui.separator();
        // The pose: degrees on screen, radians inside.
        let playing = self.traj.is_some() && self.playing;
        ui.add_enabled_ui(!playing, |ui| {
            let mut a = self.pose.alpha_rad.to_degrees();
            let mut b = self.pose.beta_rad.to_degrees();
            let mut z = self.pose.z_m * 1e3;
            let z0 = self.mech.geometry.home_z_m * 1e3;
            let ra = ui.add(
                egui::Slider::new(&mut a, -60.0..=60.0)
                    .text("α (°)")
                    .max_decimals(3),
            );
            let rb = ui.add(
                egui::Slider::new(&mut b, -60.0..=60.0)
                    .text("β (°)")
                    .max_decimals(3),
            );
            let rz = ui.add(
                egui::Slider::new(&mut z, (z0 - 40.0)..=(z0 + 40.0))
                    .text("z (mm)")
                    .max_decimals(3),
            );
            if ra.changed() || rb.changed() || rz.changed() {
                self.move_to(Pose::new(a.to_radians(), b.to_radians(), z * 1e-3));
            }
            if ui.button("home pose").clicked() {
                self.move_to(Pose::new(0.0, 0.0, self.mech.geometry.home_z_m));
            }
        });
        if let Some(l) = &self.limit {
            ui.colored_label(Color32::from_rgb(0xc0, 0x2b, 0x1e), l);
        }
        ui.horizontal(|ui| {
            ui.label("view");
            // (azimuth, elevation): the default three-quarter view, leg 1 in front, from the
            // side, from above.
            for (name, az, el) in [
                ("reset (R)", 75.0, 24.0),
                ("front", 90.0, 8.0),
                ("side", 0.0, 8.0),
                ("top", 90.0, 89.0),
            ] {
                if ui.button(name).clicked() {
                    self.camera = Camera {
                        azimuth_deg: az,
                        elevation_deg: el,
                        ..Camera::default()
                    };
                }
            }
        });
        ui.separator();
        self.readouts(ui);
        ui.separator();
        self.trajectory_controls(ui);
        if !self.status.is_empty() {
            ui.separator();
            ui.label(&self.status);
        }
    }

    fn readouts(&mut self, ui: &mut egui::Ui) {
        let Some(a) = analysis(&self.mech, self.pose) else {
            ui.label("J is singular at this pose");
            return;
        };
        let k = &a.kinematics;
        let c = &a.coupling;
        let dynamic = match (&self.traj, self.playing) {
            (Some(t), true) => {
                let s = t.sample(self.t_secs);
                inverse_dynamics(&self.mech, s.pose, &s.q_dot, &s.q_ddot, None)
                    .ok()
                    .map(|d| d.forces_n)
            }
            _ => None,
        };
        ui.label(format!(
            "x = {:.4} mm   y = {:.4} mm   γ = {:.4}°",
            k.platform.x_m * 1e3 + 0.0,
            k.platform.y_m * 1e3 + 0.0,
            k.platform.gamma_rad.to_degrees() + 0.0
        ));
        ui.label(format!("det J = {:.6e} m²", c.det_j));
        egui::Grid::new("legs").striped(true).show(ui, |ui| {
            ui.label("");
            for i in 0..3 {
                ui.colored_label(leg_colour(i), format!("leg {}", i + 1));
            }
            ui.end_row();
            let row = |ui: &mut egui::Ui, name: &str, v: [f64; 3], digits: usize| {
                ui.label(name);
                for x in v {
                    ui.monospace(format!("{x:.digits$}"));
                }
                ui.end_row();
            };
            row(ui, "h (mm)", k.legs.map(|l| l.slider_height_m * 1e3), 3);
            row(ui, "ICI", c.ici, 4);
            row(ui, "M_i (kg)", c.dominance_kg, 5);
            let tau = a.joint_gravity;
            row(ui, "τ static (N)", [tau.x, tau.y, tau.z], 4);
            if let Some(d) = dynamic {
                row(ui, "τ dynamic (N)", [d.x, d.y, d.z], 4);
            }
        });
        ui.label("M_g = J⁻ᵀ M J⁻¹ (kg)");
        egui::Grid::new("mg").show(ui, |ui| {
            for i in 0..3 {
                for j in 0..3 {
                    ui.monospace(format!("{:+.5}", a.joint_mass[(i, j)]));
                }
                ui.end_row();
            }
        });
        let warn = Color32::from_rgb(0xc0, 0x2b, 0x1e);
        if c.near_singular {
            ui.colored_label(warn, "⚠ J is near-singular: the ICI is not meaningful here");
        }
        for i in 0..3 {
            if c.dominance_fails(i) {
                ui.colored_label(
                    warn,
                    format!(
                        "⚠ M{} ≤ 0: M_g is not diagonally dominant, ICI{} is not meaningful",
                        i + 1,
                        i + 1
                    ),
                );
            }
        }
        ui.label("Link and slider colours: each leg's ICI on the viridis scale (0 to 0.6).");
    }

    fn trajectory_controls(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let current = self
                .traj
                .as_ref()
                .map_or("none".to_owned(), |t| t.name().to_owned());
            let mut chosen = None;
            egui::ComboBox::from_label("trajectory")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for b in trajectory::builtins() {
                        if ui
                            .selectable_label(false, &b.name)
                            .on_hover_text(&b.description)
                            .clicked()
                        {
                            chosen = Some(b.name.clone());
                        }
                    }
                });
            if let Some(name) = chosen {
                self.load_trajectory(&name);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.traj_input).hint_text("trajectory.toml"));
            if ui.button("load").clicked() {
                let name = self.traj_input.clone();
                self.load_trajectory(&name);
            }
        });
        let Some(d) = self.traj.as_ref().map(|t| t.duration_secs()) else {
            return;
        };
        ui.horizontal(|ui| {
            if ui
                .button(if self.playing { "pause" } else { "▶ play" })
                .clicked()
            {
                self.playing = !self.playing;
            }
            ui.checkbox(&mut self.looping, "loop");
            ui.add(
                egui::Slider::new(&mut self.speed, 0.1..=4.0)
                    .text("speed")
                    .logarithmic(true),
            );
        });
        let mut t = self.t_secs;
        if ui
            .add(egui::Slider::new(&mut t, 0.0..=d).text("t (s)"))
            .changed()
        {
            self.playing = false;
            self.t_secs = t;
            self.apply_time();
        }
        ui.horizontal(|ui| {
            if ui.button("screenshot (S)").clicked() {
                self.screenshot();
            }
            ui.label("space: play/pause · ←/→: scrub · R: reset view");
        });
    }

    fn map_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.poll_map(&ctx);
        ui.label(format!("largest ICI, α, β ∈ ±{MAP_HALF_DEG}°"));
        let Some(tex) = &self.map else {
            ui.label("computing…");
            return;
        };
        let side = ui
            .available_height()
            .min(ui.available_width())
            .clamp(80.0, 240.0);
        let response = ui
            .add(
                egui::Image::new(egui::load::SizedTexture::new(tex.id(), Vec2::splat(side)))
                    .sense(Sense::click()),
            )
            .on_hover_text("Click to move the platform to that tilt");
        let rect = response.rect;
        let to_screen = |a: f64, b: f64| {
            egui::pos2(
                rect.left() + ((a + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.width(),
                rect.bottom() - ((b + MAP_HALF_DEG) / (2.0 * MAP_HALF_DEG)) as f32 * rect.height(),
            )
        };
        let here = to_screen(
            self.pose.alpha_rad.to_degrees(),
            self.pose.beta_rad.to_degrees(),
        );
        ui.painter()
            .circle_stroke(here, 5.0, egui::Stroke::new(2.0, Color32::WHITE));
        ui.painter()
            .circle_stroke(here, 7.0, egui::Stroke::new(1.5, Color32::BLACK));
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
            && !(self.traj.is_some() && self.playing)
        {
            let a = -MAP_HALF_DEG
                + (p.x - rect.left()) as f64 / rect.width() as f64 * 2.0 * MAP_HALF_DEG;
            let b = -MAP_HALF_DEG
                + (rect.bottom() - p.y) as f64 / rect.height() as f64 * 2.0 * MAP_HALF_DEG;
            self.move_to(Pose::new(a.to_radians(), b.to_radians(), self.pose.z_m));
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        if self.traj_rows.is_empty() {
            ui.label("Pick a trajectory to see ICI, forces and slider heights over time.");
            return;
        }
        // At most ~240 points a line: the curves are smooth, and every segment is triangles that
        // a software rasteriser (lavapipe) pays for each frame.
        let stride = self.traj_rows.len().div_ceil(240).max(1);
        let rows: Vec<&ExportRecord> = self
            .traj_rows
            .iter()
            .step_by(stride)
            .chain(self.traj_rows.last())
            .collect();
        let width = (ui.available_width() / 3.0 - 8.0).max(100.0);
        let height = ui.available_height().max(80.0);
        let mut jump = None;
        ui.horizontal(|ui| {
            let series: [(&str, LegValues); 3] = [
                ("ICI", |r| [r.ici1, r.ici2, r.ici3]),
                ("τ (N)", |r| [r.tau1, r.tau2, r.tau3]),
                ("h (mm)", |r| [r.h1 * 1e3, r.h2 * 1e3, r.h3 * 1e3]),
            ];
            for (label, f) in series {
                let response = Plot::new(label)
                    .width(width)
                    .height(height)
                    .y_axis_label(label)
                    .x_axis_label("t (s)")
                    .allow_drag(false)
                    .allow_zoom(false)
                    .allow_scroll(false)
                    .show_background(false)
                    .show(ui, |p| {
                        for i in 0..3 {
                            let pts: PlotPoints<'_> = rows.iter().map(|r| [r.t, f(r)[i]]).collect();
                            p.line(
                                Line::new(format!("leg {}", i + 1), pts)
                                    .color(leg_colour(i))
                                    .width(2.0),
                            );
                        }
                        p.vline(VLine::new("t", self.t_secs).color(Color32::from_gray(190)));
                        p.pointer_coordinate()
                    });
                if response.response.clicked()
                    && let Some(pt) = response.inner
                {
                    jump = Some(pt.x);
                }
            }
        });
        if let (Some(t), Some(traj)) = (jump, &self.traj) {
            self.t_secs = t.clamp(0.0, traj.duration_secs());
            self.playing = false;
            self.apply_time();
        }
    }

    fn view_3d(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let size = ui.available_size();
        // On a software rasteriser, while a trajectory plays, the view renders at half
        // resolution (a quarter of the pixels; the blit scales it up) without multisampling, so
        // the frame rate keeps up. The still frame is sharp and antialiased again the moment
        // playback stops. A GPU draws every frame whole.
        let (scale, antialiasing) =
            if self.software_rasteriser && self.playing && self.traj.is_some() {
                (0.5, Antialiasing::Off)
            } else {
                (1.0, Antialiasing::Msaa4)
            };
        let ppp = ui.ctx().pixels_per_point() * scale;
        let px = (
            (size.x * ppp).max(16.0) as u32,
            (size.y * ppp).max(16.0) as u32,
        );
        let (Some(rs), Some(renderer)) = (frame.wgpu_render_state(), self.renderer.as_mut()) else {
            ui.label("No wgpu render state: the 3D view needs the wgpu renderer.");
            return;
        };
        if self.view.as_ref().is_none_or(|v| v.size != px) {
            let texture = rs.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("3d view"),
                size: wgpu::Extent3d {
                    width: px.0,
                    height: px.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: TARGET_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let bind_group = {
                let egui_renderer = rs.renderer.read();
                let Some(pipelines) = egui_renderer.callback_resources.get::<WindowPipelines>()
                else {
                    ui.label("The window's pipelines are missing.");
                    return;
                };
                pipelines.bind_view(&rs.device, &view)
            };
            self.view = Some(ViewTexture {
                size: px,
                shows: None,
                _texture: texture,
                view,
                bind_group,
            });
        }
        let Some(view) = &mut self.view else { return };
        let style = FrameStyle {
            width: px.0,
            height: px.1,
            camera: self.camera,
            colormap: self.colormap,
            ..Default::default()
        };
        let Ok((scene, info)) = frames::compose(&self.mech, self.pose, None, &style) else {
            ui.label("the pose is unreachable");
            return;
        };
        let shows = Some((self.pose, self.camera, self.mech_version));
        if view.shows != shows {
            renderer.render(
                &rs.device,
                &rs.queue,
                &FrameTarget {
                    view: &view.view,
                    width: px.0,
                    height: px.1,
                    antialiasing,
                },
                &scene,
                &self.camera,
                Shading::Lit,
            );
            view.shows = shows;
        }
        let (rect, response) = ui.allocate_exact_size(size, Sense::click_and_drag());
        ui.painter()
            .add(paint::show_view(rect, view.bind_group.clone()));
        // Orbit with the left button; pan with the middle button or shift + left; zoom with the
        // wheel or the right button.
        let shift = ui.input(|i| i.modifiers.shift);
        let panning = response.dragged_by(egui::PointerButton::Middle)
            || (shift && response.dragged_by(egui::PointerButton::Primary));
        if panning {
            let d = response.drag_delta();
            let distance = self.camera.distance(&scene);
            let az = self.camera.azimuth_deg.to_radians();
            let el = self.camera.elevation_deg.to_radians();
            // Screen right and up in the world, at the target.
            let right = glam::Vec3::new(-az.sin(), az.cos(), 0.0);
            let up = glam::Vec3::new(-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos());
            let per_px = distance * (0.5 * self.camera.fov_y_deg.to_radians()).tan() * 2.0
                / response.rect.height().max(1.0);
            let target = self.camera.target_m.unwrap_or(scene.focus);
            self.camera.target_m = Some(target - right * d.x * per_px + up * d.y * per_px);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.camera.azimuth_deg -= d.x * 0.4;
            self.camera.elevation_deg = (self.camera.elevation_deg + d.y * 0.3).clamp(-5.0, 89.0);
        }
        let scroll = ui.input(|i| i.smooth_scroll_delta.y)
            + if response.dragged_by(egui::PointerButton::Secondary) {
                -response.drag_delta().y
            } else {
                0.0
            };
        if response.hovered() && scroll != 0.0 {
            let d = self.camera.distance(&scene) * (-scroll * 0.002).exp();
            self.camera.distance_m = Some(d.clamp(0.05, 5.0));
        }
        // The colour bar and the warnings over the view, drawn by egui.
        let painter = ui.painter_at(response.rect);
        let bar = egui::Rect::from_min_size(
            response.rect.right_top() + egui::vec2(-56.0, 40.0),
            egui::vec2(16.0, (response.rect.height() * 0.5).max(60.0)),
        );
        let steps = 64;
        for k in 0..steps {
            let u = 1.0 - k as f64 / (steps - 1) as f64;
            let ici = self.colormap.min + u * (self.colormap.max - self.colormap.min);
            let [r, g, b] = self.colormap.srgb8(ici);
            let y0 = bar.top() + bar.height() * k as f32 / steps as f32;
            painter.rect_filled(
                egui::Rect::from_min_max(
                    egui::pos2(bar.left(), y0),
                    egui::pos2(bar.right(), y0 + bar.height() / steps as f32 + 0.5),
                ),
                0.0,
                Color32::from_rgb(r, g, b),
            );
        }
        painter.text(
            bar.center_top() - egui::vec2(0.0, 6.0),
            egui::Align2::CENTER_BOTTOM,
            "ICI",
            egui::FontId::proportional(14.0),
            Color32::from_gray(40),
        );
        for v in [0.0, 0.2, 0.4, 0.6] {
            let y = bar.bottom() - (self.colormap.unit(v) as f32) * bar.height();
            painter.text(
                egui::pos2(bar.right() + 4.0, y),
                egui::Align2::LEFT_CENTER,
                format!("{v:.1}"),
                egui::FontId::proportional(12.0),
                Color32::from_gray(60),
            );
        }
        if let Some((ici, _)) = info.coupling {
            for (i, v) in ici.iter().enumerate() {
                let y = bar.bottom() - (self.colormap.unit(*v) as f32) * bar.height();
                painter.text(
                    egui::pos2(bar.left() - 4.0, y),
                    egui::Align2::RIGHT_CENTER,
                    format!("{} ▶", i + 1),
                    egui::FontId::proportional(12.0),
                    leg_colour(i),
                );
            }
        }
        let mut y = response.rect.bottom() - 12.0;
        for w in info.warnings.iter().rev() {
            painter.text(
                egui::pos2(response.rect.left() + 12.0, y),
                egui::Align2::LEFT_BOTTOM,
                format!("⚠ {w}"),
                egui::FontId::proportional(15.0),
                Color32::from_rgb(0xc0, 0x2b, 0x1e),
            );
            y -= 20.0;
        }
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(250));
    }

    /// The ICI readouts of the three legs at the current pose (for tests).
    pub fn ici(&self) -> Option<[f64; 3]> {
        analysis(&self.mech, self.pose).map(|a| a.coupling.ici)
    }

    /// The current pose (for tests).
    pub fn pose(&self) -> Pose {
        self.pose
    }
}

/// Adds DejaVu Sans behind egui's fonts, for the symbols they lack (▶ ⏸ ← → ⁻ᵀ ∈ ⚠).
pub fn install_fonts(ctx: &egui::Context) {
    let mut fonts = egui::FontDefinitions::default();
    fonts.font_data.insert(
        "dejavu".into(),
        std::sync::Arc::new(egui::FontData::from_static(
            crate::render::overlay::FONT_TTF,
        )),
    );
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts
            .families
            .entry(family)
            .or_default()
            .push("dejavu".into());
    }
    ctx.set_fonts(fonts);
}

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

impl std::fmt::Display for FrameTimes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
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

/// One value per leg from a trajectory row.
type LegValues = fn(&ExportRecord) -> [f64; 3];

fn leg_colour(i: usize) -> Color32 {
    let c = LEG_COLOURS[i];
    Color32::from_rgb(c.0, c.1, c.2)
}

impl eframe::App for PrsvizApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if let Some(limit) = self.exit_after_secs {
            self.frame_starts.push(std::time::Instant::now());
            let elapsed = self.started.elapsed().as_secs_f64();
            if elapsed >= limit {
                eprintln!(
                    "{} ({})",
                    FrameTimes::of(&self.frame_starts),
                    if self.playing { "playing" } else { "idle" }
                );
                self.exit_after_secs = None;
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ctx.request_repaint();
        }
        self.keys(&ctx);
        self.advance(&ctx);
        if self.map_job.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        // The panels' backgrounds are painted by `paint::fill` (fast on a software rasteriser)
        // into slots taken before each panel draws, once its rectangle is known.
        let panel_fill = ui.visuals().panel_fill;
        let frame_without_fill = egui::Frame::side_top_panel(ui.style()).fill(Color32::TRANSPARENT);
        let slot = ui.painter().add(egui::Shape::Noop);
        let controls = egui::Panel::left("controls")
            .default_size(360.0)
            .resizable(true)
            .frame(frame_without_fill)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.panel(ui));
            });
        ui.painter()
            .set(slot, paint::fill(controls.response.rect, panel_fill));
        let slot = ui.painter().add(egui::Shape::Noop);
        let plots = egui::Panel::bottom("plots")
            .frame(frame_without_fill)
            .default_size(240.0)
            .min_size(200.0)
            .resizable(true)
            .show(ui, |ui| {
                // The map takes a square at the left; the plots share the rest.
                let h = ui.available_height();
                ui.horizontal_top(|ui| {
                    ui.allocate_ui(egui::vec2(h - 20.0, h), |ui| {
                        ui.vertical(|ui| self.map_ui(ui));
                    });
                    ui.separator();
                    let w = ui.available_width();
                    ui.allocate_ui(egui::vec2(w, h), |ui| self.plots(ui));
                });
            });
        ui.painter()
            .set(slot, paint::fill(plots.response.rect, panel_fill));
        egui::CentralPanel::no_frame().show(ui, |ui| self.view_3d(ui, frame));
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(
            storage,
            eframe::APP_KEY,
            &Persisted {
                alpha_deg: self.pose.alpha_rad.to_degrees(),
                beta_deg: self.pose.beta_rad.to_degrees(),
                z_m: self.pose.z_m,
                azimuth_deg: self.camera.azimuth_deg,
                elevation_deg: self.camera.elevation_deg,
                distance_m: self.camera.distance_m,
                trajectory: self.traj.as_ref().map(|t| t.name().to_owned()),
                speed: self.speed,
                looping: self.looping,
            },
        );
    }
}
