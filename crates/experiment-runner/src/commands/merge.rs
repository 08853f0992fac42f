//! `driftlock merge DIR ... --out DIR`: combine shard outputs of one
//! experiment into one result, identical to an unsharded run (timing aside).

use crate::config::{self, Experiment};
use crate::manifest::Manifest;
use crate::trials_csv;
use anyhow::{bail, Context, Result};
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
pub fn run(args: MergeArgs) -> Result<()> {
    let mut manifests = Vec::new();
    for d in &args.dirs {
        let m = Manifest::read(d)?
            .with_context(|| format!("{}: no manifest.json; not a driftlock results directory", d.display()))?;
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
    let mut exp = config::parse(&first.experiment_text, &first.experiment_file)?;
    if first.quick {
        crate::quick::shrink(&mut exp);
    }
    let Experiment::LockIn(c) = &exp else {
        bail!("only lock-in experiments are sharded; `{}` is a mapping experiment", first.experiment)
    };
    let n_est = c.estimator_configs()?.len();
    let mut all = std::collections::BTreeMap::new();
    for d in &args.dirs {
        let rows = trials_csv::read_rows(&d.join("trials.csv"))?;
        for (t, r) in trials_csv::complete_trials(rows, n_est) {
            if all.insert(t, r).is_some() {
                bail!("trial {t} appears in more than one shard ({}); were the same shards given twice?", d.display());
            }
        }
    }
    if args.out.join("manifest.json").is_file() && !args.force {
        let m = Manifest::read(&args.out)?;
        if m.map(|m| m.experiment_sha256 != first.experiment_sha256).unwrap_or(true) {
            bail!("{} holds a different result; use --force", args.out.display());
        }
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    trials_csv::write_sorted(&args.out.join("trials.csv"), &all)?;
    crate::report::write_lockin_outputs(&args.out, c)?;
    let mut m = first.clone();
    m.shard = None;
    m.merged_from = args.dirs.iter().map(|d| d.display().to_string()).collect();
    m.trials = all.len() as u64;
    m.started = manifests.iter().map(|m| m.started.clone()).min().unwrap_or_default();
    m.finished = manifests.iter().map(|m| m.finished.clone()).max().unwrap_or_default();
    m.write(&args.out)?;
    println!("{}", args.out.join("report.md").display());
    Ok(())
}
