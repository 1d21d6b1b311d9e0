//! Where the actuator forces τ come from: a reference motion and what the actuators do with it.

use nalgebra::Vector3;

use super::SimulationError;
use crate::model::dynamics::Wrench;
use crate::model::kinematics::Kinematics;
use crate::model::{Mechanism, Pose, inverse_dynamics, invert_jacobian};
use crate::trajectory::{Trajectory, TrajectoryFile, TrajectorySample};

/// The motion the actuators are asked to follow.
#[derive(Clone, Debug)]
pub enum Reference {
    /// A trajectory q0(t) with its exact derivatives (boxed: it is large beside a pose).
    Trajectory(Box<TrajectoryFile>),
    /// A pose held at rest.
    Hold(Pose),
}

impl Reference {
    pub fn sample(&self, t_secs: f64) -> TrajectorySample {
        match self {
            Reference::Trajectory(traj) => traj.sample(t_secs),
            Reference::Hold(pose) => TrajectorySample {
                t_secs,
                pose: *pose,
                q_dot: Vector3::zeros(),
                q_ddot: Vector3::zeros(),
            },
        }
    }

    /// The trajectory's duration; a held pose has none.
    pub fn duration_secs(&self) -> Option<f64> {
        match self {
            Reference::Trajectory(traj) => Some(traj.duration_secs()),
            Reference::Hold(_) => None,
        }
    }
}

/// Gains of the slider PD controllers, per slider, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains {
    /// Proportional gain K_p (N/m).
    pub kp_n_per_m: [f64; 3],
    /// Derivative gain K_d (N·s/m).
    pub kd_ns_per_m: [f64; 3],
}

/// The force a PD controller adds to its feedback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feedforward {
    /// The inverse-dynamics forces of the reference motion (computed torque without the
    /// feedback linearisation): a perfect model tracks the trajectory with zero error. At a held
    /// pose these are the static forces G_g.
    Reference,
    /// The static forces G_g = J⁻ᵀ G at the measured pose: gravity compensation.
    Gravity,
    /// Feedback alone; gravity then sags each slider by about G_g,i / K_p,i.
    None,
}

/// A step of one slider's set-point: from `at_secs` on, h_ref of `leg` is `delta_m` higher.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetpointStep {
    /// 0-based.
    pub leg: usize,
    pub delta_m: f64,
    pub at_secs: f64,
}

/// `LEG=DH@T`: leg 1, 2 or 3; DH in metres (or with `mm`); T in seconds (or with `s`), not
/// negative. The command line's `--step` and Python's steps given as text.
impl std::str::FromStr for SetpointStep {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let usage = || {
            format!("`{s}` is not a step: expected LEG=DH@T, e.g. `1=0.002@0.1` or `2=-1mm@0.05`")
        };
        let (leg, rest) = s.split_once('=').ok_or_else(usage)?;
        let (dh, t) = rest.split_once('@').ok_or_else(usage)?;
        let leg: usize = match leg.trim() {
            "1" => 0,
            "2" => 1,
            "3" => 2,
            other => return Err(format!("`{s}`: the leg must be 1, 2 or 3, got `{other}`")),
        };
        let dh = dh.trim();
        let delta_m = match dh.strip_suffix("mm") {
            Some(mm) => mm.trim().parse::<f64>().map(|v| v * 1e-3),
            None => dh.strip_suffix('m').unwrap_or(dh).trim().parse::<f64>(),
        }
        .map_err(|_| format!("`{s}`: `{dh}` is not a length (metres, or with `mm`)"))?;
        if !delta_m.is_finite() {
            return Err(format!("`{s}`: the step must be finite"));
        }
        let at_secs = time_secs(t)?;
        Ok(SetpointStep {
            leg,
            delta_m,
            at_secs,
        })
    }
}

fn time_secs(t: &str) -> Result<f64, String> {
    let s = t.trim().strip_suffix('s').unwrap_or(t.trim());
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number (the time)"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("`{s}`: the time must be finite and not negative"))
    }
}

