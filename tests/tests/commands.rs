//! `driftlock terrain`, `scan`, `estimate`, `map` and `list` as a user runs them.

use driftlock_e2e::{fails, ok, run, write};

#[test]
fn terrain_prints_the_thesis_statistics_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let text = ok(tmp.path(), &["terrain", "--terrain", "thesis"]);
    for want in ["thesis", "rand1", "13", "rows", "sum"] {
        assert!(text.contains(want), "{want} not in {text}");
    }
    ok(tmp.path(), &["terrain", "--terrain", "ripples:count=4", "--seed", "3", "--plot", "t.png"]);
    assert!(tmp.path().join("t.png").is_file());
    let csv = ok(tmp.path(), &["terrain", "--terrain", "flat", "--format", "csv"]);
    assert!(csv.lines().count() > 10);
    fails(tmp.path(), &["terrain", "--terrain", "mountains"], &["mountains", "thesis", "fbm"]);
    fails(tmp.path(), &["terrain", "--terrain", "thesis", "--plot", "t.jpg"], &["t.jpg", ".png"]);
    assert!(!tmp.path().join("t.jpg").exists());
}

#[test]
fn scan_writes_one_row_per_beam_and_rejects_bad_poses() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = ok(tmp.path(), &["scan", "--pose", "150,-303.125,-120", "--noise", "none"]);
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("beam,elevation_deg,azimuth_deg,range_in,x_in,y_in,z_in,row,col,hit"));
    assert_eq!(lines.count(), 385);
    let json = ok(
        tmp.path(),
        &["scan", "--pose", "150,-303.125,-120", "--pattern", "erim", "--ranging", "exact", "--format", "json"],
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v.to_string().contains("range_in"));
    fails(tmp.path(), &["scan", "--pose", "150,nan,-120"], &["--pose"]);
    fails(tmp.path(), &["scan", "--pose", "150,-303"], &["--pose"]);
    fails(tmp.path(), &["scan", "--pose", "5000,5000,-120"], &["no beam", "map"]);
    fails(tmp.path(), &["scan", "--pattern", "spiral"], &["spiral", "thesis", "erim"]);
    fails(tmp.path(), &["scan", "--ranging", "laser"], &["laser", "march", "exact"]);
    fails(tmp.path(), &["scan", "--terrain", "dem:missing.asc"], &["missing.asc"]);
    let bad = write(tmp.path(), "bad.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize x\n1 2 3\n4 5 6\n");
    fails(tmp.path(), &["scan", "--terrain", &format!("dem:{bad}")], &["bad.asc", "line 5"]);
    let short = write(tmp.path(), "short.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n");
    fails(tmp.path(), &["scan", "--terrain", &format!("dem:{short}")], &["short.asc"]);
}

/// Issue 11's degeneracy check as a user sees it: on `flat` terrain every
/// estimate is flagged degenerate, on `ridges` the weak axis is named (along
/// the ridges, -60 degrees from +x); on the thesis terrain neither.
#[test]
fn estimate_flags_flat_and_ridges_degenerate_and_names_the_weak_axis() {
    let tmp = tempfile::tempdir().unwrap();
    let estimate = |estimator: &str, terrain: &str| {
        let args = [
            "estimate",
            "--estimator",
            estimator,
            "--terrain",
            terrain,
            "--offset",
            "3,-2",
            "--sigma",
            "6",
            "--ranging",
        ];
        let json = ok(tmp.path(), &[&args[..], &["exact-bilinear", "--format", "json"]].concat());
        serde_json::from_str::<serde_json::Value>(&json).unwrap()
    };
    for estimator in ["exhaustive", "nelder-mead", "point-mass", "branch-and-bound"] {
        let flat = estimate(estimator, "flat");
        assert_eq!(flat["degenerate"], true, "{estimator} on flat: {flat}");
        let ridges = estimate(estimator, "ridges");
        assert_eq!(ridges["degenerate"], true, "{estimator} on ridges: {ridges}");
        let axis = ridges["weak_axis_deg"].as_f64().unwrap_or_else(|| panic!("{estimator}: {ridges}"));
        assert!((axis + 60.0).abs() < 5.0, "{estimator} on ridges: weak axis {axis} deg");
        let thesis = estimate(estimator, "thesis");
        assert_eq!((&thesis["degenerate"], &thesis["weak_axis_deg"]), (&false.into(), &serde_json::Value::Null));
    }
    let text = ok(
        tmp.path(),
        &[
            "estimate",
            "--estimator",
            "exhaustive",
            "--terrain",
            "ridges",
            "--offset",
            "3,-2",
            "--sigma",
            "6",
            "--format",
            "text",
        ],
    );
    assert!(text.contains("degenerate: true (weak axis -60."), "{text}");
}

