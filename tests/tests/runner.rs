//! `driftlock run`: reproducibility over threads and shards, resume after
//! `kill -9`, and the bad-input contract.

use driftlock_e2e::{fails, ok, trials, write, SMALL};
use std::path::Path;

fn run_small(dir: &Path, out: &str, extra: &[&str]) -> std::path::PathBuf {
    let file = write(dir, "small.toml", SMALL);
    let mut args = vec!["run", file.as_str(), "--out", out];
    args.extend_from_slice(extra);
    ok(dir, &args);
    dir.join(out).join("small")
}

#[test]
fn one_and_two_threads_give_identical_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_small(tmp.path(), "t1", &["--threads", "1"]);
    let b = run_small(tmp.path(), "t2", &["--threads", "2"]);
    let (ta, tb) = (trials(&a), trials(&b));
    assert_eq!(ta.lines().count(), 1 + 16 * 2, "16 trials x 2 estimators");
    assert_eq!(ta, tb);
    for f in [
        "summary.csv",
        "manifest.json",
        "report.md",
        "plots/lockin_vs_offset.png",
        "plots/lockin_vs_offset.svg",
        "plots/cost_benefit.png",
        "plots/lockin_vs_ratio.svg",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    assert_eq!(std::fs::read(a.join("summary.csv")).unwrap(), std::fs::read(b.join("summary.csv")).unwrap());
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = run_small(tmp.path(), "whole", &[]);
    let s1 = run_small(tmp.path(), "s1", &["--shard", "1/2"]);
    let s2 = run_small(tmp.path(), "s2", &["--shard", "2/2"]);
    assert!(trials(&s1).lines().count() < trials(&whole).lines().count());
    let merged = tmp.path().join("merged");
    ok(tmp.path(), &["merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(trials(&merged), trials(&whole));
    assert_eq!(std::fs::read(merged.join("summary.csv")).unwrap(), std::fs::read(whole.join("summary.csv")).unwrap());
    // The same shard twice is refused.
    fails(
        tmp.path(),
        &["merge", s1.to_str().unwrap(), s1.to_str().unwrap(), "--out", tmp.path().join("m2").to_str().unwrap()],
        &["more than one shard"],
    );
}

#[test]
fn a_run_killed_mid_way_and_resumed_equals_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    // Slow enough to be killed part-way: the exhaustive search re-ranges a
    // 73 x 73 window per trial.
    let slow = SMALL
        .replace("[\"thesis-grid\", \"nelder-mead\"]", "[\"thesis-grid\", \"exhaustive\"]")
        .replace("trials = 4", "trials = 6");
    let file = write(tmp.path(), "slow.toml", &slow);
    let killed_dir = tmp.path().join("killed").join("small");
    let mut child = driftlock_e2e::command(tmp.path(), &["run", &file, "--out", "killed", "--threads", "1"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = killed_dir.join("trials.csv");
    let started = std::time::Instant::now();
    loop {
        let rows = std::fs::read_to_string(&csv).map(|t| t.lines().count()).unwrap_or(0);
        if rows >= 5 || started.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(at_kill < 1 + 24 * 2, "the run finished before it was killed ({at_kill} lines)");
    assert!(!killed_dir.join("report.md").exists(), "no report from a killed run");
    // A resume without --resume is refused? No: a plain rerun starts afresh; --resume completes.
    ok(tmp.path(), &["run", &file, "--out", "killed", "--resume"]);
    ok(tmp.path(), &["run", &file, "--out", "clean"]);
    let clean_dir = tmp.path().join("clean").join("small");
    assert_eq!(trials(&killed_dir), trials(&clean_dir));
    assert!(killed_dir.join("report.md").is_file());
}

#[test]
fn a_directory_holding_another_experiment_is_refused_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    run_small(tmp.path(), "out", &[]);
    let other = write(tmp.path(), "other.toml", &SMALL.replace("seed = 7", "seed = 8"));
    fails(tmp.path(), &["run", &other, "--out", "out"], &["different experiment", "--force"]);
    ok(tmp.path(), &["run", &other, "--out", "out", "--force"]);
}

#[test]
fn a_refused_directory_late_in_the_list_leaves_the_earlier_experiments_unrun() {
    let tmp = tempfile::tempdir().unwrap();
    run_small(tmp.path(), "out", &[]);
    let first = write(tmp.path(), "first.toml", &SMALL.replace("name = \"small\"", "name = \"first\""));
    let other = write(tmp.path(), "other.toml", &SMALL.replace("seed = 7", "seed = 8"));
    fails(tmp.path(), &["run", &first, &other, "--out", "out"], &["other.toml", "different experiment", "--force"]);
    assert!(!tmp.path().join("out/first").exists(), "the first experiment ran before the refusal");
}

#[test]
fn bad_experiment_files_give_one_line_and_leave_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("syntax", SMALL.replace("trials = 4", "trials = = 4"), vec!["syntax.toml", "line"]),
        (
            "unknown_key",
            SMALL.replace("trials = 4", "trials = 4\ntrails = 3"),
            vec!["unknown_key.toml", "trails", "trials"],
        ),
        (
            "unknown_estimator",
            SMALL.replace("\"nelder-mead\"", "\"nelder-mad\""),
            vec!["nelder-mad", "did you mean `nelder-mead`"],
        ),
        ("empty_axis", SMALL.replace("offsets_in = [0, 10]", "offsets_in = []"), vec!["offsets_in", "empty"]),
        ("negative_sigma", SMALL.replace("sigmas_in = [6, 12]", "sigmas_in = [-6]"), vec!["sigmas_in", "-6"]),
        ("nan_sigma", SMALL.replace("sigmas_in = [6, 12]", "sigmas_in = [nan]"), vec!["sigmas_in", "NaN"]),
        ("zero_trials", SMALL.replace("trials = 4", "trials = 0"), vec!["trials", "at least 1"]),
        (
            "pose_off_map",
            SMALL.replace("poses = { sample = 2, seed = 3 }", "poses = [[5000, 5000, -120]]"),
            vec!["pose", "map"],
        ),
        ("bad_pattern", format!("{SMALL}\n[world]\npattern = \"spiral\"\n"), vec!["world.pattern", "spiral", "thesis"]),
        (
            "unknown_world_key",
            format!("{SMALL}\n[world]\npatern = \"erim\"\n"),
            vec!["world.patern", "pattern", "ranging"],
        ),
    ];
    for (name, text, needles) in cases {
        let file = write(d, &format!("{name}.toml"), &text);
        let out = d.join(format!("out_{name}"));
        fails(d, &["run", &file, "--out", out.to_str().unwrap()], &needles);
        assert!(!out.exists(), "{name}: {} was created", out.display());
    }
    let out = d.join("out_missing");
    fails(d, &["run", "no_such.toml", "--out", out.to_str().unwrap()], &["no_such.toml"]);
    assert!(!out.exists());
    fails(d, &["run", "--threads", "0", "--out", out.to_str().unwrap()], &["--threads"]);
    fails(d, &["run", "--shard", "3/2", "--out", out.to_str().unwrap()], &["--shard"]);
    assert!(!out.exists());
}

#[test]
fn plot_redraws_from_the_csvs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_small(tmp.path(), "out", &[]);
    let png = dir.join("plots/lockin_vs_offset.png");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    std::fs::remove_file(&png).unwrap();
    std::fs::remove_file(dir.join("report.md")).unwrap();
    ok(tmp.path(), &["plot", dir.to_str().unwrap()]);
    assert!(png.is_file());
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), report);
}

#[test]
fn quick_shrinks_the_default_suite_and_writes_the_suite_report() {
    let tmp = tempfile::tempdir().unwrap();
    let stdout = ok(tmp.path(), &["run", "--quick", "--out", "res"]);
    assert!(stdout.contains("report.md"), "{stdout}");
    let suite = tmp.path().join("res/default");
    let report = std::fs::read_to_string(suite.join("report.md")).unwrap();
    // Seven estimators: one small-multiples figure per sigma.
    assert!(report.contains("lockin/plots/lockin_vs_offset_sigma"), "{report}");
    assert!(suite.join("stationary/cells.png").is_file());
    assert!(suite.join("stationary/summary.json").is_file());
}
