//! The mechanism as a list of parts to draw: unit meshes placed by a transform, each with a
//! colour. Pure geometry (glam), no GPU: the renderer draws whatever this produces.
//!
//! Sizes are the core's solids (`prsviz_core::model::shapes`): a mechanism file's `[shapes]`,
//! else rails, sliders and joints scaled with the base radius R and the platform with r; the
//! links run exactly from B_i to P_i. The interference check tests these same solids.

use glam::{Mat3, Mat4, Quat, Vec3};
use prsviz_core::human::Num;

use prsviz_core::model::mechanism::Mechanism;
use prsviz_core::model::{Coupling, Kinematics};

/// The unit meshes parts are made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// Radius 1, axis z from 0 to 1.
    Cylinder,
    /// Radius 1 about the origin.
    Sphere,
    /// The cube [−1, 1]³.
    Cube,
}

/// How a part is shaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Material {
    /// Lit by the key and fill lights.
    Lit,
    /// The floor: a grid and a soft contact shadow under the mechanism.
    Floor,
    /// Translucent, drawn after everything else and casting no shadow: a second design shown
    /// beside the first (the window's ghost of design A).
    Ghost,
}

/// What a part is, so tests and overlays can find it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Base,
    Floor,
    Rail(usize),
    /// The end stops of rail i, where its slider's block touches at the rail ends.
    RailStop(usize),
    Slider(usize),
    Revolute(usize),
    Link(usize),
    Spherical(usize),
    Platform,
    /// A part of a ghost (a second design drawn translucent over the first).
    Ghost,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Part {
    pub role: Role,
    pub shape: Shape,
    pub material: Material,
    pub world_from_part: Mat4,
    /// Linear-light RGB.
    pub colour: Vec3,
}

/// Colours of the parts that do not show ICI (linear light).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    pub base: Vec3,
    pub rail: Vec3,
    pub joint: Vec3,
    pub platform: Vec3,
    pub floor: Vec3,
}

impl Default for Palette {
    fn default() -> Self {
        Self {
            base: srgb(0x3a, 0x3f, 0x47),
            rail: srgb(0xb8, 0xbe, 0xc6),
            joint: srgb(0x8a, 0x90, 0x99),
            platform: srgb(0xd9, 0xd4, 0xcb),
            floor: srgb(0xee, 0xef, 0xf1),
        }
    }
}

/// An sRGB byte triple in linear light.
pub fn srgb(r: u8, g: u8, b: u8) -> Vec3 {
    let f = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    Vec3::new(f(r), f(g), f(b))
}

