//! `kind = "walk"`: correction while walking. Rows identical for 1 and 2
//! threads and for shards merged; zero drift with a stored map gives the
//! true path; bad walks are refused with one line.

use driftlock_e2e::{csv_without, fails, ok, write};
use std::path::{Path, PathBuf};

/// A small walk: 3 runs of 24 frames along a line over a 256 x 256 fBm,
/// a drifting INS, two estimators after the baseline.
const SMALL_WALK: &str = r#"
kind = "walk"
name = "small-walk"
description = "End-to-end test walk."
seed = 5
terrain = "fbm:rows=256,cols=256"
trajectory = { kind = "line", start_in = [300.0, -700.0], heading_deg = 20.0, length_in = 400.0 }
frames = 24
estimators = ["thesis-grid", "particle-swarm"]
runs = 3

[ins]
initial_offset_in = [3.0, -2.0]
random_walk_in_per_sqrt_s = 0.5
velocity_bias_in_s = [0.2, 0.1]
heading_error_deg = 1.0
heading_drift_deg_per_h = 30.0
"#;

fn run_walk(dir: &Path, text: &str, out: &str, extra: &[&str]) -> PathBuf {
    let file = write(dir, "walk.toml", text);
    let mut args = vec!["run", file.as_str(), "--out", out];
    args.extend_from_slice(extra);
    ok(dir, &args);
    dir.join(out).join("small-walk")
}

/// Both tables of a walk directory without their timing column.
fn tables(dir: &Path) -> (String, String) {
    (csv_without(&dir.join("walks.csv"), &["wall_ms"]), csv_without(&dir.join("frames.csv"), &["wall_ms"]))
}

