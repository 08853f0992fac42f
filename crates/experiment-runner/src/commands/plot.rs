//! `driftlock plot DIR`: redraw summary, plots and report from the CSVs of
//! an experiment directory (or of every experiment in a suite directory).

use crate::config::{self, Experiment};
use crate::manifest::Manifest;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `driftlock plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// An experiment directory (with manifest.json) or a suite directory holding several.
    pub dir: PathBuf,
}

/// The experiment directories directly inside a suite directory, by name.
pub fn experiments_in(suite_dir: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    if let Ok(entries) = std::fs::read_dir(suite_dir) {
        for e in entries.flatten() {
            if e.path().join("manifest.json").is_file() {
                names.push(e.file_name().to_string_lossy().into_owned());
            }
        }
    }
    names.sort();
    Ok(names)
}

/// Redraws one experiment directory from its files.
pub fn redraw(dir: &Path) -> Result<PathBuf> {
    let m = Manifest::read(dir)?
        .with_context(|| format!("{}: no manifest.json; not a driftlock results directory", dir.display()))?;
    let mut exp = config::parse(&m.experiment_text, &m.experiment_file)?;
    if m.quick {
        crate::quick::shrink(&mut exp);
    }
    match &exp {
        Experiment::LockIn(c) => {
            if !dir.join("trials.csv").is_file() {
                bail!("{}: no trials.csv to plot", dir.display());
            }
            crate::report::write_lockin_outputs(dir, c)?;
        }
        Experiment::Mapping(c) => crate::mapping::redraw_mapping(dir, c)?,
    }
    Ok(dir.join("report.md"))
}

/// Runs the command.
pub fn run(args: PlotArgs) -> Result<()> {
    if !args.dir.is_dir() {
        bail!("{}: no such directory", args.dir.display());
    }
    if args.dir.join("manifest.json").is_file() {
        println!("{}", redraw(&args.dir)?.display());
        return Ok(());
    }
    let names = experiments_in(&args.dir)?;
    if names.is_empty() {
        bail!(
            "{}: neither an experiment directory (manifest.json) nor a suite directory holding any",
            args.dir.display()
        );
    }
    for n in &names {
        redraw(&args.dir.join(n))?;
    }
    let title = args.dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    println!("{}", crate::report::write_suite_report(&args.dir, &title, &names)?.display());
    Ok(())
}
