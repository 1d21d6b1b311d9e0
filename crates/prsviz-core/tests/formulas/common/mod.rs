//! An independent second model of the 3-PRS, written for the tests from the geometry alone.
//!
//! It shares no code with `prsviz_core::model`: the orientation comes from nalgebra's Euler angles,
//! the parasitic motion from Newton's method on the loop closure t_i·P_i = 0 (not eq. 3), slider
//! travels from the quadratic |P_i − B_i|² = l² with B_i = A_i + h e_i written out again (the rail
//! e_i is e_z turned about t_i by 90° − θ, an axis-angle rotation, not the model's formula),
//! velocities from central differences of positions, and the dynamics from Lagrange's equations
//! on the kinetic and potential energy of every body (sliders included, from their positions).

#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, Vector3};
use prsviz_core::model::{Kinematics, Mechanism, Pose};

// Two helpers for the finite-difference checks of the model itself (not of the independent
// model below, which shares no code with it).

/// The model's slider travels at q0 (reachable, or the test fails here).
pub fn heights(mech: &Mechanism, q: &Vector3<f64>) -> Vector3<f64> {
    Kinematics::at(mech, Pose::from_vector(q))
        .expect("reachable")
        .slider_heights_m()
}

/// Central-difference Jacobian of a vector function of q0. Step 1e-6 (rad or m): truncation
/// ~1e-12 × third derivative, rounding ~1e-16 × |f| / 1e-6 = 1e-10 × |f|.
pub fn fd_jacobian(f: impl Fn(&Vector3<f64>) -> Vector3<f64>, q: &Vector3<f64>) -> Matrix3<f64> {
    let h = 1e-6;
    let mut j = Matrix3::zeros();
    for c in 0..3 {
        let mut dq = Vector3::zeros();
        dq[c] = h;
        j.set_column(c, &((f(&(q + dq)) - f(&(q - dq))) / (2.0 * h)));
    }
    j
}

/// A smooth test motion with every coordinate moving (β ≠ 0, so the paper's Euler-rate
/// shortcut would be wrong here).
pub fn wobble(t: f64, z0: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (w1, w2, w3) = (1.3, 0.9, 2.1);
    let (a1, a2, a3) = (0.15, -0.12, 0.01);
    let q = Vector3::new(
        a1 * (w1 * t).sin() + 0.05,
        a2 * (w2 * t + 0.4).cos(),
        z0 + a3 * (w3 * t).sin(),
    );
    let qd = Vector3::new(
        a1 * w1 * (w1 * t).cos(),
        -a2 * w2 * (w2 * t + 0.4).sin(),
        a3 * w3 * (w3 * t).cos(),
    );
    let qdd = Vector3::new(
        -a1 * w1 * w1 * (w1 * t).sin(),
        -a2 * w2 * w2 * (w2 * t + 0.4).cos(),
        -a3 * w3 * w3 * (w3 * t).sin(),
    );
    (q, qd, qdd)
}

fn leg_axes(i: usize) -> (Vector3<f64>, Vector3<f64>) {
    let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
    (
        Vector3::new(-a.sin(), a.cos(), 0.0),
        Vector3::new(a.cos(), a.sin(), 0.0),
    )
}

/// Every body's pose at q0 = (α, β, z).
pub struct Bodies {
    pub platform_position: Vector3<f64>,
    pub platform_rotation: Matrix3<f64>,
    pub gamma: f64,
    pub platform_points: [Vector3<f64>; 3],
    pub slider_heights: [f64; 3],
    /// B_i, the slider (a point mass) on its rail.
    pub sliders: [Vector3<f64>; 3],
    pub link_coms: [Vector3<f64>; 3],
    /// Link frame: x along the revolute axis, z along the link.
    pub link_rotations: [Matrix3<f64>; 3],
}

fn rotation(alpha: f64, beta: f64, gamma: f64) -> Matrix3<f64> {
    // nalgebra: from_euler_angles(roll, pitch, yaw) = Rz(yaw) Ry(pitch) Rx(roll).
    *Rotation3::from_euler_angles(alpha, beta, gamma).matrix()
}

/// Solves t_i·(p + T r u_i) = 0, i = 1..3, for (x, y, γ) by Newton's method.
fn parasitic(mech: &Mechanism, alpha: f64, beta: f64) -> (f64, f64, f64) {
    let r = mech.geometry.platform_radius_m;
    let f = |u: &Vector3<f64>| {
        let (x, y, g) = (u.x, u.y, u.z);
        let t = rotation(alpha, beta, g);
        Vector3::from_fn(|i, _| {
            let (radial, tangential) = leg_axes(i);
            tangential.dot(&(Vector3::new(x, y, 0.0) + t * radial * r))
        })
    };
    let mut u = Vector3::zeros();
    for _ in 0..50 {
        let fu = f(&u);
        if fu.amax() < 1e-17 {
            break;
        }
        let h = 1e-7;
        let jac = Matrix3::from_fn(|i, j| {
            let mut up = u;
            let mut um = u;
            up[j] += h;
            um[j] -= h;
            (f(&up)[i] - f(&um)[i]) / (2.0 * h)
        });
        u -= jac.try_inverse().expect("parasitic Newton step") * fu;
    }
    (u.x, u.y, u.z)
}

