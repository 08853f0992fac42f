//! Estimators on [argmin](https://docs.rs/argmin) solvers, each run through
//! argmin's `Executor` with `max_iters` set, function counting on, and a
//! trajectory observer (`run_solver`), on one problem type (`Problem`):
//!
//! - [`NelderMeadEstimator`] (`nelder-mead`)
//! - [`LbfgsEstimator`] (`lbfgs`): analytic gradient where the criterion has
//!   one (height), central differences otherwise (range)
//! - [`GaussNewtonEstimator`] (`gauss-newton`): on the residual vector
//! - [`GradientDescentEstimator`] (`gradient-descent`): steepest descent with
//!   a line search, gradients as for `lbfgs`
//! - [`ParticleSwarmEstimator`] (`particle-swarm`): seeded from the input seed
//! - [`SimulatedAnnealingEstimator`] (`simulated-annealing`): seeded likewise
//!
//! argmin needs finite costs (an `Err` from the cost of an initial simplex
//! vertex panics), so a position without data costs [`OFF_MAP_COST`]; the
//! estimate still reports the criterion's own (infinite) Phi there.

mod gauss_newton;
mod gradient_descent;
mod lbfgs;
mod nelder_mead;
mod particle_swarm;
mod simulated_annealing;

pub use gauss_newton::{GaussNewtonEstimator, GaussNewtonParams};
pub use gradient_descent::{GradientDescentEstimator, GradientDescentParams};
pub use lbfgs::{LbfgsEstimator, LbfgsParams, LineSearchKind};
pub use nelder_mead::{NelderMeadEstimator, NelderMeadParams};
pub use particle_swarm::{ParticleSwarmEstimator, ParticleSwarmParams};
pub use simulated_annealing::{SimulatedAnnealingEstimator, SimulatedAnnealingParams};

use crate::core::{Criterion, Estimate, Status, TrajectoryPoint};
use crate::search::Search;
use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{
    ArgminFloat, CostFunction, Error, Executor, IterState, PopulationState, Solver, State, TerminationReason, KV,
};
use argmin::solver::particleswarm::Particle;
use nalgebra::DVector;
use std::cell::{Cell, RefCell};
use std::ops::{Div, Sub};
use std::rc::Rc;

/// The cost argmin sees where Phi is infinite (no usable beam).
pub const OFF_MAP_COST: f64 = 1e30;

/// How a solver's coordinates and cost relate to the criterion: the solver
/// works at `p` with `[x, y] = origin + unit * p` and sees
/// `cost = Phi / scale` (`scale` is Phi at the start, so costs start near 1
/// whatever the terrain; 1 where the start's Phi is 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub(crate) origin: [f64; 2],
    pub(crate) unit: f64,
    pub(crate) scale: f64,
}

impl Frame {
    /// Solver coordinates in inches (`origin` 0, `unit` 1), cost scaled by the start's Phi.
    pub(crate) fn inches(start_phi: f64) -> Self {
        Frame { origin: [0.0, 0.0], unit: 1.0, scale: Self::scale_of(start_phi) }
    }

    /// Solver coordinates in input sigmas from the start.
    pub(crate) fn sigmas(start: [f64; 2], sigma_in: f64, start_phi: f64) -> Self {
        Frame { origin: start, unit: sigma_in, scale: Self::scale_of(start_phi) }
    }

    fn scale_of(start_phi: f64) -> f64 {
        if start_phi.is_finite() && start_phi > 0.0 {
            start_phi
        } else {
            1.0
        }
    }

    /// World `[x, y]` of solver coordinates.
    #[inline]
    pub(crate) fn xy(&self, p: [f64; 2]) -> [f64; 2] {
        [self.origin[0] + self.unit * p[0], self.origin[1] + self.unit * p[1]]
    }

    /// Solver coordinates of world `[x, y]`.
    #[inline]
    pub(crate) fn param(&self, xy: [f64; 2]) -> [f64; 2] {
        [(xy[0] - self.origin[0]) / self.unit, (xy[1] - self.origin[1]) / self.unit]
    }

    /// The solver's cost for Phi: scaled, and [`OFF_MAP_COST`] where Phi is not finite.
    #[inline]
    pub(crate) fn cost(&self, phi: f64) -> f64 {
        finite_cost(phi / self.scale)
    }

