//! What a results directory holds, what a writer may do with it, and how a
//! new result replaces an old one without ever destroying it first.
//!
//! A writer that replaces results (a rerun, `--force`, a merge, `map`)
//! writes the new result beside the old one, in `DIR/.driftlock-staging/`,
//! and swaps it in only when it is complete: it writes a journal
//! (`DIR/.driftlock-swap.json`, the old result's files), moves every new
//! file into place, removes the old result's files that the new one did not
//! write (only those: files driftlock never wrote stay), and moves the new
//! manifest in last. A writer killed before the journal leaves the old
//! result untouched and a staging directory the next writer discards; one
//! killed after it leaves a journal that the next writer of the directory
//! completes ([`recover`]) before it does anything else.

use super::input::{read_optional, MAX_MANIFEST_BYTES};
use super::lock::LOCK_FILE;
use super::manifest::{Manifest, MANIFEST_FILE};
use super::output::write_atomic;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Where a replacing writer builds its result.
pub const STAGING_DIR: &str = ".driftlock-staging";

/// The journal of a swap in progress.
pub const SWAP_JOURNAL: &str = ".driftlock-swap.json";

/// Whether a directory entry named `name` is driftlock's own bookkeeping
/// (the lock file, the staging directory, a swap journal, or a temporary
/// file left by a write that was killed), not a result: a directory holding
/// only these is as good as empty.
pub fn is_bookkeeping(name: &str) -> bool {
    name == LOCK_FILE || name == STAGING_DIR || name == SWAP_JOURNAL || is_temporary(name)
}

/// Whether `name` is a temporary file of an atomic write: `.NAME.tmp-PID`
/// (tables, reports, manifests) or `.NAME.PID-N.tmp.EXT` (figures).
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && (name.contains(".tmp-") || name.contains(".tmp."))
}

/// What a directory holds, as a writer finds it.
#[derive(Debug)]
pub enum State {
    /// Nothing (or only bookkeeping), or it does not exist.
    Empty,
    /// A driftlock result: its manifest.
    Ours(Box<Manifest>),
    /// Files, but no readable manifest (`why`).
    Foreign(String),
}

impl State {
    /// Inspects `dir` (read only).
    pub fn of(dir: &Path) -> State {
        match Manifest::read(dir) {
            Ok(Some(m)) => return State::Ours(Box::new(m)),
            Ok(None) => {}
            Err(e) => return State::Foreign(format!("its manifest.json is unreadable ({e:#})")),
        }
        if entries(dir).is_empty() {
            State::Empty
        } else {
            State::Foreign("it holds files but no manifest.json".into())
        }
    }
}

/// The names of the non-bookkeeping entries directly in `dir`.
fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| !is_bookkeeping(n)).collect()
        })
        .unwrap_or_default()
}

/// Every regular file under `dir` (relative paths, sorted), bookkeeping
/// and `manifest.json` left out; symbolic links are not followed.
pub fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, rel: &Path, out: &mut Vec<String>) {
        let Ok(rd) = std::fs::read_dir(root.join(rel)) else { return };
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if is_bookkeeping(&name) || (rel.as_os_str().is_empty() && name == MANIFEST_FILE) {
                continue;
            }
            let Ok(t) = e.file_type() else { continue };
            let r = rel.join(&name);
            if t.is_dir() {
                walk(root, &r, out);
            } else if t.is_file() {
                out.push(r.to_string_lossy().into_owned());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, Path::new(""), &mut out);
    out.sort();
    out
}

/// The journal of a swap: the old result's files, to be removed unless the
/// new result wrote them too.
#[derive(Debug, Serialize, Deserialize)]
struct Journal {
    old_outputs: Vec<String>,
}

/// Creates `dir/.driftlock-staging/` empty (discarding what an earlier,
/// unfinished writer left there) and returns it. The caller holds `dir`'s lock.
pub fn fresh_staging(dir: &Path) -> Result<PathBuf> {
    let s = dir.join(STAGING_DIR);
    if std::fs::symlink_metadata(&s).is_ok() {
        remove_any(&s).with_context(|| format!("cannot remove the unfinished staging directory {}", s.display()))?;
    }
    std::fs::create_dir(&s).with_context(|| format!("cannot create {}", s.display()))?;
    Ok(s)
}

