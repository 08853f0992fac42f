//! The frame likelihood both filters use.

use crate::core::{BeamResidual, Criterion, HeadingFrame, ParamError, ResidualKind};
use crate::heading::at_heading;
use crate::search::{non_negative, positive};
use crate::uncertainty::{frame_terms, range_sensitivity, Checks, FrameTerms, NoiseModel};
use nalgebra::Vector3;
use terrain_sim::{RangeVariance, Ray};

/// The likelihood of a frame at a position: the density of each measured
/// range under a Gaussian-uniform mixture,
///
/// ```text
/// p(R_i) = (1 - eps) N(r_i / g_i; 0, var_i / g_i^2) + eps / W
/// ```
///
/// with `r_i` the beam's residual, `g_i` its gain (1 for the range
/// residual; for the height residual `|d_z + grad h . d_xy|` at the tip,
/// taken at one position for a whole grid or cloud, where the filter's mass
/// is ([`FrameLikelihood::recentre`]), so that `r_i / g_i` is the residual
/// in range units: the data are ranges, and the density of the derived
/// height residual would carry a position-dependent `-ln g_i` that biases
/// the fix, while a gain taken at each hypothesis jumps where the tip
/// crosses a patch edge and makes the likelihood rough), `var_i` the noise
/// model's variance of the
/// residual (`g_i^2 (sigma0^2 + sigma1^2 R_i^2 + q) + m + model_variance`,
/// see `uncertainty`: `q` for march quantization, `m` for blocky tips
/// against the bilinear map; for the height residual the range-noise part
/// is `E[F(R + e)^2]` over the noise, see [`FrameLikelihood::recentre`]),
/// `eps` the outlier fraction and `W` the width
/// of the uniform outlier density. A measured beam that has no prediction at the
/// position (off the map, a hole, past the maximum range) counts as an
/// outlier, `max(eps, 0.001) / W`; a beam the scanner dropped carries no
/// information and is left out. The log-likelihood is the sum over beams.
///
/// A criterion without beam residuals (a synthetic one) is taken as
/// Gaussian in Phi, `ln L = -Phi / (2 v)` with `v` the noise model's
/// variance at zero range (no data, infinite Phi, is impossible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Likelihood {
    pub(crate) noise: NoiseModel,
    pub(crate) outlier_fraction: f64,
    pub(crate) outlier_range_in: f64,
}

/// The likelihood parameters every filter has, checked.
#[allow(clippy::too_many_arguments)]
pub(crate) fn likelihood_params(
    name: &'static str,
    sigma0_sq: f64,
    sigma1_sq: f64,
    model_variance_in2: f64,
    outlier_fraction: f64,
    outlier_range_in: f64,
) -> Result<Likelihood, ParamError> {
    positive(name, "sigma0_sq", sigma0_sq)?;
    non_negative(name, "sigma1_sq", sigma1_sq)?;
    non_negative(name, "model_variance_in2", model_variance_in2)?;
    if !(0.0..1.0).contains(&outlier_fraction) {
        return Err(ParamError::new(name, "outlier_fraction", format!("must be in [0, 1), got {outlier_fraction}")));
    }
    positive(name, "outlier_range_in", outlier_range_in)?;
    Ok(Likelihood {
        noise: NoiseModel { range: RangeVariance { sigma0_sq, sigma1_sq }, model_variance_in2 },
        outlier_fraction,
        outlier_range_in,
    })
}

/// `ln(e^a + e^b)`.
#[inline]
pub(crate) fn log_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == f64::NEG_INFINITY {
        hi
    } else {
        hi + (lo - hi).exp().ln_1p()
    }
}