    /// Phi for a solver cost ([`OFF_MAP_COST`] means no data).
    #[inline]
    pub(crate) fn phi(&self, cost: f64) -> f64 {
        let phi = cost_to_phi(cost);
        if phi.is_finite() {
            phi * self.scale
        } else {
            phi
        }
    }
}

/// The criterion as argmin's problems see it: Phi made finite and scaled
/// (see [`Frame`]), the start's value cached (the caller has already paid
/// for it), and the best point evaluated so far kept, for the estimate and
/// for a solver that fails part-way.
pub(crate) struct Objective<'a> {
    criterion: &'a dyn Criterion,
    frame: Frame,
    start: [f64; 2],
    start_phi: f64,
    best: Cell<([f64; 2], f64)>,
}

impl<'a> Objective<'a> {
    pub(crate) fn new(criterion: &'a dyn Criterion, frame: Frame, start: [f64; 2], start_phi: f64) -> Self {
        Objective { criterion, frame, start, start_phi, best: Cell::new((start, start_phi)) }
    }

    /// Phi at world `xy`, infinite without data.
    pub(crate) fn phi(&self, xy: [f64; 2]) -> f64 {
        #[allow(clippy::float_cmp)]
        let phi = if xy == self.start { self.start_phi } else { self.criterion.value(xy).phi };
        if phi < self.best.get().1 {
            self.best.set((xy, phi));
        }
        phi
    }

    /// The solver's cost at solver coordinates `p`.
    pub(crate) fn cost(&self, p: [f64; 2]) -> f64 {
        self.frame.cost(self.phi(self.frame.xy(p)))
    }

    /// The frame.
    pub(crate) fn frame(&self) -> Frame {
        self.frame
    }

    /// The criterion itself.
    pub(crate) fn criterion(&self) -> &'a dyn Criterion {
        self.criterion
    }

    /// Takes Phi at world `xy`, found otherwise than by [`Objective::phi`], as
    /// the best point so far if it is.
    pub(crate) fn offer(&self, xy: [f64; 2], phi: f64) {
        if phi < self.best.get().1 {
            self.best.set((xy, phi));
        }
    }

    /// The best point evaluated so far and its Phi.
    pub(crate) fn best(&self) -> ([f64; 2], f64) {
        self.best.get()
    }
}

/// The argmin problem of every estimator here: the [`Objective`], and what
/// the estimator's solver needs besides (`extra`: moves, a gradient,
/// residuals), through argmin traits its own file implements on
/// `Problem<'_, '_, ItsExtra>`.
///
/// Its [`CostFunction`] is [`Objective::cost`] at the first two entries of a
/// `Vec<f64>`.
pub(crate) struct Problem<'o, 'a, E = ()> {
    pub(crate) objective: &'o Objective<'a>,
    pub(crate) extra: E,
}

impl<E> CostFunction for Problem<'_, '_, E> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.objective.cost(p.xy()))
    }
}

/// How a [`Problem`]'s run is reported, where it differs from the usual.
pub(crate) trait Extra {
    /// Phi for the solver's cost (by default `Phi / scale`, see [`Frame`]).
    fn phi_of_cost(frame: &Frame, cost: f64) -> f64 {
        frame.phi(cost)
    }

    /// The status of a run that ended with `reason`.
    fn status(reason: Option<&TerminationReason>) -> Status {
        status_of(reason)
    }

    /// The half-width of the box, in solver coordinates around the
    /// origin, on whose projection the problem evaluates a point (none).
    fn window(&self) -> Option<f64> {
        None
    }
}

impl Extra for () {}

/// An argmin state whose iteration limit can be set.
pub(crate) trait MaxIters {
    #[must_use]
    fn with_max_iters(self, max_iters: u64) -> Self;
}

impl<P, G, J, H, R, F: ArgminFloat> MaxIters for IterState<P, G, J, H, R, F>
where
    Self: State<Float = F>,
{
    fn with_max_iters(self, max_iters: u64) -> Self {
        self.max_iters(max_iters)
    }
}

impl<P, F: ArgminFloat> MaxIters for PopulationState<P, F>
where
    Self: State<Float = F>,
{
    fn with_max_iters(self, max_iters: u64) -> Self {
        self.max_iters(max_iters)
    }
}

