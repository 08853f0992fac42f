//! Sequential Bayes filters over the horizontal position (terrain-aided
//! navigation after Bergman's point-mass filter and MB-System TRN's
//! point-mass and particle filters): a probability over `[x, y]` carried
//! across frames, the INS drift folded in between frames, each frame's
//! likelihood from its beam residuals and the range noise model.
//!
//! - [`PointMass`] (`point-mass`): a grid Bayes filter whose grid follows
//!   the mass and refines around it.
//! - [`Particle`] (`particle`): a particle filter with systematic
//!   resampling, roughening and progressive correction.
//!
//! Both implement [`Tracker`](crate::Tracker) and override
//! [`Estimator::tracker`](crate::Estimator::tracker); a one-frame
//! `estimate()` is one update from the prior `N(start, sigma^2 I)`. The
//! likelihood (`likelihood::Likelihood`) is shared: a Gaussian-uniform
//! mixture per beam, robust to outliers and dropouts. Between frames the
//! belief moves by the frame's `motion_in` and is convolved with the INS
//! drift `N(0, process_noise_in^2 I)` (default 0: stationary).

mod likelihood;
mod particle;
mod point_mass;

pub use particle::{Particle, ParticleParams};
pub use point_mass::{PointMass, PointMassParams, PointMassTracker, PosteriorGrid};

use crate::uncertainty::symmetric_eigen;

/// Weighted mean and covariance of points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Moments {
    pub(crate) mean: [f64; 2],
    pub(crate) cov: [[f64; 2]; 2],
}

impl Moments {
    /// The moments of `points` with weights `w` (summing to 1).
    pub(crate) fn of(points: impl Iterator<Item = [f64; 2]> + Clone, w: &[f64]) -> Moments {
        let mut mean = [0.0; 2];
        for (p, &w) in points.clone().zip(w) {
            mean[0] += w * p[0];
            mean[1] += w * p[1];
        }
        let mut cov = [[0.0; 2]; 2];
        for (p, &w) in points.zip(w) {
            let d = [p[0] - mean[0], p[1] - mean[1]];
            cov[0][0] += w * d[0] * d[0];
            cov[0][1] += w * d[0] * d[1];
            cov[1][1] += w * d[1] * d[1];
        }
        cov[1][0] = cov[0][1];
        Moments { mean, cov }
    }

    /// The standard deviations along the principal axes (larger first is
    /// not implied: `[along axes[0], along axes[1]]`) and the axes, unit
    /// vectors.
    pub(crate) fn principal(&self) -> ([f64; 2], [[f64; 2]; 2]) {
        let (lo, hi, weak) = symmetric_eigen(self.cov);
        let strong = [-weak[1], weak[0]];
        ([hi.max(0.0).sqrt(), lo.max(0.0).sqrt()], [strong, weak])
    }
}

/// `ln N(p; mean, cov)`, `-inf` for a singular covariance.
pub(crate) fn gaussian_log_density(p: [f64; 2], mean: [f64; 2], cov: [[f64; 2]; 2]) -> f64 {
    let [[a, b], [_, c]] = cov;
    let det = a * c - b * b;
    if det.is_nan() || det <= 0.0 {
        return f64::NEG_INFINITY;
    }
    let (x, y) = (p[0] - mean[0], p[1] - mean[1]);
    let q = (c * x * x - 2.0 * b * x * y + a * y * y) / det;
    -0.5 * q - 0.5 * det.ln() - std::f64::consts::TAU.ln()
}

/// Weights `exp(l - max l)` normalised to sum 1, in place; returns
/// `ln sum exp(l)` (`-inf` when every entry is, leaving them all 0).
pub(crate) fn normalise(l: &[f64], w: &mut Vec<f64>) -> f64 {
    let max = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    w.clear();
    if max == f64::NEG_INFINITY {
        w.resize(l.len(), 0.0);
        return max;
    }
    w.extend(l.iter().map(|&v| (v - max).exp()));
    let sum: f64 = w.iter().sum();
    w.iter_mut().for_each(|v| *v /= sum);
    max + sum.ln()
}

/// The effective sample size `1 / sum w^2` of normalised weights.
pub(crate) fn effective_size(w: &[f64]) -> f64 {
    1.0 / w.iter().map(|w| w * w).sum::<f64>()
}

/// A standard normal draw (Box-Muller on two uniform draws).
pub(crate) fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[cfg(test)]
mod tests;
