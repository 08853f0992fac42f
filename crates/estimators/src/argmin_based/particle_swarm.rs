//! `particle-swarm`: argmin's particle swarm in a box around the start.

use super::{run_solver, Extra, Frame, Objective, Problem};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, positive, Search};
use argmin::core::TerminationReason;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Parameters of [`ParticleSwarmEstimator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleSwarmParams {
    /// Particles (default 16).
    pub particles: usize,
    /// Iterations; the swarm has no other stopping rule (default 30).
    pub max_iters: u64,
    /// Half-width of the search box around the start as a multiple of the
    /// input sigma (default 2).
    pub bound_scale: f64,
    /// Inertia weight (default argmin's `1 / (2 ln 2)`).
    pub inertia: f64,
    /// Pull toward each particle's own best (default argmin's `0.5 + ln 2`).
    pub cognitive: f64,
    /// Pull toward the swarm's best (default argmin's `0.5 + ln 2`).
    pub social: f64,
}

impl Default for ParticleSwarmParams {
    fn default() -> Self {
        let ln2 = std::f64::consts::LN_2;
        ParticleSwarmParams {
            particles: 16,
            max_iters: 30,
            bound_scale: 2.0,
            inertia: 1.0 / (2.0 * ln2),
            cognitive: 0.5 + ln2,
            social: 0.5 + ln2,
        }
    }
}

impl EstimatorParams for ParticleSwarmParams {
    const NAME: &'static str = "particle-swarm";
    const DESCRIPTION: &'static str =
        "argmin's particle swarm in a +-bound_scale sigma box around the start, seeded from the input seed (ChaCha8); particles + particles x max_iters evaluations";
    const STOCHASTIC: bool = true;
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.1);
    type Estimator = ParticleSwarmEstimator;

    fn check(&self) -> Result<ParticleSwarmEstimator, ParamError> {
        in_range(Self::NAME, "particles", self.particles, 2, 100_000)?;
        in_range(Self::NAME, "max_iters", self.max_iters, 1, 1_000_000)?;
        positive(Self::NAME, "bound_scale", self.bound_scale)?;
        positive(Self::NAME, "inertia", self.inertia)?;
        positive(Self::NAME, "cognitive", self.cognitive)?;
        positive(Self::NAME, "social", self.social)?;
        Ok(ParticleSwarmEstimator { params: self.clone() })
    }
}

/// Particle swarm optimisation (argmin's `ParticleSwarm`) over the box
/// `start +- bound_scale * sigma`, its RNG a `ChaCha8Rng` seeded with
/// [`SearchInput::seed`]: the same seed gives the same estimate, bit for bit.
/// It runs all `max_iters` iterations (its only stopping rule, reported as
/// [`Status::Converged`]). The estimate is the best point evaluated, which
/// may be the start itself.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSwarmEstimator {
    params: ParticleSwarmParams,
}

impl ParticleSwarmEstimator {
    /// The validated parameters.
    pub fn params(&self) -> &ParticleSwarmParams {
        &self.params
    }
}

/// The swarm's [`Problem`] extra: Phi at `[x, y]` in inches, nothing more;
/// `max_iters` is the swarm's only stopping rule, so reaching it is
/// convergence.
struct Swarm;

impl Extra for Swarm {
    fn status(_reason: Option<&TerminationReason>) -> Status {
        Status::Converged
    }
}

impl Estimator for ParticleSwarmEstimator {
    fn name(&self) -> &'static str {
        ParticleSwarmParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let (search, phi0) = Search::start(input, 0.0)?;
        let frame = Frame::inches(phi0);
        let objective = Objective::new(input.criterion, frame, input.start, phi0);
        let half = p.bound_scale * input.sigma_in;
        let bounds =
            (vec![input.start[0] - half, input.start[1] - half], vec![input.start[0] + half, input.start[1] + half]);
        let solver = ParticleSwarm::new(bounds, p.particles)
            .with_inertia_factor(p.inertia)
            .and_then(|s| s.with_cognitive_factor(p.cognitive))
            .and_then(|s| s.with_social_factor(p.social))
            .map_err(|e| EstimatorError::Solver(e.to_string()))?
            .with_rng_generator(ChaCha8Rng::seed_from_u64(input.seed));
        Ok(run_solver(search, Problem { objective: &objective, extra: Swarm }, solver, p.max_iters, |s| s))
    }
}