/// The likelihood bound to one frame: its variance terms and buffers.
pub(crate) struct FrameLikelihood<'c> {
    model: Likelihood,
    criterion: &'c dyn Criterion,
    terms: FrameTerms,
    buffer: Vec<BeamResidual>,
    /// Each beam's gain at the reference position (empty without beam residuals).
    gains: Vec<f64>,
    /// The height residual's variance of each beam at the reference position
    /// (empty for other residuals): see [`FrameLikelihood::recentre`].
    height_variances: Vec<f64>,
    /// `ln(1 - eps) - ln(2 pi) / 2`, `ln(eps / W)`, the missing-beam term.
    log_inlier: f64,
    log_outlier: f64,
    log_missing: f64,
}

impl<'c> FrameLikelihood<'c> {
    /// The likelihood of `criterion`'s frame, with its variance terms taken
    /// with the vehicle at `xy`.
    /// The gains are taken there too (one evaluation), so that the variance
    /// of a beam does not change with the hypothesis: the height residual's
    /// gain jumps where its tip crosses a patch edge of the bilinear map,
    /// which would make the likelihood rough.
    pub(crate) fn new(model: &Likelihood, criterion: &'c dyn Criterion, xy: [f64; 2]) -> Self {
        let eps = model.outlier_fraction;
        let mut likelihood = FrameLikelihood {
            model: *model,
            criterion,
            terms: FrameTerms::default(),
            buffer: Vec::new(),
            gains: Vec::new(),
            height_variances: Vec::new(),
            log_inlier: (1.0 - eps).ln() - 0.5 * std::f64::consts::TAU.ln(),
            log_outlier: if eps > 0.0 { (eps / model.outlier_range_in).ln() } else { f64::NEG_INFINITY },
            log_missing: (eps.max(1e-3) / model.outlier_range_in).ln(),
        };
        likelihood.recentre(xy);
        likelihood
    }

    /// Takes the variance terms and the gains again with the vehicle at
    /// `xy` (one evaluation). A height residual's gain `|d_z + grad h .
    /// d_xy|` is the slope under the tip where the beam really hit: taken
    /// at a position inches off the truth it is another spot's slope, and a
    /// beam whose gain there is small gets its residual divided by it (the
    /// posterior too narrow by orders of magnitude). The filters take the
    /// gains where their mass is: each refined grid's centre, and again at
    /// the posterior mean when that lies far from it.
    ///
    /// A height residual's gain is the incidence `D` of the beam ranged
    /// noise-free on the bilinear surface from `xy` (as in the Fisher
    /// information), not the slope under the measured tip: the tip lies
    /// inches along the beam from the hit at long range (sigma_R is 2 in at
    /// 200 in), where the slope is another one, and `1 / D^2` taken there
    /// overstates a beam's information wherever the tip lands on a shallower
    /// slope (Jensen: the mean NEES was 3.5 instead of 2 on fBm). A beam
    /// without such a hit keeps its tip's gain.
    pub(crate) fn recentre(&mut self, xy: [f64; 2]) {
        let view = self.criterion.frame();
        self.terms = view.as_ref().map_or_else(FrameTerms::default, |v| frame_terms(v, xy));
        self.gains.clear();
        if self.criterion.beam_residuals(xy, &mut self.buffer) {
            self.gains.extend(self.buffer.iter().map(|b| b.gain));
        }
        self.height_variances.clear();
        let Some(view) = view.filter(|v| v.residual == ResidualKind::Height) else { return };
        let position = Vector3::new(xy[0], xy[1], view.z_in);
        let measured = view.scan.rays().iter().zip(view.measured).filter(|(_, m)| m.is_some());
        for ((ray, m), gain) in measured.zip(self.gains.iter_mut()) {
            let world = Ray { origin: ray.origin + position, direction: ray.direction };
            let (range, hit) = match range_sensitivity(view.map, &world, view.scan.max_range_in()) {
                Some(s) => {
                    *gain = s.incidence;
                    (s.range_in, true)
                }
                None => (m.unwrap_or(0.0), false),
            };
            let b = BeamResidual { residual: None, range_in: range, gain: 1.0, slope: None };
            let extra = self.terms.map_model_in2 + self.model.noise.model_variance_in2;
            let range_var = self.terms.variance(&self.model.noise, &b) - extra;
            // E[F(t + e)^2], e ~ N(0, range_var), by three-point Gauss-Hermite:
            // the height residual of a tip moved along the beam by the noise,
            // on the bilinear surface itself (its slope changes and kinks over
            // the inches a long beam's tip moves).
            let spread = (3.0 * range_var).sqrt();
            let height = |t: f64| {
                let p = world.at(t);
                view.map.altitude_bilinear(p.x, p.y).map(|h| -p.z - h)
            };
            let second = if hit {
                match (height(range + spread), height(range - spread)) {
                    (Some(a), Some(b)) => Some((a * a + b * b) / 6.0),
                    _ => None,
                }
            } else {
                None
            };
            let linear = *gain * *gain * range_var;
            self.height_variances.push(second.map_or(linear, |v| v.max(linear)) + extra);
        }
    }