pub fn bodies(mech: &Mechanism, q: &Vector3<f64>) -> Bodies {
    let g = &mech.geometry;
    let (x, y, gamma) = parasitic(mech, q.x, q.y);
    let rot = rotation(q.x, q.y, gamma);
    let p = Vector3::new(x, y, q.z);
    let mut out = Bodies {
        platform_position: p,
        platform_rotation: rot,
        gamma,
        platform_points: [Vector3::zeros(); 3],
        slider_heights: [0.0; 3],
        sliders: [Vector3::zeros(); 3],
        link_coms: [Vector3::zeros(); 3],
        link_rotations: [Matrix3::zeros(); 3],
    };
    let tilt_from_vertical = std::f64::consts::FRAC_PI_2 - g.rail_inclination_deg.to_radians();
    for i in 0..3 {
        let (radial, tangential) = leg_axes(i);
        let pi = p + rot * radial * g.platform_radius_m;
        // The rail: e_z turned about t_i, inward for θ < 90°.
        let rail = if g.rail_inclination_deg == 90.0 {
            Vector3::z()
        } else {
            Rotation3::from_axis_angle(
                &nalgebra::Unit::new_normalize(tangential),
                tilt_from_vertical,
            ) * Vector3::z()
        };
        let foot = radial * g.base_radius_m;
        // |d − h e|² = l²: h² − 2 (d·e) h + |d|² − l² = 0, the smaller root (eq. 4 when e = e_z).
        let d = pi - foot;
        let half_b = d.dot(&rail);
        let disc = half_b * half_b - d.norm_squared() + g.link_length_m.powi(2);
        assert!(disc > 0.0, "independent model: leg {} unreachable", i + 1);
        let h = half_b - disc.sqrt();
        let b = foot + rail * h;
        let n = (pi - b).normalize();
        let ly = n.cross(&tangential);
        out.platform_points[i] = pi;
        out.slider_heights[i] = h;
        out.sliders[i] = b;
        out.link_coms[i] = (pi + b) * 0.5;
        out.link_rotations[i] = Matrix3::from_columns(&[tangential, ly, n]);
    }
    out
}

