//! The `prsviz` app: the command line ([`cli`]), the window ([`ui`]) and [`reproduce`], thin
//! front ends over the library crates `prsviz_core` (the model and what is computed from it),
//! `prsviz_render` (the wgpu renderer) and `prsviz_plot` (figures). ARCHITECTURE.md describes the
//! layers; nothing in the library crates points back here.

#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::todo,
    clippy::unimplemented
)]

pub mod cli;
pub mod reproduce;
pub mod ui;
