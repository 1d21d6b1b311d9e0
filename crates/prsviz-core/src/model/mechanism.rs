//! The mechanism description: geometry, masses, inertias and gravity, loaded from TOML and
//! validated with errors that name the file, line and field.

use std::fmt;
use std::ops::Range;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::human::Num;
use crate::limits::physical::{
    MAX_GRAVITY_MPS2, MAX_INERTIA_KGM2, MAX_LENGTH_M, MAX_MASS_KG, MAX_STIFFNESS_N_PER_M,
};
use crate::toml_source::{Exactly, Source, SourceError};

/// Presets shipped in `assets/mechanisms/` and embedded in the binary: `(name, TOML text)`.
/// The first one is the default.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "paper",
        include_str!("../../../../assets/mechanisms/paper.toml"),
    ),
    (
        "paper-swapped-inertia",
        include_str!("../../../../assets/mechanisms/paper-swapped-inertia.toml"),
    ),
    (
        "paper-rails-75deg",
        include_str!("../../../../assets/mechanisms/paper-rails-75deg.toml"),
    ),
    (
        "paper-built",
        include_str!("../../../../assets/mechanisms/paper-built.toml"),
    ),
];

/// Name of the default preset: the paper's mechanism ([`Mechanism::paper`]), which the window,
/// the command line and Python load when no mechanism is named.
pub const DEFAULT_PRESET: &str = "paper";

/// Angle of leg `i` (0-based) from +Y, counter-clockwise: a_i = 2π i / 3.
pub fn leg_angle_rad(leg: usize) -> f64 {
    2.0 * std::f64::consts::PI * leg as f64 / 3.0
}

/// The fixed directions of one leg in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegAxes {
    /// Radial unit vector u_i = (−sin a_i, cos a_i, 0): from the base centre towards rail i.
    pub radial: Vector3<f64>,
    /// Tangential unit vector t_i = (cos a_i, sin a_i, 0): the revolute joint's axis.
    pub tangential: Vector3<f64>,
}

impl LegAxes {
    fn new(leg: usize) -> Self {
        let (s, c) = leg_angle_rad(leg).sin_cos();
        Self {
            radial: Vector3::new(-s, c, 0.0),
            tangential: Vector3::new(c, s, 0.0),
        }
    }
}

/// Dimensions of the mechanism.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// R: distance from the base centre to each rail.
    pub base_radius_m: f64,
    /// r: distance from the platform centre to each spherical joint.
    pub platform_radius_m: f64,
    /// l: length of each link, revolute joint to spherical joint.
    pub link_length_m: f64,
    /// z0: the platform height of the home pose (α = β = 0).
    pub home_z_m: f64,
    /// Optional lower end of the rails (slider height h); `None` for unbounded rails.
    pub rail_min_m: Option<f64>,
    /// Optional upper end of the rails; `None` for unbounded rails.
    pub rail_max_m: Option<f64>,
    /// θ: the rails' inclination from the base plane, in degrees, 0 to 180. 90 is vertical (the
    /// paper's mechanism); below 90 the rails lean inward as they rise, above 90 outward, and at
    /// 0 they lie in the base plane pointing inward. The slider coordinate h is the travel along
    /// the rail from its foot R·u_i (docs/inclined-rails.md).
    pub rail_inclination_deg: f64,
}

/// The largest accepted rail inclination, degrees (the smallest is 0).
pub const MAX_RAIL_INCLINATION_DEG: f64 = 180.0;

impl Geometry {
    /// Whether the rails are vertical (θ = 90° exactly): then h_i = z + f_i(α, β) and nothing
    /// but the slider heights depends on z.
    #[inline]
    pub fn rails_vertical(&self) -> bool {
        self.rail_inclination_deg == 90.0
    }

    /// (cos θ, sin θ) of the rail inclination; exactly (0, 1) for vertical rails, so that θ = 90°
    /// reproduces the vertical model to the last bit.
    #[inline]
    pub fn rail_cos_sin(&self) -> (f64, f64) {
        if self.rails_vertical() {
            (0.0, 1.0)
        } else {
            let (s, c) = self.rail_inclination_deg.to_radians().sin_cos();
            (c, s)
        }
    }

    /// The platform height at zero tilt that puts every slider at travel `h_m`:
    /// z = h sin θ + sqrt(l² − (r − R + h cos θ)²) (docs/inclined-rails.md); `None` where no link
    /// reaches, or where the slider would sit beyond its joint (l·e ≤ 0, the other branch).
    pub fn home_z_for_travel(&self, h_m: f64) -> Option<f64> {
        let (c, s) = self.rail_cos_sin();
        let across = self.platform_radius_m - self.base_radius_m + h_m * c;
        let rise2 = self.link_length_m.powi(2) - across * across;
        if rise2.is_nan() || rise2 <= 0.0 {
            return None;
        }
        let z = h_m * s + rise2.sqrt();
        // The link (across·u + rise·e_z) must point forward along the rail: l·e > 0.
        let l_dot_e = -c * across + s * rise2.sqrt();
        (l_dot_e > 0.0 && z.is_finite()).then_some(z)
    }

    /// The rail direction e_i = −cos θ·u_i + sin θ·e_z of leg `leg` (0-based); `cos_sin` from
    /// [`Geometry::rail_cos_sin`].
    #[inline]
    pub fn rail_direction(axes: &LegAxes, cos_sin: (f64, f64)) -> Vector3<f64> {
        let (c, s) = cos_sin;
        Vector3::new(-c * axes.radial.x, -c * axes.radial.y, s)
    }
}

/// Friction of a slider on its rail: Coulomb friction smoothed over a velocity width, and
/// viscous friction. The force on slider i along its rail is
/// f_i = −(F_c tanh(ḣ_i / v_s) + b ḣ_i).
///
/// Coulomb friction is smoothed (tanh, width v_s) rather than integrated as stick and slip
/// events: the right-hand side stays smooth, so DOP853 keeps its order and its step-size
/// control; the price is that a slider under a force below F_c creeps at about
/// v_s atanh(F / F_c) instead of sticking. The default width, 1e-4 m/s (0.1 mm/s), is far
/// below the speeds of a transient (tens of mm/s) and far above DOP853's rounding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliderFriction {
    /// F_c (N), `slider.friction_coulomb_n`; default 0.
    pub coulomb_n: f64,
    /// b (N·s/m), `slider.friction_viscous_n_s_per_m`; default 0.
    pub viscous_n_s_per_m: f64,
    /// v_s (m/s), `slider.friction_smoothing_mps`; default 1e-4.
    pub smoothing_mps: f64,
}

