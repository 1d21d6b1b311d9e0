//! `prsviz pose`: everything at one pose, as a table or JSON.

use std::fmt::Write as _;
use std::io::Write;

use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::args::PoseArgs;
use crate::human::Num;
use crate::model::vibration::{NaturalModes, natural_modes};
use crate::model::{AnalysisOptions, Coupling, Mechanism, StaticAnalysis};

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Everything `pose` reports, for JSON.
#[derive(Serialize)]
struct PoseReport {
    mechanism: String,
    alpha_rad: f64,
    beta_rad: f64,
    z_m: f64,
    x_m: f64,
    y_m: f64,
    gamma_rad: f64,
    slider_heights_m: [f64; 3],
    link_angles_rad: [f64; 3],
    platform_points_m: [[f64; 3]; 3],
    sliders_m: [[f64; 3]; 3],
    jacobian: [[f64; 3]; 3],
    det_j: f64,
    mass_matrix: [[f64; 3]; 3],
    joint_mass_matrix: [[f64; 3]; 3],
    gravity: [f64; 3],
    static_forces_n: [f64; 3],
    delta: [f64; 3],
    ici: [f64; 3],
    dominance_kg: [f64; 3],
    near_singular: bool,
    beyond_singularity: bool,
    dominance_fails: [bool; 3],
    ici_valid: bool,
    /// With an actuator stiffness: det(K − ω² M_g) = 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    natural_modes: Option<ModesReport>,
}

/// The natural frequencies and mode shapes, for JSON.
#[derive(Serialize)]
struct ModesReport {
    stiffness_n_per_m: [f64; 3],
    /// Ascending.
    frequencies_hz: [f64; 3],
    omega_rad_s: [f64; 3],
    /// `mode_shapes[k]` is mode k's slider travel (δh_1, δh_2, δh_3), largest component +1.
    mode_shapes: [[f64; 3]; 3],
}

