//! `lbfgs`: argmin's L-BFGS with a More-Thuente or Hager-Zhang line search.

use super::{central_differences, run_solver, Extra, Frame, Objective, Problem};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput};
use crate::search::{in_range, non_negative, positive, Search};
use argmin::core::{Error, Gradient, IterState, Solver};
use argmin::solver::linesearch::{HagerZhangLineSearch, MoreThuenteLineSearch};
use argmin::solver::quasinewton::LBFGS;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// The line search inside [`LbfgsEstimator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LineSearchKind {
    /// More and Thuente's strong-Wolfe search (the default).
    #[default]
    MoreThuente,
    /// Hager and Zhang's approximate-Wolfe search.
    HagerZhang,
}

/// Parameters of [`LbfgsEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LbfgsParams {
    /// Correction pairs kept (default 5).
    pub memory: usize,
    /// Most solver iterations (default 50).
    pub max_iters: u64,
    /// The search ends when the gradient of the relative cost (Phi over Phi
    /// at the start, per input sigma) is shorter than this (default 1e-8).
    pub tolerance_grad: f64,
    /// The search ends when the relative cost changes by less than this in
    /// one iteration (default 1e-12).
    pub tolerance_cost: f64,
    /// Step of the central differences, inches, where the criterion has no
    /// analytic gradient (default 1: the range criterion is piecewise
    /// constant, so a small step sees only jumps).
    pub h_in: f64,
    /// `more-thuente` (default) or `hager-zhang`.
    pub line_search: LineSearchKind,
    /// More-Thuente's relative width of the bracketing interval at which a
    /// line search stops (default 1e-3; argmin's own 1e-10 spends about
    /// twice the evaluations on the piecewise-constant range criterion for
    /// the same result).
    pub width_tolerance: f64,
}

impl Default for LbfgsParams {
    fn default() -> Self {
        LbfgsParams {
            memory: 5,
            max_iters: 50,
            tolerance_grad: 1e-8,
            tolerance_cost: 1e-12,
            h_in: 1.0,
            line_search: LineSearchKind::MoreThuente,
            width_tolerance: 1e-3,
        }
    }
}

impl EstimatorParams for LbfgsParams {
    const NAME: &'static str = "lbfgs";
    const DESCRIPTION: &'static str =
        "argmin's L-BFGS with a More-Thuente (or Hager-Zhang) line search; analytic gradient where the criterion has one (height), central differences of step h_in otherwise (range)";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1e-3);
    type Estimator = LbfgsEstimator;

    fn check(&self) -> Result<LbfgsEstimator, ParamError> {
        in_range(Self::NAME, "memory", self.memory, 1, 100)?;
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 1_000_000)?;
        non_negative(Self::NAME, "tolerance_grad", self.tolerance_grad)?;
        non_negative(Self::NAME, "tolerance_cost", self.tolerance_cost)?;
        positive(Self::NAME, "h_in", self.h_in)?;
        non_negative(Self::NAME, "width_tolerance", self.width_tolerance)?;
        Ok(LbfgsEstimator { params: self.clone() })
    }
}

/// L-BFGS on Phi (argmin's `LBFGS`). The solver works in input sigmas from
/// the start on Phi divided by Phi at the start, so that its tolerances and
/// first step do not depend on the terrain's scale.
///
/// The gradient is the criterion's analytic one when it has one (the height
/// criterion: one evaluation each); otherwise central differences of step
/// `h_in` (four evaluations each). Finding out costs one call of
/// [`Criterion::gradient`](crate::Criterion::gradient) at the start, whose
/// result is used (an evaluation only where it returns a gradient).
///
/// The estimate is the best point evaluated (difference points included). A
/// line-search failure (common on the piecewise-constant range criterion)
/// ends the search there with [`Status::Failed`](crate::Status::Failed).
#[derive(Debug, Clone, PartialEq)]
pub struct LbfgsEstimator {
    params: LbfgsParams,
}

impl LbfgsEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &LbfgsParams {
        &self.params
    }
}

/// The L-BFGS [`Problem`]'s extra (sigma units, relative cost): where the
/// gradient comes from.
pub(crate) struct Gradients {
    /// The analytic gradient at the start, until the solver asks for it.
    pub(crate) start_gradient: Cell<Option<[f64; 2]>>,
    pub(crate) analytic: bool,
    pub(crate) h_in: f64,
}

impl Extra for Gradients {}

impl Problem<'_, '_, Gradients> {
    /// dPhi/dxy at world `xy`: analytic, or central differences (one-sided
    /// where one side has no data, zero where neither has).
    fn phi_gradient(&self, xy: [f64; 2]) -> [f64; 2] {
        let (o, g) = (self.objective, &self.extra);
        if g.analytic {
            if xy == o.frame().origin {
                if let Some(g) = g.start_gradient.take() {
                    return g;
                }
            }
            return o.criterion().gradient(xy).unwrap_or([0.0, 0.0]);
        }
        central_differences(xy, g.h_in, |xy| {
            let phi = o.phi(xy);
            (phi, phi.is_finite())
        })
    }
}

impl Gradient for Problem<'_, '_, Gradients> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, u: &Vec<f64>) -> Result<Vec<f64>, Error> {
        let frame = self.objective.frame();
        let g = self.phi_gradient(frame.xy([u[0], u[1]]));
        // d(Phi / scale)/du = dPhi/dxy * unit / scale.
        let k = frame.unit / frame.scale;
        Ok(vec![g[0] * k, g[1] * k])
    }
}

type LbfgsState = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;

impl LbfgsEstimator {
    /// Runs L-BFGS with line search `ls` from the start.
    fn run<L>(&self, search: Search<'_>, problem: Problem<'_, '_, Gradients>, ls: L) -> Result<Estimate, EstimatorError>
    where
        for<'o, 'a> LBFGS<L, Vec<f64>, Vec<f64>, f64>: Solver<Problem<'o, 'a, Gradients>, LbfgsState>,
    {
        let p = &self.params;
        let solver = LBFGS::new(ls, p.memory)
            .with_tolerance_grad(p.tolerance_grad)
            .and_then(|s| s.with_tolerance_cost(p.tolerance_cost))
            .map_err(|e| EstimatorError::Solver(e.to_string()))?;
        Ok(run_solver(search, problem, solver, p.max_iters, |s| s.param(vec![0.0, 0.0])))
    }
}

impl Estimator for LbfgsEstimator {
    fn name(&self) -> &'static str {
        LbfgsParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::sigmas(input.start, input.sigma_in, phi0);
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        let start_gradient = input.criterion.gradient(input.start);
        let gradients = Gradients {
            start_gradient: Cell::new(start_gradient),
            analytic: start_gradient.is_some(),
            h_in: self.params.h_in,
        };
        let problem = Problem { objective: &objective, extra: gradients };
        match self.params.line_search {
            LineSearchKind::MoreThuente => {
                let ls =
                    MoreThuenteLineSearch::new().with_width_tolerance(self.params.width_tolerance).unwrap_or_default();
                self.run(search, problem, ls)
            }
            LineSearchKind::HagerZhang => self.run(search, problem, HagerZhangLineSearch::new()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_search_reads_as_kebab_case() {
        let p: LbfgsParams = toml::from_str("line_search = \"hager-zhang\"").unwrap();
        assert_eq!(p.line_search, LineSearchKind::HagerZhang);
    }
}
