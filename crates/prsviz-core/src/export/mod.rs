//! The rows of `prsviz export`: one sample of a trajectory with everything the model computes;
//! [`pose`] is `prsviz pose`'s report.

pub mod pose;

use anyhow::{Context, Result, anyhow};
use rayon::prelude::*;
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
    /// With a built machine's limits (docs/real-machine.md): the joints' angles, the smallest
    /// clearance and what binds, the sweep's limits' columns after these
    /// ([`crate::sweep::SWEEP_LIMIT_COLUMNS`]; a drive's force here is the motion's τ, as
    /// `check` takes it); `None` without limits, and in a simulation's rows.
    #[serde(skip)]
    pub limits: Option<crate::sweep::SweepLimits>,
}

/// The export CSV's header line of `mech` (without its line end): [`EXPORT_COLUMNS`], and with a
/// built machine's limits [`crate::sweep::SWEEP_LIMIT_COLUMNS`] after them.
pub fn header(mech: &Mechanism) -> String {
    if crate::model::RealLimits::apply_to(mech) {
        format!("{EXPORT_COLUMNS},{}", crate::sweep::SWEEP_LIMIT_COLUMNS)
    } else {
        EXPORT_COLUMNS.to_owned()
    }
}

/// The export CSV's first columns, exactly as documented.
pub const EXPORT_COLUMNS: &str = "t,alpha,beta,z,x,y,gamma,h1,h2,h3,hd1,hd2,hd3,hdd1,hdd2,hdd3,\
tau1,tau2,tau3,ici1,ici2,ici3,m1,m2,m3,detJ";

impl ExportRecord {
    /// The row's values in the order of [`EXPORT_COLUMNS`] (the order of the fields, which the
    /// CSV writes; the Python package's `export` builds its arrays from this).
    pub fn values(&self) -> [f64; 26] {
        [
            self.t, self.alpha, self.beta, self.z, self.x, self.y, self.gamma, self.h1, self.h2,
            self.h3, self.hd1, self.hd2, self.hd3, self.hdd1, self.hdd2, self.hdd3, self.tau1,
            self.tau2, self.tau3, self.ici1, self.ici2, self.ici3, self.m1, self.m2, self.m3,
            self.det_j,
        ]
    }

    /// The row of `traj` at time t: kinematics, slider motion, dynamic forces and coupling.
    pub fn at(mech: &Mechanism, traj: &TrajectoryFile, t: f64) -> Result<ExportRecord> {
        let s = traj.sample(t);
        Self::of_motion(mech, t, s.pose, &s.q_dot, &s.q_ddot)
    }

    /// As [`ExportRecord::at`], with a built machine's limits (`real`, made once for the
    /// export by [`crate::model::RealLimits::of`]): their columns, a drive's force the row's τ.
    pub fn with_limits(
        mech: &Mechanism,
        traj: &TrajectoryFile,
        t: f64,
        real: Option<&crate::model::RealLimits>,
    ) -> Result<ExportRecord> {
        let mut r = Self::at(mech, traj, t)?;
        if let Some(real) = real {
            let k = crate::model::Kinematics::at(mech, traj.sample(t).pose)
                .map_err(|e| anyhow!("t = {t} s: {e}"))?;
            let tau = Vector3::new(r.tau1, r.tau2, r.tau3);
            r.limits = Some(crate::sweep::SweepLimits::of(&real.at(
                mech,
                &k,
                Some(&tau),
            )));
        }
        Ok(r)
    }

    /// Writes the row as the export CSV has it (with its limits' columns where it has them;
    /// the writer's header is [`header`]'s).
    pub fn write_to<W: std::io::Write>(&self, w: &mut csv::Writer<W>) -> csv::Result<()> {
        match self.limits {
            Some(l) => w.serialize((self, l)),
            None => w.serialize(self),
        }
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
            gamma: k.platform.gamma_rad() + 0.0,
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
            limits: None,
        })
    }
}

/// A row of the `simulate` CSV: the `export` columns of the simulated motion (τ the forces the
/// actuators applied), then the reference travel, the tracking error h − h_ref and the energy.
/// It serializes as the pair (`motion`, `tracking`), which the csv crate writes as one flat row
/// (and one header).
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationRecord {
    pub motion: ExportRecord,
    pub tracking: TrackingRecord,
    /// With a drive force limit (`[drives] force_max_n`, docs/real-machine.md): whether each
    /// drive was saturated, the CSV's last columns `saturated1..3`; `None` without (the CSV is
    /// as it was).
    pub saturation: Option<SaturationRecord>,
}

/// The columns a drive force limit adds to `simulate`'s: whether each drive gave its
/// `force_max_n` instead of the larger force the actuation asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SaturationRecord {
    pub saturated1: bool,
    pub saturated2: bool,
    pub saturated3: bool,
}

impl SaturationRecord {
    pub fn flags(&self) -> [bool; 3] {
        [self.saturated1, self.saturated2, self.saturated3]
    }
}

/// The columns a drive force limit adds after [`SIMULATION_COLUMNS`].
pub const SATURATION_COLUMNS: &str = "saturated1,saturated2,saturated3";

/// The columns `simulate` adds to `export`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingRecord {
    pub href1: f64,
    pub href2: f64,
    pub href3: f64,
    pub err1: f64,
    pub err2: f64,
    pub err3: f64,
    pub energy_j: f64,
}

