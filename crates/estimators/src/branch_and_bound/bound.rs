//! The admissible lower bound of the `height` criterion over a rectangle of
//! positions, from min/max pyramids of the map and, for small rectangles,
//! the exact range of the bilinear surface under each tip.

use crate::core::FrameView;
use terrain_sim::Terrain;

/// Patch lines a rectangle may cross per axis for its exact range (more
/// look-ups per beam, fewer nodes).
const MAX_LINES: usize = 1;

/// One measured beam as the height criterion holds it: the tip's offset in
/// grid units and its altitude.
#[derive(Debug, Clone, Copy)]
struct Tip {
    dc: f64,
    dr: f64,
    altitude_in: f64,
}

/// Min, max and whether a hole lies in a square window of cells.
#[derive(Debug, Clone, Copy)]
struct Extent {
    min: f64,
    max: f64,
    hole: bool,
}

impl Extent {
    const EMPTY: Extent = Extent { min: f64::INFINITY, max: f64::NEG_INFINITY, hole: false };

    fn of(a: f64) -> Extent {
        if a.is_nan() {
            Extent { hole: true, ..Extent::EMPTY }
        } else {
            Extent { min: a, max: a, hole: false }
        }
    }

    fn join(self, o: Extent) -> Extent {
        Extent { min: self.min.min(o.min), max: self.max.max(o.max), hole: self.hole || o.hole }
    }
}

/// Sliding-window min/max of the map's cells over a region: level `k` holds,
/// at cell `(r, c)`, the extent of the `2^k x 2^k` cells from there (cut at
/// the region's edge). A rectangle is covered by overlapping squares of the
/// largest level that fits in it, so a query is exact.
struct Pyramid {
    row0: usize,
    col0: usize,
    rows: usize,
    cols: usize,
    levels: Vec<Vec<Extent>>,
}

impl Pyramid {
    fn new(map: &Terrain, rows: std::ops::RangeInclusive<usize>, cols: std::ops::RangeInclusive<usize>) -> Self {
        let (row0, col0) = (*rows.start(), *cols.start());
        let (nr, nc) = (rows.end() - row0 + 1, cols.end() - col0 + 1);
        let base: Vec<Extent> =
            (0..nr * nc).map(|i| Extent::of(map.cell_altitude_raw(row0 + i / nc, col0 + i % nc))).collect();
        let mut levels = vec![base];
        let mut size = 1;
        while 2 * size <= nr.min(nc) {
            let prev = levels.last().unwrap();
            let at = |r: usize, c: usize| if r < nr && c < nc { prev[r * nc + c] } else { Extent::EMPTY };
            let next = (0..nr * nc)
                .map(|i| {
                    let (r, c) = (i / nc, i % nc);
                    at(r, c).join(at(r + size, c)).join(at(r, c + size)).join(at(r + size, c + size))
                })
                .collect();
            levels.push(next);
            size *= 2;
        }
        Pyramid { row0, col0, rows: nr, cols: nc, levels }
    }

    /// The extent of cells `rows x cols` (inclusive, map indices inside the region).
    fn query(&self, r0: usize, r1: usize, c0: usize, c1: usize) -> Extent {
        let (r0, r1, c0, c1) = (r0 - self.row0, r1 - self.row0, c0 - self.col0, c1 - self.col0);
        debug_assert!(r1 < self.rows && c1 < self.cols);
        let side = (r1 - r0 + 1).min(c1 - c0 + 1);
        let k = (usize::BITS - 1 - side.leading_zeros()) as usize;
        let k = k.min(self.levels.len() - 1);
        let s = 1 << k;
        let level = &self.levels[k];
        let mut e = Extent::EMPTY;
        // Squares from `lo` every `s`, the last one ending at `hi`.
        let (mut r, mut r_last) = (r0, false);
        loop {
            if r + s > r1 + 1 {
                r = r1 + 1 - s;
                r_last = true;
            }
            let (mut c, mut c_last) = (c0, false);
            loop {
                if c + s > c1 + 1 {
                    c = c1 + 1 - s;
                    c_last = true;
                }
                e = e.join(level[r * self.cols + c]);
                if c_last || c + s == c1 + 1 {
                    break;
                }
                c += s;
            }
            if r_last || r + s == r1 + 1 {
                break;
            }
            r += s;
        }
        e
    }
}

