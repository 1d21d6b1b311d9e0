//! The mechanism as a MuJoCo model (MJCF XML), for control work in MuJoCo and for checking
//! prsviz's dynamics against an independent engine (`docs/simulation.md`, "The MuJoCo model and the cross-check").
//!
//! The model is a tree with loops closed by constraints: the platform on a free joint; per leg
//! a slider body on a slide joint along its rail e_i and a link body on a hinge about t_i; each
//! spherical joint is a `connect` equality between the link's end and the platform. Motors act
//! on the slides, control = force in N (gear 1). Every body is placed at the home pose
//! (α = β = 0, z = home_z_m), so MuJoCo's reference configuration qpos0 is home at rest:
//!
//! - free joint: the platform's position p and orientation T (identity at home);
//! - `slide{i}`: h_i − h_i(home), travel along e_i;
//! - `hinge{i}`: the link's turn about t_i from home (positive turns the link from e_z towards
//!   −u_i, inward, by the right-hand rule; it is −(φ_i − φ_i(home)) for the signed link angle φ_i
//!   of `pose --json`, which is positive outward).
//!
//! Inertias are the mechanism's: the platform's in its frame (x, y in its plane, y towards P_1,
//! z its normal), each link's in a frame with x along t_i and z along the link, centred at its
//! midpoint; sliders are point masses (MuJoCo needs a positive rotational inertia on every
//! moving body: 1e-12 kg·m², which a slider that only translates never feels). The `connect`
//! constraints are made stiff (solref 0.0005 s, solimp 0.9999): MuJoCo's constraints are soft,
//! and this is as hard as a 1e-4 s time step allows.
//!
//! A built machine's limits (docs/real-machine.md), only where the mechanism file sets them
//! (without, the model is as it was, every geom visual and no contact):
//!
//! - `[joints] revolute_min_deg`/`revolute_max_deg`: each hinge's `range`, the revolute range
//!   less the home angle (the hinge is 0 at home and turns the link inward as the angle grows);
//!   the ball joints' cones have no MuJoCo counterpart on a `connect` and are not written;
//! - `[drives] force_max_n`: each motor's `forcerange`;
//! - `[shapes]`: every part's solid as prsviz checks it (`model::interference`), in geom group
//!   3 (a link's stretch away from its ball, `link{i}_upper`, for its pairs with the platform),
//!   with an explicit contact `pair` for every two geoms of the parts that are not joined, and
//!   no other contact (every geom keeps contype = conaffinity = 0). Each pair's `margin` is the
//!   file's `clearance_m` and its `gap` the same: MuJoCo reports a contact where prsviz reports
//!   interference (closer than the clearance) and pushes only where the parts touch.

use std::fmt::Write as _;

use anyhow::Context;

use nalgebra::{Matrix3, Vector3};

use crate::model::interference::{Pair, Part};
use crate::model::shapes::Shapes;
use crate::model::{Housings, JointAngles, Kinematics, Mechanism, Pose, PoseError};

/// The MJCF time step written by default (s).
pub const DEFAULT_TIMESTEP_SECS: f64 = 1e-4;

fn v3(v: &Vector3<f64>) -> String {
    format!("{:?} {:?} {:?}", v.x, v.y, v.z)
}

/// `fullinertia` order: Ixx Iyy Izz Ixy Ixz Iyz.
fn full_inertia(m: &Matrix3<f64>) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 2)]
    )
}

/// `s` as XML character data or an attribute value: markup escaped, and characters XML 1.0
/// cannot hold (control characters other than tab, newline and return) replaced by U+FFFD.
fn xml_text(s: &str) -> String {
    xml_chars(s)
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn xml_chars(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '\t' | '\n' | '\r' => c,
            c if c.is_control() => '\u{fffd}',
            c => c,
        })
        .collect()
}

/// `s` inside an XML comment (between backquotes, so never at its end), which may not hold
/// `--`: each is broken by a space, so the name's text is kept and the comment well-formed.
fn comment_text(s: &str) -> String {
    let mut out = xml_chars(s);
    while out.contains("--") {
        out = out.replace("--", "- -");
    }
    out
}

