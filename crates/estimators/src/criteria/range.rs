//! The range criterion, Eq. 3.10.

use super::DropoutPolicy;
use crate::core::{Criterion, Evaluation};
use nalgebra::Vector3;
use std::cell::{Cell, RefCell};
use terrain_sim::{PreparedScan, Ranging, Terrain};

/// `Phi(p) = sum_i (R_i - Rhat_i(p))^2` (Eq. 3.10): the stored `map` is
/// re-ranged from `(x, y, z_in)` with the scan's own ranging method
/// (`march`, `exact` or `exact-bilinear`), and only beams present in both the
/// measurement and the prediction count.
///
/// Under [`DropoutPolicy::MeanScaled`] the sum is multiplied by
/// `beams_in_frame / beams_used`; under [`DropoutPolicy::PlainSum`] it is the
/// thesis's plain sum. With no usable beam Phi is infinite.
///
/// ```
/// use estimators::{Criterion, DropoutPolicy, RangeCriterion};
/// use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
/// let map = TerrainSpec::default().build().unwrap();
/// let pose = Pose::reference();
/// let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
/// let measured = scan.ranges(&map, pose.position());
/// let phi = RangeCriterion::new(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
/// assert_eq!(phi.value([pose.x_in, pose.y_in]).phi, 0.0);
/// assert!(phi.value([pose.x_in + 6.0, pose.y_in]).phi > 0.0);
/// assert_eq!(phi.evaluations(), 2);
/// ```
pub struct RangeCriterion<'a> {
    map: &'a Terrain,
    scan: &'a PreparedScan,
    measured: &'a [Option<f64>],
    z_in: f64,
    dropouts: DropoutPolicy,
    predicted: RefCell<Vec<Option<f64>>>,
    /// Range blocks of rows on rayon's threads ([`RangeCriterion::in_parallel`]).
    parallel: bool,
    evaluations: Cell<u64>,
}

/// Pattern rows ranged and summed on their own by [`RangeCriterion::in_parallel`]
/// (an ERIM frame's 128 rows make 32 blocks).
pub const ROWS_PER_BLOCK: usize = 4;

impl<'a> RangeCriterion<'a> {
    /// The criterion for one measured frame.
    ///
    /// # Panics
    /// If `measured.len()` differs from the number of beams in `scan`.
    pub fn new(
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
    ) -> Self {
        assert_eq!(measured.len(), scan.len(), "one measured range per beam");
        RangeCriterion {
            map,
            scan,
            measured,
            z_in,
            dropouts,
            predicted: RefCell::new(vec![None; scan.len()]),
            parallel: false,
            evaluations: Cell::new(0),
        }
    }

    /// The same criterion with [`value`](Criterion::value) ranged and
    /// summed in parallel: each block of [`ROWS_PER_BLOCK`] pattern rows is
    /// ranged and its squared residuals summed on its own (on rayon's
    /// threads), then the block sums are added in block order. The blocks
    /// do not depend on the number of threads, so Phi is the same, bit for
    /// bit, for any thread count; it is not the serial sum's bits (the
    /// additions are grouped differently; they agree to rounding). For a
    /// single correction that is the unit of work; sweeps parallelise over
    /// trials instead. `value_at_most` then evaluates in full; the residuals
    /// stay serial.
    pub fn in_parallel(self) -> Self {
        RangeCriterion { parallel: true, ..self }
    }

    /// The sum of squared residuals and the beams used, blocks of rows
    /// ranged and summed in parallel, the block sums added in order.
    fn sum_in_parallel(&self, xy: [f64; 2]) -> (f64, usize) {
        use rayon::prelude::*;
        let position = Vector3::new(xy[0], xy[1], self.z_in);
        let block = ROWS_PER_BLOCK * self.scan.row_len();
        let (map, scan) = (self.map, self.scan);
        let mut predicted = self.predicted.borrow_mut();
        let blocks: Vec<(f64, usize)> = predicted
            .par_chunks_mut(block)
            .zip(self.measured.par_chunks(block))
            .enumerate()
            .map(|(k, (predicted, measured))| {
                scan.range_from_row(map, position, k * ROWS_PER_BLOCK, predicted);
                let (mut sum, mut used) = (0.0, 0usize);
                for (m, p) in measured.iter().zip(predicted.iter()) {
                    if let (Some(m), Some(p)) = (m, p) {
                        let r = m - p;
                        sum += r * r;
                        used += 1;
                    }
                }
                (sum, used)
            })
            .collect();
        blocks.iter().fold((0.0, 0), |(s, n), &(bs, bn)| (s + bs, n + bn))
    }

