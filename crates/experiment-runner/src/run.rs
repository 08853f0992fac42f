//! Running experiments: output directories, resume, shards, threads.

use crate::config::{Experiment, LockInConfig};
use crate::manifest::{experiment_hash, Manifest};
use crate::progress::Progress;
use crate::sweep::{self, TrialPoint};
use crate::trial::{search, TrialFrames, TrialSetup};
use crate::trials_csv::{self, Appender};
use anyhow::{bail, Context, Result};
use estimators::{Estimator, EstimatorConfig};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use terrain_sim::{Pose, RangeNoise, RangeVariance, ScanPattern, Scanner, Terrain, TerrainSpec};

/// `K/N`: run trials whose index is `K-1` modulo `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard number.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// Parses `K/N` with `1 <= K <= N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || anyhow::anyhow!("--shard `{text}`: must be K/N with 1 <= K <= N, e.g. 1/2");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether trial `index` belongs to this shard.
    pub fn owns(&self, index: u64) -> bool {
        index % self.n == self.k - 1
    }
}

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Parent of the results directories.
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only one shard.
    pub shard: Option<Shard>,
    /// Complete an interrupted run.
    pub resume: bool,
    /// Overwrite a directory holding a different experiment.
    pub force: bool,
    /// Shrink to a smoke run.
    pub quick: bool,
}

/// An experiment and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedExperiment {
    /// The parsed, validated experiment (already shrunk when quick).
    pub experiment: Experiment,
    /// The file's text.
    pub text: String,
    /// The file's path, or `<embedded:NAME>`.
    pub source: String,
}

/// The results directory of an experiment.
pub fn output_dir(exp: &Experiment, out: &Path) -> PathBuf {
    let h = exp.header();
    match &h.suite {
        Some(s) => out.join(s).join(&h.name),
        None => out.join(&h.name),
    }
}

/// Builds the scanner and noise of a world config (names already validated).
pub fn scanner_and_noise(w: &crate::config::WorldConfig) -> Result<(Scanner, RangeNoise)> {
    let pattern = ScanPattern::parse(&w.pattern).map_err(anyhow::Error::msg)?;
    let variance = RangeVariance::parse(&w.noise_constants).map_err(anyhow::Error::msg)?;
    let noise = RangeNoise {
        kind: w.noise,
        variance,
        quantize_in: w.quantize.then_some(terrain_sim::noise::ERIM_RANGE_RESOLUTION_IN),
    };
    Ok((Scanner::new(pattern, w.ranging), noise))
}

/// Prepares `dir` for a run: refuses a directory holding another experiment
/// unless `force`; without `resume`, clears earlier results of this one.
/// Returns the trials already complete (resume only).
pub fn prepare_dir(
    dir: &Path,
    hash: &str,
    opts: &RunOptions,
    estimators: usize,
) -> Result<std::collections::BTreeMap<u64, Vec<trials_csv::Row>>> {
    if let Some(m) = Manifest::read(dir).ok().flatten() {
        if m.experiment_sha256 != hash && !opts.force {
            bail!(
                "{} holds a different experiment (`{}`, sha256 {}…); use --force to overwrite it or --out for another place",
                dir.display(),
                m.experiment,
                &m.experiment_sha256[..12]
            );
        }
        if m.experiment_sha256 == hash && opts.resume {
            let rows = trials_csv::read_rows(&dir.join("trials.csv"))?;
            return Ok(trials_csv::complete_trials(rows, estimators));
        }
    } else if dir.exists() && std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(false) && !opts.force {
        bail!("{} exists and is not a driftlock results directory; use --force or another --out", dir.display());
    }
    if dir.exists() {
        for name in [
            "trials.csv",
            "summary.csv",
            "manifest.json",
            "report.md",
            "cells.csv",
            "summary.json",
            "runs.csv",
            "claims.json",
        ] {
            let _ = std::fs::remove_file(dir.join(name));
        }
        let _ = std::fs::remove_dir_all(dir.join("plots"));
    }
    Ok(Default::default())
}

/// Everything a lock-in run needs, built and validated before any output.
pub struct LockInPlan {
    /// The terrains scanned.
    pub terrains: Vec<Terrain>,
    /// The stored maps, one per terrain and pose (`maps[t][p]`).
    pub maps: Vec<Vec<Terrain>>,
    /// True poses per terrain.
    pub poses: Vec<Vec<Pose>>,
    /// Scanner.
    pub scanner: Scanner,
    /// Noise.
    pub noise: RangeNoise,
    /// Estimator labels and configurations.
    pub configs: Vec<(String, EstimatorConfig)>,
    /// Built estimators.
    pub estimators: Vec<Box<dyn Estimator>>,
    /// All trials of the sweep (every shard).
    pub trials: Vec<TrialPoint>,
}

