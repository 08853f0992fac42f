//! Random kills: a run `kill -9`ed at seeded random moments, its resumes
//! killed too, each resume with another thread count, and between them the
//! damage a crash can leave (a torn last line, NUL bytes appended to a
//! table). Every resumed `trials.csv` must equal the uninterrupted run's
//! apart from `wall_ms`, and `summary.csv` byte for byte.
//!
//! The seed is printed; `DRIFTLOCK_KILL_SEED=N` reruns one sequence and
//! `DRIFTLOCK_KILLS=K` sets the number of kills (default 6).

use driftlock_e2e::{command, ok, trials, write, Rng, SMALL};
use std::io::Write;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

fn append(path: &Path, bytes: &[u8]) {
    if let Ok(mut f) = std::fs::OpenOptions::new().append(true).open(path) {
        f.write_all(bytes).unwrap();
    }
}

fn lines(p: &Path) -> u64 {
    std::fs::read(p).map(|b| b.iter().filter(|&&c| c == b'\n').count() as u64).unwrap_or(0)
}

/// Where to kill: a moment after the start (the first manifest and table
/// writes), when the table reaches a number of lines (part-way), or a moment
/// after it is complete (summaries, plots, the final manifest).
#[derive(Debug, Clone, Copy)]
enum Point {
    AfterMs(u64),
    AtLines(u64),
    Finishing(u64),
}

#[test]
fn runs_killed_at_random_points_resume_to_the_uninterrupted_result() {
    let seed = driftlock_e2e::seed_from("DRIFTLOCK_KILL_SEED");
    let kills: usize = std::env::var("DRIFTLOCK_KILLS").ok().and_then(|s| s.parse().ok()).unwrap_or(6).max(5);
    println!("kill test: seed {seed}, {kills} kills (rerun with DRIFTLOCK_KILL_SEED={seed})");
    eprintln!("kill test: seed {seed}, {kills} kills (rerun with DRIFTLOCK_KILL_SEED={seed})");
    let mut rng = Rng(seed);
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Part-way kills need a run of some seconds (the exhaustive search) with two
    // tables (trials, scans): 24 trials x 2 estimators, 2 scans each.
    let text = SMALL
        .replace("[\"thesis-grid\", \"nelder-mead\"]", "[\"thesis-grid\", \"exhaustive\"]")
        .replace("sigmas_in = [6, 12]", "sigmas_in = [3, 6]")
        .replace("trials = 4", "trials = 6")
        .replace("name = \"small\"", "name = \"small\"\nscans = 2");
    let file = write(d, "k.toml", &text);
    ok(d, &["run", &file, "--out", "clean", "--threads", "2"]);
    let clean = d.join("clean/small");
    let total = lines(&clean.join("trials.csv"));
    let dir = d.join("killed/small");
    let same = |dir: &Path, log: &[String]| {
        assert_eq!(trials(dir), trials(&clean), "seed {seed}:\n{}", log.join("\n"));
        assert_eq!(
            std::fs::read(dir.join("summary.csv")).unwrap(),
            std::fs::read(clean.join("summary.csv")).unwrap(),
            "seed {seed}:\n{}",
            log.join("\n")
        );
        let scans = |p: &Path| driftlock_e2e::csv_without(&p.join("scans.csv"), &[]);
        assert_eq!(scans(dir), scans(&clean), "seed {seed}");
    };
    let mut log = Vec::new();
    let (mut killed, mut fresh) = (0, true);
    for attempt in 0..kills * 4 {
        if killed >= kills {
            break;
        }
        let now = lines(&dir.join("trials.csv"));
        let point = match rng.below(5) {
            0 => Point::AfterMs(rng.below(150)),
            4 => Point::Finishing(rng.below(1500)),
            _ => Point::AtLines((now + 1 + rng.below(((total - now.min(total)) / 2).max(1))).min(total)),
        };
        let threads = 1 + rng.below(3);
        let mut args = vec!["run".to_string(), file.clone(), "--out".into(), "killed".into()];
        args.extend(["--threads".to_string(), threads.to_string()]);
        if !fresh {
            args.push("--resume".into());
        }
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut child = command(d, &argv).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        let t0 = Instant::now();
        let mut reached: Option<Instant> = None;
        let finished = loop {
            if child.try_wait().unwrap().is_some() {
                break true;
            }
            let fire = match point {
                Point::AfterMs(ms) => t0.elapsed() >= Duration::from_millis(ms),
                Point::AtLines(n) => lines(&dir.join("trials.csv")) >= n,
                Point::Finishing(ms) => {
                    if reached.is_none() && lines(&dir.join("trials.csv")) >= total {
                        reached = Some(Instant::now());
                    }
                    reached.is_some_and(|r| r.elapsed() >= Duration::from_millis(ms))
                }
            };
            if fire {
                child.kill().unwrap();
                break false;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        child.wait().unwrap();
        fresh = false;
        let at = lines(&dir.join("trials.csv"));
        // The damage a crash can leave, now and then (only after a kill: a
        // finished run is checked as it is). The draw is made either way so
        // that a seed gives the same sequence of kill points.
        let draw = rng.below(4);
        let damage = match if finished { 3 } else { draw } {
            0 => {
                append(&dir.join("trials.csv"), b"17,123,thes");
                "a torn trials.csv line"
            }
            1 => {
                append(&dir.join("scans.csv"), &[0u8; 37]);
                append(&dir.join("trials.csv"), &[0u8; 11]);
                "NUL bytes appended"
            }
            _ => "none",
        };
        if finished {
            log.push(format!("attempt {attempt}: finished before {point:?} ({threads} threads), {at} lines"));
            // Complete: check it, then start a fresh chain of kills.
            same(&dir, &log);
            std::fs::remove_dir_all(&dir).unwrap();
            fresh = true;
        } else {
            killed += 1;
            log.push(format!(
                "kill {killed}: at {point:?}, {threads} threads, {at} of {total} lines, damage: {damage}"
            ));
        }
    }
    println!("{}", log.join("\n"));
    assert!(killed >= kills, "only {killed} kills in {} attempts (seed {seed}):\n{}", kills * 4, log.join("\n"));
    let threads = (1 + rng.below(3)).to_string();
    let mut args = vec!["run", file.as_str(), "--out", "killed", "--threads", threads.as_str()];
    if !fresh {
        args.push("--resume");
    }
    ok(d, &args);
    same(&dir, &log);
    assert!(!dir.join(".driftlock.lock").exists(), "a finished run leaves no lock file");
}
