//! `prsviz crosstalk`: the crosstalk matrix at a held pose, as tables or JSON. The library's
//! [`CrosstalkReport`] computes it; this module checks the arguments and prints.

use std::fmt::Write as _;
use std::io::Write as _;

use anyhow::{Context, Result};

use super::args::CrosstalkArgs;
use prsviz_core::crosstalk::{Controller, CrosstalkReport, CrosstalkSettings};
use prsviz_core::human::Num;
use prsviz_core::limits::physical;
use prsviz_core::model::{Mechanism, Pose};
use prsviz_core::simulate::PdGains;
use prsviz_core::simulate::plan::{Spelling, check_gains};

/// `crosstalk`, resolved: the mechanism, the pose, the loop and the step.
pub struct CrosstalkConfig {
    mech: Mechanism,
    pose: Pose,
    gains: PdGains,
    step_m: f64,
    rise_secs: f64,
    controller: Controller,
    json: bool,
}

impl CrosstalkConfig {
    pub fn resolve(args: &CrosstalkArgs) -> Result<Self> {
        let mech = args.mechanism.load()?;
        check_gains("--kp", Some(args.kp), physical::MAX_STIFFNESS_N_PER_M)?;
        check_gains("--kd", Some(args.kd), physical::MAX_DAMPING_NS_PER_M)?;
        let model = args
            .controller_mechanism
            .as_deref()
            .map(Mechanism::from_file)
            .transpose()?;
        let controller = Controller::resolve(args.control, &mech, model, Spelling::Options)?;
        Ok(Self {
            controller,
            pose: args.pose.pose(&mech),
            mech,
            gains: PdGains {
                kp_n_per_m: args.kp,
                kd_ns_per_m: args.kd,
            },
            step_m: args.step,
            rise_secs: args.rise_time,
            json: args.json,
        })
    }

    pub fn run(self) -> Result<()> {
        let p = self.pose;
        let report = CrosstalkReport::at(
            &self.mech,
            p,
            &self.controller,
            &self.gains,
            self.step_m,
            &CrosstalkSettings::default().with_rise(self.rise_secs),
        )
        .with_context(|| {
            format!(
                "no crosstalk at α = {}°, β = {}°, z = {} m",
                Num(p.alpha_rad.to_degrees()),
                Num(p.beta_rad.to_degrees()),
                Num(p.z_m)
            )
        })?;
        prsviz_core::interrupt::check(|| "interrupted; nothing was printed".to_owned())?;
        let text = if self.json {
            serde_json::to_string_pretty(&report)? + "\n"
        } else {
            tables(&self.mech, &report)
        };
        std::io::stdout().write_all(text.as_bytes())?;
        Ok(())
    }
}

fn tables(mech: &Mechanism, r: &CrosstalkReport) -> String {
    let mut s = String::new();
    let fit = |x: f64| prsviz_core::human::fit(x, 3, 9);
    let _ = writeln!(
        s,
        "crosstalk of {} at α = {:.3}°, β = {:.3}°, z = {:.3} mm; K_p {} N/m, K_d {} N·s/m; step {} mm",
        mech.name,
        r.pose.alpha_rad.to_degrees(),
        r.pose.beta_rad.to_degrees(),
        r.pose.z_m * 1e3,
        prsviz_core::human::per_leg(&r.gains.kp_n_per_m, ","),
        prsviz_core::human::per_leg(&r.gains.kd_ns_per_m, ","),
        Num(r.step_m * 1e3)
    );
    if r.rise_secs > 0.0 {
        let _ = writeln!(
            s,
            "each set-point moves along the minimum-jerk profile over {} ms",
            Num(r.rise_secs * 1e3)
        );
    }
    if let Some(model) = &r.controller_mechanism {
        let _ = writeln!(
            s,
            "{} with the model `{model}`; held from rest at α = {:.6}°, β = {:.6}°, \
             z = {:.6} mm",
            match r.control {
                "decoupled" => "decoupled PD",
                _ => "computed torque",
            },
            r.start_pose.alpha_rad.to_degrees(),
            r.start_pose.beta_rad.to_degrees(),
            r.start_pose.z_m * 1e3
        );
    }
    let _ = writeln!(
        s,
        "row i: leg i's set-point stepped; the others' peak departure from where they stood, \
         and the stepped leg's overshoot [in brackets] (µm)"
    );
    let matrix = |s: &mut String, title: &str, m: &[[f64; 3]; 3], scale: f64, bracket: bool| {
        let _ = writeln!(
            s,
            "\n{title:<20}{:>11}{:>11}{:>11}",
            "leg 1", "leg 2", "leg 3"
        );
        for (i, row) in m.iter().enumerate() {
            let cells: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    let v = fit(v * scale);
                    if bracket && i == j {
                        format!("[{v}]")
                    } else {
                        v
                    }
                })
                .collect();
            let _ = writeln!(
                s,
                "  leg {} stepped    {:>11}{:>11}{:>11}",
                i + 1,
                cells[0],
                cells[1],
                cells[2]
            );
        }
    };
    matrix(&mut s, "simulated", &r.nonlinear_m, 1e6, true);
    matrix(&mut s, "linearised", &r.linear_m, 1e6, true);
    matrix(&mut s, "κ = |M_g(i,j)|/M_g(j,j)", &r.kappa, 1.0, false);
    let _ = writeln!(
        s,
        "\n{:<20}{:>11}{:>11}{:>11}",
        "ICI",
        fit(r.ici[0]),
        fit(r.ici[1]),
        fit(r.ici[2])
    );
    let _ = writeln!(
        s,
        "{:<20}{:>11}{:>11}{:>11}",
        "δ",
        fit(r.delta[0]),
        fit(r.delta[1]),
        fit(r.delta[2])
    );
    let slowest = r
        .poles_per_s
        .iter()
        .map(|p| -p[0])
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        s,
        "\neach step response ran {} ms, until the slowest mode (decay {} /s) fell to {} of its start",
        Num(r.duration_secs * 1e3),
        Num(slowest),
        Num(r.decay_fraction)
    );
    s
}
