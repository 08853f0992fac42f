//! `driftlock run`: run experiment files (or the embedded default suite).

use crate::config::{self, Experiment};
use crate::run::{output_dir, LoadedExperiment, RunOptions, Shard};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

/// The default suite, embedded so `cargo run --release` needs no file:
/// a quick lock-in sweep and a stationary walker.
pub const DEFAULT_SUITE: &[(&str, &str)] = &[
    ("experiments/default/lockin.toml", include_str!("../../../../experiments/default/lockin.toml")),
    ("experiments/default/stationary.toml", include_str!("../../../../experiments/default/stationary.toml")),
];

/// Arguments of `driftlock run`.
#[derive(Debug, Clone, Args, Default)]
pub struct RunArgs {
    /// Experiment files (TOML). None: the embedded default suite.
    pub experiments: Vec<PathBuf>,
    /// Parent directory of the results: each experiment writes OUT/[SUITE/]NAME/
    /// (default `results`, or `results/quick` with --quick, so that a smoke
    /// run never meets a full run's directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run only shard K of N (trials whose index is K-1 mod N); merge with `driftlock merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Complete an interrupted run without redoing finished trials.
    #[arg(long)]
    pub resume: bool,
    /// Overwrite an output directory that holds a different experiment.
    #[arg(long)]
    pub force: bool,
    /// Shrink every experiment to a smoke run (see README).
    #[arg(long)]
    pub quick: bool,
}

/// The parent of the results directories: `--out`, else `results` (or
/// `results/quick` with `--quick`).
pub fn out_root(args: &RunArgs) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| if args.quick { PathBuf::from("results/quick") } else { PathBuf::from("results") })
}

/// Loads and validates every experiment before anything runs.
pub fn load_all(args: &RunArgs) -> Result<Vec<LoadedExperiment>> {
    let sources: Vec<(String, String)> = if args.experiments.is_empty() {
        DEFAULT_SUITE.iter().map(|(n, t)| (format!("<embedded:{n}>"), t.to_string())).collect()
    } else {
        args.experiments
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("experiment file {}: cannot read", p.display()))?;
                Ok((p.display().to_string(), text))
            })
            .collect::<Result<_>>()?
    };
    let mut out = Vec::new();
    let mut dirs = std::collections::BTreeSet::new();
    for (source, text) in sources {
        let mut experiment = config::parse(&text, &source)?;
        if args.quick {
            crate::quick::shrink(&mut experiment);
        }
        let dir = output_dir(&experiment, &out_root(args));
        if !dirs.insert(dir.clone()) {
            bail!("{source}: another experiment also writes {}; give each a different `name`", dir.display());
        }
        out.push(LoadedExperiment { experiment, text, source });
    }
    Ok(out)
}

/// Runs the command; returns the report paths written.
pub fn run(args: RunArgs) -> Result<Vec<PathBuf>> {
    if args.threads == Some(0) {
        bail!("--threads 0: must be at least 1");
    }
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    let loaded = load_all(&args)?;
    let opts = RunOptions {
        out: out_root(&args),
        threads: args.threads,
        shard,
        resume: args.resume,
        force: args.force,
        quick: args.quick,
    };
    // Plan (build terrains, sample poses, check estimators) for every experiment before any output.
    for l in &loaded {
        if let Experiment::LockIn(c) = &l.experiment {
            crate::run::plan_lockin(c).with_context(|| l.source.clone())?;
        }
    }
    let mut reports = Vec::new();
    let mut suites: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for l in &loaded {
        let dir = output_dir(&l.experiment, &opts.out);
        let started = std::time::Instant::now();
        match &l.experiment {
            Experiment::LockIn(c) => {
                let n = crate::run::run_lockin(c, l, &dir, &opts).with_context(|| l.source.clone())?;
                eprintln!(
                    "{}: {n} trials in {:.1} s -> {}",
                    c.header.name,
                    started.elapsed().as_secs_f64(),
                    dir.display()
                );
            }
            Experiment::Mapping(c) => {
                crate::mapping::run_mapping(c, l, &dir, &opts).with_context(|| l.source.clone())?;
                eprintln!(
                    "{}: {} scans in {:.1} s -> {}",
                    c.header.name,
                    c.scans,
                    started.elapsed().as_secs_f64(),
                    dir.display()
                );
            }
        }
        reports.push(dir.join("report.md"));
        if let Some(s) = &l.experiment.header().suite {
            suites.entry(s.clone()).or_default().push(l.experiment.header().name.clone());
        }
    }
    for (suite, names) in &suites {
        let suite_dir = opts.out.join(suite);
        let mut all = crate::commands::plot::experiments_in(&suite_dir)?;
        for n in names {
            if !all.contains(n) {
                all.push(n.clone());
            }
        }
        let path = crate::report::write_suite_report(&suite_dir, suite, &all)?;
        reports.push(path);
    }
    for r in &reports {
        println!("{}", r.display());
    }
    Ok(reports)
}
