//! The report of `prsviz pose`: everything at one pose, in the shape of its JSON (the command
//! line prints it as JSON or as a table; Python's `pose` returns it).

use anyhow::{Context, Result};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::human::Num;
use crate::model::vibration::{NaturalModes, natural_modes};
use crate::model::{AnalysisOptions, Mechanism, Pose, PoseLimits, RealLimits, StaticAnalysis};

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
    /// With limits in the mechanism file (docs/real-machine.md): the joints' angles and what
    /// binds; without, these keys are absent (the report is as it was).
    #[serde(flatten)]
    pub limits: Option<LimitsReport>,
}

/// A built machine's limits at the pose, for JSON (the sweep's column names).
#[derive(Serialize)]
pub struct LimitsReport {
    pub spherical1_deg: f64,
    pub spherical2_deg: f64,
    pub spherical3_deg: f64,
    pub revolute1_deg: f64,
    pub revolute2_deg: f64,
    pub revolute3_deg: f64,
    /// The smallest clearance between two parts not joined (m; negative by their overlap),
    /// `null` where the file has no `[shapes]` (nothing checked).
    pub clearance_m: Option<f64>,
    /// The two parts that leave it (`link1-platform`), empty where nothing is checked.
    pub closest_pair: &'static str,
    /// Every pair closer than the clearance allowed (JSON only).
    pub interfering: Vec<&'static str>,
    /// False where a joint is beyond its range or two parts meet: the machine cannot stand
    /// here.
    pub reachable: bool,
    /// The binding limit (`spherical2`, `force3`), empty where the pose is free.
    pub limited_by: &'static str,
    /// Every limit broken, in words.
    pub limits_broken: Vec<String>,
}

impl LimitsReport {
    fn of(limits: &PoseLimits) -> Self {
        let [s1, s2, s3] = limits.angles.spherical_deg;
        let [r1, r2, r3] = limits.angles.revolute_deg;
        Self {
            spherical1_deg: s1,
            spherical2_deg: s2,
            spherical3_deg: s3,
            revolute1_deg: r1,
            revolute2_deg: r2,
            revolute3_deg: r3,
            clearance_m: limits.clearance.map(|c| c.distance_m),
            closest_pair: limits.clearance.map_or("", |c| c.pair.name()),
            interfering: limits
                .violations
                .iter()
                .filter_map(|l| match l {
                    crate::model::Limit::Interference { pair, .. } => Some(pair.name()),
                    _ => None,
                })
                .collect(),
            reachable: !limits.blocked(),
            limited_by: limits.limited_by(),
            limits_broken: limits.violations.iter().map(|l| l.to_string()).collect(),
        }
    }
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
        Self::with_limits(mech, a, modes, RealLimits::of(mech).as_ref())
    }

    /// As [`PoseReport::new`] with the mechanism's limits already made (`real`: what
    /// [`RealLimits::of`] gives; a caller reporting many poses makes them once).
    pub fn with_limits(
        mech: &Mechanism,
        a: &StaticAnalysis,
        modes: Option<([f64; 3], NaturalModes)>,
        real: Option<&RealLimits>,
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
            gamma_rad: k.platform.gamma_rad() + 0.0,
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
            limits: real.map(|l| LimitsReport::of(&l.at(mech, k, Some(&a.joint_gravity)))),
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

    /// The report with the mechanism's limits already made (see [`PoseReport::with_limits`]).
    pub fn report_with(&self, mech: &Mechanism, real: Option<&RealLimits>) -> PoseReport {
        PoseReport::with_limits(mech, &self.analysis, self.modes, real)
    }
}

/// The JSON of `prsviz pose --json` for `pose` (with natural frequencies when `stiffness` is
/// given, or the mechanism has one): what the Python package's `pose` returns.
pub fn pose_json(mech: &Mechanism, pose: Pose, stiffness: Option<[f64; 3]>) -> Result<String> {
    let report = PoseAnalysis::at(mech, pose, stiffness)?.report(mech);
    Ok(serde_json::to_string_pretty(&report)? + "\n")
}

