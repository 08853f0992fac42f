//! Options shared by the commands that simulate a scan: terrain, pose,
//! pattern, ranging, noise and seed, and the [`World`] they build.

use crate::spec::{Parsed, WorldSpec};
use anyhow::{bail, Context, Result};
use clap::Args;
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, Scanner, Terrain, TerrainSpec};

/// The simulated world on the command line.
#[derive(Debug, Clone, Args)]
pub struct WorldArgs {
    /// Terrain: thesis, flat, plane, ridges, ripples, fbm or dem:PATH, with
    /// options as NAME:key=value,... (e.g. ripples:count=8 or dem:FILE.asc,cell_in=12).
    #[arg(long, default_value = "thesis")]
    pub terrain: String,
    /// True pose X,Y,Z or X,Y,Z,AZ,EL,ROLL in inches and degrees (z down).
    #[arg(long, default_value = Pose::REFERENCE_TEXT, allow_hyphen_values = true)]
    pub pose: String,
    /// Scan pattern: thesis, erim or rect:ROWSxCOLS,EL0,EL1,AZ0,AZ1.
    #[arg(long, default_value = "thesis")]
    pub pattern: String,
    /// Ranging: march, exact or exact-bilinear.
    #[arg(long, default_value = "march", value_parser = clap::builder::PossibleValuesParser::new(terrain_sim::ranging::RANGING_NAMES))]
    pub ranging: String,
    /// Range noise: none, gaussian or listing.
    #[arg(long, default_value = "gaussian", value_parser = clap::builder::PossibleValuesParser::new(terrain_sim::noise::NOISE_NAMES))]
    pub noise: String,
    /// Range-variance constants: listing (sigma1^2 = 0.0001) or text (0.04).
    #[arg(long, default_value = "listing", value_parser = clap::builder::PossibleValuesParser::new(["listing", "text"]))]
    pub noise_constants: String,
    /// Quantize measured ranges to the ERIM's 0.125-ft (1.5-in) resolution.
    #[arg(long)]
    pub quantize: bool,
    /// Maximum range, inches.
    #[arg(long, default_value_t = terrain_sim::DEFAULT_MAX_RANGE_IN, allow_hyphen_values = true)]
    pub max_range: f64,
    /// Seed for random terrains and Gaussian noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// A terrain, a scanner, a noise model and a true pose, validated.
pub struct World {
    /// The terrain (also the stored map).
    pub terrain: Terrain,
    /// Pattern, ranging and maximum range.
    pub scanner: Scanner,
    /// Range noise.
    pub noise: RangeNoise,
    /// The true pose.
    pub pose: Pose,
    /// Seed.
    pub seed: u64,
}

/// Builds the terrain named by `--terrain` (and `--seed` for random ones).
pub fn build_terrain(spec: &str, seed: Option<u64>) -> Result<Terrain> {
    let mut spec = TerrainSpec::parse(spec)?;
    if let Some(s) = seed {
        spec.set_seed(s);
    }
    Ok(spec.build()?)
}

impl WorldArgs {
    /// Validates every option and builds the world; the scan from the pose
    /// must have at least one beam on the map.
    pub fn build(&self) -> Result<World> {
        let pose = Pose::parse(&self.pose).map_err(anyhow::Error::msg).context("--pose")?;
        let spec = WorldSpec {
            pattern: Parsed::new(&self.pattern).map_err(anyhow::Error::msg)?,
            ranging: Ranging::parse(&self.ranging).map_err(anyhow::Error::msg)?,
            noise: NoiseKind::parse(&self.noise).map_err(anyhow::Error::msg)?,
            noise_constants: Parsed::new(&self.noise_constants).map_err(anyhow::Error::msg)?,
            quantize: self.quantize,
        };
        if !(self.max_range.is_finite() && self.max_range > 0.0 && self.max_range <= terrain_sim::MAX_LENGTH_IN) {
            bail!(
                "--max-range {:e} must be a positive number of inches, at most {:e}",
                self.max_range,
                terrain_sim::MAX_LENGTH_IN
            );
        }
        let terrain = build_terrain(&self.terrain, Some(self.seed))?;
        let mut scanner = spec.scanner();
        scanner.max_range_in = self.max_range;
        let world = World { terrain, scanner, noise: spec.noise(), pose, seed: self.seed };
        world.check_pose_sees_the_map()?;
        Ok(world)
    }
}

impl World {
    /// Fails when no beam of the scan from the true pose reaches the map.
    pub fn check_pose_sees_the_map(&self) -> Result<()> {
        let hits = self.scanner.ranges(&self.terrain, &self.pose).iter().filter(|r| r.is_some()).count();
        if hits == 0 {
            let (x0, x1, y0, y1) = self.terrain.extent_in();
            bail!(
                "pose ({}, {}, {}): no beam of the {} scan reaches the map (x {x0}..{x1}, y {y0}..{y1} in)",
                self.pose.x_in,
                self.pose.y_in,
                self.pose.z_in,
                self.scanner.pattern.name()
            );
        }
        Ok(())
    }
}

/// Parses `A,B` into two finite numbers.
pub fn parse_pair(text: &str, what: &str) -> Result<[f64; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        bail!("{what} `{text}` must be two numbers A,B");
    }
    let mut out = [0.0; 2];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .with_context(|| format!("{what} `{text}`: `{p}` is not a finite number"))?;
    }
    Ok(out)
}
