//! `driftlock merge DIR ... --out DIR`: combine shard outputs of one
//! experiment into one result, identical to an unsharded run (timing aside).
//!
//! The shards must be a complete set: every shard `K/N` for `K = 1..=N`
//! once, of one experiment and one `N`, each finished and holding every
//! trial it owns (or one unsharded directory alone). Anything else is
//! refused before `--out` is created or touched.

use super::plot::loaded_from;
use crate::exec::manifest::Manifest;
use crate::exec::provenance::Provenance;
use crate::exec::Shard;
use crate::kinds::checks::Checks;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Arguments of `driftlock merge`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Example:\n  driftlock merge results/shard1/default/lockin results/shard2/default/lockin --out results/merged"
)]
pub struct MergeArgs {
    /// Shard output directories of the same experiment.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace `--out` if it holds another experiment's result or files
    /// that are not driftlock's (the merge replaces it only when complete).
    #[arg(long)]
    pub force: bool,
    /// Merge shards written by different driftlock builds (versions or git revisions).
    #[arg(long)]
    pub allow_mixed_builds: bool,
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
        if !m.is_finished() {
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
                first.short_hash(),
                d.display(),
                m.experiment,
                m.short_hash()
            );
        }
    }
    check_shard_set(&args.dirs, &manifests)?;
    check_builds(&args.dirs, args.allow_mixed_builds)?;
    refuse_input_as_output(&args.dirs, &args.out)?;
    let (_, loaded) = loaded_from(&args.dirs[0], extensions)?;
    loaded.merge(&args.dirs, &manifests, &args.out, args.force)?;
    println!("{}", args.out.join("report.md").display());
    Ok(())
}

/// Refuses shards written by different driftlock builds (version or git
/// revision, from each shard's `provenance.json`), or by a build that
/// cannot be told, unless `allow` (`--allow-mixed-builds`): their rows
/// need not agree.
fn check_builds(dirs: &[PathBuf], allow: bool) -> Result<()> {
    if allow {
        return Ok(());
    }
    let build = |d: &Path| -> Result<String> {
        let p = Provenance::read(d).with_context(|| {
            format!(
                "{}: no readable provenance.json, so the build that wrote it cannot be told; --allow-mixed-builds merges it anyway",
                d.display()
            )
        })?;
        Ok(format!(
            "driftlock {} at {}{}",
            p.driftlock_version,
            p.git_revision.as_deref().unwrap_or("an unknown revision"),
            if p.git_dirty == Some(true) { " (with uncommitted changes)" } else { "" }
        ))
    };
    let first = build(&dirs[0])?;
    for d in &dirs[1..] {
        let b = build(d)?;
        if b != first {
            bail!(
                "{} was written by {first} and {} by {b}: shards of different builds may not agree; rerun them with one build, or give --allow-mixed-builds",
                dirs[0].display(),
                d.display()
            );
        }
    }
    Ok(())
}

/// Refuses an output directory that is one of the inputs, or inside one
/// (or holds one): the merge would replace a shard it reads.
fn refuse_input_as_output(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let canon = |p: &Path| -> PathBuf {
        // `out` may not exist yet: canonicalise its nearest existing ancestor.
        let mut base = p.to_path_buf();
        let mut rest = Vec::new();
        while !base.exists() {
            match (base.file_name().map(|n| n.to_os_string()), base.parent()) {
                (Some(n), Some(parent)) => {
                    rest.push(n);
                    base = parent.to_path_buf();
                }
                _ => break,
            }
        }
        let mut c =
            std::fs::canonicalize(if base.as_os_str().is_empty() { Path::new(".") } else { &base }).unwrap_or(base);
        c.extend(rest.iter().rev());
        c
    };
    let o = canon(out);
    for d in dirs {
        let i = canon(d);
        if o == i || o.starts_with(&i) || i.starts_with(&o) {
            bail!(
                "--out {} is (or holds, or lies inside) the shard directory {}: the merge would replace what it reads; give another --out",
                out.display(),
                d.display()
            );
        }
    }
    Ok(())
}
