//! What an estimator returns.

use serde::{Deserialize, Serialize};

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Status {
    /// The method's own stopping rule was met.
    Converged,
    /// The iteration or evaluation limit was reached first.
    IterationLimit,
    /// A fitted model could not be solved (e.g. a singular Hessian).
    SingularFit,
    /// The search reached a position where the criterion has no data.
    LeftMap,
    /// The method stopped on a numerical failure (NaN, solver error).
    Failed,
}

impl Status {
    /// The kebab-case name used in CSV and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::IterationLimit => "iteration-limit",
            Status::SingularFit => "singular-fit",
            Status::LeftMap => "left-map",
            Status::Failed => "failed",
        }
    }
}

/// One accepted point of a search: where it stood, Phi there, and the step
/// size (or mask spacing) in use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Position `[x, y]`, inches.
    pub position: [f64; 2],
    /// Criterion value there.
    pub phi: f64,
    /// Step size or mask spacing, inches.
    pub step_in: f64,
}

/// The result of one search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Estimated position `[x, y]`, inches.
    pub position: [f64; 2],
    /// Criterion value at the estimate.
    pub phi: f64,
    /// Criterion evaluations this search made (gradient evaluations count
    /// as the criterion evaluations they cost).
    pub evaluations: u64,
    /// Iterations (passes, moves, solver iterations) of the method.
    pub iterations: u64,
    /// How the search ended.
    pub status: Status,
    /// Accepted points from the start to the estimate.
    pub trajectory: Vec<TrajectoryPoint>,
    /// The method's own 2 x 2 covariance of the estimate, if it has one
    /// (for example the inverse of a fitted Hessian scaled by the residual).
    pub covariance: Option<[[f64; 2]; 2]>,
}
