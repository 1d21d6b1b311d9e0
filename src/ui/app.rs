//! The eframe application: the [`Session`] the panels share, the panels, the layout, the keys,
//! and persistence of the one [`State`]: the app owns the window's [`Settings`], the session
//! its facts, and each panel that has settings its own; `save` joins them.

use eframe::egui::{self, Color32, Key};

use prsviz_core::model::{Mechanism, Pose};
use prsviz_core::trajectory::TrajectoryFile;
use prsviz_render::IciColormap;
use prsviz_render::frames::{self, FrameStyle};

use super::context::{Action, Panel, PanelContext};
use super::format::field_number;
use super::frame_history::FrameTimes;
use super::paint;
use super::panels::compare::ComparePanel;
use super::panels::design::DesignPanel;
use super::panels::help;
use super::panels::map::WorkspaceMap;
use super::panels::mechanism::MechanismPanel;
use super::panels::playback::PlaybackPanel;
use super::panels::playback::{TIMELINE_HEIGHT, TimelinePanel};
use super::panels::plots::PlotsPanel;
use super::panels::pose::PosePanel;
use super::panels::readouts::{JointMassPanel, JointsPanel, ReadoutsPanel};
use super::panels::simulate::SimulatePanel;
use super::panels::view::ViewPanel;
use super::panels::view_3d::View3d;
use super::session::MechanismSource;
use super::session::Session;
use super::state::{InspectorTab, PanelMemory, Settings, State, Theme};
use super::workbench::{self, Pane};

/// The control panel's width: fixed, so nothing in it moves when values change.
pub const PANEL_WIDTH: f32 = 344.0;

/// What the window opens with.
pub struct ViewOptions {
    pub mechanism: Mechanism,
    /// Where `mechanism` came from when the command line named one (`--preset`,
    /// `--mechanism`); `None` opens the one remembered from the last run, or the default.
    pub mechanism_source: Option<MechanismSource>,
    pub trajectory: Option<TrajectoryFile>,
    /// What `trajectory` was loaded from (a built-in's name or a file's absolute path), to
    /// load it again; `None`: its name.
    pub trajectory_source: Option<String>,
    /// Start playing the trajectory.
    pub play: bool,
    /// Close after this many seconds and print the frame rate (for measurements and tests).
    pub exit_after_secs: Option<f64>,
    /// A measured run replayed before the window opens (`view --replay`), and its file.
    pub run: Option<(crate::ui::measured::LoadedRun, String)>,
}

/// The span at the end of a `--exit-after` run whose frames are counted apart (the report's
/// last figure): an idle window draws none there once its start-up is over.
const QUIET_SECS: f64 = 5.0;

/// What a picture's writer tells: the notification, or the refusal.
type Told = Result<String, String>;
type Sender<T> = std::sync::mpsc::Sender<T>;

/// The interactive visualiser.
pub struct PrsvizApp {
    session: Session,
    colormap: IciColormap,
    design: DesignPanel,
    compare: ComparePanel,
    mechanism_panel: MechanismPanel,
    playback: PlaybackPanel,
    simulate: SimulatePanel,
    view_panel: ViewPanel,
    view_3d: View3d,
    map: WorkspaceMap,
    exit_after_secs: Option<f64>,
    started: std::time::Instant,
    /// When each frame began, for the `--exit-after` report.
    frame_starts: Vec<std::time::Instant>,
    help_open: bool,
    /// The theme last given to egui.
    applied_theme: Option<Theme>,
    /// Whether shapes are drawn with their anti-aliasing fringe (set only when it changes).
    applied_feathering: Option<bool>,
    /// Wakes the window when a worker has sent something (every worker has a clone).
    waker: super::workers::Waker,
    /// How the window shows the model: camera, theme, layout, the inspector's tab, … .
    settings: Settings,
    /// What the panels asked this frame, applied after it.
    actions: Vec<Action>,
    /// Whether the window has been fitted to its screen (once, on the first frame that knows
    /// the screen's size).
    fitted: bool,
    /// Whether M_g's section has been opened for a tall inspector (once: after that it is the
    /// user's to open and close).
    tall_opened: bool,
    /// Messages from the threads that write window pictures.
    saved: (Sender<Told>, std::sync::mpsc::Receiver<Told>),
}

