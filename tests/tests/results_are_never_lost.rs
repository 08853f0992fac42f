//! Issue 19's reproducers, one test each, named after what it protects:
//! no writer overwrites another experiment's results, a lock file cannot
//! be turned into a write outside `--out`, a rerun or a merge killed part
//! way leaves the previous results whole, a resume checks every table,
//! and a deleted lock cannot let a run finish over incomplete tables.
//! (Bad inputs that must be refused early are in `refused_early.rs`; the
//! seeded chaos test is `chaos.rs`.)

use driftlock_e2e::{fails, lines, ok, run, slow, spawn, trials, wait_for, write, SMALL};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

/// Every file under `dir` with its bytes (bookkeeping, provenance and the
/// timing column of `trials.csv` aside), to tell whether results changed.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, at: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(at).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(".driftlock") || name == "provenance.json" || name == "ledger.csv" {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                let bytes = if name == "trials.csv" {
                    driftlock_e2e::csv_without(&p, &["wall_ms"]).into_bytes()
                } else {
                    std::fs::read(&p).unwrap()
                };
                out.insert(rel, bytes);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn status_of(dir: &Path) -> String {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    m["status"].as_str().unwrap_or("").to_string()
}

#[test]
fn map_and_plot_do_not_overwrite_or_enter_another_experiments_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    ok(d, &["run", &file, "--out", "o"]);
    let before = snapshot(&d.join("o/small"));
    fails(d, &["map", "--scans", "2", "--out", "o/small"], &["o/small", "`small`", "--force"]);
    assert_eq!(snapshot(&d.join("o/small")), before, "map changed the sweep's files");
    // Into a running sweep: both refused as busy, and the sweep completes whole.
    let slow_file = write(d, "slow.toml", &slow());
    let mut sweep = spawn(d, &["run", &slow_file, "--out", "r", "--threads", "1"]);
    wait_for("the sweep's rows", || lines(&d.join("r/small/trials.csv")) >= 3);
    fails(d, &["map", "--scans", "2", "--out", "r/small", "--force"], &["in use by another driftlock"]);
    fails(d, &["plot", "r/small"], &["in use by another driftlock"]);
    assert!(sweep.wait().unwrap().success(), "the sweep failed after map and plot were refused");
    ok(d, &["run", &slow_file, "--out", "clean"]);
    assert_eq!(trials(&d.join("r/small")), trials(&d.join("clean/small")));
}

#[test]
fn a_lock_file_that_is_a_symlink_is_refused_and_its_target_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    std::fs::create_dir_all(d.join("o/small")).unwrap();
    std::fs::write(d.join("victim"), "DATA\n").unwrap();
    std::os::unix::fs::symlink(d.join("victim"), d.join("o/small/.driftlock.lock")).unwrap();
    fails(d, &["run", &file, "--out", "o"], &[".driftlock.lock", "symbolic link"]);
    assert_eq!(std::fs::read_to_string(d.join("victim")).unwrap(), "DATA\n");
    // A directory or a hard link there is refused too.
    std::fs::remove_file(d.join("o/small/.driftlock.lock")).unwrap();
    std::fs::hard_link(d.join("victim"), d.join("o/small/.driftlock.lock")).unwrap();
    fails(d, &["run", &file, "--out", "o"], &[".driftlock.lock"]);
    assert_eq!(std::fs::read_to_string(d.join("victim")).unwrap(), "DATA\n");
}

#[test]
fn control_characters_cannot_reach_a_job_script() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    fails(d, &["slurm", &file, "--tasks", "2", "--out", "x\ntouch PWNED\n#"], &["control character"]);
    fails(d, &["slurm", &file, "--tasks", "2", "--out", "x\rb"], &["control character"]);
    let left: Vec<_> = std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("small.toml")], "something was written");
}

/// Runs `driftlock` with raw (possibly non-UTF-8) arguments.
fn run_os(cwd: &Path, args: &[&[u8]]) -> std::process::Output {
    use std::os::unix::ffi::OsStrExt;
    std::process::Command::new(driftlock_e2e::binary())
        .current_dir(cwd)
        .args(args.iter().map(|a| std::ffi::OsStr::from_bytes(a)))
        .env("NO_COLOR", "1")
        .output()
        .unwrap()
}

