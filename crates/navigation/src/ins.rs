//! The INS error model: what the dead-reckoned displacement between two
//! frames is, given the true one.
//!
//! Frame k's dead-reckoned displacement (k >= 1, `dt = t_k - t_{k-1}`) is
//!
//! ```text
//! m_k = R(h_k) d_k + b dt + w_k,   h_k = h_0 + h' t_k,   w_k ~ N(0, q^2 dt) per axis
//! ```
//!
//! with `d_k` the true displacement, `R(h)` the rotation by the heading
//! error `h` (degrees, positive from +x toward +y), `b` the velocity bias
//! (in/s), and `q` the velocity random walk (in/sqrt(s): white velocity
//! noise whose integral, the position error, is a random walk with
//! per-axis variance `q^2 t`). Frame 0's INS position is the true one plus
//! the initial offset. The INS-only position is the sum; a corrected walk
//! adds each `m_k` to the last corrected position instead.

use crate::nav_bail;
use crate::NavigationError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The INS error parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InsModel {
    /// INS minus true position at frame 0 `[dx, dy]`, inches.
    pub initial_offset_in: [f64; 2],
    /// Velocity random walk q, inches per sqrt(second): the position error's per-axis variance grows as `q^2 t`.
    pub random_walk_in_per_sqrt_s: f64,
    /// Velocity bias `[bx, by]`, inches per second (a position error growing as `b t`).
    pub velocity_bias_in_s: [f64; 2],
    /// Heading error at time 0, degrees.
    pub heading_error_deg: f64,
    /// Heading error drift, degrees per hour.
    pub heading_drift_deg_per_h: f64,
}

impl InsModel {
    /// Checks every parameter (finite; the random walk non-negative).
    pub fn check(&self) -> Result<(), NavigationError> {
        let limit = terrain_sim::MAX_LENGTH_IN;
        for (what, v) in [
            ("initial_offset_in", self.initial_offset_in[0]),
            ("initial_offset_in", self.initial_offset_in[1]),
            ("velocity_bias_in_s", self.velocity_bias_in_s[0]),
            ("velocity_bias_in_s", self.velocity_bias_in_s[1]),
        ] {
            if !(v.is_finite() && v.abs() <= limit) {
                nav_bail!("`ins.{what}` = {v}: must be finite and within +-{limit:e}");
            }
        }
        let q = self.random_walk_in_per_sqrt_s;
        if !(q.is_finite() && (0.0..=1e4).contains(&q)) {
            nav_bail!("`ins.random_walk_in_per_sqrt_s` = {q}: must be in 0..=10000");
        }
        for (what, v) in
            [("heading_error_deg", self.heading_error_deg), ("heading_drift_deg_per_h", self.heading_drift_deg_per_h)]
        {
            if !(v.is_finite() && v.abs() <= 1e6) {
                nav_bail!("`ins.{what}` = {v}: must be finite and within +-1e6 degrees");
            }
        }
        Ok(())
    }

    /// The heading error at time `t_s`, degrees.
    pub fn heading_at(&self, t_s: f64) -> f64 {
        self.heading_error_deg + self.heading_drift_deg_per_h * t_s / 3600.0
    }

    /// The per-axis variance of the random-walk part of the position error after `t_s` seconds, square inches.
    pub fn random_walk_variance(&self, t_s: f64) -> f64 {
        self.random_walk_in_per_sqrt_s.powi(2) * t_s
    }

    /// Dead-reckons a walk: `true_xy[k]` at `times_s[k]`; the noise from `seed` (ChaCha8).
    pub fn dead_reckon(&self, true_xy: &[[f64; 2]], times_s: &[f64], seed: u64) -> DeadReckoning {
        assert_eq!(true_xy.len(), times_s.len(), "one time per position");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut motions = Vec::with_capacity(true_xy.len());
        if !true_xy.is_empty() {
            motions.push([0.0, 0.0]);
        }
        for k in 1..true_xy.len() {
            let dt = times_s[k] - times_s[k - 1];
            let d = [true_xy[k][0] - true_xy[k - 1][0], true_xy[k][1] - true_xy[k - 1][1]];
            let r = rotate(d, self.heading_at(times_s[k]));
            let sd = self.random_walk_in_per_sqrt_s * dt.sqrt();
            let (nx, ny): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
            motions.push([
                r[0] + self.velocity_bias_in_s[0] * dt + sd * nx,
                r[1] + self.velocity_bias_in_s[1] * dt + sd * ny,
            ]);
        }
        let start = true_xy
            .first()
            .map_or([0.0, 0.0], |p| [p[0] + self.initial_offset_in[0], p[1] + self.initial_offset_in[1]]);
        DeadReckoning { start, motions }
    }
}

