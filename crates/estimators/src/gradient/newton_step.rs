//! The corrected gradient step without `newton`'s safeguards, so that an
//! experiment can tell the formula from what is added around it:
//!
//! - `newton-step`: one fit and one corrected step, as the thesis took one
//!   printed step (the formula alone);
//! - `newton-iterated`: the corrected step iterated on `newton`'s shrinking
//!   mask with its step limit, but without the positive-definiteness check
//!   and its descent fallback, and (unless `accept_only_if_lower`) taking
//!   every step whether Phi decreases or not.
//!
//! Neither is in `estimators = "all"`.

use super::QuadraticFit;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, inverse2, positive, Search};
use serde::{Deserialize, Serialize};

/// The corrected step `-H^-1 grad` of a fit with `H = [[2k4, k5], [k5, 2k6]]`,
/// in inches, whatever the curvature (`None` only where H is singular).
pub fn corrected_step_in(fit: &QuadraticFit) -> Option<[f64; 2]> {
    let inv = inverse2(fit.hessian_in())?;
    let g = fit.gradient_in();
    Some([-(inv[0][0] * g[0] + inv[0][1] * g[1]), -(inv[1][0] * g[0] + inv[1][1] * g[1])])
}

/// Parameters of [`NewtonStep`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonStepParams {
    /// Mask spacing `h`, inches (default 6, as `thesis-newton`).
    pub spacing_in: f64,
}

impl Default for NewtonStepParams {
    fn default() -> Self {
        NewtonStepParams { spacing_in: 6.0 }
    }
}

impl EstimatorParams for NewtonStepParams {
    const NAME: &'static str = "newton-step";
    const DESCRIPTION: &'static str =
        "one corrected gradient step (H = [[2k4, k5], [k5, 2k6]], step -H^-1 grad) on a 3x3 mask of spacing h, with none of newton's safeguards: thesis-newton with the formula fixed";
    const IN_ALL: bool = false;
    // One step of an exact quadratic fit lands on a bowl's minimum.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1e-3);
    type Estimator = NewtonStep;

    fn check(&self) -> Result<NewtonStep, ParamError> {
        positive(Self::NAME, "spacing_in", self.spacing_in)?;
        Ok(NewtonStep { params: self.clone() })
    }
}

/// One corrected step: fit `k = B Phi` on the mask around the start and
/// move by `-H^-1 grad`, with no check of the curvature, no step limit and
/// no test that Phi decreases (see the module docs). A singular H ends the
/// search where it stands ([`Status::SingularFit`]); a mask point without
/// data with [`Status::LeftMap`].
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonStep {
    params: NewtonStepParams,
}

impl Estimator for NewtonStep {
    fn name(&self) -> &'static str {
        NewtonStepParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let h = self.params.spacing_in;
        let (mut search, mut phi) = Search::start(input, h)?;
        let mut position = input.start;
        let Some(fit) = QuadraticFit::around(|xy| search.phi(xy), position, phi, h) else {
            return Ok(search.finish(position, phi, 0, Status::LeftMap, None));
        };
        let Some(step) = corrected_step_in(&fit) else {
            return Ok(search.finish(position, phi, 1, Status::SingularFit, None));
        };
        position = [position[0] + step[0], position[1] + step[1]];
        phi = search.phi(position);
        search.record(position, phi, h);
        Ok(search.finish(position, phi, 1, Status::Converged, None))
    }
}

/// Parameters of [`NewtonIterated`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonIteratedParams {
    /// First mask spacing as a multiple of the input sigma (default 0.5, as `newton`).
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
    /// Take a step only if Phi decreases (default false: every step is taken).
    pub accept_only_if_lower: bool,
}

impl Default for NewtonIteratedParams {
    fn default() -> Self {
        NewtonIteratedParams {
            spacing_scale: 0.5,
            min_spacing_in: 0.25,
            shrink: 0.5,
            max_step_scale: 1.0,
            max_iterations: 20,
            tolerance_in: 1e-3,
            accept_only_if_lower: false,
        }
    }
}

