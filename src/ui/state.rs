//! What the window remembers between runs: one serde value, persisted in one line by
//! [`super::PrsvizApp`]'s `save` (eframe's storage). The live window reads and writes these very
//! fields, so nothing is copied into or out of a second struct.

use serde::{Deserialize, Serialize};

use prsviz_core::model::{Mechanism, Pose};
use prsviz_render::Camera;

/// The remembered state. A missing field takes its default; older windows' names are carried
/// over by [`State::migrate`]; a state that does not parse at all gives way to the defaults,
/// with a warning in the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct State {
    /// The pose shown (when no trajectory drives it); `None` means the mechanism's home pose.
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

/// An older window's number, saved bare (not as `Some(…)`).
fn plain<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    f64::deserialize(d).map(Some)
}

impl State {
    /// Carries the settings older windows saved under other names into their fields now.
    pub fn migrate(mut self) -> Self {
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

/// Where a mechanism comes from, so that it loads again by the same route.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MechanismSource {
    Preset(String),
    File(String),
    /// A design edited in the window: its mechanism file's text, and what it was edited from
    /// (a preset or a file, what "reset" goes back to).
    Design {
        base: Box<MechanismSource>,
        toml: String,
    },
}

impl MechanismSource {
    /// Loads it; the error says why, in one line.
    pub fn load(&self) -> Result<Mechanism, String> {
        match self {
            MechanismSource::Preset(name) => Mechanism::preset(name),
            MechanismSource::File(path) => Mechanism::from_file(std::path::Path::new(path)),
            MechanismSource::Design { toml, .. } => Mechanism::from_toml_str(toml, "the design"),
        }
        .map_err(|e| e.to_string())
    }

    /// How the selector names it.
    pub fn label(&self) -> String {
        match self {
            MechanismSource::Preset(name) => name.clone(),
            MechanismSource::File(path) => std::path::Path::new(path)
                .file_name()
                .map_or_else(|| path.clone(), |f| f.to_string_lossy().into_owned()),
            MechanismSource::Design { base, .. } => format!("design from {}", base.label()),
        }
    }

    /// The preset or file this one is (or was edited from).
    pub fn base(&self) -> &MechanismSource {
        match self {
            MechanismSource::Design { base, .. } => base.base(),
            other => other,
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
