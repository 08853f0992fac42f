//! `exhaustive`: Phi everywhere in a window, the global-minimum bound.

use crate::core::{
    Criterion, Estimate, Estimator, EstimatorError, EstimatorParams, HeadingEstimate, ParamError, SearchInput, Status,
};
use crate::heading::{heading_frame, heading_lattice};
use crate::search::{in_range, positive, Search};
use crate::uncertainty::{assess, Checks};
use serde::{Deserialize, Serialize};
use terrain_sim::PreparedScan;

/// Parameters of [`Exhaustive`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExhaustiveParams {
    /// Half-width of the window around the start as a multiple of the input
    /// sigma (default 3).
    pub window_scale: f64,
    /// Spacing of the window's grid, inches (default 1).
    pub resolution_in: f64,
    /// Spacing of the local grid around the best window point, inches
    /// (default 0.25); equal to `resolution_in` for no refinement.
    pub refine_in: f64,
    /// Most window points; a wider window is sampled more coarsely so that
    /// it fits (default 250000).
    pub max_points: u64,
    /// With a heading search: headings within +- this many INS heading
    /// sigmas of the INS heading (default 3).
    pub heading_window_scale: f64,
    /// With a heading search: the heading lattice's spacing, degrees (default 0.25).
    pub heading_resolution_deg: f64,
}

impl Default for ExhaustiveParams {
    fn default() -> Self {
        ExhaustiveParams {
            window_scale: 3.0,
            resolution_in: 1.0,
            refine_in: 0.25,
            max_points: 250_000,
            heading_window_scale: 3.0,
            heading_resolution_deg: 0.25,
        }
    }
}

impl EstimatorParams for ExhaustiveParams {
    const NAME: &'static str = "exhaustive";
    const DESCRIPTION: &'static str =
        "Phi on every point of a +-window_scale sigma window at resolution_in, then a refine_in grid around the best: the global-minimum bound";
    // A 1 in window grid refined at 0.25 in.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.2);
    const HEADING: bool = true;
    type Estimator = Exhaustive;

    fn check(&self) -> Result<Exhaustive, ParamError> {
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
        // The refine grid at the given resolution (at any sigma) fits max_points too.
        let m = (self.resolution_in / self.refine_in).round();
        if (2.0 * m + 1.0).powi(2) > self.max_points as f64 {
            return Err(ParamError::new(
                Self::NAME,
                "refine_in",
                format!(
                    "resolution_in / refine_in = {m} gives a refine grid of more than max_points = {} points",
                    self.max_points
                ),
            ));
        }
        Ok(Exhaustive { params: self.clone() })
    }
}

impl ExhaustiveParams {
    /// Validation at an input sigma, before anything runs: the window's
    /// points are capped by `max_points` (a wider window is sampled more
    /// coarsely), but the refine grid spans one coarsened spacing at
    /// `refine_in`, so at a large sigma it would grow without bound; it
    /// must fit `max_points` too. Computes the spacing as
    /// [`Exhaustive::estimate`] does.
    pub fn check_sigma(&self, sigma_in: f64) -> Result<(), ParamError> {
        let half = self.window_scale * sigma_in;
        let side_max = (((self.max_points as f64).sqrt().floor() - 1.0) / 2.0).floor();
        let n = (half / self.resolution_in).floor();
        let resolution = if n > side_max { half / side_max.max(1.0) } else { self.resolution_in };
        let m = (resolution / self.refine_in).round();
        let points = (2.0 * m + 1.0).powi(2);
        if points.is_nan() || points > self.max_points as f64 {
            return Err(ParamError::new(
                Self::NAME,
                "refine_in",
                format!(
                    "at sigma {sigma_in} in the window is sampled every {resolution:.4} in, so its refine grid at refine_in = {} would have {points:.3e} points, more than max_points = {}; raise refine_in or lower the sigma",
                    self.refine_in, self.max_points
                ),
            ));
        }
        Ok(())
    }
}

/// Brute force (SPEC 8): Phi at every point `start + (i, j) * resolution_in`
/// with `|i|, |j| <= n` and `n = floor(window_scale * sigma / resolution_in)`,
/// then at every point of a `refine_in` grid spanning one `resolution_in`
/// around the best. Ties go to the point nearest the start (then the first
/// in row order), so a plateau of the piecewise-constant range criterion
/// resolves toward the INS position. If `(2n + 1)^2` exceeds `max_points`
/// the spacing grows until it fits.
///
/// Evaluations: `(2n + 1)^2 + (2m + 1)^2 - 1` with `m = round(resolution / refine)`.
///
/// With a heading search (the criterion's frame carries a
/// [`HeadingFrame`](crate::HeadingFrame) with `sigma_deg > 0`), heading is an
/// outer loop over rotated scans as in `branch-and-bound`: the window is
/// searched at the INS heading, then at the offsets `-d, +d, -2d, ...`
/// (`d = heading_resolution_deg`, out to `heading_window_scale` sigmas); a
/// later heading's best wins with a smaller Phi, or an equal one nearer the
/// start (branch-and-bound's order); the refine grid is searched at
/// the winning heading, whose offset is the estimate's `heading`. Phi, the
/// covariance and the checks are those at that heading; the evaluations
/// count every heading's, `(2n + 1)^2` per extra heading.
#[derive(Debug, Clone, PartialEq)]
pub struct Exhaustive {
    params: ExhaustiveParams,
}

