//! The terrain: a grid of cell altitudes with its cell size and placement.
//!
//! Conventions (SPEC section 1): lengths in inches, world x forward, y to the
//! right, z down, altitude = -z. Column `l` grows with x, row `k` grows with
//! -y, so the thesis map (origin at x = 0, y = 0) lies at x >= 0, y <= 0.

use serde::Serialize;

/// The most cells a generated or imported terrain may have: 64 Mi
/// (67,108,864, e.g. 8192 x 8192; 512 MiB of altitudes). Generators and the
/// DEM reader check it before allocating the grid.
pub const MAX_TERRAIN_CELLS: usize = 64 * 1024 * 1024;

/// A named parameter of the generator or file a terrain came from, for reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerrainParam {
    /// Parameter name, e.g. `rand1` or `amplitude_in`.
    pub name: String,
    /// Its value, formatted for display.
    pub value: String,
}

impl TerrainParam {
    /// A parameter with its value formatted by `Display`.
    pub fn new(name: &str, value: impl ToString) -> Self {
        TerrainParam { name: name.to_string(), value: value.to_string() }
    }
}

/// Summary statistics of a terrain's cells (holes excluded), as
/// `driftlock terrain` prints them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TerrainStats {
    /// Smallest altitude, inches.
    pub min_in: f64,
    /// Largest altitude, inches.
    pub max_in: f64,
    /// Mean altitude, inches.
    pub mean_in: f64,
    /// Sum of all altitudes (in double precision), inches.
    pub sum: f64,
    /// Sum of squared altitudes, square inches.
    pub sum_sq: f64,
    /// Number of cells with data.
    pub cells: usize,
    /// Number of holes (NODATA cells).
    pub holes: usize,
}

/// A height grid: `rows x cols` cells of `cell_in x cell_in` inches.
///
/// Altitudes are stored row-major (`k * cols + l`) in inches, positive up.
/// A `NaN` cell is a hole (no data): a beam that reaches it gets no return.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    rows: usize,
    cols: usize,
    cell_in: f64,
    x0_in: f64,
    y0_in: f64,
    alt_in: Vec<f64>,
    /// The highest cell when every cell has a finite altitude, else `None`.
    ceiling_in: Option<f64>,
    name: String,
    params: Vec<TerrainParam>,
}

impl Terrain {
    /// Builds a terrain from row-major altitudes (inches, `NaN` for holes),
    /// placed with its column-0 edge at `x0_in` and its row-0 edge at `y0_in`.
    ///
    /// # Panics
    /// If `alt_in.len() != rows * cols`, a dimension is zero or the cell size
    /// is not positive and finite. Generators and readers validate first.
    pub fn from_rows(rows: usize, cols: usize, cell_in: f64, x0_in: f64, y0_in: f64, alt_in: Vec<f64>) -> Self {
        assert!(rows > 0 && cols > 0, "terrain must have at least one cell");
        assert_eq!(alt_in.len(), rows * cols, "altitude count must be rows * cols");
        assert!(cell_in.is_finite() && cell_in > 0.0, "cell size must be positive");
        let ceiling_in = alt_in.iter().try_fold(f64::NEG_INFINITY, |m: f64, &a| a.is_finite().then(|| m.max(a)));
        Terrain { rows, cols, cell_in, x0_in, y0_in, alt_in, ceiling_in, name: "custom".into(), params: Vec::new() }
    }

    /// Names the terrain and records the parameters it was made with.
    pub fn with_description(mut self, name: impl Into<String>, params: Vec<TerrainParam>) -> Self {
        self.name = name.into();
        self.params = params;
        self
    }

    /// The generator or file name (e.g. `thesis`, `dem:path`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The generator parameters, in the order they were drawn or given.
    pub fn params(&self) -> &[TerrainParam] {
        &self.params
    }

    /// Number of rows (along -y).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (along +x).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Cell edge length, inches.
    pub fn cell_in(&self) -> f64 {
        self.cell_in
    }

    /// x of the west edge of column 0, inches.
    pub fn x0_in(&self) -> f64 {
        self.x0_in
    }

    /// y of the north edge of row 0, inches (rows run toward -y).
    pub fn y0_in(&self) -> f64 {
        self.y0_in
    }

    /// Map extent as `(x_min, x_max, y_min, y_max)` in inches.
    pub fn extent_in(&self) -> (f64, f64, f64, f64) {
        let c = self.cell_in;
        (self.x0_in, self.x0_in + c * self.cols as f64, self.y0_in - c * self.rows as f64, self.y0_in)
    }

    /// The altitudes, row-major, inches (`NaN` = hole).
    pub fn altitudes(&self) -> &[f64] {
        &self.alt_in
    }

    /// The highest cell's altitude, inches, when the map has no hole (every
    /// cell finite); `None` otherwise. No ray above it can meet the terrain,
    /// which lets the ray casters skip the air above the map.
    #[inline]
    pub fn ceiling_in(&self) -> Option<f64> {
        self.ceiling_in
    }

