//! What the window remembers between runs: one serde value ([`State`]), persisted in one line
//! by [`super::PrsvizApp`]'s `save` (eframe's storage). While the window runs nothing holds a
//! `State`: the session's facts are the session's ([`Memory`]), the panes' settings the app's
//! ([`Settings`]); `save` joins them ([`State::join`]) and the start splits them
//! ([`State::split`]), so each fact is held once.

use serde::{Deserialize, Serialize};

use super::session::{MechanismSource, Memory};
use prsviz_core::model::Pose;
use prsviz_render::Camera;

/// The remembered state. A missing field takes its default; older windows' names are carried
/// over when it is split; a state that does not parse at all gives way to the defaults,
/// with a warning in the log. (One flat value, as windows before it saved it: RON cannot read
/// a flattened struct's enums.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct State {
    /// The pose the user asked for last; `None` means the mechanism's home pose.
    pub pose: Option<Pose>,
    pub camera: Camera,
    /// Playback speed, a multiple of real time (0.1 to 4).
    pub speed: f64,
    /// Whether playback starts again at the end.
    pub looping: bool,
    /// The trajectory shown: a built-in name or a file's path.
    pub trajectory: Option<String>,
    /// The mechanism shown; `None` is the default preset.
    pub mechanism: Option<MechanismSource>,
    /// Mechanism files loaded before: they stay in the selector.
    pub mechanism_files: Vec<String>,
    /// Trajectory files and measured runs loaded before: they stay in the selector.
    pub trajectory_files: Vec<String>,
    pub theme: Theme,
    /// The live plot shown when there is room for one only.
    pub plot_tab: super::panels::plots::PlotTab,
    /// The design pinned as A (its mechanism file's text), compared with the one shown (B).
    pub design_a: Option<String>,
    /// Whether the 3D view shows A as a translucent ghost beside B.
    pub ghost: bool,
    /// Where `save window` (S) and `render this view` write their files: an absolute folder;
    /// `None` is the folder prsviz was started in.
    pub output_dir: Option<String>,
    /// The window's panes and their arrangement.
    pub layout: super::workbench::Layout,
    /// The designs CSV last shown in the A/B window's Pareto plot.
    pub designs_csv: Option<String>,
    /// The inspector's tab below the pose and readouts.
    pub inspector_tab: InspectorTab,
    /// What the workspace map shows.
    pub map_quantity: MapQuantity,
    /// Simulate mode's settings (the panel's own, remembered here).
    pub simulate: super::panels::simulate::SimulateSettings,
    /// Simulate mode's settings as windows before [`Self::simulate`] saved them (K_p, K_d,
    /// step, speed, load), read once by [`Self::migrate`] and never written. (Beside the
    /// others, not a flattened struct: RON cannot read a flattened struct's enums.)
    #[serde(
        rename = "sim_kp_n_per_m",
        skip_serializing,
        deserialize_with = "plain"
    )]
    legacy_kp: Option<f64>,
    #[serde(
        rename = "sim_kd_ns_per_m",
        skip_serializing,
        deserialize_with = "plain"
    )]
    legacy_kd: Option<f64>,
    #[serde(rename = "sim_step_mm", skip_serializing, deserialize_with = "plain")]
    legacy_step: Option<f64>,
    #[serde(rename = "sim_speed", skip_serializing, deserialize_with = "plain")]
    legacy_speed: Option<f64>,
    #[serde(rename = "sim_load_n", skip_serializing, deserialize_with = "plain")]
    legacy_load: Option<f64>,
}

/// The panes' and the inspector's settings, which are not the model's: how the window shows
/// it. The app owns them and hands each panel what it shows; they are remembered in [`State`].
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub camera: Camera,
    pub theme: Theme,
    /// The live plot shown when there is room for one only.
    pub plot_tab: super::panels::plots::PlotTab,
    /// Whether the 3D view shows A as a translucent ghost beside B.
    pub ghost: bool,
    /// Where `save window` (S) and `render this view` write their files: an absolute folder;
    /// `None` is the folder prsviz was started in.
    pub output_dir: Option<String>,
    /// The window's panes and their arrangement.
    pub layout: super::workbench::Layout,
    /// The inspector's tab below the pose and readouts.
    pub inspector_tab: InspectorTab,
}

impl Default for Settings {
    fn default() -> Self {
        State::default().split().1
    }
}

/// What the panels that keep their own settings remember (each holds its part while the window
/// runs: the simulate panel its settings, the map its quantity, the A/B pane its CSV).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PanelMemory {
    pub simulate: super::panels::simulate::SimulateSettings,
    pub map_quantity: MapQuantity,
    pub designs_csv: Option<String>,
}

impl Settings {
    /// The folder pictures are written to, absolute: the one chosen in the View tab, else the
    /// folder prsviz was started in.
    pub fn output_dir(&self) -> std::path::PathBuf {
        match &self.output_dir {
            Some(dir) => std::path::PathBuf::from(dir),
            None => std::env::current_dir().unwrap_or_else(|_| std::path::PathBuf::from("/")),
        }
    }
}