/// The bilinear surface over a small rectangle of tips: its exact range, its
/// value and gradient (grid units) at the centre, and the largest distance
/// from its tangent plane there.
#[derive(Debug, Clone, Copy, Default)]
struct Local {
    min: f64,
    max: f64,
    centre: f64,
    gradient: [f64; 2],
    remainder: f64,
}

/// The least of `A - 2 b.d + d^T M d` over `|d_0| <= w_0, |d_1| <= w_1`.
fn box_quadratic_min(a: f64, b: [f64; 2], m: [[f64; 2]; 2], w: [f64; 2]) -> f64 {
    let q = |d: [f64; 2]| {
        a - 2.0 * (b[0] * d[0] + b[1] * d[1])
            + m[0][0] * d[0] * d[0]
            + 2.0 * m[0][1] * d[0] * d[1]
            + m[1][1] * d[1] * d[1]
    };
    let det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
    if det > 1e-12 * (m[0][0] * m[1][1]).max(1e-300) {
        let d = [(m[1][1] * b[0] - m[0][1] * b[1]) / det, (m[0][0] * b[1] - m[0][1] * b[0]) / det];
        if d[0].abs() <= w[0] && d[1].abs() <= w[1] {
            return q(d);
        }
    }
    // Convex: otherwise the least value is on an edge; on each, a clamped 1-D minimum.
    let mut best = f64::INFINITY;
    for axis in 0..2 {
        let other = 1 - axis;
        for sign in [-1.0, 1.0] {
            let mut d = [0.0; 2];
            d[axis] = sign * w[axis];
            let t = if m[other][other] > 0.0 { (b[other] - m[0][1] * d[axis]) / m[other][other] } else { 0.0 };
            d[other] = t.clamp(-w[other], w[other]);
            best = best.min(q(d));
        }
    }
    best
}

/// The lower bound of the height criterion's Phi over rectangles of
/// vehicle positions (see [`HeightBound::lower`]).
pub(crate) struct HeightBound<'a> {
    map: &'a Terrain,
    tips: Vec<Tip>,
    beams_in_frame: usize,
    pyramid: Pyramid,
    x0_in: f64,
    y0_in: f64,
    inv_cell: f64,
}

/// The range of cells whose centres a bilinear look-up at grid coordinates
/// in `[lo, hi]` (columns or rows) can use, on an axis of `n` cells.
#[inline]
fn cells_of(lo: f64, hi: f64, n: usize) -> (usize, usize) {
    let (glo, ghi) = (lo - 0.5, hi - 0.5);
    let a = if glo <= 0.0 { 0 } else { (glo as usize).min(n - 1) };
    let b = if ghi <= 0.0 {
        0
    } else if ghi >= (n - 1) as f64 {
        n - 1
    } else {
        ghi as usize + 1
    };
    (a, b)
}

impl<'a> HeightBound<'a> {
    /// The bound for the height criterion of `view` over vehicle positions in
    /// `[x_lo, x_hi] x [y_lo, y_hi]` (inches): the pyramid covers the cells
    /// the tips can reach from there. `None` with no measured beam.
    pub(crate) fn new(view: &FrameView<'a>, x_lo: f64, x_hi: f64, y_lo: f64, y_hi: f64) -> Option<Self> {
        let map = view.map;
        let inv_cell = map.cell_in().recip();
        // The same arithmetic as the height criterion.
        let tips: Vec<Tip> = view
            .scan
            .rays()
            .iter()
            .zip(view.measured)
            .filter_map(|(ray, m)| {
                m.map(|r| {
                    let o = ray.at(r);
                    Tip { dc: o.x * inv_cell, dr: -o.y * inv_cell, altitude_in: -(view.z_in + o.z) }
                })
            })
            .collect();
        if tips.is_empty() {
            return None;
        }
        let (x0_in, y0_in) = (map.x0_in(), map.y0_in());
        let (c_lo, c_hi) = ((x_lo - x0_in) * inv_cell, (x_hi - x0_in) * inv_cell);
        let (r_lo, r_hi) = ((y0_in - y_hi) * inv_cell, (y0_in - y_lo) * inv_cell);
        let (mut cmin, mut cmax, mut rmin, mut rmax) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for t in &tips {
            cmin = cmin.min(c_lo + t.dc);
            cmax = cmax.max(c_hi + t.dc);
            rmin = rmin.min(r_lo + t.dr);
            rmax = rmax.max(r_hi + t.dr);
        }
        let (cols, rows) = (map.cols(), map.rows());
        let (a, _) = cells_of(cmin - 1.0, cmin - 1.0, cols);
        let (_, b) = cells_of(cmax + 1.0, cmax + 1.0, cols);
        let (c, _) = cells_of(rmin - 1.0, rmin - 1.0, rows);
        let (_, d) = cells_of(rmax + 1.0, rmax + 1.0, rows);
        let pyramid = Pyramid::new(map, c..=d, a..=b);
        Some(HeightBound { map, tips, beams_in_frame: view.scan.len(), pyramid, x0_in, y0_in, inv_cell })
    }

