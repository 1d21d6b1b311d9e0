//! Every colour with a meaning, as sRGB bytes: the three legs', the classes of a pose (the map's
//! and the figures' failure colours), the ghost's, warnings and ink. The headless frames, the
//! figures (prsviz-plot) and the window all take them from here, so a colour means one thing
//! everywhere.

use prsviz_core::map::CellClass;
use prsviz_core::model::PoseClass;

/// An sRGB colour, one byte a channel.
pub type Srgb8 = [u8; 3];

/// One colour per leg in every plot, readout and mark (Okabe–Ito blue, orange and green:
/// distinct for colour-blind readers too).
pub const LEGS: [Srgb8; 3] = [[0x00, 0x72, 0xb2], [0xe6, 0x9f, 0x00], [0x00, 0x9e, 0x73]];

/// Text and marks.
pub const INK: Srgb8 = [0x22, 0x26, 0x2c];
/// Secondary text, ticks and frames.
pub const MUTED: Srgb8 = [0x5a, 0x61, 0x6b];
/// Warnings and errors in text; the 3D view's mark of a limit broken.
pub const WARNING: Srgb8 = [0xc0, 0x2b, 0x1e];
/// The 3D view's mark of a joint near its limit, or of the closest parts within it: amber,
/// between the ink and the warning.
pub const NEAR_LIMIT: Srgb8 = [0xd0, 0x7a, 0x00];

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

/// A passive joint beyond its range (a built machine's limit, docs/real-machine.md): tan,
/// outside viridis and the other classes' colours.
pub const JOINT_LIMIT: Srgb8 = [0x9c, 0x7a, 0x4b];
/// Two parts that meet (closer than the clearance allowed): raspberry, outside viridis, more
/// saturated and redder than the lavender of a non-dominant cell.
pub const INTERFERENCE: Srgb8 = [0xd4, 0x5f, 0x9e];
/// A drive beyond its force at rest: salmon, apart from the singularity's reds.
pub const DRIVE_FORCE: Srgb8 = [0xf2, 0xb0, 0x9a];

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
        PoseClass::JointLimit => Some(JOINT_LIMIT),
        PoseClass::Interference => Some(INTERFERENCE),
        PoseClass::DriveForce => Some(DRIVE_FORCE),
        PoseClass::NotDominant => Some(NOT_DOMINANT),
        PoseClass::Usable => None,
    }
}

/// A map cell's colour: its class's, or its ICI's on `colormap`.
pub fn cell_srgb8(class: CellClass, colormap: &crate::IciColormap) -> Srgb8 {
    match class {
        CellClass::Invalid(class) => class_colour(class).unwrap_or(UNREACHABLE),
        CellClass::Valid(ici) => colormap.srgb8(ici),
    }
}
