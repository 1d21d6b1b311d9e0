//! Every colour with a meaning, as sRGB bytes: the three legs', the classes of a pose (the map's
//! and the figures' failure colours), the ghost's, warnings and ink. The headless frames, the
//! figures (prsviz-plot) and the window all take them from here, so a colour means one thing
//! everywhere.

use prsviz_core::model::{Mechanism, PoseClass, RailEnds};
use prsviz_core::sweep::TiltCell;

/// An sRGB colour, one byte a channel.
pub type Srgb8 = [u8; 3];

/// One colour per leg in every plot, readout and mark (Okabe–Ito blue, orange and green:
/// distinct for colour-blind readers too).
pub const LEGS: [Srgb8; 3] = [[0x00, 0x72, 0xb2], [0xe6, 0x9f, 0x00], [0x00, 0x9e, 0x73]];

/// Text and marks.
pub const INK: Srgb8 = [0x22, 0x26, 0x2c];
/// Secondary text, ticks and frames.
pub const MUTED: Srgb8 = [0x5a, 0x61, 0x6b];
/// Warnings and errors in text.
pub const WARNING: Srgb8 = [0xc0, 0x2b, 0x1e];

/// A pose no leg configuration reaches, or off a rail: a mid grey, which reads as "nothing
/// here" on the white of a figure and on the window's dark panels alike.
pub const UNREACHABLE: Srgb8 = [0xb0, 0xb4, 0xbb];
/// J near-singular (|det J| below the mechanism's threshold): the figures' outline too.
pub const NEAR_SINGULAR: Srgb8 = [0xd6, 0x27, 0x28];
/// Beyond the singularity of J (det J of the other sign from home).
pub const BEYOND: Srgb8 = [0x6b, 0x2a, 0x2a];
/// Some M_i ≤ 0: M_g not diagonally dominant, the ICI not meaningful (lavender, outside
/// viridis, so it never reads as a coupling value).
pub const NOT_DOMINANT: Srgb8 = [0xc9, 0xb3, 0xe6];

/// The ghost (design A drawn over B) as it shows, half over white: orange, outside viridis and
/// the scene's greys.
pub const GHOST: Srgb8 = [0xf2, 0x8a, 0x30];

/// The colour of a class that has no meaningful ICI; `None` for a usable pose, which is coloured
/// by its ICI.
pub fn class_colour(class: PoseClass) -> Option<Srgb8> {
    match class {
        PoseClass::Unreachable | PoseClass::OffRails => Some(UNREACHABLE),
        PoseClass::BeyondSingularity => Some(BEYOND),
        PoseClass::NearSingular => Some(NEAR_SINGULAR),
        PoseClass::NotDominant => Some(NOT_DOMINANT),
        PoseClass::Usable => None,
    }
}

/// What one cell of the map is: the model's class ([`PoseClass`]), with the largest ICI where
/// it is meaningful.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellClass {
    /// Why the ICI is not meaningful here (never [`PoseClass::Usable`]).
    Invalid(PoseClass),
    /// The ICI is meaningful: the largest of the three.
    Valid(f64),
}

/// Classifies a cell by the model's one rule ([`PoseClass`]). With inclined rails the cell is
/// at one z and a slider off its rail's ends makes it unreachable; with vertical rails the map
/// holds for any z, so rail ends do not apply ([`RailEnds::Ignored`]).
pub fn classify(cell: &TiltCell, mech: &Mechanism) -> CellClass {
    let class = if mech.geometry.rails_vertical() {
        cell.class(mech, RailEnds::Ignored)
    } else {
        cell.class_at(mech, cell.result.z_m)
    };
    match class {
        PoseClass::Usable => {
            let ici = cell.result.ici;
            CellClass::Valid(ici[0].max(ici[1]).max(ici[2]))
        }
        other => CellClass::Invalid(other),
    }
}

impl CellClass {
    /// Its colour: the class's, or the ICI's on `colormap`.
    pub fn srgb8(self, colormap: &crate::IciColormap) -> Srgb8 {
        match self {
            CellClass::Invalid(class) => class_colour(class).unwrap_or(UNREACHABLE),
            CellClass::Valid(ici) => colormap.srgb8(ici),
        }
    }
}
