//! The core's own tests, one binary with a module per subject (`cargo test -p prsviz-core
//! --test formulas model::` runs one): every formula of the model checked by an independent
//! route (finite differences, the second model in `common`, power balance, closed forms), the
//! vectorised sweep kernel against the per-pose analysis, inclined rails, mechanism files and
//! trajectories. They link the core alone, no window, GPU or command line: the app's tests of
//! those are `tests/integration/` at the workspace's root, which reuses `common` (by path).

mod common;

mod batch;
mod inclined;
mod interference;
mod joints;
mod mechanism;
mod model;
mod trajectory;
