//! Error statistics: a map against the truth, scatter of raw values, and
//! the map's consistency: each cell's normalised error
//! `z = (zhat - truth) / sqrt(P)` and their mean square, the normalised
//! estimation error squared (NEES) of the map, which is 1 for a filter whose
//! `P` is its actual error variance ([`ConsistencyStats`], [`nees_band_95`]).

use crate::map::ElevationMap;
use serde::Serialize;
use terrain_sim::Terrain;

/// Summary of a set of errors (estimate minus truth), inches. All
/// statistics are `NaN` when `count == 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Number of errors.
    pub count: usize,
    /// Mean error (the bias), inches.
    pub mean_in: f64,
    /// Sample standard deviation (n - 1), inches.
    pub std_in: f64,
    /// Root mean square, inches.
    pub rms_in: f64,
    /// Largest absolute error, inches.
    pub max_abs_in: f64,
}

/// Accumulates errors one at a time (Welford's mean and variance).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorAccumulator {
    count: usize,
    mean: f64,
    m2: f64,
    sum_sq: f64,
    max_abs: f64,
}

impl ErrorAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one error; non-finite values are ignored.
    pub fn push(&mut self, e: f64) {
        if !e.is_finite() {
            return;
        }
        self.count += 1;
        let d = e - self.mean;
        self.mean += d / self.count as f64;
        self.m2 += d * (e - self.mean);
        self.sum_sq += e * e;
        self.max_abs = self.max_abs.max(e.abs());
    }

    /// The statistics so far.
    pub fn stats(&self) -> ErrorStats {
        if self.count == 0 {
            return ErrorStats {
                count: 0,
                mean_in: f64::NAN,
                std_in: f64::NAN,
                rms_in: f64::NAN,
                max_abs_in: f64::NAN,
            };
        }
        let n = self.count as f64;
        ErrorStats {
            count: self.count,
            mean_in: self.mean,
            std_in: if self.count > 1 { (self.m2 / (n - 1.0)).sqrt() } else { 0.0 },
            rms_in: (self.sum_sq / n).sqrt(),
            max_abs_in: self.max_abs,
        }
    }
}

impl FromIterator<f64> for ErrorAccumulator {
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut acc = ErrorAccumulator::new();
        iter.into_iter().for_each(|e| acc.push(e));
        acc
    }
}

/// How well a map's variances describe its errors, over its observed cells.
/// `nees` and `over_two_fraction` are `NaN` when `count == 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConsistencyStats {
    /// Cells with an error and a variance.
    pub count: usize,
    /// Mean of `z^2` over the cells: the map's NEES (1 when consistent).
    pub nees: f64,
    /// Share of cells with `|z| > 2` (0.0455 for Gaussian errors of variance `P`).
    pub over_two_fraction: f64,
}

impl ConsistencyStats {
    /// The statistics of normalised errors `z`; non-finite values are left out.
    pub fn of(zs: impl IntoIterator<Item = f64>) -> Self {
        let (mut count, mut sum_sq, mut over) = (0usize, 0.0, 0usize);
        for z in zs.into_iter().filter(|z| z.is_finite()) {
            count += 1;
            sum_sq += z * z;
            over += usize::from(z.abs() > 2.0);
        }
        if count == 0 {
            return ConsistencyStats { count, nees: f64::NAN, over_two_fraction: f64::NAN };
        }
        ConsistencyStats { count, nees: sum_sq / count as f64, over_two_fraction: over as f64 / count as f64 }
    }
}

/// The share of a standard normal beyond +-2, `2 (1 - Phi(2))`: the
/// expected `|z| > 2` fraction of a consistent filter.
pub const GAUSSIAN_OVER_TWO: f64 = 0.045_500_263_896_358_41;

