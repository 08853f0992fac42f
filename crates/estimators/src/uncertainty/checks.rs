//! The checks every estimate gets after its search (module docs of
//! `uncertainty`): the covariance where the method has none, the
//! degeneracy of the Fisher information at the estimate, and the
//! consistency test.

use super::{chi_square_quantile, range_sensitivity, Information, NoiseModel};
use crate::beams::{self, Tip};
use crate::core::mat2::{inverse2, positive_definite};
use crate::core::{BeamResidual, Consistency, Criterion, Estimate, FrameView, ResidualKind};
use std::borrow::Cow;
use std::cell::OnceCell;
use terrain_sim::{Ranging, Ray};

/// What the checks assume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Checks {
    /// The noise the residuals are tested against.
    pub(crate) noise: NoiseModel,
    /// False-alarm probability of the consistency test.
    pub(crate) suspect_probability: f64,
    /// Degenerate when the bound along the weak axis is worse than this, inches.
    pub(crate) degenerate_std_in: f64,
}

impl Checks {
    /// The checks of the estimators without noise parameters: the listing's
    /// constants, p = 0.001, 3 in.
    pub(crate) const DEFAULT: Checks =
        Checks { noise: NoiseModel::LISTING, suspect_probability: 1e-3, degenerate_std_in: 3.0 };
}

/// Residual-variance terms of a frame beyond the range noise (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct FrameTerms {
    /// Quantization variance of the measured ranges, square inches (1/12 for `march`).
    pub(crate) quantization_in2: f64,
    /// The height criterion on blocky ranging: the map's blocky-minus-bilinear variance.
    pub(crate) map_model_in2: f64,
}

impl FrameTerms {
    /// The variance of a beam's residual: `gain^2 (sigma_scan^2(R) + q) + m + model`.
    #[inline]
    pub(crate) fn variance(&self, noise: &NoiseModel, b: &BeamResidual) -> f64 {
        b.gain * b.gain * (noise.range.variance(b.range_in) + self.quantization_in2)
            + self.map_model_in2
            + noise.model_variance_in2
    }
}

/// The frame's variance terms with the vehicle at `xy` (the map model term
/// is averaged over the cells under the measured tips there).
pub(crate) fn frame_terms(view: &FrameView<'_>, xy: [f64; 2]) -> FrameTerms {
    frame_terms_with(view, xy, || beams::tips(view).into())
}

/// [`frame_terms`] with the frame's [`beams::tips`] from `tips` (asked for
/// only where the term needs them), for a caller that has them already.
fn frame_terms_with<'t>(view: &FrameView<'_>, xy: [f64; 2], tips: impl FnOnce() -> Cow<'t, [Tip]>) -> FrameTerms {
    let ranging = view.scan.ranging();
    let quantization_in2 = if ranging == Ranging::March { 1.0 / 12.0 } else { 0.0 };
    let map_model_in2 = if view.residual == ResidualKind::Height && ranging != Ranging::ExactBilinear {
        blocky_model_variance(view, &tips(), xy)
    } else {
        0.0
    };
    FrameTerms { quantization_in2, map_model_in2 }
}

/// The mean over the measured tips at `xy` of the cell's mean squared
/// difference between its blocky altitude and the bilinear surface (4 x 4
/// points per cell). Each cell's term is computed once however many tips
/// fall in it (an ERIM frame puts a few tips in most cells it sees).
fn blocky_model_variance(view: &FrameView<'_>, tips: &[Tip], xy: [f64; 2]) -> f64 {
    let map = view.map;
    let cell = map.cell_in();
    let cell_term = |row: usize, col: usize, blocky: f64| {
        let (x0, y0) = (map.x0_in() + col as f64 * cell, map.y0_in() - row as f64 * cell);
        let (mut s, mut k) = (0.0, 0usize);
        for i in 0..4 {
            for j in 0..4 {
                let (x, y) = (x0 + (i as f64 + 0.5) * cell / 4.0, y0 - (j as f64 + 0.5) * cell / 4.0);
                if let Some(h) = map.altitude_bilinear(x, y) {
                    s += (blocky - h).powi(2);
                    k += 1;
                }
            }
        }
        (k > 0).then(|| s / k as f64)
    };
    let mut terms = CellMemo::new(map.rows() * map.cols(), tips.len());
    let (mut sum, mut n) = (0.0, 0usize);
    for tip in tips {
        let (tx, ty) = (xy[0] + tip.offset.x, xy[1] + tip.offset.y);
        let Some((row, col)) = map.cell_at(tx, ty) else { continue };
        let Some(blocky) = map.cell_altitude(row, col) else { continue };
        if let Some(term) = terms.get(row * map.cols() + col, || cell_term(row, col, blocky)) {
            sum += term;
            n += 1;
        }
    }
    if n > 0 {
        sum / n as f64
    } else {
        0.0
    }
}

/// A per-cell value computed at most once: a dense table where the map is
/// small against the number of look-ups, a hash map where it is large.
enum CellMemo {
    /// NaN: not computed yet; -1: computed, no value (terms are >= 0).
    Dense(Vec<f64>),
    Sparse(std::collections::HashMap<usize, Option<f64>>),
}

