//! `poses`: the true poses of a lock-in sweep or of the extra walker runs
//! of a mapping experiment: the reference pose, a list, or a seeded sample
//! over the map.

use anyhow::{bail, Context, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use terrain_sim::{Pose, Scanner, Terrain};

/// `poses` as written: `"reference"`, `[[x, y, z], ...]` or `{ sample = N, ... }`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PosesFile {
    /// `"reference"`.
    Named(String),
    /// `[[x, y, z], ...]` or with angles `[x, y, z, az, el, roll]`.
    List(Vec<Vec<f64>>),
    /// `{ sample = N, seed = S, z_in = -120 }`.
    Sample(PoseSample),
}

impl Default for PosesFile {
    fn default() -> Self {
        PosesFile::Named("reference".into())
    }
}

/// A seeded sample of level poses whose noise-free scan has every beam on the map.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSample {
    /// Number of poses.
    pub sample: usize,
    /// Sampling seed.
    #[serde(default = "one")]
    pub seed: u64,
    /// Scanner z, inches (default -120: 120 in above the datum).
    #[serde(default = "z_default")]
    pub z_in: f64,
    /// Keep the scan footprint this far inside the map edges, inches (default 48).
    #[serde(default = "margin_default")]
    pub margin_in: f64,
}

fn one() -> u64 {
    1
}
fn z_default() -> f64 {
    -120.0
}
fn margin_default() -> f64 {
    48.0
}

/// Checked true poses.
#[derive(Debug, Clone, PartialEq)]
pub enum PosesSpec {
    /// The reference pose (150, -303.125, -120), level ([`Pose::reference`]).
    Reference,
    /// Listed poses.
    List(Vec<Pose>),
    /// A seeded sample.
    Sample {
        /// Number of poses.
        sample: usize,
        /// Sampling seed.
        seed: u64,
        /// Scanner z, inches.
        z_in: f64,
        /// Footprint margin inside the map edges, inches.
        margin_in: f64,
    },
}

/// A pose from `[x, y, z]` or `[x, y, z, az, el, roll]`.
pub fn pose_from_vec(v: &[f64]) -> Result<Pose> {
    let text = v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",");
    Pose::parse(&text).map_err(anyhow::Error::msg)
}

impl PosesFile {
    /// Checks the value.
    pub fn check(&self) -> Result<PosesSpec> {
        Ok(match self {
            PosesFile::Named(n) if n == "reference" => PosesSpec::Reference,
            PosesFile::Named(n) => {
                bail!("`poses` = {n:?}: must be \"reference\", a list of poses or {{ sample = N, seed = S }}")
            }
            PosesFile::List(l) if l.is_empty() => bail!("`poses` is empty"),
            PosesFile::List(l) => {
                PosesSpec::List(l.iter().map(|p| pose_from_vec(p).context("`poses`")).collect::<Result<_>>()?)
            }
            PosesFile::Sample(s) => {
                if s.sample == 0 || s.sample > 100_000 {
                    bail!("`poses.sample` = {}: must be in 1..=100000", s.sample);
                }
                if !s.z_in.is_finite() || !s.margin_in.is_finite() || s.margin_in < 0.0 {
                    bail!("`poses`: z_in and margin_in must be finite, margin_in >= 0");
                }
                PosesSpec::Sample { sample: s.sample, seed: s.seed, z_in: s.z_in, margin_in: s.margin_in }
            }
        })
    }
}

impl PosesSpec {
    /// How many poses (the reference pose is one).
    pub fn len(&self) -> usize {
        match self {
            PosesSpec::Reference => 1,
            PosesSpec::List(l) => l.len(),
            PosesSpec::Sample { sample, .. } => *sample,
        }
    }

    /// The label result rows give these poses: `reference`, `listed` or `sampled`.
    pub fn label(&self) -> &'static str {
        match self {
            PosesSpec::Reference => "reference",
            PosesSpec::List(_) => "listed",
            PosesSpec::Sample { .. } => "sampled",
        }
    }

    /// Whether there are none (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Keeps at most `keep` poses (a smoke run).
    pub fn truncate(&mut self, keep: usize) {
        match self {
            PosesSpec::Reference => {}
            PosesSpec::List(l) => l.truncate(keep),
            PosesSpec::Sample { sample, .. } => *sample = (*sample).min(keep),
        }
    }

    /// The poses on a terrain: the reference pose, the listed ones, or a
    /// seeded sample (stream `terrain_index` of the sampling seed) whose
    /// noise-free scan has every beam at least `margin_in` inside the map.
    /// Every pose must have at least one beam on the map.
    pub fn on(&self, terrain: &Terrain, scanner: &Scanner, terrain_index: usize) -> Result<Vec<Pose>> {
        let poses = match self {
            PosesSpec::Reference => vec![Pose::reference()],
            PosesSpec::List(l) => l.clone(),
            &PosesSpec::Sample { sample, seed, z_in, margin_in } => {
                let mut rng = ChaCha8Rng::seed_from_u64(crate::seeds::mix_seed(seed, terrain_index as u64));
                let (x0, x1, y0, y1) = terrain.extent_in();
                let (lo_x, hi_x, lo_y, hi_y) = (x0 + margin_in, x1 - margin_in, y0 + margin_in, y1 - margin_in);
                if lo_x >= hi_x || lo_y >= hi_y {
                    bail!("`poses.margin_in` = {} leaves no room on terrain {}", margin_in, terrain.name());
                }
                let mut poses = Vec::with_capacity(sample);
                let mut attempts = 0;
                while poses.len() < sample {
                    attempts += 1;
                    if attempts > 2000 * sample.max(1) {
                        bail!(
                            "`poses`: could not sample {} poses on terrain {} whose scans stay inside the map (margin {} in)",
                            sample,
                            terrain.name(),
                            margin_in
                        );
                    }
                    let p = Pose::level(rng.random_range(lo_x..hi_x), rng.random_range(lo_y..hi_y), z_in);
                    if footprint_inside(terrain, scanner, &p, margin_in) {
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