/// The MJCF text of `mech` (the command's and the Python package's), or why there is none.
pub fn model_text(mech: &Mechanism, timestep_secs: f64) -> anyhow::Result<String> {
    let (lo, hi) = crate::limits::physical::TIMESTEP_RANGE_S;
    crate::limits::within("the time step", timestep_secs, lo, hi, "s")
        .map_err(anyhow::Error::msg)?;
    mjcf(mech, timestep_secs)
        .with_context(|| format!("mechanism `{}`: the home pose is not reachable", mech.name))
}

/// The MJCF text of `mech`, with `timestep_secs` as the model's integrator step.
pub fn mjcf(mech: &Mechanism, timestep_secs: f64) -> Result<String, PoseError> {
    let home = Pose::new(0.0, 0.0, mech.geometry.home_z_m);
    let kin = Kinematics::at(mech, home)?;
    let g = &mech.gravity_mps2;
    let p = kin.platform.position_m;
    let r = mech.geometry.platform_radius_m;
    let l = mech.geometry.link_length_m;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!-- The 3-PRS mechanism `{}` written by prsviz {}: see docs/simulation.md, \
         \"The MuJoCo model and the cross-check\". Units SI. qpos0 is the home pose (alpha = beta = 0, z = {:?} m) at rest. -->",
        comment_text(&mech.name),
        env!("CARGO_PKG_VERSION"),
        mech.geometry.home_z_m
    );
    let _ = writeln!(s, "<mujoco model=\"{}\">", xml_text(&mech.name));
    let _ = writeln!(
        s,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>"
    );
    let _ = writeln!(
        s,
        "  <option timestep=\"{timestep_secs:?}\" gravity=\"{}\" integrator=\"RK4\" \
         jacobian=\"dense\"/>",
        v3(g)
    );
    let _ = writeln!(s, "  <default>");
    let _ = writeln!(
        s,
        "    <geom contype=\"0\" conaffinity=\"0\" group=\"1\"/>\n    \
         <equality solref=\"0.0005 1\" solimp=\"0.9999 0.9999 0.0001 0.5 2\"/>"
    );
    let _ = writeln!(s, "  </default>");
    let _ = writeln!(s, "  <worldbody>");
    let shapes = mech.shapes.map(|_| Shapes::of(mech));
    match &shapes {
        None => {
            let _ = writeln!(
                s,
                "    <light pos=\"0 0 1\" dir=\"0 0 -1\"/>\n    <geom name=\"base\" type=\"cylinder\" \
                 size=\"{:?} 0.002\" pos=\"0 0 -0.002\" rgba=\"0.6 0.6 0.6 1\"/>",
                mech.geometry.base_radius_m * 1.3
            );
        }
        // The parts' solids: the base plate under z = 0, and each rail from its foot.
        Some(sh) => {
            let half = 0.5 * sh.base_thickness_m;
            let _ = writeln!(
                s,
                "    <light pos=\"0 0 1\" dir=\"0 0 -1\"/>\n    <geom name=\"base\" type=\"cylinder\" \
                 size=\"{:?} {half:?}\" pos=\"0 0 {:?}\" rgba=\"0.6 0.6 0.6 1\"/>",
                sh.base_radius_m, -half
            );
            let top = sh.rail_top_m(&mech.geometry, None);
            for (i, (leg, axes)) in kin.legs.iter().zip(mech.legs()).enumerate() {
                let foot = axes.radial * mech.geometry.base_radius_m;
                let _ = writeln!(
                    s,
                    "    <geom name=\"rail{}\" type=\"cylinder\" fromto=\"{} {}\" size=\"{:?}\" \
                     group=\"3\"/>",
                    i + 1,
                    v3(&foot),
                    v3(&(foot + leg.rail_direction * top)),
                    sh.rail_radius_m
                );
            }
        }
    }
    // The platform: its frame is the world's at home (T = I, p on the axis).
    let _ = writeln!(s, "    <body name=\"platform\" pos=\"{}\">", v3(&p));
    let _ = writeln!(s, "      <freejoint name=\"platform\"/>");
    let _ = writeln!(
        s,
        "      <inertial pos=\"0 0 0\" mass=\"{:?}\" fullinertia=\"{}\"/>",
        mech.platform.mass_kg,
        full_inertia(&mech.platform.inertia_kgm2)
    );
    let _ = writeln!(
        s,
        "      <geom type=\"cylinder\" size=\"{:?} 0.002\" rgba=\"0.3 0.5 0.8 1\"/>",
        r
    );
    for (i, leg) in kin.legs.iter().enumerate() {
        let _ = writeln!(
            s,
            "      <site name=\"spherical{}\" pos=\"{}\" size=\"0.002\"/>",
            i + 1,
            v3(&leg.platform_offset_m)
        );
    }
    if let Some(sh) = &shapes {
        // The plate over the joints, and each joint's ball.
        let half = 0.5 * sh.platform_thickness_m;
        let _ = writeln!(
            s,
            "      <geom name=\"plate\" type=\"cylinder\" pos=\"0 0 {:?}\" size=\"{:?} {half:?}\" \
             group=\"3\"/>",
            sh.platform_offset_m + half,
            sh.platform_radius_m
        );
        for (i, leg) in kin.legs.iter().enumerate() {
            let _ = writeln!(
                s,
                "      <geom name=\"ball{}\" type=\"sphere\" pos=\"{}\" size=\"{:?}\" group=\"3\"/>",
                i + 1,
                v3(&leg.platform_offset_m),
                sh.joint_radius_m
            );
        }
    }
    let _ = writeln!(s, "    </body>");
    // The hinges' range: the revolute joint's, less its angle at home (the same for every
    // leg); an end the file leaves out is unbounded that way.
    let range = {
        let j = &mech.joints;
        let home = JointAngles::at(mech, &kin, &Housings::of(mech)).revolute_deg[0];
        let end = |x: Option<f64>, unbounded: f64| x.map_or(unbounded, |d| (d - home).to_radians());
        if j.revolute_min_deg.is_some() || j.revolute_max_deg.is_some() {
            format!(
                " range=\"{:?} {:?}\"",
                end(j.revolute_min_deg, -std::f64::consts::PI),
                end(j.revolute_max_deg, std::f64::consts::PI)
            )
        } else {
            String::new()
        }
    };
    for (i, (leg, axes)) in kin.legs.iter().zip(mech.legs()).enumerate() {
        let n = i + 1;
        let along = leg.link_m / leg.link_m.norm();
        let t = axes.tangential;
        let y = along.cross(&t);
        let _ = writeln!(
            s,
            "    <body name=\"slider{n}\" pos=\"{}\">",
            v3(&leg.slider_m)
        );
        // The sliders' friction as MuJoCo's own: viscous as the joint's damping, Coulomb as
        // its frictionloss (a dry-friction constraint: MuJoCo's, not prsviz's tanh smoothing).
        let f = &mech.slider_friction;
        let friction = if f.is_none() {
            String::new()
        } else {
            format!(
                " damping=\"{:?}\" frictionloss=\"{:?}\"",
                f.viscous_n_s_per_m, f.coulomb_n
            )
        };
        let _ = writeln!(
            s,
            "      <joint name=\"slide{n}\" type=\"slide\" axis=\"{}\"{friction}/>",
            v3(&leg.rail_direction)
        );
        if let Some(sh) = &shapes {
            // The block on its rail (t_i, e_i × t_i, e_i) and its pin across it.
            let h = sh.slider_half_m;
            let e = leg.rail_direction;
            let _ = writeln!(
                s,
                "      <geom name=\"slider{n}\" type=\"box\" size=\"{:?} {:?} {:?}\" xyaxes=\"{} {}\" \
                 group=\"3\"/>",
                h.x,
                h.y,
                h.z,
                v3(&t),
                v3(&e.cross(&t))
            );
            let _ = writeln!(
                s,
                "      <geom name=\"pin{n}\" type=\"cylinder\" fromto=\"{} {}\" size=\"{:?}\" \
                 group=\"3\"/>",
                v3(&(-t * sh.revolute_half_length_m)),
                v3(&(t * sh.revolute_half_length_m)),
                sh.revolute_radius_m
            );
        }
        let _ = writeln!(
            s,
            "      <inertial pos=\"0 0 0\" mass=\"{:?}\" diaginertia=\"1e-12 1e-12 1e-12\"/>",
            mech.slider_mass_kg
        );
        let _ = writeln!(
            s,
            "      <geom type=\"box\" size=\"0.004 0.004 0.004\" rgba=\"0.8 0.4 0.2 1\"/>"
        );
        let _ = writeln!(
            s,
            "      <body name=\"link{n}\" xyaxes=\"{} {}\">",
            v3(&t),
            v3(&y)
        );
        let _ = writeln!(
            s,
            "        <joint name=\"hinge{n}\" type=\"hinge\" axis=\"1 0 0\"{range}/>"
        );
        let _ = writeln!(
            s,
            "        <inertial pos=\"0 0 {:?}\" mass=\"{:?}\" fullinertia=\"{}\"/>",
            l / 2.0,
            mech.link.mass_kg,
            full_inertia(&mech.link.inertia_kgm2)
        );
        let _ = writeln!(
            s,
            "        <geom type=\"capsule\" fromto=\"0 0 0 0 0 {l:?}\" size=\"0.0015\" rgba=\"0.2 0.7 0.4 1\"/>"
        );
        let _ = writeln!(
            s,
            "        <site name=\"link_end{n}\" pos=\"0 0 {l:?}\" size=\"0.002\"/>"
        );
        if let Some(sh) = &shapes {
            let _ = writeln!(
                s,
                "        <geom name=\"link{n}\" type=\"capsule\" fromto=\"0 0 0 0 0 {l:?}\" size=\"{:?}\" \
                 group=\"3\"/>\n        <geom name=\"link{n}_upper\" type=\"capsule\" \
                 fromto=\"0 0 0 0 0 {:?}\" size=\"{:?}\" group=\"3\"/>",
                sh.link_radius_m,
                // (A default ball as long as the link, in an odd geometry, keeps a sliver.)
                (l - sh.joint_radius_m).max(1e-6 * l),
                sh.link_radius_m
            );
        }
        let _ = writeln!(s, "      </body>\n    </body>");
    }
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <equality>");
    for n in 1..=3 {
        // The anchor is in the link's frame; MuJoCo finds the platform's point at qpos0.
        let _ = writeln!(
            s,
            "    <connect name=\"spherical{n}\" body1=\"link{n}\" body2=\"platform\" anchor=\"0 0 {l:?}\"/>"
        );
    }
    let _ = writeln!(s, "  </equality>");
    let _ = writeln!(s, "  <actuator>");
    let force = mech
        .drives
        .force_max_n
        .map_or_else(String::new, |f| format!(" forcerange=\"{:?} {f:?}\"", -f));
    for n in 1..=3 {
        let _ = writeln!(
            s,
            "    <motor name=\"tau{n}\" joint=\"slide{n}\" gear=\"1\"{force}/>"
        );
    }
    let _ = writeln!(s, "  </actuator>");
    if let Some(sh) = &shapes {
        let _ = writeln!(s, "  <contact>");
        let c = sh.clearance_m;
        for (a, b) in contact_pairs() {
            let _ = writeln!(
                s,
                "    <pair geom1=\"{a}\" geom2=\"{b}\" margin=\"{c:?}\" gap=\"{c:?}\"/>"
            );
        }
        let _ = writeln!(s, "  </contact>");
    }
    let _ = writeln!(s, "</mujoco>");
    Ok(s)
}

