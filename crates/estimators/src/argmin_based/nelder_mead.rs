//! `nelder-mead`: argmin's Nelder-Mead simplex around the start.

use super::{run_solver, Frame, Objective, Problem};
use crate::core::{
    Criterion, Estimate, Estimator, EstimatorError, EstimatorParams, HeadingEstimate, HeadingFrame, ParamError,
    SearchInput,
};
use crate::heading::{at_heading, heading_frame};
use crate::search::{in_range, positive, Search};
use crate::uncertainty::{assess, Checks};
use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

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
    const HEADING: bool = true;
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
///
/// With a heading search (the criterion's frame carries a
/// [`HeadingFrame`](crate::HeadingFrame) with `sigma_deg > 0`) the simplex is
/// a regular tetrahedron over `(x, y, heading)`, the heading scaled by
/// `sigma_deg / sigma_in` degrees per inch so that `sigma_scale` applies to
/// both; Phi at a heading is the criterion rebuilt on the scan rotated by
/// it, and the estimate's `heading` is the best point's offset from the INS
/// heading (its trajectory is the start and the best point).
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
        if let Some(heading) = heading_frame(input.criterion) {
            return self.estimate_with_heading(input, heading);
        }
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

/// Nelder-Mead over `(x, y, heading)`: the heading in solver units of
/// `sigma_deg / sigma_in` degrees, so that the simplex spans the two sigmas
/// alike; Phi at a heading is the criterion rebuilt on the rotated scan.
struct HeadingProblem<'a> {
    criterion: &'a dyn Criterion,
    heading: HeadingFrame<'a>,
    /// Degrees per solver unit of the third coordinate.
    deg_per_unit: f64,
    /// Phi is divided by this (Phi at the start) for the solver.
    scale: f64,
    best: Cell<([f64; 3], f64)>,
    elsewhere: Cell<u64>,
}

impl HeadingProblem<'_> {
    fn phi(&self, p: &[f64]) -> f64 {
        let offset = p[2] * self.deg_per_unit;
        let (phi, n) = at_heading(self.criterion, &self.heading, offset, |c| c.value([p[0], p[1]]).phi)
            .unwrap_or((f64::INFINITY, 0));
        self.elsewhere.set(self.elsewhere.get() + n);
        if phi < self.best.get().1 {
            self.best.set(([p[0], p[1], offset], phi));
        }
        phi
    }
}

impl CostFunction for &HeadingProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(super::finite_cost(self.phi(p) / self.scale))
    }
}

impl NelderMeadEstimator {
    /// The search over `(x, y, heading)` (see [`NelderMeadEstimator`]).
    fn estimate_with_heading(
        &self,
        input: &SearchInput,
        heading: HeadingFrame<'_>,
    ) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (mut search, phi0) = Search::start(input, 0.0)?;
        let problem = HeadingProblem {
            criterion: input.criterion,
            heading,
            deg_per_unit: heading.sigma_deg / input.sigma_in,
            scale: if phi0 > 0.0 { phi0 } else { 1.0 },
            best: Cell::new(([input.start[0], input.start[1], 0.0], phi0)),
            elsewhere: Cell::new(0),
        };
        // A regular tetrahedron centred on the start, vertices at sigma_scale sigmas.
        let r = p.sigma_scale * input.sigma_in;
        let (a, b) = (r * (8.0f64 / 9.0).sqrt(), r * (2.0f64 / 9.0).sqrt());
        let c = r * (2.0f64 / 3.0).sqrt();
        let (x, y) = (input.start[0], input.start[1]);
        let simplex =
            vec![vec![x, y, r], vec![x + a, y, -r / 3.0], vec![x - b, y + c, -r / 3.0], vec![x - b, y - c, -r / 3.0]];
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(p.sd_tolerance)
            .map_err(|e| EstimatorError::Solver(e.to_string()))?;
        let result = Executor::new(&problem, solver).configure(|s| s.max_iters(p.max_iters)).run();
        let (iterations, status) = match &result {
            Ok(r) => (r.state.get_iter(), super::status_of(r.state.get_termination_reason())),
            Err(e) => (0, super::status_of_error(e)),
        };
        let (best, phi) = problem.best.get();
        let position = [best[0], best[1]];
        if position != input.start {
            let step = (position[0] - x).hypot(position[1] - y);
            search.record(position, phi, step);
        }
        search.add_evaluations(problem.elsewhere.get());
        let mut e = search.finish_unchecked(position, phi, iterations, status);
        if phi.is_finite() {
            at_heading(input.criterion, &heading, best[2], |c| assess(c, &mut e, &Checks::DEFAULT, true));
        }
        e.heading = Some(HeadingEstimate { offset_deg: best[2], variance_deg2: None });
        Ok(e)
    }
}