impl PrsvizApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: ViewOptions) -> anyhow::Result<Self> {
        super::fonts::install_fonts(&cc.egui_ctx);
        let view_3d = View3d::new(cc.wgpu_render_state.as_ref());
        let waker = super::workers::Waker::new(Some(cc.egui_ctx.clone()));
        Ok(Self::build(options, view_3d, cc.storage, waker))
    }

    /// The app without a window or renderer: its panel and state, for tests.
    pub fn detached(options: ViewOptions) -> Self {
        Self::build(options, View3d::new(None), None, Default::default())
    }

    /// As [`PrsvizApp::detached`], starting from what `storage` remembers (tests of
    /// persistence).
    pub fn detached_from(options: ViewOptions, storage: &dyn eframe::Storage) -> Self {
        Self::build(
            options,
            View3d::new(None),
            Some(storage),
            Default::default(),
        )
    }

    /// Where the 3D view's warnings begin and where the notification over the view ends, as
    /// last drawn (for tests).
    pub fn overlay(&self) -> (Option<f32>, f32) {
        let top = self.view_3d.warnings_top();
        (top, top.map_or(f32::NAN, |t| t - 8.0))
    }

    /// Where the workspace map's square is on screen (for tests).
    pub fn map_square(&self) -> Option<egui::Rect> {
        self.map.square()
    }

    /// Whether the workspace map is being computed, and whether one is shown (for tests).
    pub fn map_status(&self) -> (bool, bool) {
        (self.map.computing(), self.map.ready())
    }

    /// Whether the window draws on a CPU adapter, where playback draws cheaper (for tests).
    pub fn software_rasteriser(&self) -> bool {
        self.view_3d.software_rasteriser()
    }

    /// The mechanism version of the map on screen (for tests).
    pub fn map_version(&self) -> Option<u64> {
        self.map.shown_version()
    }

    /// The A/B window's state (for tests).
    pub fn compare(&self) -> &ComparePanel {
        &self.compare
    }

    /// The A/B window's state and the live model, to act on (for tests).
    pub fn compare_mut(&mut self) -> (&mut ComparePanel, &mut Session) {
        (&mut self.compare, &mut self.session)
    }

    /// The live model (for tests).
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The simulate panel (tests read it).
    pub fn simulate(&self) -> &SimulatePanel {
        &self.simulate
    }

    /// The simulate panel, to act on as its controls do (for tests).
    pub fn simulate_mut(&mut self) -> &mut SimulatePanel {
        &mut self.simulate
    }

    /// The trajectory panel and the live model, to act on as its field does (for tests).
    pub fn playback_mut(&mut self) -> (&mut PlaybackPanel, &mut Session) {
        (&mut self.playback, &mut self.session)
    }

    /// Whether a measured run is being replayed for the window (for tests).
    pub fn playback_replaying(&self) -> bool {
        self.playback.replaying()
    }

    /// The live model, to act on (for tests).
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    /// What the workspace map colours its cells by.
    pub fn map_quantity(&self) -> super::state::MapQuantity {
        self.map.quantity()
    }

    /// How the window shows the model (camera, theme, layout, …).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The window's settings, to change as its controls do (for tests).
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// What the window would remember if it saved now (for tests of persistence).
    pub fn remembered(&self) -> State {
        State::join(
            self.session.memory(),
            self.settings.clone(),
            PanelMemory {
                simulate: self.simulate.settings().clone(),
                map_quantity: self.map.quantity(),
                designs_csv: self.compare.designs_csv().map(str::to_owned),
            },
        )
    }

    fn build(
        options: ViewOptions,
        view_3d: View3d,
        storage: Option<&dyn eframe::Storage>,
        waker: super::workers::Waker,
    ) -> Self {
        // What the last run remembered; state that no longer parses is replaced by the
        // defaults, and the log says so (the next save overwrites it).
        let remembered_text = storage.and_then(|s| s.get_string(eframe::APP_KEY));
        let restored = remembered_text
            .as_ref()
            .map(|_| storage.and_then(|s| eframe::get_value::<State>(s, eframe::APP_KEY)));
        let unreadable = matches!(restored, Some(None));
        let (memory, settings, panels) = restored.flatten().unwrap_or_default().split();
        let remembered = memory.trajectory.clone();
        let remembered_mechanism = memory.mechanism.clone();
        let mut app = Self {
            session: Session::new(options.mechanism, memory),
            colormap: IciColormap::default(),
            mechanism_panel: MechanismPanel::default(),
            design: DesignPanel::default(),
            compare: ComparePanel::new(waker.clone(), panels.designs_csv),
            playback: PlaybackPanel::new(waker.clone()),
            simulate: SimulatePanel::new(waker.clone(), panels.simulate),
            view_panel: ViewPanel::default(),
            view_3d,
            map: WorkspaceMap::new(waker.clone(), panels.map_quantity),
            exit_after_secs: options.exit_after_secs,
            started: std::time::Instant::now(),
            frame_starts: Vec::new(),
            help_open: false,
            applied_theme: None,
            applied_feathering: None,
            saved: std::sync::mpsc::channel(),
            waker,
            settings,
            actions: Vec::new(),
            fitted: false,
            tall_opened: false,
        };
        if unreadable {
            app.session.warn(
                "the window's remembered settings could not be read (an older or damaged \
                 file): the defaults are used, and the next save replaces them",
            );
        }
        // The command line's mechanism wins; else the one of the last run, by its path.
        match (options.mechanism_source, remembered_mechanism) {
            (Some(source), _) => {
                if let MechanismSource::File(path) = &source {
                    app.mechanism_panel.show_path(path);
                }
                let mech = app.session.mechanism().clone();
                app.session.set_mechanism(mech, Some(source));
            }
            (None, Some(source)) => {
                if let MechanismSource::File(path) = &source {
                    app.mechanism_panel.show_path(path);
                }
                let outcome = app.session.load_mechanism(source);
                app.mechanism_panel.loaded(
                    &mut app.session,
                    outcome.map_err(|e| format!("the mechanism of the last run did not load: {e}")),
                );
            }
            (None, None) => {}
        }
        // A run on the command line replaces the remembered trajectory (as a trajectory does).
        let remembered = remembered.filter(|_| options.run.is_none());
        match (options.trajectory, remembered) {
            (Some(t), _) => {
                let source = options.trajectory_source.unwrap_or_else(|| t.name.clone());
                let outcome = app.session.set_trajectory(t, Some(source.clone()));
                app.playback.loaded(&mut app.session, &source, outcome);
            }
            (None, Some(source)) if crate::ui::measured::is_run(&source) => {
                app.playback.load(&mut app.session, source);
            }
            (None, Some(source)) => {
                let outcome = app.session.load_trajectory(&source);
                app.playback.loaded(&mut app.session, &source, outcome);
            }
            (None, None) => {}
        }
        if let Some((run, source)) = options.run {
            let outcome = app.session.set_run(run, source.clone());
            app.playback.loaded(&mut app.session, &source, outcome);
        }
        app.session.set_playing(options.play);
        app.map.follow(&app.session);
        app
    }

    /// What wakes the window when a worker has sent something: tests block on it between
    /// frames ([`super::workers::Waker::wait_past`]) instead of counting frames.
    pub fn waker(&self) -> &super::workers::Waker {
        &self.waker
    }

    /// The computations in flight on worker threads, by name (for tests, and what a test
    /// that waited too long says).
    pub fn computing(&self) -> Vec<&'static str> {
        let [a, b] = self.compare.computing();
        [
            (self.map.computing(), "the workspace map"),
            (self.map.computing_crosstalk(), "the crosstalk map"),
            (a, "design A's map"),
            (b, "design B's map"),
            (self.playback.replaying(), "the replay of a measured run"),
            (self.simulate.running(), "the simulation"),
        ]
        .into_iter()
        .filter_map(|(busy, name)| busy.then_some(name))
        .collect()
    }

    /// Whether the workspace map has been computed.
    pub fn map_ready(&self) -> bool {
        self.map.ready()
    }

    /// Whether the workspace map's crosstalk of the session's mechanism and gains is held.
    pub fn map_crosstalk_ready(&self) -> bool {
        self.map
            .crosstalk_ready(&self.session, &self.simulate.gains())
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
                .find(|p| p.role == prsviz_render::scene::Role::Link(i))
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

    /// The control panel (public so tests can show it alone), and what it asked.
    pub fn panel(&mut self, ui: &mut egui::Ui) {
        self.panel_with(ui, None);
        self.apply_actions(ui.ctx(), None);
    }

    /// The inspector: the pose on top, always in view; below it, in a scrolling column, the
    /// trajectory's source, simulate mode's controls, the readouts, the mechanism, the design
    /// and the view. Play, pause and time are in the timeline at the bottom of the window.
    fn panel_with(&mut self, ui: &mut egui::Ui, frame: Option<&eframe::Frame>) {
        let gains = self.simulate.gains();
        let Self {
            session,
            settings,
            colormap,
            actions,
            playback,
            mechanism_panel,
            design,
            simulate,
            view_panel,
            tall_opened,
            ..
        } = self;
        let mut cx = PanelContext::new(session, settings, colormap, gains, frame, actions);
        // Always in view: the pose and what it gives (the playback is the timeline's). The
        // rest is one tab at a time, so that at 1024×640 every control is a click away and
        // never below the fold.
        section(ui, "Pose", true, |ui| PosePanel.ui(ui, &mut cx));
        section(ui, "Readouts", true, |ui| ReadoutsPanel.ui(ui, &mut cx));
        // A built machine's joints, in their own fold (only with limits): closed, so that at
        // 1024×640 the tabs stay where they are; opened once on a tall inspector, as M_g.
        let tall = ui.available_height() >= 450.0 && !*tall_opened;
        if let Some(limits) = &cx.session.view().limits {
            let title = if limits.clearance.is_some() {
                "Joints (°) and clearance"
            } else {
                "Joints (°)"
            };
            egui::CollapsingHeader::new(egui::RichText::new(title).strong())
                .id_salt("joints")
                .default_open(false)
                .open(tall.then_some(true))
                .show(ui, |ui| JointsPanel.ui(ui, &mut cx));
        }
        // A tall inspector (a 1080-pixel screen) has room for M_g as well: it opens once there.
        *tall_opened |= tall;
        egui::CollapsingHeader::new(egui::RichText::new("M_g = J⁻ᵀ M J⁻¹ (kg)").strong())
            .default_open(false)
            .open(tall.then_some(true))
            .show(ui, |ui| JointMassPanel.ui(ui, &mut cx));
        ui.separator();
        // The tab clicked shows at once; the app remembers it after the frame.
        let mut tab = cx.settings.inspector_tab;
        ui.horizontal(|ui| {
            for t in InspectorTab::ALL {
                ui.selectable_value(&mut tab, t, t.name())
                    .on_hover_text(t.help());
            }
        });
        if tab != cx.settings.inspector_tab {
            cx.act(Action::SetInspectorTab(tab));
        }
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| match tab {
                InspectorTab::Trajectory => playback.ui(ui, &mut cx),
                InspectorTab::Design => {
                    // The mechanism the design starts from, then the design's own fields.
                    mechanism_panel.ui(ui, &mut cx);
                    design.ui(ui, &mut cx);
                }
                InspectorTab::Simulate => simulate.ui(ui, &mut cx),
                InspectorTab::View => view_panel.ui(ui, &mut cx),
            });
    }

    /// Applies what the panels asked this frame, in order; a frame follows to show it.
    fn apply_actions(&mut self, ctx: &egui::Context, frame: Option<&eframe::Frame>) {
        if self.actions.is_empty() {
            return;
        }
        for action in std::mem::take(&mut self.actions) {
            match action {
                Action::SetCamera(camera) => self.settings.camera = camera,
                Action::SetTheme(theme) => self.settings.theme = theme,
                Action::SetGhost(ghost) => self.settings.ghost = ghost,
                Action::SetOutputDir(dir) => self.settings.output_dir = Some(dir),
                Action::SetPlotTab(tab) => self.settings.plot_tab = tab,
                Action::SetInspectorTab(tab) => self.settings.inspector_tab = tab,
                Action::ShowPane(pane) => self.settings.layout.show(pane),
                Action::WindowShot => self.save_window(ctx),
                Action::RenderStill => match frame {
                    Some(frame) => self.render_still(frame),
                    None => self.session.warn("render this view: no window"),
                },
            }
        }
        ctx.request_repaint();
    }

    /// The menu bar: the panes (open, close, reset the layout), the theme, and help.
    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.strong("prsviz");
            ui.menu_button("Panes", |ui| workbench::menu(ui, &mut self.settings.layout));
            ui.menu_button("Help", |ui| {
                if ui.button("Shortcuts and terms (F1)").clicked() {
                    self.help_open = true;
                    ui.close();
                }
            });
            ui.weak("3-PRS inertia coupling");
        });
    }

    /// Saves the whole window as it is on screen, on a worker thread.
    fn save_window(&mut self, ctx: &egui::Context) {
        let path = self
            .settings
            .output_dir()
            .join(format!("prsviz-window-{}.png", stamp()));
        // Told once, when it is written (or failed).
        let tx = self.saved.0.clone();
        let waker = self.waker.clone();
        ctx.request_screenshot(move |image| {
            super::workers::pictures::write_window(image, path, tx, waker);
        });
    }

    /// Writes the headless still of this view (rendered on the window's device) and prints the
    /// `prsviz render` command that makes it again.
    fn render_still(&mut self, frame: &eframe::Frame) {
        let path = self
            .settings
            .output_dir()
            .join(format!("prsviz-still-{}.png", stamp()));
        // An edited design goes beside the still, so that the command can name it.
        let design = matches!(
            self.session.mechanism_source(),
            Some(MechanismSource::Design { .. })
        )
        .then(|| path.with_extension("toml"));
        // So does the ghost's design (A), as `--ghost`.
        let ghost = super::panels::view_3d::ghost(&self.session, self.settings.ghost).map(|a| {
            let stem = path
                .file_stem()
                .map_or_else(Default::default, |s| s.to_string_lossy());
            (path.with_file_name(format!("{stem}-A.toml")), a)
        });
        let write = |file: &std::path::Path, m: &Mechanism| {
            prsviz_core::output::write_atomically(file, |out| {
                out.write_all(m.to_toml().as_bytes())?;
                Ok(())
            })
        };
        let written = design
            .as_ref()
            .map_or(Ok(()), |file| write(file, self.session.mechanism()))
            .and_then(|()| ghost.as_ref().map_or(Ok(()), |(file, a)| write(file, a)));
        let outcome = match written.and_then(|()| {
            self.view_3d
                .screenshot(frame, &self.session, &self.colormap, &self.settings)
                .and_then(|f| frames::write_png(&f, &path))
        }) {
            Ok(()) => {
                let mut command = render_command(
                    &self.session,
                    &self.settings.camera,
                    &path,
                    design.as_deref(),
                );
                if let Some((file, _)) = &ghost {
                    command += &format!(" --ghost {}", shell_word(&file.display().to_string()));
                }
                println!("{command}");
                Ok(format!(
                    "wrote {}; the same from the command line:\n{command}",
                    path.display()
                ))
            }
            Err(e) => Err(format!("render this view failed: {e:#}")),
        };
        match outcome {
            Ok(text) => self.session.notify(text),
            Err(text) => self.session.warn(text),
        }
    }

    fn keys(&mut self, ctx: &egui::Context) {
        // Escape leaves a text field (and closes the help).
        if ctx.input(|i| i.key_pressed(Key::Escape))
            && let Some(id) = ctx.memory(|m| m.focused())
        {
            ctx.memory_mut(|m| m.surrender_focus(id));
        }
        // Shortcuts work unless a text field has the keyboard.
        if ctx.text_edit_focused() {
            return;
        }
        let pressed = |key| ctx.input(|i| i.key_pressed(key));
        if pressed(Key::Space) {
            let playing = self.session.is_playing();
            self.session.set_playing(!playing);
        }
        if pressed(Key::ArrowLeft) || pressed(Key::ArrowRight) {
            self.session
                .step(if pressed(Key::ArrowRight) { 1.0 } else { -1.0 });
        }
        if pressed(Key::R) {
            let orthographic = self.settings.camera.orthographic;
            self.settings.camera = prsviz_render::Camera {
                orthographic,
                ..Default::default()
            };
        }
        if pressed(Key::O) {
            let camera = &mut self.settings.camera;
            camera.orthographic = !camera.orthographic;
        }
        if pressed(Key::S) {
            self.save_window(ctx);
        }
        let question = ctx.input(|i| {
            i.events
                .iter()
                .any(|e| matches!(e, egui::Event::Text(t) if t == "?"))
        });
        if pressed(Key::F1) || question {
            self.help_open = !self.help_open;
        }
        if ctx.input(|i| i.modifiers.command && i.key_pressed(Key::Q)) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    /// Fits the window to a screen larger than the size it opened at (1280×800, the default,
    /// not one remembered): nine tenths of the screen, centred. Once, when the screen's size is
    /// first known; a window the user sized stays as it is.
    fn fit_to_screen(&mut self, ctx: &egui::Context) {
        if self.fitted {
            return;
        }
        let (monitor, inner) = ctx.input(|i| (i.viewport().monitor_size, i.viewport().inner_rect));
        let (Some(monitor), Some(inner)) = (monitor, inner) else {
            return;
        };
        self.fitted = true;
        let default = egui::vec2(1280.0, 800.0);
        let wanted = (monitor * 0.9).max(default);
        if (inner.size() - default).length() < 2.0 && wanted.x > default.x + 64.0 {
            ctx.send_viewport_cmd(egui::ViewportCommand::InnerSize(wanted));
            ctx.send_viewport_cmd(egui::ViewportCommand::OuterPosition(
                ((monitor - wanted) * 0.5).to_pos2(),
            ));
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
                "{} ({}); {} frames in the last {QUIET_SECS} s",
                FrameTimes::of(&self.frame_starts),
                if self.session.is_playing() {
                    "playing"
                } else {
                    "idle"
                },
                super::frame_history::frames_before_last(&self.frame_starts, QUIET_SECS),
            );
            self.exit_after_secs = None;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        // Wake up when the time is up, and not before: the frames counted are the window's own
        // (an idle window draws none; a playing one as many as it can).
        let left = limit - self.started.elapsed().as_secs_f64();
        ctx.request_repaint_after(std::time::Duration::from_secs_f64(left.max(0.0)));
    }
}

