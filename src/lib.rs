//! prsviz: kinematics, dynamics and the inertia coupling index of the 3-PRS parallel mechanism
//! of Ni & Tian (2021), as corrected in `docs/corrections.md`.
//!
//! [`model`] is the pure mathematics; [`trajectory`] the motions it is driven along; [`cli`] the
//! command line built on both.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::todo, clippy::unimplemented)]

pub mod cli;
pub mod model;
pub mod output;
pub mod sweep;
pub mod trajectory;
