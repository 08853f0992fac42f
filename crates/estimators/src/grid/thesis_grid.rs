//! `thesis-grid`: the listing's grid search with its two bugs fixed.

use super::{neighbour, LISTING_NEIGHBOURS};
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{positive, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`ThesisGrid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThesisGridParams {
    /// The listing's integer `s` is `(int)(sigma_in * sigma_scale)` (default
    /// 1: `s` is the assumed INS sigma, as in the thesis).
    pub sigma_scale: f64,
}

impl Default for ThesisGridParams {
    fn default() -> Self {
        ThesisGridParams { sigma_scale: 1.0 }
    }
}

impl EstimatorParams for ThesisGridParams {
    const NAME: &'static str = "thesis-grid";
    const DESCRIPTION: &'static str =
        "the listing's grid search (integer steps s/f, f doubling while f < s, the `safe` counter) with Phi0 and the computematrix argument order fixed";
    // Integer steps 12, 6, 3, 1 from an integer offset: the nearest lattice
    // point to the bowl's minimum is 0.32 in from it.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1.0);
    type Estimator = ThesisGrid;

    fn check(&self) -> Result<ThesisGrid, ParamError> {
        positive(Self::NAME, "sigma_scale", self.sigma_scale)?;
        Ok(ThesisGrid { params: self.clone() })
    }
}

/// The thesis's grid search: the listing (lines 1365-1575) with its two bugs
/// fixed, so that this is what produced the thesis's results (SPEC 10).
///
/// - `s = (int)sigma` and `f = 1`; each pass uses the integer step `s / f`
///   and the loop runs while `f < s` (sigma 12: steps 12, 6, 3, 1).
/// - A pass evaluates the 8 neighbours in the listing's order
///   ([`LISTING_NEIGHBOURS`]) and keeps `gmin` with `if (gmin < g) keep else
///   take`: every tie goes to the later cell and the centre loses ties.
/// - Then, with `g0` the centre's Phi at the start of the pass:
///   `if (gmin != g0 && kk == 1 && safe != 4) { f = 1; safe++ }`
///   `else if (gmin == g0) { f *= 2; kk++; safe = 4 }`
///   `else if (safe == 4) { f *= 2; kk++ }`, starting from `safe = kk = 1`.
///   The comparisons are on values, as printed: a neighbour that ties with
///   the centre takes the centre's place *and* counts as "the centre stayed".
///   Passes 1-3 may move at full step (`safe` 1 -> 4), and so may pass 4,
///   after which the step halves on every pass.
///
/// Fixed: Phi0 is computed at the INS position (the listing used the ranges
/// at the true position, line 1371), and the neighbours are ranged from
/// `(x, y, z)` (the listing passed `(z, x, y)`, line 1445). See
/// [`ListingGrid`](super::ListingGrid) for the printed version.
///
/// Evaluations: `1 + 8 * passes` (sigma 12: 4 to 7 passes).
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisGrid {
    params: ThesisGridParams,
}

impl ThesisGrid {
    /// The validated parameters.
    pub fn params(&self) -> &ThesisGridParams {
        &self.params
    }
}

/// The listing's `f`/`safe`/`kk` update after a pass (lines 1559-1573);
/// `centre_stayed` is `gmin == g[0]`.
pub(crate) fn listing_update(f: &mut i64, kk: &mut i64, safe: &mut i64, centre_stayed: bool) {
    if !centre_stayed && *kk == 1 && *safe != 4 {
        *f = 1;
        *kk = 1;
        *safe += 1;
    } else if centre_stayed {
        // Saturating: a huge sigma (s near i64::MAX) must end the loop
        // (f >= s), not wrap f to 0 and divide by it.
        *f = f.saturating_mul(2);
        *kk += 1;
        *safe = 4;
    } else if *safe == 4 {
        *f = f.saturating_mul(2);
        *kk += 1;
    }
}

/// The listing's search loop around `phi0` at `start`, with the neighbours'
/// Phi from `neighbour_phi` (given the neighbour's true `(x, y)`). Returns
/// the final centre, its `gmin`, the passes and the trajectory of centres.
pub(crate) fn listing_loop(
    s: i64,
    start: [f64; 2],
    phi0: f64,
    mut neighbour_phi: impl FnMut([f64; 2], f64) -> f64,
    mut on_pass: impl FnMut([f64; 2], f64, f64),
) -> ([f64; 2], f64, u64) {
    let (mut f, mut kk, mut safe) = (1i64, 1i64, 1i64);
    let (mut centre, mut gmin) = (start, phi0);
    let mut passes = 0;
    loop {
        let g0 = gmin;
        let step = (s / f) as f64;
        let mut best = (centre, gmin);
        for d in LISTING_NEIGHBOURS {
            let p = neighbour(centre, d, step);
            // Given the best so far, which a neighbour above it cannot take.
            let g = neighbour_phi(p, best.1);
            // `if (gmin < g[jj]) keep; else take;` -- a NaN would be taken, as in C.
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(best.1 < g) {
                best = (p, g);
            }
        }
        (centre, gmin) = best;
        passes += 1;
        on_pass(centre, gmin, step);
        #[allow(clippy::float_cmp)]
        let stayed = gmin == g0;
        listing_update(&mut f, &mut kk, &mut safe, stayed);
        if f >= s {
            return (centre, gmin, passes);
        }
    }
}

impl Estimator for ThesisGrid {
    fn name(&self) -> &'static str {
        ThesisGridParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        // C's (int) truncates toward zero; sigma and the scale are positive.
        let s = (input.sigma_in * self.params.sigma_scale) as i64;
        let (mut search, phi0) = Search::start(input, s as f64)?;
        let mut points = Vec::new();
        let (centre, gmin, passes) = listing_loop(
            s,
            input.start,
            phi0,
            |p, bound| search.phi_at_most(p, bound),
            |c, g, step| points.push((c, g, step)),
        );
        for (c, g, step) in points {
            search.record(c, g, step);
        }
        Ok(search.finish(centre, gmin, passes, Status::Converged, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search's reach, which the thesis suite's claim 3l predicts from:
    /// on a Phi that falls without end along +x and +y every pass moves, so
    /// the search goes as far as the listing's counters let it: four passes
    /// at the full step `s`, then `s/2`, `s/4`, ... (integer steps) while
    /// `f < s`, on each axis.
    #[test]
    fn the_reach_is_four_full_steps_then_the_halving_ones() {
        let reach = |s: i64| {
            let (end, _, _) = listing_loop(s, [0.0, 0.0], 0.0, |p, _| -(p[0] + p[1]), |_, _, _| {});
            end
        };
        assert_eq!(reach(6), [28.0, 28.0]); // 4 x 6 + 3 + 1
        assert_eq!(reach(12), [58.0, 58.0]); // 4 x 12 + 6 + 3 + 1
    }

    #[test]
    fn a_huge_sigma_ends_the_loop_instead_of_dividing_by_zero() {
        // `(int)1e19` saturates to i64::MAX; f doubles up to it, never wraps to 0.
        let (_, _, passes) = listing_loop(i64::MAX, [0.0, 0.0], 1.0, |_, _| 1.0, |_, _, _| {});
        assert!(passes <= 70, "{passes} passes");
        let (_, _, passes) = listing_loop(i64::MAX, [0.0, 0.0], 1.0, |p, _| p[0].abs(), |_, _, _| {});
        assert!(passes <= 70, "{passes} passes");
    }

    #[test]
    fn safe_counter_allows_four_full_step_moves_then_halves_every_pass() {
        let (mut f, mut kk, mut safe) = (1, 1, 1);
        let mut fs = Vec::new();
        for _ in 0..6 {
            listing_update(&mut f, &mut kk, &mut safe, false);
            fs.push(f);
        }
        assert_eq!(fs, vec![1, 1, 1, 2, 4, 8]);
        let (mut f, mut kk, mut safe) = (1, 1, 1);
        listing_update(&mut f, &mut kk, &mut safe, true);
        assert_eq!((f, kk, safe), (2, 2, 4));
        listing_update(&mut f, &mut kk, &mut safe, false);
        assert_eq!((f, kk, safe), (4, 3, 4));
    }

    #[test]
    fn sigma_twelve_steps_are_12_6_3_1_and_sigma_six_6_3_1() {
        for (s, want) in [(12, vec![12.0, 6.0, 3.0, 1.0]), (6, vec![6.0, 3.0, 1.0])] {
            let mut steps = Vec::new();
            let (c, _, passes) = listing_loop(s, [0.0, 0.0], 0.0, |_, _| 1.0, |_, _, st| steps.push(st));
            assert_eq!(steps, want);
            assert_eq!(passes as usize, want.len());
            assert_eq!(c, [0.0, 0.0], "the centre keeps a strictly smaller Phi");
        }
    }

    #[test]
    fn the_later_neighbour_wins_ties_and_the_centre_loses_them() {
        // Every neighbour ties with the centre: the last, (+,+), takes over.
        let mut first = None;
        listing_loop(
            12,
            [0.0, 0.0],
            1.0,
            |_, _| 1.0,
            |c, _, _| {
                first.get_or_insert(c);
            },
        );
        assert_eq!(first, Some([12.0, 12.0]));
    }

    #[test]
    fn bad_sigma_scale_is_rejected_by_name() {
        let e = ThesisGridParams { sigma_scale: -1.0 }.check().unwrap_err();
        assert_eq!(e.param, "sigma_scale");
    }
}
