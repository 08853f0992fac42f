//! Expanding a lock-in experiment into its trials, in a fixed order.
//!
//! Trials are numbered terrain by terrain, then sigma, then offset point,
//! then repetition. Trial `i`'s seed is `mix_seed(experiment_seed, i)`; its
//! direction (for evenly spaced directions) is `r mod N` of repetition `r`,
//! or a uniform draw from its seed for `"random"`; its pose is
//! `poses[(r / N) mod P]` (`poses[r mod P]` for random directions). Nothing
//! depends on the order trials are run in, so neither does any result.

use crate::config::{pose_from_vec, Directions, LockInConfig, PosesConfig};
use crate::trial::mix_seed;
use anyhow::{bail, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_sim::{Pose, Scanner, Terrain};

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
    /// Offset magnitude, inches (for a grid: the offset's norm).
    pub offset_in: f64,
    /// Offset direction, degrees from +x toward +y.
    pub direction_deg: f64,
    /// The offset `[dx, dy]`, inches.
    pub offset: [f64; 2],
    /// Repetition within the axis point.
    pub rep: usize,
    /// The trial's seed.
    pub seed: u64,
}

/// The offset points of the sweep: `(magnitude, Some([dx, dy]))` for a grid,
/// `(magnitude, None)` for magnitudes with directions.
pub fn offset_points(c: &LockInConfig) -> Vec<(f64, Option<[f64; 2]>)> {
    match &c.offset_grid {
        Some(g) => {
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
        None if !c.offsets_xy_in.is_empty() => c.offsets_xy_in.iter().map(|&d| (d[0].hypot(d[1]), Some(d))).collect(),
        None => c.offsets_in.iter().map(|&m| (m, None)).collect(),
    }
}

/// Every trial of the sweep, given the number of poses per terrain (with
/// `reference_trials`, the reference pose is the last pose of each terrain:
/// repetitions `trials..trials + reference_trials` use it, with directions
/// `(rep - trials) mod N`).
pub fn trials(c: &LockInConfig, poses_per_terrain: &[usize]) -> Vec<TrialPoint> {
    let points = offset_points(c);
    let even = match c.directions {
        Directions::Even(n) => Some(n),
        Directions::Random(_) => None,
    };
    let mut out = Vec::new();
    let mut index = 0u64;
    for (t, &n_all) in poses_per_terrain.iter().enumerate() {
        let n_poses = if c.reference_trials > 0 { n_all - 1 } else { n_all };
        for &sigma_in in &c.sigmas_in {
            for &(magnitude, grid) in &points {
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

fn polar(m: f64, deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    // Exact zeros for the axis directions keep CSVs tidy.
    let clean = |v: f64| if v.abs() < 1e-12 * m.max(1.0) { 0.0 } else { v };
    [clean(m * c), clean(m * s)]
}

/// The true poses of a terrain: the reference pose, the listed ones, or a
/// seeded sample whose noise-free scan has every beam on the map. Every pose
/// must have at least one beam on the map.
pub fn poses_for(c: &LockInConfig, terrain: &Terrain, scanner: &Scanner, terrain_index: usize) -> Result<Vec<Pose>> {
    let mut poses = poses_of(&c.poses, terrain, scanner, terrain_index)?;
    if c.reference_trials > 0 {
        poses.push(Pose::reference());
    }
    Ok(poses)
}

/// The poses a `poses` value names on a terrain (see [`poses_for`]).
pub fn poses_of(which: &PosesConfig, terrain: &Terrain, scanner: &Scanner, terrain_index: usize) -> Result<Vec<Pose>> {
    let poses = match which {
        PosesConfig::Named(_) => vec![Pose::reference()],
        PosesConfig::List(l) => l.iter().map(|p| pose_from_vec(p)).collect::<Result<_>>()?,
        PosesConfig::Sample(s) => {
            let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(s.seed, terrain_index as u64));
            let (x0, x1, y0, y1) = terrain.extent_in();
            let (lo_x, hi_x, lo_y, hi_y) = (x0 + s.margin_in, x1 - s.margin_in, y0 + s.margin_in, y1 - s.margin_in);
            if lo_x >= hi_x || lo_y >= hi_y {
                bail!("`poses.margin_in` = {} leaves no room on terrain {}", s.margin_in, terrain.name());
            }
            let mut poses = Vec::with_capacity(s.sample);
            let mut attempts = 0;
            while poses.len() < s.sample {
                attempts += 1;
                if attempts > 2000 * s.sample.max(1) {
                    bail!("`poses`: could not sample {} poses on terrain {} whose scans stay inside the map (margin {} in)", s.sample, terrain.name(), s.margin_in);
                }
                let p = Pose::level(rng.random_range(lo_x..hi_x), rng.random_range(lo_y..hi_y), s.z_in);
                if footprint_inside(terrain, scanner, &p, s.margin_in) {
                    poses.push(p);
                }
            }
            poses
        }
    };
    for p in &poses {
        if scanner.ranges(terrain, p).iter().all(|r| r.is_none()) {
            bail!(
                "`poses`: pose ({}, {}, {}) is off the map of terrain {}: no beam reaches it",
                p.x_in,
                p.y_in,
                p.z_in,
                terrain.name()
            );
        }
    }
    Ok(poses)
}

/// Whether every beam from `pose` hits the terrain at least `margin_in` inside its edges.
fn footprint_inside(terrain: &Terrain, scanner: &Scanner, pose: &Pose, margin_in: f64) -> bool {
    let prepared = scanner.prepare(pose);
    let (x0, x1, y0, y1) = terrain.extent_in();
    prepared.ranges(terrain, pose.position()).iter().enumerate().all(|(i, r)| match r {
        None => false,
        Some(r) => {
            let t = prepared.tip(i, pose.position(), *r);
            t.x >= x0 + margin_in && t.x <= x1 - margin_in && t.y >= y0 + margin_in && t.y <= y1 - margin_in
        }
    })
}