/// Runs `solver` on `problem` through argmin's `Executor` (`init` sets what
/// the solver needs of the initial state, then `max_iters`) with a
/// [`TrajectoryObserver`], and ends the search with [`finish`] at the best
/// point evaluated. Iterations and status come from the final state; where
/// the solver fails, the best point so far still stands, with 0 iterations
/// and [`status_of_error`].
pub(crate) fn run_solver<'o, 'a, E, S, I>(
    search: Search<'_>,
    problem: Problem<'o, 'a, E>,
    solver: S,
    max_iters: u64,
    init: impl FnOnce(I) -> I,
) -> Estimate
where
    E: Extra,
    S: Solver<Problem<'o, 'a, E>, I>,
    I: State<Float = f64> + MaxIters,
    I::Param: AsXy,
{
    let objective = problem.objective;
    let frame = objective.frame();
    let window = problem.extra.window();
    let (observer, points) = TrajectoryObserver::with_phi(frame, E::phi_of_cost);
    let result = Executor::new(problem, solver)
        .configure(|s| init(s).with_max_iters(max_iters))
        .add_observer(observer, ObserverMode::Always)
        .run();
    let (iterations, status) = match result {
        Ok(r) => (r.state.get_iter(), E::status(r.state.get_termination_reason())),
        Err(e) => (0, status_of_error(&e)),
    };
    if let Some(w) = window {
        // The observer saw solver points; report where they were evaluated.
        for point in points.borrow_mut().iter_mut() {
            let u = frame.param(point.position);
            point.position = frame.xy([u[0].clamp(-w, w), u[1].clamp(-w, w)]);
        }
    }
    finish(search, &points, objective.start, objective.best(), iterations, status)
}

/// A value central differences are taken of: a number or a vector.
pub(crate) trait Differenced: Clone + Sub<Output = Self> + Div<f64, Output = Self> {
    /// Zero of the same shape.
    fn zero_like(&self) -> Self;
}

impl Differenced for f64 {
    fn zero_like(&self) -> Self {
        0.0
    }
}

impl Differenced for DVector<f64> {
    fn zero_like(&self) -> Self {
        DVector::zeros(self.len())
    }
}

/// The derivatives of `f` along x and y at world `xy`, by central
/// differences of step `h`: one-sided where one side has no data (`f`
/// returns its value and whether there was data), zero where neither side
/// has or the centre has none. Evaluates `+h` then `-h` on each axis, the
/// centre at most once and only if needed.
pub(crate) fn central_differences<V: Differenced>(xy: [f64; 2], h: f64, f: impl Fn([f64; 2]) -> (V, bool)) -> [V; 2] {
    let mut centre = None;
    let mut along = |axis: usize| {
        let (mut plus, mut minus) = (xy, xy);
        plus[axis] += h;
        minus[axis] -= h;
        let ((vp, okp), (vm, okm)) = (f(plus), f(minus));
        match (okp, okm) {
            (true, true) => (vp - vm) / (2.0 * h),
            (false, false) => vp.zero_like(),
            _ => {
                let (v0, ok0) = centre.get_or_insert_with(|| f(xy)).clone();
                match (ok0, okp) {
                    (false, _) => vp.zero_like(),
                    (true, true) => (vp - v0) / h,
                    (true, false) => (v0 - vm) / h,
                }
            }
        }
    };
    [along(0), along(1)]
}

/// `phi`, or [`OFF_MAP_COST`] where it is not finite.
#[inline]
pub(crate) fn finite_cost(phi: f64) -> f64 {
    if phi.is_finite() {
        phi.min(OFF_MAP_COST)
    } else {
        OFF_MAP_COST
    }
}

/// A cost back as Phi: [`OFF_MAP_COST`] means no data.
#[inline]
pub(crate) fn cost_to_phi(cost: f64) -> f64 {
    if cost >= OFF_MAP_COST || !cost.is_finite() {
        f64::INFINITY
    } else {
        cost
    }
}

/// A parameter type whose first two entries are `[x, y]`.
pub(crate) trait AsXy {
    fn xy(&self) -> [f64; 2];
}

impl AsXy for Vec<f64> {
    fn xy(&self) -> [f64; 2] {
        [self[0], self[1]]
    }
}

