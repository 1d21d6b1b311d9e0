//! What the window remembers between runs: one serde value, persisted in one line by
//! [`super::PrsvizApp`]'s `save` (eframe's storage). The live window reads and writes these very
//! fields, so nothing is copied into or out of a second struct.

use serde::{Deserialize, Serialize};

use prsviz_core::model::{Mechanism, Pose};
use prsviz_render::Camera;

/// The remembered state. A missing or malformed field takes its default.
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
    /// Simulate mode's settings (the panel's own, remembered here).
    pub simulate: super::panels::simulate::SimulateSettings,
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
        }
    }
}
