//! Estimators on [argmin](https://docs.rs/argmin) solvers, each run through
//! argmin's `Executor` with `max_iters` set, function counting on, and a
//! trajectory observer:
//!
//! - [`NelderMeadEstimator`] (`nelder-mead`)
//! - [`LbfgsEstimator`] (`lbfgs`): analytic gradient where the criterion has
//!   one (height), central differences from `finitediff` otherwise (range)
//! - [`GaussNewtonEstimator`] (`gauss-newton`): on the residual vector
//! - [`ParticleSwarmEstimator`] (`particle-swarm`): seeded from the input seed
//! - [`SimulatedAnnealingEstimator`] (`simulated-annealing`): seeded likewise
//!
//! argmin needs finite costs (an `Err` from the cost of an initial simplex
//! vertex panics), so a position without data costs [`OFF_MAP_COST`]; the
//! estimate still reports the criterion's own (infinite) Phi there.

// TEMP mod gauss_newton;
// TEMP mod lbfgs;
// TEMP mod nelder_mead;
// TEMP mod particle_swarm;
// TEMP mod simulated_annealing;

// TEMP pub use gauss_newton::{GaussNewtonEstimator, GaussNewtonParams};
// TEMP pub use lbfgs::{LbfgsEstimator, LbfgsParams};
// TEMP pub use nelder_mead::{NelderMeadEstimator, NelderMeadParams};
// TEMP pub use particle_swarm::{ParticleSwarmEstimator, ParticleSwarmParams};
// TEMP pub use simulated_annealing::{SimulatedAnnealingEstimator, SimulatedAnnealingParams};

use crate::core::{Criterion, Status, TrajectoryPoint};
use argmin::core::observers::Observe;
use argmin::core::{Error, State, TerminationReason, KV};
use argmin::solver::particleswarm::Particle;
use nalgebra::DVector;
use std::cell::{Cell, RefCell};
use std::rc::Rc;

/// The cost argmin sees where Phi is infinite (no usable beam).
pub const OFF_MAP_COST: f64 = 1e30;

/// The criterion as argmin's problems see it: Phi made finite, the start's
/// value cached (the caller has already paid for it), and the best point
/// evaluated so far kept for a solver that fails part-way.
pub(crate) struct Objective<'a> {
    criterion: &'a dyn Criterion,
    start: [f64; 2],
    start_phi: f64,
    best: Cell<([f64; 2], f64)>,
}

impl<'a> Objective<'a> {
    pub(crate) fn new(criterion: &'a dyn Criterion, start: [f64; 2], start_phi: f64) -> Self {
        Objective { criterion, start, start_phi, best: Cell::new((start, start_phi)) }
    }

    /// Phi at `xy`, infinite without data.
    pub(crate) fn phi(&self, xy: [f64; 2]) -> f64 {
        let phi = if xy == self.start { self.start_phi } else { self.criterion.value(xy).phi };
        if phi < self.best.get().1 {
            self.best.set((xy, phi));
        }
        phi
    }

    /// Phi made finite for argmin.
    pub(crate) fn cost(&self, xy: [f64; 2]) -> f64 {
        finite_cost(self.phi(xy))
    }

    /// The criterion itself.
    pub(crate) fn criterion(&self) -> &'a dyn Criterion {
        self.criterion
    }

    /// The best point evaluated so far and its Phi.
    pub(crate) fn best(&self) -> ([f64; 2], f64) {
        self.best.get()
    }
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

/// An argmin observer that records each new best point, with the distance
/// from the previous one as its step.
pub(crate) struct TrajectoryObserver {
    points: Rc<RefCell<Vec<TrajectoryPoint>>>,
    phi_of_cost: fn(f64) -> f64,
}

impl TrajectoryObserver {
    /// An observer and the shared list it fills. `phi_of_cost` turns the
    /// solver's cost back into Phi (`None` = the cost is not Phi, record NaN).
    pub(crate) fn new(cost_is_phi: bool) -> (Self, Rc<RefCell<Vec<TrajectoryPoint>>>) {
        let points = Rc::new(RefCell::new(Vec::new()));
        let phi_of_cost = if cost_is_phi { cost_to_phi } else { |_| f64::NAN };
        (TrajectoryObserver { points: points.clone(), phi_of_cost }, points)
    }

    fn observe<I>(&self, state: &I)
    where
        I: State,
        I::Param: AsXy,
        I::Float: Into<f64>,
    {
        let Some(best) = state.get_best_param() else { return };
        let position = best.xy();
        let mut points = self.points.borrow_mut();
        let last = points.last().map(|p| p.position);
        if last != Some(position) {
            let step_in = last.map_or(0.0, |l| (position[0] - l[0]).hypot(position[1] - l[1]));
            points.push(TrajectoryPoint { position, phi: (self.phi_of_cost)(state.get_best_cost().into()), step_in });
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
pub(crate) fn take_points(points: &Rc<RefCell<Vec<TrajectoryPoint>>>, start: [f64; 2]) -> Vec<TrajectoryPoint> {
    let mut points = points.borrow_mut();
    let skip = usize::from(points.first().is_some_and(|p| p.position == start));
    points.drain(..).skip(skip).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_phi_becomes_a_large_finite_cost_and_back() {
        assert_eq!(finite_cost(f64::INFINITY), OFF_MAP_COST);
        assert_eq!(finite_cost(f64::NAN), OFF_MAP_COST);
        assert_eq!(finite_cost(2.5), 2.5);
        assert_eq!(cost_to_phi(OFF_MAP_COST), f64::INFINITY);
        assert_eq!(cost_to_phi(2.5), 2.5);
    }

    #[test]
    fn termination_reasons_map_to_statuses() {
        assert_eq!(status_of(Some(&TerminationReason::MaxItersReached)), Status::IterationLimit);
        assert_eq!(status_of(Some(&TerminationReason::SolverConverged)), Status::Converged);
        assert_eq!(status_of(Some(&TerminationReason::SolverExit("stall".into()))), Status::Converged);
        assert_eq!(status_of(None), Status::Failed);
    }
}