/// What drives the sliders.
#[derive(Clone, Debug)]
pub enum Control {
    /// τ(t) from the inverse dynamics of the reference, applied whatever the motion does.
    OpenLoop,
    /// τ = τ_ff + K_p (h_ref − h) + K_d (ḣ_ref − ḣ) per slider.
    Pd {
        gains: PdGains,
        feedforward: Feedforward,
        steps: Vec<SetpointStep>,
    },
    /// τ = 0: the mechanism moves freely (under gravity, if the mechanism has it).
    Zero,
    /// Computed torque in slider coordinates, with the controller's own model of the
    /// mechanism: τ = M̂_g (ḧ_ref + K_d ė + K_p e) + Ĉ_g ḣ + Ĝ_g, e = h_ref − h (evaluated as the
    /// model's inverse dynamics at the measured state for the demanded q̈). With an exact
    /// model each leg's error obeys ë + K_d ė + K_p e = 0 alone: no crosstalk.
    ComputedTorque {
        gains: AccelerationGains,
        steps: Vec<SetpointStep>,
        /// The controller's model: the plant's geometry and gravity, its own masses and
        /// inertias ([`same_kinematics`]).
        model: Box<Mechanism>,
    },
}

/// The gains of computed torque's outer loop, per slider: K_p (1/s²) and K_d (1/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationGains {
    pub kp_per_s2: [f64; 3],
    pub kd_per_s: [f64; 3],
}

impl AccelerationGains {
    /// The acceleration gains that give each leg of computed torque the error dynamics slider
    /// PD with `gains` (N/m, N·s/m) would give it on its own inertia M_g,ii alone:
    /// K_p,i / M_g,ii and K_d,i / M_g,ii, with M_g from `joint_mass` (the model's at the
    /// reference's start). So `--kp 2000 --kd 4` means the same bandwidth for either control.
    pub fn matching(gains: &PdGains, joint_mass: &nalgebra::Matrix3<f64>) -> Self {
        Self {
            kp_per_s2: std::array::from_fn(|i| gains.kp_n_per_m[i] / joint_mass[(i, i)]),
            kd_per_s: std::array::from_fn(|i| gains.kd_ns_per_m[i] / joint_mass[(i, i)]),
        }
    }
}

/// Whether `model` moves as `plant` does: the same geometry and gravity (a controller's model
/// may differ in masses and inertias only; it reads the plant's sensors through its geometry).
pub fn same_kinematics(plant: &Mechanism, model: &Mechanism) -> bool {
    plant.geometry == model.geometry && plant.gravity_mps2 == model.gravity_mps2
}

/// A reference motion and the control that follows it.
#[derive(Clone, Debug)]
pub struct Actuation {
    pub reference: Reference,
    pub control: Control,
}

/// A held pose's kinematics and feedforward forces, made once per simulation.
#[derive(Clone, Copy, Debug)]
pub(super) struct HeldReference {
    kinematics: Kinematics,
    forces_n: Vector3<f64>,
}

/// The forces of one evaluation with the references they were computed for.
pub(super) struct Drive {
    pub forces_n: Vector3<f64>,
    pub reference_heights_m: Vector3<f64>,
    pub reference_rates_mps: Vector3<f64>,
}

impl Actuation {
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The set-point steps of a PD control (none otherwise).
    pub fn steps(&self) -> &[SetpointStep] {
        match &self.control {
            Control::Pd { steps, .. } | Control::ComputedTorque { steps, .. } => steps,
            _ => &[],
        }
    }

    /// Whether the reference's inverse dynamics gives a force (its kinematics alone otherwise).
    fn feeds_forward(&self) -> bool {
        match &self.control {
            Control::OpenLoop => true,
            Control::Pd { feedforward, .. } => *feedforward == Feedforward::Reference,
            Control::Zero | Control::ComputedTorque { .. } => false,
        }
    }

    /// The reference's kinematics at the sample `s`, and its inverse-dynamics forces where a
    /// force comes from them (zero otherwise).
    fn reference_at(
        &self,
        mech: &Mechanism,
        s: &TrajectorySample,
        wrench: Option<&Wrench>,
    ) -> Result<(Kinematics, Vector3<f64>), crate::model::DynamicsError> {
        if self.feeds_forward() {
            let d = inverse_dynamics(mech, s.pose, &s.q_dot, &s.q_ddot, wrench)?;
            Ok((d.kinematics, d.forces_n))
        } else {
            Ok((Kinematics::at(mech, s.pose)?, Vector3::zeros()))
        }
    }

