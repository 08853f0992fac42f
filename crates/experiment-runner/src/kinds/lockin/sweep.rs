//! A lock-in experiment expanded into its trials, in a fixed order.
//!
//! Trials are numbered terrain by terrain, then sigma, then offset point,
//! then INS heading error, then repetition. Trial `i`'s seed is `mix_seed(experiment_seed, i)`; its
//! direction (for evenly spaced directions) is `r mod N` of repetition `r`,
//! or a uniform draw from its seed for `"random"`; its pose is
//! `poses[(r / N) mod P]` (`poses[r mod P]` for random directions and for
//! `[dx, dy]` offsets). Nothing depends on the order trials are run in, so
//! neither does any result.

use super::spec::{Directions, LockInSpec, OffsetUniform, Offsets};
use crate::seeds::mix_seed;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One trial of a sweep: every axis value and its seed.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPoint {
    /// Trial index (0-based, the sweep order).
    pub index: u64,
    /// Index into the experiment's terrains.
    pub terrain: usize,
    /// Index into the terrain's poses.
    pub pose: usize,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Offset magnitude, inches (for `[dx, dy]` offsets: the offset's norm).
    pub offset_in: f64,
    /// Offset direction, degrees from +x toward +y.
    pub direction_deg: f64,
    /// The offset `[dx, dy]`, inches.
    pub offset: [f64; 2],
    /// INS heading error (INS minus truth), degrees.
    pub heading_error_deg: f64,
    /// Repetition within the axis point.
    pub rep: usize,
    /// The trial's seed.
    pub seed: u64,
}

/// The offset points of the sweep: `(magnitude, Some([dx, dy]))` for `[dx,
/// dy]` offsets, `(magnitude, None)` for magnitudes with directions.
pub fn offset_points(c: &LockInSpec) -> Vec<(f64, Option<[f64; 2]>)> {
    match &c.offsets {
        Offsets::Grid(g) => {
            let n = ((g.max_in - g.min_in) / g.step_in + 1e-9).floor() as usize + 1;
            let axis: Vec<f64> = (0..n).map(|i| g.min_in + i as f64 * g.step_in).collect();
            let mut pts = Vec::with_capacity(n * n);
            for &dy in axis.iter().rev() {
                for &dx in &axis {
                    pts.push((dx.hypot(dy), Some([dx, dy])));
                }
            }
            pts
        }
        Offsets::Points(p) => p.iter().map(|&d| (d[0].hypot(d[1]), Some(d))).collect(),
        Offsets::Uniform(u) => {
            uniform_offsets(c.header.seed, u).into_iter().map(|d| (d[0].hypot(d[1]), Some(d))).collect()
        }
        Offsets::Magnitudes { values, .. } => values.iter().map(|&m| (m, None)).collect(),
    }
}

/// Every trial of the sweep, given the number of poses per terrain (with
/// `reference_trials`, the reference pose is the last pose of each terrain:
/// repetitions `trials..trials + reference_trials` use it, with directions
/// `(rep - trials) mod N`).
pub fn trials(c: &LockInSpec, poses_per_terrain: &[usize]) -> Vec<TrialPoint> {
    let points = offset_points(c);
    let even = match c.offsets {
        Offsets::Magnitudes { directions: Directions::Even(n), .. } => Some(n),
        _ => None,
    };
    let mut out = Vec::new();
    let mut index = 0u64;
    for (t, &n_all) in poses_per_terrain.iter().enumerate() {
        let n_poses = if c.reference_trials > 0 { n_all - 1 } else { n_all };
        for &sigma_in in &c.sigmas_in {
            for (&(magnitude, grid), &heading_error_deg) in
                points.iter().flat_map(|p| c.heading_errors_deg.iter().map(move |h| (p, h)))
            {
                for rep in 0..c.trials + c.reference_trials {
                    let seed = mix_seed(c.header.seed, index);
                    let at_reference = rep >= c.trials;
                    let r = if at_reference { rep - c.trials } else { rep };
                    let (direction_deg, offset, pose) = match (grid, even) {
                        (Some(d), _) => (d[1].atan2(d[0]).to_degrees(), d, r % n_poses),
                        (None, Some(n)) => {
                            let a = 360.0 * (r % n) as f64 / n as f64;
                            (a, polar(magnitude, a), (r / n) % n_poses)
                        }
                        (None, None) => {
                            let a = ChaCha8Rng::seed_from_u64(mix_seed(seed, 0xD1EC)).random_range(0.0..360.0);
                            (a, polar(magnitude, a), r % n_poses)
                        }
                    };
                    let pose = if at_reference { n_poses } else { pose };
                    out.push(TrialPoint {
                        index,
                        terrain: t,
                        pose,
                        sigma_in,
                        offset_in: magnitude,
                        direction_deg,
                        offset,
                        heading_error_deg,
                        rep,
                        seed,
                    });
                    index += 1;
                }
            }
        }
    }
    out
}

/// The points of an [`OffsetUniform`], drawn in order from the experiment's
/// seed (their own stream, so adding them moves no other draw).
pub fn uniform_offsets(seed: u64, u: &OffsetUniform) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(seed, 0x000F_F5E7));
    (0..u.count).map(|_| [rng.random_range(-u.max_in..=u.max_in), rng.random_range(-u.max_in..=u.max_in)]).collect()
}

fn polar(m: f64, deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    // Exact zeros for the axis directions keep CSVs tidy.
    let clean = |v: f64| if v.abs() < 1e-12 * m.max(1.0) { 0.0 } else { v };
    [clean(m * c), clean(m * s)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_offsets_are_seeded_real_valued_and_inside_the_square() {
        let u = OffsetUniform { max_in: 48.0, count: 500 };
        let a = uniform_offsets(7, &u);
        assert_eq!(a, uniform_offsets(7, &u), "the same seed, the same starts");
        assert_ne!(a, uniform_offsets(8, &u), "another seed, other starts");
        assert_eq!(a.len(), 500);
        assert!(a.iter().flatten().all(|v| v.abs() <= 48.0));
        // Not on a lattice: hardly any component is a whole number of inches.
        assert!(a.iter().flatten().filter(|v| v.fract() == 0.0).count() < 2);
        // Both halves of each axis are used.
        assert!(a.iter().any(|d| d[0] < -24.0) && a.iter().any(|d| d[1] > 24.0));
    }
}
