//! `gradient-descent`: argmin's steepest descent with a More-Thuente line
//! search.

use super::lbfgs::Gradients;
use super::{run_solver, Frame, Objective, Problem};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput};
use crate::search::{in_range, non_negative, positive, Search};
use argmin::core::{
    Error, IterState, Problem as ArgminProblem, Solver, State, TerminationReason, TerminationStatus, KV,
};
use argmin::solver::gradientdescent::SteepestDescent;
use argmin::solver::linesearch::MoreThuenteLineSearch;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// Parameters of [`GradientDescentEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GradientDescentParams {
    /// Most solver iterations (default 100).
    pub max_iters: u64,
    /// The search ends when the relative cost (Phi over Phi at the start)
    /// changes by less than this times `1 + cost` in one iteration (default
    /// 1e-12).
    pub tolerance_cost: f64,
    /// Step of the central differences, inches, where the criterion has no
    /// analytic gradient (default 1: the range criterion is piecewise
    /// constant, so a small step sees only jumps).
    pub h_in: f64,
    /// More-Thuente's relative width of the bracketing interval at which a
    /// line search stops (default 1e-3, as for `lbfgs`).
    pub width_tolerance: f64,
}

impl Default for GradientDescentParams {
    fn default() -> Self {
        GradientDescentParams { max_iters: 100, tolerance_cost: 1e-12, h_in: 1.0, width_tolerance: 1e-3 }
    }
}

impl EstimatorParams for GradientDescentParams {
    const NAME: &'static str = "gradient-descent";
    const DESCRIPTION: &'static str =
        "argmin's steepest descent with a More-Thuente line search; analytic gradient where the criterion has one (height), central differences of step h_in otherwise (range)";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.01);
    const IN_ALL: bool = false;
    type Estimator = GradientDescentEstimator;

    fn check(&self) -> Result<GradientDescentEstimator, ParamError> {
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 1_000_000)?;
        non_negative(Self::NAME, "tolerance_cost", self.tolerance_cost)?;
        positive(Self::NAME, "h_in", self.h_in)?;
        non_negative(Self::NAME, "width_tolerance", self.width_tolerance)?;
        Ok(GradientDescentEstimator { params: self.clone() })
    }
}

/// Plain gradient descent on Phi (argmin's `SteepestDescent`, each step a
/// More-Thuente line search along the negative gradient). As for `lbfgs`,
/// the solver works in input sigmas from the start on Phi divided by Phi at
/// the start, and the gradient is the criterion's analytic one where it has
/// one (height: one evaluation each), central differences of step `h_in`
/// otherwise (range: four evaluations each). argmin's steepest descent has
/// no stopping rule of its own: the search ends when an iteration changes
/// the relative cost by less than `tolerance_cost (1 + cost)`
/// ([`Status::Converged`](crate::Status::Converged)), at `max_iters`, or
/// when a line search fails (common on the piecewise-constant range
/// criterion, and at an exact minimum: [`Status::Failed`](crate::Status::Failed)).
///
/// The estimate is the best point evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct GradientDescentEstimator {
    params: GradientDescentParams,
}

impl GradientDescentEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &GradientDescentParams {
        &self.params
    }
}

/// A solver that also stops when an iteration changes the cost by less than
/// `tolerance (1 + |cost|)`.
struct UntilStill<S> {
    inner: S,
    tolerance: f64,
}

type GdState = IterState<Vec<f64>, Vec<f64>, (), (), (), f64>;

impl<O, S: Solver<O, GdState>> Solver<O, GdState> for UntilStill<S> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(&mut self, problem: &mut ArgminProblem<O>, state: GdState) -> Result<(GdState, Option<KV>), Error> {
        self.inner.init(problem, state)
    }

    fn next_iter(&mut self, problem: &mut ArgminProblem<O>, state: GdState) -> Result<(GdState, Option<KV>), Error> {
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &GdState) -> TerminationStatus {
        let (cost, prev) = (state.get_cost(), state.get_prev_cost());
        if state.get_iter() > 0 && (prev - cost).abs() <= self.tolerance * (1.0 + cost.abs()) {
            return TerminationStatus::Terminated(TerminationReason::SolverConverged);
        }
        self.inner.terminate(state)
    }
}

impl Estimator for GradientDescentEstimator {
    fn name(&self) -> &'static str {
        GradientDescentParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::sigmas(input.start, input.sigma_in, phi0);
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        let start_gradient = input.criterion.gradient(input.start);
        let gradients =
            Gradients { start_gradient: Cell::new(start_gradient), analytic: start_gradient.is_some(), h_in: p.h_in };
        let problem = Problem { objective: &objective, extra: gradients };
        let ls = MoreThuenteLineSearch::new().with_width_tolerance(p.width_tolerance).unwrap_or_default();
        let solver = UntilStill { inner: SteepestDescent::new(ls), tolerance: p.tolerance_cost };
        Ok(run_solver(search, problem, solver, p.max_iters, |s| s.param(vec![0.0, 0.0])))
    }
}