/// The geoms of a part as the contact pairs take them: a link its whole capsule, or only its
/// stretch away from its ball against the platform (`upper`); a slider its block and pin; the
/// platform its plate and balls, all but `but_ball` (a link's own, which it is joined to).
fn geoms(part: Part, upper: bool, but_ball: Option<usize>) -> Vec<String> {
    match part {
        Part::Link(i) if upper => vec![format!("link{}_upper", i + 1)],
        Part::Link(i) => vec![format!("link{}", i + 1)],
        Part::Rail(i) => vec![format!("rail{}", i + 1)],
        Part::Slider(i) => vec![format!("slider{}", i + 1), format!("pin{}", i + 1)],
        Part::Platform => std::iter::once("plate".to_owned())
            .chain(
                (0..3)
                    .filter(|k| Some(*k) != but_ball)
                    .map(|k| format!("ball{}", k + 1)),
            )
            .collect(),
        Part::Base => vec!["base".to_owned()],
    }
}

/// Every two geoms of the parts that are not joined, pair by pair of
/// [`crate::model::interference::Pair`]: what prsviz checks, so that MuJoCo's contacts are its
/// interferences.
pub fn contact_pairs() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for pair in Pair::all() {
        let (a, b) = pair.parts();
        let (ga, gb) = match (a, b) {
            (Part::Link(i), Part::Platform) => (geoms(a, true, None), geoms(b, false, Some(i))),
            _ => (geoms(a, false, None), geoms(b, false, None)),
        };
        for x in &ga {
            for y in &gb {
                out.push((x.clone(), y.clone()));
            }
        }
    }
    out
}