impl eframe::App for PrsvizApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.measure(&ctx);
        self.fit_to_screen(&ctx);
        // Only when the theme changes: setting the style invalidates egui's caches.
        if self.applied_theme != Some(self.settings.theme) {
            ctx.set_visuals(match self.settings.theme {
                Theme::Dark => egui::Visuals::dark(),
                Theme::Light => egui::Visuals::light(),
            });
            self.applied_theme = Some(self.settings.theme);
        }
        // On a software rasteriser, while a trajectory plays, shapes are drawn without their
        // one-pixel anti-aliasing fringe: llvmpipe bins each of those long, thin triangles into
        // every tile it crosses, a large share of the frame (the figures, with their date and
        // machine: docs/visualiser.md, "Frame rate on a software rasteriser"). Paused,
        // everything is smooth again (as the 3D view is drawn whole again).
        let feathering = !(self.view_3d.software_rasteriser() && self.session.is_moving());
        if self.applied_feathering != Some(feathering) {
            ctx.tessellation_options_mut(|o| o.feathering = feathering);
            self.applied_feathering = Some(feathering);
        }
        self.keys(&ctx);
        while let Ok(message) = self.saved.1.try_recv() {
            match message {
                Ok(text) => self.session.notify(text),
                Err(text) => self.session.refuse("window picture", text),
            }
        }
        let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
        if self.session.advance(dt) {
            ctx.request_repaint();
        }
        self.simulate.poll(&mut self.session);
        self.playback.poll(&mut self.session);
        // A map that arrives wakes the window itself (its worker asks for the frame): nothing
        // polls, so an idle window draws nothing.
        // The panels' backgrounds are painted by `paint::fill` (fast on a software rasteriser)
        // into slots taken before each panel draws, once its rectangle is known.
        let panel_fill = ui.visuals().panel_fill;
        let frame_without_fill = egui::Frame::side_top_panel(ui.style()).fill(Color32::TRANSPARENT);
        let slot = ui.painter().add(egui::Shape::Noop);
        let menu = egui::Panel::top("menu")
            .frame(frame_without_fill)
            .show(ui, |ui| self.menu_bar(ui));
        ui.painter()
            .set(slot, paint::fill(menu.response.rect, panel_fill));
        let slot = ui.painter().add(egui::Shape::Noop);
        let timeline = egui::Panel::bottom("timeline")
            .exact_size(TIMELINE_HEIGHT)
            .resizable(false)
            .frame(frame_without_fill)
            .show(ui, |ui| {
                let gains = self.simulate.gains();
                let mut cx = PanelContext::new(
                    &mut self.session,
                    &self.settings,
                    &self.colormap,
                    gains,
                    Some(frame),
                    &mut self.actions,
                );
                TimelinePanel.ui(ui, &mut cx)
            });
        ui.painter()
            .set(slot, paint::fill(timeline.response.rect, panel_fill));
        let slot = ui.painter().add(egui::Shape::Noop);
        let controls = egui::Panel::left("controls")
            .exact_size(PANEL_WIDTH)
            .resizable(false)
            .frame(frame_without_fill)
            .show(ui, |ui| self.panel_with(ui, Some(frame)));
        ui.painter()
            .set(slot, paint::fill(controls.response.rect, panel_fill));
        // The panes. The layout is taken out of the state while they draw (a pane's contents
        // may read the state), and put back after.
        let mut layout =
            std::mem::replace(&mut self.settings.layout, workbench::Layout::placeholder());
        let gains = self.simulate.gains();
        let Self {
            view_3d,
            map,
            compare,
            simulate,
            session,
            colormap,
            settings,
            actions,
            ..
        } = self;
        let mut cx = PanelContext::new(session, settings, colormap, gains, Some(frame), actions);
        let slot = ui.painter().add(egui::Shape::Noop);
        let central = egui::CentralPanel::no_frame().show(ui, |ui| {
            workbench::ui(&mut layout, ui, &mut |ui, pane| match pane {
                Pane::View3d => {
                    view_3d.overlay_cleared();
                    view_3d.ui(ui, &mut cx);
                    let rect = ui.min_rect();
                    let changes = cx.session.changes();
                    cx.session
                        .log
                        .toast_ui(ui, rect, view_3d.toast_bottom(rect), changes);
                }
                Pane::Map => map.ui(ui, &mut cx),
                Pane::Plots => PlotsPanel.ui(ui, &mut cx),
                Pane::Compare => {
                    egui::ScrollArea::vertical()
                        .auto_shrink([false, false])
                        .show(ui, |ui| compare.ui(ui, &mut cx));
                }
                Pane::Simulation => simulate.tracking_ui(ui),
                Pane::Log => cx.session.log.ui(ui),
            });
        });
        ui.painter()
            .set(slot, paint::fill(central.response.rect, panel_fill));
        self.settings.layout = layout;
        help::ui(&ctx, &mut self.help_open);
        self.apply_actions(&ctx, Some(frame));
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.remembered());
    }
}

