//! One cell's state and the scalar Kalman update (H = 1, Eqs. 3.5, 3.8, 3.9).

use serde::Serialize;

/// The altitude the filter assumes before a cell's first measurement, inches.
///
/// The listing's `shat` array starts at 0 and its first update is
/// `shat = 0 + K z` with `K = P0 / (P0 + R)`, so the first estimate is
/// `z (1 - R / P0)`, a few millionths short of `z`. driftlock keeps that
/// prior (mean 0, variance `P0`); with an infinite `P0` the first estimate
/// is exactly `z`. A cell's prior is never reported as an estimate: an
/// unobserved cell reads as `None`.
pub const PRIOR_ALTITUDE_IN: f64 = 0.0;

/// The filter state of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cell {
    /// Altitude estimate zhat, inches (meaningless while `count == 0`).
    pub altitude_in: f64,
    /// Estimate variance P, square inches (infinite while `count == 0`; the
    /// prior actually used is the map's `P0`).
    pub variance_in2: f64,
    /// Measurements applied (0 = unobserved).
    pub count: u32,
    /// Measurements the gate rejected.
    pub rejected: u32,
    /// Measurements the gate down-weighted (inflate mode).
    pub inflated: u32,
}

impl Cell {
    /// A cell that has never been observed. Its variance is infinity, not
    /// `NaN`, so that `==` on cells and maps is reflexive.
    pub const UNOBSERVED: Cell =
        Cell { altitude_in: PRIOR_ALTITUDE_IN, variance_in2: f64::INFINITY, count: 0, rejected: 0, inflated: 0 };

    /// Whether at least one measurement was applied.
    #[inline]
    pub fn is_observed(&self) -> bool {
        self.count > 0
    }

    /// The altitude estimate, `None` while unobserved.
    #[inline]
    pub fn altitude(&self) -> Option<f64> {
        self.is_observed().then_some(self.altitude_in)
    }

    /// The estimate variance, `None` while unobserved.
    #[inline]
    pub fn variance(&self) -> Option<f64> {
        self.is_observed().then_some(self.variance_in2)
    }
}

/// What happened to one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum UpdateOutcome {
    /// The cell's first measurement (prior variance `P0`).
    Initialised,
    /// A normal update.
    Updated,
    /// The gate found the measurement too far from the estimate; the cell is unchanged.
    Rejected,
    /// The gate found it too far and applied it with an inflated variance.
    Inflated,
}

impl UpdateOutcome {
    /// The kebab-case name (`initialised`, `updated`, `rejected`, `inflated`).
    pub fn name(&self) -> &'static str {
        match self {
            UpdateOutcome::Initialised => "initialised",
            UpdateOutcome::Updated => "updated",
            UpdateOutcome::Rejected => "rejected",
            UpdateOutcome::Inflated => "inflated",
        }
    }

    /// Whether the measurement changed the cell.
    pub fn applied(&self) -> bool {
        !matches!(self, UpdateOutcome::Rejected)
    }
}

/// One scalar Kalman update with H = 1: returns `(zhat+, P+)` from the
/// prior `(zhat-, P-)`, the measurement `z` and its variance `r`:
/// `K = P/(P+R)`, `zhat+ = zhat- + K (z - zhat-)`, `P+ = R P/(R+P)`.
///
/// An infinite prior variance gives `(z, r)` exactly (the limit of both
/// formulas), which the plain formulas would turn into `NaN`.
#[inline]
pub fn kalman_update(zhat: f64, p: f64, z: f64, r: f64) -> (f64, f64) {
    if p.is_infinite() {
        return (z, r);
    }
    let k = p / (p + r);
    (zhat + k * (z - zhat), r * p / (r + p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_prior_takes_the_measurement_exactly() {
        assert_eq!(kalman_update(0.0, f64::INFINITY, 3.25, 0.5), (3.25, 0.5));
    }

    #[test]
    fn equal_variances_average() {
        let (z, p) = kalman_update(1.0, 2.0, 3.0, 2.0);
        assert_eq!((z, p), (2.0, 1.0));
    }

    #[test]
    fn unobserved_cell_reads_none_not_zero() {
        assert_eq!(Cell::UNOBSERVED.altitude(), None);
        assert_eq!(Cell::UNOBSERVED.variance(), None);
        assert!(!Cell::UNOBSERVED.is_observed());
        assert_eq!(Cell::UNOBSERVED, Cell::UNOBSERVED, "equality is reflexive");
    }
}