impl CellMemo {
    fn new(cells: usize, lookups: usize) -> Self {
        if cells <= 4 * lookups.max(1024) {
            CellMemo::Dense(vec![f64::NAN; cells])
        } else {
            CellMemo::Sparse(std::collections::HashMap::new())
        }
    }

    fn get(&mut self, cell: usize, compute: impl FnOnce() -> Option<f64>) -> Option<f64> {
        match self {
            CellMemo::Dense(v) => {
                if v[cell].is_nan() {
                    v[cell] = compute().unwrap_or(-1.0);
                }
                (v[cell] >= 0.0).then_some(v[cell])
            }
            CellMemo::Sparse(m) => *m.entry(cell).or_insert_with(compute),
        }
    }
}

/// The analytic residual derivatives at `xy` on the bilinear model.
pub(crate) struct Sensitivities {
    /// `sum g g^T / var` (the Fisher information with the frame's terms).
    pub(crate) information: Information,
    /// `sum g g^T` (the Gauss-Newton matrix of the unweighted Phi, halved).
    pub(crate) gram: [[f64; 2]; 2],
    /// `sum var g g^T` (the unweighted fit's covariance is `gram^-1 meat gram^-1`).
    pub(crate) meat: [[f64; 2]; 2],
}

/// The residuals' derivatives with respect to the position at `xy`: for
/// `range` the bilinear-surface `dR/d(x, y)` of each measured beam ranged
/// from `xy`, for `height` `-grad h` at each measured tip, taken from
/// `residuals` (the frame's beam residuals at `xy`) where given, otherwise
/// looked up at the frame's `tips`.
pub(crate) fn sensitivities<'t>(
    view: &FrameView<'_>,
    tips: impl FnOnce() -> Cow<'t, [Tip]>,
    residuals: Option<&[BeamResidual]>,
    xy: [f64; 2],
    noise: &NoiseModel,
    terms: &FrameTerms,
) -> Sensitivities {
    let mut information = Information::default();
    let (mut gram, mut meat) = ([[0.0; 2]; 2], [[0.0; 2]; 2]);
    let mut add = |g: [f64; 2], variance: f64| {
        information.add_beam(g, variance);
        for (i, j) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            gram[i][j] += g[i] * g[j];
            meat[i][j] += variance * g[i] * g[j];
        }
    };
    match view.residual {
        ResidualKind::Range => {
            let position = nalgebra::Vector3::new(xy[0], xy[1], view.z_in);
            for (ray, m) in view.scan.rays().iter().zip(view.measured) {
                let Some(m) = m else { continue };
                let world = Ray { origin: ray.origin + position, direction: ray.direction };
                if let Some(s) = range_sensitivity(view.map, &world, view.scan.max_range_in()) {
                    let b = BeamResidual { residual: None, range_in: *m, gain: 1.0, slope: None };
                    add(s.gradient, terms.variance(noise, &b));
                }
            }
        }
        // The height residuals at xy carry the gradient and gain at each
        // tip: the same numbers as looking them up again.
        ResidualKind::Height if residuals.is_some() => {
            for b in residuals.into_iter().flatten() {
                let Some([hx, hy]) = b.slope else { continue };
                add([-hx, -hy], terms.variance(noise, b));
            }
        }
        ResidualKind::Height => {
            for tip in tips().iter() {
                let (tx, ty) = (xy[0] + tip.offset.x, xy[1] + tip.offset.y);
                let Some((_, hx, hy)) = view.map.altitude_bilinear_with_gradient(tx, ty) else { continue };
                let d = tip.direction;
                let b = BeamResidual {
                    residual: None,
                    range_in: tip.range_in,
                    gain: (d.z + hx * d.x + hy * d.y).abs(),
                    slope: None,
                };
                add([-hx, -hy], terms.variance(noise, &b));
            }
        }
    }
    Sensitivities { information, gram, meat }
}

/// The consistency test of beam residuals (module docs); `None` with fewer
/// than three usable beams.
pub(crate) fn consistency(
    beams: &[BeamResidual],
    noise: &NoiseModel,
    terms: &FrameTerms,
    probability: f64,
) -> Option<Consistency> {
    let (mut statistic, mut n) = (0.0, 0usize);
    for b in beams {
        if let Some(r) = b.residual {
            statistic += r * r / terms.variance(noise, b);
            n += 1;
        }
    }
    if n < 3 {
        return None;
    }
    let dof = (n - 2) as f64;
    Some(Consistency { statistic, dof, threshold: chi_square_quantile(1.0 - probability, dof) })
}

