//! `branch-and-bound`: the exact minimum of Phi over `exhaustive`'s window
//! and lattice, by best-first branch and bound.

mod bound;

use crate::core::{
    Criterion, Estimate, Estimator, EstimatorError, EstimatorParams, HeadingEstimate, ParamError, ResidualKind,
    SearchInput, Status,
};
use crate::heading::{heading_frame, heading_lattice};
use crate::search::{in_range, positive, Search};
use crate::uncertainty::{assess, Checks};
use bound::HeightBound;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use terrain_sim::PreparedScan;

/// Parameters of [`BranchAndBound`]: the same window and lattices as
/// [`ExhaustiveParams`](crate::ExhaustiveParams).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BranchAndBoundParams {
    /// Half-width of the window around the start as a multiple of the input
    /// sigma (default 3).
    pub window_scale: f64,
    /// Spacing of the window's lattice, inches (default 1).
    pub resolution_in: f64,
    /// Spacing of the local lattice around the best window point, inches
    /// (default 0.25); equal to `resolution_in` for no refinement.
    pub refine_in: f64,
    /// Most window points; a wider window is sampled more coarsely so that
    /// it fits (default 250000).
    pub max_points: u64,
    /// With a heading search: headings within +- this many INS heading
    /// sigmas of the INS heading (default 3).
    pub heading_window_scale: f64,
    /// ... every this many degrees (default 0.25).
    pub heading_resolution_deg: f64,
}

impl Default for BranchAndBoundParams {
    fn default() -> Self {
        BranchAndBoundParams {
            window_scale: 3.0,
            resolution_in: 1.0,
            refine_in: 0.25,
            max_points: 250_000,
            heading_window_scale: 3.0,
            heading_resolution_deg: 0.25,
        }
    }
}

impl EstimatorParams for BranchAndBoundParams {
    const NAME: &'static str = "branch-and-bound";
    const DESCRIPTION: &'static str =
        "exhaustive's optimum (same +-window_scale sigma window, resolution_in lattice, refine_in refinement) by best-first branch and bound with min/max-pyramid lower bounds on the height criterion; on range, where no cheap admissible bound exists, every lattice point";
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.2);
    const IN_ALL: bool = false;
    const HEADING: bool = true;
    type Estimator = BranchAndBound;

    fn check(&self) -> Result<BranchAndBound, ParamError> {
        positive(Self::NAME, "window_scale", self.window_scale)?;
        positive(Self::NAME, "resolution_in", self.resolution_in)?;
        positive(Self::NAME, "refine_in", self.refine_in)?;
        if self.refine_in > self.resolution_in {
            return Err(ParamError::new(
                Self::NAME,
                "refine_in",
                format!("must be at most resolution_in ({}), got {}", self.resolution_in, self.refine_in),
            ));
        }
        in_range(Self::NAME, "max_points", self.max_points, 9, 100_000_000)?;
        positive(Self::NAME, "heading_window_scale", self.heading_window_scale)?;
        positive(Self::NAME, "heading_resolution_deg", self.heading_resolution_deg)?;
        Ok(BranchAndBound { params: self.clone() })
    }
}

/// Best-first branch and bound over `exhaustive`'s lattices (Cartographer's
/// fast correlative matcher, on the height criterion's residuals):
///
/// - The window lattice `start + (i, j) resolution`, `|i|, |j| <= n`, `n =
///   floor(window_scale sigma / resolution)` (widened as `exhaustive` does
///   beyond `max_points`), then the refinement lattice of spacing
///   `resolution / m`, `m = round(resolution / refine_in)`, spanning one
///   `resolution` around the best window point.
/// - A node is a rectangle of lattice points with a lower bound of Phi over
///   it; nodes are expanded best bound first into four quadrants; a single
///   point is evaluated; a node whose bound exceeds the best Phi so far is
///   dropped. The bound is admissible (`bound::HeightBound`): each beam's
///   residual over a rectangle of positions is at least the distance of its
///   tip's altitude to the interval of the map under the rectangle the tip
///   sweeps (the exact range of the bilinear surface where that rectangle
///   crosses at most one patch line per axis, otherwise the min and max of
///   the cells it can use, from sliding-window min/max pyramids of the map).
///   For the small rectangles the beams' residuals are also bounded jointly:
///   each is its tangent plane at the rectangle's centre, `rho_i - g_i . d`,
///   within `E_i` (the largest distance of the surface from that plane, at
///   the pieces' corners), so `sum r_i^2 >= min over the box of sum (rho_i -
///   g_i . d)^2 - 2 sum E_i (|rho_i| + |g_i . d|)`, a 2-D quadratic minimised
///   over the box in closed form. The larger of the two bounds counts; the
///   mean scale is bounded by the beams that may be used.
/// - The result is `exhaustive`'s: the least Phi, ties to the point nearest
///   the start, then the first in row order (the start first). Every point
///   whose Phi could equal the best has a bound no higher, so none is
///   dropped.
///
/// On the `range` criterion there is no cheap admissible bound: a beam's
/// predicted range over a rectangle of positions is bounded only by
/// marching the ray through the max- and min-pooled terrain (the cost of an
/// evaluation per beam and node), and the listing's warm-started,
/// quantized march is not the first crossing, so even that bound does not
/// hold for it. There, and for a criterion without a frame, every lattice
/// point is evaluated, as `exhaustive` does.
///
/// With a heading search (the criterion's frame carries a
/// [`HeadingFrame`](crate::HeadingFrame) with `sigma_deg > 0`), heading is an
/// outer loop over rotated scans, as in Cartographer: the window lattice is
/// searched at the INS heading, then at the offsets `-d, +d, -2d, ...`
/// (`d = heading_resolution_deg`, out to `heading_window_scale` sigmas),
/// each with the best so far as the incumbent, so that most headings are
/// pruned near the root; ties go to the earlier heading after the point
/// nearer the start. The refinement lattice is searched at the best
/// heading, whose offset is the estimate's `heading`; Phi, the covariance
/// and the checks are those at that heading.
///
/// Evaluations: the points evaluated (at every heading); `iterations`: the
/// nodes bounded (a bound costs a few evaluations of work).
#[derive(Debug, Clone, PartialEq)]
pub struct BranchAndBound {
    params: BranchAndBoundParams,
}

