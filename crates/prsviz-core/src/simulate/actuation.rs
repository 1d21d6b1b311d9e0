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

impl PdGains {
    /// Slider PD's forces at the measured state `kin`, q̇: `feed` + K_p (h_ref − h) +
    /// K_d (ḣ_ref − ḣ), leg by leg.
    fn forces(
        &self,
        feed: &Vector3<f64>,
        reference_heights_m: &Vector3<f64>,
        reference_rates_mps: &Vector3<f64>,
        kin: &Kinematics,
        q_dot: &Vector3<f64>,
    ) -> Vector3<f64> {
        let h = kin.slider_heights_m();
        let h_dot = kin.jacobian * q_dot;
        Vector3::from_fn(|i, _| {
            feed[i]
                + self.kp_n_per_m[i] * (reference_heights_m[i] - h[i])
                + self.kd_ns_per_m[i] * (reference_rates_mps[i] - h_dot[i])
        })
    }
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

/// A move of one slider's set-point: from `at_secs` on, h_ref of `leg` rises by `delta_m`,
/// at once (`rise_secs` = 0, a step) or over `rise_secs` along the minimum-jerk profile
/// ([`minimum_jerk`]), whose rate and acceleration are zero at both ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetpointStep {
    /// 0-based.
    pub leg: usize,
    pub delta_m: f64,
    pub at_secs: f64,
    /// 0 for a step.
    pub rise_secs: f64,
}

/// The minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ on u ∈ [0, 1], with s′(u) and s″(u):
/// from 0 to 1 with zero rate and acceleration at both ends (the smoothest move a drive
/// is commonly given; its jerk is finite, so its force feedforward is continuous).
pub fn minimum_jerk(u: f64) -> [f64; 3] {
    let u = u.clamp(0.0, 1.0);
    let (u2, u3) = (u * u, u * u * u);
    [
        u3 * (10.0 - 15.0 * u + 6.0 * u2),
        30.0 * u2 * (1.0 - 2.0 * u + u2),
        60.0 * u * (1.0 - 3.0 * u + 2.0 * u2),
    ]
}

/// A set-point's offset at one time: height (m), rate (m/s) and acceleration (m/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Offset {
    pub height_m: f64,
    pub rate_mps: f64,
    pub acceleration_mps2: f64,
}

impl SetpointStep {
    /// When the move is complete.
    pub fn end_secs(&self) -> f64 {
        self.at_secs + self.rise_secs
    }

    /// Its offset of the set-point at `t_secs` (none before it starts).
    pub fn offset_at(&self, t_secs: f64) -> Offset {
        if t_secs < self.at_secs {
            return Offset::default();
        }
        if self.rise_secs <= 0.0 || t_secs >= self.end_secs() {
            return Offset {
                height_m: self.delta_m,
                ..Offset::default()
            };
        }
        let t = self.rise_secs;
        let [s, ds, dds] = minimum_jerk((t_secs - self.at_secs) / t);
        Offset {
            height_m: self.delta_m * s,
            rate_mps: self.delta_m * ds / t,
            acceleration_mps2: self.delta_m * dds / (t * t),
        }
    }
}

/// The three set-points' offsets at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Offsets {
    pub heights_m: Vector3<f64>,
    pub rates_mps: Vector3<f64>,
    pub accelerations_mps2: Vector3<f64>,
}

impl Offsets {
    /// Steps already complete (`settled_m`) plus the moves under way at `t_secs`.
    #[inline]
    pub fn at(settled_m: &[f64; 3], moving: &[SetpointStep], t_secs: f64) -> Self {
        let mut o = Self {
            heights_m: Vector3::from(*settled_m),
            ..Self::default()
        };
        for m in moving {
            let v = m.offset_at(t_secs);
            o.heights_m[m.leg] += v.height_m;
            o.rates_mps[m.leg] += v.rate_mps;
            o.accelerations_mps2[m.leg] += v.acceleration_mps2;
        }
        o
    }
}

