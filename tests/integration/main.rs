//! prsviz's integration tests, one module per subject, linked into one test binary: every
//! binary links the whole library and its GUI and GPU dependencies (hundreds of megabytes in the
//! dev profile), so one binary instead of eleven keeps a clean build's target folder small and
//! its link steps few. Run one subject with `cargo test --test integration model::`.
//!
//! The data the tests read stay beside this folder: `tests/golden/` (renderer and plot golden
//! images), `tests/snapshots/` (egui_kittest), `tests/reference/` (the reference CSV and JSON);
//! `tests/mujoco/` is the MuJoCo cross-check (pytest, run by `scripts/test.sh`).

mod binary;
mod common;

mod batch;
mod cli;
mod crosstalk;
mod design;
mod hardening;
mod html;
mod inclined;
mod mechanism;
mod model;
mod plot;
mod render;
mod replay;
mod trajectory;
mod ui;
