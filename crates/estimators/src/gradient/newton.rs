//! `newton`: the gradient method with the Hessian and step corrected.

use super::QuadraticFit;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, inverse2, positive, positive_definite, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`Newton`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonParams {
    /// First mask spacing as a multiple of the input sigma (default 0.5).
    pub spacing_scale: f64,
    /// Smallest mask spacing, inches (default 0.25).
    pub min_spacing_in: f64,
    /// Factor applied to the spacing after each round (default 0.5).
    pub shrink: f64,
    /// Longest step as a multiple of the input sigma (default 1).
    pub max_step_scale: f64,
    /// Most fit-and-step rounds (default 20).
    pub max_iterations: u32,
    /// A step shorter than this, inches, ends the search (default 1e-3).
    pub tolerance_in: f64,
}

impl Default for NewtonParams {
    fn default() -> Self {
        NewtonParams {
            spacing_scale: 0.5,
            min_spacing_in: 0.25,
            shrink: 0.5,
            max_step_scale: 1.0,
            max_iterations: 20,
            tolerance_in: 1e-3,
        }
    }
}

impl EstimatorParams for NewtonParams {
    const NAME: &'static str = "newton";
    const DESCRIPTION: &'static str =
        "the gradient method corrected: H = [[2k4, k5], [k5, 2k6]], step -H^-1 grad, iterated with a shrinking mask, a step limit, and a descent fallback where the fit is not convex";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1e-3);
    type Estimator = Newton;

    fn check(&self) -> Result<Newton, ParamError> {
        positive(Self::NAME, "spacing_scale", self.spacing_scale)?;
        positive(Self::NAME, "min_spacing_in", self.min_spacing_in)?;
        if !(self.shrink > 0.0 && self.shrink <= 1.0) {
            return Err(ParamError::new(Self::NAME, "shrink", format!("must be in (0, 1], got {}", self.shrink)));
        }
        positive(Self::NAME, "max_step_scale", self.max_step_scale)?;
        in_range(Self::NAME, "max_iterations", self.max_iterations, 1, 1_000_000)?;
        positive(Self::NAME, "tolerance_in", self.tolerance_in)?;
        Ok(Newton { params: self.clone() })
    }
}

/// The gradient method of Eqs. 3.11-3.24 with what the printed version gets
/// wrong corrected (SPEC 9): the fitted quadratic's Hessian is
/// `[[2 k4, k5], [k5, 2 k6]]` (not `[[k4, 2 k5], [2 k5, k6]]`) and the Newton
/// step is `-H^-1 grad` (not `+H^-1 grad`). Also added:
///
/// - iteration: fit, step, refit around the new point, up to `max_iterations`;
/// - the mask spacing starts at `spacing_scale * sigma` and is multiplied by
///   `shrink` after every round, down to `min_spacing_in`;
/// - a step is clipped to `max_step_scale * sigma` and accepted only if Phi
///   decreases; a rejected step only shrinks the mask, and a rejection at the
///   smallest spacing ends the search ([`Status::Converged`]: no fit at the
///   finest mask improves on the centre);
/// - where the fit is not positive definite (flat, saddle or ridge: typical of
///   the piecewise-constant range criterion) the step falls back to one mask
///   spacing down the fitted gradient; with a zero fitted gradient as well the
///   search stops with [`Status::SingularFit`];
/// - a step shorter than `tolerance_in` ends the search ([`Status::Converged`]).
///
/// When the last fit is centred on the estimate and convex, the estimate's
/// covariance is `2 s^2 H^-1` with `s^2 = Phi / beams` (the Gauss-Newton
/// approximation `H ~ 2 J^T J`).
#[derive(Debug, Clone, PartialEq)]
pub struct Newton {
    params: NewtonParams,
}

impl Newton {
    /// The validated parameters.
    pub fn params(&self) -> &NewtonParams {
        &self.params
    }