impl Default for SliderFriction {
    fn default() -> Self {
        Self {
            coulomb_n: 0.0,
            viscous_n_s_per_m: 0.0,
            smoothing_mps: 1e-4,
        }
    }
}

impl SliderFriction {
    /// Whether there is any.
    pub fn is_none(&self) -> bool {
        self.coulomb_n == 0.0 && self.viscous_n_s_per_m == 0.0
    }

    /// The friction force on each slider (N, along its rail) at slider rates `rates_mps`.
    pub fn forces_n(&self, rates_mps: &Vector3<f64>) -> Vector3<f64> {
        rates_mps.map(|v| {
            -(self.coulomb_n * (v / self.smoothing_mps).tanh() + self.viscous_n_s_per_m * v)
        })
    }
}

/// What each slider's drive can give (`[drives]` of a mechanism file, docs/real-machine.md);
/// `None` where the file sets no limit: then any force at any speed, as an ideal drive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveLimits {
    /// The largest force along the rail (N), either way.
    pub force_max_n: Option<f64>,
    /// The largest slider speed along the rail (m/s), either way.
    pub speed_max_mps: Option<f64>,
    /// The largest slider acceleration along the rail (m/s²), either way.
    pub acceleration_max_mps2: Option<f64>,
}

impl DriveLimits {
    /// Whether the file sets any.
    pub fn is_none(&self) -> bool {
        self.force_max_n.is_none()
            && self.speed_max_mps.is_none()
            && self.acceleration_max_mps2.is_none()
    }
}

/// A rigid body's mass and its inertia tensor about its centre of mass, in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    pub inertia_kgm2: Matrix3<f64>,
}

/// A complete, validated 3-PRS mechanism.
#[derive(Clone, Debug, PartialEq)]
pub struct Mechanism {
    pub name: String,
    pub description: String,
    pub geometry: Geometry,
    /// The moving platform; its centre of mass is at p.
    pub platform: Body,
    /// Each of the three identical links; centre of mass at the link's midpoint. Its frame has z
    /// along the link and x along the revolute axis t_i; only the moment about x enters the
    /// dynamics, because the revolute joint lets the link turn about t_i alone.
    pub link: Body,
    /// Each slider is a point mass moving along its vertical rail.
    pub slider_mass_kg: f64,
    /// The stiffness k of each actuator along its rail (N/m), when the file gives one
    /// (`slider.stiffness_n_per_m`): the natural frequencies use it (`model::vibration`).
    pub actuator_stiffness_n_per_m: Option<f64>,
    /// Friction of each slider on its rail (`slider.friction_*`); none by default.
    pub slider_friction: SliderFriction,
    pub gravity_mps2: Vector3<f64>,
    /// The passive joints' ranges (`[joints]`); none by default (joints that turn freely).
    pub joints: super::joints::JointLimits,
    /// The drives' force, speed and acceleration limits (`[drives]`); none by default.
    pub drives: DriveLimits,
    /// The parts' sizes (`[shapes]`); `None` where the file has no such section: then no pose
    /// is checked for interference and the parts are drawn at their default sizes
    /// ([`super::shapes::Shapes`]).
    pub shapes: Option<super::shapes::ShapeFields>,
    legs: [LegAxes; 3],
}

