//! `listing-grid`: the grid search exactly as printed, bugs included.

use super::thesis_grid::listing_loop;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`ListingGrid`]: the printed program's constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ListingGridParams {
    /// The listing's hard-coded `s = 12` (line 1366); the input sigma is
    /// ignored, as the printed program ignores it.
    pub s: i64,
    /// `d1`, the vehicle z (inches) that the printed search passes to
    /// `computematrix()` as x; the thesis's Z = -120.
    pub d1_in: f64,
}

impl Default for ListingGridParams {
    fn default() -> Self {
        ListingGridParams { s: 12, d1_in: -120.0 }
    }
}

impl EstimatorParams for ListingGridParams {
    const NAME: &'static str = "listing-grid";
    const DESCRIPTION: &'static str =
        "the listing's grid search as printed (Phi0 from the true-position ranges, computematrix(&d1,&d2,&d3) with z passed as x): it never leaves the INS position; regression only";
    const IN_ALL: bool = false;
    // Never leaves the start.
    const BOWL_TOLERANCE_IN: Option<f64> = None;
    type Estimator = ListingGrid;

    fn check(&self) -> Result<ListingGrid, ParamError> {
        in_range(Self::NAME, "s", self.s, 1, 1 << 20)?;
        if !self.d1_in.is_finite() {
            return Err(ParamError::new(Self::NAME, "d1_in", format!("must be finite, got {}", self.d1_in)));
        }
        Ok(ListingGrid { params: self.clone() })
    }
}

/// The listing's grid search as printed (SPEC 10), kept for one regression
/// test. The same loop as [`ThesisGrid`](super::ThesisGrid), with both
/// printed bugs reproduced through the criterion:
///
/// 1. **Phi0 from the truth** (line 1371). The listing sums
///    `(r - rhat)^2` with `rhat` the noise-free ranges the same frame loop
///    took at the *true* position: the noise alone, the smallest Phi there
///    is. An estimator never sees the truth, so this models it by its
///    noise-free value: the measured frame against itself, `g[0] = 0`, a
///    lower bound of every Phi. (The true Phi at the INS position is still
///    evaluated once, for the reported `phi`.)
/// 2. **`computematrix(&d1, &d2, &d3, ...)`** (line 1445) passes `(z, x, y)`
///    where `(x, y, z)` is meant, so each neighbour is ranged from
///    `x = d1 = z_in`, `y = x`. The criterion keeps its own z, so the third
///    argument (`y` read as z) is not modelled; the first two suffice: from
///    `x = -120` every beam starts west of the map and none returns, so
///    every neighbour's Phi is infinite (or, off the thesis map, huge).
///
/// With `g[0] = 0` below every neighbour the centre never moves, the step
/// halves on every pass, and the search ends where it started after
/// `log2(s) + 1` passes (4 for `s = 12`): `1 + 8 * 4 = 33` evaluations.
#[derive(Debug, Clone, PartialEq)]
pub struct ListingGrid {
    params: ListingGridParams,
}

impl ListingGrid {
    /// The validated parameters.
    pub fn params(&self) -> &ListingGridParams {
        &self.params
    }
}

impl Estimator for ListingGrid {
    fn name(&self) -> &'static str {
        ListingGridParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let s = self.params.s;
        let (mut search, phi_ins) = Search::start(input, s as f64)?;
        let criterion = search.criterion();
        let d1 = self.params.d1_in;
        let mut points = Vec::new();
        let (centre, gmin, passes) = listing_loop(
            s,
            input.start,
            0.0,
            |p, _| criterion.value([d1, p[0]]).phi,
            |c, g, step| points.push((c, g, step)),
        );
        for (c, g, step) in points {
            search.record(c, g, step);
        }
        // Report the criterion's own value at the end, not the modelled g[0].
        #[allow(clippy::float_cmp)]
        let phi = if centre == input.start && gmin == 0.0 { phi_ins } else { criterion.value(centre).phi };
        Ok(search.finish(centre, phi, passes, Status::Converged, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_printed_constants_and_bad_s_is_rejected() {
        assert_eq!(ListingGridParams::default(), ListingGridParams { s: 12, d1_in: -120.0 });
        assert_eq!(ListingGridParams { s: 0, ..Default::default() }.check().unwrap_err().param, "s");
        assert_eq!(ListingGridParams { d1_in: f64::NAN, ..Default::default() }.check().unwrap_err().param, "d1_in");
    }
}
