//! Parts that meet (docs/real-machine.md, "Parts that meet"): at a pose, the smallest clearance
//! between any two parts of the mechanism that are not joined to each other, with the pair
//! named, from the parts' solids ([`super::shapes::Shapes`]).
//!
//! The distances are parry3d-f64's (the rapier project's geometry crate: GJK and EPA on the
//! parts' own convex shapes, a signed distance, negative by the depth where two overlap). Most
//! pairs are far apart at most poses, so each pair is first bounded from below in closed form
//! (the legs' planes, a slab and a cylinder about the plates, bounding spheres): parry is asked
//! only where the bound leaves the answer open, and the answer is the same as asking it for
//! every pair (tested).
//!
//! The solids: each link a capsule from its revolute joint B_i to its ball joint P_i; each rail
//! a cylinder from its foot along e_i to its upper end stop (without a `rail_max_m`, 0.35 l
//! above the home height); each slider a block on its rail and its revolute pin
//! across it; the platform a plate over the three balls of its joints; the base a plate under
//! z = 0. The pairs checked are those not joined (a link is joined to its own slider, and so
//! to its own rail, and to the platform at its ball): every link with every other link, with
//! the other legs' rails and sliders, with the platform (but its own ball, and the stretch of
//! the link within its ball's radius of the ball's centre), and with the base; the platform
//! with every rail, every slider and the base.

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Pose as ParryPose, Rot3, Vector as PVec};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, Segment, Shape};

use super::kinematics::{Kinematics, Placement};
use super::mechanism::Mechanism;
use super::shapes::Shapes;

/// How many pairs are checked.
pub const PAIRS: usize = 28;

/// Each pair's name in a `limited_by` column, `interference:` and the two parts, in the order
/// [`Pair`] numbers them.
pub const PAIR_NAMES: [&str; PAIRS] = [
    "interference:link1-link2",
    "interference:link1-link3",
    "interference:link2-link3",
    "interference:link1-rail2",
    "interference:link1-rail3",
    "interference:link2-rail1",
    "interference:link2-rail3",
    "interference:link3-rail1",
    "interference:link3-rail2",
    "interference:link1-slider2",
    "interference:link1-slider3",
    "interference:link2-slider1",
    "interference:link2-slider3",
    "interference:link3-slider1",
    "interference:link3-slider2",
    "interference:link1-platform",
    "interference:link2-platform",
    "interference:link3-platform",
    "interference:link1-base",
    "interference:link2-base",
    "interference:link3-base",
    "interference:platform-rail1",
    "interference:platform-rail2",
    "interference:platform-rail3",
    "interference:platform-slider1",
    "interference:platform-slider2",
    "interference:platform-slider3",
    "interference:platform-base",
];

/// A part of the mechanism, leg numbers 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    Link(usize),
    Rail(usize),
    Slider(usize),
    Platform,
    Base,
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Part::Link(i) => write!(f, "link {}", i + 1),
            Part::Rail(i) => write!(f, "rail {}", i + 1),
            Part::Slider(i) => write!(f, "slider {}", i + 1),
            Part::Platform => f.write_str("the platform"),
            Part::Base => f.write_str("the base"),
        }
    }
}

/// One of the [`PAIRS`] pairs of parts checked, by its number (the order of [`PAIR_NAMES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Pair(pub usize);

/// The other two legs of leg `i`, in order.
const fn others(i: usize) -> [usize; 2] {
    match i {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

impl Pair {
    /// Every pair, in order.
    pub fn all() -> impl Iterator<Item = Pair> {
        (0..PAIRS).map(Pair)
    }

    /// Its two parts.
    pub fn parts(self) -> (Part, Part) {
        use Part::*;
        let k = self.0;
        match k {
            0 => (Link(0), Link(1)),
            1 => (Link(0), Link(2)),
            2 => (Link(1), Link(2)),
            3..=8 => (Link((k - 3) / 2), Rail(others((k - 3) / 2)[(k - 3) % 2])),
            9..=14 => (Link((k - 9) / 2), Slider(others((k - 9) / 2)[(k - 9) % 2])),
            15..=17 => (Link(k - 15), Platform),
            18..=20 => (Link(k - 18), Base),
            21..=23 => (Platform, Rail(k - 21)),
            24..=26 => (Platform, Slider(k - 24)),
            _ => (Platform, Base),
        }
    }

    /// Its name in a `limited_by` column: `interference:link1-link2`.
    pub fn limit_name(self) -> &'static str {
        PAIR_NAMES[self.0]
    }

    /// The two parts' names joined: `link1-link2`.
    pub fn name(self) -> &'static str {
        &PAIR_NAMES[self.0]["interference:".len()..]
    }
}

