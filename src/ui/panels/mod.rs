//! One type (or function) per panel, each with its own `ui` and file, all working on the
//! shared [`super::session::Session`].

pub mod map;
pub mod mechanism;
pub mod playback;
pub mod plots;
pub mod pose;
pub mod readouts;
pub mod view_3d;

use eframe::egui::Color32;

use crate::plot::LEG_COLOURS;

/// Leg i's colour (0-based): the same in every plot, readout and mark.
pub fn leg_colour(i: usize) -> Color32 {
    let c = LEG_COLOURS[i];
    Color32::from_rgb(c.0, c.1, c.2)
}

/// The colour of warnings and errors.
pub const WARNING: Color32 = Color32::from_rgb(0xc0, 0x2b, 0x1e);