    /// The reference made once when it is a held pose (the same at every time), for
    /// [`Actuation::forces`]; `None` for a trajectory.
    pub(super) fn held(
        &self,
        mech: &Mechanism,
        wrench: Option<&Wrench>,
    ) -> Result<Option<HeldReference>, crate::model::DynamicsError> {
        match self.reference {
            Reference::Hold(_) => {
                let (kinematics, forces_n) =
                    self.reference_at(mech, &self.reference.sample(0.0), wrench)?;
                Ok(Some(HeldReference {
                    kinematics,
                    forces_n,
                }))
            }
            Reference::Trajectory(_) => Ok(None),
        }
    }

    /// τ at time t and the measured state `kin`, q̇0; `gravity` is G(q0) there.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn forces(
        &self,
        mech: &Mechanism,
        t: f64,
        kin: &Kinematics,
        q_dot: &Vector3<f64>,
        gravity: &Vector3<f64>,
        wrench: Option<&Wrench>,
        offsets_m: &[f64; 3],
        held: Option<&HeldReference>,
    ) -> Result<Drive, SimulationError> {
        let s = self.reference.sample(t);
        let reference_error = |error| SimulationError::Reference { t_secs: t, error };
        // A held reference is the same at every evaluation: made once, by the simulator.
        let (ref_kin, reference_forces) = match held {
            Some(h) => (h.kinematics, h.forces_n),
            None => self
                .reference_at(mech, &s, wrench)
                .map_err(reference_error)?,
        };
        let mut reference_heights_m = ref_kin.slider_heights_m();
        let reference_rates_mps = ref_kin.jacobian * s.q_dot;
        let forces_n = match &self.control {
            Control::OpenLoop => reference_forces,
            Control::Zero => Vector3::zeros(),
            Control::ComputedTorque { gains, model, .. } => {
                reference_heights_m += Vector3::from(*offsets_m);
                // ḧ_ref = J q̈_ref + q̇_refᵀ H q̇_ref of the reference motion (zero when held).
                let ref_second = ref_kin.second_order(mech);
                let ref_biases = ref_kin.biases(&ref_second, &s.q_dot);
                let reference_accel = ref_kin.jacobian * s.q_ddot
                    + Vector3::from_fn(|i, _| ref_biases.legs[i].slider);
                let h = kin.slider_heights_m();
                let h_dot = kin.jacobian * q_dot;
                let demanded = Vector3::from_fn(|i, _| {
                    reference_accel[i]
                        + gains.kd_per_s[i] * (reference_rates_mps[i] - h_dot[i])
                        + gains.kp_per_s2[i] * (reference_heights_m[i] - h[i])
                });
                // q̈ for that ḧ at the measured state, then the model's forces for it.
                let biases = kin.biases(&kin.second_order(mech), q_dot);
                let bias = Vector3::from_fn(|i, _| biases.legs[i].slider);
                let j_inv = invert_jacobian(&kin.jacobian).ok_or_else(|| {
                    reference_error(crate::model::DynamicsError::SingularJacobian {
                        det_j: kin.jacobian.determinant(),
                    })
                })?;
                let q_ddot = j_inv * (demanded - bias);
                inverse_dynamics(model, kin.pose, q_dot, &q_ddot, wrench)
                    .map_err(reference_error)?
                    .forces_n
            }
            Control::Pd {
                gains, feedforward, ..
            } => {
                reference_heights_m += Vector3::from(*offsets_m);
                let feed = match feedforward {
                    Feedforward::Reference => reference_forces,
                    Feedforward::Gravity => invert_jacobian(&kin.jacobian)
                        .map(|j_inv| j_inv.tr_mul(gravity))
                        .unwrap_or_else(Vector3::zeros),
                    Feedforward::None => Vector3::zeros(),
                };
                let h = kin.slider_heights_m();
                let h_dot = kin.jacobian * q_dot;
                Vector3::from_fn(|i, _| {
                    feed[i]
                        + gains.kp_n_per_m[i] * (reference_heights_m[i] - h[i])
                        + gains.kd_ns_per_m[i] * (reference_rates_mps[i] - h_dot[i])
                })
            }
        };
        Ok(Drive {
            forces_n,
            reference_heights_m,
            reference_rates_mps,
        })
    }
}
