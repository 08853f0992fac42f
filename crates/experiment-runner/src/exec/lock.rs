//! One writer per output directory: an exclusive `flock(2)` on
//! `DIR/.driftlock.lock`, taken by every command that writes into a results
//! directory (`run`, `map`, `merge`, `plot`, `slurm`).
//!
//! The lock file holds the owner's pid, host, start time and command line,
//! for the message a second writer gets. The kernel releases the lock when
//! its process dies (even by `kill -9`), so a lock file left by a dead
//! process is stale by construction: the next writer takes it over and says
//! so. The file is opened without following links, and anything at its path
//! that is not a regular file of its own (a symbolic link, a device, a file
//! with a second hard link) is refused, so that taking the lock can never
//! write outside the directory. A writer checks that it still holds the
//! lock ([`DirLock::check_held`]: the same file at the path, with its own
//! owner line) before every step that commits results, so that a lock file
//! removed by hand cannot let two writers both finish.

use super::provenance::{command_line, host, now_rfc3339};
use anyhow::{bail, Context, Result};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// The lock file of an output directory.
pub const LOCK_FILE: &str = ".driftlock.lock";

/// An exclusive lock on an output directory; dropping it removes the lock
/// file (while still holding the lock) and unlocks.
#[derive(Debug)]
pub struct DirLock {
    /// The locked file (`None` on a file system without locks).
    file: Option<std::fs::File>,
    path: PathBuf,
    /// The directory.
    dir: PathBuf,
    /// What this writer wrote into the lock file.
    owner: String,
    /// What the lock file said when it was taken over from a dead process.
    pub stale: Option<String>,
}

/// Who holds a lock, as written into the lock file (one line).
fn owner_line() -> String {
    let line = format!("pid {} on {} since {}: {}", std::process::id(), host(), now_rfc3339(), command_line());
    line.chars().map(|c| if c.is_control() { ' ' } else { c }).collect()
}

/// `flock(fd, LOCK_EX | LOCK_NB)`: `Ok(true)` when taken, `Ok(false)` when
/// another process holds it.
fn try_flock(file: &std::fs::File) -> std::io::Result<bool> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock only reads the descriptor, which `file` keeps open.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.kind() == std::io::ErrorKind::WouldBlock {
        Ok(false)
    } else {
        Err(e)
    }
}

/// Refuses whatever stands at `path` that is not a regular file with one link.
fn refuse_non_file(path: &Path, dir: &Path) -> Result<()> {
    let Ok(meta) = std::fs::symlink_metadata(path) else { return Ok(()) };
    let what = if meta.file_type().is_symlink() {
        "a symbolic link"
    } else if meta.is_dir() {
        "a directory"
    } else if !meta.is_file() {
        "not a regular file (a device, pipe or socket)"
    } else if meta.nlink() > 1 {
        "a file with another hard link"
    } else {
        return Ok(());
    };
    bail!(
        "{} is {what}, not driftlock's lock file: remove it (nothing else in {} was touched)",
        path.display(),
        dir.display()
    )
}

/// The one-line refusal of a directory whose lock `owner` holds.
fn busy(dir: &Path, owner: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "{} is in use by another driftlock ({}); two writers on one directory would lose results: wait for it, or stop it and then --resume",
        dir.display(),
        if owner.is_empty() { "starting up" } else { owner }
    )
}

/// Refuses `dir` if a live writer holds its lock, touching nothing (a
/// check made before deciding what to do with a directory, so that a busy
/// one is reported as busy). Whatever else is at the lock's path is
/// refused as [`DirLock::acquire`] refuses it.
pub fn refuse_if_busy(dir: &Path) -> Result<()> {
    let path = dir.join(LOCK_FILE);
    refuse_non_file(&path, dir)?;
    let Ok(mut file) = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(&path)
    else {
        return Ok(());
    };
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Ok(());
    }
    use std::os::unix::io::AsRawFd;
    // SAFETY: flock only reads the descriptor, which `file` keeps open;
    // the shared lock taken here is released when `file` is closed.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_SH | libc::LOCK_NB) };
    if rc != 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::WouldBlock {
        let mut owner = String::new();
        let _ = std::io::Read::by_ref(&mut file).take(4096).read_to_string(&mut owner);
        return Err(busy(dir, owner.trim()));
    }
    Ok(())
}

