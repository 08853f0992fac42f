//! `driftlock plot DIR`: redraw summary, plots and report from the CSVs of
//! an experiment directory (or of every experiment in a suite directory).

use crate::exec::manifest::Manifest;
use crate::kinds::checks::Checks;
use crate::kinds::{write_suite_report, Loaded};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `driftlock plot`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  driftlock plot results/default")]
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

/// The experiment a results directory holds, from its manifest (shrunk as it was run).
pub fn loaded_from(dir: &Path, extensions: &[&dyn Checks]) -> Result<(Manifest, Loaded)> {
    let m = Manifest::read(dir)?
        .with_context(|| format!("{}: no manifest.json; not a driftlock results directory", dir.display()))?;
    let loaded = Loaded::parse(&m.experiment_text, &m.experiment_file, extensions, m.quick)?;
    Ok((m, loaded))
}

/// Redraws one experiment directory from its files.
pub fn redraw(dir: &Path, extensions: &[&dyn Checks]) -> Result<PathBuf> {
    let (_, loaded) = loaded_from(dir, extensions)?;
    loaded.redraw(dir)?;
    Ok(dir.join("report.md"))
}

/// Runs the command.
pub fn run(args: PlotArgs, extensions: &[&dyn Checks]) -> Result<()> {
    if !args.dir.is_dir() {
        bail!("{}: no such directory", args.dir.display());
    }
    if args.dir.join("manifest.json").is_file() {
        println!("{}", redraw(&args.dir, extensions)?.display());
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
        redraw(&args.dir.join(n), extensions)?;
    }
    let title = args.dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let lock = crate::exec::lock::DirLock::acquire(&args.dir)?;
    let report = write_suite_report(&args.dir, &title, &names, extensions)?;
    lock.check_held()?;
    drop(lock);
    println!("{}", report.display());
    Ok(())
}
