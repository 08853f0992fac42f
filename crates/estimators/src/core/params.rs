//! The [`EstimatorParams`] trait: an estimator's parameters and everything
//! the registry knows about it, written once.

use super::{Estimator, ParamError};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Debug;

/// An estimator's parameters, as experiment files (`kind = NAME` plus the
/// fields) and the command line (`NAME:key=value,...`) give them, and the
/// one place its name, description and properties are written: the
/// registry (`estimators!` in `registry.rs`) reads every constant here.
///
/// The type must be `#[serde(deny_unknown_fields, default)]`, and its
/// [`Default`] is the estimator's default configuration. The estimator's
/// [`Estimator::name`] returns [`NAME`](EstimatorParams::NAME).
///
/// ```
/// use estimators::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
/// use serde::{Deserialize, Serialize};
///
/// /// Parameters of `StayPut`.
/// #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields, default)]
/// struct StayPutParams {
///     /// Iterations to report (default 0).
///     iterations: u64,
/// }
///
/// impl EstimatorParams for StayPutParams {
///     const NAME: &'static str = "stay-put";
///     const DESCRIPTION: &'static str = "stays where it starts";
///     const IN_ALL: bool = false;
///     const BOWL_TOLERANCE_IN: Option<f64> = None;
///     type Estimator = StayPut;
///
///     fn check(&self) -> Result<StayPut, ParamError> {
///         if self.iterations > 10 {
///             return Err(ParamError::new(Self::NAME, "iterations", format!("must be at most 10, got {}", self.iterations)));
///         }
///         Ok(StayPut { iterations: self.iterations })
///     }
/// }
///
/// /// Stays where it starts.
/// struct StayPut {
///     iterations: u64,
/// }
///
/// impl Estimator for StayPut {
///     fn name(&self) -> &'static str {
///         StayPutParams::NAME
///     }
///     fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
///         let phi = input.criterion.value(input.start).phi;
///         let trajectory = vec![estimators::TrajectoryPoint { position: input.start, phi, step_in: 0.0 }];
///         let (position, iterations, status) = (input.start, self.iterations, Status::Converged);
///         Ok(Estimate::new(position, phi, 1, iterations, status, trajectory))
///     }
/// }
///
/// let e = StayPutParams { iterations: 11 }.check().err().unwrap();
/// assert_eq!(e.to_string(), "estimator `stay-put`: parameter `iterations` must be at most 10, got 11");
/// assert_eq!(StayPutParams::default().check().unwrap().name(), "stay-put");
/// ```
pub trait EstimatorParams: Default + Clone + PartialEq + Debug + Serialize + DeserializeOwned {
    /// The registry name: `kind = "..."` in experiment files, the CLI name,
    /// [`Estimator::name`], and the estimator named in every [`ParamError`]
    /// of [`check`](EstimatorParams::check). Kebab-case; it must be the
    /// kebab-case of the registry variant (the serde tag), which the registry
    /// checks at compile time.
    const NAME: &'static str;

    /// One line for `driftlock list estimators`.
    const DESCRIPTION: &'static str;

    /// Whether the results depend on [`SearchInput::seed`](super::SearchInput::seed)
    /// (default false: the same search for every seed).
    const STOCHASTIC: bool = false;

    /// Whether `estimators = "all"` (the registry's `all_defaults()`)
    /// includes it (default true).
    const IN_ALL: bool = true;

    /// How close, in inches, the default configuration must end to the
    /// minimum of the conformance suite's smooth quadratic bowl when it
    /// starts inside the bowl's basin (`crates/estimators/tests/conformance.rs`:
    /// start about 5 in off, sigma 12); it is also held to locking in on the
    /// smooth height criterion. `None` for an estimator not meant to find a
    /// minimum (`thesis-newton` steps away from it, `listing-grid` never
    /// moves). Default 1 in.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1.0);

    /// Whether it is a sequential filter: it overrides
    /// [`Estimator::tracker`](super::Estimator::tracker) with a tracker that
    /// carries a belief across frames, so its tracker is not its searches
    /// chained (its [`estimate`](super::Estimator::estimate) is the tracker's
    /// first update). Default false.
    const SEQUENTIAL: bool = false;

    /// Whether it estimates heading as well as position (when the
    /// criterion's frame carries a [`HeadingFrame`](super::HeadingFrame)
    /// with `sigma_deg > 0`); the others work on `[x, y]` with the heading
    /// held at the INS value. Default false.
    const HEADING: bool = false;

    /// The estimator these parameters build.
    type Estimator: Estimator + 'static;

    /// Validates the parameters and builds the estimator; an error names
    /// [`NAME`](EstimatorParams::NAME), the parameter and the rule.
    fn check(&self) -> Result<Self::Estimator, ParamError>;
}