impl DirLock {
    /// Takes the lock of `dir` (which must exist), or fails at once naming
    /// the process that holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        let path = dir.join(LOCK_FILE);
        for _ in 0..100 {
            refuse_non_file(&path, dir)?;
            let opened = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .mode(0o644)
                .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_CLOEXEC)
                .open(&path);
            let mut file = match opened {
                Ok(f) => f,
                // A link put there between the check and the open.
                Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
                    refuse_non_file(&path, dir)?;
                    continue;
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot create the lock file {}", path.display()));
                }
            };
            let meta = file.metadata().with_context(|| format!("cannot read {}", path.display()))?;
            if !meta.is_file() || meta.nlink() > 1 {
                refuse_non_file(&path, dir)?;
                bail!("{} is not a regular file of its own: remove it", path.display());
            }
            let mut previous = String::new();
            let taken = match try_flock(&file) {
                Ok(taken) => taken,
                Err(e) => {
                    // A file system without locks (some network mounts):
                    // run unlocked rather than not at all, and say so.
                    eprintln!(
                        "driftlock: warning: cannot lock {} ({e}); make sure no other run writes {}",
                        path.display(),
                        dir.display()
                    );
                    drop(file);
                    let _ = std::fs::remove_file(&path);
                    return Ok(DirLock { file: None, path, dir: dir.to_path_buf(), owner: String::new(), stale: None });
                }
            };
            if !taken {
                let _ = std::io::Read::by_ref(&mut file).take(4096).read_to_string(&mut previous);
                return Err(busy(dir, previous.trim()));
            }
            // The holder we waited for may have removed the file we opened:
            // the lock is only good on the file that is still there.
            if !same_file(&path, &file) {
                continue;
            }
            let _ = std::io::Read::by_ref(&mut file).take(4096).read_to_string(&mut previous);
            let owner = owner_line();
            let mut write = || -> std::io::Result<()> {
                file.set_len(0)?;
                file.rewind()?;
                file.write_all((owner.clone() + "\n").as_bytes())?;
                file.flush()
            };
            write().with_context(|| format!("cannot write {}", path.display()))?;
            let stale = Some(previous.trim().to_string()).filter(|p| !p.is_empty());
            return Ok(DirLock { file: Some(file), path, dir: dir.to_path_buf(), owner, stale });
        }
        bail!("cannot lock {}: the lock file keeps changing", path.display())
    }

    /// Checks that this writer still holds the lock: the file at the lock's
    /// path is the one it locked and still names it. Fails (naming what
    /// happened) when the lock file was removed or replaced, as when it is
    /// deleted by hand while the run writes: another writer may then be
    /// writing the same directory, so nothing more may be committed.
    pub fn check_held(&self) -> Result<()> {
        let Some(file) = &self.file else { return Ok(()) };
        let gone = || {
            anyhow::anyhow!(
                "the lock file {} was removed or replaced while this run was writing {}: another writer may be using it, so this run stops without marking anything finished; when no other driftlock writes there, complete it with --resume",
                self.path.display(),
                self.dir.display()
            )
        };
        if !same_file(&self.path, file) {
            return Err(gone());
        }
        let mut text = String::new();
        let mut f = std::fs::File::open(&self.path).map_err(|_| gone())?;
        let _ = std::io::Read::by_ref(&mut f).take(4096).read_to_string(&mut text);
        if text.trim_end() != self.owner {
            return Err(gone());
        }
        Ok(())
    }
}

/// Whether `path` is (still) the file `file` has open.
fn same_file(path: &Path, file: &std::fs::File) -> bool {
    std::fs::symlink_metadata(path)
        .ok()
        .zip(file.metadata().ok())
        .is_some_and(|(a, b)| a.dev() == b.dev() && a.ino() == b.ino())
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Remove while holding the lock (if it is still ours), then unlock by closing.
        if let Some(f) = &self.file {
            if same_file(&self.path, f) {
                let _ = std::fs::remove_file(&self.path);
            }
        }
        self.file = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_and_a_dropped_one_is_gone() {
        let dir = tempfile::tempdir().unwrap();
        let a = DirLock::acquire(dir.path()).unwrap();
        assert!(a.stale.is_none());
        a.check_held().unwrap();
        let e = DirLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(e.contains("in use by another driftlock") && e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(a);
        assert!(!dir.path().join(LOCK_FILE).exists());
        let b = DirLock::acquire(dir.path()).unwrap();
        drop(b);
    }

    #[test]
    fn a_lock_file_of_a_dead_process_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(LOCK_FILE), "pid 999999 on elsewhere since then: driftlock run x\n").unwrap();
        let l = DirLock::acquire(dir.path()).unwrap();
        assert_eq!(l.stale.as_deref(), Some("pid 999999 on elsewhere since then: driftlock run x"));
        let text = std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap();
        assert!(text.starts_with(&format!("pid {} on ", std::process::id())), "{text}");
    }

    #[test]
    fn a_removed_or_replaced_lock_file_is_noticed() {
        let dir = tempfile::tempdir().unwrap();
        let l = DirLock::acquire(dir.path()).unwrap();
        std::fs::remove_file(dir.path().join(LOCK_FILE)).unwrap();
        assert!(l.check_held().unwrap_err().to_string().contains("removed or replaced"));
        // Another writer takes a new lock file: the first still does not hold it.
        let other = DirLock::acquire(dir.path()).unwrap();
        assert!(l.check_held().is_err());
        other.check_held().unwrap();
        drop(l);
        assert!(dir.path().join(LOCK_FILE).exists(), "dropping a lost lock leaves the new holder's file");
    }

    #[test]
    fn links_and_other_files_at_the_lock_path_are_refused_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "DATA\n").unwrap();
        let sub = dir.path().join("d");
        std::fs::create_dir(&sub).unwrap();
        std::os::unix::fs::symlink(&victim, sub.join(LOCK_FILE)).unwrap();
        let e = DirLock::acquire(&sub).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        std::fs::remove_file(sub.join(LOCK_FILE)).unwrap();
        std::fs::hard_link(&victim, sub.join(LOCK_FILE)).unwrap();
        let e = DirLock::acquire(&sub).unwrap_err().to_string();
        assert!(e.contains("hard link"), "{e}");
        std::fs::remove_file(sub.join(LOCK_FILE)).unwrap();
        std::fs::create_dir(sub.join(LOCK_FILE)).unwrap();
        assert!(DirLock::acquire(&sub).unwrap_err().to_string().contains("a directory"));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "DATA\n");
    }
}
