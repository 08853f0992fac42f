//! The two criteria an estimator can minimise (SPEC section 8):
//!
//! - [`RangeCriterion`]: Eq. 3.10, `Phi(p) = sum (R_i - Rhat_i(p))^2`, re-ranging
//!   the stored map from each hypothesised position with the scan's ranging.
//! - [`HeightCriterion`]: the measured ranges turned into points at the
//!   hypothesised position and compared with the bilinear map; no ray cast
//!   per candidate, and an analytic gradient.
//!
//! Both scale Phi by `beams_in_frame / beams_used` by default (see
//! [`DropoutPolicy`]), so that a candidate does not
//! look better merely because fewer beams reach the map from it.
//!
//! [`CriterionKind`] names the two and builds one for a frame, wrapped in a
//! [`Framed`] that also exposes the frame (map, beams, measured ranges) to
//! the estimators that need more than Phi.

mod framed;
mod height;
mod kind;
mod range;

pub use framed::Framed;
pub use height::HeightCriterion;
pub use kind::{CriterionKind, DropoutPolicy};
pub use range::RangeCriterion;

/// `beams_in_frame / beams_used`, or `None` when no beam is usable.
#[inline]
pub(crate) fn mean_scale(beams_in_frame: usize, used: usize) -> Option<f64> {
    (used > 0).then(|| beams_in_frame as f64 / used as f64)
}

#[cfg(test)]
mod digest;