impl Exhaustive {
    /// The validated parameters.
    pub fn params(&self) -> &ExhaustiveParams {
        &self.params
    }
}

/// The best point of the square grid `centre + (i, j) spacing`, `|i|, |j| <= n`,
/// starting from `best` (already evaluated), with ties to the point nearest
/// `anchor`; `phi(p, bound)` evaluates the criterion, and may answer `+inf`
/// where Phi is above `bound` (the best so far), as `Search::phi_at_most` does.
fn scan_square(
    phi: impl Fn([f64; 2], f64) -> f64,
    centre: [f64; 2],
    spacing: f64,
    n: i64,
    anchor: [f64; 2],
    mut best: ([f64; 2], f64),
) -> ([f64; 2], f64) {
    let distance = |p: [f64; 2]| (p[0] - anchor[0]).hypot(p[1] - anchor[1]);
    for j in -n..=n {
        for i in -n..=n {
            let p = [centre[0] + i as f64 * spacing, centre[1] + j as f64 * spacing];
            if p == best.0 {
                continue;
            }
            // Above the best it loses whatever its exact value.
            let g = phi(p, best.1);
            if g < best.1 || (g == best.1 && distance(p) < distance(best.0)) {
                best = (p, g);
            }
        }
    }
    best
}

impl Estimator for Exhaustive {
    fn name(&self) -> &'static str {
        ExhaustiveParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let half = p.window_scale * input.sigma_in;
        let mut resolution = p.resolution_in;
        let side_max = ((p.max_points as f64).sqrt().floor() as i64 - 1) / 2;
        let mut n = (half / resolution).floor() as i64;
        if n > side_max {
            n = side_max.max(1);
            resolution = half / n as f64;
        }
        let (mut search, phi0) = Search::start(input, resolution)?;
        let mut coarse =
            scan_square(|x, b| search.phi_at_most(x, b), input.start, resolution, n, input.start, (input.start, phi0));
        // Heading as an outer loop over rotated scans (INS heading first).
        let heading = heading_frame(input.criterion);
        let offsets = heading.map_or_else(
            || vec![0.0],
            |h| heading_lattice(p.heading_window_scale * h.sigma_deg, p.heading_resolution_deg),
        );
        let scans: Vec<PreparedScan> =
            heading.map_or_else(Vec::new, |h| offsets[1..].iter().map(|&d| h.scan_at(d)).collect());
        let rotated: Vec<Box<dyn Criterion + '_>> = scans.iter().filter_map(|s| input.criterion.on_scan(s)).collect();
        let distance = |p: [f64; 2]| (p[0] - input.start[0]).hypot(p[1] - input.start[1]);
        let mut rank = 0;
        for (k, c) in rotated.iter().enumerate() {
            let at = |x: [f64; 2], bound: f64| c.value_at_most(x, bound).map_or(f64::INFINITY, |e| e.phi);
            let p0 = c.value(input.start).phi;
            let best = scan_square(at, input.start, resolution, n, input.start, (input.start, p0));
            if best.1 < coarse.1 || (best.1 == coarse.1 && distance(best.0) < distance(coarse.0)) {
                (coarse, rank) = (best, k + 1);
            }
        }
        search.record(coarse.0, coarse.1, resolution);
        let m = (resolution / p.refine_in).round() as i64;
        let fine = match (m > 1, rank) {
            (false, _) => coarse,
            (true, 0) => {
                scan_square(|x, b| search.phi_at_most(x, b), coarse.0, resolution / m as f64, m, input.start, coarse)
            }
            (true, r) => {
                let c = &rotated[r - 1];
                scan_square(
                    |x, b| c.value_at_most(x, b).map_or(f64::INFINITY, |e| e.phi),
                    coarse.0,
                    resolution / m as f64,
                    m,
                    input.start,
                    coarse,
                )
            }
        };
        if fine.0 != coarse.0 {
            search.record(fine.0, fine.1, resolution / m as f64);
        }
        if heading.is_none() {
            return Ok(search.finish(fine.0, fine.1, 2, Status::Converged, None));
        }
        search.add_evaluations(rotated.iter().map(|c| c.evaluations()).sum());
        let mut e = search.finish_unchecked(fine.0, fine.1, 2, Status::Converged);
        let best: &dyn Criterion = if rank == 0 { input.criterion } else { &*rotated[rank - 1] };
        assess(best, &mut e, &Checks::DEFAULT, true);
        e.heading = Some(HeadingEstimate { offset_deg: offsets[rank], variance_deg2: None });
        Ok(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_refine_grid_fits_max_points_at_every_sigma() {
        let p = ExhaustiveParams::default();
        assert!(p.check_sigma(12.0).is_ok() && p.check_sigma(5000.0).is_ok());
        let e = p.check_sigma(1e6).unwrap_err();
        assert_eq!(e.param, "refine_in");
        assert!(e.rule.contains("max_points = 250000"), "{}", e.rule);
        assert!(ExhaustiveParams { refine_in: 0.0001, ..Default::default() }.check().is_err());
    }

    #[test]
    fn refine_must_not_exceed_resolution() {
        let e = ExhaustiveParams { refine_in: 2.0, ..Default::default() }.check().unwrap_err();
        assert_eq!(e.param, "refine_in");
        assert_eq!(
            ExhaustiveParams { window_scale: 0.0, ..Default::default() }.check().unwrap_err().param,
            "window_scale"
        );
    }
}
