//! In-process entry points for the fuzz harness (`tests/tests/fuzz.rs`):
//! the parsers an experiment file and a command line go through, run
//! without touching the file system. Not a stable API.

use crate::cli::{Cli, Command};
use crate::commands;
use crate::exec::{limits, Shard};
use crate::kinds::checks::Checks;
use crate::kinds::Loaded;
use crate::spec::{Parsed, Syntax};
use anyhow::{bail, Context, Result};
use clap::Parser;

/// Parses and checks experiment text as `driftlock run` does before it
/// plans (every key, with the extensions `extensions`), shrunk when `quick`.
pub fn experiment(text: &str, quick: bool, extensions: &[&dyn Checks]) -> Result<()> {
    Loaded::parse(text, "fuzz.toml", extensions, quick).map(|_| ())
}

/// [`experiment`], then the plan (terrains built, poses sampled, stored
/// maps and estimators built): everything `run` checks before any output.
pub fn experiment_plan(text: &str, extensions: &[&dyn Checks]) -> Result<()> {
    let loaded = Loaded::parse(text, "fuzz.toml", extensions, false)?;
    loaded.plan().map(|_| ())
}

/// Checks the world options' values (nothing is built).
fn world(w: &commands::world_args::WorldArgs) -> Result<()> {
    terrain_sim::Pose::parse(&w.pose).map_err(anyhow::Error::msg).context("--pose")?;
    Parsed::<terrain_sim::ScanPattern>::new(&w.pattern).map_err(anyhow::Error::msg)?;
    terrain_sim::Ranging::parse(&w.ranging).map_err(anyhow::Error::msg)?;
    terrain_sim::NoiseKind::parse(&w.noise).map_err(anyhow::Error::msg)?;
    terrain_sim::TerrainSpec::parse(&w.terrain)?;
    if !(w.max_range.is_finite() && w.max_range > 0.0 && w.max_range <= terrain_sim::MAX_LENGTH_IN) {
        bail!("--max-range {:e}", w.max_range);
    }
    Ok(())
}

/// Parses `args` (without the program name) as `driftlock` does and checks
/// the values each command checks before it reads or builds anything.
pub fn command_line(args: &[String]) -> Result<()> {
    let argv = std::iter::once("driftlock".to_string()).chain(args.iter().cloned());
    let cli = match Cli::try_parse_from(argv) {
        Ok(c) => c,
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            return Ok(())
        }
        Err(e) => bail!("{}", e.render()),
    };
    let Some(command) = cli.command else { return Ok(()) };
    match command {
        Command::Terrain(a) => {
            terrain_sim::TerrainSpec::parse(&a.terrain)?;
        }
        Command::Scan(a) => world(&a.world)?,
        Command::Estimate(a) => {
            world(&a.world)?;
            if !(a.sigma.is_finite() && a.sigma > 0.0) {
                bail!("--sigma");
            }
            limits::check_length("--sigma", a.sigma)?;
            for v in commands::world_args::parse_pair(&a.offset, "--offset")? {
                limits::check_length("--offset", v)?;
            }
            let config = estimators::EstimatorConfig::parse(&a.estimator)?;
            config.build()?;
            limits::check_estimator_at("--estimator", &config, a.sigma)?;
            estimators::CriterionKind::parse(&a.criterion).map_err(anyhow::Error::msg)?;
        }
        Command::Map(a) => {
            world(&a.world)?;
            for c in a.cells.split(',').filter(|s| !s.trim().is_empty()) {
                elevation_map::TrackedCell::parse_text(c).map_err(anyhow::Error::msg)?;
            }
            for v in commands::world_args::parse_pair(&a.ins_offset, "--ins-offset")? {
                limits::check_length("--ins-offset", v)?;
            }
            elevation_map::VarianceModel::parse(&a.variance).map_err(anyhow::Error::msg)?;
        }
        Command::Run(a) => {
            if let Some(t) = a.threads {
                limits::check_threads(t)?;
            }
            if let Some(s) = &a.shard {
                Shard::parse(s)?;
            }
        }
        Command::Slurm(a) => {
            if a.tasks == 0 || a.tasks > commands::slurm::MAX_TASKS {
                bail!("--tasks");
            }
        }
        Command::List(_) | Command::Plot(_) | Command::Merge(_) | Command::Compare(_) => {}
    }
    Ok(())
}

/// Parses DEM text (as `dem:PATH,cell_in=...` would read it) and checks the
/// terrain it makes as every terrain is checked.
pub fn dem(text: &str, options: &terrain_sim::DemOptions) -> Result<()> {
    let t = terrain_sim::dem::parse_dem(text, std::path::Path::new("fuzz.asc"), options)?;
    terrain_sim::generators::check_altitudes("dem:fuzz.asc", &t, true)?;
    Ok(())
}

/// Parses the text of a waypoints CSV (as a walk's `trajectory = { kind =
/// "csv", path = ... }` reads it) into a path whose vertices are checked.
pub fn waypoints(text: &str) -> Result<()> {
    navigation::parse_waypoints(text.as_bytes(), std::path::Path::new("fuzz.csv"))?;
    Ok(())
}
