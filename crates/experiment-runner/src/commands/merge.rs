//! `driftlock merge DIR ... --out DIR`: combine shard outputs of one
//! experiment into one result, identical to an unsharded run (timing aside).

use super::plot::loaded_from;
use crate::exec::manifest::Manifest;
use crate::kinds::checks::Checks;
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `driftlock merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// Shard output directories of the same experiment.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite `--out` if it holds something else.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn run(args: MergeArgs, extensions: &[&dyn Checks]) -> Result<()> {
    let mut manifests = Vec::new();
    for d in &args.dirs {
        let (m, _) = loaded_from(d, extensions)?;
        if m.finished.is_empty() {
            bail!("{}: the run has not finished (resume it first)", d.display());
        }
        manifests.push(m);
    }
    let first = &manifests[0];
    for (m, d) in manifests.iter().zip(&args.dirs).skip(1) {
        if m.experiment_sha256 != first.experiment_sha256 {
            bail!(
                "{} holds experiment `{}` ({}…), {} holds `{}` ({}…): shards must come from one experiment",
                args.dirs[0].display(),
                first.experiment,
                &first.experiment_sha256[..12],
                d.display(),
                m.experiment,
                &m.experiment_sha256[..12]
            );
        }
    }
    let (_, loaded) = loaded_from(&args.dirs[0], extensions)?;
    if args.out.join("manifest.json").is_file() && !args.force {
        let m = Manifest::read(&args.out)?;
        if m.map(|m| m.experiment_sha256 != first.experiment_sha256).unwrap_or(true) {
            bail!("{} holds a different result; use --force", args.out.display());
        }
    }
    let units = loaded.merge(&args.dirs, &args.out)?;
    let mut m = first.clone();
    m.shard = None;
    m.merged_from = args.dirs.iter().map(|d| d.display().to_string()).collect();
    m.trials = units;
    m.started = manifests.iter().map(|m| m.started.clone()).min().unwrap_or_default();
    m.finished = manifests.iter().map(|m| m.finished.clone()).max().unwrap_or_default();
    m.write(&args.out)?;
    println!("{}", args.out.join("report.md").display());
    Ok(())
}