impl AsXy for DVector<f64> {
    fn xy(&self) -> [f64; 2] {
        [self[0], self[1]]
    }
}

impl AsXy for Particle<Vec<f64>, f64> {
    fn xy(&self) -> [f64; 2] {
        self.position.xy()
    }
}

/// Shared list of trajectory points an observer fills.
pub(crate) type Points = Rc<RefCell<Vec<TrajectoryPoint>>>;

/// An argmin observer that records each new best point (in world
/// coordinates, with Phi from the cost through `phi_of_cost`) and the
/// distance from the previous one as its step.
pub(crate) struct TrajectoryObserver {
    points: Points,
    frame: Frame,
    phi_of_cost: fn(&Frame, f64) -> f64,
}

impl TrajectoryObserver {
    /// An observer whose solver's cost relates to Phi through `phi_of_cost`.
    pub(crate) fn with_phi(frame: Frame, phi_of_cost: fn(&Frame, f64) -> f64) -> (Self, Points) {
        let points = Rc::new(RefCell::new(Vec::new()));
        (TrajectoryObserver { points: points.clone(), frame, phi_of_cost }, points)
    }

    fn observe<I>(&self, state: &I)
    where
        I: State,
        I::Param: AsXy,
        I::Float: Into<f64>,
    {
        let Some(best) = state.get_best_param() else { return };
        let position = self.frame.xy(best.xy());
        let mut points = self.points.borrow_mut();
        let last = points.last().map(|p| p.position);
        if last != Some(position) {
            let step_in = last.map_or(0.0, |l| (position[0] - l[0]).hypot(position[1] - l[1]));
            points.push(TrajectoryPoint {
                position,
                phi: (self.phi_of_cost)(&self.frame, state.get_best_cost().into()),
                step_in,
            });
        }
    }
}

impl<I> Observe<I> for TrajectoryObserver
where
    I: State,
    I::Param: AsXy,
    I::Float: Into<f64>,
{
    fn observe_init(&mut self, _name: &str, state: &I, _kv: &KV) -> Result<(), Error> {
        self.observe(state);
        Ok(())
    }

    fn observe_iter(&mut self, state: &I, _kv: &KV) -> Result<(), Error> {
        self.observe(state);
        Ok(())
    }
}

/// The estimate's status from argmin's termination reason.
pub(crate) fn status_of(reason: Option<&TerminationReason>) -> Status {
    match reason {
        Some(TerminationReason::MaxItersReached) => Status::IterationLimit,
        Some(TerminationReason::SolverConverged | TerminationReason::TargetCostReached) => Status::Converged,
        // Simulated annealing's stall limits are its own stopping rule.
        Some(TerminationReason::SolverExit(_)) => Status::Converged,
        _ => Status::Failed,
    }
}

/// The trajectory points after the first: the observer's first point is the
/// start (or, for a population, the best initial particle), which
/// [`Search::start`](crate::search::Search::start) already recorded if equal.
fn take_points(points: &Points, start: [f64; 2]) -> Vec<TrajectoryPoint> {
    let mut points = points.borrow_mut();
    let skip = usize::from(points.first().is_some_and(|p| p.position == start));
    points.drain(..).skip(skip).collect()
}

/// Ends an argmin search: records the observer's points, then the best
/// point evaluated (`best`) if the trajectory does not already end there,
/// and returns the estimate at `best`.
fn finish(
    mut search: Search<'_>,
    points: &Points,
    start: [f64; 2],
    best: ([f64; 2], f64),
    iterations: u64,
    status: Status,
) -> crate::core::Estimate {
    search.extend(take_points(points, start));
    let last = search.last().map(|p| p.position);
    if last != Some(best.0) {
        let step_in = last.map_or(0.0, |l| (best.0[0] - l[0]).hypot(best.0[1] - l[1]));
        search.record(best.0, best.1, step_in);
    }
    search.finish(best.0, best.1, iterations, status, None)
}

/// A solver error as the status of the search it ended.
pub(crate) fn status_of_error(error: &Error) -> Status {
    let text = error.to_string().to_lowercase();
    if text.contains("inverse") || text.contains("invert") || text.contains("singular") {
        Status::SingularFit
    } else {
        Status::Failed
    }
}

#[cfg(test)]
mod tests;