impl BranchAndBound {
    /// The validated parameters.
    pub fn params(&self) -> &BranchAndBoundParams {
        &self.params
    }
}

/// The lattice `centre + (i, j) spacing`, `|i|, |j| <= n`.
#[derive(Debug, Clone, Copy)]
struct Lattice {
    centre: [f64; 2],
    spacing: f64,
    n: i64,
}

impl Lattice {
    /// The point `(i, j)`, computed as `exhaustive` computes it.
    #[inline]
    fn point(&self, i: i64, j: i64) -> [f64; 2] {
        [self.centre[0] + i as f64 * self.spacing, self.centre[1] + j as f64 * self.spacing]
    }
}

/// The best point so far and how it ranks: least Phi, then nearest the
/// anchor, then first in row order.
#[derive(Debug, Clone, Copy)]
struct Best {
    position: [f64; 2],
    phi: f64,
    distance: f64,
    /// The heading's rank in the order headings are searched (0: the INS heading).
    rank: usize,
    /// Row-order index of the point, -1 for the point the scan started from.
    order: i64,
}

impl Best {
    /// Least Phi, then nearest the anchor, then the earlier heading, then
    /// the first in row order (infinite Phi never beats anything finite).
    fn beats(&self, o: &Best) -> bool {
        self.phi < o.phi
            || (self.phi == o.phi
                && (self.distance < o.distance
                    || (self.distance == o.distance
                        && (self.rank < o.rank || (self.rank == o.rank && self.order < o.order)))))
    }
}

/// A rectangle of lattice indices with its bound.
#[derive(Debug, Clone, Copy)]
struct Node {
    bound: f64,
    i0: i64,
    i1: i64,
    j0: i64,
    j1: i64,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    /// The max-heap pops the least bound, then the first in row order.
    fn cmp(&self, o: &Self) -> Ordering {
        o.bound.total_cmp(&self.bound).then((o.j0, o.i0).cmp(&(self.j0, self.i0)))
    }
}

/// `[a, b]` in two halves (one piece when `a == b`).
fn halves(a: i64, b: i64) -> ([(i64, i64); 2], usize) {
    if a == b {
        ([(a, b), (a, b)], 1)
    } else {
        let m = a + (b - a) / 2;
        ([(a, m), (m + 1, b)], 2)
    }
}

/// Runs one lattice of heading `rank` (its criterion `criterion`): the point
/// minimising Phi (ties as [`Best`]) among the lattice and `incumbent` (the
/// best so far; a point of this heading equal to it is not evaluated
/// again), by branch and bound with `bound`, or by evaluating every point
/// without one. Returns the best and the nodes bounded.
fn search_lattice(
    criterion: &dyn Criterion,
    rank: usize,
    lattice: Lattice,
    anchor: [f64; 2],
    incumbent: Best,
    bound: Option<&HeightBound<'_>>,
) -> (Best, u64) {
    let distance = |p: [f64; 2]| (p[0] - anchor[0]).hypot(p[1] - anchor[1]);
    let mut best = incumbent;
    let n = lattice.n;
    let side = 2 * n + 1;
    // As exhaustive: a point equal to the best so far is not evaluated again.
    let visit = |i: i64, j: i64, best: &mut Best| {
        let p = lattice.point(i, j);
        if p == best.position && best.rank == rank {
            return;
        }
        let phi = criterion.value(p).phi;
        let candidate = Best { position: p, phi, distance: distance(p), rank, order: (j + n) * side + (i + n) };
        if candidate.beats(best) {
            *best = candidate;
        }
    };
    let Some(bound) = bound else {
        for j in -n..=n {
            for i in -n..=n {
                visit(i, j, &mut best);
            }
        }
        return (best, 0);
    };
    let rect = |i0: i64, i1: i64, j0: i64, j1: i64| {
        let (a, b) = (lattice.point(i0, j0), lattice.point(i1, j1));
        bound.lower(a[0], b[0], a[1], b[1])
    };
    let mut nodes = 1;
    let mut heap = BinaryHeap::new();
    heap.push(Node { bound: rect(-n, n, -n, n), i0: -n, i1: n, j0: -n, j1: n });
    while let Some(node) = heap.pop() {
        if node.bound > best.phi {
            break;
        }
        let (xs, nx) = halves(node.i0, node.i1);
        let (ys, ny) = halves(node.j0, node.j1);
        for &(j0, j1) in &ys[..ny] {
            for &(i0, i1) in &xs[..nx] {
                if i0 == i1 && j0 == j1 {
                    // A point: its Phi, not a bound (the incumbent is already in).
                    if lattice.point(i0, j0) != incumbent.position || incumbent.rank != rank {
                        visit(i0, j0, &mut best);
                    }
                    continue;
                }
                let b = rect(i0, i1, j0, j1);
                nodes += 1;
                if b <= best.phi {
                    heap.push(Node { bound: b, i0, i1, j0, j1 });
                }
            }
        }
    }
    (best, nodes)
}

