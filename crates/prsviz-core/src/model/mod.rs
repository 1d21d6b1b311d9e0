//! The pure mathematics of the 3-PRS: no rendering, no I/O beyond reading mechanism files.
//!
//! Conventions and the paper's corrections are those of `docs/corrections.md`.
//! Units are SI throughout; angles in radians.

pub mod batch;
pub mod class;
pub mod coupling;
pub mod dynamics;
pub mod forward;
pub mod interference;
pub mod joints;
pub mod kinematics;
pub mod limits;
pub mod mechanism;
pub mod shapes;
pub mod vibration;

pub use class::{PoseClass, RailEnds};
pub use coupling::{
    AnalysisError, AnalysisOptions, Coupling, JointSpaceDynamics, StaticAnalysis, Warning,
};
pub use dynamics::{DynamicsError, InverseDynamics, Wrench, inverse_dynamics};
pub use forward::{ForwardError, ForwardOptions, ForwardSolution, forward_kinematics};
pub use joints::{Housings, JointAngles, JointLimits, JointViolation, LimitCosines};
pub use kinematics::{
    Kinematics, LegLimit, LegPlacement, Motion, Placement, Pose, PoseError, SecondOrder,
};
pub use limits::{Limit, PoseLimits, RealLimits};
pub use mechanism::{DriveLimits, Mechanism, MechanismError, SliderFriction};

use nalgebra::Matrix3;

/// J⁻¹, or `None` when J is singular or its inverse is not finite.
pub fn invert_jacobian(j: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    j.try_inverse()
        .filter(|inv| inv.iter().all(|x| x.is_finite()))
}
