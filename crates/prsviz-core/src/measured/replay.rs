//! A measured run replayed on the model: at every sample the platform's pose by forward
//! kinematics from the measured travels, its rates and accelerations from the smoothed travels'
//! derivatives, the forces the model needs for that motion, the residual against the measured
//! forces, and the coupling along the way. docs/measured-data.md.
//!
//! The pose is solved from the travels as measured (not smoothed): positions are what encoders
//! measure best. The rates and accelerations come from [`smooth::LocalPolynomial`]'s fit of
//! h(t): q̇0 = J⁻¹ ḣ and q̈0 = J⁻¹ (ḧ − b(q̇0)), with bᵢ = q̇0ᵀ Hᵢ q̇0 the sliders'
//! velocity-product accelerations. The model's force is then `export`'s τ of that motion less
//! the sliders' friction where the mechanism has it (the drive overcomes it: τ = τ_id − f(ḣ)).
//! Each sample's forward kinematics starts from the previous sample's pose, so the solution
//! stays on the branch the run started on (the first starts at zero tilt, on home's).

use nalgebra::Vector3;

use super::MeasuredRun;
use super::smooth::{self, LocalPolynomial};
use crate::export::ExportRecord;
use crate::model::forward::{ForwardOptions, forward_kinematics};
use crate::model::{Kinematics, Mechanism, invert_jacobian};
use crate::trajectory::TrajectoryFile;
use crate::trajectory::file::Coordinate;
use crate::trajectory::keyframes::{Interpolation, Keyframes};

/// How a run is replayed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReplayOptions {
    pub smoothing: LocalPolynomial,
    pub forward: ForwardOptions,
}

/// One replayed sample: `export`'s row of the measured motion (τ the model's), and beside it
/// what the run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayRow {
    pub motion: ExportRecord,
    /// q̇0 and q̈0 of the measured motion (the identification's regressor takes them).
    pub q_dot: Vector3<f64>,
    pub q_ddot: Vector3<f64>,
    /// The travels as measured (the pose reproduces them to the forward kinematics'
    /// tolerance; `motion`'s h1..h3 are the pose's).
    pub measured_heights_m: Vector3<f64>,
    /// τ_measured, where the run has forces.
    pub measured_forces_n: Option<Vector3<f64>>,
    /// h_ref, where the run has commanded travels.
    pub commanded_m: Option<Vector3<f64>>,
    /// The smoothing fit's travels (its value at this time).
    pub smoothed_heights_m: Vector3<f64>,
}

impl ReplayRow {
    /// τ_measured − τ_model.
    pub fn residual_n(&self) -> Option<Vector3<f64>> {
        self.measured_forces_n
            .map(|f| f - Vector3::new(self.motion.tau1, self.motion.tau2, self.motion.tau3))
    }
}

/// A replayed run.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    pub rows: Vec<ReplayRow>,
    /// The smoothing window used (s).
    pub window_secs: f64,
}

impl Replay {
    /// The RMS over the run of each leg's residual (N), where the run has forces.
    pub fn residual_rms_n(&self) -> Option<Vector3<f64>> {
        let n = self.rows.len() as f64;
        let mut sum = Vector3::zeros();
        for row in &self.rows {
            sum += row.residual_n()?.map(|r| r * r);
        }
        Some((sum / n).map(f64::sqrt))
    }

    /// The CSV header: `export`'s columns, then hm1..hm3 (the measured travels), then
    /// tau_meas1..3 and res1..3 where the run has forces, href1..3 and err1..3 = h − h_ref
    /// where it has commanded travels.
    pub fn header(&self) -> Vec<String> {
        let mut names: Vec<String> = crate::export::EXPORT_COLUMNS
            .split(',')
            .map(str::to_owned)
            .collect();
        let legs = |prefix: &'static str| (1..=3).map(move |i| format!("{prefix}{i}"));
        names.extend(legs("hm"));
        let first = self.rows.first();
        if first.is_some_and(|r| r.measured_forces_n.is_some()) {
            names.extend(legs("tau_meas").chain(legs("res")));
        }
        if first.is_some_and(|r| r.commanded_m.is_some()) {
            names.extend(legs("href").chain(legs("err")));
        }
        names
    }

