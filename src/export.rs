//! The rows of `prsviz export`: one sample of a trajectory with everything the model computes.

use anyhow::{Result, anyhow};
use serde::{Deserialize, Serialize};

use crate::model::coupling::JointMass;
use nalgebra::Vector3;

use crate::model::{AnalysisOptions, Mechanism, Pose, inverse_dynamics};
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
        Self::of_motion(mech, t, s.pose, &s.q_dot, &s.q_ddot)
    }

    /// The row of any motion (q0, q̇0, q̈0) at time t: a trajectory's, or a simulated one.
    pub fn of_motion(
        mech: &Mechanism,
        t: f64,
        pose: Pose,
        q_dot: &Vector3<f64>,
        q_ddot: &Vector3<f64>,
    ) -> Result<ExportRecord> {
        let d = inverse_dynamics(mech, pose, q_dot, q_ddot, None)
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
            alpha: pose.alpha_rad,
            beta: pose.beta_rad,
            z: pose.z_m,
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

/// A row of the `simulate` CSV: the `export` columns of the simulated motion (τ the forces the
/// actuators applied), the reference travel, the tracking error h − h_ref and the energy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulationRecord {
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
    pub href1: f64,
    pub href2: f64,
    pub href3: f64,
    pub err1: f64,
    pub err2: f64,
    pub err3: f64,
    pub energy_j: f64,
}

/// The `simulate` CSV's columns.
pub const SIMULATION_COLUMNS: &str = "t,alpha,beta,z,x,y,gamma,h1,h2,h3,hd1,hd2,hd3,hdd1,hdd2,hdd3,\
tau1,tau2,tau3,ici1,ici2,ici3,m1,m2,m3,detJ,href1,href2,href3,err1,err2,err3,energy_j";

impl SimulationRecord {
    pub fn of(mech: &Mechanism, s: &crate::simulate::SimulationSample) -> Result<Self> {
        let r = ExportRecord::of_motion(mech, s.t_secs, s.pose, &s.q_dot, &s.q_ddot)?;
        let e = s.tracking_error_m();
        Ok(Self {
            t: r.t,
            alpha: r.alpha,
            beta: r.beta,
            z: r.z,
            x: r.x,
            y: r.y,
            gamma: r.gamma,
            h1: r.h1,
            h2: r.h2,
            h3: r.h3,
            hd1: r.hd1,
            hd2: r.hd2,
            hd3: r.hd3,
            hdd1: r.hdd1,
            hdd2: r.hdd2,
            hdd3: r.hdd3,
            tau1: s.forces_n.x,
            tau2: s.forces_n.y,
            tau3: s.forces_n.z,
            ici1: r.ici1,
            ici2: r.ici2,
            ici3: r.ici3,
            m1: r.m1,
            m2: r.m2,
            m3: r.m3,
            det_j: r.det_j,
            href1: s.reference_heights_m.x,
            href2: s.reference_heights_m.y,
            href3: s.reference_heights_m.z,
            err1: e.x,
            err2: e.y,
            err3: e.z,
            energy_j: s.energy_j,
        })
    }
}
