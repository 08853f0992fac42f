//! How sure an estimate is: the Fisher information of a frame and its
//! Cramér-Rao bound, the consistency of an estimate's covariance with its
//! error (NEES), and the chi-square distribution both tests use.
//!
//! # The Fisher information of a frame
//!
//! Beam `i` is the ray `p(t) = o_i + v + t d_i` from the vehicle at `v`; on
//! the bilinear surface `h(x, y)` through cell centres it hits where
//! `F(t, v) = -(o_z + v_z + t d_z) - h(o_x + v_x + t d_x, o_y + v_y + t d_y) = 0`
//! (altitude is `-z`). Moving the vehicle horizontally by `dv` moves the
//! hit range by implicit differentiation, `dt/dv_x = -(dF/dv_x) / (dF/dt)`:
//!
//! ```text
//! dR_i/dx = -h_x / D_i,   dR_i/dy = -h_y / D_i,   D_i = d_z + h_x d_x + h_y d_y
//! ```
//!
//! with the slopes at the hit (`D_i > 0` for a beam coming down onto the
//! surface; grazing beams, `D_i <= 1e-9`, are left out). With the range
//! noise model `var_i = sigma0^2 + sigma1^2 R_i^2` ([`NoiseModel`]) the
//! information of the frame is `J = sum_i g_i g_i^T / var_i`, `g_i =
//! dR_i/d(x, y)`, and the Cramér-Rao bound on any unbiased estimate's
//! covariance is `J^-1` ([`Information::crlb`]); `k` independent frames
//! from the same pose give `k J`.
//!
//! The `height` criterion carries the same information: its residual
//! `alt_i - h(tip_i)` has the derivative `g_i = -grad h` with respect to the
//! position and the noise `D_i^2 var_i` (the tip moves along the beam with
//! the range), so `g_i g_i^T / (D_i^2 var_i)` is the range criterion's term.
//! [`fisher_information`] is therefore criterion-independent: it ranges the
//! frame noise-free on the bilinear surface from the position it is given
//! (the true pose, for a bound).
//!
//! # Uncertainty and checks of every estimate
//!
//! Every estimator's [`Estimate`](crate::Estimate) carries, where the
//! criterion exposes its frame ([`Criterion::frame`](crate::Criterion::frame)):
//!
//! - `covariance`: the filters' posterior covariance; for the optimizers a
//!   Laplace (Gauss-Newton) approximation of the unweighted least-squares
//!   fit, `k G^-1 M G^-1` with `G = sum g_i g_i^T`, `g_i` the analytic
//!   derivatives of the residuals on the bilinear model at the estimate (for
//!   the range criterion as above, for height `-grad h` at the tips), `M =
//!   sum var_i g_i g_i^T` with the noise model's variances, and `k = sum
//!   r_i^2 / sum var_i * n / (n - 2)` scaling the model to the residuals at
//!   the estimate (with equal variances this is `s^2 G^-1`, `s^2 = sum r_i^2
//!   / (n - 2)`: the inverse Gauss-Newton Hessian of Phi times the residual
//!   variance).
//!   Phi of the `range` criterion on `march` or `exact` ranging is piecewise
//!   constant, so its own Hessian is zero almost everywhere: the analytic
//!   model is what the covariance uses there too. Without a frame, for a
//!   smooth Phi, `Phi / (n - 2) (H / 2)^-1` with `H` Phi's central-difference
//!   Hessian (step 0.25 in); otherwise `None`. `None` too where `G^T G` is
//!   singular (flat terrain: no finite covariance exists).
//! - `degeneracy`: `J` at the estimate and whether its smaller eigenvalue is
//!   below `1 / degenerate_std_in^2` (default 3 in: the weak axis is known
//!   no better than the lock-in tolerance), with the weak axis.
//! - `consistency` and `suspect`: `T = sum_i r_i^2 / var_i` over the usable
//!   beams at the estimate against the chi-square distribution with `n - 2`
//!   degrees of freedom; `suspect` when `T` exceeds its `1 - p` quantile
//!   (`p = 0.001` by default). The variance of each beam's residual is
//!   `gain_i^2 (sigma_scan^2(R_i) + q) + m + model_variance`, with `q = 1/12`
//!   square inch for `march` ranging (its 1-in quantization) and, for the
//!   `height` criterion on blocky ranging (`march`, `exact`), `m` the map's
//!   own blocky-minus-bilinear variance over the cells under the tips (the
//!   bilinear map cannot reproduce blocky tips; computed from the map, not
//!   from the residuals). Filters flag `suspect` also when their posterior
//!   is multimodal (`multimodality`).
//!
//! The existing estimators use the listing's noise constants (0.02,
//! 0.0001) and the defaults above; the filters use their own parameters.
//! The evaluations these checks cost are counted apart, in
//! `check_evaluations`.

