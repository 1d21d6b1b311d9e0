//! prsviz: kinematics, dynamics and the inertia coupling index of the 3-PRS parallel mechanism
//! of Ni & Tian (2021), as corrected in `docs/corrections.md`.
//!
//! [`model`] is the pure mathematics; [`trajectory`] the motions it is driven along; [`cli`] the
//! command line built on both.
//!
//! ```
//! use prsviz::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};
//!
//! let mech = Mechanism::paper();
//! let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
//! let a = StaticAnalysis::at(&mech, home, &AnalysisOptions::default())?;
//! // det J at home is (3√3/2) r² (docs/corrections.md); Table 1 as printed gives ICI ≈ 0.316 there.
//! assert!((a.coupling.det_j - 1.5 * 3f64.sqrt() * 0.03536f64.powi(2)).abs() < 1e-15);
//! assert!((a.coupling.ici[0] - 0.315580).abs() < 1e-6);
//! # Ok::<(), prsviz::model::AnalysisError>(())
//! ```

#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::todo,
    clippy::unimplemented
)]

pub mod cli;
pub mod design;
pub mod export;
pub mod human;
pub mod interrupt;
pub mod limits;
pub mod mjcf;
pub mod model;
pub mod output;
pub mod plot;
pub mod render;
pub mod reproduce;
pub mod runtime_dir;
pub mod simulate;
pub mod sweep;
pub mod toml_source;
pub mod trajectory;
pub mod ui;