impl State {
    /// The session's facts, the window's settings and the panels' own, as one value to
    /// remember.
    pub fn join(memory: Memory, settings: Settings, panels: PanelMemory) -> Self {
        let Memory {
            pose,
            speed,
            looping,
            trajectory,
            mechanism,
            mechanism_files,
            trajectory_files,
            design_a,
        } = memory;
        let Settings {
            camera,
            theme,
            plot_tab,
            ghost,
            output_dir,
            layout,
            inspector_tab,
        } = settings;
        let PanelMemory {
            simulate,
            map_quantity,
            designs_csv,
        } = panels;
        Self {
            pose,
            camera,
            speed,
            looping,
            trajectory,
            mechanism,
            mechanism_files,
            trajectory_files,
            theme,
            plot_tab,
            design_a,
            ghost,
            output_dir,
            layout,
            designs_csv,
            inspector_tab,
            map_quantity,
            simulate,
            ..Self::default()
        }
    }

    /// The value remembered, as the session's facts, the window's settings and the panels' own
    /// (older windows' names carried over first).
    pub fn split(self) -> (Memory, Settings, PanelMemory) {
        let s = self.migrate();
        (
            Memory {
                pose: s.pose,
                speed: s.speed,
                looping: s.looping,
                trajectory: s.trajectory,
                mechanism: s.mechanism,
                mechanism_files: s.mechanism_files,
                trajectory_files: s.trajectory_files,
                design_a: s.design_a,
            },
            Settings {
                camera: s.camera,
                theme: s.theme,
                plot_tab: s.plot_tab,
                ghost: s.ghost,
                output_dir: s.output_dir,
                layout: s.layout,
                inspector_tab: s.inspector_tab,
            },
            PanelMemory {
                simulate: s.simulate,
                map_quantity: s.map_quantity,
                designs_csv: s.designs_csv,
            },
        )
    }
}

/// An older window's number, saved bare (not as `Some(…)`).
fn plain<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    f64::deserialize(d).map(Some)
}

impl State {
    /// Carries the settings older windows saved under other names into their fields now.
    fn migrate(mut self) -> Self {
        let sim = &mut self.simulate;
        for (from, to) in [
            (&mut self.legacy_kp, &mut sim.kp_n_per_m),
            (&mut self.legacy_kd, &mut sim.kd_ns_per_m),
            (&mut self.legacy_step, &mut sim.step_mm),
            (&mut self.legacy_speed, &mut sim.speed),
            (&mut self.legacy_load, &mut sim.load_n),
        ] {
            if let Some(v) = from.take() {
                *to = v;
            }
        }
        self
    }
}

/// What the workspace map colours each (α, β) by (docs/visualiser.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MapQuantity {
    /// The largest ICI_i, on the 3D view's scale.
    #[default]
    Ici,
    /// The largest off-diagonal entry of the linearised crosstalk matrix X of a 1 mm step under
    /// the Simulate tab's slider PD gains.
    Crosstalk,
    /// The largest off-diagonal κ_ij = |M_g(i,j)| / M_g(j,j).
    Kappa,
}

impl MapQuantity {
    pub const ALL: [MapQuantity; 3] =
        [MapQuantity::Ici, MapQuantity::Crosstalk, MapQuantity::Kappa];

    pub fn name(self) -> &'static str {
        match self {
            MapQuantity::Ici => "ICI",
            MapQuantity::Crosstalk => "crosstalk",
            MapQuantity::Kappa => "κ",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            MapQuantity::Ici => "The largest ICI_i, the paper's index, on the 3D view's scale",
            MapQuantity::Crosstalk => {
                "The largest disturbance of one leg by a 1 mm step of another (linearised \
                 crosstalk X_ij, µm) under slider PD with the Simulate tab's K_p and K_d; \
                 computed on a 2° grid, colours saturating at the map's 95th percentile"
            }
            MapQuantity::Kappa => {
                "The largest κ_ij = |M_g(i,j)| / M_g(j,j): the pairwise coupling that ranks \
                 crosstalk best (docs/crosstalk.md)"
            }
        }
    }
}

/// The inspector's tabs: the trajectory, the mechanism and its design, simulate mode, and the 3D
/// view's camera and pictures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum InspectorTab {
    #[default]
    Trajectory,
    Design,
    Simulate,
    View,
}

impl InspectorTab {
    pub const ALL: [InspectorTab; 4] = [
        InspectorTab::Trajectory,
        InspectorTab::Design,
        InspectorTab::Simulate,
        InspectorTab::View,
    ];

    pub fn name(self) -> &'static str {
        match self {
            InspectorTab::Trajectory => "Trajectory",
            InspectorTab::Design => "Design",
            InspectorTab::Simulate => "Simulate",
            InspectorTab::View => "View",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            InspectorTab::Trajectory => "The trajectory shown: a built-in or a file",
            InspectorTab::Design => {
                "The mechanism (a preset or a file), and its design: geometry and masses to \
                 edit, pin and compare"
            }
            InspectorTab::Simulate => "Simulate the sliders under PD control; step a leg",
            InspectorTab::View => "The camera, the theme, and pictures of the window",
        }
    }
}

/// The window's colours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Theme {
    #[default]
    Dark,
    Light,
}

impl Default for State {
    fn default() -> Self {
        Self {
            pose: None,
            camera: Camera::default(),
            speed: 1.0,
            looping: true,
            trajectory: None,
            mechanism: None,
            mechanism_files: Vec::new(),
            trajectory_files: Vec::new(),
            theme: Theme::Dark,
            plot_tab: Default::default(),
            design_a: None,
            ghost: true,
            output_dir: None,
            layout: Default::default(),
            designs_csv: None,
            simulate: Default::default(),
            inspector_tab: InspectorTab::default(),
            map_quantity: MapQuantity::default(),
            legacy_kp: None,
            legacy_kd: None,
            legacy_step: None,
            legacy_speed: None,
            legacy_load: None,
        }
    }
}
