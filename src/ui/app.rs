//! The eframe application: the [`Session`] the panels share, the panels, the layout, the keys,
//! and persistence of the one [`State`].

use eframe::egui::{self, Color32, Key};

use crate::model::{Mechanism, Pose};
use crate::render::IciColormap;
use crate::render::frames::{self, FrameStyle};
use crate::trajectory::TrajectoryFile;

use super::frame_history::FrameTimes;
use super::paint;
use super::panels::map::WorkspaceMap;
use super::panels::mechanism::MechanismPanel;
use super::panels::playback::{PlaybackAction, PlaybackPanel};
use super::panels::view_3d::View3d;
use super::panels::{plots, pose, readouts};
use super::session::Session;
use super::state::State;

/// What the window opens with.
pub struct ViewOptions {
    pub mechanism: Mechanism,
    pub trajectory: Option<TrajectoryFile>,
    /// Start playing the trajectory.
    pub play: bool,
    /// Close after this many seconds and print the frame rate (for measurements and tests).
    pub exit_after_secs: Option<f64>,
}

/// The interactive visualiser.
pub struct PrsvizApp {
    session: Session,
    colormap: IciColormap,
    mechanism_panel: MechanismPanel,
    playback: PlaybackPanel,
    view_3d: View3d,
    map: WorkspaceMap,
    exit_after_secs: Option<f64>,
    started: std::time::Instant,
    /// When each frame began, for the `--exit-after` report.
    frame_starts: Vec<std::time::Instant>,
}

impl PrsvizApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: ViewOptions) -> anyhow::Result<Self> {
        super::fonts::install_fonts(&cc.egui_ctx);
        let view_3d = View3d::new(cc.wgpu_render_state.as_ref());
        Ok(Self::build(options, view_3d, cc.storage))
    }

    /// The app without a window or renderer: its panel and state, for tests.
    pub fn detached(options: ViewOptions) -> Self {
        Self::build(options, View3d::detached(), None)
    }

    fn build(options: ViewOptions, view_3d: View3d, storage: Option<&dyn eframe::Storage>) -> Self {
        let state: State = storage
            .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
            .unwrap_or_default();
        let remembered = state.trajectory.clone();
        let mut app = Self {
            session: Session::new(options.mechanism, state),
            colormap: IciColormap::default(),
            mechanism_panel: MechanismPanel::default(),
            playback: PlaybackPanel::default(),
            view_3d,
            map: WorkspaceMap::default(),
            exit_after_secs: options.exit_after_secs,
            started: std::time::Instant::now(),
            frame_starts: Vec::new(),
        };
        match (options.trajectory, remembered) {
            (Some(t), _) => {
                let name = t.name.clone();
                app.session.set_trajectory(t, Some(name));
            }
            (None, Some(source)) => {
                app.session.load_trajectory(&source);
                app.playback.show_source(&source);
            }
            (None, None) => {}
        }
        app.session.set_playing(options.play);
        app.map.follow(&app.session);
        app
    }

    /// Whether the workspace map has been computed.
    pub fn map_ready(&self) -> bool {
        self.map.ready()
    }

    /// The colours (linear RGB) the links have in the 3D view now.
    pub fn link_colours(&self) -> Option<[[f32; 3]; 3]> {
        let view = self.session.view();
        let kin = view.kinematics.as_ref().ok()?;
        let coupling = view.analysis.map(|a| a.coupling);
        let style = FrameStyle {
            colormap: self.colormap,
            ..Default::default()
        };
        let (scene, _) =
            frames::compose_analysed(self.session.mechanism(), kin, coupling, None, &style);
        let colour = |i| {
            scene
                .parts
                .iter()
                .find(|p| p.role == crate::render::scene::Role::Link(i))
                .map(|p| p.colour.to_array())
        };
        Some([colour(0)?, colour(1)?, colour(2)?])
    }

    /// The ICI readouts of the three legs at the current pose (for tests).
    pub fn ici(&self) -> Option<[f64; 3]> {
        self.session.view().analysis.map(|a| a.coupling.ici)
    }

    /// The current pose (for tests).
    pub fn pose(&self) -> Pose {
        self.session.pose()
    }

    /// The control panel (public so tests can show it alone).
    pub fn panel(&mut self, ui: &mut egui::Ui) {
        self.panel_with(ui, None);
    }

    fn panel_with(&mut self, ui: &mut egui::Ui, frame: Option<&eframe::Frame>) {
        ui.heading("prsviz");
        ui.label("3-PRS kinematics, dynamics and inertia coupling (Ni & Tian 2021, corrected)");
        ui.separator();
        self.mechanism_panel.ui(ui, &mut self.session);
        ui.separator();
        pose::ui(ui, &mut self.session);
        ui.separator();
        readouts::ui(ui, &self.session, &self.colormap);
        ui.separator();
        let action = self.playback.ui(ui, &mut self.session);
        if action == Some(PlaybackAction::Screenshot) {
            self.screenshot(frame);
        }
        if !self.session.status.is_empty() {
            ui.separator();
            ui.label(&self.session.status);
        }
    }

    /// Writes the headless still of what the view shows, rendered on the window's device.
    fn screenshot(&mut self, frame: Option<&eframe::Frame>) {
        let Some(frame) = frame else {
            self.session.status = "screenshot failed: no window".into();
            return;
        };
        let stamp = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let path = std::path::PathBuf::from(format!("prsviz-screenshot-{stamp}.png"));
        self.session.status = match self
            .view_3d
            .screenshot(frame, &self.session, &self.colormap)
            .and_then(|f| frames::write_png(&f, &path))
        {
            Ok(()) => format!("screenshot written to {}", path.display()),
            Err(e) => format!("screenshot failed: {e:#}"),
        };
    }

    fn keys(&mut self, ctx: &egui::Context, frame: &eframe::Frame) {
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
        if space {
            let playing = self.session.is_playing();
            self.session.set_playing(!playing);
        }
        if left || right {
            self.session.step(if right { 1.0 } else { -1.0 });
        }
        if r {
            self.session.state.camera = crate::render::Camera::default();
        }
        if s {
            self.screenshot(Some(frame));
        }
    }

    /// The `--exit-after` measurement: closes the window when the time is up.
    fn measure(&mut self, ctx: &egui::Context) {
        let Some(limit) = self.exit_after_secs else {
            return;
        };
        self.frame_starts.push(std::time::Instant::now());
        if self.started.elapsed().as_secs_f64() >= limit {
            eprintln!(
                "{} ({})",
                FrameTimes::of(&self.frame_starts),
                if self.session.is_playing() {
                    "playing"
                } else {
                    "idle"
                }
            );
            self.exit_after_secs = None;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
    }
}

impl eframe::App for PrsvizApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.measure(&ctx);
        self.keys(&ctx, frame);
        let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
        if self.session.advance(dt) {
            ctx.request_repaint();
        }
        if self.map.computing() {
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
                egui::ScrollArea::vertical().show(ui, |ui| self.panel_with(ui, Some(frame)));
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
                        ui.vertical(|ui| self.map.ui(ui, &mut self.session, &self.colormap));
                    });
                    ui.separator();
                    let w = ui.available_width();
                    ui.allocate_ui(egui::vec2(w, h), |ui| plots::ui(ui, &mut self.session));
                });
            });
        ui.painter()
            .set(slot, paint::fill(plots.response.rect, panel_fill));
        egui::CentralPanel::no_frame().show(ui, |ui| {
            self.view_3d
                .ui(ui, frame, &mut self.session, &self.colormap)
        });
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.session.state);
    }
}