    /// The log-density of one residual of variance `v`.
    #[inline]
    fn log_density(&self, r: f64, v: f64) -> f64 {
        log_add(self.log_inlier - 0.5 * v.ln() - 0.5 * r * r / v, self.log_outlier)
    }

    /// The log-likelihood at `xy` (one criterion evaluation).
    pub(crate) fn log_likelihood(&mut self, xy: [f64; 2]) -> f64 {
        self.log_likelihood_on(self.criterion, xy)
    }

    /// The log-likelihood at `xy` with the heading `offset_deg` from the INS
    /// heading (the criterion rebuilt on the rotated scan, same variance
    /// terms and gains), and the evaluations made on the rebuilt criterion.
    pub(crate) fn log_likelihood_at(
        &mut self,
        xy: [f64; 2],
        heading: &HeadingFrame<'_>,
        offset_deg: f64,
    ) -> (f64, u64) {
        let criterion = self.criterion;
        at_heading(criterion, heading, offset_deg, |c| self.log_likelihood_on(c, xy)).unwrap_or((f64::NEG_INFINITY, 0))
    }

    /// The log-likelihood of the frame on `criterion` (this frame's, or it
    /// rebuilt on other beams) at `xy`.
    pub(crate) fn log_likelihood_on(&mut self, criterion: &dyn Criterion, xy: [f64; 2]) -> f64 {
        let mut buffer = std::mem::take(&mut self.buffer);
        let total = if criterion.beam_residuals(xy, &mut buffer) {
            buffer
                .iter()
                .zip(self.gains.iter().chain(std::iter::repeat(&1.0)))
                .enumerate()
                .map(|(i, (b, &g))| match b.residual {
                    Some(r) => {
                        // In range units: the data are ranges, so the density is
                        // the measured range's (the Jacobian of r = gain R cancels
                        // a position-dependent ln gain that would bias the fix).
                        let g = g.max(1e-3);
                        let v = match self.height_variances.get(i) {
                            Some(&v) => v,
                            None => self.terms.variance(&self.model.noise, &BeamResidual { gain: g, ..*b }),
                        };
                        self.log_density(r / g, v / (g * g))
                    }
                    None => self.log_missing,
                })
                .sum()
        } else {
            // A synthetic criterion: Gaussian in Phi.
            let v = self.model.noise.range.variance(0.0) + self.model.noise.model_variance_in2;
            -0.5 * criterion.value(xy).phi / v
        };
        self.buffer = buffer;
        total
    }
}

/// The checks of a filter's estimate: its noise model, p and threshold.
pub(crate) fn checks(model: &Likelihood, suspect_probability: f64, degenerate_std_in: f64) -> Checks {
    Checks { noise: model.noise, suspect_probability, degenerate_std_in }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_add_is_the_log_of_a_sum() {
        assert!((log_add(1f64.ln(), 3f64.ln()) - 4f64.ln()).abs() < 1e-15);
        assert_eq!(log_add(f64::NEG_INFINITY, 0.0), 0.0);
        assert_eq!(log_add(f64::NEG_INFINITY, f64::NEG_INFINITY), f64::NEG_INFINITY);
    }
}
