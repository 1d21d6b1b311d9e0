//! The rows of `prsviz export`: one sample of a trajectory with everything the model computes.

use anyhow::{Result, anyhow};
use serde::{Deserialize, Serialize};

use crate::model::coupling::JointMass;
use crate::model::{AnalysisOptions, Mechanism, inverse_dynamics};
use crate::trajectory::{Trajectory, TrajectoryFile};

/// A row of the export CSV.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportRecord {
    pub t: f64,
    pub alpha: f64,
    pub beta: f64,
    pub z: f64,
    pub x: f64,
    pub y: f64,
    pub gamma: f64,
    pub h1: f64,
    pub h2: f64,
    pub h3: f64,
    pub hd1: f64,
    pub hd2: f64,
    pub hd3: f64,
    pub hdd1: f64,
    pub hdd2: f64,
    pub hdd3: f64,
    pub tau1: f64,
    pub tau2: f64,
    pub tau3: f64,
    pub ici1: f64,
    pub ici2: f64,
    pub ici3: f64,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    #[serde(rename = "detJ")]
    pub det_j: f64,
}

/// The export CSV's first columns, exactly as documented.
pub const EXPORT_COLUMNS: &str = "t,alpha,beta,z,x,y,gamma,h1,h2,h3,hd1,hd2,hd3,hdd1,hdd2,hdd3,\
tau1,tau2,tau3,ici1,ici2,ici3,m1,m2,m3,detJ";

impl ExportRecord {
    /// The row of `traj` at time t: kinematics, slider motion, dynamic forces and coupling.
    pub fn at(mech: &Mechanism, traj: &TrajectoryFile, t: f64) -> Result<ExportRecord> {
        let s = traj.sample(t);
        let d = inverse_dynamics(mech, s.pose, &s.q_dot, &s.q_ddot, None)
            .map_err(|e| anyhow!("t = {t} s: {e}"))?;
        // The inverse dynamics has M already; only M_g and the coupling remain.
        let a = JointMass::with_mass_matrix(
            mech,
            &d.kinematics,
            d.mass_matrix,
            &AnalysisOptions::default(),
        )
        .map_err(|e| anyhow!("t = {t} s: {e}"))?;
        let k = &d.kinematics;
        let h = k.slider_heights_m();
        let hd = d.motion.slider_velocities_mps();
        let hdd = d.motion.slider_accelerations_mps2();
        let c = &a.coupling;
        Ok(ExportRecord {
            t,
            alpha: s.pose.alpha_rad,
            beta: s.pose.beta_rad,
            z: s.pose.z_m,
            // `+ 0.0` turns a −0 into 0.
            x: k.platform.x_m + 0.0,
            y: k.platform.y_m + 0.0,
            gamma: k.platform.gamma_rad + 0.0,
            h1: h.x,
            h2: h.y,
            h3: h.z,
            hd1: hd.x,
            hd2: hd.y,
            hd3: hd.z,
            hdd1: hdd.x,
            hdd2: hdd.y,
            hdd3: hdd.z,
            tau1: d.forces_n.x,
            tau2: d.forces_n.y,
            tau3: d.forces_n.z,
            ici1: c.ici[0],
            ici2: c.ici[1],
            ici3: c.ici[2],
            m1: c.dominance_kg[0],
            m2: c.dominance_kg[1],
            m3: c.dominance_kg[2],
            det_j: c.det_j,
        })
    }
}
