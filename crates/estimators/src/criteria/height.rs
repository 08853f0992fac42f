//! The height criterion: measured points against the interpolated map.

use crate::core::{Criterion, Evaluation};
use std::cell::Cell;
use terrain_sim::{PreparedScan, Terrain};

/// One measured beam, reduced to what the criterion needs: the horizontal
/// offset of its tip from the vehicle and the tip's altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BeamPoint {
    /// Horizontal offset of the tip from the vehicle in grid columns (x / cell).
    dc: f64,
    /// ... and in grid rows (-y / cell).
    dr: f64,
    /// The tip's altitude, inches.
    altitude_in: f64,
}

/// Each measured range turned into a point at the hypothesised position,
/// `tip = (x, y, z_in) + origin_i + R_i direction_i`, compared with the
/// bilinear map: residual `r_i = -tip_z - h(tip_x, tip_y)`, Phi the sum of
/// squares over the beams whose tip lies on the map, times
/// `beams_in_frame / beams_used` (the same mean scaling as the range
/// criterion's default). Measured dropouts are left out; with no usable beam
/// Phi is infinite.
///
/// Attitude and `z_in` are known, so a tip moves 1:1 with the position and
/// its altitude does not move at all: the offsets are computed once in
/// [`new`](HeightCriterion::new) and an evaluation is one bilinear look-up per
/// beam. The gradient is analytic, `dr_i/dx = -dh/dx` at the tip.
///
/// ```
/// use estimators::{Criterion, HeightCriterion};
/// use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
/// let map = TerrainSpec::default().build().unwrap();
/// let pose = Pose::reference();
/// let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
/// let measured = scan.ranges(&map, pose.position());
/// let phi = HeightCriterion::new(&map, &scan, &measured, pose.z_in);
/// assert!(phi.value([pose.x_in, pose.y_in]).phi < 1e-12);
/// assert!(phi.gradient([pose.x_in + 3.0, pose.y_in]).is_some());
/// ```
pub struct HeightCriterion<'a> {
    map: Bilinear<'a>,
    beams: Vec<BeamPoint>,
    beams_in_frame: usize,
    /// Every cell of the map is finite (the branch-free evaluation loop).
    no_holes: bool,
    /// Sum blocks of beams on rayon's threads ([`HeightCriterion::in_parallel`]).
    parallel: bool,
    evaluations: Cell<u64>,
}

/// The map's bilinear surface, sampled in grid units: the same surface and
/// gradient as [`Terrain::altitude_bilinear_with_gradient`], with the
/// world-to-grid division done once per evaluation instead of per beam.
struct Bilinear<'a> {
    alt: &'a [f64],
    rows: usize,
    cols: usize,
    x0_in: f64,
    y0_in: f64,
    inv_cell: f64,
}

impl<'a> Bilinear<'a> {
    fn new(map: &'a Terrain) -> Self {
        Bilinear {
            alt: map.altitudes(),
            rows: map.rows(),
            cols: map.cols(),
            x0_in: map.x0_in(),
            y0_in: map.y0_in(),
            inv_cell: map.cell_in().recip(),
        }
    }

    /// Grid coordinates `(col, row)` of the vehicle at `xy`.
    #[inline]
    fn base(&self, xy: [f64; 2]) -> (f64, f64) {
        ((xy[0] - self.x0_in) * self.inv_cell, (self.y0_in - xy[1]) * self.inv_cell)
    }

    /// Altitude and `(dh/dcol, dh/drow)` at grid point `(c, r)`; `None` off
    /// the map or over a hole.
    #[inline(always)]
    fn sample(&self, c: f64, r: f64) -> Option<(f64, f64, f64)> {
        if !(c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64) {
            return None;
        }
        let (i0, i1, u, du) = terrain_sim::terrain::bilinear_axis(c - 0.5, self.cols);
        let (j0, j1, v, dv) = terrain_sim::terrain::bilinear_axis(r - 0.5, self.rows);
        let (row0, row1) = (j0 * self.cols, j1 * self.cols);
        let (h00, h10, h01, h11) = (self.alt[row0 + i0], self.alt[row0 + i1], self.alt[row1 + i0], self.alt[row1 + i1]);
        let h = h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v;
        if h.is_nan() {
            return None;
        }
        let dh_du = (h10 - h00) * (1.0 - v) + (h11 - h01) * v;
        let dh_dv = (h01 - h00) * (1.0 - u) + (h11 - h10) * u;
        Some((h, dh_du * du, dh_dv * dv))
    }
}