    /// A row's values in the order of [`Replay::header`].
    pub fn values(row: &ReplayRow) -> Vec<f64> {
        let mut v = row.motion.values().to_vec();
        v.extend(row.measured_heights_m.iter());
        if let (Some(f), Some(r)) = (row.measured_forces_n, row.residual_n()) {
            v.extend(f.iter().chain(r.iter()));
        }
        if let Some(c) = row.commanded_m {
            let h = Vector3::new(row.motion.h1, row.motion.h2, row.motion.h3);
            v.extend(c.iter().chain((h - c).iter()));
        }
        v
    }
}

/// The most keyframes [`Replay::to_trajectory_toml`] writes per coordinate (a file of about
/// 1.5 MB, within what a trajectory file may be).
pub const MAX_KEYFRAMES: usize = 20_000;

impl Replay {
    /// The measured motion as a trajectory file (docs/file-formats.md) that every command and
    /// the window load: α, β and z as cubic keyframes of the pose of the smoothed travels
    /// (forward kinematics of the fit's values; the raw travels' noise would be the spline's
    /// acceleration), a keyframe at least every quarter smoothing window and at most
    /// [`MAX_KEYFRAMES`], times from the run's first sample. With [`Motion::Commanded`], the
    /// pose of the commanded travels at the same times instead (`render --ghost-trajectory`
    /// draws it beside the measured motion).
    pub fn to_trajectory_toml(
        &self,
        mech: &Mechanism,
        motion: Motion,
        name: &str,
        origin: &str,
    ) -> Result<String, ReplayError> {
        use std::fmt::Write;
        let MotionKeys {
            t0,
            duration_secs,
            keys,
        } = self.motion_keys(mech, motion, origin)?;
        let rows = &self.rows;
        let mut s = String::new();
        let _ = match motion {
            Motion::Measured => writeln!(
                s,
                "# A measured run as a trajectory, written by prsviz replay from {origin}: the pose of\n\
                 # the smoothed travels (smoothing window {} s) as cubic keyframes, t from the run's\n\
                 # first sample (t = {t0:?} s in the run).",
                crate::human::Num(self.window_secs)
            ),
            Motion::Commanded => writeln!(
                s,
                "# A measured run's commanded motion as a trajectory, written by prsviz replay from\n\
                 # {origin}: the pose of the commanded travels as cubic keyframes, t from the run's\n\
                 # first sample (t = {t0:?} s in the run)."
            ),
        };
        let _ = writeln!(s, "name = {:?}", name);
        let _ = writeln!(
            s,
            "description = {:?}",
            motion.description(origin, rows.len(), keys.len())
        );
        let _ = writeln!(s, "duration = {:?}", duration_secs);
        let _ = writeln!(s, "samples = {}", rows.len().min(100_000));
        for (c, coordinate) in ["alpha", "beta", "z"].iter().enumerate() {
            let _ = writeln!(
                s,
                "\n[{coordinate}]\ninterpolation = \"cubic\"\nkeyframes = ["
            );
            for (t, v) in &keys {
                let _ = writeln!(s, "  [{t:?}, {:?}],", v[c]);
            }
            let _ = writeln!(s, "]");
        }
        Ok(s)
    }

