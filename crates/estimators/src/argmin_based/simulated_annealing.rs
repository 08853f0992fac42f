//! `simulated-annealing`: argmin's simulated annealing with seeded RNGs.

use super::{run_solver, Extra, Frame, Objective, Problem};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput};
use crate::search::{in_range, positive, Search};
use argmin::core::Error;
use argmin::solver::simulatedannealing::{Anneal, SATempFunc, SimulatedAnnealing};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Parameters of [`SimulatedAnnealingEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulatedAnnealingParams {
    /// Initial temperature in units of Phi at the start (the solver's cost
    /// is Phi / Phi_start; default 0.2).
    pub initial_temperature: f64,
    /// Temperature factor per iteration, `T_i = T_0 cooling^i` (default 0.97).
    pub cooling: f64,
    /// Largest move per axis at `T_0` as a multiple of the input sigma; it
    /// shrinks in proportion to the temperature (default 1).
    pub step_scale: f64,
    /// Smallest largest-move per axis, inches (default 0.05).
    pub min_step_in: f64,
    /// Most iterations, one evaluation each (default 300).
    pub max_iters: u64,
    /// The search ends after this many iterations without a new best
    /// (default 120).
    pub stall_best: u64,
}

impl Default for SimulatedAnnealingParams {
    fn default() -> Self {
        SimulatedAnnealingParams {
            initial_temperature: 0.2,
            cooling: 0.97,
            step_scale: 1.0,
            min_step_in: 0.05,
            max_iters: 300,
            stall_best: 120,
        }
    }
}

impl EstimatorParams for SimulatedAnnealingParams {
    const NAME: &'static str = "simulated-annealing";
    const DESCRIPTION: &'static str =
        "argmin's simulated annealing: uniform moves of +-step_scale sigma scaled by T/T0, exponential cooling, seeded from the input seed (ChaCha8), until stall_best iterations bring no new best";
    const STOCHASTIC: bool = true;
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.3);
    type Estimator = SimulatedAnnealingEstimator;

    fn check(&self) -> Result<SimulatedAnnealingEstimator, ParamError> {
        positive(Self::NAME, "initial_temperature", self.initial_temperature)?;
        if !(self.cooling > 0.0 && self.cooling < 1.0) {
            return Err(ParamError::new(Self::NAME, "cooling", format!("must be in (0, 1), got {}", self.cooling)));
        }
        positive(Self::NAME, "step_scale", self.step_scale)?;
        positive(Self::NAME, "min_step_in", self.min_step_in)?;
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 10_000_000)?;
        in_range(Self::NAME, "stall_best", self.stall_best, 1, 10_000_000)?;
        Ok(SimulatedAnnealingEstimator { params: self.clone() })
    }
}

/// Simulated annealing (argmin's `SimulatedAnnealing`, exponential cooling)
/// from the start. A move adds to each coordinate a uniform draw in
/// `+-max(step_scale * sigma * T / T_0, min_step_in)`. Two `ChaCha8Rng`
/// streams seeded with [`SearchInput::seed`] drive the moves (stream 1) and
/// the acceptance (stream 0): the same seed gives the same estimate, bit for
/// bit. The estimate is the best point evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedAnnealingEstimator {
    params: SimulatedAnnealingParams,
}

impl SimulatedAnnealingEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &SimulatedAnnealingParams {
        &self.params
    }
}

/// The annealing [`Problem`]'s extra (Phi at `[x, y]` in inches): the moves.
struct Moves {
    rng: RefCell<ChaCha8Rng>,
    t0: f64,
    step_in: f64,
    min_step_in: f64,
}

impl Extra for Moves {}

impl Anneal for Problem<'_, '_, Moves> {
    type Param = Vec<f64>;
    type Output = Vec<f64>;
    type Float = f64;

    fn anneal(&self, p: &Vec<f64>, temperature: f64) -> Result<Vec<f64>, Error> {
        let m = &self.extra;
        let step = (m.step_in * temperature / m.t0).max(m.min_step_in);
        let mut rng = m.rng.borrow_mut();
        Ok(p.iter().map(|x| x + rng.random_range(-step..=step)).collect())
    }
}

impl Estimator for SimulatedAnnealingEstimator {
    fn name(&self) -> &'static str {
        SimulatedAnnealingParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::inches(phi0);
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        let mut moves = ChaCha8Rng::seed_from_u64(input.seed);
        moves.set_stream(1);
        let moves = Moves {
            rng: RefCell::new(moves),
            t0: p.initial_temperature,
            step_in: p.step_scale * input.sigma_in,
            min_step_in: p.min_step_in,
        };
        let solver = SimulatedAnnealing::new_with_rng(p.initial_temperature, ChaCha8Rng::seed_from_u64(input.seed))
            .map_err(|e| EstimatorError::Solver(e.to_string()))?
            .with_temp_func(SATempFunc::Exponential(p.cooling))
            .with_stall_best(p.stall_best);
        let problem = Problem { objective: &objective, extra: moves };
        Ok(run_solver(search, problem, solver, p.max_iters, |s| s.param(input.start.to_vec()).cost(frame.cost(phi0))))
    }
}