impl Serialize for SimulationRecord {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match &self.saturation {
            None => (&self.motion, &self.tracking).serialize(s),
            Some(sat) => (&self.motion, &self.tracking, sat).serialize(s),
        }
    }
}

/// The `simulate` CSV's columns.
pub const SIMULATION_COLUMNS: &str = "t,alpha,beta,z,x,y,gamma,h1,h2,h3,hd1,hd2,hd3,hdd1,hdd2,hdd3,\
tau1,tau2,tau3,ici1,ici2,ici3,m1,m2,m3,detJ,href1,href2,href3,err1,err2,err3,energy_j";

impl SimulationRecord {
    /// The row's values in the order of [`SIMULATION_COLUMNS`] (the Python package's
    /// `simulate` builds its arrays from this).
    pub fn values(&self) -> [f64; 33] {
        let t = &self.tracking;
        let mut out = [0.0; 33];
        out[..26].copy_from_slice(&self.motion.values());
        out[26..].copy_from_slice(&[
            t.href1, t.href2, t.href3, t.err1, t.err2, t.err3, t.energy_j,
        ]);
        out
    }

    pub fn of(mech: &Mechanism, s: &crate::simulate::SimulationSample) -> Result<Self> {
        let mut motion = ExportRecord::of_motion(mech, s.t_secs, s.pose, &s.q_dot, &s.q_ddot)?;
        // The forces applied, which the inverse dynamics of the motion reproduces to rounding
        // (and which include what balanced an external wrench).
        (motion.tau1, motion.tau2, motion.tau3) = (s.forces_n.x, s.forces_n.y, s.forces_n.z);
        let r = &s.reference_heights_m;
        let e = s.tracking_error_m();
        let saturation = mech.drives.force_max_n.map(|_| SaturationRecord {
            saturated1: s.saturated[0],
            saturated2: s.saturated[1],
            saturated3: s.saturated[2],
        });
        Ok(Self {
            saturation,
            motion,
            tracking: TrackingRecord {
                href1: r.x,
                href2: r.y,
                href3: r.z,
                err1: e.x,
                err2: e.y,
                err3: e.z,
                energy_j: s.energy_j,
            },
        })
    }
}

/// Samples computed together between looks at the stop flag: a millisecond or two of work.
const EXPORT_BLOCK: usize = 256;

/// The rows of `export`: `samples` samples of a validated trajectory, computed in parallel
/// (the command line's `export` and the Python package's), with a built machine's limits where
/// the mechanism has them.
pub fn records(
    mech: &Mechanism,
    traj: &TrajectoryFile,
    samples: usize,
) -> Result<Vec<ExportRecord>> {
    let times = traj.sample_times(samples);
    let real = crate::model::RealLimits::of(mech);
    // Blocks of samples, so that a signal stops the rest within a block's time (~10 ms).
    let blocks: Vec<Option<Vec<Result<ExportRecord>>>> = times
        .par_chunks(EXPORT_BLOCK)
        .map(|block| {
            (!crate::interrupt::requested()).then(|| {
                block
                    .iter()
                    .map(|&t| ExportRecord::with_limits(mech, traj, t, real.as_ref()))
                    .collect()
            })
        })
        .collect();
    let mut good = Vec::with_capacity(times.len());
    for block in blocks {
        let Some(block) = block else {
            return Err(crate::interrupt::Interrupted::new(format!(
                "{} of {} samples computed",
                good.len(),
                times.len()
            ))
            .into());
        };
        for r in block {
            good.push(r.with_context(|| {
                format!(
                    "trajectory `{}` leaves the workspace; nothing was written",
                    traj.name()
                )
            })?);
        }
    }
    Ok(good)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record as the csv crate writes it: its header line and its values.
    fn written(r: &impl Serialize) -> (String, Vec<f64>) {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(r).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().to_owned();
        let row = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        (header, row)
    }

    fn motion() -> ExportRecord {
        let traj = crate::trajectory::resolve("tilt-circle").unwrap();
        ExportRecord::at(&Mechanism::paper(), &traj, 0.7).unwrap()
    }

    /// `values()` is in the CSV's order: a row serialized by csv is the values, one by one.
    #[test]
    fn values_are_in_the_csv_order() {
        let r = motion();
        assert_eq!(
            written(&r),
            (EXPORT_COLUMNS.to_owned(), r.values().to_vec())
        );
    }

    /// The same for a simulation row, with every tracking column distinct.
    #[test]
    fn simulation_values_are_in_the_csv_order() {
        let tracking = TrackingRecord {
            href1: 1.0,
            href2: 2.0,
            href3: 3.0,
            err1: 4.0,
            err2: 5.0,
            err3: 6.0,
            energy_j: 7.0,
        };
        let r = SimulationRecord {
            motion: motion(),
            tracking,
            saturation: None,
        };
        assert_eq!(
            written(&r),
            (SIMULATION_COLUMNS.to_owned(), r.values().to_vec())
        );
        // With a drive force limit, the three flags after them.
        let saturated = SimulationRecord {
            saturation: Some(SaturationRecord {
                saturated1: true,
                saturated2: false,
                saturated3: false,
            }),
            ..r
        };
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(&saturated).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            format!("{SIMULATION_COLUMNS},{SATURATION_COLUMNS}")
        );
        assert!(lines.next().unwrap().ends_with(",true,false,false"));
    }
}