    /// Altitude of cell (`row`, `col`), `None` when outside the grid or a hole.
    #[inline]
    pub fn cell_altitude(&self, row: usize, col: usize) -> Option<f64> {
        if row < self.rows && col < self.cols {
            let a = self.alt_in[row * self.cols + col];
            (!a.is_nan()).then_some(a)
        } else {
            None
        }
    }

    /// Raw altitude of cell (`row`, `col`), `NaN` for a hole. Panics off the grid.
    #[inline]
    pub fn cell_altitude_raw(&self, row: usize, col: usize) -> f64 {
        self.alt_in[row * self.cols + col]
    }

    /// Continuous grid coordinates `(col, row)` of a world point: cell
    /// (k, l) spans `l <= col < l + 1`, `k <= row < k + 1`.
    #[inline]
    pub fn grid_coords(&self, x_in: f64, y_in: f64) -> (f64, f64) {
        ((x_in - self.x0_in) / self.cell_in, (self.y0_in - y_in) / self.cell_in)
    }

    /// The cell under a point, with floor rounding: `Some((row, col))` on the
    /// map, `None` off it. Used by the exact ray caster and the elevation map.
    #[inline]
    pub fn cell_at(&self, x_in: f64, y_in: f64) -> Option<(usize, usize)> {
        let (c, r) = self.grid_coords(x_in, y_in);
        if c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64 {
            Some((r as usize, c as usize))
        } else {
            None
        }
    }

    /// The listing's look-up: `l = (int)(x/6)`, `k = (int)(-y/6)`, truncating
    /// toward zero, so a point up to one cell west or north of the map still
    /// reads row/column 0 as the listing did. `None` when outside 0..n.
    #[inline]
    pub fn cell_at_listing(&self, x_in: f64, y_in: f64) -> Option<(usize, usize)> {
        let (c, r) = self.grid_coords(x_in, y_in);
        // trunc(c) lies in 0..cols exactly when -1 < c < cols; the cast then
        // truncates toward zero as trunc does, without a call to libm's trunc
        // (the baseline x86-64 target has no rounding instruction).
        if c > -1.0 && r > -1.0 && c < self.cols as f64 && r < self.rows as f64 {
            Some((r as usize, c as usize))
        } else {
            None
        }
    }

    /// Blocky altitude (constant over a cell) with floor rounding; `None` off
    /// the map or over a hole.
    #[inline]
    pub fn altitude_blocky(&self, x_in: f64, y_in: f64) -> Option<f64> {
        let (k, l) = self.cell_at(x_in, y_in)?;
        self.cell_altitude(k, l)
    }

    /// Bilinear altitude through cell centres, clamped to the outermost
    /// centres within the border half-cell. `None` off the map or when a
    /// contributing cell is a hole.
    #[inline]
    pub fn altitude_bilinear(&self, x_in: f64, y_in: f64) -> Option<f64> {
        self.altitude_bilinear_with_gradient(x_in, y_in).map(|(h, _, _)| h)
    }

    /// Bilinear altitude and its gradient `(dh/dx, dh/dy)` in world inches.
    /// The gradient is that of the patch containing the point (one-sided on
    /// patch edges) and zero along an axis in the clamped border half-cell.
    #[inline]
    pub fn altitude_bilinear_with_gradient(&self, x_in: f64, y_in: f64) -> Option<(f64, f64, f64)> {
        let (c, r) = self.grid_coords(x_in, y_in);
        if !(c >= 0.0 && r >= 0.0 && c < self.cols as f64 && r < self.rows as f64) {
            return None;
        }
        let (i0, i1, u, du) = bilinear_axis(c - 0.5, self.cols);
        let (j0, j1, v, dv) = bilinear_axis(r - 0.5, self.rows);
        let h00 = self.cell_altitude_raw(j0, i0);
        let h10 = self.cell_altitude_raw(j0, i1);
        let h01 = self.cell_altitude_raw(j1, i0);
        let h11 = self.cell_altitude_raw(j1, i1);
        let h = h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v;
        if h.is_nan() {
            return None;
        }
        let dh_du = (h10 - h00) * (1.0 - v) + (h11 - h01) * v;
        let dh_dv = (h01 - h00) * (1.0 - u) + (h11 - h10) * u;
        // col grows with x; row grows with -y.
        Some((h, dh_du * du / self.cell_in, -dh_dv * dv / self.cell_in))
    }

    /// Statistics over cells with data (holes excluded). Sums are in double.
    pub fn stats(&self) -> TerrainStats {
        let (mut min, mut max, mut sum, mut sum_sq, mut cells) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0);
        for &a in self.alt_in.iter().filter(|a| !a.is_nan()) {
            min = min.min(a);
            max = max.max(a);
            sum += a;
            sum_sq += a * a;
            cells += 1;
        }
        TerrainStats {
            min_in: min,
            max_in: max,
            mean_in: if cells > 0 { sum / cells as f64 } else { f64::NAN },
            sum,
            sum_sq,
            cells,
            holes: self.alt_in.len() - cells,
        }
    }
}