/// Removes a file, link or directory tree (without following links).
fn remove_any(p: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(p)?.is_dir() {
        std::fs::remove_dir_all(p)
    } else {
        std::fs::remove_file(p)
    }
}

/// Swaps the complete result in `dir/.driftlock-staging/` into `dir`,
/// replacing the result whose files are `old_outputs`. The caller holds
/// `dir`'s lock.
pub fn swap_in(dir: &Path, old_outputs: &[String]) -> Result<()> {
    let journal = Journal { old_outputs: old_outputs.to_vec() };
    write_atomic(&dir.join(SWAP_JOURNAL), serde_json::to_string(&journal)?.as_bytes())?;
    roll_forward(dir)
}

/// Completes a swap that a killed writer left half done (a journal in
/// `dir`), and discards nothing else. Every writer calls this once it holds
/// `dir`'s lock, before it looks at the directory.
pub fn recover(dir: &Path) -> Result<()> {
    if dir.join(SWAP_JOURNAL).is_file() {
        eprintln!(
            "driftlock: {}: completing the replacement of its results that an earlier writer began",
            dir.display()
        );
        roll_forward(dir)?;
    }
    remove_temporaries(dir);
    Ok(())
}

/// Removes the temporary files killed writes left under `dir` (the caller
/// holds its lock, so no write of another process is in progress); links
/// are not followed and the staging directory is left to [`fresh_staging`].
fn remove_temporaries(dir: &Path) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Ok(t) = e.file_type() else { continue };
        if t.is_dir() && name != STAGING_DIR {
            remove_temporaries(&e.path());
        } else if t.is_file() && is_temporary(&name) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Moves the staged files in, removes the old ones not written again,
/// moves the manifest in, removes the staging directory and the journal.
/// Every step can be repeated after a kill.
fn roll_forward(dir: &Path) -> Result<()> {
    let journal_path = dir.join(SWAP_JOURNAL);
    let journal: Journal = match read_optional(&journal_path, MAX_MANIFEST_BYTES, "a swap journal")? {
        Some(b) => serde_json::from_slice(&b).with_context(|| format!("{}: unreadable", journal_path.display()))?,
        None => return Ok(()),
    };
    let staging = dir.join(STAGING_DIR);
    let new = if staging.join(MANIFEST_FILE).is_file() { Manifest::read(&staging)? } else { Manifest::read(dir)? };
    let new_outputs: BTreeSet<String> = new.map(|m| m.outputs.into_iter().collect()).unwrap_or_default();
    for rel in files_under(&staging) {
        let (from, to) = (staging.join(&rel), dir.join(&rel));
        if let Some(parent) = to.parent() {
            if parent.is_file() || std::fs::symlink_metadata(parent).is_ok_and(|m| m.file_type().is_symlink()) {
                bail!("cannot put {} in place: {} is not a directory", to.display(), parent.display());
            }
            std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
        }
        if to.is_dir() {
            bail!("cannot put {} in place: a directory stands there", to.display());
        }
        std::fs::rename(&from, &to).with_context(|| format!("cannot move {} to {}", from.display(), to.display()))?;
    }
    for rel in journal.old_outputs.iter().filter(|o| !new_outputs.contains(*o)) {
        let p = dir.join(rel);
        if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove the old result {}", p.display()))?;
        }
        // Directories the old result leaves empty go too (never `dir`).
        let mut up = p.parent();
        while let Some(d) = up.filter(|d| *d != dir && d.starts_with(dir)) {
            if std::fs::remove_dir(d).is_err() {
                break;
            }
            up = d.parent();
        }
    }
    let staged_manifest = staging.join(MANIFEST_FILE);
    if staged_manifest.is_file() {
        std::fs::rename(&staged_manifest, dir.join(MANIFEST_FILE))
            .with_context(|| format!("cannot move {} into place", staged_manifest.display()))?;
    }
    if staging.exists() {
        std::fs::remove_dir_all(&staging).with_context(|| format!("cannot remove {}", staging.display()))?;
    }
    std::fs::remove_file(&journal_path).with_context(|| format!("cannot remove {}", journal_path.display()))?;
    Ok(())
}