impl PoseReport {
    fn new(mech: &Mechanism, a: &StaticAnalysis, modes: Option<([f64; 3], NaturalModes)>) -> Self {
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

/// The JSON of `prsviz pose --json` for `pose` (with natural frequencies when `stiffness` is
/// given, or the mechanism has one): what the Python package's `pose` returns.
pub fn pose_json(
    mech: &Mechanism,
    pose: crate::model::Pose,
    stiffness: Option<[f64; 3]>,
) -> Result<String> {
    let config = PoseConfig::of(mech.clone(), pose, stiffness, true)?;
    let report = PoseReport::new(&config.mech, &config.analysis, config.modes);
    Ok(serde_json::to_string_pretty(&report)? + "\n")
}

/// `pose`, resolved: the mechanism and the pose, analysed.
pub struct PoseConfig {
    mech: Mechanism,
    analysis: StaticAnalysis,
    modes: Option<([f64; 3], NaturalModes)>,
    json: bool,
}

impl PoseConfig {
    pub fn resolve(args: &PoseArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let pose = args.pose.pose(&mech);
        Self::of(mech, pose, args.stiffness, args.json)
    }

    fn of(
        mech: Mechanism,
        pose: crate::model::Pose,
        stiffness: Option<[f64; 3]>,
        json: bool,
    ) -> Result<Self> {
        let analysis =
            StaticAnalysis::at(&mech, pose, &AnalysisOptions::default()).with_context(|| {
                format!(
                    "pose α = {} rad ({}°), β = {} rad ({}°), z = {} m is not usable",
                    Num(pose.alpha_rad),
                    Num(pose.alpha_rad.to_degrees()),
                    Num(pose.beta_rad),
                    Num(pose.beta_rad.to_degrees()),
                    Num(pose.z_m)
                )
            })?;
        let stiffness = stiffness.or(mech.actuator_stiffness_n_per_m.map(|k| [k; 3]));
        let modes = stiffness
            .map(|k| {
                natural_modes(&analysis.joint_mass, k)
                    .map(|m| (k, m))
                    .context("no natural frequencies at this pose")
            })
            .transpose()?;
        Ok(Self {
            mech,
            analysis,
            modes,
            json,
        })
    }

    pub fn run(self) -> Result<()> {
        let report = PoseReport::new(&self.mech, &self.analysis, self.modes);
        let text = if self.json {
            serde_json::to_string_pretty(&report)? + "\n"
        } else {
            pose_table(&self.mech, &report, &self.analysis.coupling)
        };
        std::io::stdout().write_all(text.as_bytes())?;
        Ok(())
    }
}

fn matrix_lines(out: &mut String, title: &str, m: &[[f64; 3]; 3]) {
    let _ = writeln!(out, "{title}");
    for row in m {
        let _ = writeln!(
            out,
            "  [{:>14.6e} {:>14.6e} {:>14.6e} ]",
            row[0], row[1], row[2]
        );
    }
}

fn pose_table(mech: &Mechanism, r: &PoseReport, coupling: &Coupling) -> String {
    let mut s = String::new();
    let deg = f64::to_degrees;
    let theta = mech.geometry.rail_inclination_deg;
    if mech.geometry.rails_vertical() {
        let _ = writeln!(s, "mechanism  {}", mech.name);
    } else {
        let _ = writeln!(
            s,
            "mechanism  {}   (rails at θ = {theta}° from the base; h is travel along the rail)",
            mech.name
        );
    }
    let _ = writeln!(
        s,
        "pose       α = {:.9} rad ({:.4}°)   β = {:.9} rad ({:.4}°)   z = {:.9} m",
        r.alpha_rad,
        deg(r.alpha_rad),
        r.beta_rad,
        deg(r.beta_rad),
        r.z_m
    );
    let _ = writeln!(
        s,
        "parasitic  x = {:.6e} m   y = {:.6e} m   γ = {:.6e} rad ({:.4}°)",
        r.x_m,
        r.y_m,
        r.gamma_rad,
        deg(r.gamma_rad)
    );
    let _ = writeln!(s, "\n{:<22}{:>16}{:>16}{:>16}", "leg", 1, 2, 3);
    let row = |s: &mut String, name: &str, v: [f64; 3]| {
        let _ = writeln!(s, "{name:<22}{:>16.9}{:>16.9}{:>16.9}", v[0], v[1], v[2]);
    };
    let travel = if mech.geometry.rails_vertical() {
        "slider h (m)"
    } else {
        "slider travel h (m)"
    };
    row(&mut s, travel, r.slider_heights_m);
    row(&mut s, "link angle (°)", r.link_angles_rad.map(deg));
    row(&mut s, "static force τ (N)", r.static_forces_n);
    row(&mut s, "δ", r.delta);
    row(&mut s, "ICI", r.ici);
    row(&mut s, "M_i (kg)", r.dominance_kg);
    s.push('\n');
    matrix_lines(&mut s, "J = ∂h/∂(α, β, z)  (m/rad, m/rad, 1)", &r.jacobian);
    let home = if mech.geometry.rails_vertical() {
        "(3√3/2) r²"
    } else {
        "(3√3/2) r² (l_z / l·e)³"
    };
    let _ = writeln!(
        s,
        "det J = {:.9e} m²   (home value {home} = {:.9e})\n",
        r.det_j,
        mech.home_det_j()
    );
    matrix_lines(
        &mut s,
        "M  (generalised mass matrix, q0 = α, β, z)",
        &r.mass_matrix,
    );
    s.push('\n');
    matrix_lines(
        &mut s,
        "M_g = J⁻ᵀ M J⁻¹  (joint space, kg)",
        &r.joint_mass_matrix,
    );
    s.push('\n');
    if let Some(m) = &r.natural_modes {
        let k = m.stiffness_n_per_m;
        let _ = writeln!(
            s,
            "natural frequencies, det(K − ω² M_g) = 0 with K = diag({}, {}, {}) N/m",
            Num(k[0]),
            Num(k[1]),
            Num(k[2])
        );
        let _ = writeln!(
            s,
            "  {:<8}{:>14}{:>14}   {:>10}{:>10}{:>10}",
            "mode", "f (Hz)", "ω (rad/s)", "δh_1", "δh_2", "δh_3"
        );
        // Components at rounding level (the symmetric modes' zeros) print as 0, not −0.000000.
        let clean = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x };
        for j in 0..3 {
            let v = m.mode_shapes[j].map(clean);
            let _ = writeln!(
                s,
                "  {:<8}{:>14.6}{:>14.6}   {:>10.6}{:>10.6}{:>10.6}",
                j + 1,
                m.frequencies_hz[j],
                m.omega_rad_s[j],
                v[0],
                v[1],
                v[2]
            );
        }
        s.push('\n');
    }
    if r.ici_valid {
        let _ = writeln!(
            s,
            "status     ICI valid: J regular and M_i > 0 for every leg"
        );
    }
    for w in coupling.warnings() {
        let _ = writeln!(s, "WARNING    {w}");
    }
    s
}
