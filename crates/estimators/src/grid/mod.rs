//! Grid searches (Eq. 3.25; listing lines 1365-1575): evaluate Phi on the 8
//! neighbours of a centre, move the centre to the smallest, shrink the step.
//!
//! - [`ThesisGrid`] (`thesis-grid`): the listing with its two bugs fixed.
//! - [`ListingGrid`] (`listing-grid`): the listing as printed, for one
//!   regression test: it never leaves the INS position.
//! - [`Grid`] (`grid`): the text's version, real steps `sigma / 2^n`.
//! - [`ExpandingGrid`] (`expanding-grid`): Chapter VI's expanding mask.
//! - [`CoarseToFine`] (`coarse-to-fine`): `thesis-grid` on a strided subset
//!   of the beams, then a 1-in descent on the full frame.

mod coarse_to_fine;
mod expanding_grid;
#[allow(clippy::module_inception)]
mod grid;
mod listing_grid;
mod thesis_grid;

pub use coarse_to_fine::{CoarseToFine, CoarseToFineParams};
pub use expanding_grid::{ExpandingGrid, ExpandingGridParams};
pub use grid::{Grid, GridParams};
pub use listing_grid::{ListingGrid, ListingGridParams};
pub use thesis_grid::{ThesisGrid, ThesisGridParams};

/// The listing's neighbour order `ii = 1..8` as `(dx, dy)` signs in world
/// coordinates (`d2` is x, `d3` is y): (-,-), (0,-), (+,-), (-,0), (+,0),
/// (-,+), (0,+), (+,+).
pub const LISTING_NEIGHBOURS: [(i8, i8); 8] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];

/// The neighbour of `centre` at `step` in direction `d`.
#[inline]
pub(crate) fn neighbour(centre: [f64; 2], d: (i8, i8), step: f64) -> [f64; 2] {
    [centre[0] + f64::from(d.0) * step, centre[1] + f64::from(d.1) * step]
}

/// One pass of the corrected searches: the 8 neighbours in listing order, a
/// neighbour replacing the best only when strictly smaller (so the centre
/// keeps ties, and among neighbours the first wins). Returns the new centre
/// and its Phi.
/// `phi(p, bound)` may answer `+inf` for a Phi above `bound` (see
/// `Search::phi_at_most`): such a neighbour loses either way.
pub(crate) fn strict_pass(
    phi: impl Fn([f64; 2], f64) -> f64,
    centre: [f64; 2],
    centre_phi: f64,
    step: f64,
) -> ([f64; 2], f64) {
    let mut best = (centre, centre_phi);
    for d in LISTING_NEIGHBOURS {
        let p = neighbour(centre, d, step);
        let g = phi(p, best.1);
        if g < best.1 {
            best = (p, g);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_pass_keeps_the_centre_on_ties_and_takes_the_first_smaller_neighbour() {
        let flat = |_: [f64; 2], _| 1.0;
        assert_eq!(strict_pass(flat, [0.0, 0.0], 1.0, 2.0), ([0.0, 0.0], 1.0));
        let bowl = |p: [f64; 2], _| p[0] * p[0] + p[1] * p[1];
        assert_eq!(strict_pass(bowl, [3.0, -3.0], 18.0, 3.0), ([0.0, 0.0], 0.0));
        // (-,-) and (-,+) tie on |x - 1|: the first in listing order wins.
        let x_only = |p: [f64; 2], _| (p[0] + 1.0).abs();
        assert_eq!(strict_pass(x_only, [0.0, 0.0], 1.0, 1.0), ([-1.0, -1.0], 0.0));
    }
}