impl Mechanism {
    /// Builds a mechanism from its parts without validation (tests use this for special cases
    /// such as massless links). Loading from TOML always validates.
    pub fn new(
        name: impl Into<String>,
        geometry: Geometry,
        platform: Body,
        link: Body,
        slider_mass_kg: f64,
        gravity_mps2: Vector3<f64>,
    ) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            geometry,
            platform,
            link,
            slider_mass_kg,
            actuator_stiffness_n_per_m: None,
            slider_friction: SliderFriction::default(),
            gravity_mps2,
            joints: Default::default(),
            drives: DriveLimits::default(),
            shapes: None,
            legs: [LegAxes::new(0), LegAxes::new(1), LegAxes::new(2)],
        }
    }

    /// The fixed axes of the three legs.
    #[inline]
    pub fn legs(&self) -> &[LegAxes; 3] {
        &self.legs
    }

    /// Whether `other` is the same design: every number a mechanism file holds (geometry, rail
    /// ends, masses, inertias, stiffness, friction, gravity) equal to within `relative` of the
    /// larger, the name and description aside. The window uses it to tell a design dragged away
    /// and back (1e-12: what the rounding of a derived home height leaves) from an edit.
    pub fn same_design(&self, other: &Mechanism, relative: f64) -> bool {
        let (a, b) = (self.design_numbers(), other.design_numbers());
        a.len() == b.len()
            && a.iter().zip(&b).all(|(x, y)| match (x, y) {
                (Some(x), Some(y)) => x == y || (x - y).abs() <= relative * x.abs().max(y.abs()),
                (None, None) => true,
                _ => false,
            })
    }

    /// Every number of the design, in a fixed order (`None`: an optional field not given).
    fn design_numbers(&self) -> Vec<Option<f64>> {
        // Named field by field (no `..`): a field added to the mechanism must be added here.
        let Mechanism {
            name: _,
            description: _,
            geometry,
            platform,
            link,
            slider_mass_kg,
            actuator_stiffness_n_per_m,
            slider_friction,
            gravity_mps2,
            joints,
            drives,
            shapes,
            legs: _,
        } = self;
        let Geometry {
            base_radius_m,
            platform_radius_m,
            link_length_m,
            home_z_m,
            rail_min_m,
            rail_max_m,
            rail_inclination_deg,
        } = geometry;
        let SliderFriction {
            coulomb_n,
            viscous_n_s_per_m,
            smoothing_mps,
        } = slider_friction;
        let mut v: Vec<Option<f64>> = [
            *base_radius_m,
            *platform_radius_m,
            *link_length_m,
            *home_z_m,
            *rail_inclination_deg,
            platform.mass_kg,
            link.mass_kg,
            *slider_mass_kg,
            *coulomb_n,
            *viscous_n_s_per_m,
            *smoothing_mps,
        ]
        .into_iter()
        .map(Some)
        .collect();
        v.extend([*rail_min_m, *rail_max_m, *actuator_stiffness_n_per_m]);
        v.extend(platform.inertia_kgm2.iter().map(|x| Some(*x)));
        v.extend(link.inertia_kgm2.iter().map(|x| Some(*x)));
        v.extend(gravity_mps2.iter().map(|x| Some(*x)));
        let super::joints::JointLimits {
            spherical_max_deg,
            spherical_axis,
            revolute_min_deg,
            revolute_max_deg,
        } = joints;
        v.extend([*spherical_max_deg, *revolute_min_deg, *revolute_max_deg]);
        v.extend((0..3).map(|k| spherical_axis.map(|a| a[k])));
        let DriveLimits {
            force_max_n,
            speed_max_mps,
            acceleration_max_mps2,
        } = drives;
        v.extend([*force_max_n, *speed_max_mps, *acceleration_max_mps2]);
        // `[shapes]`: whether the section is there (1) or not (None), then its fields.
        let f = shapes.unwrap_or_default();
        let super::shapes::ShapeFields {
            link_radius_m,
            joint_radius_m,
            slider_size_m,
            rail_radius_m,
            platform_thickness_m,
            base_thickness_m,
            clearance_m,
        } = f;
        v.push(shapes.map(|_| 1.0));
        v.extend([
            link_radius_m,
            joint_radius_m,
            rail_radius_m,
            platform_thickness_m,
            base_thickness_m,
            clearance_m,
        ]);
        v.extend((0..3).map(|k| slider_size_m.map(|a| a[k])));
        v
    }

    /// Whether a map of tilt holds for every z: with vertical rails every quantity but the
    /// sliders' travel is independent of z, unless parts may meet (`[shapes]`: the platform
    /// and the links come nearer the base and the rails' tops as z changes), when a map is of
    /// one z as with inclined rails.
    pub fn maps_hold_for_any_z(&self) -> bool {
        self.geometry.rails_vertical() && self.shapes.is_none()
    }

    /// Total moving mass m_p + 3 m_l + 3 m_b.
    pub fn total_mass_kg(&self) -> f64 {
        self.platform.mass_kg + 3.0 * (self.link.mass_kg + self.slider_mass_kg)
    }

    /// The link's moment of inertia about its revolute axis (link-frame x).
    #[inline]
    pub fn link_inertia_about_revolute_axis_kgm2(&self) -> f64 {
        self.link.inertia_kgm2[(0, 0)]
    }

    /// det J at α = β = 0 and the home height, in closed form: (3√3/2)·r²·(l_z / l·e)³, where l
    /// is a link and e its rail (docs/inclined-rails.md); (3√3/2)·r² for vertical rails
    /// (docs/corrections.md). Its sign tells which side of the singularity home lies on, and its
    /// size scales the near-singular threshold. Where the home height is out of reach at zero
    /// tilt, the vertical value.
    pub fn home_det_j(&self) -> f64 {
        let g = &self.geometry;
        let vertical = 1.5 * 3f64.sqrt() * g.platform_radius_m.powi(2);
        if g.rails_vertical() {
            return vertical;
        }
        // At zero tilt every leg sees d = P − A = (r − R) u + z e_z.
        let (c, s) = g.rail_cos_sin();
        let (du, dz) = (g.platform_radius_m - g.base_radius_m, g.home_z_m);
        let along = -c * du + s * dz;
        let across = s * du + c * dz;
        let radicand = g.link_length_m.powi(2) - across * across;
        if radicand.is_nan() || radicand <= 0.0 {
            return vertical;
        }
        let l_dot_e = radicand.sqrt();
        let h = along - l_dot_e;
        let l_z = dz - h * s;
        vertical * (l_z / l_dot_e).powi(3)
    }

    /// The mechanism as a mechanism file (`docs/file-formats.md`; `docs/inclined-rails.md` for
    /// θ): every number written so that it parses back to the same bits, so that
    /// [`Mechanism::from_toml_str`] of the text is this mechanism again.
    pub fn to_toml(&self) -> String {
        use std::fmt::Write;
        let g = &self.geometry;
        let mut s = String::new();
        let _ = writeln!(s, "# A 3-PRS mechanism written by prsviz. Units are SI.");
        let _ = writeln!(s, "name = {}", toml_string(&self.name));
        let _ = writeln!(s, "description = {}", toml_string(&self.description));
        let gr = self.gravity_mps2;
        let _ = writeln!(s, "gravity_mps2 = [{:?}, {:?}, {:?}]", gr.x, gr.y, gr.z);
        let _ = writeln!(s, "\n[geometry]");
        let _ = writeln!(s, "base_radius_m = {:?}", g.base_radius_m);
        let _ = writeln!(s, "platform_radius_m = {:?}", g.platform_radius_m);
        let _ = writeln!(s, "link_length_m = {:?}", g.link_length_m);
        let _ = writeln!(
            s,
            "rail_inclination_deg = {:?} # from the base plane; 90 is vertical",
            g.rail_inclination_deg
        );
        let _ = writeln!(s, "home_z_m = {:?}", g.home_z_m);
        if let Some(lo) = g.rail_min_m {
            let _ = writeln!(s, "rail_min_m = {lo:?}");
        }
        if let Some(hi) = g.rail_max_m {
            let _ = writeln!(s, "rail_max_m = {hi:?}");
        }
        for (section, body) in [("platform", &self.platform), ("link", &self.link)] {
            let _ = writeln!(s, "\n[{section}]");
            let _ = writeln!(s, "mass_kg = {:?}", body.mass_kg);
            let m = &body.inertia_kgm2;
            if (0..3).all(|i| (0..3).all(|j| i == j || m[(i, j)] == 0.0)) {
                let _ = writeln!(
                    s,
                    "inertia_kgm2 = [{:?}, {:?}, {:?}]",
                    m[(0, 0)],
                    m[(1, 1)],
                    m[(2, 2)]
                );
            } else {
                let row = |i: usize| format!("[{:?}, {:?}, {:?}]", m[(i, 0)], m[(i, 1)], m[(i, 2)]);
                let _ = writeln!(s, "inertia_kgm2 = [{}, {}, {}]", row(0), row(1), row(2));
            }
        }
        let _ = writeln!(s, "\n[slider]");
        let _ = writeln!(s, "mass_kg = {:?}", self.slider_mass_kg);
        if let Some(k) = self.actuator_stiffness_n_per_m {
            let _ = writeln!(s, "stiffness_n_per_m = {k:?}");
        }
        let f = &self.slider_friction;
        if !f.is_none() {
            let _ = writeln!(s, "friction_coulomb_n = {:?}", f.coulomb_n);
            let _ = writeln!(s, "friction_viscous_n_s_per_m = {:?}", f.viscous_n_s_per_m);
        }
        if f.smoothing_mps != SliderFriction::default().smoothing_mps {
            let _ = writeln!(s, "friction_smoothing_mps = {:?}", f.smoothing_mps);
        }
        // The sections of a built machine, only where something is set: a file without them
        // is written as before, byte for byte.
        let j = &self.joints;
        if !j.is_none() || j.spherical_axis.is_some() {
            let _ = writeln!(s, "\n[joints]");
            if let Some(x) = j.spherical_max_deg {
                let _ = writeln!(s, "spherical_max_deg = {x:?}");
            }
            if let Some(a) = j.spherical_axis {
                let _ = writeln!(s, "spherical_axis = [{:?}, {:?}, {:?}]", a.x, a.y, a.z);
            }
            if let Some(x) = j.revolute_min_deg {
                let _ = writeln!(s, "revolute_min_deg = {x:?}");
            }
            if let Some(x) = j.revolute_max_deg {
                let _ = writeln!(s, "revolute_max_deg = {x:?}");
            }
        }
        let d = &self.drives;
        if !d.is_none() {
            let _ = writeln!(s, "\n[drives]");
            for (key, value) in [
                ("force_max_n", d.force_max_n),
                ("speed_max_mps", d.speed_max_mps),
                ("acceleration_max_mps2", d.acceleration_max_mps2),
            ] {
                if let Some(x) = value {
                    let _ = writeln!(s, "{key} = {x:?}");
                }
            }
        }
        if let Some(f) = &self.shapes {
            let _ = writeln!(s, "\n[shapes]");
            for (key, value) in [
                ("link_radius_m", f.link_radius_m),
                ("joint_radius_m", f.joint_radius_m),
                ("rail_radius_m", f.rail_radius_m),
                ("platform_thickness_m", f.platform_thickness_m),
                ("base_thickness_m", f.base_thickness_m),
                ("clearance_m", f.clearance_m),
            ] {
                if let Some(x) = value {
                    let _ = writeln!(s, "{key} = {x:?}");
                }
            }
            if let Some([a, b, c]) = f.slider_size_m {
                let _ = writeln!(s, "slider_size_m = [{a:?}, {b:?}, {c:?}]");
            }
        }
        s
    }

    /// This mechanism validated as a file would be: the same checks and the same messages,
    /// `origin` naming it. The design panel refuses an edit this way.
    pub fn validated(&self, origin: &str) -> Result<Self, MechanismError> {
        Self::from_toml_str(&self.to_toml(), origin)
    }

    /// A shipped preset by name.
    pub fn preset(name: &str) -> Result<Self, MechanismError> {
        let text = PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| *text)
            .ok_or_else(|| MechanismError::UnknownPreset {
                name: name.to_owned(),
                known: preset_names(),
            })?;
        Self::from_toml_str(text, &format!("preset `{name}`"))
    }

    /// The paper's mechanism, the `paper` preset ([`DEFAULT_PRESET`], what every front end
    /// loads when none is named).
    pub fn paper() -> Self {
        // The embedded preset is validated by the tests; failing here would be a build defect.
        #[allow(clippy::expect_used)]
        Self::preset(DEFAULT_PRESET).expect("the embedded `paper` preset is valid")
    }

    /// Loads and validates a mechanism file.
    pub fn from_file(path: &Path) -> Result<Self, MechanismError> {
        let text = crate::toml_source::read(path, "mechanism file")?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates TOML text; `origin` names the text in errors (a path or preset).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, MechanismError> {
        let raw: RawMechanism =
            crate::toml_source::parse(text, origin).map_err(SourceError::from)?;
        let v = Validator(Source { text, origin });
        let geometry = Geometry {
            base_radius_m: v.positive_at_most(
                "geometry.base_radius_m",
                &raw.geometry.base_radius_m,
                MAX_LENGTH_M,
                "m",
            )?,
            platform_radius_m: v.positive_at_most(
                "geometry.platform_radius_m",
                &raw.geometry.platform_radius_m,
                MAX_LENGTH_M,
                "m",
            )?,
            link_length_m: v.positive_at_most(
                "geometry.link_length_m",
                &raw.geometry.link_length_m,
                MAX_LENGTH_M,
                "m",
            )?,
            home_z_m: 0.0,
            rail_min_m: raw
                .geometry
                .rail_min_m
                .as_ref()
                .map(|x| v.finite_within("geometry.rail_min_m", x, MAX_LENGTH_M, "m"))
                .transpose()?,
            rail_max_m: raw
                .geometry
                .rail_max_m
                .as_ref()
                .map(|x| v.finite_within("geometry.rail_max_m", x, MAX_LENGTH_M, "m"))
                .transpose()?,
            rail_inclination_deg: match &raw.geometry.rail_inclination_deg {
                Some(x) => v.inclination(x)?,
                None => 90.0,
            },
        };
        if let (Some(lo), Some(hi), Some(span)) = (
            geometry.rail_min_m,
            geometry.rail_max_m,
            raw.geometry.rail_max_m.as_ref(),
        ) && hi <= lo
        {
            return Err(v.invalid(
                "geometry.rail_max_m",
                span.span(),
                format!(
                    "must be above geometry.rail_min_m = {}, got {}",
                    Num(lo),
                    Num(hi)
                ),
            ));
        }
        let platform = v.body(
            "platform",
            &raw.platform.mass_kg,
            &raw.platform.inertia_kgm2,
        )?;
        let link = v.body("link", &raw.link.mass_kg, &raw.link.inertia_kgm2)?;
        let slider_mass_kg =
            v.positive_at_most("slider.mass_kg", &raw.slider.mass_kg, MAX_MASS_KG, "kg")?;
        let actuator_stiffness_n_per_m = raw
            .slider
            .stiffness_n_per_m
            .as_ref()
            .map(|k| {
                v.positive_at_most("slider.stiffness_n_per_m", k, MAX_STIFFNESS_N_PER_M, "N/m")
            })
            .transpose()?;
        // Each friction field is optional; absent, none (the smoothing its default).
        let optional = |field: &str, value: &Option<Spanned<f64>>, max: f64, unit: &str| {
            value
                .as_ref()
                .map_or(Ok(0.0), |x| v.non_negative_at_most(field, x, max, unit))
        };
        let slider_friction = SliderFriction {
            coulomb_n: optional(
                "slider.friction_coulomb_n",
                &raw.slider.friction_coulomb_n,
                crate::limits::physical::MAX_FORCE_N,
                "N",
            )?,
            viscous_n_s_per_m: optional(
                "slider.friction_viscous_n_s_per_m",
                &raw.slider.friction_viscous_n_s_per_m,
                crate::limits::physical::MAX_DAMPING_NS_PER_M,
                "N·s/m",
            )?,
            smoothing_mps: match &raw.slider.friction_smoothing_mps {
                None => SliderFriction::default().smoothing_mps,
                Some(w) => v.positive_at_most("slider.friction_smoothing_mps", w, 1.0, "m/s")?,
            },
        };
        let gravity_mps2 = match &raw.gravity_mps2 {
            Some(g) => {
                let Exactly([x, y, z]) = *g.get_ref();
                if ![x, y, z].iter().all(|c| c.is_finite()) {
                    return Err(v.invalid(
                        "gravity_mps2",
                        g.span(),
                        "every component must be finite".into(),
                    ));
                }
                if ![x, y, z].iter().all(|c| c.abs() <= MAX_GRAVITY_MPS2) {
                    return Err(v.invalid(
                        "gravity_mps2",
                        g.span(),
                        format!("every component must be within ±{MAX_GRAVITY_MPS2} m/s²"),
                    ));
                }
                Vector3::new(x, y, z)
            }
            None => Vector3::new(0.0, 0.0, -9.81),
        };
        let mut mechanism = Self::new(
            raw.name.unwrap_or_else(|| origin.to_owned()),
            geometry,
            platform,
            link,
            slider_mass_kg,
            gravity_mps2,
        );
        mechanism.description = raw.description.unwrap_or_default();
        mechanism.actuator_stiffness_n_per_m = actuator_stiffness_n_per_m;
        mechanism.slider_friction = slider_friction;
        if let Some(j) = &raw.joints {
            mechanism.joints = v.joints(j)?;
        }
        if let Some(d) = &raw.drives {
            mechanism.drives = v.drives(d)?;
        }
        if let Some(f) = &raw.shapes {
            let fields = v.shapes(f)?;
            // A ball joint larger than its link leaves no link to check (nor to draw).
            if let (Some(r), Some(span)) = (fields.joint_radius_m, &f.joint_radius_m)
                && r >= mechanism.geometry.link_length_m
            {
                return Err(v.invalid(
                    "shapes.joint_radius_m",
                    span.span(),
                    format!(
                        "must be below the link's length geometry.link_length_m = {} m, got {} m",
                        Num(mechanism.geometry.link_length_m),
                        Num(r)
                    ),
                ));
            }
            mechanism.shapes = Some(fields);
        }

        // A geometry with no reachable tilt cannot be used at all.
        let tilt = mechanism.find_reachable_tilt().ok_or_else(|| {
            let g = &mechanism.geometry;
            MechanismError::NoReachablePose {
                origin: origin.to_owned(),
                reason: format!(
                    "with R = {} m, r = {} m and l = {} m no tilt within ±80° lets every link \
                     reach its rail (at α = β = 0 each link would have to span |R − r| = {} m)",
                    Num(g.base_radius_m),
                    Num(g.platform_radius_m),
                    Num(g.link_length_m),
                    Num((g.base_radius_m - g.platform_radius_m).abs())
                ),
            }
        })?;
        mechanism.geometry.home_z_m = match &raw.geometry.home_z_m {
            Some(z) => v.finite_within("geometry.home_z_m", z, MAX_LENGTH_M, "m")?,
            None => mechanism.default_home_z(tilt),
        };
        let home = crate::model::Pose::new(tilt.0, tilt.1, mechanism.geometry.home_z_m);
        if raw.geometry.home_z_m.is_none()
            && let Err(e) = crate::model::Kinematics::at(&mechanism, home)
        {
            let g = &mechanism.geometry;
            let e = if g.home_z_m.is_finite() {
                e.to_string()
            } else {
                "no link reaches its slider".to_owned()
            };
            return Err(MechanismError::NoReachablePose {
                origin: origin.to_owned(),
                reason: format!(
                    "with R = {} m, r = {} m, l = {} m and rails at θ = {}°, no height puts \
                     the sliders at h = {} m, mid-rail (give geometry.home_z_m to choose \
                     another home): {e}",
                    Num(g.base_radius_m),
                    Num(g.platform_radius_m),
                    Num(g.link_length_m),
                    Num(g.rail_inclination_deg),
                    Num(mechanism.default_home_travel()),
                ),
            });
        }
        if let Err(e) = crate::model::Kinematics::at(&mechanism, home) {
            let span = raw
                .geometry
                .home_z_m
                .as_ref()
                .map(|z| z.span())
                .unwrap_or(0..0);
            return Err(v.invalid(
                "geometry.home_z_m",
                span,
                format!("the home pose is not reachable: {e}"),
            ));
        }
        Ok(mechanism)
    }

    /// The first tilt (α, β) on a coarse grid, starting from (0, 0), at which every leg reaches
    /// its rail (rail limits aside, which a suitable z always satisfies when they are wide enough).
    /// With inclined rails the reach depends on z, and at zero tilt some z always lets every leg
    /// reach (the three legs are alike there), so the search is only for vertical rails.
    fn find_reachable_tilt(&self) -> Option<(f64, f64)> {
        let g = &self.geometry;
        if !g.rails_vertical() {
            return Some((0.0, 0.0));
        }
        let ok = |a: f64, b: f64| {
            let pose = crate::model::Pose::new(a, b, 0.0);
            crate::model::kinematics::leg_reaches(self, pose)
        };
        if (g.base_radius_m - g.platform_radius_m).abs() < g.link_length_m {
            return Some((0.0, 0.0));
        }
        let steps = 33;
        let limit = 80f64.to_radians();
        (0..steps * steps)
            .map(|k| {
                let a = -limit + 2.0 * limit * (k / steps) as f64 / (steps - 1) as f64;
                let b = -limit + 2.0 * limit * (k % steps) as f64 / (steps - 1) as f64;
                (a, b)
            })
            .find(|&(a, b)| ok(a, b))
    }

    /// The slider travel that the default home pose aims at: mid-rail, or h = l from the one
    /// end there is, or h = l for unbounded rails.
    fn default_home_travel(&self) -> f64 {
        let g = &self.geometry;
        match (g.rail_min_m, g.rail_max_m) {
            (Some(lo), Some(hi)) => 0.5 * (lo + hi),
            (Some(lo), None) => lo + g.link_length_m,
            (None, Some(hi)) => hi - g.link_length_m,
            (None, None) => g.link_length_m,
        }
    }

    /// Without `home_z_m`, the home pose puts the sliders at [`Self::default_home_travel`]: for
    /// each leg the z at which the link from B_i = A_i + h e_i reaches P_i, the upper root of
    /// |P_i(z) − B_i| = l, averaged over the legs (they agree at zero tilt). NaN where no z does.
    fn default_home_z(&self, tilt: (f64, f64)) -> f64 {
        let g = &self.geometry;
        let target_h = self.default_home_travel();
        let probe = crate::model::Pose::new(tilt.0, tilt.1, 0.0);
        let Some(points) = crate::model::kinematics::platform_points_unchecked(self, probe) else {
            return f64::NAN;
        };
        let cs = g.rail_cos_sin();
        let l2 = g.link_length_m.powi(2);
        let mut sum = 0.0;
        for (axes, point) in self.legs.iter().zip(points) {
            let slider =
                axes.radial * g.base_radius_m + Geometry::rail_direction(axes, cs) * target_h;
            let q = point - slider;
            // |q + z e_z|² = l²: z² + 2 q_z z + |q|² − l² = 0.
            let radicand = q.z * q.z - q.norm_squared() + l2;
            sum += -q.z + radicand.sqrt();
        }
        sum / 3.0
    }
}