#[test]
fn non_utf8_arguments_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    let one_line = |out: &std::process::Output| {
        let e = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.starts_with("driftlock: error: "), "{e}");
    };
    one_line(&run_os(d, &[b"\xff"]));
    one_line(&run_os(d, &[b"run", b"\xff.toml"]));
    // A path is all `--out` needs: it works.
    let out = run_os(d, &[b"run", file.as_bytes(), b"--out", b"o\xff"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    ok(d, &["run", &file, "--out", "plain"]);
    use std::os::unix::ffi::OsStrExt;
    let odd = d.join(std::ffi::OsStr::from_bytes(b"o\xff")).join("small");
    assert_eq!(trials(&odd), trials(&d.join("plain/small")));
    let out = run_os(d, &[b"merge", b"plain/small", b"--out", b"m\xff"]);
    assert!(out.status.code() == Some(0) || out.status.code() == Some(2), "{out:?}");
}

#[test]
fn a_plain_rerun_of_an_interrupted_run_is_refused_and_keeps_its_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "slow.toml", &slow());
    let dir = d.join("o/small");
    let mut first = spawn(d, &["run", &file, "--out", "o", "--threads", "1"]);
    wait_for("rows", || lines(&dir.join("trials.csv")) >= 5);
    first.kill().unwrap();
    first.wait().unwrap();
    let before = std::fs::read(dir.join("trials.csv")).unwrap();
    fails(d, &["run", &file, "--out", "o"], &["interrupted run", "--resume", "--force"]);
    assert_eq!(std::fs::read(dir.join("trials.csv")).unwrap(), before, "the refused rerun touched the trials");
    ok(d, &["run", &file, "--out", "o", "--resume"]);
    ok(d, &["run", &file, "--out", "clean"]);
    assert_eq!(trials(&dir), trials(&d.join("clean/small")));
}

#[test]
fn a_killed_rerun_leaves_the_previous_results_whole_and_force_keeps_files_driftlock_did_not_write() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "slow.toml", &slow());
    let dir = d.join("o/small");
    ok(d, &["run", &file, "--out", "o"]);
    std::fs::create_dir_all(dir.join("plots/thesis_figs")).unwrap();
    std::fs::write(dir.join("plots/thesis_figs/fig1.tex"), "% mine\n").unwrap();
    std::fs::write(dir.join("notes.txt"), "mine\n").unwrap();
    let before = snapshot(&dir);
    // Killed at several points of a rerun (it is written beside the old result).
    for wait_rows in [0, 4, 12] {
        let mut rerun = spawn(d, &["run", &file, "--out", "o", "--threads", "1"]);
        let staged = dir.join(".driftlock-staging/trials.csv");
        wait_for("the rerun's rows", || lines(&staged) > wait_rows || rerun.try_wait().unwrap().is_some());
        let _ = rerun.kill();
        rerun.wait().unwrap();
        assert_eq!(snapshot(&dir), before, "a rerun killed after {wait_rows} rows changed the results");
    }
    // --force with another experiment replaces driftlock's files only.
    let other = write(d, "other.toml", &SMALL.replace("seed = 7", "seed = 8"));
    fails(d, &["run", &other, "--out", "o"], &["different experiment", "--force"]);
    ok(d, &["run", &other, "--out", "o", "--force"]);
    assert_eq!(std::fs::read_to_string(dir.join("plots/thesis_figs/fig1.tex")).unwrap(), "% mine\n");
    assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine\n");
    ok(d, &["run", &other, "--out", "clean"]);
    let (mut now, clean) = (snapshot(&dir), snapshot(&d.join("clean/small")));
    now.remove("plots/thesis_figs/fig1.tex");
    now.remove("notes.txt");
    assert_eq!(now.keys().collect::<Vec<_>>(), clean.keys().collect::<Vec<_>>(), "stale files of the old run remain");
    assert_eq!(now.get("trials.csv"), clean.get("trials.csv"));
}

fn shards(d: &Path, file: &str) -> Vec<String> {
    (1..=3)
        .map(|k| {
            ok(d, &["run", file, "--out", &format!("s{k}"), "--shard", &format!("{k}/3")]);
            format!("s{k}/small")
        })
        .collect()
}

#[test]
fn a_killed_merge_can_be_rerun_mixed_builds_are_refused_and_the_output_is_never_an_input() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    let s = shards(d, &file);
    let args = |out: &str| -> Vec<String> {
        let mut a = vec!["merge".to_string()];
        a.extend(s.iter().cloned());
        a.extend(["--out".to_string(), out.to_string()]);
        a
    };
    let whole = args("whole");
    ok(d, &whole.iter().map(String::as_str).collect::<Vec<_>>());
    let reference = snapshot(&d.join("whole"));
    for delay_ms in [0, 10, 30, 60, 100] {
        let a = args("m");
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let mut merge = spawn(d, &a);
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = merge.kill();
        merge.wait().unwrap();
        ok(d, &a);
        assert_eq!(snapshot(&d.join("m")), reference, "a merge rerun after a kill at {delay_ms} ms differs");
    }
    // Another build's shard.
    let prov = d.join("s2/small/provenance.json");
    let mut p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&prov).unwrap()).unwrap();
    p["git_revision"] = serde_json::Value::String("0123456789abcdef0123456789abcdef01234567".into());
    std::fs::write(&prov, serde_json::to_string_pretty(&p).unwrap()).unwrap();
    let a = args("mixed");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    fails(d, &a, &["0123456789abcdef", "--allow-mixed-builds"]);
    assert!(!d.join("mixed").exists());
    let mut allowed = a.clone();
    allowed.push("--allow-mixed-builds");
    ok(d, &allowed);
    // The output may not be one of the inputs.
    let before = snapshot(&d.join("s1/small"));
    let mut into = allowed.clone();
    let at = into.iter().position(|x| *x == "mixed").unwrap();
    into[at] = "s1/small";
    fails(d, &into, &["s1/small"]);
    assert_eq!(snapshot(&d.join("s1/small")), before);
}

