//! An independent second model of the 3-PRS, written for the tests from the geometry alone.
//!
//! It shares no code with `prsviz::model`: the orientation comes from nalgebra's Euler angles,
//! the parasitic motion from Newton's method on the loop closure t_i·P_i = 0 (not eq. 3), slider
//! heights from eq. 4 written out again, velocities from central differences of positions, and
//! the dynamics from Lagrange's equations on the kinetic and potential energy of every body.

#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, Vector3};
use prsviz::model::Mechanism;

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
        link_coms: [Vector3::zeros(); 3],
        link_rotations: [Matrix3::zeros(); 3],
    };
    for i in 0..3 {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
        let (radial, tangential) = leg_axes(i);
        let pi = p + rot * radial * g.platform_radius_m;
        // Eq. 4.
        let rad = g.link_length_m.powi(2)
            - (pi.x + g.base_radius_m * a.sin()).powi(2)
            - (pi.y - g.base_radius_m * a.cos()).powi(2);
        assert!(rad > 0.0, "independent model: leg {} unreachable", i + 1);
        let h = pi.z - rad.sqrt();
        let b = radial * g.base_radius_m + Vector3::z() * h;
        let n = (pi - b).normalize();
        let ly = n.cross(&tangential);
        out.platform_points[i] = pi;
        out.slider_heights[i] = h;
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

/// Kinetic energy at q with rates qd, from central differences of every body's pose.
pub fn kinetic_energy(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
    let e = VELOCITY_STEP;
    let bp = bodies(mech, &(q + qd * e));
    let bm = bodies(mech, &(q - qd * e));
    let v = (bp.platform_position - bm.platform_position) / (2.0 * e);
    let w = angular_velocity(&bm.platform_rotation, &bp.platform_rotation, e);
    let b0 = bodies(mech, q);
    let w_b = b0.platform_rotation.transpose() * w;
    let mut ke = 0.5 * mech.platform.mass_kg * v.norm_squared()
        + 0.5 * w_b.dot(&(mech.platform.inertia_kgm2 * w_b));
    for i in 0..3 {
        let vc = (bp.link_coms[i] - bm.link_coms[i]) / (2.0 * e);
        let wl = angular_velocity(&bm.link_rotations[i], &bp.link_rotations[i], e);
        let wl_b = b0.link_rotations[i].transpose() * wl;
        let hd = (bp.slider_heights[i] - bm.slider_heights[i]) / (2.0 * e);
        ke += 0.5 * mech.link.mass_kg * vc.norm_squared()
            + 0.5 * wl_b.dot(&(mech.link.inertia_kgm2 * wl_b))
            + 0.5 * mech.slider_mass_kg * hd * hd;
    }
    ke
}

pub fn potential_energy(mech: &Mechanism, q: &Vector3<f64>) -> f64 {
    let b = bodies(mech, q);
    let g = &mech.gravity_mps2;
    let mut v = -mech.platform.mass_kg * g.dot(&b.platform_position);
    for i in 0..3 {
        v -= mech.link.mass_kg * g.dot(&b.link_coms[i]);
        v -= mech.slider_mass_kg * g.z * b.slider_heights[i];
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
/// Jᵀτ = d/dt(M q̇) − ∂T/∂q + ∂V/∂q.
pub fn lagrange_forces(
    mech: &Mechanism,
    traj: &dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    t: f64,
) -> Vector3<f64> {
    let dt = 1e-4;
    let momentum = |t: f64| {
        let (q, qd, _) = traj(t);
        mass_matrix(mech, &q) * qd
    };
    let dpdt = (momentum(t + dt) - momentum(t - dt)) / (2.0 * dt);
    let (q, qd, _) = traj(t);
    let dq = 1e-5;
    let mut dtdq = Vector3::zeros();
    let mut dvdq = Vector3::zeros();
    for c in 0..3 {
        let mut e = Vector3::zeros();
        e[c] = dq;
        dtdq[c] = (kinetic_energy(mech, &(q + e), &qd) - kinetic_energy(mech, &(q - e), &qd))
            / (2.0 * dq);
        dvdq[c] =
            (potential_energy(mech, &(q + e)) - potential_energy(mech, &(q - e))) / (2.0 * dq);
    }
    let generalised = dpdt - dtdq + dvdq;
    jacobian(mech, &q)
        .transpose()
        .try_inverse()
        .expect("J regular")
        * generalised
}
