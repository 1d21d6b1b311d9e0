//! prsviz's integration tests, one module per subject, linked into one test binary: every
//! binary links the whole library and its GUI and GPU dependencies (hundreds of megabytes in the
//! dev profile), so one binary instead of eleven keeps a clean build's target folder small and
//! its link steps few. Run one subject with `cargo test --test integration ui::`. The core's
//! formula tests are the core crate's own (`cargo test -p prsviz-core`).
//!
//! The data the tests read stay beside this folder: `tests/golden/` (renderer and plot golden
//! images), `tests/snapshots/` (egui_kittest), `tests/reference/` (the reference CSV and JSON);
//! `tests/mujoco/` is the MuJoCo cross-check (pytest, run by `scripts/test.sh`).

mod binary;
/// The independent second model of the 3-PRS, the core's (its formula tests live in
/// `crates/prsviz-core/tests/formulas/`); the CLI and replay tests here use it too.
#[path = "../../crates/prsviz-core/tests/formulas/common/mod.rs"]
mod common;

mod cli;
mod crosstalk;
mod design;
mod hardening;
mod html;
mod plot;
mod render;
mod replay;
mod ui;
