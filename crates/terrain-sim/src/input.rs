//! Bounded reading of input files: every file driftlock reads has a size
//! limit, checked from the file's metadata before anything is read when it
//! is a regular file, and enforced while reading otherwise (a pipe, a
//! device such as `/dev/zero`), so that no input can make a read grow
//! without end.

use std::io::Read;
use std::path::Path;

/// Why a bounded read failed.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be opened or read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The file is larger than its limit.
    #[error("too large ({found}; the limit for {what} is {limit} bytes)")]
    TooLarge {
        /// What the file is (`an experiment file`, `a DEM of 3 x 2 cells`).
        what: String,
        /// The limit, bytes.
        limit: u64,
        /// What was found (`4096 bytes`, `more than 4096 bytes`).
        found: String,
    },
}

/// Reads at most `limit` bytes of `path` (a file that is `what`): a larger
/// regular file is refused from its size before reading, and any other
/// file (a pipe, a device) is refused as soon as it yields more.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, InputError> {
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(InputError::Io(std::io::Error::other("is a directory")));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(InputError::TooLarge { what: what.into(), limit, found: format!("{} bytes", meta.len()) });
    }
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge { what: what.into(), limit, found: format!("more than {limit} bytes") });
    }
    Ok(bytes)
}

/// [`read_limited`], as UTF-8 text.
pub fn read_text_limited(path: &Path, limit: u64, what: &str) -> Result<String, InputError> {
    let bytes = read_limited(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| {
        InputError::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text ({e})")))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_over_their_limit_are_refused_and_devices_do_not_run_forever() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, b"0123456789").unwrap();
        assert_eq!(read_limited(&p, 10, "a test file").unwrap(), b"0123456789");
        let e = read_limited(&p, 9, "a test file").unwrap_err().to_string();
        assert!(e.contains("10 bytes") && e.contains("the limit for a test file is 9 bytes"), "{e}");
        let e = read_limited(Path::new("/dev/zero"), 1 << 20, "a test file").unwrap_err().to_string();
        assert!(e.contains("more than 1048576 bytes"), "{e}");
        assert!(read_limited(dir.path(), 10, "x").unwrap_err().to_string().contains("directory"));
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        assert!(read_text_limited(&p, 10, "x").unwrap_err().to_string().contains("not UTF-8"));
    }
}
