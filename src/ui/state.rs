//! What the window remembers between runs: one serde value, persisted in one line by
//! [`super::PrsvizApp`]'s `save` (eframe's storage). The live window reads and writes these very
//! fields, so nothing is copied into or out of a second struct.

use serde::{Deserialize, Serialize};

use crate::model::Pose;
use crate::render::Camera;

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
}

impl Default for State {
    fn default() -> Self {
        Self {
            pose: None,
            camera: Camera::default(),
            speed: 1.0,
            looping: true,
            trajectory: None,
        }
    }
}