/// Refuses a destination `dir` whose ancestors include a file (bad input:
/// it names the file).
pub fn refuse_file_in_path(dir: &Path) -> Result<()> {
    if let Some(file) = dir.ancestors().find(|a| a.exists() && !a.is_dir()) {
        bail!("cannot create {}: {} is a file, not a directory", dir.display(), file.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(outputs: &[&str]) -> Manifest {
        let head = super::super::RunHead { name: "x", kind: "lock-in", source: "x.toml", text: "", seed: 1 };
        let mut m = Manifest::begin(&head, "ab".into(), false, None, 1, 1);
        m.outputs = outputs.iter().map(|s| s.to_string()).collect();
        m
    }

    #[test]
    fn temporaries_of_tables_and_of_figures_are_bookkeeping() {
        assert!(is_bookkeeping(".trials.csv.tmp-4242"));
        assert!(is_bookkeeping(".error_vs_time.png.2574-0.tmp.png"));
        assert!(!is_bookkeeping("trials.csv") && !is_bookkeeping(".hidden-notes"));
    }

    #[test]
    fn a_swap_replaces_only_the_old_results_files_and_can_be_completed_after_a_kill() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        std::fs::create_dir_all(dir.join("plots/mine")).unwrap();
        for f in ["a.csv", "old.csv", "plots/p.png", "plots/gone/q.png"] {
            std::fs::create_dir_all(dir.join(f).parent().unwrap()).unwrap();
            std::fs::write(dir.join(f), "old").unwrap();
        }
        std::fs::write(dir.join("plots/mine/fig.tex"), "user").unwrap();
        manifest(&["a.csv", "old.csv", "plots/p.png", "plots/gone/q.png"]).write(dir).unwrap();
        let old = manifest(&["a.csv", "old.csv", "plots/p.png", "plots/gone/q.png"]).outputs;
        let s = fresh_staging(dir).unwrap();
        std::fs::create_dir_all(s.join("plots")).unwrap();
        std::fs::write(s.join("a.csv"), "new").unwrap();
        std::fs::write(s.join("plots/p.png"), "new").unwrap();
        std::fs::write(s.join("b.csv"), "new").unwrap();
        manifest(&["a.csv", "b.csv", "plots/p.png"]).write(&s).unwrap();
        // Killed after the journal and the first move: the next writer completes it.
        write_atomic(&dir.join(SWAP_JOURNAL), serde_json::to_string(&Journal { old_outputs: old }).unwrap().as_bytes())
            .unwrap();
        std::fs::rename(s.join("a.csv"), dir.join("a.csv")).unwrap();
        recover(dir).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(dir.join("b.csv")).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(dir.join("plots/p.png")).unwrap(), "new");
        assert!(!dir.join("old.csv").exists() && !dir.join("plots/gone").exists());
        assert_eq!(std::fs::read_to_string(dir.join("plots/mine/fig.tex")).unwrap(), "user", "not driftlock's");
        assert_eq!(Manifest::read(dir).unwrap().unwrap().outputs, ["a.csv", "b.csv", "plots/p.png"]);
        assert!(!dir.join(STAGING_DIR).exists() && !dir.join(SWAP_JOURNAL).exists());
        recover(dir).unwrap();
    }

    #[test]
    fn a_directory_is_told_empty_ours_or_foreign() {
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(State::of(&d.path().join("none")), State::Empty));
        std::fs::write(d.path().join(LOCK_FILE), "").unwrap();
        std::fs::create_dir(d.path().join(STAGING_DIR)).unwrap();
        assert!(matches!(State::of(d.path()), State::Empty), "bookkeeping only");
        std::fs::write(d.path().join("notes.txt"), "").unwrap();
        assert!(matches!(State::of(d.path()), State::Foreign(_)));
        std::fs::write(d.path().join(MANIFEST_FILE), "{").unwrap();
        assert!(matches!(State::of(d.path()), State::Foreign(w) if w.contains("unreadable")));
        manifest(&[]).write(d.path()).unwrap();
        assert!(matches!(State::of(d.path()), State::Ours(_)));
        assert_eq!(files_under(d.path()), ["notes.txt"]);
    }
}