#[test]
fn estimate_locks_in_from_the_readme_example() {
    let tmp = tempfile::tempdir().unwrap();
    let json = ok(
        tmp.path(),
        &[
            "estimate",
            "--estimator",
            "thesis-grid",
            "--offset",
            "18,-17",
            "--sigma",
            "12",
            "--pose",
            "150,-303.125,-120",
            "--noise",
            "none",
            "--format",
            "json",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["locked_in"], true, "{json}");
    for key in [
        "estimator",
        "params",
        "true_position",
        "ins_position",
        "estimate",
        "error_in",
        "error_norm_in",
        "tolerance_in",
        "evaluations",
        "iterations",
        "status",
        "trajectory",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    assert_eq!(v["error_norm_in"], 0.0);
    ok(
        tmp.path(),
        &[
            "estimate",
            "--estimator",
            "nelder-mead:max_iters=50",
            "--offset",
            "5,-4",
            "--sigma",
            "12",
            "--criterion",
            "height",
            "--scans",
            "2",
            "--plot",
            "phi.png",
        ],
    );
    assert!(tmp.path().join("phi.png").is_file());
    fails(
        tmp.path(),
        &["estimate", "--estimator", "thesis-grd", "--offset", "1,1", "--sigma", "12"],
        &["thesis-grd", "did you mean `thesis-grid`", "nelder-mead"],
    );
    fails(tmp.path(), &["estimate", "--estimator", "grid:levels=0", "--offset", "1,1", "--sigma", "12"], &["levels"]);
    fails(tmp.path(), &["estimate", "--estimator", "grid:speed=3", "--offset", "1,1", "--sigma", "12"], &["speed"]);
    fails(tmp.path(), &["estimate", "--estimator", "grid", "--offset", "1,1", "--sigma", "-12"], &["--sigma"]);
}

#[test]
fn map_writes_every_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("map8");
    let text = ok(tmp.path(), &["map", "--scans", "8", "--pose", "150,-303.125,-120", "--out", out.to_str().unwrap()]);
    assert!(text.contains("beam61") && text.contains("raw altitude error"), "{text}");
    for f in [
        "cells.csv",
        "summary.json",
        "cells.png",
        "cells.svg",
        "map_error.png",
        "map_error.svg",
        "map_std.png",
        "map.csv",
        "report.md",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let cells = std::fs::read_to_string(out.join("cells.csv")).unwrap();
    assert!(cells.starts_with("scan,cell,row,col,filtered_altitude_in,variance_in2,true_altitude_in,raw_altitude_in\n"));
    assert_eq!(cells.lines().count(), 1 + 8 * 3);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["tracked"].as_array().unwrap().len(), 3);
    assert!(summary["raw_altitude_error"]["std_in"].as_f64().unwrap() > 0.5);
    assert!(summary["map_error"]["rms_in"].as_f64().unwrap().is_finite());
    let bad = tmp.path().join("bad");
    fails(
        tmp.path(),
        &["map", "--scans", "4", "--variance", "kalman", "--out", bad.to_str().unwrap()],
        &["kalman", "listing"],
    );
    fails(tmp.path(), &["map", "--scans", "4", "--cells", "beam:9999", "--out", bad.to_str().unwrap()], &["9999"]);
    assert!(!bad.exists());
}

#[test]
fn list_names_every_estimator() {
    let tmp = tempfile::tempdir().unwrap();
    let text = ok(tmp.path(), &["list", "estimators"]);
    for name in [
        "thesis-grid",
        "listing-grid",
        "grid",
        "expanding-grid",
        "thesis-newton",
        "newton",
        "exhaustive",
        "nelder-mead",
        "lbfgs",
        "gauss-newton",
        "particle-swarm",
        "simulated-annealing",
    ] {
        assert!(text.contains(name), "{name} not listed");
    }
    for what in ["terrains", "patterns", "experiments"] {
        ok(tmp.path(), &["list", what]);
    }
    let out = run(tmp.path(), &["list", "colours"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_long_estimate_says_it_is_still_working() {
    use std::io::BufRead;
    let tmp = tempfile::tempdir().unwrap();
    // Issue 19: this ran past a minute with no sign of life.
    let args = [
        "estimate",
        "--estimator",
        "point-mass",
        "--offset",
        "6,0",
        "--sigma",
        "12",
        "--pattern",
        "erim",
        "--scans",
        "100",
    ];
    let mut child = driftlock_e2e::command(tmp.path(), &args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    // The first sign of life comes after ten seconds; a minute without one is a failure.
    let line = rx.recv_timeout(std::time::Duration::from_secs(60));
    let _ = child.kill();
    let _ = child.wait();
    let line = line.expect("no progress line within a minute");
    assert!(line.contains("point-mass") && line.contains("still working"), "{line}");
}

#[test]
fn every_command_s_help_has_an_example() {
    let tmp = tempfile::tempdir().unwrap();
    for cmd in ["terrain", "scan", "estimate", "map", "run", "list", "plot", "merge", "slurm", "compare"] {
        let help = ok(tmp.path(), &[cmd, "--help"]);
        assert!(
            help.contains("Example") && help.contains(&format!("driftlock {cmd}")),
            "{cmd} --help has no example:\n{help}"
        );
    }
}

#[test]
fn a_reader_that_closes_the_pipe_ends_the_output_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = driftlock_e2e::binary();
    for cmd in ["scan --noise none", "list estimators", "terrain --terrain fbm:rows=512,cols=512 --format csv"] {
        let out = std::process::Command::new("bash")
            .current_dir(tmp.path())
            .args(["-c", &format!("set -o pipefail; '{}' {cmd} | head -c 1 >/dev/null", bin.display())])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "`{cmd} | head` exited {:?}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stderr.is_empty(), "`{cmd} | head` wrote to stderr: {}", String::from_utf8_lossy(&out.stderr));
    }
}

#[test]
fn messages_say_a_whole_number_not_rust_type_names() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write(
        tmp.path(),
        "t.toml",
        "kind = \"lock-in\"\nname = \"t\"\nsigmas_in = [6]\noffsets_in = [0]\ntrials = 1.5\n",
    );
    let line = fails(tmp.path(), &["run", &file, "--out", "o"], &["trials", "a whole number"]);
    assert!(!line.contains("usize"), "{line}");
    let line = fails(tmp.path(), &["map", "--scans", "x", "--out", "o"], &["--scans", "not a whole number"]);
    assert!(!line.contains("digit"), "{line}");
}