    /// The corrected Newton step in inches from a fit, `None` where the
    /// fitted Hessian is not positive definite.
    pub fn newton_step_in(fit: &QuadraticFit) -> Option<[f64; 2]> {
        let h = fit.hessian_in();
        if !positive_definite(h) {
            return None;
        }
        let inv = inverse2(h)?;
        let g = fit.gradient_in();
        Some([-(inv[0][0] * g[0] + inv[0][1] * g[1]), -(inv[1][0] * g[0] + inv[1][1] * g[1])])
    }
}

impl Estimator for Newton {
    fn name(&self) -> &'static str {
        NewtonParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let max_step = p.max_step_scale * input.sigma_in;
        let mut h = (p.spacing_scale * input.sigma_in).max(p.min_spacing_in);
        let (mut search, mut phi) = Search::start(input, h)?;
        let mut x = input.start;
        let mut rounds = 0;
        let mut centred_fit: Option<QuadraticFit> = None;
        let status = loop {
            if rounds == p.max_iterations {
                break Status::IterationLimit;
            }
            rounds += 1;
            let Some(fit) = QuadraticFit::around(|xy| search.phi(xy), x, phi, h) else {
                break Status::LeftMap;
            };
            centred_fit = Some(fit);
            let mut step = match Self::newton_step_in(&fit) {
                Some(s) => s,
                None => {
                    let g = fit.gradient_in();
                    let norm = g[0].hypot(g[1]);
                    if norm == 0.0 || !norm.is_finite() {
                        break Status::SingularFit;
                    }
                    [-g[0] / norm * h, -g[1] / norm * h]
                }
            };
            let length = step[0].hypot(step[1]);
            if length > max_step {
                step = [step[0] * max_step / length, step[1] * max_step / length];
            }
            if length < p.tolerance_in {
                break Status::Converged;
            }
            let candidate = [x[0] + step[0], x[1] + step[1]];
            let candidate_phi = search.phi(candidate);
            let at_finest = h <= p.min_spacing_in;
            if candidate_phi < phi {
                (x, phi) = (candidate, candidate_phi);
                search.record(x, phi, h);
                centred_fit = None;
            } else if at_finest {
                break Status::Converged;
            }
            h = (h * p.shrink).max(p.min_spacing_in);
        };
        let covariance = centred_fit.and_then(|fit| {
            let inv = inverse2(fit.hessian_in()).filter(|_| positive_definite(fit.hessian_in()))?;
            let beams = search.criterion().value(x).beams.max(1) as f64;
            let s2 = 2.0 * phi / beams;
            Some([[s2 * inv[0][0], s2 * inv[0][1]], [s2 * inv[1][0], s2 * inv[1][1]]])
        });
        Ok(search.finish(x, phi, u64::from(rounds), status, covariance))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corrected_step_on_a_bowl_lands_on_the_minimum() {
        let bowl = |p: [f64; 2]| (p[0] - 1.0).powi(2) + 2.0 * (p[1] + 2.0).powi(2) + 0.5 * (p[0] - 1.0) * (p[1] + 2.0);
        let c = [4.0, -3.0];
        let fit = QuadraticFit::around(bowl, c, bowl(c), 6.0).unwrap();
        let s = Newton::newton_step_in(&fit).unwrap();
        assert!((c[0] + s[0] - 1.0).abs() < 1e-9 && (c[1] + s[1] + 2.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn a_saddle_has_no_newton_step() {
        let saddle = |p: [f64; 2]| p[0] * p[0] - p[1] * p[1];
        let fit = QuadraticFit::around(saddle, [0.5, 0.5], 0.0, 1.0).unwrap();
        assert_eq!(Newton::newton_step_in(&fit), None);
    }

    #[test]
    fn bad_params_are_rejected_by_name() {
        let bad = |p: NewtonParams| p.check().unwrap_err().param;
        assert_eq!(bad(NewtonParams { shrink: 1.5, ..Default::default() }), "shrink");
        assert_eq!(bad(NewtonParams { max_iterations: 0, ..Default::default() }), "max_iterations");
        assert_eq!(bad(NewtonParams { spacing_scale: -0.5, ..Default::default() }), "spacing_scale");
    }
}
