//! Writing output files: so that a reader never sees half a file (write to
//! a temporary name in the same directory, then rename); so that no NaN or
//! infinity reaches a result file ([`finite_only`], the one place that
//! rule is enforced: every file the runner writes passes through
//! [`write_atomic`] or the table appender).

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically, through [`finite_only`]: into a
/// temporary file created anew (never through a link or a file that is
/// already there), then renamed over `path`. Writing starts the running
/// phase ([`crate::phase`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::os::unix::fs::OpenOptionsExt;
    crate::phase::start();
    let bytes = finite_only(path, bytes)?;
    let tmp = temp_path(path);
    if std::fs::symlink_metadata(&tmp).is_ok() {
        // A temporary file of a killed write of this pid (pids are reused).
        let _ = std::fs::remove_file(&tmp);
    }
    let result = (|| -> Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(&bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().ok();
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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
            )),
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

#[cfg(test)]
mod tests {
    use super::*;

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
