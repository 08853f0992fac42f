//! Every command in the README works on a fresh clone.
//!
//! The fenced `sh` blocks of `README.md` are run, in order, in a temporary
//! copy of the repository's tracked files (what a clone holds), with
//! `cargo run --release --` replaced by the `driftlock` binary these tests
//! were built with, and `cargo run --release` alone by the bare binary.
//! Exceptions, said here as the brief asks: `cargo test`, `cargo bench` and
//! `cargo build` lines are not run (this test is part of the first, and CI
//! runs it), nor `cargo run --release -p CRATE --example NAME` (a library
//! crate's example: a cargo build, not the binary; its crate's tests cover
//! what it counts); the estimators-all suite (about 12 minutes on 2 cores), the
//! global-bayesian suite (about 15), the walk suite (several minutes) and
//! the thesis suite (3-4; `tests/reference.rs` runs it whole and checks its
//! results byte for byte) run with `--quick`. The bare `cargo run
//! --release` runs the default suite whole, into the committed
//! `results/default/`, which it must accept as it is. A line that exits non-zero fails the test with its
//! output.

use std::path::Path;
use std::process::Command;

/// The shell lines of the README's `sh` blocks (comments stripped).
fn readme_lines(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            inside = !inside && line.trim() == "```sh";
            continue;
        }
        if inside {
            let code = line.split(" #").next().unwrap_or("").trim();
            if !code.is_empty() && !code.starts_with('#') {
                out.push(code.to_string());
            }
        }
    }
    out
}

/// The README's `python` blocks, each whole.
fn python_blocks(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        let fence = line.trim_start().starts_with("```");
        match (&mut current, fence) {
            (None, true) if line.trim() == "```python" => current = Some(String::new()),
            (Some(block), true) => {
                out.push(std::mem::take(block));
                current = None;
            }
            (Some(block), false) => {
                block.push_str(line);
                block.push('\n');
            }
            _ => {}
        }
    }
    out
}

/// Whether `python3` can import pandas and polars (CI installs them).
fn have_pandas_and_polars() -> bool {
    Command::new("python3").args(["-c", "import pandas, polars"]).output().is_ok_and(|o| o.status.success())
}

/// The line as it runs here, or `None` when it is not run (see the module docs).
fn translate(line: &str, bin: &Path) -> Option<String> {
    let cargo_other = ["cargo test", "cargo bench", "cargo build", "cargo fmt", "cargo clippy", "--example "];
    if cargo_other.iter().any(|c| line.contains(c)) {
        return None;
    }
    let bin = format!("'{}'", bin.display());
    let mut l = line.replace("cargo run --release --", &bin).replace("cargo run --release", &bin);
    let long =
        ["experiments/estimators-all.toml", "experiments/global-bayesian/", "experiments/walk/", "experiments/thesis/"];
    if long.iter().any(|s| l.contains(s)) && !l.contains("--quick") {
        l += " --quick";
    }
    Some(l)
}

fn copy_tracked(root: &Path, to: &Path) {
    let out = Command::new("git").current_dir(root).args(["ls-files", "-z"]).output().expect("git runs");
    assert!(out.status.success());
    for f in out.stdout.split(|b| *b == 0).filter(|f| !f.is_empty()) {
        let rel = std::str::from_utf8(f).unwrap();
        let dst = to.join(rel);
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(root.join(rel), &dst).unwrap_or_else(|e| panic!("{rel}: {e}"));
    }
}

#[test]
fn every_readme_command_runs_on_a_fresh_copy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let text = std::fs::read_to_string(root.join("README.md")).unwrap();
    let lines = readme_lines(&text);
    assert!(lines.len() >= 20, "the README has {} commands", lines.len());
    let tmp = tempfile::tempdir().unwrap();
    copy_tracked(&root, tmp.path());
    let bin = driftlock_e2e::binary();
    let mut ran = 0;
    for line in &lines {
        let Some(cmd) = translate(line, &bin) else { continue };
        let started = std::time::Instant::now();
        let out = Command::new("bash")
            .current_dir(tmp.path())
            .args(["-c", &format!("set -euo pipefail; {cmd}")])
            .env("NO_COLOR", "1")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README command failed ({}): {line}\nstdout: {}\nstderr: {}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{:>6.1} s  {line}", started.elapsed().as_secs_f64());
        ran += 1;
    }
    assert!(ran >= 20, "only {ran} README commands ran");
    let blocks = python_blocks(&text);
    assert!(blocks.len() >= 2, "the README's pandas and polars snippets are missing");
    if !have_pandas_and_polars() {
        eprintln!("python3 with pandas and polars not found: the README's python snippets were not run");
        return;
    }
    for code in &blocks {
        let out = Command::new("python3").current_dir(tmp.path()).args(["-c", code]).output().unwrap();
        assert!(
            out.status.success(),
            "README python snippet failed:\n{code}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn the_translation_keeps_every_line_and_skips_only_cargo_tools() {
    let bin = Path::new("/bin/driftlock");
    assert_eq!(translate("cargo run --release", bin).unwrap(), "'/bin/driftlock'");
    assert_eq!(translate("cargo run --release -- list patterns", bin).unwrap(), "'/bin/driftlock' list patterns");
    assert!(translate("cargo test --workspace --release", bin).is_none());
    assert!(translate("cargo run --release -p terrain-sim --example ranging_work", bin).is_none());
    assert!(translate("cargo run --release -- run experiments/estimators-all.toml", bin).unwrap().ends_with("--quick"));
    let lines = readme_lines("a\n```sh\nfoo   # comment\n# only a comment\n```\n```text\nbar\n```\n");
    assert_eq!(lines, vec!["foo"]);
}
