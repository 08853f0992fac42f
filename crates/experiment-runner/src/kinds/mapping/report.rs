//! `report.md` of a walker directory: the first run's tracked cells, raw
//! scatter and map error from `summary.json`, its pictures, and, for an
//! experiment of several runs (or with checks), the checks and the
//! statistics over runs from `runs.csv`, and whether the filter is
//! consistent: its NEES, the `|z| > 2` share and the gate's rejections, for
//! the first run from `map.csv` and `scans.csv`, over runs from `runs.csv`.

use super::files::{RunRow, WalkerSummary};
use super::plots::draw_walker_plots;
use super::spec::ExpectedSpec;
use crate::sinks::stats::mean_t;
use anyhow::Context as _;
use elevation_map::stats::GAUSSIAN_OVER_TWO;
use elevation_map::{nees_band_95, ConsistencyStats, MapErrorCsvRow, ScanCsvRow};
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
    consistency: &str,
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
    out += consistency;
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
    let consistency = first_run_consistency(dir, &summary.unmodelled)?;
    let report = walker_report(title, description, &summary, &figures, expected, &consistency);
    let Some((all_runs, cells, checked, scans)) = over_runs else { return Ok(report) };
    // Statistics over runs are the first unmodelled term's; the consistency section has every term.
    let primary = all_runs.first().map(|r| r.unmodelled.clone()).unwrap_or_default();
    let runs: Vec<RunRow> = all_runs.iter().filter(|r| r.unmodelled == primary).cloned().collect();
    let runs = &runs[..];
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
    let terms: Vec<&str> = all_runs.iter().fold(Vec::new(), |mut v, r| {
        if !v.contains(&r.unmodelled.as_str()) {
            v.push(r.unmodelled.as_str());
        }
        v
    });
    if terms.len() > 1 {
        let _ = writeln!(
            out,
            "Every run is repeated with each unmodelled-variance term ({}) on the same scans; the statistics over runs are `{primary}`'s, the consistency section has every term.\n",
            terms.iter().map(|t| format!("`{t}`")).collect::<Vec<_>>().join(", ")
        );
    }
    out += checked;
    out += &runs_statistics(runs, cells, scans, &sets);
    out += &consistency_section(all_runs, scans, &terms, &sets);
    if terms.len() > 1 {
        out += &nees_against_scan(all_runs, scans, &terms, &sets);
    }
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

/// `95% band [lo, hi]` for the mean of `n` independent `z^2`, and where a NEES falls against it.
fn nees_verdict(nees: f64, n: usize) -> (f64, f64, &'static str) {
    let (lo, hi) = nees_band_95(n);
    let verdict = if !nees.is_finite() || !lo.is_finite() {
        "–"
    } else if nees > hi {
        "overconfident (above the band)"
    } else if nees < lo {
        "underconfident (below the band)"
    } else {
        "consistent (inside the band)"
    };
    (lo, hi, verdict)
}

fn percent(part: usize, whole: usize) -> String {
    if whole == 0 {
        "–".to_string()
    } else {
        format!("{:.1}%", 100.0 * part as f64 / whole as f64)
    }
}

/// The first run's consistency paragraph, from `map.csv` (each cell's `z`)
/// and `scans.csv` (the gate's rejections).
fn first_run_consistency(dir: &std::path::Path, unmodelled: &str) -> anyhow::Result<String> {
    fn read<R: serde::de::DeserializeOwned>(path: &std::path::Path) -> anyhow::Result<Vec<R>> {
        let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
        r.deserialize().map(|rec| rec.with_context(|| format!("{}: bad row", path.display()))).collect()
    }
    let cells: Vec<MapErrorCsvRow> = read(&dir.join("map.csv"))?;
    let scans: Vec<ScanCsvRow> = read(&dir.join("scans.csv"))?;
    let c = ConsistencyStats::of(cells.iter().filter_map(|r| r.z));
    let (lo, hi, verdict) = nees_verdict(c.nees, c.count);
    let rejected: usize = scans.iter().map(|s| s.rejected).sum();
    let offered: usize = scans.iter().map(|s| s.initialised + s.updated + s.rejected + s.inflated).sum();
    Ok(format!(
        "**Is the filter consistent?** (unmodelled variance `{unmodelled}`) Over the {} observed cells after the last scan, with `z = (filtered - true altitude) / sqrt(P)` per cell (the `z` column of `map.csv`): NEES (mean `z^2`) {} against a 95% band of [{}, {}] for {} independent cells: {verdict}. Neighbouring cells share scans, walls and tips, so their errors are correlated and the band is optimistic (too narrow). {} of the cells have `|z| > 2` ({:.1}% for a consistent Gaussian filter). The gate rejected {rejected} of the {offered} measurements offered to the map ({}).\n\n",
        c.count,
        f3(Some(c.nees)),
        f3(Some(lo)),
        f3(Some(hi)),
        c.count,
        if c.count == 0 { "–".to_string() } else { format!("{:.1}%", 100.0 * c.over_two_fraction) },
        100.0 * GAUSSIAN_OVER_TWO,
        percent(rejected, offered),
    ))
}