/// Builds a lock-in plan.
pub fn plan_lockin(c: &LockInConfig) -> Result<LockInPlan> {
    let (scanner, noise) = scanner_and_noise(&c.world)?;
    let terrains: Vec<Terrain> =
        c.terrains.iter().map(|t| Ok(TerrainSpec::parse(t)?.build()?)).collect::<Result<_>>()?;
    let poses: Vec<Vec<Pose>> =
        terrains.iter().enumerate().map(|(i, t)| sweep::poses_for(c, t, &scanner, i)).collect::<Result<_>>()?;
    let maps = terrains
        .iter()
        .zip(&poses)
        .map(|(t, ps)| {
            ps.iter()
                .map(|p| crate::mapping::stored_map(&c.map, t, &scanner, &noise, p, c.header.seed))
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    let configs = c.estimator_configs()?;
    let estimators =
        configs.iter().map(|(l, e)| e.build().with_context(|| format!("estimator `{l}`"))).collect::<Result<_>>()?;
    let trials = sweep::trials(c, &poses.iter().map(Vec::len).collect::<Vec<_>>());
    Ok(LockInPlan { terrains, maps, poses, scanner, noise, configs, estimators, trials })
}

/// Runs a lock-in experiment into `dir`; returns the number of trials run now.
pub fn run_lockin(c: &LockInConfig, loaded: &LoadedExperiment, dir: &Path, opts: &RunOptions) -> Result<u64> {
    let plan = plan_lockin(c)?;
    let hash = experiment_hash(&loaded.text, opts.quick);
    let mine: Vec<&TrialPoint> = plan.trials.iter().filter(|t| opts.shard.is_none_or(|s| s.owns(t.index))).collect();
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let done = prepare_dir(dir, &hash, opts, plan.estimators.len())?;
    let threads = opts.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let mut manifest = Manifest::begin(loaded, hash, opts, threads, mine.len() as u64);
    manifest.write(dir)?;
    let trials_path = dir.join("trials.csv");
    // Rewrite what is complete (dropping torn or partial trials), then append.
    trials_csv::write_sorted(&trials_path, &done)?;
    let todo: Vec<&TrialPoint> = mine.iter().copied().filter(|t| !done.contains_key(&t.index)).collect();
    let appender = Mutex::new(Appender::open(&trials_path)?);
    let progress = Progress::new(&c.header.name, mine.len() as u64, (mine.len() - todo.len()) as u64);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;
    pool.install(|| {
        todo.par_iter().try_for_each(|t| -> Result<()> {
            let rows = run_one(c, &plan, t);
            appender.lock().unwrap_or_else(|e| e.into_inner()).append(&rows)?;
            progress.inc();
            Ok(())
        })
    })?;
    progress.finish();
    drop(appender);
    let rows = trials_csv::read_rows(&trials_path)?;
    let complete = trials_csv::complete_trials(rows, plan.estimators.len());
    trials_csv::write_sorted(&trials_path, &complete)?;
    crate::report::write_lockin_outputs(dir, c)?;
    manifest.finished = crate::manifest::now_rfc3339();
    manifest.write(dir)?;
    Ok(todo.len() as u64)
}

/// One trial: frames measured once, then every estimator; one row each.
fn run_one(c: &LockInConfig, plan: &LockInPlan, t: &TrialPoint) -> Vec<Vec<String>> {
    let setup = TrialSetup {
        truth: &plan.terrains[t.terrain],
        map: &plan.maps[t.terrain][t.pose],
        scanner: &plan.scanner,
        noise: plan.noise,
        criterion: c.criterion,
        dropouts: c.dropouts,
        true_pose: plan.poses[t.terrain][t.pose],
        offset_in: t.offset,
        sigma_in: t.sigma_in,
        scans: c.scans,
        seed: t.seed,
        tolerance_in: c.tolerance_in,
    };
    let frames = TrialFrames::measure(&setup);
    let truth = [setup.true_pose.x_in, setup.true_pose.y_in];
    let ins = [truth[0] + t.offset[0], truth[1] + t.offset[1]];
    plan.estimators
        .iter()
        .enumerate()
        .map(|(ei, est)| {
            let (estimate, evaluations, iterations, status, wall_s, per_scan) =
                match search(&setup, &frames, est.as_ref()) {
                    Ok(o) => (
                        o.estimate,
                        o.evaluations,
                        o.iterations,
                        o.status.name().to_string(),
                        o.wall_s,
                        o.error_per_scan_in.into_iter().zip(o.locked_per_scan).collect::<Vec<_>>(),
                    ),
                    Err(_) => (ins, 0, 0, "error".to_string(), 0.0, Vec::new()),
                };
            let first = per_scan.first().copied();
            let err = [estimate[0] - truth[0], estimate[1] - truth[1]];
            let locked = err[0].abs() <= c.tolerance_in && err[1].abs() <= c.tolerance_in;
            vec![
                t.index.to_string(),
                t.seed.to_string(),
                c.terrains[t.terrain].clone(),
                t.pose.to_string(),
                t.sigma_in.to_string(),
                t.offset_in.to_string(),
                t.direction_deg.to_string(),
                t.offset[0].to_string(),
                t.offset[1].to_string(),
                t.rep.to_string(),
                ei.to_string(),
                plan.configs[ei].0.clone(),
                c.criterion.name().to_string(),
                plan.scanner.ranging.name().to_string(),
                plan.noise.kind.name().to_string(),
                c.scans.to_string(),
                truth[0].to_string(),
                truth[1].to_string(),
                ins[0].to_string(),
                ins[1].to_string(),
                estimate[0].to_string(),
                estimate[1].to_string(),
                err[0].to_string(),
                err[1].to_string(),
                err[0].hypot(err[1]).to_string(),
                locked.to_string(),
                evaluations.to_string(),
                iterations.to_string(),
                status,
                first.map_or(String::new(), |f| f.0.to_string()),
                first.map_or(String::new(), |f| f.1.to_string()),
                per_scan.iter().map(|p| if p.1 { '1' } else { '0' }).collect::<String>(),
                per_scan.iter().map(|p| format!("{:.4}", p.0)).collect::<Vec<_>>().join(";"),
                format!("{:.3}", wall_s * 1e3),
            ]
        })
        .collect()
}
