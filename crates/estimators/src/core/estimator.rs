//! The [`Estimator`] trait.

use super::{Criterion, Estimate, EstimatorError};

/// What an estimator sees for one search: a criterion built from the measured
/// frame, the stored map and the scanner model, the position to start from
/// (the INS position, or the last estimate on later scans), the assumed INS
/// sigma, and a seed for any randomness. Never the true position.
pub struct SearchInput<'a> {
    /// The criterion to minimise over horizontal positions `[x, y]`.
    pub criterion: &'a dyn Criterion,
    /// Start position `[x, y]`, inches.
    pub start: [f64; 2],
    /// Assumed INS standard deviation per axis, inches.
    pub sigma_in: f64,
    /// Seed for stochastic estimators (derived by the caller from the
    /// experiment seed, trial index and scan index).
    pub seed: u64,
}

/// A position estimator. Implementations hold only validated parameters, so
/// one value can serve many threads (`Send + Sync`).
///
/// Only [`name`](Estimator::name) and [`estimate`](Estimator::estimate) are
/// required:
///
/// ```
/// use estimators::{Estimate, Estimator, EstimatorError, SearchInput, Status, TrajectoryPoint};
///
/// /// Stays where it starts.
/// struct StayPut;
///
/// impl Estimator for StayPut {
///     fn name(&self) -> &'static str { "stay-put" }
///     fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
///         let phi = input.criterion.value(input.start).phi;
///         Ok(Estimate {
///             position: input.start,
///             phi,
///             evaluations: 1,
///             iterations: 0,
///             status: Status::Converged,
///             trajectory: vec![TrajectoryPoint { position: input.start, phi, step_in: 0.0 }],
///             covariance: None,
///         })
///     }
/// }
/// ```
pub trait Estimator: Send + Sync {
    /// The registry name (`thesis-grid`, `nelder-mead`, ...).
    fn name(&self) -> &'static str;

    /// Runs one search.
    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError>;
}