/// The smallest clearance at a pose and the pair that leaves it (m; negative by the depth
/// where the two overlap).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    pub pair: Pair,
    pub distance_m: f64,
}

/// What the check finds at a pose: the smallest clearance, and every pair closer than the
/// mechanism's `clearance_m`.
#[derive(Clone, Debug, PartialEq)]
pub struct Interference {
    pub smallest: Clearance,
    /// Every pair closer than the clearance allowed, with its distance, in pair order.
    pub violations: Vec<Clearance>,
}

/// A capsule (a segment swept by a ball): what every part is bounded by in the closed-form
/// bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Hull {
    a: Vector3<f64>,
    b: Vector3<f64>,
    radius: f64,
}

/// A flat cylinder (a plate): centre, unit axis, half its thickness, radius.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plate {
    centre: Vector3<f64>,
    axis: Vector3<f64>,
    half_m: f64,
    radius_m: f64,
}

/// The mechanism's solids at one pose.
#[derive(Clone, Debug)]
pub struct Solids {
    shapes: Shapes,
    links: [Hull; 3],
    /// Each link less the stretch within its ball's radius of the ball's centre (what may
    /// not meet the platform).
    link_tops: [Hull; 3],
    rails: [Hull; 3],
    /// Each slider block's centre and frame (columns t_i, e_i × t_i, e_i).
    sliders: [(Vector3<f64>, Matrix3<f64>); 3],
    /// The radius about a slider's centre that holds its block and pin.
    slider_reach_m: f64,
    balls: [Vector3<f64>; 3],
    plate: Plate,
    /// The platform's centre (the joints' plane) and the radius about it that holds the
    /// plate and the balls.
    platform_centre: Vector3<f64>,
    platform_reach_m: f64,
    base: Plate,
}

/// What does not move with the pose: the parts' sizes, the rails, the base, each slider
/// block's frame (its rail's direction and revolute axis are fixed), and the radii about a
/// slider's and the platform's centre that hold their solids. Made once for a map, a sweep or
/// a run ([`Solids::placed_in`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedSolids {
    shapes: Shapes,
    rails: [Hull; 3],
    /// Each slider block's frame (columns t_i, e_i × t_i, e_i).
    frames: [Matrix3<f64>; 3],
    slider_reach_m: f64,
    platform_reach_m: f64,
    base: Plate,
}

impl FixedSolids {
    /// `mech`'s fixed solids with the sizes `shapes` ([`Shapes::of`]).
    pub fn of(mech: &Mechanism, shapes: &Shapes) -> Self {
        let g = &mech.geometry;
        let cos_sin = g.rail_cos_sin();
        let rail_direction =
            |i: usize| super::mechanism::Geometry::rail_direction(&mech.legs()[i], cos_sin);
        // A rail without an upper end is taken to end 0.35 l above the home height (the
        // renderer draws it on to hold the sliders of the motion shown).
        let top = shapes.rail_top_m(g, None);
        let rails = std::array::from_fn(|i| {
            let foot = mech.legs()[i].radial * g.base_radius_m;
            Hull {
                a: foot,
                b: foot + rail_direction(i) * top,
                radius: shapes.rail_radius_m,
            }
        });
        let frames = std::array::from_fn(|i| {
            let t = mech.legs()[i].tangential;
            let e = rail_direction(i);
            Matrix3::from_columns(&[t, e.cross(&t), e])
        });
        let slider_reach_m = shapes
            .slider_half_m
            .norm()
            .max((shapes.revolute_half_length_m.powi(2) + shapes.revolute_radius_m.powi(2)).sqrt());
        let platform_reach_m = (g.platform_radius_m + shapes.joint_radius_m).max(
            (shapes.platform_radius_m.powi(2)
                + (shapes.platform_offset_m + shapes.platform_thickness_m).powi(2))
            .sqrt(),
        );
        Self {
            shapes: *shapes,
            rails,
            frames,
            slider_reach_m,
            platform_reach_m,
            base: Plate {
                centre: Vector3::new(0.0, 0.0, -0.5 * shapes.base_thickness_m),
                axis: Vector3::z(),
                half_m: 0.5 * shapes.base_thickness_m,
                radius_m: shapes.base_radius_m,
            },
        }
    }

