//! Every command in the README and in the guide under `docs/` works on a
//! fresh clone, and every result file they name exists.
//!
//! The fenced `sh` blocks of `README.md`, then of every `docs/*.md` page
//! (in name order), are run, in order, in one temporary copy of the
//! repository's tracked files (what a clone holds), with `cargo run
//! --release --` replaced by the `driftlock` binary these tests were built
//! with, and `cargo run --release` alone by the bare binary. A command that
//! an earlier page already ran (the same line, comments aside) is not run
//! again, so the bare `cargo run --release` runs once. Exceptions, said here
//! as the brief asks: `cargo test`, `cargo bench` and `cargo build` lines
//! are not run (this test is part of the first, and CI runs it), nor `cargo
//! run --release -p CRATE --example NAME` (a library crate's example: a
//! cargo build, not the binary; its crate's tests cover what it counts);
//! the estimators-all suite (about 10 minutes on 2 cores), the
//! global-bayesian suite (about 15), the walk suite (several minutes) and
//! the thesis suite (`tests/reference.rs` runs it whole and checks its
//! results byte for byte) run with `--quick`. The bare `cargo run
//! --release` runs the default suite whole, into the committed
//! `results/default/`, which it must accept as it is. A line that exits
//! non-zero fails the test with its output. The pages' ```toml blocks that
//! are whole experiments (they start with `kind =`) are run with
//! `--quick`, and their ```python blocks after every command (the README's
//! pandas and polars snippets; they are skipped when python3 lacks pandas or
//! polars). Then every result file the pages name in backticks must exist,
//! written by the commands or committed ([`result_names`]).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The pages: `README.md`, then `docs/*.md` in name order, each with its text.
fn pages(root: &Path) -> Vec<(String, String)> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    let mut out = vec![("README.md".to_string(), std::fs::read_to_string(root.join("README.md")).unwrap())];
    for p in docs {
        let name = format!("docs/{}", p.file_name().unwrap().to_string_lossy());
        out.push((name, std::fs::read_to_string(&p).unwrap()));
    }
    out
}

