//! Parts that meet (`model::interference`, docs/real-machine.md) by independent routes: capsule
//! distances against the closed-form segment–segment distance, the home clearance against a
//! plane figure, the filtered check against asking parry for every pair, and `[shapes]` read,
//! written back and refused as every other section.

use nalgebra::Vector3;
use prsviz_core::model::interference::{PAIRS, Pair, Part, Solids};
use prsviz_core::model::shapes::{ShapeFields, Shapes};
use prsviz_core::model::{Kinematics, Mechanism, Pose};

/// The distance between segments [a0, a1] and [b0, b1] by another route than the model's: the
/// distance from a point of the first to the second is convex along the first, so a ternary
/// search over it finds its minimum (to rounding after 200 steps).
fn segment_distance(a0: Vector3<f64>, a1: Vector3<f64>, b0: Vector3<f64>, b1: Vector3<f64>) -> f64 {
    let to_b = |p: Vector3<f64>| {
        let d = b1 - b0;
        let t = ((p - b0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        (b0 + d * t - p).norm()
    };
    convex_search(|s| to_b(a0 + (a1 - a0) * s)).1
}

/// A function convex on [0, 1] searched by thirds (to rounding after 200 steps): where the
/// search ends, and the least value, the ends included.
fn convex_search(at: impl Fn(f64) -> f64) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if at(m1) <= at(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let t = 0.5 * (lo + hi);
    (t, at(t).min(at(0.0)).min(at(1.0)))
}

/// A small generator of poses over ±40° (deterministic).
fn poses(mech: &Mechanism, n: usize) -> Vec<Kinematics> {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let z0 = mech.geometry.home_z_m;
    let mut out = Vec::new();
    while out.len() < n {
        let a = (next() - 0.5) * 80f64.to_radians();
        let b = (next() - 0.5) * 80f64.to_radians();
        let z = z0 + (next() - 0.5) * 0.02;
        if let Ok(k) = Kinematics::at(mech, Pose::new(a, b, z)) {
            out.push(k);
        }
    }
    out
}

fn with_shapes(mut mech: Mechanism, fields: ShapeFields) -> Mechanism {
    mech.shapes = Some(fields);
    mech
}

/// Link–link distances are capsule distances: the segments' distance less two radii, from the
/// closed form; with links thick enough to overlap (35 mm against joints 61 mm apart), the
/// depth of overlap too (negative: for two capsules whose cores stay apart, as here, the cores'
/// distance less both radii is the depth exactly).
#[test]
fn link_capsules_agree_with_the_closed_form_segment_distance() {
    for radius in [0.003, 0.035] {
        let mech = with_shapes(
            Mechanism::paper(),
            ShapeFields {
                link_radius_m: Some(radius),
                ..Default::default()
            },
        );
        let shapes = Shapes::of(&mech);
        let (mut overlaps, mut apart) = (0, 0);
        for k in poses(&mech, 200) {
            let solids = Solids::at(&mech, &shapes, &k);
            for (n, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
                let (li, lj) = (&k.legs[i], &k.legs[j]);
                let want = segment_distance(
                    li.slider_m,
                    li.platform_point_m,
                    lj.slider_m,
                    lj.platform_point_m,
                ) - 2.0 * radius;
                assert_eq!(Pair(n).parts(), (Part::Link(i), Part::Link(j)));
                let got = solids.distance(Pair(n));
                assert!(
                    (got - want).abs() < 1e-9,
                    "links {i} {j} at {:?}: {got} vs {want}",
                    k.pose
                );
                if want < 0.0 {
                    overlaps += 1;
                } else {
                    apart += 1;
                }
            }
        }
        if radius > 0.01 {
            assert!(overlaps > 50, "{overlaps} overlaps");
        } else {
            assert_eq!(overlaps, 0);
            assert!(apart == 600);
        }
    }
}

/// At home every link's clearance to the platform is a plane figure's: by symmetry the
/// closest points lie in the leg's plane, where the plate is the rectangle [−R_p, R_p] ×
/// [z + offset, z + offset + thickness] and the link (less its ball's radius at the top) a
/// segment; their distance, less the link's radius, is the smallest clearance (paper-built:
/// 3.904 mm, the figure docs/real-machine.md gives).
#[test]
fn the_home_clearance_is_the_plane_figures() {
    let mech = Mechanism::preset("paper-built").unwrap();
    let s = Shapes::of(&mech);
    let g = &mech.geometry;
    let k = Kinematics::at(&mech, Pose::new(0.0, 0.0, g.home_z_m)).unwrap();
    // In the leg's plane: (radial, height).
    let leg = &k.legs[0];
    let u = mech.legs()[0].radial;
    let plane = |p: Vector3<f64>| Vector3::new(p.dot(&u), p.z, 0.0);
    let b = plane(leg.slider_m);
    let p = plane(leg.platform_point_m);
    let top = p + (b - p).normalize() * s.joint_radius_m;
    let z0 = g.home_z_m + s.platform_offset_m;
    let (rp, t) = (s.platform_radius_m, s.platform_thickness_m);
    let corners = [
        Vector3::new(-rp, z0, 0.0),
        Vector3::new(rp, z0, 0.0),
        Vector3::new(rp, z0 + t, 0.0),
        Vector3::new(-rp, z0 + t, 0.0),
    ];
    let rectangle = (0..4)
        .map(|c| segment_distance(b, top, corners[c], corners[(c + 1) % 4]))
        .fold(f64::INFINITY, f64::min);
    let want = rectangle - s.link_radius_m;
    let found = Solids::at(&mech, &s, &k).check();
    assert_eq!(found.smallest.pair.parts(), (Part::Link(0), Part::Platform));
    assert!(
        (found.smallest.distance_m - want).abs() < 1e-9,
        "{} vs {want}",
        found.smallest.distance_m
    );
    assert!((want - 3.9044e-3).abs() < 5e-8, "{want}");
    assert!(found.violations.is_empty());
}

/// The check with its closed-form bounds finds what asking parry for every pair finds: the
/// smallest clearance (value and pair), every pair closer than allowed, and whether any is;
/// on vertical and inclined rails, thin and thick parts, clearances that bind and ones that
/// do not.
#[test]
fn the_filtered_check_is_every_pairs_distance() {
    let thick = ShapeFields {
        link_radius_m: Some(0.006),
        joint_radius_m: Some(0.009),
        slider_size_m: Some([0.03, 0.02, 0.03]),
        rail_radius_m: Some(0.006),
        platform_thickness_m: Some(0.01),
        base_thickness_m: Some(0.01),
        clearance_m: Some(0.004),
    };
    let thin = ShapeFields {
        clearance_m: Some(0.001),
        ..Default::default()
    };
    let mut met = [0usize; PAIRS];
    let mut cases = 0;
    for preset in ["paper-built", "paper-rails-75deg"] {
        let base = Mechanism::preset(preset).unwrap();
        for fields in [thin, thick] {
            let mech = with_shapes(base.clone(), fields);
            let shapes = Shapes::of(&mech);
            for k in poses(&mech, 150) {
                let solids = Solids::at(&mech, &shapes, &k);
                let all: Vec<f64> = Pair::all().map(|p| solids.distance(p)).collect();
                let found = solids.check();
                let (best, best_d) =
                    all.iter()
                        .enumerate()
                        .fold((0, f64::INFINITY), |(bi, bd), (i, &d)| {
                            if d < bd - 1e-12 { (i, d) } else { (bi, bd) }
                        });
                assert_eq!(
                    found.smallest.distance_m, best_d,
                    "{preset} at {:?}",
                    k.pose
                );
                assert_eq!(found.smallest.pair, Pair(best), "{preset} at {:?}", k.pose);
                let close: Vec<usize> = (0..PAIRS)
                    .filter(|&p| all[p] < shapes.clearance_m)
                    .collect();
                let got: Vec<usize> = found.violations.iter().map(|c| c.pair.0).collect();
                assert_eq!(got, close, "{preset} at {:?}", k.pose);
                assert_eq!(solids.interferes(), !close.is_empty());
                for p in close {
                    met[p] += 1;
                }
                cases += 1;
            }
        }
    }
    assert!(cases >= 600, "{cases}");
    // Thick parts meet in several ways: links with the platform, and more.
    let kinds = met.iter().filter(|n| **n > 0).count();
    assert!(kinds >= 4, "pairs met: {met:?}");
}

/// `[shapes]` read and written back to the same mechanism; sizes used where given and the
/// defaults elsewhere; bad values refused naming the file, line and field; a file without the
/// section written as before.
#[test]
fn shapes_load_write_back_and_are_checked() {
    let paper_text = Mechanism::paper().to_toml();
    assert!(!paper_text.contains("[shapes]"));
    let text = format!(
        "{paper_text}\n[shapes]\nlink_radius_m = 0.004\nslider_size_m = [0.02, 0.01, 0.03]\n\
         clearance_m = 0.0005\n"
    );
    let m = Mechanism::from_toml_str(&text, "built.toml").unwrap();
    let f = m.shapes.unwrap();
    assert_eq!(f.link_radius_m, Some(0.004));
    assert_eq!(f.slider_size_m, Some([0.02, 0.01, 0.03]));
    assert_eq!(f.rail_radius_m, None);
    let s = Shapes::of(&m);
    assert_eq!(s.link_radius_m, 0.004);
    assert_eq!(s.slider_half_m, Vector3::new(0.01, 0.005, 0.015));
    assert_eq!(s.rail_radius_m, 0.055 * m.geometry.base_radius_m);
    assert_eq!(s.clearance_m, 0.0005);
    let again = Mechanism::from_toml_str(&m.to_toml(), "again").unwrap();
    assert_eq!(again, m);
    assert!(!m.same_design(&Mechanism::paper(), 1e-12));
    // An empty section checks interference with every default.
    let empty = Mechanism::from_toml_str(&format!("{paper_text}\n[shapes]\n"), "e").unwrap();
    assert_eq!(empty.shapes, Some(ShapeFields::default()));
    assert!(!empty.same_design(&Mechanism::paper(), 1e-12));
    for (line, field, want) in [
        ("link_radius_m = 0.0", "shapes.link_radius_m", "positive"),
        ("rail_radius_m = -0.001", "shapes.rail_radius_m", "positive"),
        ("joint_radius_m = nan", "shapes.joint_radius_m", "finite"),
        (
            "platform_thickness_m = 2000.0",
            "shapes.platform_thickness_m",
            "1000",
        ),
        ("clearance_m = -0.001", "shapes.clearance_m", "0"),
        (
            "slider_size_m = [0.01, 0.0, 0.02]",
            "shapes.slider_size_m",
            "above 0",
        ),
        ("slider_size_m = [0.01, 0.02]", "shapes.slider_size_m", "3"),
        (
            "base_thickness_m = inf",
            "shapes.base_thickness_m",
            "finite",
        ),
        (
            "joint_radius_m = 0.05",
            "shapes.joint_radius_m",
            "below the link's length",
        ),
    ] {
        let bad = format!("{paper_text}\n[shapes]\n{line}\n");
        let e = Mechanism::from_toml_str(&bad, "bad.toml")
            .unwrap_err()
            .to_string();
        let at = bad.lines().count();
        assert!(
            e.contains("bad.toml") && e.contains(field) && e.contains(want),
            "{line}: {e}"
        );
        assert!(e.contains(&format!(":{at}")), "{line}: no line {at} in {e}");
    }
    let unknown = format!("{paper_text}\n[shapes]\nlink_diameter_m = 0.01\n");
    assert!(
        Mechanism::from_toml_str(&unknown, "bad.toml")
            .unwrap_err()
            .to_string()
            .contains("link_diameter_m")
    );
}

/// The distance from a point to a solid cylinder (centre, unit axis, half height, radius) in
/// closed form: its gap radially and axially, combined (0 inside).
fn point_cylinder(p: Vector3<f64>, c: Vector3<f64>, axis: Vector3<f64>, h: f64, r: f64) -> f64 {
    let v = p - c;
    let along = v.dot(&axis);
    let radial = (v - axis * along).norm();
    (radial - r).max(0.0).hypot((along.abs() - h).max(0.0))
}

/// Each link's clearance to the platform by an independent route: the point–cylinder distance
/// in closed form, minimised along the link (less its ball's radius at the top) by ternary
/// search, and the other legs' balls by the point–segment distance; at random tilted poses,
/// where the closest point lies on the plate's curved rim (where GJK stops short), to 1e-12 m.
#[test]
fn link_to_platform_clearances_are_the_closed_forms() {
    let mech = Mechanism::preset("paper-built").unwrap();
    let s = Shapes::of(&mech);
    let mut rims = 0;
    for k in poses(&mech, 150) {
        let solids = Solids::at(&mech, &s, &k);
        let n = k.platform.world_from_platform.column(2).into_owned();
        let centre =
            k.platform.position_m + n * (s.platform_offset_m + 0.5 * s.platform_thickness_m);
        for i in 0..3 {
            let leg = &k.legs[i];
            let top = leg.platform_point_m - leg.link_m.normalize() * s.joint_radius_m;
            let at = |t: f64| {
                point_cylinder(
                    leg.slider_m + (top - leg.slider_m) * t,
                    centre,
                    n,
                    0.5 * s.platform_thickness_m,
                    s.platform_radius_m,
                )
            };
            let (t, least) = convex_search(at);
            let plate = least - s.link_radius_m;
            let balls = (0..3)
                .filter(|&j| j != i)
                .map(|j| {
                    segment_distance(
                        leg.slider_m,
                        top,
                        k.legs[j].platform_point_m,
                        k.legs[j].platform_point_m,
                    ) - s.joint_radius_m
                        - s.link_radius_m
                })
                .fold(f64::INFINITY, f64::min);
            let want = plate.min(balls);
            assert!(
                want > 0.0,
                "paper-built's links clear the platform over ±40°"
            );
            let got = solids.distance(Pair(15 + i));
            assert_eq!(Pair(15 + i).parts(), (Part::Link(i), Part::Platform));
            assert!(
                (got - want).abs() < 1e-12,
                "link {i} at {:?}: {got} vs {want}",
                k.pose
            );
            // The closest point on the rim, not the flat underside.
            let p = leg.slider_m + (top - leg.slider_m) * t - centre;
            rims += usize::from((p - n * p.dot(&n)).norm() > s.platform_radius_m);
        }
    }
    assert!(rims > 100, "{rims} closest points beyond the rim");
}