impl EstimatorParams for NewtonIteratedParams {
    const NAME: &'static str = "newton-iterated";
    const DESCRIPTION: &'static str =
        "the corrected gradient step iterated on newton's shrinking mask with its step limit, without the positive-definiteness check and descent fallback (and, unless accept_only_if_lower, taking every step)";
    const IN_ALL: bool = false;
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1e-3);
    type Estimator = NewtonIterated;

    fn check(&self) -> Result<NewtonIterated, ParamError> {
        positive(Self::NAME, "spacing_scale", self.spacing_scale)?;
        positive(Self::NAME, "min_spacing_in", self.min_spacing_in)?;
        if !(self.shrink > 0.0 && self.shrink <= 1.0) {
            return Err(ParamError::new(Self::NAME, "shrink", format!("must be in (0, 1], got {}", self.shrink)));
        }
        positive(Self::NAME, "max_step_scale", self.max_step_scale)?;
        in_range(Self::NAME, "max_iterations", self.max_iterations, 1, 1_000_000)?;
        positive(Self::NAME, "tolerance_in", self.tolerance_in)?;
        Ok(NewtonIterated { params: self.clone() })
    }
}

/// `newton` without its curvature safeguard: each round fits the mask
/// around the current point, takes the corrected step (clipped to
/// `max_step_scale * sigma`) whatever the fit's curvature, and shrinks the
/// mask; a step shorter than `tolerance_in` ends the search
/// ([`Status::Converged`]), a singular fit with [`Status::SingularFit`], a
/// mask point without data with [`Status::LeftMap`], the last round with
/// [`Status::IterationLimit`]. With `accept_only_if_lower` a step that does
/// not lower Phi is not taken (the mask still shrinks), and a rejection at
/// the smallest spacing ends the search, as in `newton`.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonIterated {
    params: NewtonIteratedParams,
}

impl Estimator for NewtonIterated {
    fn name(&self) -> &'static str {
        NewtonIteratedParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let max_step = p.max_step_scale * input.sigma_in;
        let mut h = (p.spacing_scale * input.sigma_in).max(p.min_spacing_in);
        let (mut search, mut phi) = Search::start(input, h)?;
        let mut x = input.start;
        let mut rounds = 0;
        let status = loop {
            if rounds == p.max_iterations {
                break Status::IterationLimit;
            }
            rounds += 1;
            let Some(fit) = QuadraticFit::around(|xy| search.phi(xy), x, phi, h) else {
                break Status::LeftMap;
            };
            let Some(mut step) = corrected_step_in(&fit) else {
                break Status::SingularFit;
            };
            let length = step[0].hypot(step[1]);
            if !length.is_finite() {
                break Status::SingularFit;
            }
            if length > max_step {
                step = [step[0] * max_step / length, step[1] * max_step / length];
            }
            if length < p.tolerance_in {
                break Status::Converged;
            }
            let candidate = [x[0] + step[0], x[1] + step[1]];
            let candidate_phi = search.phi(candidate);
            if !p.accept_only_if_lower || candidate_phi < phi {
                (x, phi) = (candidate, candidate_phi);
                search.record(x, phi, h);
                if !phi.is_finite() {
                    break Status::LeftMap;
                }
            } else if h <= p.min_spacing_in {
                break Status::Converged;
            }
            h = (h * p.shrink).max(p.min_spacing_in);
        };
        Ok(search.finish(x, phi, u64::from(rounds), status, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_corrected_step_ignores_the_curvature() {
        // A saddle: newton refuses the Newton step here, the corrected step takes it.
        let saddle = |p: [f64; 2]| (p[0] - 1.0).powi(2) - (p[1] - 2.0).powi(2);
        let fit = QuadraticFit::around(saddle, [0.0, 0.0], saddle([0.0, 0.0]), 1.0).unwrap();
        let s = corrected_step_in(&fit).unwrap();
        assert!((s[0] - 1.0).abs() < 1e-9 && (s[1] - 2.0).abs() < 1e-9, "{s:?}");
        assert_eq!(super::super::Newton::newton_step_in(&fit), None);
    }

    #[test]
    fn bad_params_are_rejected_by_name() {
        assert_eq!(NewtonStepParams { spacing_in: 0.0 }.check().unwrap_err().param, "spacing_in");
        let bad = |p: NewtonIteratedParams| p.check().unwrap_err().param;
        assert_eq!(bad(NewtonIteratedParams { shrink: 0.0, ..Default::default() }), "shrink");
        assert_eq!(bad(NewtonIteratedParams { max_iterations: 0, ..Default::default() }), "max_iterations");
    }
}