    /// The parts' sizes.
    pub fn shapes(&self) -> &Shapes {
        &self.shapes
    }
}

impl Solids {
    /// The solids of `mech` at the pose `kin` is of, with the sizes `shapes`
    /// ([`Shapes::of`]).
    pub fn at(mech: &Mechanism, shapes: &Shapes, kin: &Kinematics) -> Self {
        Self::placed(mech, shapes, &Placement::of(kin))
    }

    /// The solids with the parts where `placed` has them (a map's cell: [`Placement::at`]).
    pub fn placed(mech: &Mechanism, shapes: &Shapes, placed: &Placement) -> Self {
        Self::placed_in(&FixedSolids::of(mech, shapes), placed)
    }

    /// The solids with the fixed ones made beforehand (`fixed`) and the moving parts where
    /// `placed` has them.
    pub fn placed_in(fixed: &FixedSolids, placed: &Placement) -> Self {
        let shapes = &fixed.shapes;
        let kin = placed;
        let links = std::array::from_fn(|i| Hull {
            a: kin.legs[i].slider_m,
            b: kin.legs[i].platform_point_m,
            radius: shapes.link_radius_m,
        });
        let link_tops = std::array::from_fn(|i| {
            let l = &kin.legs[i];
            let len = l.link_m.norm();
            let keep = (1.0 - shapes.joint_radius_m / len).max(0.0);
            Hull {
                a: l.slider_m,
                b: l.slider_m + l.link_m * keep,
                radius: shapes.link_radius_m,
            }
        });
        let sliders = std::array::from_fn(|i| (kin.legs[i].slider_m, fixed.frames[i]));
        let normal = kin.world_from_platform.column(2).into_owned();
        let p = kin.position_m;
        let plate = Plate {
            centre: p + normal * (shapes.platform_offset_m + 0.5 * shapes.platform_thickness_m),
            axis: normal,
            half_m: 0.5 * shapes.platform_thickness_m,
            radius_m: shapes.platform_radius_m,
        };
        Self {
            shapes: *shapes,
            links,
            link_tops,
            rails: fixed.rails,
            sliders,
            slider_reach_m: fixed.slider_reach_m,
            balls: std::array::from_fn(|i| kin.legs[i].platform_point_m),
            plate,
            platform_centre: p,
            platform_reach_m: fixed.platform_reach_m,
            base: fixed.base,
        }
    }

    /// The smallest clearance (of pairs within 1e-12 m of each other, the first in order) and
    /// every pair closer than the clearance allowed. Each pair's exact distance is computed
    /// only where its bound from below could make it the smallest or a violation.
    pub fn check(&self) -> Interference {
        let allowed = self.shapes.clearance_m;
        let mut order: [(f64, usize); PAIRS] = std::array::from_fn(|k| (self.bound(Pair(k)), k));
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut smallest = Clearance {
            pair: Pair(order[0].1),
            distance_m: f64::INFINITY,
        };
        let mut violations = Vec::new();
        for &(bound, k) in &order {
            if bound > smallest.distance_m + 1e-12 && bound >= allowed {
                break;
            }
            let d = self.distance(Pair(k));
            if d < allowed {
                violations.push(Clearance {
                    pair: Pair(k),
                    distance_m: d,
                });
            }
            // Within rounding (1e-12 m) of each other, the first pair in order: a symmetric
            // pose names its lower leg's.
            let tie = (d - smallest.distance_m).abs() <= 1e-12;
            if (d < smallest.distance_m && !tie) || (tie && k < smallest.pair.0) {
                smallest = Clearance {
                    pair: Pair(k),
                    distance_m: d,
                };
            }
        }
        violations.sort_unstable_by_key(|c| c.pair.0);
        Interference {
            smallest,
            violations,
        }
    }

