//! Writing output files: so that a reader never sees half a file (write to
//! a temporary name in the same directory, then rename); so that no NaN or
//! infinity reaches a result file ([`finite_only`], the one place that
//! rule is enforced: every file the runner writes passes through
//! [`write_atomic`] or the table appender); and so that one output
//! directory has one writer at a time ([`DirLock`]).

use anyhow::{bail, Context, Result};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Whether a directory entry named `name` is driftlock's own bookkeeping
/// (the lock file, or a temporary file left by a write that was killed),
/// not a result: a directory holding only these is as good as empty.
pub fn is_bookkeeping(name: &str) -> bool {
    name == LOCK_FILE || (name.starts_with('.') && name.contains(".tmp-"))
}

/// Writes `bytes` to `path` atomically, through [`finite_only`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let bytes = finite_only(path, bytes)?;
    let tmp = temp_path(path);
    let result = (|| -> Result<()> {
        let mut f = std::fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(&bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.context(crate::RuntimeFailure)
}

/// How NaN and infinity look when Rust prints a float (`NaN`, `inf`,
/// `-inf`), and in JavaScript style; matched exactly, so that a word such
/// as `nan` in a name is left alone.
const NON_FINITE: &[&str] = &["NaN", "-NaN", "+NaN", "inf", "-inf", "+inf", "Infinity", "-Infinity", "+Infinity"];

/// Whether `token` spells a NaN or an infinity as a float printer writes it.
pub fn non_finite(token: &str) -> bool {
    NON_FINITE.contains(&token.trim())
}

/// What a missing value looks like in a report.
pub const MISSING: &str = "–";

/// The rule that no NaN or infinity reaches a result file, enforced here
/// for every file the runner writes (tables, summaries, reports): a CSV
/// field that spells one becomes empty (a missing value, as
/// `terrain_sim::csv_float` writes it; the row's `status` column says
/// why), a word of a Markdown report becomes `–`, and a JSON file must be
/// JSON (serde writes a non-finite number as `null`). Other files
/// (pictures) pass unchanged, as does every file without such a value
/// (the bytes are not rewritten).
pub fn finite_only<'a>(path: &Path, bytes: &'a [u8]) -> Result<std::borrow::Cow<'a, [u8]>> {
    use std::borrow::Cow;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    match name.rsplit('.').next().unwrap_or("") {
        "csv" if csv_non_finite(bytes).is_some() => Ok(Cow::Owned(csv_blank_non_finite(bytes)?)),
        "md" => {
            let text = String::from_utf8_lossy(bytes);
            let words = |l: &str| {
                l.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '-' || c == '.')).any(non_finite)
            };
            if !text.lines().any(words) {
                return Ok(Cow::Borrowed(bytes));
            }
            let mut out = String::with_capacity(text.len());
            let mut word = String::new();
            let flush = |word: &mut String, out: &mut String| {
                out.push_str(if non_finite(word) { MISSING } else { word });
                word.clear();
            };
            for c in text.chars() {
                if c.is_ascii_alphanumeric() || c == '+' || c == '-' || c == '.' {
                    word.push(c);
                } else {
                    flush(&mut word, &mut out);
                    out.push(c);
                }
            }
            flush(&mut word, &mut out);
            Ok(Cow::Owned(out.into_bytes()))
        }
        "json" => match serde_json::from_slice::<serde_json::Value>(bytes) {
            Ok(_) => Ok(Cow::Borrowed(bytes)),
            Err(e) => Err(anyhow::anyhow!(
                "internal error: {} would not be valid JSON (a NaN or infinity?): {e}",
                path.display()
            ))
            .context(crate::RuntimeFailure),
        },
        _ => Ok(Cow::Borrowed(bytes)),
    }
}

/// The first CSV field of `bytes` that spells a non-finite number, as
/// `line N, field F`.
pub fn csv_non_finite(bytes: &[u8]) -> Option<String> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(bytes);
    for (i, rec) in r.records().enumerate() {
        let Ok(rec) = rec else { continue };
        if let Some((c, v)) = rec.iter().enumerate().find(|(_, v)| non_finite(v)) {
            return Some(format!("line {}, field {}: `{v}`", i + 1, c + 1));
        }
    }
    None
}