/// One of a pose's quantities as the Python package hands it out: a number, a flag, or per-leg
/// (or per-row) arrays of three, or a 3 × 3 matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PoseValue {
    Number(f64),
    Flag(bool),
    /// A name from a fixed set (`limited_by`: empty, or one of `model::limits::LIMIT_NAMES`
    /// or `model::interference::PAIR_NAMES`; `closest_pair`: a pair's name).
    Name(&'static str),
    Vector([f64; 3]),
    Flags([bool; 3]),
    Matrix([[f64; 3]; 3]),
}

/// The name of each of a pose's quantities, in the sweep CSV's vocabulary where the sweep has
/// the quantity (`alpha`, `ici1`, `m1`, `detJ`; docs/file-formats.md) and with its unit in the
/// name where it has not (`slider_heights_m`); the matrices by the paper's symbols (`J`, `M`,
/// `M_g`, `G`). The modes' four exist only with a stiffness, the limits' ten only with limits
/// in the mechanism file. docs/python.md tabulates them.
pub const POSE_FIELDS: [&str; 41] = [
    "alpha",
    "beta",
    "z",
    "x",
    "y",
    "gamma",
    "reachable",
    "ici1",
    "ici2",
    "ici3",
    "m1",
    "m2",
    "m3",
    "detJ",
    "beyond_singularity",
    "near_singular",
    "ici_valid",
    "dominance_fails",
    "delta",
    "slider_heights_m",
    "link_angles_rad",
    "platform_points_m",
    "sliders_m",
    "J",
    "M",
    "M_g",
    "G",
    "static_forces_n",
    "stiffness_n_per_m",
    "frequencies_hz",
    "omega_rad_s",
    "mode_shapes",
    "spherical1_deg",
    "spherical2_deg",
    "spherical3_deg",
    "revolute1_deg",
    "revolute2_deg",
    "revolute3_deg",
    "clearance_m",
    "closest_pair",
    "limited_by",
];

impl PoseReport {
    /// The report's quantities, named by [`POSE_FIELDS`] and in its order (its modes' four
    /// only when it has modes).
    pub fn fields(&self) -> Vec<(&'static str, PoseValue)> {
        pose_fields(
            Some(self),
            self.pose(),
            self.natural_modes.is_some(),
            self.limits.is_some(),
        )
    }

    /// The pose this report is of.
    pub fn pose(&self) -> Pose {
        Pose::new(self.alpha_rad, self.beta_rad, self.z_m)
    }
}

/// The quantities of a pose that cannot be analysed (a leg cannot reach, a rail ends, J is
/// singular), with the names and shapes of [`PoseReport::fields`] (`with_limits`: of a
/// mechanism whose file sets limits): the pose itself, `reachable` false, NaN, false and an
/// empty `limited_by` elsewhere, as a sweep leaves such a row's fields empty.
pub fn unusable_fields(
    pose: Pose,
    with_modes: bool,
    with_limits: bool,
) -> Vec<(&'static str, PoseValue)> {
    pose_fields(None, pose, with_modes, with_limits)
}