/// One axis of the bilinear look-up over cell centres: for a centre
/// coordinate `g` (grid units, centres at integers) on an axis of `n`
/// cells, the two patch indices, the local coordinate in the patch and
/// whether the coordinate moves with the point (1) or is clamped at the
/// border (0). Shared by [`Terrain::altitude_bilinear_with_gradient`] and
/// the height criterion, which inlines it per beam.
#[inline]
pub fn bilinear_axis(g: f64, n: usize) -> (usize, usize, f64, f64) {
    if n == 1 || g <= 0.0 {
        (0, 0, 0.0, 0.0)
    } else if g >= (n - 1) as f64 {
        (n - 1, n - 1, 0.0, 0.0)
    } else {
        let i = g as usize;
        (i, i + 1, g - i as f64, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Terrain {
        // 2 x 3 cells of 6 in: row 0 = 0, 6, 12; row 1 = 3, 9, 15.
        Terrain::from_rows(2, 3, 6.0, 0.0, 0.0, vec![0.0, 6.0, 12.0, 3.0, 9.0, 15.0])
    }

    /// The look-up without `trunc` gives what `trunc` gave, at the edges too.
    #[test]
    fn listing_lookup_matches_trunc_everywhere() {
        let t = small();
        let with_trunc = |x: f64, y: f64| {
            let (c, r) = t.grid_coords(x, y);
            let (l, k) = (c.trunc(), r.trunc());
            (l >= 0.0 && k >= 0.0 && l < t.cols() as f64 && k < t.rows() as f64).then_some((k as usize, l as usize))
        };
        let edges = [
            -12.0,
            -6.0,
            -6.0 + 1e-12,
            -5.999,
            -3.0,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            5.999,
            6.0,
            17.999,
            18.0,
            18.0 - 1e-12,
            30.0,
        ];
        let special = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for &x in edges.iter().chain(&special) {
            for &y in edges.iter().chain(&special) {
                assert_eq!(t.cell_at_listing(x, -y), with_trunc(x, -y), "({x}, {})", -y);
            }
        }
        for i in 0..20_000 {
            let (x, y) = (-20.0 + i as f64 * 0.00271, 8.0 - i as f64 * 0.00113);
            assert_eq!(t.cell_at_listing(x, y), with_trunc(x, y), "({x}, {y})");
        }
    }

    #[test]
    fn the_ceiling_is_the_highest_cell_and_none_with_a_hole() {
        assert_eq!(small().ceiling_in(), Some(15.0));
        let holed = Terrain::from_rows(1, 2, 6.0, 0.0, 0.0, vec![1.0, f64::NAN]);
        assert_eq!(holed.ceiling_in(), None);
    }

    #[test]
    fn listing_lookup_truncates_toward_zero() {
        let t = small();
        assert_eq!(t.cell_at_listing(7.0, -1.0), Some((0, 1)));
        assert_eq!(t.cell_at_listing(-3.0, -1.0), Some((0, 0)), "(int)(-0.5) is 0 in C");
        assert_eq!(t.cell_at(-3.0, -1.0), None, "floor puts x = -3 off the map");
        assert_eq!(t.cell_at_listing(18.0, -1.0), None);
        assert_eq!(t.cell_at_listing(1.0, -12.0), None);
    }

    #[test]
    fn blocky_altitude_is_constant_over_a_cell() {
        let t = small();
        assert_eq!(t.altitude_blocky(6.0, 0.0), Some(6.0));
        assert_eq!(t.altitude_blocky(11.99, -5.99), Some(6.0));
        assert_eq!(t.altitude_blocky(11.99, -6.0), Some(9.0));
    }

    #[test]
    fn bilinear_passes_through_centres_and_is_linear_between() {
        let t = small();
        assert_eq!(t.altitude_bilinear(3.0, -3.0), Some(0.0));
        assert_eq!(t.altitude_bilinear(9.0, -9.0), Some(9.0));
        let (h, gx, gy) = t.altitude_bilinear_with_gradient(6.0, -6.0).unwrap();
        assert!((h - 4.5).abs() < 1e-12);
        assert!((gx - 1.0).abs() < 1e-12, "6 in per 6 in along x");
        assert!((gy + 0.5).abs() < 1e-12, "3 in per 6 in toward -y");
        // Clamped border: constant outside the outermost centres.
        assert_eq!(t.altitude_bilinear(0.5, -3.0), Some(0.0));
        assert_eq!(t.altitude_bilinear(-0.1, -3.0), None);
    }

    #[test]
    fn holes_read_as_none() {
        let mut a = vec![1.0; 4];
        a[3] = f64::NAN;
        let t = Terrain::from_rows(2, 2, 6.0, 0.0, 0.0, a);
        assert_eq!(t.cell_altitude(1, 1), None);
        assert_eq!(t.altitude_bilinear(6.0, -6.0), None);
        assert_eq!(t.altitude_bilinear(3.0, -3.0), Some(1.0));
        let s = t.stats();
        assert_eq!((s.cells, s.holes), (3, 1));
    }
}