impl Estimator for BranchAndBound {
    fn name(&self) -> &'static str {
        BranchAndBoundParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        // Exhaustive's window and lattices, computed the same way.
        let half = p.window_scale * input.sigma_in;
        let mut resolution = p.resolution_in;
        let side_max = ((p.max_points as f64).sqrt().floor() as i64 - 1) / 2;
        let mut n = (half / resolution).floor() as i64;
        if n > side_max {
            n = side_max.max(1);
            resolution = half / n as f64;
        }
        let (mut search, phi0) = Search::start(input, resolution)?;
        let m = (resolution / p.refine_in).round() as i64;
        let reach = n as f64 * resolution + resolution;
        // Heading as an outer loop over rotated scans (INS heading first).
        let heading = heading_frame(input.criterion);
        let offsets = heading.map_or_else(
            || vec![0.0],
            |h| heading_lattice(p.heading_window_scale * h.sigma_deg, p.heading_resolution_deg),
        );
        let scans: Vec<PreparedScan> =
            heading.map_or_else(Vec::new, |h| offsets[1..].iter().map(|&d| h.scan_at(d)).collect());
        let rotated: Vec<Box<dyn Criterion + '_>> = scans.iter().filter_map(|s| input.criterion.on_scan(s)).collect();
        let criteria: Vec<&dyn Criterion> =
            std::iter::once(input.criterion).chain(rotated.iter().map(|c| &**c)).collect();
        let bounds: Vec<Option<HeightBound<'_>>> =
            criteria.iter().map(|c| height_bound(*c, input.start, reach)).collect();
        let coarse_lattice = Lattice { centre: input.start, spacing: resolution, n };
        let mut coarse = Best { position: input.start, phi: phi0, distance: 0.0, rank: 0, order: -1 };
        let mut nodes = 0;
        for (rank, c) in criteria.iter().enumerate() {
            let (best, k) = search_lattice(*c, rank, coarse_lattice, input.start, coarse, bounds[rank].as_ref());
            coarse = best;
            nodes += k;
        }
        search.record(coarse.position, coarse.phi, resolution);
        let rank = coarse.rank;
        let fine = if m > 1 {
            let lattice = Lattice { centre: coarse.position, spacing: resolution / m as f64, n: m };
            let best = Best { order: -1, ..coarse };
            let (fine, k) = search_lattice(criteria[rank], rank, lattice, input.start, best, bounds[rank].as_ref());
            nodes += k;
            fine
        } else {
            coarse
        };
        if fine.position != coarse.position {
            search.record(fine.position, fine.phi, resolution / m as f64);
        }
        if heading.is_none() {
            return Ok(search.finish(fine.position, fine.phi, nodes, Status::Converged, None));
        }
        search.add_evaluations(rotated.iter().map(|c| c.evaluations()).sum());
        let mut e = search.finish_unchecked(fine.position, fine.phi, nodes, Status::Converged);
        assess(criteria[rank], &mut e, &Checks::DEFAULT, true);
        e.heading = Some(HeadingEstimate { offset_deg: offsets[rank], variance_deg2: None });
        Ok(e)
    }
}

/// The height bound over positions within `reach` (inches, per axis) of
/// `centre`, where the criterion is a framed `height` criterion.
fn height_bound<'a>(criterion: &'a dyn Criterion, centre: [f64; 2], reach: f64) -> Option<HeightBound<'a>> {
    let view = criterion.frame()?;
    if view.residual != ResidualKind::Height {
        return None;
    }
    HeightBound::new(&view, centre[0] - reach, centre[0] + reach, centre[1] - reach, centre[1] + reach)
}

#[cfg(test)]
mod tests;