    /// The bilinear altitude at grid coordinates `(c, r)` inside the map (the
    /// height criterion's formula).
    #[inline]
    fn sample(&self, c: f64, r: f64) -> f64 {
        let (cols, rows) = (self.map.cols(), self.map.rows());
        let alt = self.map.altitudes();
        let (i0, i1, u, _) = terrain_sim::terrain::bilinear_axis(c - 0.5, cols);
        let (j0, j1, v, _) = terrain_sim::terrain::bilinear_axis(r - 0.5, rows);
        let (row0, row1) = (j0 * cols, j1 * cols);
        let (h00, h10, h01, h11) = (alt[row0 + i0], alt[row0 + i1], alt[row1 + i0], alt[row1 + i1]);
        h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v
    }

    /// The bilinear altitude and its gradient in grid units `(dh/dc,
    /// dh/dr)` at grid coordinates `(c, r)` inside the map.
    #[inline]
    fn sample_with_gradient(&self, c: f64, r: f64) -> (f64, f64, f64) {
        let (cols, rows) = (self.map.cols(), self.map.rows());
        let alt = self.map.altitudes();
        let (i0, i1, u, du) = terrain_sim::terrain::bilinear_axis(c - 0.5, cols);
        let (j0, j1, v, dv) = terrain_sim::terrain::bilinear_axis(r - 0.5, rows);
        let (row0, row1) = (j0 * cols, j1 * cols);
        let (h00, h10, h01, h11) = (alt[row0 + i0], alt[row0 + i1], alt[row1 + i0], alt[row1 + i1]);
        let h = h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v;
        let gc = ((h10 - h00) * (1.0 - v) + (h11 - h01) * v) * du;
        let gr = ((h01 - h00) * (1.0 - u) + (h11 - h10) * u) * dv;
        (h, gc, gr)
    }

    /// The exact range of the bilinear surface over grid rectangle
    /// `[c_lo, c_hi] x [r_lo, r_hi]` when it crosses at most [`MAX_LINES`]
    /// patch lines per axis: the surface is bilinear on each piece, so its
    /// extremes lie on the pieces' corners (at most 9 look-ups). `None` for a
    /// larger rectangle; NaN where a corner's cells include a hole.
    fn exact_range(&self, c_lo: f64, c_hi: f64, r_lo: f64, r_hi: f64) -> Option<Local> {
        let breaks = |lo: f64, hi: f64| {
            // Patch lines are at cell centres, k + 0.5.
            let first = (lo - 0.5).floor() + 1.0;
            let mut v = [lo; MAX_LINES + 2];
            let mut n = 1;
            let mut k = first;
            while k + 0.5 < hi {
                if n == MAX_LINES + 1 {
                    return None;
                }
                v[n] = k + 0.5;
                n += 1;
                k += 1.0;
            }
            v[n] = hi;
            Some((v, n + 1))
        };
        let (cs, nc) = breaks(c_lo, c_hi)?;
        let (rs, nr) = breaks(r_lo, r_hi)?;
        let (cm, rm) = (0.5 * (c_lo + c_hi), 0.5 * (r_lo + r_hi));
        let (hc, gc, gr) = self.sample_with_gradient(cm, rm);
        let (mut lo, mut hi, mut e) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for &c in &cs[..nc] {
            for &r in &rs[..nr] {
                let h = self.sample(c, r);
                if h.is_nan() {
                    return Some(Local { min: f64::NAN, ..Local::default() });
                }
                lo = lo.min(h);
                hi = hi.max(h);
                // The surface minus its tangent plane at the centre is bilinear
                // on each piece: its extremes are at these corners too.
                e = e.max((h - hc - gc * (c - cm) - gr * (r - rm)).abs());
            }
        }
        Some(Local { min: lo, max: hi, centre: hc, gradient: [gc, gr], remainder: e })
    }