fn pose_fields(
    r: Option<&PoseReport>,
    pose: Pose,
    with_modes: bool,
    with_limits: bool,
) -> Vec<(&'static str, PoseValue)> {
    use PoseValue::{Flag, Flags, Matrix, Number, Vector};
    let nan = f64::NAN;
    let number = |f: fn(&PoseReport) -> f64| Number(r.map_or(nan, f));
    let flag = |f: fn(&PoseReport) -> bool| Flag(r.is_some_and(f));
    let vector = |f: fn(&PoseReport) -> [f64; 3]| Vector(r.map_or([nan; 3], f));
    let matrix = |f: fn(&PoseReport) -> [[f64; 3]; 3]| Matrix(r.map_or([[nan; 3]; 3], f));
    let leg = |i: usize, f: fn(&PoseReport) -> [f64; 3]| Number(r.map_or(nan, |r| f(r)[i]));
    let mut out = vec![
        ("alpha", Number(pose.alpha_rad)),
        ("beta", Number(pose.beta_rad)),
        ("z", Number(pose.z_m)),
        ("x", number(|r| r.x_m)),
        ("y", number(|r| r.y_m)),
        ("gamma", number(|r| r.gamma_rad)),
        // A joint beyond its range: the machine cannot stand here.
        (
            "reachable",
            Flag(r.is_some_and(|r| r.limits.as_ref().is_none_or(|l| l.reachable))),
        ),
        ("ici1", leg(0, |r| r.ici)),
        ("ici2", leg(1, |r| r.ici)),
        ("ici3", leg(2, |r| r.ici)),
        ("m1", leg(0, |r| r.dominance_kg)),
        ("m2", leg(1, |r| r.dominance_kg)),
        ("m3", leg(2, |r| r.dominance_kg)),
        ("detJ", number(|r| r.det_j)),
        ("beyond_singularity", flag(|r| r.beyond_singularity)),
        ("near_singular", flag(|r| r.near_singular)),
        ("ici_valid", flag(|r| r.ici_valid)),
        (
            "dominance_fails",
            Flags(r.map_or([false; 3], |r| r.dominance_fails)),
        ),
        ("delta", vector(|r| r.delta)),
        ("slider_heights_m", vector(|r| r.slider_heights_m)),
        ("link_angles_rad", vector(|r| r.link_angles_rad)),
        ("platform_points_m", matrix(|r| r.platform_points_m)),
        ("sliders_m", matrix(|r| r.sliders_m)),
        ("J", matrix(|r| r.jacobian)),
        ("M", matrix(|r| r.mass_matrix)),
        ("M_g", matrix(|r| r.joint_mass_matrix)),
        ("G", vector(|r| r.gravity)),
        ("static_forces_n", vector(|r| r.static_forces_n)),
    ];
    if with_modes {
        let modes = r.and_then(|r| r.natural_modes.as_ref());
        let mode = |f: fn(&ModesReport) -> [f64; 3]| Vector(modes.map_or([nan; 3], f));
        out.extend([
            ("stiffness_n_per_m", mode(|m| m.stiffness_n_per_m)),
            ("frequencies_hz", mode(|m| m.frequencies_hz)),
            ("omega_rad_s", mode(|m| m.omega_rad_s)),
            (
                "mode_shapes",
                Matrix(modes.map_or([[nan; 3]; 3], |m| m.mode_shapes)),
            ),
        ]);
    }
    if with_limits {
        let limits = r.and_then(|r| r.limits.as_ref());
        let angle = |f: fn(&LimitsReport) -> f64| Number(limits.map_or(nan, f));
        out.extend([
            ("spherical1_deg", angle(|l| l.spherical1_deg)),
            ("spherical2_deg", angle(|l| l.spherical2_deg)),
            ("spherical3_deg", angle(|l| l.spherical3_deg)),
            ("revolute1_deg", angle(|l| l.revolute1_deg)),
            ("revolute2_deg", angle(|l| l.revolute2_deg)),
            ("revolute3_deg", angle(|l| l.revolute3_deg)),
            (
                "clearance_m",
                Number(limits.and_then(|l| l.clearance_m).unwrap_or(nan)),
            ),
            (
                "closest_pair",
                PoseValue::Name(limits.map_or("", |l| l.closest_pair)),
            ),
            (
                "limited_by",
                PoseValue::Name(limits.map_or("", |l| l.limited_by)),
            ),
        ]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fields of a report, of an unusable pose, with and without modes, are named by
    /// POSE_FIELDS in its order, and each has the same shape either way.
    #[test]
    fn fields_follow_the_one_list_of_names() {
        let mech = Mechanism::paper();
        let pose = Pose::new(0.05, -0.02, mech.geometry.home_z_m);
        for stiffness in [None, Some([2e4; 3])] {
            let report = PoseAnalysis::at(&mech, pose, stiffness)
                .unwrap()
                .report(&mech);
            let fields = report.fields();
            let unusable = unusable_fields(pose, stiffness.is_some(), false);
            let names: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
            let count = if stiffness.is_some() { 32 } else { 28 };
            assert_eq!(names, POSE_FIELDS[..count]);
            for ((n, a), (m, b)) in fields.iter().zip(&unusable) {
                assert_eq!(n, m);
                assert_eq!(std::mem::discriminant(a), std::mem::discriminant(b), "{n}");
            }
            assert_eq!(fields[13], ("detJ", PoseValue::Number(report.det_j)));
            assert_eq!(fields[7], ("ici1", PoseValue::Number(report.ici[0])));
            assert_eq!(unusable[6], ("reachable", PoseValue::Flag(false)));
            assert_eq!(unusable[0], ("alpha", PoseValue::Number(0.05)));
        }
    }
}
