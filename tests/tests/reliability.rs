//! Reliability of `driftlock run`, `merge` and `slurm` beyond bad inputs:
//! the output directory's lock (a second run or resume is refused at once;
//! the lock of a killed run is taken over), resume edges (a kill during the
//! first manifest write, a lost manifest), threads and shards, `--shard
//! slurm`, and inputs at the limits that once hung or panicked.
//! (Bad inputs are in `bad_inputs.rs`; random kills in `kill.rs`.)

use driftlock_e2e::{command, fails, lines, ok, run, slow, spawn, trials, wait_for, write, SMALL};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

#[test]
fn a_second_run_or_resume_is_refused_while_a_run_holds_the_directory_and_a_killed_runs_lock_is_taken_over() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "slow.toml", &slow());
    let dir = d.join("out/small");
    let mut first = spawn(d, &["run", &file, "--out", "out", "--threads", "1"]);
    wait_for("the first run's rows", || lines(&dir.join("trials.csv")) >= 3);
    let lock = std::fs::read_to_string(dir.join(".driftlock.lock")).unwrap();
    assert!(lock.starts_with(&format!("pid {} on ", first.id())), "{lock}");
    // Both refused at once with one line naming the holder; neither touches the directory.
    let before = std::fs::read(dir.join("manifest.json")).unwrap();
    for extra in [&[][..], &["--resume"][..]] {
        let mut args = vec!["run", file.as_str(), "--out", "out"];
        args.extend_from_slice(extra);
        let line = fails(d, &args, &["out/small", "in use by another driftlock", &format!("pid {}", first.id())]);
        assert!(line.contains("--resume"), "{line}");
    }
    assert_eq!(std::fs::read(dir.join("manifest.json")).unwrap(), before);
    // Killed: its lock file stays, naming a dead process; the resume takes it over.
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(dir.join(".driftlock.lock").is_file());
    let out = run(d, &["run", &file, "--out", "out", "--resume", "--threads", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("taking over the lock of a run that is no longer running"), "{stderr}");
    assert!(!dir.join(".driftlock.lock").exists(), "a finished run leaves no lock file");
    ok(d, &["run", &file, "--out", "clean"]);
    assert_eq!(trials(&dir), trials(&d.join("clean/small")));
    assert_eq!(
        std::fs::read(dir.join("summary.csv")).unwrap(),
        std::fs::read(d.join("clean/small/summary.csv")).unwrap()
    );
}

#[test]
fn a_run_killed_writing_its_first_manifest_can_be_resumed() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    // What a kill during the first manifest write leaves: the directory and a temporary file.
    std::fs::create_dir_all(d.join("out/small")).unwrap();
    std::fs::write(d.join("out/small/.manifest.json.tmp-4242"), "{\"experi").unwrap();
    std::fs::write(d.join("out/small/.driftlock.lock"), "pid 4242 on elsewhere since then: driftlock run\n").unwrap();
    ok(d, &["run", &file, "--out", "out", "--resume"]);
    ok(d, &["run", &file, "--out", "clean"]);
    assert_eq!(trials(&d.join("out/small")), trials(&d.join("clean/small")));
    assert!(!d.join("out/small/.manifest.json.tmp-4242").exists(), "the stale temporary file is removed");
    // And without --resume the same directory is fine too.
    std::fs::write(d.join("out/small/.manifest.json.tmp-4243"), "").unwrap();
    std::fs::remove_file(d.join("out/small/manifest.json")).unwrap();
    for f in [
        "trials.csv",
        "summary.csv",
        "findings.csv",
        "scans.csv",
        "uncertainty.csv",
        "report.md",
        "ledger.csv",
        "provenance.json",
    ] {
        std::fs::remove_file(d.join("out/small").join(f)).unwrap();
    }
    std::fs::remove_dir_all(d.join("out/small/plots")).unwrap();
    ok(d, &["run", &file, "--out", "out"]);
}

#[test]
fn resume_force_without_a_manifest_keeps_the_finished_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    ok(d, &["run", &file, "--out", "out"]);
    let dir = d.join("out/small");
    let whole = trials(&dir);
    // Lose the manifest and the last trials (2 rows each: 2 estimators).
    std::fs::remove_file(dir.join("manifest.json")).unwrap();
    let text = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let keep: Vec<&str> = text.lines().take(1 + 2 * 10).collect();
    std::fs::write(dir.join("trials.csv"), keep.join("\n") + "\n").unwrap();
    fails(d, &["run", &file, "--out", "out", "--resume"], &["manifest.json", "--resume --force"]);
    let out = run(d, &["run", &file, "--out", "out", "--resume", "--force"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("small: 6 trials in"), "10 of 16 trials were kept, 6 rerun: {stderr}");
    assert_eq!(trials(&dir), whole);
}

#[test]
fn threads_1_and_4000_and_shards_merged_in_any_order_give_one_result() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    ok(d, &["run", &file, "--out", "t1", "--threads", "1"]);
    ok(d, &["run", &file, "--out", "t4000", "--threads", "4000"]);
    let whole = d.join("t1/small");
    assert_eq!(trials(&whole), trials(&d.join("t4000/small")));
    for k in 1..=3 {
        ok(d, &["run", &file, "--out", &format!("s{k}"), "--shard", &format!("{k}/3")]);
    }
    ok(d, &["merge", "s3/small", "s1/small", "s2/small", "--out", "merged"]);
    assert_eq!(trials(&d.join("merged")), trials(&whole));
    assert_eq!(std::fs::read(d.join("merged/summary.csv")).unwrap(), std::fs::read(whole.join("summary.csv")).unwrap());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("merged/manifest.json")).unwrap()).unwrap();
    assert_eq!(m["units"], 16);
    assert!(m["shard"].is_null());
    // Two of three shards are refused, naming the missing one; nothing is created.
    fails(d, &["merge", "s1/small", "s2/small", "--out", "partial"], &["shard 3/3", "missing"]);
    assert!(!d.join("partial").exists());
}

