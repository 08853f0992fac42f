//! The core types every estimator shares: the [`Criterion`] it minimises,
//! the [`SearchInput`] it receives, the [`Estimate`] it returns, the
//! [`Estimator`] trait and the errors.

mod criterion;
mod error;
mod estimate;
mod estimator;

pub use criterion::{Criterion, CriterionKind, DropoutPolicy, Evaluation};
pub use error::{EstimatorError, ParamError};
pub use estimate::{Estimate, Status, TrajectoryPoint};
pub use estimator::{Estimator, SearchInput};
