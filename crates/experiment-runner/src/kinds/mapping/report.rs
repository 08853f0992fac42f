//! `report.md` of a walker directory: the first run's tracked cells, raw
//! scatter and map error from `summary.json`, its pictures, and, for an
//! experiment of several runs (or with checks), the checks and the
//! statistics over runs from `runs.csv`.

use super::files::{RunRow, WalkerSummary};
use super::plots::draw_walker_plots;
use super::spec::ExpectedSpec;
use crate::sinks::stats::mean_t;
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

/// A one-line description of the walker for titles.
pub fn subtitle(s: &WalkerSummary) -> String {
    let corr = s.correction.as_ref().map(|c| format!(", pose corrected by {}", c.estimator)).unwrap_or_default();
    format!(
        "{} scans, {} terrain, {} ranging, {} noise, {} variance{corr}",
        s.scans, s.terrain, s.ranging, s.noise, s.variance
    )
}

fn f3(v: Option<f64>) -> String {
    v.filter(|x| !x.is_nan()).map_or("–".into(), |x| format!("{x:.3}"))
}

/// The walker's report from its summary and figures, with the `expected`
/// figures beside its own when given.
pub fn walker_report(
    title: &str,
    description: &str,
    s: &WalkerSummary,
    figures: &[(PathBuf, String)],
    expected: Option<&ExpectedSpec>,
) -> String {
    let mut out = format!("# {title}\n\n{description}\n\n{}.\n\n", subtitle(s));
    out += "| tracked cell | elevation (deg) | true altitude (in) | filtered (in) | final error (in) | filter sd (in) | measurements | raw error sd (in) |";
    if let Some(e) = expected {
        let _ = write!(out, " {} final error (in) |", e.source);
    }
    out += "\n|---|---:|---:|---:|---:|---:|---:|---:|";
    if expected.is_some() {
        out += "---:|";
    }
    out += "\n";
    for t in &s.tracked {
        let theirs = expected.map(|e| {
            let cell = elevation_map::TrackedCell::parse(&t.cell).ok();
            e.final_error_in.iter().find(|(c, _)| Some(*c) == cell).map_or("–".into(), |(_, v)| format!("{v}"))
        });
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |{}",
            t.cell,
            t.elevation_deg.filter(|x| !x.is_nan()).map_or("–".into(), |x| format!("{x:.1}")),
            f3(Some(t.true_altitude_in)),
            f3(t.final_altitude_in),
            f3(t.final_error_in),
            t.final_variance_in2.filter(|x| !x.is_nan()).map_or("–".into(), |v| format!("{:.3}", v.sqrt())),
            t.count,
            f3(Some(t.raw_error.std_in)),
            theirs.map_or(String::new(), |v| format!(" {v} |")),
        );
    }
    let raw = &s.raw_altitude_error;
    let m = &s.map_error;
    let theirs = expected.and_then(|e| e.raw_sd_in.map(|r| format!(" ({}: {r} in)", e.source))).unwrap_or_default();
    let _ = writeln!(
        out,
        "\nRaw altitude error over all beams and scans: standard deviation {} in{theirs}, mean {} in, {} measurements.\n",
        f3(Some(raw.std_in)),
        f3(Some(raw.mean_in)),
        raw.count
    );
    let _ = writeln!(
        out,
        "Filtered map over {} observed cells: mean error (bias) {} in, rms {} in, maximum |error| {} in.\n",
        m.observed_cells,
        f3(Some(m.mean_in)),
        f3(Some(m.rms_in)),
        f3(Some(m.max_abs_in))
    );
    for (png, caption) in figures {
        let _ = writeln!(
            out,
            "![{caption}]({})\n\n*{caption}.* ([SVG]({}))\n",
            png.display(),
            png.with_extension("svg").display()
        );
    }
    out
}

