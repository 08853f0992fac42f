//! `thesis-newton`: Eqs. 3.18-3.21 exactly as printed.

use super::QuadraticFit;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, inverse2, positive, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`ThesisNewton`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThesisNewtonParams {
    /// Mask spacing `h`, inches (default 6: one terrain cell, the text's
    /// "3 x 3 terrain cell mask" with unit spacing in cells).
    pub spacing_in: f64,
    /// Fit-and-step rounds (default 1, as in the thesis).
    pub iterations: u32,
}

impl Default for ThesisNewtonParams {
    fn default() -> Self {
        ThesisNewtonParams { spacing_in: 6.0, iterations: 1 }
    }
}

impl EstimatorParams for ThesisNewtonParams {
    const NAME: &'static str = "thesis-newton";
    const DESCRIPTION: &'static str =
        "the thesis's gradient method as printed: quadratic fit k = B Phi on a 3x3 mask, H = [[k4, 2k5], [2k5, k6]], step +H^-1 grad (both wrong; see newton)";
    // Steps away from a minimum (tests/thesis.rs).
    const BOWL_TOLERANCE_IN: Option<f64> = None;
    type Estimator = ThesisNewton;

    fn check(&self) -> Result<ThesisNewton, ParamError> {
        positive(Self::NAME, "spacing_in", self.spacing_in)?;
        in_range(Self::NAME, "iterations", self.iterations, 1, 10_000)?;
        Ok(ThesisNewton { params: self.clone() })
    }
}

/// The "gradient descent method" exactly as printed (SPEC 9): Phi on a
/// 3 x 3 mask of spacing `h` around the position (Table 3), `k = B Phi`
/// (Eq. 3.22), gradient `(k2, k3)` (Eq. 3.18), Hessian
/// `H = [[k4, 2 k5], [2 k5, k6]]` (Eq. 3.19) and step
/// `(dx, dy) = H^-1 grad` (Eq. 3.20), in mask units, so `h (dx, dy)` inches
/// (Eq. 3.21). The Hessian of the fitted quadratic is `[[2k4, k5], [k5, 2k6]]`
/// and a Newton step is `-H^-1 grad`: on a bowl this steps *away* from the
/// minimum, by twice the offset. [`Newton`](super::Newton) is the corrected
/// method. A singular H ends the search with [`Status::SingularFit`] where it
/// stands; a mask point without data with [`Status::LeftMap`].
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisNewton {
    params: ThesisNewtonParams,
}

impl ThesisNewton {
    /// The validated parameters.
    pub fn params(&self) -> &ThesisNewtonParams {
        &self.params
    }

    /// The printed step in inches from a fit, `None` if H is singular.
    pub fn printed_step_in(fit: &QuadraticFit) -> Option<[f64; 2]> {
        let k = &fit.k;
        let h = inverse2([[k[3], 2.0 * k[4]], [2.0 * k[4], k[5]]])?;
        let (g0, g1) = (k[1], k[2]);
        Some([fit.spacing_in * (h[0][0] * g0 + h[0][1] * g1), fit.spacing_in * (h[1][0] * g0 + h[1][1] * g1)])
    }
}

impl Estimator for ThesisNewton {
    fn name(&self) -> &'static str {
        ThesisNewtonParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let h = self.params.spacing_in;
        let (mut search, mut phi) = Search::start(input, h)?;
        let mut position = input.start;
        let (mut rounds, mut status) = (0, Status::Converged);
        for _ in 0..self.params.iterations {
            let Some(fit) = QuadraticFit::around(|xy| search.phi(xy), position, phi, h) else {
                status = Status::LeftMap;
                break;
            };
            rounds += 1;
            let Some(step) = Self::printed_step_in(&fit) else {
                status = Status::SingularFit;
                break;
            };
            position = [position[0] + step[0], position[1] + step[1]];
            phi = search.phi(position);
            search.record(position, phi, h);
            if !phi.is_finite() {
                break;
            }
        }
        Ok(search.finish(position, phi, rounds, status, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_step_on_a_bowl_is_twice_the_offset_away() {
        let bowl = |p: [f64; 2]| (p[0] - 1.0).powi(2) + 2.0 * (p[1] + 2.0).powi(2);
        let c = [4.0, -3.0];
        let fit = QuadraticFit::around(bowl, c, bowl(c), 6.0).unwrap();
        let s = ThesisNewton::printed_step_in(&fit).unwrap();
        assert!((s[0] - 6.0).abs() < 1e-9 && (s[1] + 2.0).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn bad_params_are_rejected_by_name() {
        assert_eq!(
            ThesisNewtonParams { spacing_in: -6.0, ..Default::default() }.check().unwrap_err().param,
            "spacing_in"
        );
        assert_eq!(ThesisNewtonParams { iterations: 0, ..Default::default() }.check().unwrap_err().param, "iterations");
    }
}