    /// A lower bound of Phi at every vehicle position in `[x_lo, x_hi] x
    /// [y_lo, y_hi]` (inches). For each measured beam whose tip stays on the
    /// map over the whole rectangle, the tip's altitude is compared with the
    /// interval of the bilinear surface over the rectangle the tip sweeps
    /// (its exact range for small rectangles, the min and max of the cells
    /// it can use otherwise): the residual is at least the distance to it.
    /// Beams that may leave the map only count in the mean scale, as
    /// `beams_in_frame / (beams that may be used)`, which is at most the
    /// criterion's own scale; a rectangle no tip can reach is infinite.
    pub(crate) fn lower(&self, x_lo: f64, x_hi: f64, y_lo: f64, y_hi: f64) -> f64 {
        let (cols, rows) = (self.map.cols() as f64, self.map.rows() as f64);
        let (c_lo0, c_hi0) = ((x_lo - self.x0_in) * self.inv_cell, (x_hi - self.x0_in) * self.inv_cell);
        let (r_lo0, r_hi0) = ((self.y0_in - y_hi) * self.inv_cell, (self.y0_in - y_lo) * self.inv_cell);
        let (mut sum, mut maybe) = (0.0, 0usize);
        // The beams with a local linearisation: their interval bound, and the
        // quadratic of their linearised residuals.
        let (mut local_sum, mut qa, mut qb, mut qm) = (0.0, 0.0, [0.0; 2], [[0.0; 2]; 2]);
        let (mut s0, mut s1) = (0.0, [0.0; 2]);
        for t in &self.tips {
            let (c_lo, c_hi, r_lo, r_hi) = (c_lo0 + t.dc, c_hi0 + t.dc, r_lo0 + t.dr, r_hi0 + t.dr);
            if c_hi < 0.0 || r_hi < 0.0 || c_lo >= cols || r_lo >= rows {
                continue;
            }
            maybe += 1;
            if !(c_lo >= 0.0 && r_lo >= 0.0 && c_hi < cols && r_hi < rows) {
                continue;
            }
            let a = t.altitude_in;
            let gap = |mn: f64, mx: f64| {
                // Slack for the rounding of the criterion's own interpolation.
                let slack = 1e-9 * (1.0 + a.abs() + mn.abs().max(mx.abs()));
                let d = (a - mx).max(mn - a) - slack;
                if d > 0.0 {
                    d * d
                } else {
                    0.0
                }
            };
            match self.exact_range(c_lo, c_hi, r_lo, r_hi) {
                Some(l) => {
                    if l.min.is_nan() {
                        // A hole: unused wherever the look-up meets it.
                        continue;
                    }
                    local_sum += gap(l.min, l.max);
                    // r(d) = rho - g.d - eps(d), |eps| <= E (d: the offset from
                    // the centre, grid units), so r^2 >= (rho - g.d)^2 - 2 E |rho - g.d|.
                    let rho = a - l.centre;
                    let g = l.gradient;
                    let e = l.remainder + 1e-9 * (1.0 + a.abs() + l.centre.abs());
                    qa += rho * rho;
                    for i in 0..2 {
                        qb[i] += rho * g[i];
                        for j in 0..2 {
                            qm[i][j] += g[i] * g[j];
                        }
                        s1[i] += 2.0 * e * g[i].abs();
                    }
                    s0 += 2.0 * e * rho.abs();
                }
                None => {
                    let (i0, i1) = cells_of(c_lo, c_hi, self.map.cols());
                    let (j0, j1) = cells_of(r_lo, r_hi, self.map.rows());
                    let e = self.pyramid.query(j0, j1, i0, i1);
                    if e.hole {
                        continue;
                    }
                    sum += gap(e.min, e.max);
                }
            }
        }
        if maybe == 0 {
            return f64::INFINITY;
        }
        if qa > 0.0 {
            let w = [0.5 * (c_hi0 - c_lo0), 0.5 * (r_hi0 - r_lo0)];
            let quadratic = box_quadratic_min(qa, qb, qm, w) * (1.0 - 1e-9) - s0 - s1[0] * w[0] - s1[1] * w[1];
            local_sum = local_sum.max(quadratic);
        }
        self.beams_in_frame as f64 / maybe as f64 * (sum + local_sum) * (1.0 - 1e-12)
    }
}