/// `v` rotated by `deg` degrees (from +x toward +y).
pub fn rotate(v: [f64; 2], deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The dead-reckoned walk: the INS position at frame 0 and each frame's displacement (frame 0's is zero).
#[derive(Debug, Clone, PartialEq)]
pub struct DeadReckoning {
    /// INS position at frame 0.
    pub start: [f64; 2],
    /// Dead-reckoned displacement since the previous frame, per frame.
    pub motions: Vec<[f64; 2]>,
}

impl DeadReckoning {
    /// The INS-only positions: the start plus the running sum of displacements.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        let mut p = self.start;
        self.motions
            .iter()
            .map(|m| {
                p = [p[0] + m[0], p[1] + m[1]];
                p
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, step: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
        ((0..n).map(|k| [k as f64 * step, -3.0]).collect(), (0..n).map(|k| k as f64 * 0.5).collect())
    }

    #[test]
    fn zero_drift_dead_reckons_the_true_path() {
        let (xy, t) = line(50, 6.0);
        let dr = InsModel::default().dead_reckon(&xy, &t, 7);
        assert_eq!(dr.start, xy[0]);
        for (p, q) in dr.positions().iter().zip(&xy) {
            assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9, "{p:?} {q:?}");
        }
    }

    #[test]
    fn a_heading_error_rotates_each_displacement_by_that_angle() {
        let (xy, t) = line(5, 10.0);
        let m = InsModel { heading_error_deg: 30.0, ..Default::default() };
        let dr = m.dead_reckon(&xy, &t, 1);
        for d in &dr.motions[1..] {
            assert!((d[0] - 10.0 * 30f64.to_radians().cos()).abs() < 1e-12, "{d:?}");
            assert!((d[1] - 10.0 * 30f64.to_radians().sin()).abs() < 1e-12, "{d:?}");
        }
        // A drift of 3600 deg/h turns by one more degree per second.
        let m = InsModel { heading_drift_deg_per_h: 3600.0, ..Default::default() };
        let dr = m.dead_reckon(&xy, &t, 1);
        let angle = dr.motions[4][1].atan2(dr.motions[4][0]).to_degrees();
        assert!((angle - 2.0).abs() < 1e-9, "frame 4 is at t = 2 s: {angle}");
    }

    #[test]
    fn the_random_walk_variance_grows_as_q_squared_t() {
        let (xy, t) = line(41, 6.0);
        let m = InsModel { random_walk_in_per_sqrt_s: 1.5, ..Default::default() };
        let runs = 4000;
        for k in [10usize, 40] {
            let errors: Vec<f64> =
                (0..runs).map(|seed| m.dead_reckon(&xy, &t, seed).positions()[k][0] - xy[k][0]).collect();
            let mean = errors.iter().sum::<f64>() / runs as f64;
            let var = errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (runs - 1) as f64;
            let expected = m.random_walk_variance(t[k]);
            // The sample variance's relative standard deviation is sqrt(2 / (n - 1)) = 2.2%; allow 5 of them.
            let bound = 5.0 * (2.0 / (runs as f64 - 1.0)).sqrt();
            assert!((var / expected - 1.0).abs() < bound, "frame {k}: variance {var}, formula {expected}");
            assert!(mean.abs() < 5.0 * (expected / runs as f64).sqrt(), "frame {k}: mean {mean}");
        }
    }

    #[test]
    fn a_bias_adds_b_t_and_the_offset_shifts_the_start() {
        let (xy, t) = line(11, 6.0);
        let m = InsModel { initial_offset_in: [2.0, -1.0], velocity_bias_in_s: [0.5, 0.25], ..Default::default() };
        let p = m.dead_reckon(&xy, &t, 0).positions();
        assert!((p[10][0] - xy[10][0] - (2.0 + 0.5 * 5.0)).abs() < 1e-9);
        assert!((p[10][1] - xy[10][1] - (-1.0 + 0.25 * 5.0)).abs() < 1e-9);
    }

    #[test]
    fn bad_parameters_are_named() {
        let m = InsModel { random_walk_in_per_sqrt_s: -1.0, ..Default::default() };
        assert!(m.check().unwrap_err().0.contains("random_walk_in_per_sqrt_s"));
        let m = InsModel { heading_error_deg: f64::NAN, ..Default::default() };
        assert!(m.check().unwrap_err().0.contains("heading_error_deg"));
        assert!(InsModel::default().check().is_ok());
    }
}