/// A TOML basic string.
fn toml_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The shipped preset names, comma-separated.
pub fn preset_names() -> String {
    PRESETS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why a mechanism could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MechanismError {
    #[error(transparent)]
    Source(#[from] SourceError),
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    #[error("{origin}: the geometry has no reachable pose: {reason}")]
    NoReachablePose { origin: String, reason: String },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMechanism {
    name: Option<String>,
    description: Option<String>,
    gravity_mps2: Option<Spanned<Exactly<f64, 3>>>,
    geometry: RawGeometry,
    platform: RawBody,
    link: RawBody,
    slider: RawSlider,
    joints: Option<RawJoints>,
    drives: Option<RawDrives>,
    shapes: Option<RawShapes>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShapes {
    link_radius_m: Option<Spanned<f64>>,
    joint_radius_m: Option<Spanned<f64>>,
    slider_size_m: Option<Spanned<Exactly<f64, 3>>>,
    rail_radius_m: Option<Spanned<f64>>,
    platform_thickness_m: Option<Spanned<f64>>,
    base_thickness_m: Option<Spanned<f64>>,
    clearance_m: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoints {
    spherical_max_deg: Option<Spanned<f64>>,
    spherical_axis: Option<Spanned<Exactly<f64, 3>>>,
    revolute_min_deg: Option<Spanned<f64>>,
    revolute_max_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDrives {
    force_max_n: Option<Spanned<f64>>,
    speed_max_mps: Option<Spanned<f64>>,
    acceleration_max_mps2: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    base_radius_m: Spanned<f64>,
    platform_radius_m: Spanned<f64>,
    link_length_m: Spanned<f64>,
    home_z_m: Option<Spanned<f64>>,
    rail_min_m: Option<Spanned<f64>>,
    rail_max_m: Option<Spanned<f64>>,
    rail_inclination_deg: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    mass_kg: Spanned<f64>,
    inertia_kgm2: Spanned<RawInertia>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSlider {
    mass_kg: Spanned<f64>,
    stiffness_n_per_m: Option<Spanned<f64>>,
    friction_coulomb_n: Option<Spanned<f64>>,
    friction_viscous_n_s_per_m: Option<Spanned<f64>>,
    friction_smoothing_mps: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawInertia {
    /// Its shape (three numbers, or three rows of three) is checked with the field's name.
    Diagonal(Vec<f64>),
    Full(Vec<Vec<f64>>),
}

struct Validator<'a>(Source<'a>);

impl Validator<'_> {
    /// `[joints]`: a cone above 0° and below 180°, an axis of three finite numbers not all
    /// zero (made a unit vector), a revolute range within ±180° with its minimum below its
    /// maximum.
    fn joints(&self, raw: &RawJoints) -> Result<super::joints::JointLimits, MechanismError> {
        let spherical_max_deg = raw
            .spherical_max_deg
            .as_ref()
            .map(|x| {
                let field = "joints.spherical_max_deg";
                let deg = self.finite(field, x)?;
                if deg > 0.0 && deg < 180.0 {
                    Ok(deg)
                } else {
                    Err(self.invalid(
                        field,
                        x.span(),
                        format!(
                            "must be above 0 and below 180 degrees (a ball joint's cone \
                             half-angle), got {}",
                            Num(deg)
                        ),
                    ))
                }
            })
            .transpose()?;
        let spherical_axis = raw
            .spherical_axis
            .as_ref()
            .map(|a| {
                let field = "joints.spherical_axis";
                let Exactly([x, y, z]) = *a.get_ref();
                let axis = Vector3::new(x, y, z);
                if !axis.iter().all(|c| c.is_finite()) {
                    return Err(self.invalid(
                        field,
                        a.span(),
                        "every component must be finite".into(),
                    ));
                }
                let n = axis.norm();
                if !(n > 1e-12 && n.is_finite()) {
                    return Err(self.invalid(
                        field,
                        a.span(),
                        "must have a length (it is the housing's axis; [0, 0, 1] is the \
                         platform's normal)"
                            .into(),
                    ));
                }
                Ok(axis / n)
            })
            .transpose()?;
        let angle = |field: &str, x: &Option<Spanned<f64>>| {
            x.as_ref()
                .map(|x| self.finite_within(field, x, 180.0, "degrees"))
                .transpose()
        };
        let revolute_min_deg = angle("joints.revolute_min_deg", &raw.revolute_min_deg)?;
        let revolute_max_deg = angle("joints.revolute_max_deg", &raw.revolute_max_deg)?;
        if let (Some(lo), Some(hi), Some(span)) = (
            revolute_min_deg,
            revolute_max_deg,
            raw.revolute_max_deg.as_ref(),
        ) && hi <= lo
        {
            return Err(self.invalid(
                "joints.revolute_max_deg",
                span.span(),
                format!(
                    "must be above joints.revolute_min_deg = {}, got {}",
                    Num(lo),
                    Num(hi)
                ),
            ));
        }
        Ok(super::joints::JointLimits {
            spherical_max_deg,
            spherical_axis,
            revolute_min_deg,
            revolute_max_deg,
        })
    }

    /// `[drives]`: each limit positive and within its physical range.
    fn drives(&self, raw: &RawDrives) -> Result<DriveLimits, MechanismError> {
        use crate::limits::physical::{MAX_ACCELERATION_MPS2, MAX_FORCE_N, MAX_SPEED_MPS};
        let limit = |field: &str, x: &Option<Spanned<f64>>, max: f64, unit: &str| {
            x.as_ref()
                .map(|x| self.positive_at_most(field, x, max, unit))
                .transpose()
        };
        Ok(DriveLimits {
            force_max_n: limit("drives.force_max_n", &raw.force_max_n, MAX_FORCE_N, "N")?,
            speed_max_mps: limit(
                "drives.speed_max_mps",
                &raw.speed_max_mps,
                MAX_SPEED_MPS,
                "m/s",
            )?,
            acceleration_max_mps2: limit(
                "drives.acceleration_max_mps2",
                &raw.acceleration_max_mps2,
                MAX_ACCELERATION_MPS2,
                "m/s²",
            )?,
        })
    }

    /// `[shapes]`: every size positive and at most [`MAX_LENGTH_M`], the clearance zero or
    /// more.
    fn shapes(&self, raw: &RawShapes) -> Result<super::shapes::ShapeFields, MechanismError> {
        let size = |field: &str, x: &Option<Spanned<f64>>| {
            x.as_ref()
                .map(|x| self.positive_at_most(field, x, MAX_LENGTH_M, "m"))
                .transpose()
        };
        let slider_size_m = raw
            .slider_size_m
            .as_ref()
            .map(|a| {
                let field = "shapes.slider_size_m";
                let Exactly(sizes) = *a.get_ref();
                if sizes
                    .iter()
                    .all(|x| x.is_finite() && *x > 0.0 && *x <= MAX_LENGTH_M)
                {
                    Ok(sizes)
                } else {
                    Err(self.invalid(
                        field,
                        a.span(),
                        format!(
                            "every size (across, deep, along the rail) must be above 0 and at \
                             most {MAX_LENGTH_M} m, got [{}, {}, {}]",
                            Num(sizes[0]),
                            Num(sizes[1]),
                            Num(sizes[2])
                        ),
                    ))
                }
            })
            .transpose()?;
        Ok(super::shapes::ShapeFields {
            link_radius_m: size("shapes.link_radius_m", &raw.link_radius_m)?,
            joint_radius_m: size("shapes.joint_radius_m", &raw.joint_radius_m)?,
            slider_size_m,
            rail_radius_m: size("shapes.rail_radius_m", &raw.rail_radius_m)?,
            platform_thickness_m: size("shapes.platform_thickness_m", &raw.platform_thickness_m)?,
            base_thickness_m: size("shapes.base_thickness_m", &raw.base_thickness_m)?,
            clearance_m: raw
                .clearance_m
                .as_ref()
                .map(|x| self.non_negative_at_most("shapes.clearance_m", x, MAX_LENGTH_M, "m"))
                .transpose()?,
        })
    }

    fn invalid(&self, field: &str, span: Range<usize>, message: String) -> MechanismError {
        self.0.invalid(field, span, message).into()
    }

    fn finite(&self, field: &str, value: &Spanned<f64>) -> Result<f64, MechanismError> {
        let x = *value.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!("must be finite, got {}", Num(x)),
            ))
        }
    }

    fn inclination(&self, value: &Spanned<f64>) -> Result<f64, MechanismError> {
        let field = "geometry.rail_inclination_deg";
        let x = self.finite(field, value)?;
        if (0.0..=MAX_RAIL_INCLINATION_DEG).contains(&x) {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!(
                    "must be 0 to {} degrees (90 is vertical), got {}",
                    Num(MAX_RAIL_INCLINATION_DEG),
                    Num(x)
                ),
            ))
        }
    }

    /// Positive and at most `max` (its unit `unit`): the field's physical range.
    fn positive_at_most(
        &self,
        field: &str,
        value: &Spanned<f64>,
        max: f64,
        unit: &str,
    ) -> Result<f64, MechanismError> {
        let x = self.positive(field, value)?;
        if x <= max {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!("must be at most {} {unit}, got {}", Num(max), Num(x)),
            ))
        }
    }

    /// Not negative and at most `max` (its unit `unit`).
    fn non_negative_at_most(
        &self,
        field: &str,
        value: &Spanned<f64>,
        max: f64,
        unit: &str,
    ) -> Result<f64, MechanismError> {
        let x = self.finite(field, value)?;
        if (0.0..=max).contains(&x) {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!("must be 0 to {} {unit}, got {}", Num(max), Num(x)),
            ))
        }
    }

    /// Finite and within ±`max` (its unit `unit`).
    fn finite_within(
        &self,
        field: &str,
        value: &Spanned<f64>,
        max: f64,
        unit: &str,
    ) -> Result<f64, MechanismError> {
        let x = self.finite(field, value)?;
        if x.abs() <= max {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!("must be within ±{} {unit}, got {}", Num(max), Num(x)),
            ))
        }
    }

    fn positive(&self, field: &str, value: &Spanned<f64>) -> Result<f64, MechanismError> {
        let x = self.finite(field, value)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(
                field,
                value.span(),
                format!("must be positive, got {}", Num(x)),
            ))
        }
    }

    fn body(
        &self,
        section: &str,
        mass: &Spanned<f64>,
        inertia: &Spanned<RawInertia>,
    ) -> Result<Body, MechanismError> {
        let mass_kg =
            self.positive_at_most(&format!("{section}.mass_kg"), mass, MAX_MASS_KG, "kg")?;
        let field = format!("{section}.inertia_kgm2");
        let fail = |message: String| self.invalid(&field, inertia.span(), message);
        let m = match inertia.get_ref() {
            RawInertia::Diagonal(d) if d.len() == 3 => {
                Matrix3::from_diagonal(&Vector3::new(d[0], d[1], d[2]))
            }
            RawInertia::Full(rows) if rows.len() == 3 && rows.iter().all(|r| r.len() == 3) => {
                Matrix3::from_fn(|i, j| rows[i][j])
            }
            RawInertia::Diagonal(d) => {
                return Err(fail(format!(
                    "must be a diagonal [xx, yy, zz] (3 numbers) or a full 3x3 [[..], [..], \
                     [..]], got {} numbers",
                    d.len()
                )));
            }
            RawInertia::Full(rows) => {
                let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
                return Err(fail(format!(
                    "must be a full 3x3 [[..], [..], [..]] (3 rows of 3) or a diagonal \
                     [xx, yy, zz], got rows of {}",
                    shape.join(", ")
                )));
            }
        };
        if !m.iter().all(|x| x.is_finite()) {
            return Err(fail("every entry must be finite".into()));
        }
        if !m.iter().all(|x| x.abs() <= MAX_INERTIA_KGM2) {
            return Err(fail(format!(
                "every entry must be within ±{MAX_INERTIA_KGM2:e} kg·m²"
            )));
        }
        let scale = m.abs().max();
        if (m - m.transpose()).abs().max() > 1e-12 * scale {
            return Err(fail(format!("must be symmetric, got {}", Inertia(&m))));
        }
        if scale == 0.0 || m.cholesky().is_none() {
            return Err(fail(format!(
                "must be positive definite, got {}",
                Inertia(&m)
            )));
        }
        Ok(Body {
            mass_kg,
            inertia_kgm2: m,
        })
    }
}