    /// The same motion as [`Replay::to_trajectory_toml`] writes, as the trajectory that file
    /// loads as (the same keyframes, the same name, description, duration and samples), without
    /// a text in between: what the window plays.
    pub fn to_trajectory(
        &self,
        mech: &Mechanism,
        motion: Motion,
        name: &str,
        origin: &str,
    ) -> Result<TrajectoryFile, ReplayError> {
        let MotionKeys {
            duration_secs,
            keys,
            ..
        } = self.motion_keys(mech, motion, origin)?;
        let coordinate = |c: usize| {
            let points: Vec<(f64, f64)> = keys.iter().map(|(t, v)| (*t, v[c])).collect();
            Keyframes::new(&points, Interpolation::Cubic)
                .map(Coordinate::Keyframes)
                .map_err(|e| ReplayError::Model {
                    place: origin.into(),
                    t_secs: 0.0,
                    message: format!("the keyframes of the measured motion: {e}"),
                })
        };
        Ok(TrajectoryFile {
            name: name.to_owned(),
            description: motion.description(origin, self.rows.len(), keys.len()),
            duration_secs,
            samples: Some(self.rows.len().min(100_000) as u64),
            fps: None,
            alpha: coordinate(0)?,
            beta: coordinate(1)?,
            z: coordinate(2)?,
        })
    }

    /// The keyframes of a motion: (t from the run's first sample, [α, β, z]).
    fn motion_keys(
        &self,
        mech: &Mechanism,
        motion: Motion,
        origin: &str,
    ) -> Result<MotionKeys, ReplayError> {
        let rows = &self.rows;
        let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
            return Err(ReplayError::Model {
                place: origin.into(),
                t_secs: 0.0,
                message: "the run has no samples".into(),
            });
        };
        if motion == Motion::Commanded && first.commanded_m.is_none() {
            return Err(ReplayError::Model {
                place: origin.into(),
                t_secs: first.motion.t,
                message: "the run has no commanded travels (href1..href3): no commanded \
                          motion to write"
                    .into(),
            });
        }
        let (t0, t1) = (first.motion.t, last.motion.t);
        let spacing = (0.25 * self.window_secs).max((t1 - t0) / MAX_KEYFRAMES as f64);
        let mut keys: Vec<(f64, [f64; 3])> = Vec::new();
        let mut next = t0;
        for (k, row) in rows.iter().enumerate() {
            let t = row.motion.t;
            if t < next && k + 1 != rows.len() {
                continue;
            }
            next = t + spacing;
            let guess = crate::model::Pose::new(row.motion.alpha, row.motion.beta, row.motion.z);
            let travels = match (motion, row.commanded_m) {
                (Motion::Commanded, Some(c)) => c,
                _ => row.smoothed_heights_m,
            };
            let pose = forward_kinematics(
                mech,
                &travels,
                &ForwardOptions {
                    initial_guess: Some(guess),
                    ..Default::default()
                },
            )
            .map_err(|e| ReplayError::Forward {
                place: format!(
                    "{origin}, {} at t = {t}",
                    match motion {
                        Motion::Measured => "smoothed",
                        Motion::Commanded => "commanded",
                    }
                ),
                t_secs: t,
                message: e.to_string(),
            })?
            .pose;
            keys.push((t - t0, [pose.alpha_rad, pose.beta_rad, pose.z_m]));
        }
        Ok(MotionKeys {
            t0,
            duration_secs: t1 - t0,
            keys,
        })
    }
}

/// The keyframes of a run's motion, and its span.
struct MotionKeys {
    /// The run's first sample time (s), from which the keyframes' times count.
    t0: f64,
    duration_secs: f64,
    keys: Vec<(f64, [f64; 3])>,
}

/// Which motion of a run [`Replay::to_trajectory_toml`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// The measured travels, smoothed.
    Measured,
    /// The commanded travels (h_ref), as given.
    Commanded,
}

impl Motion {
    fn what(self) -> &'static str {
        match self {
            Motion::Measured => "measured run",
            Motion::Commanded => "commanded motion of",
        }
    }

    /// The trajectory's description: what it is of, its samples and keyframes.
    fn description(self, origin: &str, samples: usize, keyframes: usize) -> String {
        format!(
            "{} {origin}: {samples} samples, {keyframes} keyframes",
            self.what()
        )
    }
}

