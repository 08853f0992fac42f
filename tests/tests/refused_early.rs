//! Issue 19's reproducers of inputs that must be refused before any work or
//! output, each with the one-line error and exit 2 (or, for a failure while
//! running, exit 1): unbounded reads, plans beyond the limits, a walk off
//! the map, lenient values, and one exit-code rule for every command.

use driftlock_e2e::{command, fails, write, SMALL};
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

/// A small walk (the third kind).
const WALK: &str = "kind = \"walk\"\nname = \"w\"\nterrain = \"fbm:rows=64,cols=64\"\ntrajectory = { kind = \"line\", start_in = [100.0, -200.0], heading_deg = 10.0, length_in = 60.0 }\nframes = 3\nestimators = [\"none\", \"thesis-grid\"]\nruns = 1\n";

/// Runs with a cap of two minutes (a hang, not a timing) and returns the output.
fn bounded(d: &Path, args: &[&str]) -> std::process::Output {
    let child = command(d, args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    driftlock_e2e::output_within(child, Duration::from_secs(120))
}

/// `fails`, under a cap (an unbounded read would hang it).
fn refused(d: &Path, args: &[&str], needles: &[&str]) {
    let out = bounded(d, args);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "driftlock {args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    for n in needles {
        assert!(e.contains(n), "driftlock {args:?}: `{n}` not in {e}");
    }
}

fn nothing_but(d: &Path, keep: &[&str]) {
    let mut left: Vec<String> =
        std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    let mut keep: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
    keep.sort();
    assert_eq!(left, keep, "something was written");
}

#[test]
fn dev_zero_and_oversized_inputs_are_refused_without_reading_them_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    refused(d, &["terrain", "--terrain", "dem:/dev/zero"], &["/dev/zero"]);
    refused(d, &["run", "/dev/zero"], &["/dev/zero", "limit"]);
    let walk = WALK.replace(
        "kind = \"line\", start_in = [100.0, -200.0], heading_deg = 10.0, length_in = 60.0",
        "kind = \"csv\", path = \"/dev/zero\"",
    );
    let file = write(d, "w.toml", &walk);
    refused(d, &["run", &file, "--out", "o"], &["/dev/zero"]);
    // A valid 3 x 2 header on a 2 GB sparse file: refused from its size.
    let dem = d.join("big.asc");
    std::fs::write(&dem, "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n").unwrap();
    std::fs::OpenOptions::new().write(true).open(&dem).unwrap().set_len(2 << 30).unwrap();
    refused(d, &["terrain", "--terrain", &format!("dem:{}", dem.display())], &["big.asc", "3 x 2"]);
    std::fs::remove_file(&dem).unwrap();
    nothing_but(d, &["w.toml"]);
}

#[test]
fn the_cost_of_preparing_poses_counts_in_the_plans_limits() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let erim = SMALL.replace(
        "poses = { sample = 2, seed = 3 }",
        "poses = { sample = 100000, seed = 3 }\nworld = { pattern = \"erim\" }",
    );
    let file = write(d, "erim.toml", &erim);
    refused(d, &["run", &file, "--out", "o"], &["poses", "beams", "limit"]);
    let many = SMALL.replace("poses = { sample = 2, seed = 3 }", "poses = { sample = 100000, seed = 3 }");
    let file = write(d, "many.toml", &many);
    refused(d, &["run", &file, "--out", "o"], &["poses", "cells", "limit"]);
    nothing_but(d, &["erim.toml", "many.toml"]);
}

#[test]
fn a_mapping_walk_that_leaves_the_map_is_refused_before_any_output() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = "kind = \"mapping\"\nname = \"m\"\nscans = 3\nstep_in = [1e6, 0]\ncorrection = { estimator = \"thesis-grid\", sigma_in = 12 }\n";
    let file = write(d, "m.toml", text);
    refused(d, &["run", &file, "--out", "o"], &["step_in", "off the map"]);
    nothing_but(d, &["m.toml"]);
}

#[test]
fn lenient_values_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let dem = write(d, "t.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n");
    refused(d, &["terrain", "--terrain", &format!("dem:{dem},cell_in=1e300")], &["cell_in"]);
    let tiny_sigma = write(d, "s.toml", &SMALL.replace("sigmas_in = [6, 12]", "sigmas_in = [1e-320]"));
    refused(d, &["run", &tiny_sigma, "--out", "o"], &["sigmas_in", "1e-6"]);
    let empty = write(d, "e.toml", &SMALL.replace("\"thesis-grid\", \"nelder-mead\"", "\"thesis-grid:\""));
    refused(d, &["run", &empty, "--out", "o"], &["thesis-grid:", "nothing after"]);
    let walk = write(d, "w.toml", &WALK.replace("[\"none\", \"thesis-grid\"]", "[\"none\", \"none\"]"));
    refused(d, &["run", &walk, "--out", "o"], &["none", "twice"]);
    refused(d, &["map", "--scans", "2", "--out", "m", "--cells", ""], &["--cells"]);
    nothing_but(d, &["t.asc", "s.toml", "e.toml", "w.toml"]);
}

#[test]
fn bad_input_exits_2_and_a_failure_while_running_exits_1_for_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let file = write(d, "small.toml", SMALL);
    write(d, "plain-file", "x\n");
    fails(d, &["run", &file, "--out", "plain-file"], &["plain-file"]);
    fails(d, &["merge", "nowhere", "--out", "plain-file"], &[]);
    fails(d, &["slurm", &file, "--tasks", "2", "--out", "plain-file"], &["plain-file"]);
    fails(d, &["map", "--scans", "2", "--out", "plain-file"], &["plain-file"]);
    // Writing a figure where nothing can be written: a failure while running.
    let out = bounded(d, &["terrain", "--plot", "/proc/driftlock-cannot-write-here.png"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}
