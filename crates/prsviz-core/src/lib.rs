//! prsviz-core: kinematics, dynamics and the inertia coupling index of the 3-PRS parallel
//! mechanism of Ni & Tian (2021), as corrected in `docs/corrections.md`, and everything computed
//! from them.
//!
//! The layers point one way (ARCHITECTURE.md): [`model`] is the pure mathematics; [`trajectory`],
//! [`sweep`] (with [`map`], what a map shows of each cell), [`design`] and [`simulate`] drive it; [`export`] and [`mjcf`] write what they give.
//! [`output`], [`limits`], [`human`], [`interrupt`] and [`toml_source`] serve them all. No GPU,
//! GUI or command-line crate is a dependency (the test script checks), and nothing here prints:
//! warnings and errors are returned to the front end, which shows them.
//!
//! ```
//! use prsviz_core::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
//!
//! let mech = Mechanism::paper();
//! let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
//! let a = StaticAnalysis::at(&mech, home, &AnalysisOptions::default())?;
//! // det J at home is (3√3/2) r² (docs/corrections.md); Table 1 as printed gives ICI ≈ 0.316 there.
//! assert!((a.coupling.det_j - 1.5 * 3f64.sqrt() * 0.03536f64.powi(2)).abs() < 1e-15);
//! assert!((a.coupling.ici[0] - 0.315580).abs() < 1e-6);
//! # Ok::<(), prsviz_core::model::AnalysisError>(())
//! ```

#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::todo,
    clippy::unimplemented
)]

pub mod choice;
pub mod crosstalk;
pub mod design;
pub mod export;
pub mod human;
pub mod interrupt;
pub mod limits;
pub mod map;
pub mod measured;
pub mod mjcf;
pub mod model;
pub mod output;
pub mod simulate;
pub mod sweep;
pub mod toml_source;
pub mod trajectory;
