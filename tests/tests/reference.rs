//! The standing regression check: the committed reference results
//! regenerate byte for byte.
//!
//! Three runs are redone into a temporary directory:
//!
//! - the default suite (`driftlock run`, what `cargo run --release` runs),
//!   compared with `results/default/`;
//! - the thesis suite (`driftlock run experiments/thesis/*.toml`), compared
//!   with `results/thesis/`;
//! - the estimators-all suite shrunk with `--quick`.
//!
//! Every file they write is hashed (SHA-256) after removing what legitimately
//! changes from run to run, and the list is compared with
//! `tests/reference/digests.txt`; every committed file under
//! `results/default/` and `results/thesis/` must be one of them, with the
//! same hash. What is removed before hashing:
//!
//! - `trials.csv`: the `wall_ms` column (time a search took);
//! - `provenance.json` (when, where and by which build it ran) and
//!   `ledger.csv` (its lines follow the order units finished in, and its
//!   digests cover `wall_ms`) are left out whole: neither is committed.
//!
//! A change that moves a result on purpose regenerates the references in the
//! same commit and says why in its message:
//!
//! ```sh
//! DRIFTLOCK_BLESS=1 cargo test --release -p driftlock-e2e --test reference
//! ```
//!
//! rewrites `digests.txt` and copies the regenerated files that moved over
//! the committed ones (git's ignore files decide which new files are
//! committed).

use driftlock_e2e::{csv_without, ok};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Files a run writes that change from run to run and are never committed.
const VOLATILE_FILES: &[&str] = &["provenance.json", "ledger.csv"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, out);
        } else if !VOLATILE_FILES.iter().any(|v| p.file_name().is_some_and(|n| n == *v)) {
            out.push(p);
        }
    }
}

/// The bytes of a result file with its run-to-run fields removed.
fn normalised(path: &Path) -> Vec<u8> {
    let name = path.file_name().unwrap().to_string_lossy();
    if name == "trials.csv" {
        return csv_without(path, &["wall_ms"]).into_bytes();
    }
    std::fs::read(path).unwrap()
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// `relative path -> digest` of every file under `dir`, paths prefixed with `prefix`.
fn digests(dir: &Path, prefix: &str) -> BTreeMap<String, String> {
    let mut files = Vec::new();
    files_under(dir, &mut files);
    files
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().replace('\\', "/");
            (format!("{prefix}{rel}"), sha256(&normalised(p)))
        })
        .collect()
}

fn read_digests(path: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (h, p) = l.split_once("  ").unwrap_or_else(|| panic!("bad digest line {l:?}"));
            (p.to_string(), h.to_string())
        })
        .collect()
}

fn write_digests(path: &Path, d: &BTreeMap<String, String>) {
    let mut text = String::from(
        "# SHA-256 of every file the reference runs write, with run-to-run fields removed\n# (see tests/tests/reference.rs). Regenerate: DRIFTLOCK_BLESS=1 cargo test --release -p driftlock-e2e --test reference\n",
    );
    for (p, h) in d {
        text += &format!("{h}  {p}\n");
    }
    std::fs::write(path, text).unwrap();
}

/// The files git tracks or would track (not ignored) under `dir` of the repository.
fn committed_files(root: &Path, dir: &str) -> Vec<String> {
    let out = std::process::Command::new("git")
        .current_dir(root)
        .args(["ls-files", "--cached", "--others", "--exclude-standard", "--", dir])
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git ls-files failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter(|l| !l.ends_with(".gitignore") && !l.ends_with("README.md"))
        .map(String::from)
        .collect()
}

#[test]
fn the_committed_reference_results_regenerate_byte_for_byte() {
    let root = root();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path();
    // The default suite.
    ok(&root, &["run", "--out", out.join("default-run").to_str().unwrap()]);
    // The thesis suite.
    let mut thesis: Vec<String> = std::fs::read_dir(root.join("experiments/thesis"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| p.strip_prefix(&root).unwrap().display().to_string())
        .collect();
    thesis.sort();
    let thesis_out = out.join("thesis-run");
    let mut args = vec!["run"];
    args.extend(thesis.iter().map(String::as_str));
    args.extend(["--out", thesis_out.to_str().unwrap()]);
    ok(&root, &args);
    // The estimators-all suite, quick.
    let quick_out = out.join("quick-run");
    ok(&root, &["run", "experiments/estimators-all.toml", "--quick", "--out", quick_out.to_str().unwrap()]);

    let mut now = BTreeMap::new();
    now.extend(digests(&out.join("default-run/default"), "results/default/"));
    now.extend(digests(&thesis_out.join("thesis"), "results/thesis/"));
    now.extend(digests(&quick_out.join("estimators-all"), "quick/estimators-all/"));
    let digest_file = root.join("tests/reference/digests.txt");

    if std::env::var_os("DRIFTLOCK_BLESS").is_some() {
        write_digests(&digest_file, &now);
        for (dir, from) in
            [("results/default", out.join("default-run/default")), ("results/thesis", thesis_out.join("thesis"))]
        {
            // Copy over what is committed; git's ignore files decide what of the rest is committed.
            let mut files = Vec::new();
            files_under(&from, &mut files);
            for f in files {
                let rel = f.strip_prefix(&from).unwrap();
                let to = root.join(dir).join(rel);
                // Only what moved: a committed file equal up to its run-to-run fields stays as it is.
                if to.is_file() && normalised(&to) == normalised(&f) {
                    continue;
                }
                std::fs::create_dir_all(to.parent().unwrap()).unwrap();
                std::fs::copy(&f, &to).unwrap();
            }
        }
        eprintln!("blessed {} digests; review `git status` and commit the results with a reason", now.len());
        return;
    }

    let want = read_digests(&digest_file);
    let mut bad = Vec::new();
    for (p, h) in &want {
        match now.get(p) {
            None => bad.push(format!("missing now: {p}")),
            Some(g) if g != h => bad.push(format!("changed: {p}")),
            _ => {}
        }
    }
    for p in now.keys().filter(|p| !want.contains_key(*p)) {
        bad.push(format!("new: {p}"));
    }
    // The committed files are the reference runs' files.
    for dir in ["results/default", "results/thesis"] {
        for f in committed_files(&root, dir) {
            match want.get(&f) {
                None => bad.push(format!("committed but not written by the reference runs: {f}")),
                Some(h) if *h != sha256(&normalised(&root.join(&f))) => {
                    bad.push(format!("committed file differs from its digest: {f}"))
                }
                _ => {}
            }
        }
    }
    assert!(
        bad.is_empty(),
        "the reference results moved ({} differences):\n{}\nIf this is intended, regenerate them (DRIFTLOCK_BLESS=1 cargo test --release -p driftlock-e2e --test reference) and say why in the commit message.",
        bad.len(),
        bad.join("\n")
    );
}