mod checks;
mod chi_square;

pub(crate) use checks::{assess, frame_terms, Checks, FrameTerms};
pub use chi_square::{chi_square_cdf, chi_square_quantile};

use crate::core::Degeneracy;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use terrain_sim::ranging::exact_bilinear;
use terrain_sim::{PreparedScan, RangeVariance, Ray, Terrain};

/// The noise a likelihood or a bound assumes: the range noise model and an
/// extra variance for every beam's residual.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// `sigma_scan^2 = sigma0_sq + sigma1_sq R^2` (default: the listing's 0.02, 0.0001).
    pub range: RangeVariance,
    /// Added to every beam's residual variance, square inches (default 0).
    pub model_variance_in2: f64,
}

impl NoiseModel {
    /// The listing's constants, no extra variance.
    pub const LISTING: NoiseModel = NoiseModel { range: RangeVariance::LISTING, model_variance_in2: 0.0 };
}

impl Default for NoiseModel {
    fn default() -> Self {
        Self::LISTING
    }
}

/// A beam's range on the bilinear surface and its derivative with respect
/// to the vehicle's horizontal position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeSensitivity {
    /// The range of the first hit, inches.
    pub range_in: f64,
    /// `[dR/dx, dR/dy]`, dimensionless.
    pub gradient: [f64; 2],
    /// `D = d_z + h_x d_x + h_y d_y` at the hit.
    pub incidence: f64,
}

/// The first hit of the world ray `ray` on `map`'s bilinear surface and
/// `dR/d(x, y)` there (see the module docs); `None` for a dropout or a
/// grazing beam.
pub fn range_sensitivity(map: &Terrain, ray: &Ray, max_range_in: f64) -> Option<RangeSensitivity> {
    let t = exact_bilinear(map, ray, max_range_in)?;
    let hit = ray.at(t);
    let (_, hx, hy) = map.altitude_bilinear_with_gradient(hit.x, hit.y)?;
    let d = ray.direction;
    let incidence = d.z + hx * d.x + hy * d.y;
    if incidence <= 1e-9 {
        return None;
    }
    Some(RangeSensitivity { range_in: t, gradient: [-hx / incidence, -hy / incidence], incidence })
}

/// A 2 x 2 Fisher information matrix (1 / square inches) and the beams it
/// came from.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Information {
    /// `J`.
    pub matrix: [[f64; 2]; 2],
    /// Beams that contributed.
    pub beams: usize,
}

/// Relative size of the smaller eigenvalue below which `J` counts as singular.
const SINGULAR: f64 = 1e-12;

impl Information {
    /// Adds `g g^T / variance`.
    pub fn add_beam(&mut self, g: [f64; 2], variance: f64) {
        let w = 1.0 / variance;
        self.matrix[0][0] += w * g[0] * g[0];
        self.matrix[0][1] += w * g[0] * g[1];
        self.matrix[1][0] += w * g[0] * g[1];
        self.matrix[1][1] += w * g[1] * g[1];
        self.beams += 1;
    }

