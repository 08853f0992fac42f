//! # experiment-runner
//!
//! The `driftlock` command line and the machinery behind it: experiment
//! files, reproducible parallel sweeps, CSV output, plots and reports.
//!
//! | module | what |
//! |---|---|
//! | [`claims`] | `[[claims]]` of an experiment: metric, 95% interval, verdict, `claims.json` |
//! | [`commands`] | one module per subcommand: `terrain`, `scan`, `estimate`, `map`, `run`, `list`, `plot`, `merge` |
//! | [`common`] | options shared by the simulating commands (terrain, pose, pattern, ranging, noise, seed) |
//! | [`config`] | experiment files (`lock-in`, `mapping`), validated before anything runs |
//! | [`sweep`] | a lock-in experiment expanded into seeded trials |
//! | [`trial`] | one trial: frames measured once, every estimator searches them |
//! | [`run`] | output directories, resume, shards, threads |
//! | [`mapping`] | the mapping experiments and stored maps built from scans |
//! | [`trials_csv`], [`summary`], [`manifest`] | the output files |
//! | [`report`], [`sweep_plots`], [`figures`] | `report.md` and the plots |
//! | [`progress`], [`output`], [`quick`] | progress bar, atomic writes, `--quick` |
#![warn(missing_docs)]

pub mod claims;
pub mod commands;
pub mod common;
pub mod config;
pub mod figures;
pub mod manifest;
pub mod mapping;
pub mod output;
pub mod progress;
pub mod quick;
pub mod report;
pub mod run;
pub mod summary;
pub mod sweep;
pub mod sweep_plots;
pub mod trial;
pub mod trials_csv;
