//! The report of `prsviz pose`: everything at one pose, in the shape of its JSON (the command
//! line prints it as JSON or as a table; Python's `pose` returns it).

use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::human::Num;
use crate::model::vibration::{NaturalModes, natural_modes};
use crate::model::{AnalysisOptions, Mechanism, Pose, StaticAnalysis};

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Everything `pose` reports, for JSON.
#[derive(Serialize)]
pub struct PoseReport {
    pub mechanism: String,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub z_m: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub gamma_rad: f64,
    pub slider_heights_m: [f64; 3],
    pub link_angles_rad: [f64; 3],
    pub platform_points_m: [[f64; 3]; 3],
    pub sliders_m: [[f64; 3]; 3],
    pub jacobian: [[f64; 3]; 3],
    pub det_j: f64,
    pub mass_matrix: [[f64; 3]; 3],
    pub joint_mass_matrix: [[f64; 3]; 3],
    pub gravity: [f64; 3],
    pub static_forces_n: [f64; 3],
    pub delta: [f64; 3],
    pub ici: [f64; 3],
    pub dominance_kg: [f64; 3],
    pub near_singular: bool,
    pub beyond_singularity: bool,
    pub dominance_fails: [bool; 3],
    pub ici_valid: bool,
    /// With an actuator stiffness: det(K − ω² M_g) = 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub natural_modes: Option<ModesReport>,
}

/// The natural frequencies and mode shapes, for JSON.
#[derive(Serialize)]
pub struct ModesReport {
    pub stiffness_n_per_m: [f64; 3],
    /// Ascending.
    pub frequencies_hz: [f64; 3],
    pub omega_rad_s: [f64; 3],
    /// `mode_shapes[k]` is mode k's slider travel (δh_1, δh_2, δh_3), largest component +1.
    pub mode_shapes: [[f64; 3]; 3],
}

impl PoseReport {
    /// The report of an analysed pose, with its natural modes when there are any.
    pub fn new(
        mech: &Mechanism,
        a: &StaticAnalysis,
        modes: Option<([f64; 3], NaturalModes)>,
    ) -> Self {
        let k = &a.kinematics;
        let c = &a.coupling;
        Self {
            mechanism: mech.name.clone(),
            alpha_rad: k.pose.alpha_rad,
            beta_rad: k.pose.beta_rad,
            z_m: k.pose.z_m,
            // `+ 0.0` turns the −0 of the home pose into 0.
            x_m: k.platform.x_m + 0.0,
            y_m: k.platform.y_m + 0.0,
            gamma_rad: k.platform.gamma_rad + 0.0,
            slider_heights_m: arr(&k.slider_heights_m()),
            link_angles_rad: std::array::from_fn(|i| k.legs[i].link_angle_rad(&mech.legs()[i])),
            platform_points_m: k.legs.map(|l| arr(&l.platform_point_m)),
            sliders_m: k.legs.map(|l| arr(&l.slider_m)),
            jacobian: rows(&k.jacobian),
            det_j: c.det_j,
            mass_matrix: rows(&a.mass_matrix),
            joint_mass_matrix: rows(&a.joint_mass),
            gravity: arr(&a.gravity),
            static_forces_n: arr(&a.joint_gravity),
            delta: c.delta,
            ici: c.ici,
            dominance_kg: c.dominance_kg,
            near_singular: c.near_singular,
            beyond_singularity: c.beyond_singularity,
            dominance_fails: std::array::from_fn(|i| c.dominance_fails(i)),
            ici_valid: c.is_valid(),
            natural_modes: modes.map(|(k, m)| ModesReport {
                stiffness_n_per_m: k,
                frequencies_hz: m.frequencies_hz(),
                omega_rad_s: m.omega_rad_s,
                mode_shapes: std::array::from_fn(|j| m.shape(j)),
            }),
        }
    }
}

/// A pose analysed for `pose`: the static analysis and, with a stiffness (given, or the
/// mechanism's), the natural modes.
pub struct PoseAnalysis {
    pub analysis: StaticAnalysis,
    pub modes: Option<([f64; 3], NaturalModes)>,
}

impl PoseAnalysis {
    /// Analyses `pose`; an unusable pose is an error that names it.
    pub fn at(mech: &Mechanism, pose: Pose, stiffness: Option<[f64; 3]>) -> Result<Self> {
        let analysis =
            StaticAnalysis::at(mech, pose, &AnalysisOptions::default()).with_context(|| {
                format!(
                    "pose α = {} rad ({}°), β = {} rad ({}°), z = {} m is not usable",
                    Num(pose.alpha_rad),
                    Num(pose.alpha_rad.to_degrees()),
                    Num(pose.beta_rad),
                    Num(pose.beta_rad.to_degrees()),
                    Num(pose.z_m)
                )
            })?;
        if let Some(k) = stiffness {
            for k in k {
                crate::limits::within(
                    "a stiffness",
                    k,
                    f64::MIN_POSITIVE,
                    crate::limits::physical::MAX_STIFFNESS_N_PER_M,
                    "N/m",
                )
                .map_err(anyhow::Error::msg)?;
            }
        }
        let stiffness = stiffness.or(mech.actuator_stiffness_n_per_m.map(|k| [k; 3]));
        let modes = stiffness
            .map(|k| {
                natural_modes(&analysis.joint_mass, k)
                    .map(|m| (k, m))
                    .context("no natural frequencies at this pose")
            })
            .transpose()?;
        Ok(Self { analysis, modes })
    }

    /// The report of this analysis.
    pub fn report(&self, mech: &Mechanism) -> PoseReport {
        PoseReport::new(mech, &self.analysis, self.modes)
    }
}

/// The JSON of `prsviz pose --json` for `pose` (with natural frequencies when `stiffness` is
/// given, or the mechanism has one): what the Python package's `pose` returns.
pub fn pose_json(mech: &Mechanism, pose: Pose, stiffness: Option<[f64; 3]>) -> Result<String> {
    let report = PoseAnalysis::at(mech, pose, stiffness)?.report(mech);
    Ok(serde_json::to_string_pretty(&report)? + "\n")
}