/// `bytes` (CSV) with every field that spells a non-finite number emptied.
fn csv_blank_non_finite(bytes: &[u8]) -> Result<Vec<u8>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(bytes);
    let mut w = csv::WriterBuilder::new().flexible(true).from_writer(Vec::new());
    for rec in r.records() {
        let rec = rec?;
        w.write_record(rec.iter().map(|v| if non_finite(v) { "" } else { v }))?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The lock file of an output directory.
pub const LOCK_FILE: &str = ".driftlock.lock";

/// An exclusive lock on an output directory, held while a run, resume or
/// merge writes into it: `flock(2)` on `DIR/.driftlock.lock`, which holds
/// the owner's pid, host, start time and command line for the message a
/// second writer gets. The kernel releases the lock when its process dies
/// (even by `kill -9`), so a lock file left by a dead process is stale by
/// construction: the next run takes it over and says so. Dropping the lock
/// removes the file (while still holding the lock; a waiter that opened the
/// removed file notices and retries on the new one).
#[derive(Debug)]
pub struct DirLock {
    /// The locked file (`None` on a file system without locks).
    file: Option<std::fs::File>,
    path: PathBuf,
    /// What the lock file said when it was taken over from a dead process.
    pub stale: Option<String>,
}

/// Who holds a lock, as written into the lock file.
fn owner_line() -> String {
    let args: Vec<String> = std::env::args().collect();
    format!(
        "pid {} on {} since {}: {}",
        std::process::id(),
        super::manifest::host(),
        super::manifest::now_rfc3339(),
        args.join(" ")
    )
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

impl DirLock {
    /// Takes the lock of `dir` (which must exist), or fails at once naming
    /// the process that holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        use std::os::unix::fs::MetadataExt;
        let path = dir.join(LOCK_FILE);
        for _ in 0..100 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(|| format!("cannot create the lock file {}", path.display()))
                .context(crate::RuntimeFailure)?;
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
                    return Ok(DirLock { file: None, path, stale: None });
                }
            };
            if !taken {
                let _ = file.read_to_string(&mut previous);
                let owner = previous.trim();
                bail!(
                    "{} is in use by another driftlock ({}); two runs on one directory would lose trials: wait for it, or stop it and then --resume",
                    dir.display(),
                    if owner.is_empty() { "starting up" } else { owner }
                );
            }
            // The holder we waited for may have removed the file we opened:
            // the lock is only good on the file that is still there.
            let same = std::fs::metadata(&path)
                .ok()
                .zip(file.metadata().ok())
                .is_some_and(|(a, b)| a.dev() == b.dev() && a.ino() == b.ino());
            if !same {
                continue;
            }
            let _ = file.read_to_string(&mut previous);
            let mut write = || -> std::io::Result<()> {
                file.set_len(0)?;
                file.rewind()?;
                file.write_all((owner_line() + "\n").as_bytes())?;
                file.flush()
            };
            write().with_context(|| format!("cannot write {}", path.display())).context(crate::RuntimeFailure)?;
            let stale = Some(previous.trim().to_string()).filter(|p| !p.is_empty());
            return Ok(DirLock { file: Some(file), path, stale });
        }
        bail!("cannot lock {}: the lock file keeps changing", path.display())
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Remove while holding the lock, then unlock by closing.
        if self.file.is_some() {
            let _ = std::fs::remove_file(&self.path);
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
    fn bookkeeping_names() {
        assert!(is_bookkeeping(LOCK_FILE));
        assert!(is_bookkeeping(".manifest.json.tmp-1234"));
        assert!(!is_bookkeeping("manifest.json"));
        assert!(!is_bookkeeping("notes.txt"));
    }

    #[test]
    fn non_finite_numbers_never_reach_a_result_file() {
        let p = |n: &str| PathBuf::from(format!("/x/{n}"));
        let clean = b"a,b\n1.0,\n2.5,3\n";
        assert!(matches!(finite_only(&p("t.csv"), clean).unwrap(), std::borrow::Cow::Borrowed(_)));
        for bad in ["NaN", "inf", "-inf", "+Infinity"] {
            let csv = format!("a,b\n1.0,2\n\"x,y\",{bad}\n");
            assert_eq!(&*finite_only(&p("t.csv"), csv.as_bytes()).unwrap(), b"a,b\n1.0,2\n\"x,y\",\n");
        }
        assert!(finite_only(&p("s.json"), br#"{"a": null, "b": 1.5}"#).is_ok());
        assert!(finite_only(&p("s.json"), br#"{"a": NaN}"#).is_err());
        assert!(matches!(finite_only(&p("t.csv"), b"label\nnan\n").unwrap(), std::borrow::Cow::Borrowed(_)));
        let md = b"# Report\n\nInformation: 3 infinite loops, rate 0.5, estimator nan\n";
        assert_eq!(&*finite_only(&p("r.md"), md).unwrap(), md);
        let fixed = finite_only(&p("r.md"), b"| sd | NaN (n = 0) | -inf |\n").unwrap();
        assert_eq!(String::from_utf8_lossy(&fixed), "| sd | \u{2013} (n = 0) | \u{2013} |\n");
        assert_eq!(&*finite_only(&p("f.png"), b"\x89PNG nan").unwrap(), b"\x89PNG nan");
    }
}