/// A collapsible section of the control panel.
fn section(ui: &mut egui::Ui, title: &str, open: bool, body: impl FnOnce(&mut egui::Ui)) {
    egui::CollapsingHeader::new(egui::RichText::new(title).strong())
        .default_open(open)
        .show(ui, body);
}

/// The time now, UTC to the millisecond, for file names a user reads and that do not collide:
/// `2026-12-22T04-55-15.123Z` (RFC 3339 with `-` for `:`, which some file systems refuse).
pub fn stamp() -> String {
    humantime::format_rfc3339_millis(std::time::SystemTime::now())
        .to_string()
        .replace(':', "-")
}

/// The `prsviz render` command that draws the session's pose with its camera. An edited design
/// is named by `design_file`, where the caller has written it.
pub fn render_command(
    session: &Session,
    camera: &prsviz_render::Camera,
    out: &std::path::Path,
    design_file: Option<&std::path::Path>,
) -> String {
    let pose = session.pose();
    let c = camera;
    // In the command line's units: angles in degrees (`deg`), as a user types them.
    let mut cmd = format!(
        "prsviz render --alpha={}deg --beta={}deg --z={} --azimuth={} --elevation={}",
        field_number(pose.alpha_rad.to_degrees(), 9),
        field_number(pose.beta_rad.to_degrees(), 9),
        field_number(pose.z_m, 12),
        field_number(f64::from(c.azimuth_deg), 4),
        field_number(f64::from(c.elevation_deg), 4)
    );
    if let Some(d) = c.distance_m {
        cmd += &format!(" --distance={d}");
    }
    if let Some(t) = c.target_m {
        cmd += &format!(" --target={},{},{}", t.x, t.y, t.z);
    }
    if c.orthographic {
        cmd += " --ortho";
    }
    match session.mechanism_source() {
        Some(MechanismSource::File(path)) => cmd += &format!(" --mechanism {}", shell_word(path)),
        Some(MechanismSource::Preset(name)) => cmd += &format!(" --preset {name}"),
        Some(MechanismSource::Design { .. }) => {
            if let Some(file) = design_file {
                cmd += &format!(" --mechanism {}", shell_word(&file.display().to_string()));
            }
        }
        None => {}
    }
    cmd + &format!(" --out {}", shell_word(&out.display().to_string()))
}

/// A word for a POSIX shell: as it is when it is safe, else in single quotes.
fn shell_word(s: &str) -> String {
    let safe = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./,:=+@%".contains(c));
    if safe {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
