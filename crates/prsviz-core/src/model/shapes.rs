//! The parts' solid shapes (docs/real-machine.md, "Parts that meet"): one definition of every
//! part's size, used by the interference check ([`super::interference`]) and by the renderer,
//! which draws exactly these solids. A mechanism file's `[shapes]` may set the sizes; what it
//! leaves out follows the mechanism's own dimensions, as the parts have always been drawn.
//! Without a `[shapes]` section nothing is checked for interference (the paper's figures stay
//! as they are) and the parts are drawn at their default sizes.

use nalgebra::Vector3;

use super::mechanism::{Geometry, Mechanism};

/// What a `[shapes]` section sets (`None`: the default, below). Lengths in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShapeFields {
    /// Each link's radius (a capsule from its revolute joint to its ball joint).
    pub link_radius_m: Option<f64>,
    /// Each ball joint's radius (a ball about the joint's centre, part of the platform).
    pub joint_radius_m: Option<f64>,
    /// Each slider block's full size: across its rail (along t_i), in depth (towards the
    /// mechanism's axis) and along its rail.
    pub slider_size_m: Option<[f64; 3]>,
    /// Each rail's radius (a cylinder from its foot on the base).
    pub rail_radius_m: Option<f64>,
    /// The platform plate's thickness.
    pub platform_thickness_m: Option<f64>,
    /// The base plate's thickness (its top face is the plane z = 0).
    pub base_thickness_m: Option<f64>,
    /// The smallest gap two parts that are not joined may leave: a pose where two come closer
    /// is an interference. 0 by default: parts may touch, not overlap.
    pub clearance_m: Option<f64>,
}

/// Every part's size, resolved from a mechanism's `[shapes]` and its dimensions (R the base
/// radius, r the platform radius). Defaults, with the reasons:
///
/// - link radius 0.055 R, rail radius 0.055 R: a rod of a tenth of the base radius across,
///   what a printed or machined prototype of the paper's size (R = 55 mm: 6 mm rods) uses;
/// - ball joint radius 0.1 R (11 mm across at R = 55 mm, an M4 to M5 rod end's ball);
/// - slider block 0.26 R × 0.2 R × 0.4 R (across × deep × along its rail): a carriage about
///   twice the rail across, as a miniature linear guide's;
/// - revolute pin 0.8 × the ball's radius, 0.38 R long (across the block and beyond it);
/// - platform plate of radius r + 0.02 R and thickness 0.14 r, its underside 0.35 × the
///   ball's radius above the joints' centres (the balls sit in its rim);
/// - base plate of radius 1.3 R and thickness 0.09 R, under the plane z = 0;
/// - clearance 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shapes {
    pub link_radius_m: f64,
    pub joint_radius_m: f64,
    /// Half the slider block's size: across (t_i), deep, along the rail (e_i).
    pub slider_half_m: Vector3<f64>,
    pub revolute_radius_m: f64,
    pub revolute_half_length_m: f64,
    pub rail_radius_m: f64,
    pub platform_radius_m: f64,
    pub platform_thickness_m: f64,
    /// How far the plate's underside lies above the joints' centres, along its normal.
    pub platform_offset_m: f64,
    pub base_radius_m: f64,
    pub base_thickness_m: f64,
    pub clearance_m: f64,
}

impl Shapes {
    /// The sizes of `mech`'s parts: its `[shapes]`, and the defaults for what it leaves out.
    pub fn of(mech: &Mechanism) -> Self {
        Self::resolve(&mech.geometry, &mech.shapes.unwrap_or_default())
    }

    /// The sizes `fields` set, and the defaults of `geometry` for the others.
    pub fn resolve(geometry: &Geometry, fields: &ShapeFields) -> Self {
        let big_r = geometry.base_radius_m;
        let r = geometry.platform_radius_m;
        let joint_radius_m = fields.joint_radius_m.unwrap_or(0.1 * big_r);
        let slider = fields
            .slider_size_m
            .unwrap_or([0.26 * big_r, 0.2 * big_r, 0.4 * big_r]);
        Self {
            link_radius_m: fields.link_radius_m.unwrap_or(0.055 * big_r),
            joint_radius_m,
            slider_half_m: Vector3::new(slider[0], slider[1], slider[2]) / 2.0,
            revolute_radius_m: 0.8 * joint_radius_m,
            revolute_half_length_m: 0.19 * big_r,
            rail_radius_m: fields.rail_radius_m.unwrap_or(0.055 * big_r),
            platform_radius_m: r + 0.02 * big_r,
            platform_thickness_m: fields.platform_thickness_m.unwrap_or(0.14 * r),
            platform_offset_m: 0.35 * joint_radius_m,
            base_radius_m: 1.3 * big_r,
            base_thickness_m: fields.base_thickness_m.unwrap_or(0.09 * big_r),
            clearance_m: fields.clearance_m.unwrap_or(0.0),
        }
    }

    /// Each rail's length from its foot along the rail: to its upper end stop where the rail
    /// has one (the block at h = `rail_max_m` touches it), else a little above the home pose's
    /// sliders and the highest slider of the motion shown (`highest_slider_m`), so that the
    /// rail holds every slider.
    pub fn rail_top_m(&self, geometry: &Geometry, highest_slider_m: Option<f64>) -> f64 {
        match geometry.rail_max_m {
            Some(hi) => hi + self.slider_half_m.z,
            None => {
                let big_r = geometry.base_radius_m;
                let l = geometry.link_length_m;
                let slider_top = highest_slider_m.map_or(0.0, |h| h + 0.2 * big_r + 0.15 * l);
                (geometry.home_z_m + 0.35 * l).max(slider_top)
            }
        }
    }
}
