//! The thesis's "gradient descent method" (Eqs. 3.11-3.24): fit a quadratic
//! to Phi on a 3 x 3 mask and step to its stationary point.
//!
//! - [`ThesisNewton`] (`thesis-newton`): Eqs. 3.19-3.20 as printed.
//! - [`Newton`] (`newton`): the corrected Hessian and step, iterated.
//! - [`NewtonStep`] (`newton-step`) and [`NewtonIterated`] (`newton-iterated`):
//!   the corrected step alone and iterated, without `newton`'s safeguards.
//!
//! Both use [`QuadraticFit`], `k = B Phi` with `B = (A^T A)^-1 A^T`
//! computed with nalgebra from Table 3's mask ([`MASK`]); [`PRINTED_B`]
//! holds Eq. 3.24's rows as printed for the tests.

mod newton;
mod newton_step;
mod thesis_newton;

pub use newton::{Newton, NewtonParams};
pub use newton_step::{corrected_step_in, NewtonIterated, NewtonIteratedParams, NewtonStep, NewtonStepParams};
pub use thesis_newton::{ThesisNewton, ThesisNewtonParams};

use nalgebra::{SMatrix, SVector};
use std::sync::OnceLock;

/// Table 3's mask in the order of B's columns: `(x, y)` of Phi1, Phi2, Phi3,
/// Phi4, Phi0, Phi5, Phi6, Phi7, Phi8 in mask units, read row by row from
/// the top (`y = 1`) as the table prints it.
pub const MASK: [(i8, i8); 9] = [(-1, 1), (0, 1), (1, 1), (-1, 0), (0, 0), (1, 0), (-1, -1), (0, -1), (1, -1)];

/// Eq. 3.24 as printed (line 633 on), rows k1..k6, columns in [`MASK`]
/// order. The OCR of the thesis lost entries of rows 2, 3 and 6 and
/// garbled the last; the rows here are the printed pattern completed by
/// its evident symmetry (row 2: `-1/6 0 1/6` repeated; row 3: three `1/6`,
/// three 0, three `-1/6`; row 6: three `1/6`, three `-1/3`, three `1/6`),
/// and rows 1, 4 and 5 are as printed.
pub const PRINTED_B: [[f64; 9]; 6] = {
    const N9: f64 = 1.0 / 9.0;
    const S: f64 = 1.0 / 6.0;
    const T: f64 = 1.0 / 3.0;
    const Q: f64 = 0.25;
    [
        [-N9, 2.0 * N9, -N9, 2.0 * N9, 5.0 * N9, 2.0 * N9, -N9, 2.0 * N9, -N9],
        [-S, 0.0, S, -S, 0.0, S, -S, 0.0, S],
        [S, S, S, 0.0, 0.0, 0.0, -S, -S, -S],
        [S, -T, S, S, -T, S, S, -T, S],
        [-Q, 0.0, Q, 0.0, 0.0, 0.0, Q, 0.0, -Q],
        [S, S, S, -T, -T, -T, S, S, S],
    ]
};

/// The design matrix of Eq. 3.14: row i is `(1, x_i, y_i, x_i^2, x_i y_i, y_i^2)`.
pub fn design_matrix() -> SMatrix<f64, 9, 6> {
    SMatrix::<f64, 9, 6>::from_fn(|i, j| {
        let (x, y) = (f64::from(MASK[i].0), f64::from(MASK[i].1));
        [1.0, x, y, x * x, x * y, y * y][j]
    })
}

/// `B = (A^T A)^-1 A^T` (Eq. 3.23), computed once with nalgebra.
pub fn fit_matrix() -> &'static SMatrix<f64, 6, 9> {
    static B: OnceLock<SMatrix<f64, 6, 9>> = OnceLock::new();
    B.get_or_init(|| {
        let a = design_matrix();
        let ata = (a.transpose() * a).try_inverse().expect("Table 3's mask gives a regular A^T A");
        ata * a.transpose()
    })
}

/// A least-squares quadratic `Phi ~ k1 + k2 x + k3 y + k4 x^2 + k5 x y + k6 y^2`
/// (Eq. 3.11) over a 3 x 3 mask of spacing `h` inches, in mask units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticFit {
    /// `k1..k6` in mask units (`x = dx / h`).
    pub k: [f64; 6],
    /// The spacing, inches.
    pub spacing_in: f64,
    /// Phi at the centre.
    pub centre_phi: f64,
}

impl QuadraticFit {
    /// Evaluates Phi on the mask around `centre` (8 evaluations; the centre's
    /// value is given) and fits `k = B Phi`. `None` when a mask point has no
    /// data (infinite Phi).
    pub fn around(phi: impl Fn([f64; 2]) -> f64, centre: [f64; 2], centre_phi: f64, spacing_in: f64) -> Option<Self> {
        let mut values = SVector::<f64, 9>::zeros();
        for (i, (u, v)) in MASK.iter().enumerate() {
            values[i] = if (*u, *v) == (0, 0) {
                centre_phi
            } else {
                phi([centre[0] + f64::from(*u) * spacing_in, centre[1] + f64::from(*v) * spacing_in])
            };
        }
        if !values.iter().all(|v| v.is_finite()) {
            return None;
        }
        let k = fit_matrix() * values;
        Some(QuadraticFit { k: [k[0], k[1], k[2], k[3], k[4], k[5]], spacing_in, centre_phi })
    }

    /// The fitted gradient at the centre in Phi per inch: `(k2, k3) / h` (Eq. 3.18).
    pub fn gradient_in(&self) -> [f64; 2] {
        [self.k[1] / self.spacing_in, self.k[2] / self.spacing_in]
    }

    /// The Hessian of the fitted quadratic in Phi per square inch:
    /// `[[2 k4, k5], [k5, 2 k6]] / h^2`.
    pub fn hessian_in(&self) -> [[f64; 2]; 2] {
        let h2 = self.spacing_in * self.spacing_in;
        [[2.0 * self.k[3] / h2, self.k[4] / h2], [self.k[4] / h2, 2.0 * self.k[5] / h2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_an_exact_quadratic() {
        let q = |p: [f64; 2]| 3.0 + 2.0 * p[0] - p[1] + 0.5 * p[0] * p[0] + 0.25 * p[0] * p[1] + 2.0 * p[1] * p[1];
        let fit = QuadraticFit::around(q, [0.0, 0.0], q([0.0, 0.0]), 1.0).unwrap();
        for (k, want) in fit.k.iter().zip([3.0, 2.0, -1.0, 0.5, 0.25, 2.0]) {
            assert!((k - want).abs() < 1e-12, "{:?}", fit.k);
        }
        let fit = QuadraticFit::around(q, [0.0, 0.0], q([0.0, 0.0]), 2.0).unwrap();
        assert!((fit.gradient_in()[0] - 2.0).abs() < 1e-12);
        assert!((fit.hessian_in()[1][1] - 4.0).abs() < 1e-12);
        assert!((fit.hessian_in()[0][1] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_mask_point_without_data_gives_no_fit() {
        let q = |p: [f64; 2]| if p[0] > 0.5 { f64::INFINITY } else { 1.0 };
        assert_eq!(QuadraticFit::around(q, [0.0, 0.0], 1.0, 1.0), None);
    }
}
