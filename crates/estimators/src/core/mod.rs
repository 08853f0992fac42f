//! The core types every estimator shares: the [`Criterion`] it minimises,
//! the [`SearchInput`] it receives, the [`Estimate`] it returns, the
//! [`Estimator`] trait and its [`EstimatorParams`], the [`Tracker`] trait for
//! estimation across frames, and the errors.

mod criterion;
mod error;
mod estimate;
mod estimator;
mod frame;
pub(crate) mod mat2;
mod params;
mod tracker;

pub use criterion::{Criterion, Evaluation};
pub use error::{EstimatorError, ParamError};
pub use estimate::{Consistency, Degeneracy, Estimate, HeadingEstimate, Status, TrajectoryPoint};
pub use estimator::{Estimator, SearchInput};
pub use frame::{BeamResidual, FrameView, HeadingFrame, ResidualKind};
pub use params::EstimatorParams;
pub use tracker::{Chained, FrameInput, Tracker};