/// `LEG=DH@T` or `LEG=DH@T~R`: leg 1, 2 or 3; DH in metres (or with `mm`); T in seconds (or
/// with `s` or `ms`), not negative; R the rise time, the same way (a step without it). The
/// command line's `--step` and Python's steps given as text.
impl std::str::FromStr for SetpointStep {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let usage = || {
            format!(
                "`{s}` is not a step: expected LEG=DH@T or LEG=DH@T~RISE, e.g. `1=0.002@0.1`, \
                 `2=-1mm@0.05` or `1=1mm@0~20ms`"
            )
        };
        let (leg, rest) = s.split_once('=').ok_or_else(usage)?;
        let (dh, t) = rest.split_once('@').ok_or_else(usage)?;
        let (t, rise) = match t.split_once('~') {
            Some((t, r)) => (t, Some(r)),
            None => (t, None),
        };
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
        let rise_secs = rise.map(time_secs).transpose()?.unwrap_or(0.0);
        Ok(SetpointStep {
            leg,
            delta_m,
            at_secs,
            rise_secs,
        })
    }
}

/// Seconds, or with `s` or `ms`, finite and not negative (a step's time, a rise time).
pub fn time_secs(t: &str) -> Result<f64, String> {
    let t = t.trim();
    let (s, scale) = match t.strip_suffix("ms") {
        Some(ms) => (ms, 1e-3),
        None => (t.strip_suffix('s').unwrap_or(t), 1.0),
    };
    let v: f64 = s
        .trim()
        .parse::<f64>()
        .map(|v| v * scale)
        .map_err(|_| format!("`{t}` is not a number (a time, in s or ms)"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("`{t}`: the time must be finite and not negative"))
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
    /// Slider PD with inertia decoupling, the cheap fix a drive engineer tries first:
    /// τ_j = τ̂_s,j + K_p,j e_j + K_d,j ė_j + Σ_{k≠j} M̂_g(j,k) ḧ_ref,k, with τ̂_s the model's
    /// static forces (gravity and the known wrench) and M̂_g its joint-space inertia, both at
    /// the reference pose, and ḧ_ref the set-points' accelerations (the reference motion's and
    /// the moves'). Only the off-diagonal inertia is fed forward: each leg's own stays with
    /// its PD, as a drive tuned alone has it.
    Decoupled {
        gains: PdGains,
        steps: Vec<SetpointStep>,
        /// The controller's model, as computed torque's.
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
    /// Decoupled control's model terms there.
    decoupling: Option<Decoupling>,
}

/// What decoupled control takes from its model at the reference pose.
#[derive(Clone, Copy, Debug)]
struct Decoupling {
    /// M̂_g with its diagonal zeroed.
    off_diagonal: nalgebra::Matrix3<f64>,
    /// τ̂_s: the model's static forces (gravity and the known wrench).
    static_forces_n: Vector3<f64>,
}

impl Decoupling {
    fn at(
        model: &Mechanism,
        kin: &Kinematics,
        wrench: Option<&Wrench>,
    ) -> Result<Self, crate::model::DynamicsError> {
        let zero = Vector3::zeros();
        let static_forces_n = inverse_dynamics(model, kin.pose, &zero, &zero, wrench)?.forces_n;
        let j_inv = invert_jacobian(&kin.jacobian).ok_or(
            crate::model::DynamicsError::SingularJacobian {
                det_j: kin.jacobian.determinant(),
            },
        )?;
        let m = crate::model::dynamics::mass_matrix(model, kin);
        let mut off_diagonal = j_inv.tr_mul(&(m * j_inv));
        off_diagonal.fill_diagonal(0.0);
        Ok(Self {
            off_diagonal,
            static_forces_n,
        })
    }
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
            Control::Pd { steps, .. }
            | Control::ComputedTorque { steps, .. }
            | Control::Decoupled { steps, .. } => steps,
            _ => &[],
        }
    }

    /// Whether the reference's inverse dynamics gives a force (its kinematics alone otherwise).
    fn feeds_forward(&self) -> bool {
        match &self.control {
            Control::OpenLoop => true,
            Control::Pd { feedforward, .. } => *feedforward == Feedforward::Reference,
            Control::Zero | Control::ComputedTorque { .. } | Control::Decoupled { .. } => false,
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
                let decoupling = match &self.control {
                    Control::Decoupled { model, .. } => {
                        Some(Decoupling::at(model, &kinematics, wrench)?)
                    }
                    _ => None,
                };
                Ok(Some(HeldReference {
                    kinematics,
                    forces_n,
                    decoupling,
                }))
            }
            Reference::Trajectory(_) => Ok(None),
        }
    }

    /// τ at time t and the measured state `kin`, q̇0.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn forces(
        &self,
        mech: &Mechanism,
        t: f64,
        kin: &Kinematics,
        q_dot: &Vector3<f64>,
        wrench: Option<&Wrench>,
        offsets: &Offsets,
        held: Option<&HeldReference>,
    ) -> Result<Drive, SimulationError> {
        let s = self.reference.sample(t);
        let reference_error = |error| SimulationError::Reference { t_secs: t, error };
        // A held reference is the same at every evaluation: made once, by the simulator.
        // Borrowed, not copied: Kinematics is a kilobyte, and this runs at every evaluation.
        let computed;
        let (ref_kin, reference_forces) = match held {
            Some(h) => (&h.kinematics, h.forces_n),
            None => {
                computed = self
                    .reference_at(mech, &s, wrench)
                    .map_err(reference_error)?;
                (&computed.0, computed.1)
            }
        };
        let mut reference_heights_m = ref_kin.slider_heights_m();
        let mut reference_rates_mps = ref_kin.jacobian * s.q_dot;
        // ḧ_ref = J q̈_ref + q̇_refᵀ H q̇_ref of the reference motion (zero when held), plus the
        // set-point moves'.
        let reference_accel = || {
            let moves = offsets.accelerations_mps2;
            if held.is_some() {
                return moves;
            }
            let ref_biases = ref_kin.biases_direct(mech, &s.q_dot);
            ref_kin.jacobian * s.q_ddot + Vector3::from_fn(|i, _| ref_biases.legs[i].slider) + moves
        };
        if !matches!(self.control, Control::OpenLoop | Control::Zero) {
            reference_heights_m += offsets.heights_m;
            reference_rates_mps += offsets.rates_mps;
        }
        let forces_n = match &self.control {
            Control::OpenLoop => reference_forces,
            Control::Zero => Vector3::zeros(),
            Control::ComputedTorque { gains, model, .. } => {
                let reference_accel = reference_accel();
                let h = kin.slider_heights_m();
                let h_dot = kin.jacobian * q_dot;
                let demanded = Vector3::from_fn(|i, _| {
                    reference_accel[i]
                        + gains.kd_per_s[i] * (reference_rates_mps[i] - h_dot[i])
                        + gains.kp_per_s2[i] * (reference_heights_m[i] - h[i])
                });
                // q̈ for that ḧ at the measured state, then the model's forces for it.
                let biases = kin.biases_direct(mech, q_dot);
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
            Control::Decoupled { gains, model, .. } => {
                let decoupling = match held.and_then(|h| h.decoupling) {
                    Some(d) => d,
                    None => Decoupling::at(model, ref_kin, wrench).map_err(reference_error)?,
                };
                let feed = decoupling.static_forces_n + decoupling.off_diagonal * reference_accel();
                gains.forces(
                    &feed,
                    &reference_heights_m,
                    &reference_rates_mps,
                    kin,
                    q_dot,
                )
            }
            Control::Pd {
                gains, feedforward, ..
            } => {
                let feed = match feedforward {
                    Feedforward::Reference => reference_forces,
                    Feedforward::Gravity => invert_jacobian(&kin.jacobian)
                        .map(|j_inv| {
                            j_inv.tr_mul(&crate::model::dynamics::gravity_vector(mech, kin))
                        })
                        .unwrap_or_else(Vector3::zeros),
                    Feedforward::None => Vector3::zeros(),
                };
                gains.forces(
                    &feed,
                    &reference_heights_m,
                    &reference_rates_mps,
                    kin,
                    q_dot,
                )
            }
        };
        Ok(Drive {
            forces_n,
            reference_heights_m,
            reference_rates_mps,
        })
    }
}
