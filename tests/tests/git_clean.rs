//! `cargo run --release` on a fresh clone, killed at 20 seeded random
//! moments and run again to the end, leaves `git status` clean: no
//! committed file modified or deleted, nothing new outside the ignore
//! files (run times, revisions and bookkeeping stay out of committed files).
//!
//! The seed is printed; `DRIFTLOCK_CLEAN_SEED=N` reruns one sequence.

use driftlock_e2e::{binary, copy_tracked, seed_from, Rng};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn git(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("git")
        .current_dir(dir)
        .args(["-c", "user.email=test@driftlock", "-c", "user.name=test"])
        .args(args)
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// Runs the default suite in `dir`; killed after `kill_ms` if given.
fn default_suite(dir: &Path, kill_ms: Option<u64>) -> Option<i32> {
    let mut child = Command::new(binary())
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status.code();
        }
        if kill_ms.is_some_and(|ms| start.elapsed() >= Duration::from_millis(ms)) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        assert!(start.elapsed() < Duration::from_secs(600), "the default suite still runs after 10 minutes");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn the_default_suite_killed_anywhere_and_rerun_leaves_git_status_clean() {
    let seed = seed_from("DRIFTLOCK_CLEAN_SEED");
    println!("git-clean test: seed {seed} (rerun with DRIFTLOCK_CLEAN_SEED={seed})");
    eprintln!("git-clean test: seed {seed} (rerun with DRIFTLOCK_CLEAN_SEED={seed})");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    copy_tracked(&root, d);
    git(d, &["init", "-q"]);
    git(d, &["add", "-A"]);
    git(d, &["commit", "-qm", "fresh clone"]);
    // How long a whole run takes here, to draw the kill moments from.
    let started = Instant::now();
    assert_eq!(default_suite(d, None), Some(0));
    let whole_ms = started.elapsed().as_millis() as u64;
    assert_eq!(git(d, &["status", "--porcelain"]), "", "a whole run left git status dirty");
    let mut rng = Rng(seed);
    for k in 0..20 {
        let at = rng.below(whole_ms + whole_ms / 5);
        let code = default_suite(d, Some(at));
        // Killed (or finished): nothing committed is modified or deleted.
        let status = git(d, &["status", "--porcelain", "--untracked-files=no"]);
        assert_eq!(status, "", "seed {seed}: kill {k} at {at} ms (exit {code:?}) changed committed files");
    }
    assert_eq!(default_suite(d, None), Some(0), "seed {seed}: the rerun after the kills failed");
    assert_eq!(git(d, &["status", "--porcelain"]), "", "seed {seed}: the rerun left git status dirty");
}
