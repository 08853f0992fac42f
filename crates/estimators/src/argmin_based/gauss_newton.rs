//! `gauss-newton`: argmin's Gauss-Newton with a More-Thuente line search on
//! the criterion's residual vector.

use super::{central_differences, run_solver, Extra, Frame, Objective, Problem, OFF_MAP_COST};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput};
use crate::search::{in_range, non_negative, positive, Search};
use argmin::core::{Error, Jacobian, Operator};
use argmin::solver::gaussnewton::GaussNewtonLS;
use argmin::solver::linesearch::MoreThuenteLineSearch;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Parameters of [`GaussNewtonEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaussNewtonParams {
    /// Most solver iterations (default 20).
    pub max_iters: u64,
    /// The search ends when `sqrt(Phi / Phi_start)` changes by less than
    /// this in one iteration (default 1e-10).
    pub tolerance: f64,
    /// Step of the central differences of the Jacobian, inches (default 1:
    /// the range criterion is piecewise constant).
    pub h_in: f64,
    /// The search stays in a box of +-`window_scale` input sigmas around the
    /// start: a point outside is evaluated at its projection on the box
    /// (default 3).
    pub window_scale: f64,
    /// More-Thuente's relative width of the bracketing interval at which a
    /// line search stops (default 1e-3, as for `lbfgs`).
    pub width_tolerance: f64,
}

impl Default for GaussNewtonParams {
    fn default() -> Self {
        GaussNewtonParams { max_iters: 20, tolerance: 1e-10, h_in: 1.0, window_scale: 3.0, width_tolerance: 1e-3 }
    }
}

impl EstimatorParams for GaussNewtonParams {
    const NAME: &'static str = "gauss-newton";
    const DESCRIPTION: &'static str =
        "argmin's Gauss-Newton with a More-Thuente line search on the residual vector, Jacobian by central differences of step h_in, kept in a +-window_scale sigma box";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1e-3);
    type Estimator = GaussNewtonEstimator;

    fn check(&self) -> Result<GaussNewtonEstimator, ParamError> {
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 1_000_000)?;
        non_negative(Self::NAME, "tolerance", self.tolerance)?;
        positive(Self::NAME, "h_in", self.h_in)?;
        positive(Self::NAME, "window_scale", self.window_scale)?;
        non_negative(Self::NAME, "width_tolerance", self.width_tolerance)?;
        Ok(GaussNewtonEstimator { params: self.clone() })
    }
}

/// Gauss-Newton (argmin's `GaussNewtonLS` with `MoreThuenteLineSearch`) on
/// [`Criterion::residuals`](crate::Criterion::residuals), whose squares sum to Phi. The solver works in
/// input sigmas from the start with residuals divided by `sqrt(Phi_start)`.
///
/// - The Jacobian is central differences of step `h_in` (4 residual
///   evaluations; one-sided where one side has no data).
/// - A point outside the `window_scale` box is evaluated at its projection,
///   which bounds every step.
/// - Where no beam is usable the residuals are a large constant
///   (`sum = 2 OFF_MAP_COST`), so that "no data" never looks like Phi = 0.
/// - A singular `J^T J` (a flat plateau of the range criterion) ends the
///   search with [`Status::SingularFit`](crate::Status::SingularFit).
///
/// The estimate is the best point evaluated. Each iteration costs about 5
/// evaluations plus 6 per line-search trial (cost and gradient `J^T r`).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussNewtonEstimator {
    params: GaussNewtonParams,
}

impl GaussNewtonEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &GaussNewtonParams {
        &self.params
    }
}

/// The Gauss-Newton [`Problem`]'s extra: scaled residuals at solver
/// coordinates in sigmas, in a box (the solver uses the `Operator` and
/// `Jacobian` below, never the `Vec` cost every `Problem` has).
struct Residuals {
    window: f64,
    h_in: f64,
}

impl Extra for Residuals {
    /// The solver's cost is |r| = sqrt(Phi / scale).
    fn phi_of_cost(frame: &Frame, cost: f64) -> f64 {
        frame.phi(cost * cost)
    }

    fn window(&self) -> Option<f64> {
        Some(self.window)
    }
}

impl Problem<'_, '_, Residuals> {
    /// The world position a solver point is evaluated at: its projection on the box.
    fn world(&self, u: &DVector<f64>) -> [f64; 2] {
        let w = self.extra.window;
        self.objective.frame().xy([u[0].clamp(-w, w), u[1].clamp(-w, w)])
    }

    /// Residuals at world `xy` (unscaled) and Phi, infinite without data.
    fn residuals(&self, xy: [f64; 2]) -> (Vec<f64>, f64) {
        let criterion = self.objective.criterion();
        let r = criterion.residuals(xy);
        let mut phi: f64 = r.iter().map(|r| r * r).sum();
        // All-zero residuals are either a perfect fit or no data: ask.
        #[allow(clippy::float_cmp)]
        if phi == 0.0 && !criterion.value(xy).phi.is_finite() {
            phi = f64::INFINITY;
        }
        self.objective.offer(xy, phi);
        (r, phi)
    }

    /// The solver's residual vector at world `xy`, and whether there was data.
    fn scaled(&self, xy: [f64; 2]) -> (DVector<f64>, bool) {
        let (r, phi) = self.residuals(xy);
        let n = r.len().max(1);
        if phi.is_finite() {
            let k = self.objective.frame().scale.sqrt().recip();
            (DVector::from_iterator(n, r.into_iter().map(|r| r * k).chain(std::iter::repeat(0.0)).take(n)), true)
        } else {
            (DVector::from_element(n, (2.0 * OFF_MAP_COST / n as f64).sqrt()), false)
        }
    }
}

impl Operator for Problem<'_, '_, Residuals> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;

    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, Error> {
        Ok(self.scaled(self.world(u)).0)
    }
}

impl Jacobian for Problem<'_, '_, Residuals> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;

    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        let columns = central_differences(self.world(u), self.extra.h_in, |xy| self.scaled(xy));
        // d/du = unit * d/dxy.
        let unit = self.objective.frame().unit;
        Ok(DMatrix::from_columns(&columns.map(|c| c * unit)))
    }
}

impl Estimator for GaussNewtonEstimator {
    fn name(&self) -> &'static str {
        GaussNewtonParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::sigmas(input.start, input.sigma_in, phi0);
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        let problem = Problem { objective: &objective, extra: Residuals { window: p.window_scale, h_in: p.h_in } };
        let line_search = MoreThuenteLineSearch::new().with_width_tolerance(p.width_tolerance).unwrap_or_default();
        let solver = GaussNewtonLS::new(line_search).with_tolerance(p.tolerance);
        let solver = solver.map_err(|e| EstimatorError::Solver(e.to_string()))?;
        Ok(run_solver(search, problem, solver, p.max_iters, |s| s.param(DVector::zeros(2))))
    }
}