#[test]
fn one_and_two_threads_give_identical_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let a = run_walk(tmp.path(), SMALL_WALK, "t1", &["--threads", "1"]);
    let b = run_walk(tmp.path(), SMALL_WALK, "t2", &["--threads", "2"]);
    let (wa, fa) = tables(&a);
    assert_eq!(wa.lines().count(), 1 + 3 * 3, "3 runs x (baseline + 2 estimators)");
    assert_eq!(fa.lines().count(), 1 + 3 * 3 * 24, "and 24 frames each");
    assert_eq!((wa, fa), tables(&b));
    for f in [
        "summary.csv",
        "report.md",
        "plots/error_vs_time.png",
        "plots/error_vs_time.svg",
        "plots/trajectory_thesis-grid.png",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    assert_eq!(std::fs::read(a.join("summary.csv")).unwrap(), std::fs::read(b.join("summary.csv")).unwrap());
    assert!(!a.join("plots/map_error_vs_time.png").exists(), "a stored map has no map error figure");
    // Covariance and NEES: empty for the baseline; thesis-grid's NEES is its error under its covariance.
    let mut reader = csv::Reader::from_path(a.join("frames.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (est, nees) = (col("estimator"), col("nees"));
    let cols = ["est_x_in", "true_x_in", "est_y_in", "true_y_in", "cov_xx_in2", "cov_xy_in2", "cov_yy_in2"].map(col);
    let mut with_nees = 0;
    for r in reader.records() {
        let r = r.unwrap();
        if &r[est] == "none" {
            assert!(r[nees].is_empty() && r[cols[4]].is_empty(), "the baseline has no covariance: {r:?}");
        } else if &r[est] == "thesis-grid" && !r[nees].is_empty() {
            let v = cols.map(|c| r[c].parse::<f64>().unwrap());
            let (ex, ey, a, b, c) = (v[0] - v[1], v[2] - v[3], v[4], v[5], v[6]);
            let expected = (c * ex * ex - 2.0 * b * ex * ey + a * ey * ey) / (a * c - b * b);
            let got: f64 = r[nees].parse().unwrap();
            assert!((got - expected).abs() <= 1e-6 * expected.abs().max(1.0), "{got} vs {expected}: {r:?}");
            with_nees += 1;
        }
    }
    assert!(with_nees > 0, "thesis-grid gave no covariance");
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("mean NEES [95% band]") && report.contains("| thesis-grid | "), "{report}");
    // The runs differ from each other (their seeds do).
    let frames = csv_without(&a.join("frames.csv"), &["wall_ms", "run"]);
    let rows: Vec<&str> = frames.lines().skip(1).collect();
    assert_ne!(rows[24 * 3 + 23], rows[23], "run 1's last baseline frame equals run 0's");
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = run_walk(tmp.path(), SMALL_WALK, "whole", &[]);
    let s1 = run_walk(tmp.path(), SMALL_WALK, "s1", &["--shard", "1/2"]);
    let s2 = run_walk(tmp.path(), SMALL_WALK, "s2", &["--shard", "2/2"]);
    assert!(tables(&s1).1.lines().count() < tables(&whole).1.lines().count());
    let merged = tmp.path().join("merged");
    ok(tmp.path(), &["merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_eq!(tables(&merged), tables(&whole));
    assert_eq!(std::fs::read(merged.join("summary.csv")).unwrap(), std::fs::read(whole.join("summary.csv")).unwrap());
}

#[test]
fn zero_drift_with_a_stored_map_gives_the_true_path() {
    let tmp = tempfile::tempdir().unwrap();
    // No [ins] table (no drift), noise-free ranges, the terrain as the stored map.
    let text = SMALL_WALK
        .split("[ins]")
        .next()
        .unwrap()
        .replace("runs = 3", "runs = 1")
        .replace("estimators = [\"thesis-grid\", \"particle-swarm\"]", "estimators = [\"thesis-grid\"]")
        + "\n[world]\nnoise = \"none\"\n";
    let dir = run_walk(tmp.path(), &text, "zero", &[]);
    let mut reader = csv::Reader::from_path(dir.join("frames.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (tx, ty, ex, ey, ix, iy) =
        (col("true_x_in"), col("true_y_in"), col("est_x_in"), col("est_y_in"), col("ins_x_in"), col("ins_y_in"));
    let mut n = 0;
    for r in reader.records() {
        let r = r.unwrap();
        let v = |i: usize| r[i].parse::<f64>().unwrap();
        assert!((v(ex) - v(tx)).abs() < 1e-6 && (v(ey) - v(ty)).abs() < 1e-6, "corrected off the true path: {r:?}");
        assert!((v(ix) - v(tx)).abs() < 1e-6 && (v(iy) - v(ty)).abs() < 1e-6, "INS off the true path: {r:?}");
        n += 1;
    }
    assert_eq!(n, 2 * 24, "baseline and thesis-grid, 24 frames");
}

#[test]
fn a_walk_building_its_map_reports_the_map_error_for_each_corrector() {
    let tmp = tempfile::tempdir().unwrap();
    let text = SMALL_WALK.replace("runs = 3", "runs = 2\nmap = \"built\"");
    let a = run_walk(tmp.path(), &text, "b1", &["--threads", "1"]);
    let b = run_walk(tmp.path(), &text, "b2", &["--threads", "2"]);
    assert_eq!(tables(&a), tables(&b));
    let mut reader = csv::Reader::from_path(a.join("walks.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (est, rms, cells) = (col("estimator"), col("map_rms_error_in"), col("map_cells"));
    let mut built = 0;
    for r in reader.records() {
        let r = r.unwrap();
        if &r[est] == "none" {
            assert!(r[rms].is_empty() && r[cells].is_empty(), "the baseline builds no map: {r:?}");
        } else {
            let (e, n): (f64, usize) = (r[rms].parse().unwrap(), r[cells].parse().unwrap());
            assert!(n > 100 && e.is_finite() && e >= 0.0, "{r:?}");
            built += 1;
        }
    }
    assert_eq!(built, 2 * 2, "2 runs x 2 correctors");
    // While walking: the error of the window each frame was matched against, from frame 1 on, for the correctors only.
    let mut reader = csv::Reader::from_path(a.join("frames.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (est, frame, cells, rms) =
        (col("estimator"), col("frame"), col("window_map_cells"), col("window_map_rms_error_in"));
    for r in reader.records() {
        let r = r.unwrap();
        if &r[est] == "none" || &r[frame] == "0" {
            assert!(r[cells].is_empty() && r[rms].is_empty(), "nothing matched against a built map: {r:?}");
        } else {
            let (n, e): (usize, f64) = (r[cells].parse().unwrap(), r[rms].parse().unwrap());
            assert!(n > 0 && e.is_finite() && e >= 0.0, "{r:?}");
        }
    }
    assert!(a.join("plots/map_error_vs_time.png").is_file() && a.join("plots/map_error_vs_time.svg").is_file());
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("built while walking") && report.contains("map RMS error (in)"), "{report}");
}

#[test]
fn a_walk_follows_waypoints_read_from_a_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = write(tmp.path(), "path.csv", "x_in,y_in\n300,-700\n360,-700\n360,-760\n");
    let line = "trajectory = { kind = \"line\", start_in = [300.0, -700.0], heading_deg = 20.0, length_in = 400.0 }";
    let text = SMALL_WALK
        .replace(line, &format!("trajectory = {{ kind = \"csv\", path = {csv:?} }}"))
        .replace("frames = 24", "frames = 20")
        .replace("runs = 3", "runs = 1");
    let dir = run_walk(tmp.path(), &text, "csv", &[]);
    let mut reader = csv::Reader::from_path(dir.join("frames.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (k, x, y) = (col("frame"), col("true_x_in"), col("true_y_in"));
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).take(20).collect();
    let at =
        |frame: usize, c: usize| rows.iter().find(|r| r[k] == *frame.to_string()).unwrap()[c].parse::<f64>().unwrap();
    // 6 in per frame: frame 10 at the corner (360, -700), frame 15 half way down the second leg.
    assert_eq!((at(10, x), at(10, y)), (360.0, -700.0));
    assert_eq!((at(15, x), at(15, y)), (360.0, -730.0));
    let bad = text.replace(&format!("path = {csv:?}"), &format!("path = {csv:?}, speed = 3"));
    let f = write(tmp.path(), "bad.toml", &bad);
    fails(tmp.path(), &["run", &f, "--out", "o"], &["bad.toml", "trajectory.speed", "kind, path"]);
}

#[test]
fn bad_walks_are_refused_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let off = SMALL_WALK.replace("length_in = 400.0", "length_in = 4000.0").replace("frames = 24", "frames = 600");
    let f = write(d, "off.toml", &off);
    fails(d, &["run", &f, "--out", "o"], &["off.toml", "leaves the terrain at frame", "rows/cols"]);
    let long = SMALL_WALK.replace("frames = 24", "frames = 100");
    let f = write(d, "long.toml", &long);
    fails(d, &["run", &f, "--out", "o"], &["long.toml", "the path is only 400 in long"]);
    let bad = SMALL_WALK.replace("random_walk_in_per_sqrt_s = 0.5", "random_walk_in_per_sqrt_s = -1");
    let f = write(d, "bad.toml", &bad);
    fails(d, &["run", &f, "--out", "o"], &["bad.toml", "ins.random_walk_in_per_sqrt_s", "-1"]);
    let kind = SMALL_WALK.replace("kind = \"line\"", "kind = \"spiral\"");
    let f = write(d, "kind.toml", &kind);
    fails(d, &["run", &f, "--out", "o"], &["kind.toml", "trajectory", "spiral"]);
    let map = SMALL_WALK.replace("runs = 3", "runs = 3\nmap = \"guessed\"");
    let f = write(d, "map.toml", &map);
    fails(d, &["run", &f, "--out", "o"], &["map.toml", "map", "guessed"]);
    let attitude = SMALL_WALK.replace("runs = 3", "runs = 3\nattitude = \"tilted\"");
    let f = write(d, "attitude.toml", &attitude);
    fails(d, &["run", &f, "--out", "o"], &["attitude.toml", "attitude", "tilted"]);
    for (name, extra, expect) in [
        ("weighting.toml", "built_weighting = \"variance\"", "applies only with `map` = \"built\""),
        ("minobs.toml", "min_observations = 2", "applies only with `map` = \"built\""),
        ("zero.toml", "map = \"built\"\nmin_observations = 0", "must be in 1..="),
        (
            "range.toml",
            "map = \"built\"\nbuilt_weighting = \"variance\"\ncriterion = \"range\"",
            "needs `criterion` = \"height\"",
        ),
        ("unknown.toml", "map = \"built\"\nbuilt_weighting = \"kalman\"", "kalman"),
    ] {
        let f = write(d, name, &SMALL_WALK.replace("runs = 3", &format!("runs = 3\n{extra}")));
        fails(d, &["run", &f, "--out", "o"], &[name, expect]);
    }
    let dwell = SMALL_WALK.replace("runs = 3", "runs = 3\nframe_time_s = 2.0");
    let f = write(d, "dwell.toml", &dwell);
    fails(d, &["run", &f, "--out", "o"], &["dwell.toml", "frame_time_s", "stop-and-scan"]);
    let dwell = SMALL_WALK.replace("runs = 3", "runs = 3\nmode = \"stop-and-scan\"\nframe_time_s = -2.0");
    let f = write(d, "dwell.toml", &dwell);
    fails(d, &["run", &f, "--out", "o"], &["dwell.toml", "frame_time_s", "-2"]);
    assert!(!d.join("o").exists(), "nothing is written for a bad file");
}

#[test]
fn stopping_to_scan_takes_the_same_places_later_and_the_ins_drifts_meanwhile() {
    let tmp = tempfile::tempdir().unwrap();
    let go = run_walk(tmp.path(), &SMALL_WALK.replace("runs = 3", "runs = 1"), "go", &[]);
    let text = SMALL_WALK.replace("runs = 3", "runs = 1\nmode = \"stop-and-scan\"\nframe_time_s = 1.5");
    let stop = run_walk(tmp.path(), &text, "stop", &[]);
    assert_eq!(column(&go, "none", "true_x_in"), column(&stop, "none", "true_x_in"));
    let times = column(&stop, "none", "time_s");
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 * 2.0).abs() < 1e-9, "frame {k} at {t} s, not {} s", k * 2);
    }
    // The INS only: the same draws over four times the time, so the bias (0.2, 0.1) in/s adds four times as much.
    let err = |d: &Path| *column(d, "none", "error_in").last().unwrap();
    assert!(err(&stop) > 2.0 * err(&go), "stop-and-scan {} in, continuous {} in", err(&stop), err(&go));
    let report = std::fs::read_to_string(stop.join("report.md")).unwrap();
    assert!(report.contains("stopping 1.5 s at each frame to scan (stop-and-scan)"), "{report}");
}

/// A frames.csv column by frame for one estimator.
fn column(dir: &Path, estimator: &str, name: &str) -> Vec<f64> {
    let mut reader = csv::Reader::from_path(dir.join("frames.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |n: &str| headers.iter().position(|h| h == n).unwrap();
    let (e, c) = (col("estimator"), col(name));
    reader
        .records()
        .map(|r| r.unwrap())
        .filter(|r| &r[e] == estimator && &r[col("run")] == "0")
        .map(|r| r[c].parse::<f64>().unwrap())
        .collect()
}

#[test]
fn a_slope_attitude_follows_the_terrain_and_a_fixed_one_stays_level() {
    let tmp = tempfile::tempdir().unwrap();
    let fixed = run_walk(tmp.path(), &SMALL_WALK.replace("runs = 3", "runs = 1"), "fixed", &[]);
    let text = SMALL_WALK.replace("runs = 3", "runs = 1\nattitude = \"slope\"");
    let slope = run_walk(tmp.path(), &text, "slope", &[]);
    let (el, roll) = (column(&slope, "none", "true_elevation_deg"), column(&slope, "none", "true_roll_deg"));
    assert_eq!(el.len(), 24);
    assert!(column(&fixed, "none", "true_elevation_deg").iter().all(|v| *v == 0.0));
    assert!(column(&fixed, "none", "true_roll_deg").iter().all(|v| *v == 0.0));
    // On fBm the body pitches and rolls, differently from frame to frame, by a few degrees.
    assert!(el.iter().any(|v| *v != el[0]) && roll.iter().any(|v| *v != roll[0]), "{el:?} {roll:?}");
    assert!(el.iter().chain(&roll).all(|v| v.abs() < 60.0), "{el:?} {roll:?}");
    assert!(column(&slope, "none", "true_heading_deg").iter().all(|h| (h - 20.0).abs() < 1e-9));
    let report = std::fs::read_to_string(slope.join("report.md")).unwrap();
    assert!(report.contains("slope (pitch and roll from the terrain under the vehicle)"), "{report}");
}

#[test]
fn a_variance_weighted_built_map_walk_runs_the_same_on_1_and_2_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let text = SMALL_WALK.replace(
        "runs = 3",
        "runs = 2\nmap = \"built\"\ncriterion = \"height\"\nmin_observations = 2\nbuilt_weighting = \"variance\"",
    );
    let a = run_walk(tmp.path(), &text, "w1", &["--threads", "1"]);
    let b = run_walk(tmp.path(), &text, "w2", &["--threads", "2"]);
    assert_eq!(tables(&a), tables(&b));
    let unweighted =
        run_walk(tmp.path(), &text.replace("built_weighting = \"variance\"", "built_weighting = \"none\""), "n", &[]);
    assert_eq!(column(&a, "none", "error_in"), column(&unweighted, "none", "error_in"), "the same trials");
    assert_ne!(
        column(&a, "thesis-grid", "est_x_in"),
        column(&unweighted, "thesis-grid", "est_x_in"),
        "the weighting matters"
    );
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(
        report.contains(
            "cells observed at least 2 time(s), residuals weighted by the inverse of the cells' filtered variance"
        ),
        "{report}"
    );
}

/// One row of a `summary.csv`: column -> field.
type Fields = std::collections::BTreeMap<String, String>;

/// `summary.csv` of a walk: its header and `(estimator, fields)` per row, in file order.
fn summary_fields(path: &Path) -> (Vec<String>, Vec<(String, Fields)>) {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let headers: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let fields: Fields = headers.iter().cloned().zip(r.iter().map(String::from)).collect();
            (fields["estimator"].clone(), fields)
        })
        .collect();
    (headers, rows)
}

/// One summary field as the walk report prints it (`-` or an empty cell for an empty field).
fn printed(fields: &Fields, column: &str) -> String {
    let raw = &fields[column];
    let v = || raw.parse::<f64>().unwrap_or_else(|e| panic!("{column} = {raw:?}: {e}"));
    match column {
        _ if raw.is_empty() && column == "median_first_lock_s" => "-".to_string(),
        _ if raw.is_empty() => String::new(),
        "runs" => raw.clone(),
        "divergence_rate" | "locked_fraction" => format!("{:.0}%", 100.0 * v()),
        "median_first_lock_s" => format!("{:.1}", v()),
        "evaluations_per_frame" => format!("{:.0}", v()),
        _ => format!("{:.2}", v()),
    }
}

/// A markdown table row of these cells (an empty cell as `| |`).
fn md_row(cells: &[String]) -> String {
    cells.iter().map(|c| if c.is_empty() { "| ".to_string() } else { format!("| {c} ") }).collect::<String>() + "|"
}

/// The walking tables of `docs/walking.md` and the figures its text quotes are the
/// walks' summaries as committed to `results/gallery/` (copied from
/// `results/walk/` after `driftlock run experiments/walk/*.toml`), and
/// those summaries are in the format a walk writes today.
#[test]
fn the_docs_walking_tables_are_the_gallery_summaries() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    // Whitespace collapsed: a quoted figure may wrap over lines.
    let page =
        std::fs::read_to_string(root.join("docs/walking.md")).unwrap().split_whitespace().collect::<Vec<_>>().join(" ");
    let gallery = |name: &str| summary_fields(&root.join(format!("results/gallery/{name}_summary.csv")));
    // The format a walk writes now.
    let tmp = tempfile::tempdir().unwrap();
    let text = SMALL_WALK.replace("runs = 3", "runs = 1").replace("frames = 24", "frames = 4");
    let (header_now, _) = summary_fields(&run_walk(tmp.path(), &text, "now", &[]).join("summary.csv"));
    let mut missing = Vec::new();
    let mut check = |row: String| {
        if !page.contains(&row) {
            missing.push(row);
        }
    };
    // The stored-map table of walk-fbm: every column but the wall time per frame.
    let columns = [
        "runs",
        "median_final_error_in",
        "median_max_error_in",
        "divergence_rate",
        "locked_fraction",
        "median_first_lock_s",
        "p95_error_early_in",
        "p95_error_late_in",
        "evaluations_per_frame",
    ];
    let mut seen = 0;
    for name in [
        "walk-fbm",
        "walk-dem",
        "walk-fbm-built",
        "walk-dem-built",
        "walk-fbm-built-height",
        "walk-fbm-built-weighted",
        "walk-dem-built-height",
        "walk-dem-built-weighted",
    ] {
        let (header, rows) = gallery(name);
        assert_eq!(header, header_now, "results/gallery/{name}_summary.csv is not in the current format");
        assert_eq!(rows.len(), 4, "{name}: the baseline and three correctors");
        let terrain = if name.starts_with("walk-fbm") { "fbm" } else { "DEM" };
        for (estimator, f) in &rows {
            let p = |c: &str| printed(f, c);
            match name {
                "walk-fbm" => {
                    let mut cells = vec![estimator.clone()];
                    cells.extend(columns.iter().map(|c| p(c)));
                    let row = md_row(&cells);
                    // The wall time per frame (the last cell) is not a result.
                    check(row.trim_end_matches('|').to_string());
                }
                "walk-dem" if estimator == "none" => {
                    let early = format!("{:.1}", f["p95_error_early_in"].parse::<f64>().unwrap());
                    let late = format!("{:.1}", f["p95_error_late_in"].parse::<f64>().unwrap());
                    check(format!("INS only {early} to {late} in"));
                }
                "walk-dem" => check(format!("{estimator} {} to {}", p("p95_error_early_in"), p("p95_error_late_in"))),
                "walk-fbm-built" | "walk-dem-built" => check(md_row(&[
                    format!("{terrain}, built"),
                    estimator.clone(),
                    p("median_final_error_in"),
                    p("p95_error_early_in"),
                    p("p95_error_late_in"),
                    p("locked_fraction"),
                    p("divergence_rate"),
                    p("median_map_rms_error_in"),
                    p("median_map_mean_error_in"),
                ])),
                _ if estimator == "none" => {
                    if name.ends_with("-height") {
                        check(format!(
                            "{terrain} {}, {}, {} in",
                            p("median_final_error_in"),
                            p("p95_error_early_in"),
                            p("p95_error_late_in")
                        ));
                    }
                }
                _ => check(md_row(&[
                    terrain.to_string(),
                    if name.ends_with("-weighted") { "variance" } else { "none" }.to_string(),
                    estimator.clone(),
                    p("median_final_error_in"),
                    p("p95_error_early_in"),
                    p("p95_error_late_in"),
                    p("locked_fraction"),
                    p("divergence_rate"),
                    p("median_map_rms_error_in"),
                ])),
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 8 * 4);
    assert!(missing.is_empty(), "docs/walking.md does not quote these gallery figures:\n{}", missing.join("\n"));
}
