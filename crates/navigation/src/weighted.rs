//! The variance-weighted height criterion of a map built while walking.
//!
//! As the `height` criterion ([`estimators::HeightCriterion`]): each
//! measured range becomes a point at the hypothesised position, its
//! residual `r_i = tip altitude - h(tip)` against the built map's bilinear
//! surface, and beams whose tip falls where the surface has a hole (a cell
//! with too few observations) are left out. Here each residual is weighted
//! by how well the map knows the altitude it is compared with: `w_i = 1 /
//! max(P_i, VARIANCE_FLOOR_IN2)`, `P_i = sum_j b_j P_j` the four cells'
//! filtered (Kalman) variances `P_j` interpolated with the bilinear
//! weights `b_j` of the altitude (not `sum_j b_j^2 P_j`, the variance of
//! the interpolate of independent cells, which would favour tips between
//! cell centres on a uniformly known map), and
//!
//! ```text
//! Phi = beams_in_frame * sum_i w_i r_i^2 / sum_i w_i
//! ```
//!
//! a weighted mean scaled as the height criterion's mean scaling: with
//! equal variances everywhere it is the height criterion's Phi exactly, so
//! comparing the two isolates the weighting. The weights move with the
//! position, so there is no analytic gradient (`None`: estimators that
//! need one use differences).

use estimators::{Criterion, Evaluation};
use std::cell::Cell;
use terrain_sim::terrain::bilinear_axis;
use terrain_sim::{PreparedScan, Terrain};

/// The smallest variance a weight divides by, square inches (a cell
/// observed very often has a filtered variance near 0).
pub const VARIANCE_FLOOR_IN2: f64 = 1e-6;

/// One measured beam: the tip's horizontal offset in grid units and its altitude.
#[derive(Debug, Clone, Copy)]
struct BeamPoint {
    dc: f64,
    dr: f64,
    altitude_in: f64,
}

/// The variance-weighted height criterion over a map window.
pub struct WeightedHeightCriterion<'a> {
    map: &'a Terrain,
    /// Each cell's filtered variance, square inches, in the map's row-major order (NaN over a hole).
    variance_in2: &'a [f64],
    beams: Vec<BeamPoint>,
    beams_in_frame: usize,
    evaluations: Cell<u64>,
}

impl<'a> WeightedHeightCriterion<'a> {
    /// The criterion for one measured frame against `map` (holes where
    /// cells are left out) with each cell's variance in `variance_in2`.
    ///
    /// # Panics
    /// If `measured` has not one range per beam of `scan`, or
    /// `variance_in2` not one value per cell of `map`.
    pub fn new(
        map: &'a Terrain,
        variance_in2: &'a [f64],
        scan: &PreparedScan,
        measured: &[Option<f64>],
        z_in: f64,
    ) -> Self {
        assert_eq!(measured.len(), scan.len(), "one measured range per beam");
        assert_eq!(variance_in2.len(), map.rows() * map.cols(), "one variance per cell");
        let inv_cell = map.cell_in().recip();
        let beams = scan
            .rays()
            .iter()
            .zip(measured)
            .filter_map(|(ray, m)| {
                m.map(|r| {
                    let offset = ray.at(r);
                    BeamPoint { dc: offset.x * inv_cell, dr: -offset.y * inv_cell, altitude_in: -(z_in + offset.z) }
                })
            })
            .collect();
        WeightedHeightCriterion { map, variance_in2, beams, beams_in_frame: scan.len(), evaluations: Cell::new(0) }
    }

    /// Altitude and its variance at grid point `(c, r)`; `None` off the map or over a hole.
    fn sample(&self, c: f64, r: f64) -> Option<(f64, f64)> {
        let (rows, cols) = (self.map.rows(), self.map.cols());
        if !(c >= 0.0 && r >= 0.0 && c < cols as f64 && r < rows as f64) {
            return None;
        }
        let (i0, i1, u, _) = bilinear_axis(c - 0.5, cols);
        let (j0, j1, v, _) = bilinear_axis(r - 0.5, rows);
        let alt = self.map.altitudes();
        let mut h = 0.0;
        let mut var = 0.0;
        for (j, i, b) in
            [(j0, i0, (1.0 - u) * (1.0 - v)), (j0, i1, u * (1.0 - v)), (j1, i0, (1.0 - u) * v), (j1, i1, u * v)]
        {
            let k = j * cols + i;
            // As the height criterion: a hole anywhere in the four cells makes the sample a hole.
            h += alt[k] * b;
            var += self.variance_in2[k] * b;
        }
        (!h.is_nan() && !var.is_nan()).then_some((h, var))
    }

    /// Calls `visit(k, r_k, w_k)` for every measured beam whose tip lies on the map; returns the sum of the weights.
    fn for_each_residual(&self, xy: [f64; 2], mut visit: impl FnMut(usize, f64, f64)) -> (usize, f64) {
        let inv_cell = self.map.cell_in().recip();
        let (c0, r0) = ((xy[0] - self.map.x0_in()) * inv_cell, (self.map.y0_in() - xy[1]) * inv_cell);
        let (mut used, mut weights) = (0, 0.0);
        for (i, b) in self.beams.iter().enumerate() {
            if let Some((h, var)) = self.sample(c0 + b.dc, r0 + b.dr) {
                let w = 1.0 / var.max(VARIANCE_FLOOR_IN2);
                visit(i, b.altitude_in - h, w);
                used += 1;
                weights += w;
            }
        }
        (used, weights)
    }