/// The evaluation loop's view of the map: its sizes as floats, computed
/// once per evaluation so that the per-beam work is the look-up alone.
#[derive(Clone, Copy)]
struct Lookup<'a> {
    alt: &'a [f64],
    cols: usize,
    cols_f: f64,
    rows_f: f64,
    last_col: f64,
    last_row: f64,
}

impl<'a> Lookup<'a> {
    fn new(map: &Bilinear<'a>) -> Self {
        Lookup {
            alt: map.alt,
            cols: map.cols,
            cols_f: map.cols as f64,
            rows_f: map.rows as f64,
            last_col: (map.cols - 1) as f64,
            last_row: (map.rows - 1) as f64,
        }
    }

    /// The altitude at grid point `(c, r)` on a map without holes, and
    /// whether the point is on the map. Off the map the look-up is clamped
    /// to the border (a finite value the caller ignores). Branch-free: each
    /// axis clamps its centre coordinate to `[0, n - 1]`, where the border
    /// half-cells give the local coordinate 0 as [`Bilinear::sample`]'s
    /// clamp does; the second index is then `min(i + 1, n - 1)` instead of
    /// `i`, multiplied by that 0, which changes at most the sign of a zero
    /// altitude (all cells are finite), and no square of a residual.
    #[inline(always)]
    fn height_no_holes(&self, c: f64, r: f64) -> (f64, bool) {
        let on = (c >= 0.0) & (r >= 0.0) & (c < self.cols_f) & (r < self.rows_f);
        let gx = (c - 0.5).max(0.0).min(self.last_col);
        let gy = (r - 0.5).max(0.0).min(self.last_row);
        // SAFETY: gx and gy are finite and within [0, n - 1] after the
        // clamps (max and min return the number when given NaN), so the
        // truncation is exact and every index below is inside the map.
        let (i, j) = unsafe { (gx.to_int_unchecked::<i32>(), gy.to_int_unchecked::<i32>()) };
        let (u, v) = (gx - f64::from(i), gy - f64::from(j));
        let (i0, j0) = (i as usize, j as usize);
        let i1 = (i0 + 1).min(self.last_col as usize);
        let j1 = (j0 + 1).min(self.last_row as usize);
        let (k0, k1) = (j0 * self.cols, j1 * self.cols);
        debug_assert!(k1 + i1 < self.alt.len() && k0 + i0 < self.alt.len());
        // SAFETY: i0, i1 < cols and j0, j1 < rows, and alt has rows * cols cells.
        let (h00, h10, h01, h11) = unsafe {
            (
                *self.alt.get_unchecked(k0 + i0),
                *self.alt.get_unchecked(k0 + i1),
                *self.alt.get_unchecked(k1 + i0),
                *self.alt.get_unchecked(k1 + i1),
            )
        };
        (h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v, on)
    }

    /// The altitude alone at grid point `(c, r)`, NaN off the map or over a
    /// hole: the arithmetic of [`Bilinear::sample`] (and of
    /// [`Terrain::altitude_bilinear_with_gradient`]) without the gradient.
    #[inline(always)]
    fn height(&self, c: f64, r: f64) -> f64 {
        if !(c >= 0.0 && r >= 0.0 && c < self.cols_f && r < self.rows_f) {
            return f64::NAN;
        }
        let (i0, i1, u) = axis(c - 0.5, self.last_col);
        let (j0, j1, v) = axis(r - 0.5, self.last_row);
        let (row0, row1) = (&self.alt[j0 * self.cols..], &self.alt[j1 * self.cols..]);
        let (h00, h10, h01, h11) = (row0[i0], row0[i1], row1[i0], row1[i1]);
        h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v
    }
}

