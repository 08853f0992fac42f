//! The [`Estimator`] trait.

use super::{Chained, Criterion, Estimate, EstimatorError, Tracker};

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
/// required; [`tracker`](Estimator::tracker) chains the searches over
/// frames unless the estimator overrides it:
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
///         let trajectory = vec![TrajectoryPoint { position: input.start, phi, step_in: 0.0 }];
///         Ok(Estimate::new(input.start, phi, 1, 0, Status::Converged, trajectory))
///     }
/// }
///
/// // Every estimator is also a tracker over frames.
/// use estimators::{Criterion, Evaluation, FrameInput};
/// struct Flat;
/// impl Criterion for Flat {
///     fn name(&self) -> &'static str { "flat" }
///     fn value(&self, _: [f64; 2]) -> Evaluation { Evaluation { phi: 1.0, beams: 1 } }
///     fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> { None }
///     fn residuals(&self, _: [f64; 2]) -> Vec<f64> { vec![1.0] }
///     fn evaluations(&self) -> u64 { 0 }
///     fn is_piecewise_constant(&self) -> bool { false }
/// }
/// let mut tracker = StayPut.tracker([10.0, -5.0], 6.0);
/// tracker.update(&FrameInput { criterion: &Flat, motion_in: [2.0, 1.0], seed: 0 }).unwrap();
/// assert_eq!(tracker.position(), [12.0, -4.0]);
/// ```
pub trait Estimator: Send + Sync {
    /// The registry name (`thesis-grid`, `nelder-mead`, ...).
    fn name(&self) -> &'static str;

    /// Runs one search.
    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError>;

    /// A [`Tracker`] over successive frames from `start` with INS sigma
    /// `sigma_in` (inches). The default chains single-frame searches
    /// ([`Chained`]: each starts from the last estimate moved by the frame's
    /// motion); a sequential filter overrides it. Callable on
    /// `&dyn Estimator` and `Box<dyn Estimator>`.
    fn tracker<'a>(&'a self, start: [f64; 2], sigma_in: f64) -> Box<dyn Tracker + 'a> {
        Box::new(Chained::new(self, start, sigma_in))
    }
}
