//! Error statistics: a map against the truth, and scatter of raw values.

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

impl ElevationMap {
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
    fn empty_statistics_are_nan() {
        let s = ErrorAccumulator::new().stats();
        assert_eq!(s.count, 0);
        assert!(s.mean_in.is_nan() && s.rms_in.is_nan());
    }
}