    /// Re-ranges the map from `xy` and calls `visit(i, R_i - Rhat_i)` for every
    /// usable beam; returns the number of usable beams.
    fn for_each_residual(&self, xy: [f64; 2], mut visit: impl FnMut(usize, f64)) -> usize {
        self.evaluations.set(self.evaluations.get() + 1);
        let mut predicted = self.predicted.borrow_mut();
        self.scan.ranges_into(self.map, Vector3::new(xy[0], xy[1], self.z_in), &mut predicted);
        let mut used = 0;
        for (i, (m, p)) in self.measured.iter().zip(predicted.iter()).enumerate() {
            if let (Some(m), Some(p)) = (m, p) {
                visit(i, m - p);
                used += 1;
            }
        }
        used
    }

    fn scale(&self, used: usize) -> Option<f64> {
        match self.dropouts {
            DropoutPolicy::MeanScaled => super::mean_scale(self.scan.len(), used),
            DropoutPolicy::PlainSum => (used > 0).then_some(1.0),
        }
    }
}

impl Criterion for RangeCriterion<'_> {
    fn name(&self) -> &'static str {
        "range"
    }

    fn value(&self, xy: [f64; 2]) -> Evaluation {
        let (sum, used) = if self.parallel {
            self.evaluations.set(self.evaluations.get() + 1);
            self.sum_in_parallel(xy)
        } else {
            let mut sum = 0.0;
            let used = self.for_each_residual(xy, |_, r| sum += r * r);
            (sum, used)
        };
        Evaluation { phi: self.scale(used).map_or(f64::INFINITY, |s| s * sum), beams: used }
    }

    /// Ranges the frame a pattern row at a time and stops as soon as the
    /// partial sum of squares exceeds `bound`: the terms are non-negative
    /// and the mean scale is at least 1, so Phi would too. Otherwise the
    /// same sum in the same order as [`value`](Criterion::value).
    fn value_at_most(&self, xy: [f64; 2], bound: f64) -> Option<Evaluation> {
        if self.parallel {
            return Some(self.value(xy));
        }
        self.evaluations.set(self.evaluations.get() + 1);
        let mut predicted = self.predicted.borrow_mut();
        let position = Vector3::new(xy[0], xy[1], self.z_in);
        let row_len = self.scan.row_len();
        let (mut sum, mut used) = (0.0, 0usize);
        for row in 0..self.scan.row_count() {
            self.scan.range_rows(self.map, position, row..row + 1, &mut predicted);
            let beams = row * row_len..((row + 1) * row_len).min(self.measured.len());
            for (m, p) in self.measured[beams.clone()].iter().zip(&predicted[beams]) {
                if let (Some(m), Some(p)) = (m, p) {
                    let r = m - p;
                    sum += r * r;
                    used += 1;
                }
            }
            if sum > bound {
                return None;
            }
        }
        Some(Evaluation { phi: self.scale(used).map_or(f64::INFINITY, |s| s * sum), beams: used })
    }

    /// No analytic gradient: the re-ranged prediction has none. Asking
    /// evaluates nothing, so it does not count as an evaluation.
    fn gradient(&self, _xy: [f64; 2]) -> Option<[f64; 2]> {
        None
    }

    fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
        let mut out = vec![0.0; self.scan.len()];
        let used = self.for_each_residual(xy, |i, r| out[i] = r);
        let root = self.scale(used).map_or(0.0, f64::sqrt);
        out.iter_mut().for_each(|r| *r *= root);
        out
    }

    fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }

    /// True for `march` and `exact` ranging on the blocky map, false for
    /// `exact-bilinear`.
    fn is_piecewise_constant(&self) -> bool {
        self.scan.ranging() != Ranging::ExactBilinear
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::generators::FlatTerrain;
    use terrain_sim::{Pose, ScanPattern, Scanner, TerrainSpec};

    fn frame(ranging: Ranging) -> (Terrain, PreparedScan, Vec<Option<f64>>) {
        let map = TerrainSpec::default().build().unwrap();
        let pose = Pose::reference();
        let scan = Scanner::new(ScanPattern::thesis(), ranging).prepare(&pose);
        let measured = scan.ranges(&map, pose.position());
        (map, scan, measured)
    }

    #[test]
    fn phi_is_zero_at_the_truth_and_positive_one_cell_away() {
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let (map, scan, measured) = frame(ranging);
            let c = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::MeanScaled);
            assert_eq!(c.value([150.0, -303.125]), Evaluation { phi: 0.0, beams: 385 });
            assert!(c.value([156.0, -303.125]).phi > 1.0, "{ranging:?}");
            assert_eq!(c.is_piecewise_constant(), ranging != Ranging::ExactBilinear);
        }
    }

    #[test]
    fn residuals_square_to_phi_and_have_one_entry_per_beam() {
        let (map, scan, measured) = frame(Ranging::Exact);
        let c = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::MeanScaled);
        let r = c.residuals([153.0, -301.0]);
        assert_eq!(r.len(), 385);
        let phi = c.value([153.0, -301.0]).phi;
        assert!((r.iter().map(|r| r * r).sum::<f64>() - phi).abs() < 1e-9 * phi);
        assert_eq!(c.evaluations(), 2);
        assert_eq!(c.gradient([153.0, -301.0]), None);
        assert_eq!(c.evaluations(), 2);
    }

    #[test]
    fn dropouts_are_skipped_and_scaled_under_mean_scaled_only() {
        let (map, scan, mut measured) = frame(Ranging::March);
        let xy = [152.0, -305.0];
        let full = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::PlainSum).value(xy);
        let r = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::PlainSum).residuals(xy);
        for m in measured.iter_mut().take(85) {
            *m = None;
        }
        let kept: f64 = r[85..].iter().map(|r| r * r).sum();
        let plain = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::PlainSum).value(xy);
        let scaled = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::MeanScaled).value(xy);
        assert_eq!(full.beams, 385);
        assert_eq!((plain.beams, scaled.beams), (300, 300));
        assert!((plain.phi - kept).abs() < 1e-9);
        assert!((scaled.phi - kept * 385.0 / 300.0).abs() < 1e-9);
    }

    /// The early exit answers `None` only where Phi is above the bound, and
    /// otherwise Phi bit for bit, for every ranging and both dropout policies.
    #[test]
    fn value_at_most_is_value_or_a_proof_that_it_is_above() {
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let (map, scan, mut measured) = frame(ranging);
            measured.iter_mut().step_by(7).for_each(|m| *m = None);
            for dropouts in [DropoutPolicy::MeanScaled, DropoutPolicy::PlainSum] {
                let c = RangeCriterion::new(&map, &scan, &measured, -120.0, dropouts);
                let (mut exits, mut kept) = (0, 0);
                for i in 0..60 {
                    let xy = [150.0 + (i % 10) as f64 * 1.7 - 8.0, -303.125 + (i / 10) as f64 * 2.3 - 6.0];
                    let full = c.value(xy);
                    for bound in [0.0, full.phi * 0.5, full.phi, full.phi * 1.01, f64::INFINITY] {
                        match c.value_at_most(xy, bound) {
                            None => {
                                assert!(full.phi > bound, "{ranging:?} {xy:?}: exited below the bound");
                                exits += 1;
                            }
                            Some(e) => {
                                assert_eq!((e.phi.to_bits(), e.beams), (full.phi.to_bits(), full.beams));
                                kept += 1;
                            }
                        }
                    }
                }
                assert!(exits > 0 && kept > 0, "{ranging:?}: {exits} exits, {kept} kept");
                assert_eq!(c.evaluations(), 60 * 6);
            }
        }
    }

    #[test]
    fn no_usable_beam_gives_infinite_phi() {
        let map = FlatTerrain { rows: 10, cols: 10, ..Default::default() }.generate().unwrap();
        let pose = Pose::level(30.0, -30.0, -120.0);
        let scan = Scanner::new(ScanPattern::thesis(), Ranging::Exact).prepare(&pose);
        let measured = vec![Some(100.0); scan.len()];
        let c = RangeCriterion::new(&map, &scan, &measured, -120.0, DropoutPolicy::MeanScaled);
        assert_eq!(c.value([5000.0, 5000.0]), Evaluation { phi: f64::INFINITY, beams: 0 });
        assert!(c.residuals([5000.0, 5000.0]).iter().all(|&r| r == 0.0));
    }
}