#[test]
fn a_resume_reruns_units_whose_rows_are_missing_or_edited_in_any_table() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    ok(d, &["run", &file, "--out", "clean"]);
    let reference = snapshot(&d.join("clean/small"));
    ok(d, &["run", &file, "--out", "o"]);
    let dir = d.join("o/small");
    // 30 lines of scans.csv gone, a value and a label in trials.csv edited.
    let scans = std::fs::read_to_string(dir.join("scans.csv")).unwrap();
    let kept: Vec<&str> = scans.lines().enumerate().filter(|(i, _)| !(5..35).contains(i)).map(|(_, l)| l).collect();
    std::fs::write(dir.join("scans.csv"), kept.join("\n") + "\n").unwrap();
    let t = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let mut rows: Vec<String> = t.lines().map(String::from).collect();
    rows[3] = rows[3].replacen("nelder-mead", "thesis-grid", 1);
    let column = rows[0].split(',').position(|c| c == "error_norm_in").expect("an error_norm_in column");
    let mut cols: Vec<String> = rows[6].split(',').map(String::from).collect();
    cols[column] = "12345.5".into();
    rows[6] = cols.join(",");
    std::fs::write(dir.join("trials.csv"), rows.join("\n") + "\n").unwrap();
    let out = run(d, &["run", &file, "--out", "o", "--resume"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("small: 0 trials in"), "the resume trusted the damaged tables: {stderr}");
    assert_eq!(snapshot(&dir), reference, "the resumed tables differ from a clean run");
}

#[test]
fn a_lock_deleted_mid_run_cannot_let_a_run_finish_over_incomplete_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "slow.toml", &slow());
    let dir = d.join("o/small");
    let mut first = spawn(d, &["run", &file, "--out", "o", "--threads", "1"]);
    wait_for("rows", || lines(&dir.join("trials.csv")) >= 3);
    std::fs::remove_file(dir.join(".driftlock.lock")).unwrap();
    let mut second = spawn(d, &["run", &file, "--out", "o", "--resume", "--threads", "1"]);
    let (a, b) = (first.wait().unwrap(), second.wait().unwrap());
    assert!(!(a.success() && b.success()), "both writers finished on one directory");
    ok(d, &["run", &file, "--out", "clean"]);
    if status_of(&dir) != "finished" {
        ok(d, &["run", &file, "--out", "o", "--resume"]);
    }
    assert_eq!(status_of(&dir), "finished");
    assert_eq!(trials(&dir), trials(&d.join("clean/small")), "a finished manifest over incomplete tables");
}

#[test]
fn an_experiment_and_a_suite_of_one_name_are_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let a = write(d, "a.toml", &SMALL.replace("name = \"small\"", "name = \"a\""));
    let b = write(d, "b.toml", &SMALL.replace("name = \"small\"", "name = \"b\"\nsuite = \"a\""));
    fails(d, &["run", &a, &b, "--out", "o"], &["a"]);
    assert!(!d.join("o").exists(), "something was written");
}

#[test]
fn estimator_labels_that_name_one_figure_file_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = SMALL.replace(
        "estimators = [\"thesis-grid\", \"nelder-mead\"]",
        "estimators = [{ kind = \"grid\", label = \"grid.x\" }, { kind = \"grid\", label = \"grid_x\" }]",
    );
    let file = write(d, "labels.toml", &text);
    fails(d, &["run", &file, "--out", "o"], &["grid.x", "grid_x", "same figure"]);
    assert!(!d.join("o").exists());
}

#[test]
fn a_killed_map_leaves_the_previous_map_whole_and_reruns_to_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let a = ["map", "--scans", "60", "--out", "m"];
    ok(d, &a);
    let reference = snapshot(&d.join("m"));
    let differ = |now: &BTreeMap<String, Vec<u8>>| -> Vec<String> {
        now.keys().chain(reference.keys()).filter(|k| now.get(*k) != reference.get(*k)).cloned().collect()
    };
    for delay_ms in [0, 5, 20, 60, 150] {
        let mut map = spawn(d, &a);
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = map.kill();
        map.wait().unwrap();
        let changed = differ(&snapshot(&d.join("m")));
        assert!(changed.is_empty(), "a map killed at {delay_ms} ms changed the previous map: {changed:?}");
        ok(d, &a);
        let changed = differ(&snapshot(&d.join("m")));
        assert!(changed.is_empty(), "a map rerun after a kill at {delay_ms} ms differs: {changed:?}");
    }
}
