//! `driftlock merge DIR ... --out DIR`: combine shard outputs of one
//! experiment into one result, identical to an unsharded run (timing aside).
//!
//! The shards must be a complete set: every shard `K/N` for `K = 1..=N`
//! once, of one experiment and one `N`, each finished and holding every
//! trial it owns (or one unsharded directory alone). Anything else is
//! refused before `--out` is created or touched.

use super::plot::loaded_from;
use crate::exec::manifest::Manifest;
use crate::exec::output::{is_bookkeeping, DirLock};
use crate::exec::Shard;
use crate::kinds::checks::Checks;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// Checks that `manifests` (of `dirs`, one experiment) are one complete
/// set of shards: every `K/N` once for one `N`, or one unsharded directory.
pub fn check_shard_set(dirs: &[PathBuf], manifests: &[Manifest]) -> Result<()> {
    let mut whole: Option<&Path> = None;
    let mut shards: BTreeMap<u64, &Path> = BTreeMap::new();
    let mut n: Option<(u64, &Path)> = None;
    for (m, d) in manifests.iter().zip(dirs) {
        let Some(text) = &m.shard else {
            if let Some(other) = whole {
                bail!(
                    "{} and {} both hold the whole experiment (no shard): a trial would be in more than one shard",
                    other.display(),
                    d.display()
                );
            }
            if let Some(other) = shards.values().next() {
                bail!(
                    "{} holds the whole experiment (no shard) and {} holds a shard of it: a trial would be in more than one shard",
                    d.display(),
                    other.display()
                );
            }
            whole = Some(d);
            continue;
        };
        let s = Shard::parse(text).with_context(|| format!("{}/manifest.json: bad `shard` {text:?}", d.display()))?;
        if let Some(w) = whole {
            bail!(
                "{} holds the whole experiment and {} holds shard {text} of it: a trial would be in more than one shard",
                w.display(),
                d.display()
            );
        }
        match n {
            Some((n0, d0)) if n0 != s.n => bail!(
                "{} holds shard {text} but {} holds a shard of {n0}: the shards of one merge must come from one --shard K/N split",
                d.display(),
                d0.display()
            ),
            _ => n = Some((s.n, d)),
        }
        if let Some(prev) = shards.insert(s.k, d) {
            bail!(
                "shard {text} is given twice ({} and {}): a trial would be in more than one shard",
                prev.display(),
                d.display()
            );
        }
    }
    if let Some((n, _)) = n {
        let missing: Vec<String> = (1..=n).filter(|k| !shards.contains_key(k)).map(|k| format!("{k}/{n}")).collect();
        if !missing.is_empty() {
            let given: Vec<String> =
                shards.iter().map(|(k, d)| format!("{k}/{n} from {}", d.display())).collect::<Vec<_>>();
            bail!(
                "shard{} {} of the experiment {} missing: a merge needs every shard 1/{n}..{n}/{n} (given: {})",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                if missing.len() == 1 { "is" } else { "are" },
                given.join(", ")
            );
        }
    }
    Ok(())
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
                &first.experiment_sha256[..first.experiment_sha256.len().min(12)],
                d.display(),
                m.experiment,
                &m.experiment_sha256[..m.experiment_sha256.len().min(12)]
            );
        }
    }
    check_shard_set(&args.dirs, &manifests)?;
    let (_, loaded) = loaded_from(&args.dirs[0], extensions)?;
    let created = !args.out.exists();
    if !created && !args.force {
        match Manifest::read(&args.out) {
            Ok(Some(m)) if m.experiment_sha256 == first.experiment_sha256 => {}
            Ok(Some(_)) | Err(_) => bail!("{} holds a different result; use --force", args.out.display()),
            Ok(None) => {
                let foreign = std::fs::read_dir(&args.out)
                    .with_context(|| format!("{}: not a directory", args.out.display()))?
                    .flatten()
                    .any(|e| !is_bookkeeping(&e.file_name().to_string_lossy()));
                if foreign {
                    bail!(
                        "{} exists and is not a driftlock results directory; use --force or another --out",
                        args.out.display()
                    );
                }
            }
        }
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))
        .context(crate::RuntimeFailure)?;
    let merged = (|| -> Result<u64> {
        let lock = DirLock::acquire(&args.out)?;
        let units = loaded.merge(&args.dirs, &args.out)?;
        let mut m = first.clone();
        m.shard = None;
        m.merged_from = args.dirs.iter().map(|d| d.display().to_string()).collect();
        m.trials = units;
        m.started = manifests.iter().map(|m| m.started.clone()).min().unwrap_or_default();
        m.finished = manifests.iter().map(|m| m.finished.clone()).max().unwrap_or_default();
        m.write(&args.out)?;
        drop(lock);
        Ok(units)
    })();
    if let Err(e) = merged {
        if created {
            let _ = std::fs::remove_dir_all(&args.out);
        }
        return Err(e);
    }
    println!("{}", args.out.join("report.md").display());
    Ok(())
}