/// The report of a mapping directory: the first run's walker report, then,
/// with `over_runs`, the checks' section and the statistics over runs.
pub fn mapping_report(
    dir: &std::path::Path,
    truth: &terrain_sim::Terrain,
    title: &str,
    description: &str,
    expected: Option<&ExpectedSpec>,
    over_runs: Option<(&[RunRow], &[String], &str, u32)>,
) -> anyhow::Result<String> {
    let summary = WalkerSummary::read(dir)?;
    let figures = draw_walker_plots(dir, truth, &subtitle(&summary))?;
    let report = walker_report(title, description, &summary, &figures, expected);
    let Some((runs, cells, checked, scans)) = over_runs else { return Ok(report) };
    // The walker report opens with the first run; put the checks first.
    let (head, rest) =
        report.split_once("\n\n").map_or((report.clone(), String::new()), |(h, r)| (h.to_string(), r.to_string()));
    let mut out = format!("{head}\n\n");
    let sets: Vec<&str> =
        ["reference", "sampled"].into_iter().filter(|s| runs.iter().any(|r| r.pose_set == *s)).collect();
    let n_runs = |set: &str| runs.iter().filter(|r| r.pose_set == set && r.scan == 1).count();
    let sampled_poses =
        runs.iter().filter(|r| r.pose_set == "sampled").map(|r| r.pose_index).collect::<BTreeSet<_>>().len();
    let _ = writeln!(
        out,
        "{} walker runs: {}. Each run has its own noise seed; figures below the statistics are from the first run (the reference pose, repeat 0).\n",
        sets.iter().map(|s| n_runs(s)).sum::<usize>(),
        sets.iter()
            .map(|s| format!(
                "{} at {}",
                n_runs(s),
                if *s == "reference" { "the experiment's `pose`".to_string() } else { format!("{sampled_poses} other poses") }
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    out += checked;
    out += &runs_statistics(runs, cells, scans, &sets);
    out += "## First run\n\n";
    out += &rest;
    Ok(out)
}

/// Means over runs with Student-t 95% intervals, per pose set, at the last scan.
fn runs_statistics(runs: &[RunRow], cells: &[String], scans: u32, sets: &[&str]) -> String {
    type Get = Box<dyn Fn(&RunRow) -> Option<f64>>;
    // Cells in the order of their column names, as the table has always listed them.
    let mut by_name: Vec<(usize, String)> =
        cells.iter().enumerate().map(|(i, c)| (i, format!("error_{}_in", c.replace(':', "_")))).collect();
    by_name.sort_by(|a, b| a.1.cmp(&b.1));
    let mut metrics: Vec<(String, Get)> = by_name
        .into_iter()
        .map(|(i, col)| {
            let label = format!("filtered error, {}", col.trim_start_matches("error_").trim_end_matches("_in"));
            let get: Get = Box::new(move |r: &RunRow| r.cells.get(i).copied().flatten());
            (label, get)
        })
        .collect();
    metrics.push(("raw altitude scatter (sd over all scans)".into(), Box::new(|r: &RunRow| Some(r.raw_sd_in))));
    metrics.push(("map bias (mean error)".into(), Box::new(|r: &RunRow| Some(r.map_bias_in))));
    metrics.push(("map rms error".into(), Box::new(|r: &RunRow| Some(r.map_rms_in))));
    metrics.push(("believed position error".into(), Box::new(|r: &RunRow| Some(r.position_error_in))));
    let mut s = format!("## Over runs, after scan {scans}\n\n| quantity (in) |");
    for set in sets {
        let _ = write!(s, " {set} poses: mean [95% CI] | mean abs |");
    }
    s += "\n|---|";
    s += &"---:|---:|".repeat(sets.len());
    s += "\n";
    for (label, get) in &metrics {
        let _ = write!(s, "| {label} |");
        for set in sets {
            let v: Vec<f64> =
                runs.iter().filter(|r| r.pose_set == *set && r.scan == scans as usize).filter_map(get).collect();
            let (m, (lo, hi)) = mean_t(&v);
            let abs = mean_t(&v.iter().map(|x| x.abs()).collect::<Vec<_>>()).0;
            let f = |x: f64| if x.is_finite() { format!("{x:.3}") } else { "–".to_string() };
            if lo.is_finite() {
                let _ = write!(s, " {} [{}, {}] (n = {}) | {} |", f(m), f(lo), f(hi), v.len(), f(abs));
            } else {
                let _ = write!(s, " {} (n = {}) | {} |", f(m), v.len(), f(abs));
            }
        }
        s += "\n";
    }
    s += "\n";
    s
}