/// Linear light to sRGB-encoded values in [0, 1].
pub fn linear_to_srgb(c: Vec3) -> Vec3 {
    let f = |c: f32| {
        if c <= 0.0031308 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// Maps an ICI value to a viridis colour over a fixed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IciColormap {
    pub min: f64,
    pub max: f64,
}

impl Default for IciColormap {
    /// ICI lies in (0, 1); over the paper's workspace it stays below about 0.6, so the default
    /// range [0, 0.6] spends the colours where the values are (values above saturate).
    fn default() -> Self {
        Self { min: 0.0, max: 0.6 }
    }
}

impl IciColormap {
    /// A range given by a user: within the index's own range, 0 ≤ `min` < `max` ≤ 1
    /// (ICI = 1 − e^(−δ)); the message says so otherwise.
    pub fn checked(min: f64, max: f64) -> Result<Self, String> {
        if !(min.is_finite() && max.is_finite() && min < max) {
            return Err(format!(
                "the ICI range {}:{} needs finite MIN below MAX",
                Num(min),
                Num(max)
            ));
        }
        if min < 0.0 || max > 1.0 {
            return Err(format!(
                "the ICI range {}:{}: the ICI lies in 0 to 1, so must MIN and MAX",
                Num(min),
                Num(max)
            ));
        }
        Ok(Self { min, max })
    }

    /// The position of `ici` in the range, clamped to [0, 1].
    pub fn unit(&self, ici: f64) -> f64 {
        ((ici - self.min) / (self.max - self.min)).clamp(0.0, 1.0)
    }

    /// The sRGB bytes of `ici`.
    pub fn srgb8(&self, ici: f64) -> [u8; 3] {
        let c = colorous::VIRIDIS.eval_continuous(self.unit(ici));
        [c.r, c.g, c.b]
    }

    /// The linear-light colour of `ici`.
    pub fn linear(&self, ici: f64) -> Vec3 {
        let [r, g, b] = self.srgb8(ici);
        srgb(r, g, b)
    }
}

/// The world transform of a unit cylinder from `a` to `b` with `radius`.
fn cylinder_between(a: Vec3, b: Vec3, radius: f32) -> Mat4 {
    let axis = b - a;
    let len = axis.length();
    let rot = Quat::from_rotation_arc(Vec3::Z, axis / len.max(f32::MIN_POSITIVE));
    Mat4::from_scale_rotation_translation(Vec3::new(radius, radius, len), rot, a)
}

fn v3(v: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Dimensions of the parts that are not fixed by the kinematics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proportions {
    pub base_thickness_m: f32,
    pub base_radius_m: f32,
    pub rail_radius_m: f32,
    /// The rail's length from its foot, along the rail (its top for vertical rails).
    pub rail_top_m: f32,
    /// Where the slider's block touches its end stops (the travel h at the rail ends, less and
    /// plus the block's half-length, along the rail), when the mechanism has rail ends.
    pub rail_stops_m: [Option<f32>; 2],
    pub slider_half_m: Vec3,
    pub link_radius_m: f32,
    pub joint_radius_m: f32,
    pub revolute_radius_m: f32,
    pub revolute_half_length_m: f32,
    pub platform_radius_m: f32,
    pub platform_thickness_m: f32,
    /// The plate's underside above the joints' centres, along its normal.
    pub platform_offset_m: f32,
}

impl Proportions {
    /// `highest_slider_m`: the highest slider of the motion being shown, so the rails reach it.
    /// The sizes are the core's (`prsviz_core::model::shapes::Shapes`: the mechanism file's `[shapes]`, else the
    /// defaults), so what is drawn is what the interference check tests; the defaults are
    /// worked in f32 as they have always been drawn (the same as the core's in f64 to
    /// rounding, tested), so a mechanism without `[shapes]` draws to the same bits as before.
    pub fn of(mech: &Mechanism, highest_slider_m: Option<f64>) -> Self {
        let g = &mech.geometry;
        let f = mech.shapes.unwrap_or_default();
        let big_r = g.base_radius_m as f32;
        let r = g.platform_radius_m as f32;
        let l = g.link_length_m as f32;
        let or = |given: Option<f64>, default: f32| given.map_or(default, |x| x as f32);
        let slider_half_m = f.slider_size_m.map_or(
            Vec3::new(0.13 * big_r, 0.1 * big_r, 0.2 * big_r),
            |[a, b, c]| Vec3::new(a as f32, b as f32, c as f32) / 2.0,
        );
        let joint_radius_m = or(f.joint_radius_m, 0.1 * big_r);
        // With an upper rail end the rail is drawn exactly to it: the block at h = rail_max
        // touches its stop at the rail's top. Unbounded rails reach a little above the highest
        // slider shown (`Shapes::rail_top_m`).
        let rail_top = match g.rail_max_m {
            Some(hi) => hi as f32 + slider_half_m.z,
            None => {
                let slider_top =
                    highest_slider_m.map_or(0.0, |h| h as f32 + 0.2 * big_r + 0.15 * l);
                ((g.home_z_m as f32) + 0.35 * l).max(slider_top)
            }
        };
        Self {
            base_thickness_m: or(f.base_thickness_m, 0.09 * big_r),
            base_radius_m: 1.3 * big_r,
            rail_radius_m: or(f.rail_radius_m, 0.055 * big_r),
            rail_top_m: rail_top,
            rail_stops_m: [
                g.rail_min_m.map(|lo| lo as f32 - slider_half_m.z),
                g.rail_max_m.map(|hi| hi as f32 + slider_half_m.z),
            ],
            slider_half_m,
            link_radius_m: or(f.link_radius_m, 0.055 * big_r),
            joint_radius_m,
            revolute_radius_m: 0.8 * joint_radius_m,
            revolute_half_length_m: 0.19 * big_r,
            platform_radius_m: r + 0.2 * 0.1 * big_r,
            platform_thickness_m: or(f.platform_thickness_m, 0.14 * r),
            platform_offset_m: 0.35 * joint_radius_m,
        }
    }
}

/// Everything the renderer needs for one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub parts: Vec<Part>,
    /// The point the default camera looks at.
    pub focus: Vec3,
    /// A radius that holds the whole mechanism.
    pub extent_m: f32,
    /// Where the floor lies (just under the base plate).
    pub floor_z_m: f32,
    pub base_radius_m: f32,
}

/// Builds the scene of a pose; links and sliders take the colour of their leg's ICI, or a
/// neutral grey when the coupling is unknown (`None`).
pub fn build_scene(
    mech: &Mechanism,
    kin: &Kinematics,
    coupling: Option<&Coupling>,
    colormap: &IciColormap,
    palette: &Palette,
    highest_slider_m: Option<f64>,
) -> Scene {
    let highest = kin
        .legs
        .iter()
        .map(|l| l.slider_height_m)
        .fold(highest_slider_m.unwrap_or(f64::MIN), f64::max);
    let p = Proportions::of(mech, Some(highest));
    let mut parts = Vec::with_capacity(24);
    let floor_z = -p.base_thickness_m;
    parts.push(Part {
        role: Role::Floor,
        shape: Shape::Cube,
        material: Material::Floor,
        world_from_part: Mat4::from_scale_rotation_translation(
            Vec3::new(
                12.0 * p.base_radius_m,
                12.0 * p.base_radius_m,
                0.001 * p.base_radius_m,
            ),
            Quat::IDENTITY,
            Vec3::new(0.0, 0.0, floor_z - 0.001 * p.base_radius_m),
        ),
        colour: palette.floor,
    });
    parts.push(Part {
        role: Role::Base,
        shape: Shape::Cylinder,
        material: Material::Lit,
        world_from_part: Mat4::from_scale_rotation_translation(
            Vec3::new(p.base_radius_m, p.base_radius_m, p.base_thickness_m),
            Quat::IDENTITY,
            Vec3::new(0.0, 0.0, floor_z),
        ),
        colour: palette.base,
    });
    for (i, (leg, axes)) in kin.legs.iter().zip(mech.legs()).enumerate() {
        let ici_colour = coupling.map_or(Vec3::splat(0.35), |c| colormap.linear(c.ici[i]));
        let foot = v3(&(axes.radial * mech.geometry.base_radius_m));
        let tangential = v3(&axes.tangential);
        // The rail runs from its foot on the base along e_i (vertical, or leaning by θ).
        let along = v3(&leg.rail_direction);
        parts.push(Part {
            role: Role::Rail(i),
            shape: Shape::Cylinder,
            material: Material::Lit,
            world_from_part: cylinder_between(foot, foot + along * p.rail_top_m, p.rail_radius_m),
            colour: palette.rail,
        });
        // End stops: short collars on the rail where the block touches at each rail end.
        for stop in p.rail_stops_m.iter().flatten() {
            let at = foot + along * *stop;
            let half = 0.04 * p.slider_half_m.z;
            parts.push(Part {
                role: Role::RailStop(i),
                shape: Shape::Cylinder,
                material: Material::Lit,
                world_from_part: cylinder_between(
                    at - along * half,
                    at + along * half,
                    2.0 * p.rail_radius_m,
                ),
                colour: palette.joint,
            });
        }
        let b = v3(&leg.slider_m);
        // The slider block sits on the rail, its long side along it, its face towards the
        // centre: (t_i, e_i × t_i, e_i), which is (t_i, u_i, e_z) for vertical rails.
        let frame = Mat3::from_cols(tangential, along.cross(tangential), along);
        parts.push(Part {
            role: Role::Slider(i),
            shape: Shape::Cube,
            material: Material::Lit,
            world_from_part: Mat4::from_mat3(frame)
                .mul_mat4(&Mat4::from_scale(p.slider_half_m))
                .with_translation(b),
            colour: ici_colour,
        });
        parts.push(Part {
            role: Role::Revolute(i),
            shape: Shape::Cylinder,
            material: Material::Lit,
            world_from_part: cylinder_between(
                b - tangential * p.revolute_half_length_m,
                b + tangential * p.revolute_half_length_m,
                p.revolute_radius_m,
            ),
            colour: palette.joint,
        });
        let pp = v3(&leg.platform_point_m);
        parts.push(Part {
            role: Role::Link(i),
            shape: Shape::Cylinder,
            material: Material::Lit,
            world_from_part: cylinder_between(b, pp, p.link_radius_m),
            colour: ici_colour,
        });
        parts.push(Part {
            role: Role::Spherical(i),
            shape: Shape::Sphere,
            material: Material::Lit,
            world_from_part: Mat4::from_scale_rotation_translation(
                Vec3::splat(p.joint_radius_m),
                Quat::IDENTITY,
                pp,
            ),
            colour: palette.joint,
        });
    }
    let t = &kin.platform.world_from_platform;
    let rot = Mat3::from_cols(
        Vec3::new(t[(0, 0)] as f32, t[(1, 0)] as f32, t[(2, 0)] as f32),
        Vec3::new(t[(0, 1)] as f32, t[(1, 1)] as f32, t[(2, 1)] as f32),
        Vec3::new(t[(0, 2)] as f32, t[(1, 2)] as f32, t[(2, 2)] as f32),
    );
    let centre = v3(&kin.platform.position_m);
    let normal = rot * Vec3::Z;
    parts.push(Part {
        role: Role::Platform,
        shape: Shape::Cylinder,
        material: Material::Lit,
        world_from_part: Mat4::from_mat3(rot)
            .mul_mat4(&Mat4::from_scale(Vec3::new(
                p.platform_radius_m,
                p.platform_radius_m,
                p.platform_thickness_m,
            )))
            // The plate sits on the spherical joints: its underside a little above their centres
            // (`platform_offset_m`, worked as (n · 0.35) · r_j, the bits it has always had).
            .with_translation(centre + normal * 0.35 * p.joint_radius_m),
        colour: palette.platform,
    });
    let top = p.rail_top_m.max(centre.z + p.platform_thickness_m);
    Scene {
        parts,
        focus: Vec3::new(0.0, 0.0, 0.45 * top),
        extent_m: (p.base_radius_m.powi(2) + (0.55 * top).powi(2)).sqrt(),
        floor_z_m: floor_z,
        base_radius_m: p.base_radius_m,
    }
}

trait WithTranslation {
    fn with_translation(self, t: Vec3) -> Self;
}

impl WithTranslation for Mat4 {
    fn with_translation(mut self, t: Vec3) -> Self {
        self.w_axis = t.extend(1.0);
        self
    }
}

/// The ghost's colour (linear light): an orange, apart from the ICI colours (viridis) and the greys of the palette.
pub const GHOST_COLOUR: Vec3 = Vec3::new(0.95, 0.30, 0.05);

/// Adds `other`'s moving parts (rails, sliders, links, joints, platform; not its floor or base
/// plate) to `scene` as a translucent ghost.
pub fn add_ghost(scene: &mut Scene, other: &Scene) {
    scene.parts.extend(
        other
            .parts
            .iter()
            .filter(|p| !matches!(p.role, Role::Floor | Role::Base))
            .map(|p| Part {
                role: Role::Ghost,
                material: Material::Ghost,
                colour: GHOST_COLOUR,
                ..*p
            }),
    );
}
