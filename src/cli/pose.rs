//! `prsviz pose`: everything at one pose, as a table or JSON.

use std::fmt::Write as _;
use std::io::Write;

use anyhow::Result;

use super::args::PoseArgs;
use prsviz_core::export::pose::{PoseAnalysis, PoseReport};
use prsviz_core::human::Num;
use prsviz_core::model::{Coupling, Mechanism};

/// `pose`, resolved: the mechanism and the pose, analysed.
pub struct PoseConfig {
    mech: Mechanism,
    analysed: PoseAnalysis,
    json: bool,
}

impl PoseConfig {
    pub fn resolve(args: &PoseArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        let pose = args.pose.pose(&mech);
        let analysed = PoseAnalysis::at(&mech, pose, args.stiffness)?;
        Ok(Self {
            mech,
            analysed,
            json: args.json,
        })
    }

    pub fn run(self) -> Result<()> {
        let report = self.analysed.report(&self.mech);
        let text = if self.json {
            serde_json::to_string_pretty(&report)? + "\n"
        } else {
            pose_table(&self.mech, &report, &self.analysed.analysis.coupling)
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
    // Each value in 15 characters and a space: fixed to 9 decimals where that fits, else in
    // exponent form (M_i ≈ −4.6e7 kg at the singular stop does not run into its neighbour).
    let row = |s: &mut String, name: &str, v: [f64; 3]| {
        let f = |x| prsviz_core::human::fit(x, 9, 15);
        let _ = writeln!(s, "{name:<22}{:>16}{:>16}{:>16}", f(v[0]), f(v[1]), f(v[2]));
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
    // With limits in the mechanism file (docs/real-machine.md): the joints' angles, and what
    // the pose breaks (nothing is printed without them: the table is as it was).
    if let Some(l) = &r.limits {
        row(
            &mut s,
            "spherical angle (°)",
            [l.spherical1_deg, l.spherical2_deg, l.spherical3_deg],
        );
        row(
            &mut s,
            "revolute angle (°)",
            [l.revolute1_deg, l.revolute2_deg, l.revolute3_deg],
        );
        let j = &mech.joints;
        let range = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |v| Num(v).to_string());
        let _ = writeln!(
            s,
            "limits     spherical ≤ {}°, revolute {}° to {}°, force ≤ {} N",
            range(j.spherical_max_deg),
            range(j.revolute_min_deg),
            range(j.revolute_max_deg),
            range(mech.drives.force_max_n)
        );
        if let Some(c) = l.clearance_m {
            let _ = writeln!(
                s,
                "clearance  {} mm between {} ({} mm allowed)",
                Num(1e3 * c),
                l.closest_pair,
                Num(1e3 * mech.shapes.and_then(|f| f.clearance_m).unwrap_or(0.0))
            );
        }
        if l.limits_broken.is_empty() {
            let _ = writeln!(
                s,
                "limited by nothing: every joint, part and drive within its limit"
            );
        } else {
            let _ = writeln!(s, "limited by {}", l.limited_by);
            for broken in &l.limits_broken {
                let _ = writeln!(s, "  {broken}");
            }
        }
    }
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
