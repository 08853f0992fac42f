//! `nelder-mead`: argmin's Nelder-Mead simplex around the start.

use super::{run_solver, Frame, Objective, Problem};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput};
use crate::search::{in_range, positive, Search};
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};

/// Parameters of [`NelderMeadEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NelderMeadParams {
    /// Distance of the initial simplex's vertices from the start as a
    /// multiple of the input sigma (default 0.5).
    pub sigma_scale: f64,
    /// Most solver iterations (default 200).
    pub max_iters: u64,
    /// The search ends when the standard deviation of the vertices' costs
    /// (Phi divided by Phi at the start) drops below this (default 1e-10).
    pub sd_tolerance: f64,
}

impl Default for NelderMeadParams {
    fn default() -> Self {
        NelderMeadParams { sigma_scale: 0.5, max_iters: 200, sd_tolerance: 1e-10 }
    }
}

impl EstimatorParams for NelderMeadParams {
    const NAME: &'static str = "nelder-mead";
    const DESCRIPTION: &'static str =
        "argmin's Nelder-Mead: a triangle of radius sigma_scale sigma centred on the start, until the vertices' relative Phi spread is below sd_tolerance";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.01);
    type Estimator = NelderMeadEstimator;

    fn check(&self) -> Result<NelderMeadEstimator, ParamError> {
        positive(Self::NAME, "sigma_scale", self.sigma_scale)?;
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 1_000_000)?;
        positive(Self::NAME, "sd_tolerance", self.sd_tolerance)?;
        Ok(NelderMeadEstimator { params: self.clone() })
    }
}

/// Nelder-Mead on Phi (argmin's `NelderMead`, default reflection,
/// expansion, contraction and shrink factors). The initial simplex is an
/// equilateral triangle centred on the start, vertices at distance
/// `sigma_scale * sigma` (at 90, 210 and 330 degrees), so the start itself
/// costs only the one evaluation every search makes. No derivatives: it
/// works on the piecewise-constant range criterion too, though a small
/// simplex can settle on a plateau.
///
/// The estimate is the best point evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadEstimator {
    params: NelderMeadParams,
}

impl NelderMeadEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &NelderMeadParams {
        &self.params
    }
}

impl Estimator for NelderMeadEstimator {
    fn name(&self) -> &'static str {
        NelderMeadParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::inches(phi0);
        let r = p.sigma_scale * input.sigma_in;
        let simplex = [90.0f64, 210.0, 330.0]
            .iter()
            .map(|a| {
                let (s, c) = a.to_radians().sin_cos();
                vec![input.start[0] + r * c, input.start[1] + r * s]
            })
            .collect();
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(p.sd_tolerance)
            .map_err(|e| EstimatorError::Solver(e.to_string()))?;
        // Phi at `[x, y]` in inches.
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        Ok(run_solver(search, Problem { objective: &objective, extra: () }, solver, p.max_iters, |s| s))
    }
}