/// `Phi / max(n - 2, 1) (H / 2)^-1` from Phi's central-difference Hessian
/// (step `h`) at `xy`, `None` unless positive definite.
fn hessian_laplace(criterion: &dyn Criterion, xy: [f64; 2], phi: f64, h: f64) -> Option<[[f64; 2]; 2]> {
    let f = |dx: f64, dy: f64| criterion.value([xy[0] + dx, xy[1] + dy]).phi;
    let beams = criterion.value(xy).beams;
    let (fxp, fxm, fyp, fym) = (f(h, 0.0), f(-h, 0.0), f(0.0, h), f(0.0, -h));
    let (fpp, fpm, fmp, fmm) = (f(h, h), f(h, -h), f(-h, h), f(-h, -h));
    let hxx = (fxp - 2.0 * phi + fxm) / (h * h);
    let hyy = (fyp - 2.0 * phi + fym) / (h * h);
    let hxy = (fpp - fpm - fmp + fmm) / (4.0 * h * h);
    let half = [[0.5 * hxx, 0.5 * hxy], [0.5 * hxy, 0.5 * hyy]];
    if !half.iter().flatten().all(|v| v.is_finite()) || !positive_definite(half) {
        return None;
    }
    let inv = inverse2(half)?;
    let s2 = phi / (beams.saturating_sub(2).max(1)) as f64;
    Some(inv.map(|r| r.map(|v| v * s2)))
}

/// The Laplace (Gauss-Newton) covariance of the unweighted least-squares
/// fit with per-beam noise variances `var_i`: `k G^-1 M G^-1`, `G = sum g
/// g^T`, `M = sum var_i g g^T`, and `k = sum r_i^2 / sum var_i * n / (n - 2)`
/// scaling the noise model to the residuals observed at the estimate (with
/// equal variances, `s^2 G^-1`, `s^2 = sum r^2 / (n - 2)`). `None` where
/// `G` is singular or there are fewer than three residuals.
fn laplace_covariance(
    s: &Sensitivities,
    residuals: &[BeamResidual],
    noise: &NoiseModel,
    terms: &FrameTerms,
) -> Option<[[f64; 2]; 2]> {
    let (mut sum_r2, mut sum_v, mut n) = (0.0, 0.0, 0usize);
    for b in residuals {
        if let Some(r) = b.residual {
            sum_r2 += r * r;
            sum_v += terms.variance(noise, b);
            n += 1;
        }
    }
    if n < 3 || !positive_definite(s.gram) || sum_v.is_nan() || sum_v <= 0.0 {
        return None;
    }
    let k = sum_r2 / sum_v * n as f64 / (n - 2) as f64;
    let g = inverse2(s.gram)?;
    let m = s.meat;
    let mul = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| {
        let c = |i: usize, j: usize| a[i][0] * b[0][j] + a[i][1] * b[1][j];
        [[c(0, 0), c(0, 1)], [c(1, 0), c(1, 1)]]
    };
    let cov = mul(mul(g, m), g);
    let sym = 0.5 * (cov[0][1] + cov[1][0]);
    Some([[k * cov[0][0], k * sym], [k * sym, k * cov[1][1]]])
}

/// Fills in the estimate's checks (module docs): `degeneracy`, the
/// `covariance` where `laplace` and the estimate has none, `consistency`
/// and `suspect`; the evaluations they cost go to `check_evaluations`.
/// Nothing for an estimate without data.
pub(crate) fn assess(criterion: &dyn Criterion, e: &mut Estimate, checks: &Checks, laplace: bool) {
    if !e.phi.is_finite() {
        return;
    }
    let before = criterion.evaluations();
    let xy = e.position;
    let mut residuals = Vec::new();
    let have_residuals = criterion.beam_residuals(xy, &mut residuals);
    let view = criterion.frame();
    // The frame's tips, computed once and only where a term needs them.
    let tips = OnceCell::new();
    let tips_of = |v: &FrameView<'_>| Cow::Borrowed(tips.get_or_init(|| beams::tips(v)).as_slice());
    let terms = view.as_ref().map_or_else(FrameTerms::default, |v| frame_terms_with(v, xy, || tips_of(v)));
    if let Some(view) = &view {
        // Residuals that carry the slope wherever they have a value (as
        // the frame's own height residuals do), one per measured beam.
        let measured = view.measured.iter().flatten().count();
        let with_slopes =
            residuals.len() == measured && residuals.iter().all(|b| b.residual.is_some() == b.slope.is_some());
        let given = (have_residuals && with_slopes).then_some(&residuals[..]);
        let s = sensitivities(view, || tips_of(view), given, xy, &checks.noise, &terms);
        e.degeneracy = Some(s.information.degeneracy(checks.degenerate_std_in));
        if laplace && e.covariance.is_none() && have_residuals {
            e.covariance = laplace_covariance(&s, &residuals, &checks.noise, &terms);
        }
    } else if laplace && e.covariance.is_none() && !criterion.is_piecewise_constant() {
        e.covariance = hessian_laplace(criterion, xy, e.phi, 0.25);
    }
    if have_residuals {
        e.consistency = consistency(&residuals, &checks.noise, &terms, checks.suspect_probability);
        e.suspect |= e.consistency.is_some_and(|c| c.failed());
    }
    e.check_evaluations += criterion.evaluations() - before;
}