    fn count(&self) {
        self.evaluations.set(self.evaluations.get() + 1);
    }
}

impl Criterion for WeightedHeightCriterion<'_> {
    fn name(&self) -> &'static str {
        "height"
    }

    fn value(&self, xy: [f64; 2]) -> Evaluation {
        self.count();
        let mut sum = 0.0;
        let (used, weights) = self.for_each_residual(xy, |_, r, w| sum += w * r * r);
        let phi = if used > 0 { self.beams_in_frame as f64 * sum / weights } else { f64::INFINITY };
        Evaluation { phi, beams: used }
    }

    /// None: the weights move with the position.
    fn gradient(&self, _xy: [f64; 2]) -> Option<[f64; 2]> {
        None
    }

    /// Per measured beam, `sqrt(beams_in_frame w_i / sum w) r_i` (0 off the map), so Phi is their sum of squares.
    fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
        self.count();
        let mut out = vec![0.0; self.beams.len()];
        let (used, weights) = self.for_each_residual(xy, |k, r, w| out[k] = r * w.sqrt());
        let root = if used > 0 { (self.beams_in_frame as f64 / weights).sqrt() } else { 0.0 };
        out.iter_mut().for_each(|r| *r *= root);
        out
    }

    fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }

    /// False: the bilinear map is continuous.
    fn is_piecewise_constant(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use estimators::HeightCriterion;
    use terrain_sim::generators::FbmTerrain;
    use terrain_sim::{Pose, Ranging, ScanPattern, Scanner};

    fn frame(map: &Terrain) -> (Pose, PreparedScan, Vec<Option<f64>>) {
        let (x0, x1, y0, y1) = map.extent_in();
        let pose = Pose::level(0.5 * (x0 + x1), 0.5 * (y0 + y1), -120.0);
        let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
        let measured = scan.ranges(map, pose.position());
        (pose, scan, measured)
    }

    #[test]
    fn with_equal_variances_it_is_the_height_criterion() {
        let map = FbmTerrain { rows: 96, cols: 96, ..Default::default() }.generate().unwrap();
        let (pose, scan, measured) = frame(&map);
        let var = vec![0.7; map.rows() * map.cols()];
        let weighted = WeightedHeightCriterion::new(&map, &var, &scan, &measured, pose.z_in);
        let plain = HeightCriterion::new(&map, &scan, &measured, pose.z_in);
        for d in [[0.0, 0.0], [3.5, -2.0], [-7.25, 4.5]] {
            let xy = [pose.x_in + d[0], pose.y_in + d[1]];
            let (a, b) = (weighted.value(xy), plain.value(xy));
            assert_eq!(a.beams, b.beams);
            assert!((a.phi - b.phi).abs() <= 1e-9 * b.phi.max(1.0), "{d:?}: {} vs {}", a.phi, b.phi);
            let ssq: f64 = weighted.residuals(xy).iter().map(|r| r * r).sum();
            assert!((ssq - a.phi).abs() <= 1e-9 * a.phi.max(1.0), "residuals {ssq} vs phi {}", a.phi);
        }
        assert!(weighted.value([pose.x_in, pose.y_in]).phi < 1e-12, "zero at the truth");
        assert_eq!(weighted.evaluations(), 7);
    }

    #[test]
    fn a_badly_known_cell_counts_less_and_holes_are_left_out() {
        let truth = FbmTerrain { rows: 96, cols: 96, ..Default::default() }.generate().unwrap();
        let (pose, scan, measured) = frame(&truth);
        // A map wrong by 5 in over the half of the window to the right of the vehicle (rows < 48 are at larger y), well known on the other.
        let cols = truth.cols();
        let alt: Vec<f64> =
            truth.altitudes().iter().enumerate().map(|(k, h)| h + if k / cols < 48 { 5.0 } else { 0.0 }).collect();
        let map = Terrain::from_rows(truth.rows(), cols, truth.cell_in(), truth.x0_in(), truth.y0_in(), alt);
        let equal = vec![1.0; alt_len(&map)];
        let unsure: Vec<f64> = (0..alt_len(&map)).map(|k| if k / cols < 48 { 100.0 } else { 1.0 }).collect();
        let at = [pose.x_in, pose.y_in];
        let phi_equal = WeightedHeightCriterion::new(&map, &equal, &scan, &measured, pose.z_in).value(at).phi;
        let phi_unsure = WeightedHeightCriterion::new(&map, &unsure, &scan, &measured, pose.z_in).value(at).phi;
        assert!(phi_unsure < 0.2 * phi_equal, "the wrong, unsure half weighs less: {phi_unsure} vs {phi_equal}");
        // A hole (NaN variance) drops the beams over it.
        let holes: Vec<f64> = (0..alt_len(&map)).map(|k| if k / cols < 48 { f64::NAN } else { 1.0 }).collect();
        let c = WeightedHeightCriterion::new(&map, &holes, &scan, &measured, pose.z_in);
        let all = WeightedHeightCriterion::new(&map, &equal, &scan, &measured, pose.z_in);
        let (e, a) = (c.value(at), all.value(at));
        assert!(e.beams < a.beams && e.beams > 0, "{} of {}", e.beams, a.beams);
        assert!(e.phi < 1e-9, "only the other half, which is the truth: {}", e.phi);
    }

    fn alt_len(t: &Terrain) -> usize {
        t.rows() * t.cols()
    }
}