/// Why a run cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Smoothing(#[from] smooth::SmoothError),
    #[error("{place} (t = {t_secs} s): no pose has these slider travels: {message}")]
    Forward {
        place: String,
        t_secs: f64,
        message: String,
    },
    #[error("{place} (t = {t_secs} s): {message}")]
    Model {
        place: String,
        t_secs: f64,
        message: String,
    },
    /// A signal asked the work to stop ([`crate::interrupt`]).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
}

/// The drives' forces the model needs for a motion (an `export` row of it): the row's τ less
/// the sliders' friction at its rates, where the mechanism has friction (the drive overcomes
/// it). The replay's τ_model, and the window's for a measured run.
pub fn model_forces_n(mech: &Mechanism, motion: &ExportRecord) -> Vector3<f64> {
    let tau = Vector3::new(motion.tau1, motion.tau2, motion.tau3);
    if mech.slider_friction.is_none() {
        return tau;
    }
    tau - mech
        .slider_friction
        .forces_n(&Vector3::new(motion.hd1, motion.hd2, motion.hd3))
}

/// Replays `run` on `mech`.
pub fn replay(
    mech: &Mechanism,
    run: &MeasuredRun,
    options: &ReplayOptions,
) -> Result<Replay, ReplayError> {
    let fit = options
        .smoothing
        .derivatives(&run.times_s, &run.heights_m)?;
    let mut rows = Vec::with_capacity(run.times_s.len());
    let mut guess = None;
    for (k, &t) in run.times_s.iter().enumerate() {
        // A stop is seen within a sample's forward kinematics (a few µs).
        crate::interrupt::check(|| format!("replay, at sample {k} of {}", run.times_s.len()))?;
        let model_error = |message: String| ReplayError::Model {
            place: run.places[k].clone(),
            t_secs: t,
            message,
        };
        let h = run.heights_m[k];
        let forward = ForwardOptions {
            initial_guess: guess,
            ..options.forward
        };
        let pose = forward_kinematics(mech, &h, &forward)
            .map_err(|e| ReplayError::Forward {
                place: run.places[k].clone(),
                t_secs: t,
                message: e.to_string(),
            })?
            .pose;
        guess = Some(pose);
        let kin = Kinematics::at(mech, pose).map_err(|e| model_error(e.to_string()))?;
        let j_inv = invert_jacobian(&kin.jacobian).ok_or_else(|| {
            model_error(format!(
                "J is singular here (det J = {:e}): the rates are undetermined",
                kin.det_j()
            ))
        })?;
        let h_dot = fit.rate[k];
        let q_dot = j_inv * h_dot;
        let biases = kin.biases_direct(mech, &q_dot);
        let bias = Vector3::from_fn(|i, _| biases.legs[i].slider);
        let q_ddot = j_inv * (fit.acceleration[k] - bias);
        let mut motion = ExportRecord::of_motion(mech, t, pose, &q_dot, &q_ddot)
            .map_err(|e| model_error(format!("{e:#}")))?;
        [motion.tau1, motion.tau2, motion.tau3] = model_forces_n(mech, &motion).into();
        // A result that is not finite is refused with the channel that made it so, never
        // written as a number.
        let made = [
            ("the smoothed rate ḣ", fit.rate[k]),
            ("the smoothed acceleration ḧ", fit.acceleration[k]),
            (
                "the model's force τ",
                Vector3::new(motion.tau1, motion.tau2, motion.tau3),
            ),
        ];
        if let Some((what, i)) = made
            .iter()
            .find_map(|(what, v)| (0..3).find(|&i| !v[i].is_finite()).map(|i| (what, i)))
        {
            return Err(model_error(format!(
                "{what} of leg {} is not finite (from h{} and its neighbours' times)",
                i + 1,
                i + 1
            )));
        }
        rows.push(ReplayRow {
            motion,
            q_dot,
            q_ddot,
            measured_heights_m: h,
            measured_forces_n: run.forces_n.as_ref().map(|f| f[k]),
            commanded_m: run.commanded_m.as_ref().map(|c| c[k]),
            smoothed_heights_m: fit.value[k],
        });
    }
    Ok(Replay {
        rows,
        window_secs: fit.window_secs,
    })
}
