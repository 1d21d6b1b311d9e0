//! Natural frequencies of the mechanism held by stiff actuators: det(K − ω² M_g) = 0.
//!
//! Each actuator is modelled as a spring of stiffness k_i along its rail (a position-controlled
//! drive, a ball screw, a belt): about a pose at rest the small motions δh obey
//! M_g δḧ + K δh = 0 with K = diag(k_i), so the squared frequencies are the eigenvalues of the
//! symmetric-definite pencil (K, M_g). With M_g = L Lᵀ (Cholesky), they are those of the
//! symmetric L⁻¹ K L⁻ᵀ, and each mode shape in slider travel is v = L⁻ᵀ w. Velocity terms
//! (C_g ḣ) are second order in the amplitude and gravity is balanced by the static forces, so
//! neither enters.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// The three natural modes at a pose, lowest frequency first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NaturalModes {
    /// ω_k (rad/s), ascending.
    pub omega_rad_s: [f64; 3],
    /// Column k is mode k's shape in slider travel (δh_1, δh_2, δh_3), scaled so its largest
    /// component is +1.
    pub shapes: Matrix3<f64>,
}

impl NaturalModes {
    /// f_k = ω_k / 2π (Hz).
    pub fn frequencies_hz(&self) -> [f64; 3] {
        self.omega_rad_s.map(|w| w / std::f64::consts::TAU)
    }

    /// Mode k's shape as an array.
    pub fn shape(&self, k: usize) -> [f64; 3] {
        std::array::from_fn(|i| self.shapes[(i, k)])
    }
}

/// Why the frequencies cannot be computed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum VibrationError {
    #[error("every actuator stiffness must be positive and finite, got {stiffness_n_per_m:?} N/m")]
    Stiffness { stiffness_n_per_m: [f64; 3] },
    #[error(
        "M_g is not positive definite (J singular or a massless design): no natural frequencies"
    )]
    NotPositiveDefinite,
}

/// The natural modes of M_g δḧ + diag(k) δh = 0.
pub fn natural_modes(
    joint_mass: &Matrix3<f64>,
    stiffness_n_per_m: [f64; 3],
) -> Result<NaturalModes, VibrationError> {
    if !stiffness_n_per_m.iter().all(|k| k.is_finite() && *k > 0.0) {
        return Err(VibrationError::Stiffness { stiffness_n_per_m });
    }
    if !joint_mass.iter().all(|x| x.is_finite()) {
        return Err(VibrationError::NotPositiveDefinite);
    }
    // M_g is symmetric in exact arithmetic; average away the rounding before factorising.
    let m = (joint_mass + joint_mass.transpose()) * 0.5;
    let l = m.cholesky().ok_or(VibrationError::NotPositiveDefinite)?.l();
    let l_inv = l.try_inverse().ok_or(VibrationError::NotPositiveDefinite)?;
    let k = Matrix3::from_diagonal(&Vector3::from(stiffness_n_per_m));
    let a = l_inv * k * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let mut omega = [0.0; 3];
    let mut shapes = Matrix3::zeros();
    for (slot, &i) in order.iter().enumerate() {
        let lambda = eig.eigenvalues[i];
        if !(lambda.is_finite() && lambda > 0.0) {
            return Err(VibrationError::NotPositiveDefinite);
        }
        omega[slot] = lambda.sqrt();
        let v = l_inv.transpose() * eig.eigenvectors.column(i);
        let big = v
            .iter()
            .copied()
            .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
        shapes.set_column(slot, &(v / big));
    }
    Ok(NaturalModes {
        omega_rad_s: omega,
        shapes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_mass_gives_the_closed_form() {
        let m = Matrix3::from_diagonal(&Vector3::new(0.5, 2.0, 1.0));
        let k = [2.0e4, 3.0e4, 1.0e4];
        let modes = natural_modes(&m, k).unwrap();
        let mut expected = [
            (k[0] / 0.5f64).sqrt(),
            (k[1] / 2.0f64).sqrt(),
            (k[2] / 1.0f64).sqrt(),
        ];
        expected.sort_by(f64::total_cmp);
        for (w, e) in modes.omega_rad_s.iter().zip(expected) {
            assert!((w - e).abs() <= 1e-12 * e, "{w} vs {e}");
        }
    }

    #[test]
    fn modes_satisfy_the_pencil() {
        #[rustfmt::skip]
        let m = Matrix3::new(
            0.04, 0.01, -0.005,
            0.01, 0.05, 0.008,
            -0.005, 0.008, 0.03,
        );
        let k = [1.0e5, 2.0e5, 1.5e5];
        let modes = natural_modes(&m, k).unwrap();
        let kk = Matrix3::from_diagonal(&Vector3::from(k));
        for j in 0..3 {
            let v = modes.shapes.column(j).into_owned();
            let w2 = modes.omega_rad_s[j].powi(2);
            let r = kk * v - m * v * w2;
            assert!(r.amax() <= 1e-9 * (kk * v).amax(), "mode {j}: residual {r}");
            assert!((v.amax() - 1.0).abs() < 1e-12);
        }
        assert!(natural_modes(&m, [1.0, 0.0, 1.0]).is_err());
        assert!(natural_modes(&Matrix3::zeros(), k).is_err());
    }
}