    /// Whether some pair is closer than the clearance allowed (what a map's class needs): the
    /// exact distance only where a pair's bound is below it, and no further once one is.
    pub fn interferes(&self) -> bool {
        let allowed = self.shapes.clearance_m;
        Pair::all().any(|p| self.bound(p) < allowed && self.distance(p) < allowed)
    }

    /// A bound from below on the pair's distance (m), in closed form, where it is 0 or more:
    /// the pair is at least so far apart. Below zero it says only that the two may overlap (the
    /// check then asks parry, as for any bound below the clearance, which is never negative).
    fn bound(&self, pair: Pair) -> f64 {
        let s = &self.shapes;
        match pair.parts() {
            // A link lies in its leg's plane (through the axis, normal t_i); the other
            // leg's parts lie at their distance from that plane.
            (Part::Link(i), Part::Link(j)) => {
                let t = self.sliders[i].1.column(0).into_owned();
                let l = &self.links[j];
                plane_gap(&t, l.a, l.b) - 2.0 * s.link_radius_m
            }
            (Part::Link(i), Part::Rail(j)) => {
                let t = self.sliders[i].1.column(0).into_owned();
                let r = &self.rails[j];
                plane_gap(&t, r.a, r.b) - s.link_radius_m - s.rail_radius_m
            }
            (Part::Link(i), Part::Slider(j)) => {
                let t = self.sliders[i].1.column(0).into_owned();
                let c = self.sliders[j].0;
                t.dot(&c).abs() - s.link_radius_m - self.slider_reach_m
            }
            (Part::Link(i), Part::Platform) => {
                let l = &self.link_tops[i];
                let far = point_gap(l, self.platform_centre) - self.platform_reach_m;
                if far > 0.0 {
                    return far;
                }
                let balls = others(i)
                    .iter()
                    .map(|&j| point_gap(l, self.balls[j]) - s.joint_radius_m)
                    .fold(f64::INFINITY, f64::min);
                balls.min(plate_gap(&self.plate, l))
            }
            (Part::Link(i), Part::Base) => plate_gap(&self.base, &self.links[i]),
            (Part::Platform, Part::Rail(j)) => {
                let r = &self.rails[j];
                let far = point_gap(r, self.platform_centre) - self.platform_reach_m;
                if far > 0.0 {
                    return far;
                }
                let balls = self
                    .balls
                    .iter()
                    .map(|&b| point_gap(r, b) - s.joint_radius_m)
                    .fold(f64::INFINITY, f64::min);
                balls.min(plate_gap(&self.plate, r))
            }
            (Part::Platform, Part::Slider(j)) => {
                let c = self.sliders[j].0;
                (c - self.platform_centre).norm() - self.platform_reach_m - self.slider_reach_m
            }
            (Part::Platform, Part::Base) => {
                let balls = self
                    .balls
                    .iter()
                    .map(|b| b.z - s.joint_radius_m)
                    .fold(f64::INFINITY, f64::min);
                balls.min(plate_gap(
                    &self.base,
                    &Hull {
                        a: self.plate.centre,
                        b: self.plate.centre,
                        radius: self.plate.radius_m + self.plate.half_m,
                    },
                ))
            }
            _ => unreachable!("Pair::parts gives only these"),
        }
    }