    /// The information of two independent sets of measurements.
    #[must_use]
    pub fn plus(&self, other: &Information) -> Information {
        let m = |i: usize, j: usize| self.matrix[i][j] + other.matrix[i][j];
        Information { matrix: [[m(0, 0), m(0, 1)], [m(1, 0), m(1, 1)]], beams: self.beams + other.beams }
    }

    /// The information of `frames` independent repetitions.
    #[must_use]
    pub fn times(&self, frames: usize) -> Information {
        let k = frames as f64;
        Information { matrix: self.matrix.map(|r| r.map(|v| v * k)), beams: self.beams * frames }
    }

    /// `(smaller eigenvalue, larger eigenvalue, unit eigenvector of the
    /// smaller)`; the vector has x >= 0 (y > 0 when x = 0).
    pub fn eigen(&self) -> (f64, f64, [f64; 2]) {
        symmetric_eigen(self.matrix)
    }

    /// Whether `J` is singular: zero, or its smaller eigenvalue below 1e-12
    /// of the larger.
    pub fn is_singular(&self) -> bool {
        let (lo, hi, _) = self.eigen();
        hi.is_nan() || hi <= 0.0 || lo <= SINGULAR * hi
    }

    /// The Cramér-Rao bound `J^-1`, square inches; `None` where `J` is singular.
    pub fn crlb(&self) -> Option<[[f64; 2]; 2]> {
        if self.is_singular() {
            return None;
        }
        let [[a, b], [_, c]] = self.matrix;
        let det = a * c - b * b;
        Some([[c / det, -b / det], [-b / det, a / det]])
    }

    /// The bound on the variance of `u . p` for a unit vector `u`: `u^T J^-1
    /// u`, infinite where `u` has a component along a direction `J` knows
    /// nothing about (for a singular `J`, `u^T J^+ u` when `u` lies in its range).
    pub fn bound_along(&self, u: [f64; 2]) -> f64 {
        let norm = u[0].hypot(u[1]);
        let u = [u[0] / norm, u[1] / norm];
        if let Some(c) = self.crlb() {
            return u[0] * u[0] * c[0][0] + 2.0 * u[0] * u[1] * c[0][1] + u[1] * u[1] * c[1][1];
        }
        let (_, hi, weak) = self.eigen();
        let along_weak = u[0] * weak[0] + u[1] * weak[1];
        if hi.is_nan() || hi <= 0.0 || along_weak.abs() > 1e-9 {
            return f64::INFINITY;
        }
        let strong = [-weak[1], weak[0]];
        let s = u[0] * strong[0] + u[1] * strong[1];
        s * s / hi
    }

    /// The bound's standard deviations along x and y, inches (infinite
    /// along an axis `J` cannot see): the runner's `crlb_x_in`, `crlb_y_in`.
    pub fn crlb_std_in(&self) -> [f64; 2] {
        [self.bound_along([1.0, 0.0]).sqrt(), self.bound_along([0.0, 1.0]).sqrt()]
    }

    /// The degeneracy check: the smaller eigenvalue against `1 / std_in^2`
    /// (degenerate when the bound along the weak axis is worse than `std_in`).
    pub fn degeneracy(&self, std_in: f64) -> Degeneracy {
        let (lo, hi, weak) = self.eigen();
        Degeneracy {
            information: self.matrix,
            min_eigenvalue: lo,
            max_eigenvalue: hi,
            weak_axis: weak,
            degenerate: lo.is_nan() || lo < 1.0 / (std_in * std_in),
        }
    }
}

