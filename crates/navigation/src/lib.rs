//! Walking with a drifting INS over a terrain.
//!
//! - [`trajectory`]: paths over the terrain (straight line, closed loop,
//!   lawnmower, waypoints from a CSV) walked at a speed and sampled at the
//!   scanner's frame rate into true poses ([`Walk::poses`]).
//! - [`attitude`]: each frame's body attitude, fixed or from the terrain
//!   slope under the vehicle ([`AttitudeMode`]).
//! - [`ins`]: the INS error model ([`InsModel`]): initial offset, velocity
//!   random walk, velocity bias, and a heading error (initial and drifting)
//!   that rotates each dead-reckoned displacement; seeded.
//! - [`correct`]: per-frame correction ([`correct::run`]): every frame is
//!   measured once from the true pose, then each estimator's
//!   [`estimators::Tracker`] corrects its own INS position from it against
//!   the stored map, fed back so the next frame starts from the corrected
//!   position plus the next dead-reckoned displacement. "No estimator" is
//!   the INS-only baseline.
//!
//! - [`weighted`]: the variance-weighted height criterion of a map built
//!   while walking ([`correct::BuiltWeighting::Variance`]).
//!
//! Lengths are inches, times seconds, angles degrees.

#![warn(missing_docs)]

pub mod attitude;
pub mod correct;
pub mod ins;
pub mod trajectory;
pub mod weighted;

pub use attitude::{slope_attitude, AttitudeMode};
pub use correct::{
    correct_frame, BuiltMap, BuiltWeighting, FrameMatch, FrameOutcome, MapError, WalkSetup, DEFAULT_CRITERION,
    DEFAULT_ESTIMATOR,
};
pub use ins::{DeadReckoning, InsModel};
pub use trajectory::{parse_waypoints, read_waypoints, Trajectory, Walk, WalkMode, DEFAULT_SCAN_RATE_HZ};

/// Why a walk cannot be set up: the one-line message says which value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct NavigationError(pub String);

/// `Err(NavigationError(format!(...)))`.
macro_rules! nav_bail {
    ($($t:tt)*) => { return Err($crate::NavigationError(format!($($t)*))) };
}
pub(crate) use nav_bail;
