//! `driftlock run`: run experiment files (or the embedded default suite).

use crate::exec::{RunOptions, Shard};
use crate::kinds::checks::Checks;
use crate::kinds::{write_suite_report, Loaded};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// The default suite, embedded so `cargo run --release` needs no file:
/// a quick lock-in sweep and a stationary walker.
pub const DEFAULT_SUITE: &[(&str, &str)] = &[
    ("experiments/default/lockin.toml", include_str!("../../../../experiments/default/lockin.toml")),
    ("experiments/default/stationary.toml", include_str!("../../../../experiments/default/stationary.toml")),
];

/// Arguments of `driftlock run`.
#[derive(Debug, Clone, Args, Default)]
#[command(
    after_help = "Examples:\n  driftlock run                                  # the default suite into results/default/\n  driftlock run experiments/thesis/*.toml --quick  # a smoke run of the thesis suite"
)]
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
    /// Run only shard K of N (trials whose index is K-1 mod N); merge with
    /// `driftlock merge`. `slurm`: this SLURM array task's shard
    /// (SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT).
    #[arg(long)]
    pub shard: Option<String>,
    /// Complete an interrupted run without redoing finished trials.
    #[arg(long)]
    pub resume: bool,
    /// Replace an output directory that holds a different experiment, an
    /// interrupted run or files that are not driftlock's (the new run is
    /// written beside it and replaces it only when complete).
    #[arg(long)]
    pub force: bool,
    /// Shrink every experiment to a smoke run (README.md, under `run`, says what it keeps).
    #[arg(long)]
    pub quick: bool,
}

/// The parent of the results directories: `--out`, else `results` (or
/// `results/quick` with `--quick`).
pub fn out_root(args: &RunArgs) -> PathBuf {
    args.out.clone().unwrap_or_else(
        || {
            if args.quick {
                PathBuf::from("results/quick")
            } else {
                PathBuf::from("results")
            }
        },
    )
}

/// Loads and checks every experiment before anything runs.
pub fn load_all(args: &RunArgs, extensions: &[&dyn Checks]) -> Result<Vec<Loaded>> {
    let sources: Vec<(String, String)> = if args.experiments.is_empty() {
        DEFAULT_SUITE.iter().map(|(n, t)| (format!("<embedded:{n}>"), t.to_string())).collect()
    } else {
        args.experiments
            .iter()
            .map(|p| {
                let text = crate::exec::input::read_text_limited(
                    p,
                    crate::exec::input::MAX_EXPERIMENT_BYTES,
                    "an experiment file",
                )?;
                Ok((p.display().to_string(), text))
            })
            .collect::<Result<_>>()?
    };
    let mut out = Vec::new();
    let mut dirs = BTreeSet::new();
    let root = out_root(args);
    for (source, text) in sources {
        let loaded = Loaded::parse(&text, &source, extensions, args.quick)?;
        let dir = loaded.output_dir(&root);
        if !dirs.insert(dir.clone()) {
            bail!("{source}: another experiment also writes {}; give each a different `name`", dir.display());
        }
        out.push(loaded);
    }
    // A suite's report goes to OUT/SUITE/report.md: no experiment may write there.
    for l in &out {
        if let Some(suite) = &l.experiment.header().suite {
            let suite_dir = root.join(suite);
            if let Some(other) = out.iter().find(|o| o.output_dir(&root) == suite_dir) {
                bail!(
                    "{}: suite `{suite}` writes its report into {}, which experiment `{}` ({}) also writes; rename the suite or the experiment",
                    l.source,
                    suite_dir.display(),
                    other.experiment.header().name,
                    other.source
                );
            }
            if suite_dir.join(crate::exec::manifest::MANIFEST_FILE).is_file() {
                bail!(
                    "{}: suite `{suite}` writes its report into {}, which holds an experiment's results; rename the suite or use another --out",
                    l.source,
                    suite_dir.display()
                );
            }
        }
    }
    Ok(out)
}

/// Runs the command; returns the report paths written.
pub fn run(args: RunArgs, extensions: &[&dyn Checks]) -> Result<Vec<PathBuf>> {
    if let Some(t) = args.threads {
        crate::exec::limits::check_threads(t)?;
    }
    let shard = args.shard.as_deref().map(Shard::parse_arg).transpose()?;
    let loaded = load_all(&args, extensions)?;
    let opts = RunOptions {
        out: out_root(&args),
        threads: args.threads,
        shard,
        resume: args.resume,
        force: args.force,
        quick: args.quick,
    };
    // Plan (build terrains, sample poses, check estimators and walkers) for every experiment before any output.
    let plans = loaded.iter().map(Loaded::plan).collect::<Result<Vec<_>>>()?;
    // Every destination is checked before the first experiment writes anything.
    for (l, plan) in loaded.iter().zip(&plans) {
        crate::exec::check_destination(
            &l.output_dir(&opts.out),
            &crate::exec::manifest::experiment_hash(&l.text, opts.quick),
            &opts,
            plan.names().0,
        )
        .with_context(|| l.source.clone())?;
    }
    let mut reports = Vec::new();
    let mut suites: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (l, plan) in loaded.iter().zip(&plans) {
        let dir = l.output_dir(&opts.out);
        let started = std::time::Instant::now();
        let (ran, _) = plan.run(&opts)?;
        let h = l.experiment.header();
        eprintln!(
            "{}: {ran} {} in {:.1} s -> {}",
            h.name,
            plan.names().1,
            started.elapsed().as_secs_f64(),
            dir.display()
        );
        reports.push(dir.join("report.md"));
        if let Some(s) = &h.suite {
            suites.entry(s.clone()).or_default().push(h.name.clone());
        }
    }
    for (suite, names) in &suites {
        let suite_dir = opts.out.join(suite);
        let mut all = super::plot::experiments_in(&suite_dir)?;
        for n in names {
            if !all.contains(n) {
                all.push(n.clone());
            }
        }
        let lock = crate::exec::lock::DirLock::acquire(&suite_dir)?;
        reports.push(write_suite_report(&suite_dir, suite, &all, extensions)?);
        lock.check_held()?;
        drop(lock);
    }
    for r in &reports {
        println!("{}", r.display());
    }
    Ok(reports)
}