/// [`terrain_sim::terrain::bilinear_axis`] without the slope flag, for `g`
/// in `[-0.5, n - 0.5)` (a point on the map; `last = n - 1`): the same
/// indices and local coordinate, the truncation done on 32 bits (maps have
/// far fewer than 2^31 cells a side).
#[inline(always)]
fn axis(g: f64, last: f64) -> (usize, usize, f64) {
    if g > 0.0 && g < last {
        let i = g as i32;
        (i as usize, i as usize + 1, g - f64::from(i))
    } else if g > 0.0 {
        (last as usize, last as usize, 0.0)
    } else {
        (0, 0, 0.0)
    }
}

/// Beams summed between two checks of the partial sum against a bound, and
/// summed on their own by [`HeightCriterion::in_parallel`].
const BLOCK: usize = 512;

/// Adds the squared residuals of `block`'s beams whose tips lie on the map
/// to `sum`, in beam order, and counts them in `used`.
#[inline(always)]
fn accumulate(
    map: &Lookup<'_>,
    no_holes: bool,
    block: &[BeamPoint],
    (c0, r0): (f64, f64),
    sum: &mut f64,
    used: &mut usize,
) {
    if no_holes {
        for b in block {
            let (h, on) = map.height_no_holes(c0 + b.dc, r0 + b.dr);
            let r = b.altitude_in - h;
            // sum + 0 is sum: the beams off the map add nothing.
            *sum += if on { r * r } else { 0.0 };
            *used += usize::from(on);
        }
    } else {
        for b in block {
            let h = map.height(c0 + b.dc, r0 + b.dr);
            if !h.is_nan() {
                let r = b.altitude_in - h;
                *sum += r * r;
                *used += 1;
            }
        }
    }
}

impl<'a> HeightCriterion<'a> {
    /// The criterion for one measured frame.
    ///
    /// # Panics
    /// If `measured.len()` differs from the number of beams in `scan`.
    pub fn new(map: &'a Terrain, scan: &PreparedScan, measured: &[Option<f64>], z_in: f64) -> Self {
        assert_eq!(measured.len(), scan.len(), "one measured range per beam");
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
        HeightCriterion {
            map: Bilinear::new(map),
            beams,
            beams_in_frame: scan.len(),
            no_holes: map.ceiling_in().is_some(),
            parallel: false,
            evaluations: Cell::new(0),
        }
    }

    /// The same criterion with [`value`](Criterion::value) summed in
    /// parallel: each block of [`BLOCK`] beams is summed on its own (on
    /// rayon's threads), then the block sums are added in block order. The
    /// blocks do not depend on the number of threads, so Phi is the same,
    /// bit for bit, for any thread count; it is not the serial sum's bits
    /// (the additions are grouped differently; they agree to rounding).
    /// For a single correction that is the unit of work (a walking vehicle
    /// correcting each frame); sweeps parallelise over trials instead.
    /// `value_at_most` then evaluates in full; the gradient and residuals
    /// stay serial.
    pub fn in_parallel(self) -> Self {
        HeightCriterion { parallel: true, ..self }
    }

    fn count(&self) {
        self.evaluations.set(self.evaluations.get() + 1);
    }

    /// The sum of squared residuals over the beams whose tips lie on the map
    /// and their number, summed in beam order; `None` as soon as a partial
    /// sum, checked after each block of [`BLOCK`] beams, exceeds `bound`.
    #[inline]
    fn sum_of_squares(&self, xy: [f64; 2], bound: f64) -> Option<(f64, usize)> {
        let (c0, r0) = self.map.base(xy);
        let map = Lookup::new(&self.map);
        let (mut sum, mut used) = (0.0, 0usize);
        for block in self.beams.chunks(BLOCK) {
            accumulate(&map, self.no_holes, block, (c0, r0), &mut sum, &mut used);
            if sum > bound {
                return None;
            }
        }
        Some((sum, used))
    }