struct Inertia<'a>(&'a Matrix3<f64>);

impl fmt::Display for Inertia<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = self.0;
        write!(f, "[")?;
        for i in 0..3 {
            let sep = if i == 0 { "" } else { ", " };
            write!(f, "{sep}[{}, {}, {}]", m[(i, 0)], m[(i, 1)], m[(i, 2)])?;
        }
        write!(f, "]")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same design through its file, and to the rounding of a derived value; a different
    /// one for any number moved beyond it, an optional field given or not, the name aside.
    #[test]
    fn same_design_compares_every_number_and_nothing_else() {
        let paper = Mechanism::paper();
        let again = Mechanism::from_toml_str(&paper.to_toml(), "again").unwrap();
        assert!(paper.same_design(&again, 0.0));
        let mut renamed = paper.clone();
        renamed.name = "another".into();
        renamed.description = "words".into();
        assert!(paper.same_design(&renamed, 0.0));
        let nudge = |f: &dyn Fn(&mut Mechanism)| {
            let mut m = paper.clone();
            f(&mut m);
            m
        };
        let rounded = nudge(&|m| m.geometry.home_z_m *= 1.0 + 4e-16);
        assert!(paper.same_design(&rounded, 1e-12) && !paper.same_design(&rounded, 0.0));
        for (what, other) in [
            ("home z", nudge(&|m| m.geometry.home_z_m *= 1.0 + 1e-9)),
            ("θ", nudge(&|m| m.geometry.rail_inclination_deg = 89.0)),
            ("rail end", nudge(&|m| m.geometry.rail_max_m = Some(0.07))),
            ("I_p", nudge(&|m| m.platform.inertia_kgm2[(1, 1)] *= 2.0)),
            ("I_l", nudge(&|m| m.link.inertia_kgm2[(0, 0)] *= 2.0)),
            ("slider", nudge(&|m| m.slider_mass_kg *= 2.0)),
            ("friction", nudge(&|m| m.slider_friction.coulomb_n = 0.1)),
            (
                "stiffness",
                nudge(&|m| m.actuator_stiffness_n_per_m = Some(1e5)),
            ),
            ("gravity", nudge(&|m| m.gravity_mps2.z = -9.80665)),
        ] {
            assert!(!paper.same_design(&other, 1e-12), "{what}");
            assert!(!other.same_design(&paper, 1e-12), "{what}");
        }
    }
}