/// The central 95% interval of the mean of `n` independent `z^2` of a
/// consistent filter, `chi^2_n / n` at 2.5% and 97.5%, by the
/// Wilson-Hilferty approximation `chi^2_{n,p} / n = (1 - 2/(9n) + z_p sqrt(2/(9n)))^3`
/// (relative error below 1% from n = 3, far less for the hundreds of cells
/// of a map); `(NaN, NaN)` for `n = 0`. Neighbouring cells' errors are
/// correlated (they share scans, walls and tips), so the band for a map is
/// narrower than the truth: it is optimistic.
pub fn nees_band_95(n: usize) -> (f64, f64) {
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    const Z975: f64 = 1.959_963_984_540_054;
    let a = 2.0 / (9.0 * n as f64);
    let q = |z: f64| (1.0 - a + z * a.sqrt()).max(0.0).powi(3);
    (q(-Z975), q(Z975))
}

impl ElevationMap {
    /// Every observed cell's error against a truth terrain (as
    /// [`errors_against`](Self::errors_against)) with its normalised error
    /// `z = error / sqrt(P)`: `(row, col, error, z)`.
    pub fn normalised_errors_against<'a>(
        &'a self,
        truth: &'a Terrain,
    ) -> impl Iterator<Item = (usize, usize, f64, f64)> + 'a {
        self.errors_against(truth).map(move |(r, c, e)| {
            let p = self.variance(r, c).unwrap_or(f64::NAN);
            (r, c, e, e / p.sqrt())
        })
    }

    /// NEES and the `|z| > 2` share of the observed cells against a truth terrain.
    pub fn consistency_against(&self, truth: &Terrain) -> ConsistencyStats {
        ConsistencyStats::of(self.normalised_errors_against(truth).map(|(_, _, _, z)| z))
    }

    /// The error of every observed cell against a truth terrain, looked up
    /// at the cell centre (so the truth may have another grid); cells over
    /// a truth hole or off the truth are left out.
    pub fn errors_against<'a>(&'a self, truth: &'a Terrain) -> impl Iterator<Item = (usize, usize, f64)> + 'a {
        self.cells().filter_map(move |c| {
            let (x, y) = self.geometry().cell_centre(c.row, c.col);
            truth.altitude_blocky(x, y).map(|t| (c.row, c.col, c.cell.altitude_in - t))
        })
    }

    /// Bias, rms and largest error of the observed cells against a truth terrain.
    pub fn error_stats(&self, truth: &Terrain) -> ErrorStats {
        self.errors_against(truth).map(|(_, _, e)| e).collect::<ErrorAccumulator>().stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accumulator_matches_direct_formulas() {
        let xs = [1.0, -2.0, 3.5, 0.25, -0.75];
        let s = xs.iter().copied().collect::<ErrorAccumulator>().stats();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert_eq!(s.count, 5);
        assert!((s.mean_in - mean).abs() < 1e-15);
        assert!((s.std_in - var.sqrt()).abs() < 1e-14);
        assert!((s.rms_in - (xs.iter().map(|x| x * x).sum::<f64>() / n).sqrt()).abs() < 1e-15);
        assert_eq!(s.max_abs_in, 3.5);
    }

    #[test]
    fn consistency_statistics_count_squares_and_the_tail() {
        let c = ConsistencyStats::of([1.0, -3.0, 0.0, 2.0, f64::NAN]);
        assert_eq!(c.count, 4);
        assert!((c.nees - 14.0 / 4.0).abs() < 1e-15);
        assert_eq!(c.over_two_fraction, 0.25, "2 is not beyond 2");
        assert!(ConsistencyStats::of([]).nees.is_nan());
    }

    /// The Wilson-Hilferty band against chi-square quantiles from tables.
    #[test]
    fn the_nees_band_matches_chi_square_quantiles() {
        for (n, lo, hi) in [(10, 3.246_973, 20.483_18), (100, 74.221_93, 129.561_2), (1000, 914.2572, 1089.531)] {
            let (l, h) = nees_band_95(n);
            let nf = n as f64;
            assert!((l * nf - lo).abs() < 0.01 * lo, "n {n}: {} vs {lo}", l * nf);
            assert!((h * nf - hi).abs() < 0.002 * hi, "n {n}: {} vs {hi}", h * nf);
        }
        assert!(nees_band_95(0).0.is_nan());
    }

    #[test]
    fn empty_statistics_are_nan() {
        let s = ErrorAccumulator::new().stats();
        assert_eq!(s.count, 0);
        assert!(s.mean_in.is_nan() && s.rms_in.is_nan());
    }
}