/// Angular velocity in the world frame from rotations a step either side.
fn angular_velocity(minus: &Matrix3<f64>, plus: &Matrix3<f64>, dt: f64) -> Vector3<f64> {
    // The rotation vector of plus·minusᵀ, from its skew part and trace with atan2: accurate for
    // the tiny angles here, where the acos of the trace would lose half the digits.
    let rel = plus * minus.transpose();
    let v = Vector3::new(
        rel[(2, 1)] - rel[(1, 2)],
        rel[(0, 2)] - rel[(2, 0)],
        rel[(1, 0)] - rel[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    let angle = s.atan2(0.5 * (rel.trace() - 1.0));
    v * (angle / s) / (2.0 * dt)
}

const VELOCITY_STEP: f64 = 1e-5;

/// Every body's velocity at q with rates qd, each in the frame its inertia is given in.
struct Velocities {
    platform: Vector3<f64>,
    platform_angular_body: Vector3<f64>,
    link_coms: [Vector3<f64>; 3],
    link_angular_body: [Vector3<f64>; 3],
    sliders: [Vector3<f64>; 3],
}

/// Central differences of every body's pose with `step`: error ~step² × the third derivative.
fn velocities(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>, step: f64) -> Velocities {
    let e = step;
    let bp = bodies(mech, &(q + qd * e));
    let bm = bodies(mech, &(q - qd * e));
    let b0 = bodies(mech, q);
    let w = angular_velocity(&bm.platform_rotation, &bp.platform_rotation, e);
    Velocities {
        platform: (bp.platform_position - bm.platform_position) / (2.0 * e),
        platform_angular_body: b0.platform_rotation.transpose() * w,
        link_coms: std::array::from_fn(|i| (bp.link_coms[i] - bm.link_coms[i]) / (2.0 * e)),
        link_angular_body: std::array::from_fn(|i| {
            let wl = angular_velocity(&bm.link_rotations[i], &bp.link_rotations[i], e);
            b0.link_rotations[i].transpose() * wl
        }),
        sliders: std::array::from_fn(|i| (bp.sliders[i] - bm.sliders[i]) / (2.0 * e)),
    }
}

/// Kinetic energy at q with rates qd. Velocities by central differences at steps h and 2h,
/// combined by Richardson extrapolation, (4 v_h − v_2h) / 3, which cancels the step² error:
/// outward-leaning rails bend the motion enough that plain differences miss by ~1e-7.
pub fn kinetic_energy(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
    let (a, b) = (
        velocities(mech, q, qd, VELOCITY_STEP),
        velocities(mech, q, qd, 2.0 * VELOCITY_STEP),
    );
    let x = |fine: Vector3<f64>, coarse: Vector3<f64>| (fine * 4.0 - coarse) / 3.0;
    let v = x(a.platform, b.platform);
    let w_b = x(a.platform_angular_body, b.platform_angular_body);
    let mut ke = 0.5 * mech.platform.mass_kg * v.norm_squared()
        + 0.5 * w_b.dot(&(mech.platform.inertia_kgm2 * w_b));
    for i in 0..3 {
        let vc = x(a.link_coms[i], b.link_coms[i]);
        let wl_b = x(a.link_angular_body[i], b.link_angular_body[i]);
        let vb = x(a.sliders[i], b.sliders[i]);
        ke += 0.5 * mech.link.mass_kg * vc.norm_squared()
            + 0.5 * wl_b.dot(&(mech.link.inertia_kgm2 * wl_b))
            + 0.5 * mech.slider_mass_kg * vb.norm_squared();
    }
    ke
}

pub fn potential_energy(mech: &Mechanism, q: &Vector3<f64>) -> f64 {
    let b = bodies(mech, q);
    let g = &mech.gravity_mps2;
    let mut v = -mech.platform.mass_kg * g.dot(&b.platform_position);
    for i in 0..3 {
        v -= mech.link.mass_kg * g.dot(&b.link_coms[i]);
        v -= mech.slider_mass_kg * g.dot(&b.sliders[i]);
    }
    v
}

/// M(q) by polarisation of the kinetic energy.
pub fn mass_matrix(mech: &Mechanism, q: &Vector3<f64>) -> Matrix3<f64> {
    let basis = [Vector3::x(), Vector3::y(), Vector3::z()];
    let diag: Vec<f64> = basis.iter().map(|e| kinetic_energy(mech, q, e)).collect();
    Matrix3::from_fn(|j, k| {
        if j == k {
            2.0 * diag[j]
        } else {
            kinetic_energy(mech, q, &(basis[j] + basis[k])) - diag[j] - diag[k]
        }
    })
}

/// J = ∂h/∂q0 by central differences of the independent slider heights.
pub fn jacobian(mech: &Mechanism, q: &Vector3<f64>) -> Matrix3<f64> {
    let h = 1e-6;
    let mut j = Matrix3::zeros();
    for c in 0..3 {
        let mut dq = Vector3::zeros();
        dq[c] = h;
        let p = bodies(mech, &(q + dq)).slider_heights;
        let m = bodies(mech, &(q - dq)).slider_heights;
        for i in 0..3 {
            j[(i, c)] = (p[i] - m[i]) / (2.0 * h);
        }
    }
    j
}

/// τ by Lagrange's equations along the trajectory `traj` at time t:
/// Jᵀτ = d/dt(M q̇) − ∂T/∂q + ∂V/∂q. Each derivative is a central difference at steps h and 2h
/// combined by Richardson extrapolation, (4 D_h − D_2h) / 3, cancelling the step² error.
pub fn lagrange_forces(
    mech: &Mechanism,
    traj: &dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    t: f64,
) -> Vector3<f64> {
    let richardson = |d: &dyn Fn(f64) -> Vector3<f64>, h: f64| (d(h) * 4.0 - d(2.0 * h)) / 3.0;
    let momentum = |t: f64| {
        let (q, qd, _) = traj(t);
        mass_matrix(mech, &q) * qd
    };
    let dpdt = richardson(
        &|dt| (momentum(t + dt) - momentum(t - dt)) / (2.0 * dt),
        1e-4,
    );
    let (q, qd, _) = traj(t);
    let partial = |f: &dyn Fn(&Vector3<f64>) -> f64| {
        richardson(
            &|dq| {
                Vector3::from_fn(|c, _| {
                    let mut e = Vector3::zeros();
                    e[c] = dq;
                    (f(&(q + e)) - f(&(q - e))) / (2.0 * dq)
                })
            },
            1e-5,
        )
    };
    let dtdq = partial(&|q| kinetic_energy(mech, q, &qd));
    let dvdq = partial(&|q| potential_energy(mech, q));
    let generalised = dpdt - dtdq + dvdq;
    jacobian(mech, &q)
        .transpose()
        .try_inverse()
        .expect("J regular")
        * generalised
}