    /// The pair's exact signed distance (m), from parry: the smallest over the parts' solids
    /// (a slider's block and pin; the platform's plate and the balls it may meet).
    pub fn distance(&self, pair: Pair) -> f64 {
        self.solids(pair)
            .iter()
            .map(|(a, b)| signed(a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// The two points, one on each part's surface, where the pair comes closest (where they
    /// overlap, the deepest points of the two), from parry: to mark them in the 3D view.
    pub fn witness(&self, pair: Pair) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let solids = self.solids(pair);
        let (a, b) = solids
            .iter()
            .min_by(|x, y| signed(&x.0, &x.1).total_cmp(&signed(&y.0, &y.1)))?;
        let w = |p: PVec| Vector3::new(p.x, p.y, p.z);
        match query::closest_points(&a.pose, &*a.shape, &b.pose, &*b.shape, f64::MAX).ok()? {
            query::ClosestPoints::WithinMargin(p, q) => {
                let (p, q) = (w(p), w(q));
                // A swept solid's surface lies its radius further along the line between the
                // cores (towards the other part).
                let dir = (q - p).try_normalize(1e-15).unwrap_or_else(Vector3::zeros);
                Some((p + dir * a.swept_m, q - dir * b.swept_m))
            }
            // Overlapping cores: their contact's points as they are (the mark joins the two
            // cores' deepest points).
            _ => {
                let c = query::contact(&a.pose, &*a.shape, &b.pose, &*b.shape, 0.0).ok()??;
                Some((w(c.point1), w(c.point2)))
            }
        }
    }

    /// The solids of the pair's two parts, two by two.
    fn solids(&self, pair: Pair) -> Vec<(Solid, Solid)> {
        let s = &self.shapes;
        let link = |h: &Hull| capsule(h);
        // The platform's plate and balls, each against the solid `other` makes.
        let platform = |other: &dyn Fn() -> Solid| -> Vec<(Solid, Solid)> {
            std::iter::once(cylinder(&self.plate))
                .chain(self.balls.iter().map(|&b| ball(b, s.joint_radius_m)))
                .map(|p| (p, other()))
                .collect()
        };
        match pair.parts() {
            (Part::Link(i), Part::Link(j)) => vec![(link(&self.links[i]), link(&self.links[j]))],
            (Part::Link(i), Part::Rail(j)) => vec![(link(&self.links[i]), self.rail(j))],
            (Part::Link(i), Part::Slider(j)) => {
                let [block, pin] = self.slider(j);
                vec![(link(&self.links[i]), block), (link(&self.links[i]), pin)]
            }
            (Part::Link(i), Part::Platform) => {
                let mut v = vec![(link(&self.link_tops[i]), cylinder(&self.plate))];
                for j in others(i) {
                    v.push((
                        link(&self.link_tops[i]),
                        ball(self.balls[j], s.joint_radius_m),
                    ));
                }
                v
            }
            (Part::Link(i), Part::Base) => vec![(link(&self.links[i]), cylinder(&self.base))],
            (Part::Platform, Part::Rail(j)) => platform(&|| self.rail(j)),
            (Part::Platform, Part::Slider(j)) => {
                let mut v = platform(&|| {
                    let [block, _] = self.slider(j);
                    block
                });
                v.extend(platform(&|| {
                    let [_, pin] = self.slider(j);
                    pin
                }));
                v
            }
            (Part::Platform, Part::Base) => platform(&|| cylinder(&self.base)),
            _ => unreachable!("Pair::parts gives only these"),
        }
    }

    fn rail(&self, j: usize) -> Solid {
        let r = &self.rails[j];
        let axis = r.b - r.a;
        cylinder(&Plate {
            centre: 0.5 * (r.a + r.b),
            axis: axis.normalize(),
            half_m: 0.5 * axis.norm(),
            radius_m: r.radius,
        })
    }

    /// Slider `j`'s block and its revolute pin.
    fn slider(&self, j: usize) -> [Solid; 2] {
        let s = &self.shapes;
        let (c, frame) = &self.sliders[j];
        let h = s.slider_half_m;
        let m = parry3d_f64::math::Mat3::from_cols(
            v(&frame.column(0).into_owned()),
            v(&frame.column(1).into_owned()),
            v(&frame.column(2).into_owned()),
        );
        let block = Solid {
            pose: ParryPose::from_parts(v(c), Rot3::from_mat3(&m)),
            shape: Box::new(Cuboid::new(PVec::new(h.x, h.y, h.z))),
            swept_m: 0.0,
        };
        let pin = cylinder(&Plate {
            centre: *c,
            axis: frame.column(0).into_owned(),
            half_m: s.revolute_half_length_m,
            radius_m: s.revolute_radius_m,
        });
        [block, pin]
    }
}

/// One solid placed for parry: a shape, and the radius of the ball it is swept by (a capsule
/// is its segment swept by its radius). Distances are the shapes' less both radii, exact for
/// sweeps (the signed distance of A ⊕ ball(ρ) is A's less ρ).
struct Solid {
    pose: ParryPose,
    shape: Box<dyn Shape>,
    swept_m: f64,
}

fn v(x: &Vector3<f64>) -> PVec {
    PVec::new(x.x, x.y, x.z)
}

/// A capsule: its segment, swept by its radius.
fn capsule(h: &Hull) -> Solid {
    Solid {
        pose: ParryPose::IDENTITY,
        shape: Box::new(Segment::new(v(&h.a), v(&h.b))),
        swept_m: h.radius,
    }
}

fn ball(centre: Vector3<f64>, radius: f64) -> Solid {
    Solid {
        pose: ParryPose::from_translation(v(&centre)),
        shape: Box::new(Ball::new(radius)),
        swept_m: 0.0,
    }
}

/// A cylinder (parry's has its axis along y).
fn cylinder(p: &Plate) -> Solid {
    Solid {
        pose: ParryPose::from_parts(v(&p.centre), Rot3::from_rotation_arc(PVec::Y, v(&p.axis))),
        shape: Box::new(Cylinder::new(p.half_m, p.radius_m)),
        swept_m: 0.0,
    }
}

/// The signed distance between two solids: their gap, or less than zero by their depth of
/// overlap. Two segments (two links): parry's closed form. A segment and another solid: the
/// smallest signed distance of the segment's points to the solid, from parry's exact point
/// projection, along the segment by golden-section search (the signed distance to a convex
/// solid is convex along a line, so the search finds its minimum; where the link enters the
/// solid, this is the depth of its deepest point). Two other solids (the platform's with a
/// rail, a slider or the base): parry's GJK and EPA, which on two curved rims stop a few
/// micrometres short (docs/real-machine.md, "Parts that meet").
fn signed(a: &Solid, b: &Solid) -> f64 {
    let swept = a.swept_m + b.swept_m;
    let segment = |x: &Solid| x.shape.as_shape::<Segment>().copied();
    let ball = |x: &Solid| x.shape.as_shape::<Ball>().is_some();
    let core = match (segment(a), segment(b)) {
        // Two segments, or a segment and a ball: parry's closed forms.
        (Some(_), Some(_)) => {
            query::distance(&a.pose, &*a.shape, &b.pose, &*b.shape).map_or(f64::NAN, |d| d.distance)
        }
        (Some(_), None) | (None, Some(_)) if ball(a) || ball(b) => {
            query::contact(&a.pose, &*a.shape, &b.pose, &*b.shape, f64::MAX)
                .ok()
                .flatten()
                .map_or(f64::NAN, |c| c.dist)
        }
        (Some(s), None) => along(&s, b),
        (None, Some(s)) => along(&s, a),
        (None, None) => {
            let d = query::distance(&a.pose, &*a.shape, &b.pose, &*b.shape)
                .map_or(f64::NAN, |d| d.distance);
            if d > 0.0 {
                d
            } else {
                query::contact(&a.pose, &*a.shape, &b.pose, &*b.shape, 0.0)
                    .ok()
                    .flatten()
                    .map_or(0.0, |c| c.dist.min(0.0))
            }
        }
    };
    core - swept
}

/// The smallest signed distance from a point of `segment` (in world coordinates) to `solid`.
fn along(segment: &Segment, solid: &Solid) -> f64 {
    // In the solid's own frame, once: each step is then parry's local projection alone.
    let (a, b) = (
        solid.pose.inverse_transform_point(segment.a),
        solid.pose.inverse_transform_point(segment.b),
    );
    let at = |t: f64| {
        let p = a + (b - a) * t;
        let proj = solid.shape.project_local_point(p, false);
        let d = (proj.point - p).length();
        if proj.is_inside { -d } else { d }
    };
    // Golden-section search: 64 steps narrow [0, 1] to 4e-14, which on a 40 mm link is 2e-15 m
    // even where the distance has a kink (its minimum at a corner of the solid).
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut f1, mut f2) = (at(x1), at(x2));
    for _ in 0..64 {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - ratio * (hi - lo);
            f1 = at(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + ratio * (hi - lo);
            f2 = at(x2);
        }
    }
    f1.min(f2).min(at(0.0)).min(at(1.0))
}

/// The distance from the plane through the origin with unit normal `n` to the segment
/// [a, b] (0 where it crosses the plane).
fn plane_gap(n: &Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let (sa, sb) = (n.dot(&a), n.dot(&b));
    if sa * sb <= 0.0 {
        0.0
    } else {
        sa.abs().min(sb.abs())
    }
}

/// The distance from `p` to the hull's segment, less its radius.
fn point_gap(h: &Hull, p: Vector3<f64>) -> f64 {
    point_segment(p, h.a, h.b) - h.radius
}

/// The distance from `p` to the segment [a, b].
fn point_segment(p: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm()
}

/// A bound from below on the distance between a plate and a hull: the larger of the gaps to
/// the slab the plate lies in and to the infinite cylinder about its axis (each holds the
/// plate).
fn plate_gap(p: &Plate, h: &Hull) -> f64 {
    let (sa, sb) = ((h.a - p.centre).dot(&p.axis), (h.b - p.centre).dot(&p.axis));
    let slab = (sa.min(sb) - p.half_m).max(-p.half_m - sa.max(sb));
    // The segment projected onto the plate's plane, and its distance from the axis.
    let (a, b) = (h.a - p.centre - p.axis * sa, h.b - p.centre - p.axis * sb);
    let radial = point_segment(Vector3::zeros(), a, b) - p.radius_m;
    slab.max(radial) - h.radius
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pairs are the 28 named, each name its parts'.
    #[test]
    fn pairs_are_named_by_their_parts() {
        for p in Pair::all() {
            let (a, b) = p.parts();
            let short = |x: Part| match x {
                Part::Link(i) => format!("link{}", i + 1),
                Part::Rail(i) => format!("rail{}", i + 1),
                Part::Slider(i) => format!("slider{}", i + 1),
                Part::Platform => "platform".into(),
                Part::Base => "base".into(),
            };
            assert_eq!(p.name(), format!("{}-{}", short(a), short(b)));
            assert!(p.limit_name().starts_with("interference:"));
        }
        let mut names = PAIR_NAMES.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), PAIRS);
    }

    /// A plate's bound is a bound: where it says the two are apart (≥ 0) they are at least so
    /// far apart by parry's distance (a bound below zero says only that they may overlap; the
    /// check then asks parry, as for any bound below the clearance).
    #[test]
    fn the_closed_form_gaps_are_bounds() {
        let plate = Plate {
            centre: Vector3::new(0.0, 0.0, 0.01),
            axis: Vector3::new(0.1, -0.2, 1.0).normalize(),
            half_m: 0.002,
            radius_m: 0.03,
        };
        let solid = cylinder(&plate);
        let mut apart = 0;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 0.1 - 0.05
        };
        for _ in 0..500 {
            let h = Hull {
                a: Vector3::new(next(), next(), next()),
                b: Vector3::new(next(), next(), next()),
                radius: 0.003,
            };
            let exact = signed(&capsule(&h), &solid);
            let bound = plate_gap(&plate, &h);
            if bound >= 0.0 {
                assert!(bound <= exact + 1e-12, "{bound} > {exact} for {h:?}");
                apart += 1;
            }
        }
        assert!(apart > 100, "{apart}");
    }
}