/// Eigenvalues (ascending) of a symmetric 2 x 2 matrix and the unit
/// eigenvector of the smaller, with x >= 0 (y > 0 when x = 0).
pub(crate) fn symmetric_eigen(m: [[f64; 2]; 2]) -> (f64, f64, [f64; 2]) {
    let (a, b, c) = (m[0][0], 0.5 * (m[0][1] + m[1][0]), m[1][1]);
    let mean = 0.5 * (a + c);
    let radius = (0.5 * (a - c)).hypot(b);
    let (lo, hi) = (mean - radius, mean + radius);
    let v = if b == 0.0 {
        if a <= c {
            [1.0, 0.0]
        } else {
            [0.0, 1.0]
        }
    } else {
        // (A - lo I) v = 0: rows (a - lo, b) and (b, c - lo); take the longer null vector.
        let v1 = [b, lo - a];
        let v2 = [lo - c, b];
        let v = if v1[0].hypot(v1[1]) >= v2[0].hypot(v2[1]) { v1 } else { v2 };
        let n = v[0].hypot(v[1]);
        [v[0] / n, v[1] / n]
    };
    let v = if v[0] < 0.0 || (v[0] == 0.0 && v[1] < 0.0) { [-v[0], -v[1]] } else { v };
    (lo, hi, v)
}

/// The Fisher information of one frame of `scan` from the vehicle at
/// `position` (x, y, z inches), ranged noise-free on `map`'s bilinear
/// surface, with the variance `noise.range.variance(R_i) +
/// noise.model_variance_in2` per beam. Criterion-independent (module docs).
///
/// The runner's CRLB columns: `fisher_information(map, &scan, truth,
/// &noise).times(frames).crlb_std_in()`.
///
/// ```
/// use estimators::uncertainty::{fisher_information, NoiseModel};
/// use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
/// let map = TerrainSpec::default().build().unwrap();
/// let pose = Pose::reference();
/// let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
/// let j = fisher_information(&map, &scan, pose.position(), &NoiseModel::LISTING);
/// assert_eq!(j.beams, 385);
/// let [sx, sy] = j.times(8).crlb_std_in();
/// assert!(sx > 0.0 && sx < 0.5 && sy > 0.0 && sy < 0.5, "{sx} {sy}");
/// ```
pub fn fisher_information(
    map: &Terrain,
    scan: &PreparedScan,
    position: Vector3<f64>,
    noise: &NoiseModel,
) -> Information {
    let mut j = Information::default();
    for ray in scan.rays() {
        let world = Ray { origin: ray.origin + position, direction: ray.direction };
        if let Some(s) = range_sensitivity(map, &world, scan.max_range_in()) {
            j.add_beam(s.gradient, noise.range.variance(s.range_in) + noise.model_variance_in2);
        }
    }
    j
}

/// The normalised estimation error squared `e^T P^-1 e` of an error `e`
/// (estimate minus truth) under a covariance `P`; `None` where `P` is not
/// positive definite.
///
/// ```
/// use estimators::uncertainty::nees;
/// assert_eq!(nees([2.0, 0.0], [[4.0, 0.0], [0.0, 1.0]]), Some(1.0));
/// assert_eq!(nees([1.0, 0.0], [[1.0, 1.0], [1.0, 1.0]]), None);
/// ```
pub fn nees(error: [f64; 2], covariance: [[f64; 2]; 2]) -> Option<f64> {
    let [[a, b], [_, c]] = covariance;
    let det = a * c - b * b;
    if !(a > 0.0 && c > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    let (x, y) = (error[0], error[1]);
    Some((c * x * x - 2.0 * b * x * y + a * y * y) / det)
}

/// The two-sided `confidence` band of the mean NEES over `trials`
/// independent trials of a `dim`-dimensional consistent estimator: the
/// sum of the NEES is chi-square with `trials * dim` degrees of freedom,
/// so the mean lies in `[q_lo, q_hi] / trials` (Bar-Shalom's test).
///
/// ```
/// use estimators::uncertainty::nees_mean_band;
/// let (lo, hi) = nees_mean_band(100, 2, 0.95);
/// assert!((lo - 1.63).abs() < 0.01 && (hi - 2.41).abs() < 0.01, "{lo} {hi}");
/// ```
pub fn nees_mean_band(trials: usize, dim: usize, confidence: f64) -> (f64, f64) {
    let dof = (trials * dim) as f64;
    let tail = 0.5 * (1.0 - confidence);
    let k = trials as f64;
    (chi_square_quantile(tail, dof) / k, chi_square_quantile(1.0 - tail, dof) / k)
}

#[cfg(test)]
mod tests;