/// The shell lines of a page's `sh` blocks (comments stripped).
fn sh_lines(text: &str) -> Vec<String> {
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

/// A page's fenced blocks of `language`, each whole.
fn blocks(text: &str, language: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        let fence = line.trim_start().starts_with("```");
        match (&mut current, fence) {
            (None, true) if line.trim() == format!("```{language}") => current = Some(String::new()),
            (None, true) => {}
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

/// Result file names that are patterns, not files: each stands for files
/// the commands write (or, for the swap journal, write only while swapping).
const PATTERNS: &[&str] = &[
    ".driftlock-swap.json",
    "heatmap_<estimator>.png",
    "plots/residues*.png",
    "results/gallery/<walk>_summary.csv",
    "results/SUITE/report.md",
    "OUT/SUITE/report.md",
    "results/walk/walk-*-built/report.md",
    "results/walk/walk-*-built-{height,weighted}/report.md",
];

/// The names a page gives in backticks (outside code blocks) that look like
/// files driftlock writes: ending in `.csv`, `.png`, `.svg`, `.md` or
/// `.json`, and not a source file of the repository.
fn result_names(text: &str) -> Vec<String> {
    let source = ["crates/", "experiments/", "tests/", "tools/", "scripts/", "docs/", ".ci/", "../"];
    let mut out = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        for (i, span) in line.split('`').enumerate() {
            let ends = [".csv", ".png", ".svg", ".md", ".json"].iter().any(|e| span.ends_with(e));
            let is_source = source.iter().any(|s| span.starts_with(s)) || span == "README.md";
            if i % 2 == 1 && ends && !is_source && !span.contains(char::is_whitespace) {
                out.push(span.to_string());
            }
        }
    }
    out
}

/// Every file under `dir`, relative to it, with `/` separators.
fn all_files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out
}

/// Whether a named result exists among `files`: the path itself, or a file
/// whose path ends with it (`plots/nees.png`, `trials.csv`); a name under
/// `results/` may also be under `results/quick/`, where the long suites
/// wrote it here.
fn exists(name: &str, files: &[String]) -> bool {
    let quick = name.strip_prefix("results/").map(|rest| format!("results/quick/{rest}"));
    let names = std::iter::once(name.to_string()).chain(quick).collect::<Vec<_>>();
    files.iter().any(|f| names.iter().any(|n| f == n || f.ends_with(&format!("/{n}"))))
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

/// Runs `cmd` with bash in `dir`, failing the test with its output.
fn run(dir: &Path, cmd: &str, what: &str) {
    let started = std::time::Instant::now();
    let out = Command::new("bash")
        .current_dir(dir)
        .args(["-c", &format!("set -euo pipefail; {cmd}")])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{what} failed ({}): {cmd}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{:>6.1} s  {what}: {cmd}", started.elapsed().as_secs_f64());
}

#[test]
fn every_documented_command_runs_on_a_fresh_copy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let pages = pages(&root);
    assert!(pages.len() >= 5, "the guide under docs/ is missing");
    let tmp = tempfile::tempdir().unwrap();
    copy_tracked(&root, tmp.path());
    let bin = driftlock_e2e::binary();
    let mut done = BTreeSet::new();
    for (name, text) in &pages {
        let lines = sh_lines(text);
        if name == "README.md" {
            assert!(lines.len() >= 10, "the README has {} commands", lines.len());
        }
        for line in &lines {
            let Some(cmd) = translate(line, &bin) else { continue };
            if done.insert(cmd.clone()) {
                run(tmp.path(), &cmd, name);
            }
        }
    }
    assert!(done.len() >= 30, "only {} documented commands ran", done.len());
    // Whole experiments given as TOML, each into a directory of its own.
    for (name, text) in &pages {
        for (i, toml) in blocks(text, "toml").iter().enumerate() {
            if !toml.trim_start().starts_with("kind =") {
                continue;
            }
            let stem = name.trim_end_matches(".md").replace('/', "-");
            let file = tmp.path().join(format!("{stem}-{i}.toml"));
            std::fs::write(&file, toml).unwrap();
            let cmd = format!("'{}' run '{}' --quick --out 'results/pages/{stem}-{i}'", bin.display(), file.display());
            run(tmp.path(), &cmd, &format!("{name}'s experiment file {i}"));
        }
    }
    let readme_python = blocks(&pages[0].1, "python");
    assert!(readme_python.len() >= 2, "the README's pandas and polars snippets are missing");
    if have_pandas_and_polars() {
        for (name, text) in &pages {
            for code in blocks(text, "python") {
                let out = Command::new("python3").current_dir(tmp.path()).args(["-c", &code]).output().unwrap();
                assert!(
                    out.status.success(),
                    "{name}: python snippet failed:\n{code}\n{}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
    } else {
        eprintln!("python3 with pandas and polars not found: the pages' python snippets were not run");
    }
    // Every result file named exists, written above or committed.
    let files = all_files(tmp.path());
    let mut missing = Vec::new();
    for (name, text) in &pages {
        for file in result_names(text) {
            if !PATTERNS.contains(&file.as_str()) && !exists(&file, &files) {
                missing.push(format!("{name}: `{file}`"));
            }
        }
    }
    assert!(missing.is_empty(), "result files named but neither written nor committed:\n{}", missing.join("\n"));
}

/// Every relative link of the pages (`[text](path)`, `![alt](path)`) points
/// at a tracked file or directory.
#[test]
fn every_relative_link_of_the_pages_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let mut broken = Vec::new();
    for (name, text) in pages(&root) {
        let base = root.join(&name).parent().unwrap().to_path_buf();
        for part in text.split("](").skip(1) {
            let target = part.split(')').next().unwrap_or("");
            let path = target.split('#').next().unwrap_or("");
            if path.is_empty() || path.contains("://") || path.contains(char::is_whitespace) {
                continue;
            }
            if !base.join(path).exists() {
                broken.push(format!("{name}: {target}"));
            }
        }
    }
    assert!(broken.is_empty(), "links to nothing:\n{}", broken.join("\n"));
}

#[test]
fn the_translation_keeps_every_line_and_skips_only_cargo_tools() {
    let bin = Path::new("/bin/driftlock");
    assert_eq!(translate("cargo run --release", bin).unwrap(), "'/bin/driftlock'");
    assert_eq!(translate("cargo run --release -- list patterns", bin).unwrap(), "'/bin/driftlock' list patterns");
    assert!(translate("cargo test --workspace --release", bin).is_none());
    assert!(translate("cargo run --release -p terrain-sim --example ranging_work", bin).is_none());
    assert!(translate("cargo run --release -- run experiments/estimators-all.toml", bin).unwrap().ends_with("--quick"));
    let lines = sh_lines("a\n```sh\nfoo   # comment\n# only a comment\n```\n```text\nbar\n```\n");
    assert_eq!(lines, vec!["foo"]);
    let text = "`trials.csv`, `crates/x/y.md`, `--format csv`, `plots/nees.png`\n```sh\n`a.csv`\n```\n";
    assert_eq!(result_names(text), vec!["trials.csv", "plots/nees.png"]);
    assert!(exists("plots/nees.png", &["results/default/lockin/plots/nees.png".to_string()]));
    assert!(!exists("nees.png", &["results/default/lockin/plots/xnees.png".to_string()]));
    assert!(exists("results/walk/w/report.md", &["results/quick/walk/w/report.md".to_string()]));
}