    /// [`sum_of_squares`](Self::sum_of_squares) without a bound, each block
    /// summed on its own in parallel and the block sums added in order.
    fn sum_in_parallel(&self, xy: [f64; 2]) -> (f64, usize) {
        use rayon::prelude::*;
        let (c0, r0) = self.map.base(xy);
        let map = Lookup::new(&self.map);
        let no_holes = self.no_holes;
        let blocks: Vec<(f64, usize)> = self
            .beams
            .par_chunks(BLOCK)
            .map(|block| {
                let (mut sum, mut used) = (0.0, 0usize);
                accumulate(&map, no_holes, block, (c0, r0), &mut sum, &mut used);
                (sum, used)
            })
            .collect();
        blocks.iter().fold((0.0, 0), |(s, n), &(bs, bn)| (s + bs, n + bn))
    }

    /// Calls `visit(k, r_k, dh/dx, dh/dy)` for every measured beam `k` whose
    /// tip lies on the map; returns how many did.
    #[inline]
    fn for_each_residual(&self, xy: [f64; 2], mut visit: impl FnMut(usize, f64, f64, f64)) -> usize {
        let (c0, r0) = self.map.base(xy);
        let k = self.map.inv_cell;
        let mut used = 0;
        for (i, b) in self.beams.iter().enumerate() {
            if let Some((h, gc, gr)) = self.map.sample(c0 + b.dc, r0 + b.dr) {
                // col grows with x; row grows with -y.
                visit(i, b.altitude_in - h, gc * k, -gr * k);
                used += 1;
            }
        }
        used
    }
}

impl Criterion for HeightCriterion<'_> {
    fn name(&self) -> &'static str {
        "height"
    }

    fn value(&self, xy: [f64; 2]) -> Evaluation {
        self.count();
        let (sum, used) = if self.parallel {
            self.sum_in_parallel(xy)
        } else {
            self.sum_of_squares(xy, f64::INFINITY).expect("no partial sum exceeds infinity")
        };
        let phi = super::mean_scale(self.beams_in_frame, used).map_or(f64::INFINITY, |s| s * sum);
        Evaluation { phi, beams: used }
    }

    /// Sums a block of beams at a time and stops as soon as the partial sum
    /// of squares exceeds `bound`: the terms are non-negative and the mean
    /// scale is at least 1, so Phi would too. Otherwise the same sum in the
    /// same order as [`value`](Criterion::value).
    fn value_at_most(&self, xy: [f64; 2], bound: f64) -> Option<Evaluation> {
        if self.parallel {
            return Some(self.value(xy));
        }
        self.count();
        let (sum, used) = self.sum_of_squares(xy, bound)?;
        let phi = super::mean_scale(self.beams_in_frame, used).map_or(f64::INFINITY, |s| s * sum);
        Some(Evaluation { phi, beams: used })
    }

    /// `dPhi/dx = -2 s sum r_i dh/dx(tip_i)` (and likewise for y), with `s`
    /// the mean scale; `None` where no beam is usable.
    fn gradient(&self, xy: [f64; 2]) -> Option<[f64; 2]> {
        self.count();
        let (mut gx, mut gy) = (0.0, 0.0);
        let used = self.for_each_residual(xy, |_, r, hx, hy| {
            gx -= r * hx;
            gy -= r * hy;
        });
        super::mean_scale(self.beams_in_frame, used).map(|s| [2.0 * s * gx, 2.0 * s * gy])
    }

    /// One entry per beam of the frame in pattern order would need the
    /// dropped beams' slots; the entries here are per *measured* beam
    /// (fixed for a frame), 0 where the tip is off the map.
    fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
        self.count();
        let mut out = vec![0.0; self.beams.len()];
        let used = self.for_each_residual(xy, |k, r, _, _| out[k] = r);
        let root = super::mean_scale(self.beams_in_frame, used).map_or(0.0, f64::sqrt);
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
#[path = "height_tests.rs"]
mod tests;