/// `## Is the filter consistent?` over runs: per unmodelled term and pose
/// set, the NEES pooled over every run's observed cells after the last
/// scan with its chi-square band, how many runs' own NEES fall in their
/// band, the pooled `|z| > 2` share and the gate's rejection rate.
fn consistency_section(runs: &[RunRow], scans: u32, terms: &[&str], sets: &[&str]) -> String {
    let mut s = format!(
        "## Is the filter consistent?\n\nPer cell `z = (filtered - true altitude) / sqrt(P)`; a consistent filter has NEES (mean `z^2`) 1 and {:.1}% of its cells beyond `|z| = 2`. After scan {scans}, pooled over the runs' observed cells (`map_nees`, `map_over_two_fraction`, `map_cells` of `runs.csv`). The 95% band is chi-square's for that many independent cells (Wilson-Hilferty); neighbouring cells share scans, walls and tips, so their errors are correlated and the band is optimistic (too narrow): a NEES inside it is necessary for consistency, not proof of it. Gate rejection: measurements the gate rejected over those offered to the map (tips on the map), all scans of all runs.\n\n",
        100.0 * GAUSSIAN_OVER_TWO
    );
    s += "| unmodelled variance | poses | runs | cells | NEES | 95% band | verdict | runs with NEES in their band | `\\|z\\| > 2` | gate rejection |\n|---|---|---:|---:|---:|---|---|---:|---:|---:|\n";
    for term in terms {
        for set in sets {
            let last: Vec<&RunRow> = runs
                .iter()
                .filter(|r| r.unmodelled == *term && r.pose_set == *set && r.scan == scans as usize)
                .filter(|r| r.map_cells > 0 && r.map_nees.is_finite())
                .collect();
            if last.is_empty() {
                continue;
            }
            let cells: usize = last.iter().map(|r| r.map_cells).sum();
            let nees = last.iter().map(|r| r.map_nees * r.map_cells as f64).sum::<f64>() / cells as f64;
            let over = last.iter().map(|r| r.map_over_two_fraction * r.map_cells as f64).sum::<f64>() / cells as f64;
            let (lo, hi, verdict) = nees_verdict(nees, cells);
            let in_band = last
                .iter()
                .filter(|r| {
                    let (l, h) = nees_band_95(r.map_cells);
                    r.map_nees >= l && r.map_nees <= h
                })
                .count();
            let (offered, rejected) = last.iter().fold((0, 0), |(o, j), r| (o + r.offered, j + r.rejected));
            let _ = writeln!(
                s,
                "| `{term}` | {set} | {} | {cells} | {} | [{}, {}] | {verdict} | {in_band} of {} | {:.1}% | {} |",
                last.len(),
                f3(Some(nees)),
                f3(Some(lo)),
                f3(Some(hi)),
                last.len(),
                100.0 * over,
                percent(rejected, offered),
            );
        }
    }
    s += "\n";
    s
}

/// The scans [`nees_against_scan`] shows: 1, 2, 5, 10, 20, 40, 80, ... up
/// to the last, and the last.
fn shown_scans(scans: u32) -> Vec<usize> {
    let mut v: Vec<usize> = [1, 2, 5, 10, 20].into_iter().filter(|&k| k < scans as usize).collect();
    let mut k = 40;
    while k < scans as usize {
        v.push(k);
        k *= 2;
    }
    v.push(scans as usize);
    v
}

/// `## NEES against scan`: per unmodelled term and pose set, the NEES
/// pooled over the runs' observed cells after each shown scan, and the
/// map's rms error (mean over runs) after the first and the last scan. A NEES that grows with scans while the error
/// stays says `P` shrinks faster than the error: the error repeats.
fn nees_against_scan(runs: &[RunRow], scans: u32, terms: &[&str], sets: &[&str]) -> String {
    let shown = shown_scans(scans);
    let mut s = String::from(
        "## NEES against scan\n\nThe pooled NEES (as above) after each scan shown, and the map's rms error (mean over runs, inches) after the first and the last scan (`map_nees`, `map_cells`, `map_rms_in` of `runs.csv`). A NEES that grows from scan to scan while the rms error does not fall says the filter's `P` shrinks (like `1/n`) faster than the error does: the error repeats from scan to scan.\n\n| unmodelled variance | poses |",
    );
    for k in &shown {
        let _ = write!(s, " NEES, scan {k} |");
    }
    let _ = write!(s, " rms error, scan 1 | rms error, scan {scans} |\n|---|---|");
    s += &"---:|".repeat(shown.len() + 2);
    s += "\n";
    for term in terms {
        for set in sets {
            let at = |k: usize| -> Vec<&RunRow> {
                runs.iter()
                    .filter(|r| r.unmodelled == *term && r.pose_set == *set && r.scan == k)
                    .filter(|r| r.map_cells > 0 && r.map_nees.is_finite())
                    .collect()
            };
            if at(scans as usize).is_empty() {
                continue;
            }
            let _ = write!(s, "| `{term}` | {set} |");
            for &k in &shown {
                let rows = at(k);
                let cells: usize = rows.iter().map(|r| r.map_cells).sum();
                let nees = rows.iter().map(|r| r.map_nees * r.map_cells as f64).sum::<f64>() / cells as f64;
                let _ = write!(s, " {} |", f3((cells > 0).then_some(nees)));
            }
            for k in [1, scans as usize] {
                let rows = at(k);
                let rms = rows.iter().map(|r| r.map_rms_in).sum::<f64>() / rows.len() as f64;
                let _ = write!(s, " {} |", f3((!rows.is_empty()).then_some(rms)));
            }
            s += "\n";
        }
    }
    s += "\n";
    s
}