#[test]
fn shard_slurm_reads_the_array_task() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    ok(d, &["run", &file, "--out", "plain", "--shard", "2/3"]);
    let out = command(d, &["run", &file, "--out", "slurm", "--shard", "slurm"])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_MAX", "3")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(trials(&d.join("slurm/small")), trials(&d.join("plain/small")));
    let m = std::fs::read_to_string(d.join("slurm/small/manifest.json")).unwrap();
    assert!(m.contains("\"shard\": \"2/3\""), "{m}");
    // A task resubmitted alone (`sbatch --array=2`) cannot tell N: refused, nothing written.
    let out = command(d, &["run", &file, "--out", "alone", "--shard", "slurm"])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "1")
        .env("SLURM_ARRAY_TASK_MIN", "2")
        .env("SLURM_ARRAY_TASK_MAX", "2")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard 2/N"));
    assert!(!d.join("alone").exists());
}

#[test]
fn slurm_writes_an_array_script_and_a_merge_script() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    let stdout = ok(d, &["slurm", &file, "--tasks", "3", "--cpus-per-task", "2", "--out", "res"]);
    let res = d.canonicalize().unwrap().join("res");
    let array = res.join("slurm/driftlock-small.sbatch");
    let merge = res.join("slurm/driftlock-small-merge.sbatch");
    assert!(stdout.contains(&array.display().to_string()) && stdout.contains(&merge.display().to_string()), "{stdout}");
    assert!(stdout.contains("sbatch --parsable") && stdout.contains("--dependency=afterok:"), "{stdout}");
    let a = std::fs::read_to_string(&array).unwrap();
    assert!(a.contains("#SBATCH --array=1-3\n") && a.contains("--shard \"$k/3\""), "{a}");
    let m = std::fs::read_to_string(&merge).unwrap();
    assert!(m.contains(" merge ") && m.contains("shards/3/small"), "{m}");
    // Run the array script's command by hand for each task (no scheduler
    // here: tests/slurm is scripts/slurm-local-test.sh), then the merge script.
    for k in 1..=3 {
        let status = std::process::Command::new("bash")
            .arg(&array)
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .env("SLURM_CPUS_PER_TASK", "2")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "task {k}");
    }
    let status = std::process::Command::new("bash").arg(&merge).stdout(Stdio::null()).status().unwrap();
    assert!(status.success());
    ok(d, &["run", &file, "--out", "clean"]);
    assert_eq!(trials(&res.join("small")), trials(&d.join("clean/small")));
    // A task rerun on its directory resumes it (as a resubmitted task does).
    let status = std::process::Command::new("bash")
        .arg(&array)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&status.stderr).contains("small: 0 trials in"), "resumed, nothing left to do");
}

/// Runs with a generous cap: a hang fails the test (no timing is asserted).
fn finishes(d: &Path, args: &[&str]) -> PathBuf {
    let mut child = command(d, args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "driftlock {args:?} failed");
            return d.to_path_buf();
        }
        if start.elapsed() > Duration::from_secs(300) {
            let _ = child.kill();
            panic!("driftlock {args:?} still running after 5 minutes: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn values_at_the_limits_run_without_hanging_or_panicking() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Offsets and sigmas of 1e7 in (the limit): once the line chart's axis
    // set-up looped forever at 1.7e308, and thesis-grid's integer step
    // wrapped to 0 at 1e19.
    let huge = "kind = \"lock-in\"\nname = \"huge\"\nsigmas_in = [1e7]\noffsets_in = [0, 1e7]\ndirections = 2\ntrials = 1\nestimators = [\"thesis-grid\", \"grid\"]\n";
    let file = write(d, "huge.toml", huge);
    finishes(d, &["run", &file, "--out", "out"]);
    let text = std::fs::read_to_string(d.join("out/huge/trials.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 2 * 2, "{text}");
    let walk = "kind = \"mapping\"\nname = \"walk\"\nscans = 2\ncorrection = { estimator = \"thesis-grid\", sigma_in = 1e7 }\n";
    let file = write(d, "walk.toml", walk);
    finishes(d, &["run", &file, "--out", "out"]);
    finishes(d, &["estimate", "--estimator", "listing-grid", "--sigma", "1e7", "--offset", "3,3"]);
    finishes(d, &["scan", "--max-range", "1e7", "--ranging", "march", "--noise", "none"]);
    // No result file holds NaN or infinity.
    for dir in ["out/huge", "out/walk"] {
        for e in std::fs::read_dir(d.join(dir)).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".csv") || name.ends_with(".md") || name.ends_with(".json") {
                let t = std::fs::read_to_string(e.path()).unwrap();
                let words = t.split(|c: char| !(c.is_ascii_alphanumeric() || c == '.'));
                for w in words {
                    assert!(!["NaN", "inf", "Infinity"].contains(&w), "{dir}/{name} holds `{w}`");
                }
            }
        }
    }
}
