//! Summary, plots and `report.md` of an experiment directory, all derived
//! from `trials.csv` (lock-in) or the walker's outputs (mapping), so
//! `driftlock plot DIR` can redraw them without recomputing. Every file is
//! written to a temporary name and renamed when complete.

use crate::config::LockInConfig;
use crate::summary::{self, SummaryRow};
use crate::sweep_plots::{self, PlotContext};
use crate::trials_csv;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `summary.csv`, `plots/` and `report.md` of a lock-in directory.
pub fn write_lockin_outputs(dir: &Path, c: &LockInConfig) -> Result<()> {
    let rows = trials_csv::read_rows(&dir.join("trials.csv"))?;
    let grid = c.offset_grid.is_some();
    let xy = c.xy_offsets();
    let summary = summary::summarise(&rows, xy);
    let claims = crate::claims::evaluate_lockin(&c.claims, &rows, &c.header.name, c.scans);
    if !claims.is_empty() {
        crate::claims::write(dir, &claims)?;
    }
    crate::output::write_atomic(&dir.join("summary.csv"), &summary::to_csv(&summary)?)?;
    let mut sections = String::new();
    let terrains: Vec<String> = {
        let mut t: Vec<String> = summary.iter().map(|r| r.terrain.clone()).collect();
        t.dedup();
        let mut seen = std::collections::BTreeSet::new();
        t.retain(|x| seen.insert(x.clone()));
        t
    };
    for terrain in &terrains {
        let mine: Vec<SummaryRow> = summary.iter().filter(|r| &r.terrain == terrain).cloned().collect();
        let per_point = mine.iter().map(|r| r.trials).max().unwrap_or(0);
        let ctx = PlotContext {
            terrain: terrain.clone(),
            model: format!(
                "{} criterion, {} ranging, {} noise, {} scan(s)",
                c.criterion.name(),
                c.world.ranging.name(),
                c.world.noise.name(),
                c.scans
            ),
            trials_per_point: per_point,
        };
        let plots_dir = if terrains.len() > 1 { dir.join("plots").join(file_safe(terrain)) } else { dir.join("plots") };
        let figures = if xy && !grid {
            sweep_plots::draw_cost_benefit(&mine, &ctx, &plots_dir)?
        } else {
            sweep_plots::draw_all(&mine, grid, &ctx, &plots_dir)?
        };
        let prefix = plots_dir.strip_prefix(dir).unwrap_or(&plots_dir).to_path_buf();
        sections += &lockin_section(c, terrain, &mine, xy, &ctx);
        for (png, caption) in figures {
            let _ = writeln!(
                sections,
                "\n![{caption}]({})\n\n*{caption}.* ([SVG]({}))",
                prefix.join(&png).display(),
                prefix.join(png.with_extension("svg")).display()
            );
        }
    }
    let mut report = format!("# {}\n\n{}\n\n", c.header.name, c.header.description);
    let _ = writeln!(
        report,
        "Lock-in sweep: {} trials x {} estimators; sigma {:?} in; {}; {} criterion, {} ranging, {} noise, {} scan(s) per trial; lock-in = error within {} in on each axis. Seed {}.\n",
        rows.iter().map(|r| r.trial()).collect::<std::collections::BTreeSet<_>>().len(),
        summary.iter().map(|r| r.estimator_index).max().map_or(0, |m| m + 1),
        c.sigmas_in,
        if grid {
            "offsets on a grid".to_string()
        } else if xy {
            format!("offsets {:?} in", c.offsets_xy_in)
        } else {
            format!("offsets {:?} in", c.offsets_in)
        },
        c.criterion.name(),
        c.world.ranging.name(),
        c.world.noise.name(),
        c.scans,
        c.tolerance_in,
        c.header.seed
    );
    if c.reference_trials > 0 {
        let _ = writeln!(
            report,
            "Each axis point has {} trials on the sampled poses and {} at the reference pose (150, -303.125, -120).\n",
            c.trials, c.reference_trials
        );
    }
    report += &crate::claims::section(&claims);
    report += &sections;
    crate::output::write_atomic(&dir.join("report.md"), report.as_bytes())
}

fn file_safe(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

fn pct(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{:.0}%", 100.0 * x)
    }
}

/// The per-estimator table and, for sweeps, a rate table per sigma; for
/// explicit offsets (`grid` here means `[dx, dy]` points of a list), a row
/// per estimator and offset.
fn lockin_section(_c: &LockInConfig, terrain: &str, rows: &[SummaryRow], grid: bool, ctx: &PlotContext) -> String {
    let mut s = format!("## Terrain `{terrain}`\n\n{}\n\n", ctx.model);
    s += "| estimator | trials | lock-in rate [95% CI] | median error (in) | 90th pct error (in) | median evaluations |\n|---|---:|---:|---:|---:|---:|\n";
    let mut by_est: std::collections::BTreeMap<usize, Vec<&SummaryRow>> = Default::default();
    for r in rows {
        by_est.entry(r.estimator_index).or_default().push(r);
    }
    for group in by_est.values() {
        let (n, k) = group.iter().fold((0, 0), |(n, k), r| (n + r.trials, k + r.locked));
        let (lo, hi) = summary::wilson(k, n);
        let med = |f: fn(&SummaryRow) -> f64| summary::quantile(&group.iter().map(|r| f(r)).collect::<Vec<_>>(), 0.5);
        let _ = writeln!(
            s,
            "| {} | {} | {} [{}, {}] | {:.2} | {:.2} | {:.0} |",
            group[0].estimator,
            n,
            pct(k as f64 / n.max(1) as f64),
            pct(lo),
            pct(hi),
            med(|r| r.median_error_in),
            med(|r| r.p90_error_in),
            med(|r| r.median_evaluations)
        );
    }
    s += "\nErrors and evaluations in this table are medians over axis points of the per-point medians.\n\n";
    let points: Vec<[f64; 2]> = {
        let mut v: Vec<[f64; 2]> = Vec::new();
        for r in rows {
            if let Some(o) = r.offset {
                if !v.contains(&o) {
                    v.push(o);
                }
            }
        }
        v
    };
    if grid && !points.is_empty() && points.len() <= 20 {
        let mut sigmas: Vec<f64> = rows.iter().map(|r| r.sigma_in).collect();
        sigmas.sort_by(|a, b| a.total_cmp(b));
        sigmas.dedup();
        for sigma in sigmas {
            let _ = writeln!(
                s,
                "**Lock-in rate [95% CI] and median error, sigma = {sigma} in** (offset (dx, dy) in inches)\n"
            );
            s += "| estimator | offset | trials | lock-in rate [95% CI] | median error (in) |\n|---|---|---:|---:|---:|\n";
            for group in by_est.values() {
                for o in &points {
                    if let Some(r) = group.iter().find(|r| r.sigma_in == sigma && r.offset == Some(*o)) {
                        let _ = writeln!(
                            s,
                            "| {} | ({}, {}) | {} | {} [{}, {}] | {:.2} |",
                            r.estimator,
                            o[0],
                            o[1],
                            r.trials,
                            pct(r.rate()),
                            pct(r.wilson.0),
                            pct(r.wilson.1),
                            r.median_error_in
                        );
                    }
                }
            }
            s += "\n";
        }
    }
    if !grid {
        let mut sigmas: Vec<f64> = rows.iter().map(|r| r.sigma_in).collect();
        sigmas.sort_by(|a, b| a.total_cmp(b));
        sigmas.dedup();
        let mut offsets: Vec<f64> = rows.iter().map(|r| r.offset_in).collect();
        offsets.sort_by(|a, b| a.total_cmp(b));
        offsets.dedup();
        if offsets.len() <= 20 {
            for sigma in sigmas {
                let _ = writeln!(s, "**Lock-in rate, sigma = {sigma} in** (offset in inches)\n");
                s += "| estimator |";
                for o in &offsets {
                    let _ = write!(s, " {o} |");
                }
                s += "\n|---|";
                s += &"---:|".repeat(offsets.len());
                s += "\n";
                for group in by_est.values() {
                    let _ = write!(s, "| {} |", group[0].estimator);
                    for o in &offsets {
                        let cell = group
                            .iter()
                            .find(|r| r.sigma_in == sigma && r.offset_in == *o)
                            .map_or("–".into(), |r| pct(r.rate()));
                        let _ = write!(s, " {cell} |");
                    }
                    s += "\n";
                }
                s += "\n";
            }
        }
    }
    s
}

/// Writes `DIR/report.md` for a suite: the verdict table of every
/// experiment's claims (when any has claims), then each experiment's report,
/// in order, with headings demoted, image links rewritten to point into the
/// experiment's folder and SVG links dropped (the PNGs are what a reader of
/// the suite report sees).
pub fn write_suite_report(suite_dir: &Path, title: &str, experiments: &[String]) -> Result<std::path::PathBuf> {
    let mut claims = Vec::new();
    for name in experiments {
        claims.extend(crate::claims::read(&suite_dir.join(name))?);
    }
    let mut out = format!("# Suite `{title}`\n\n");
    if !claims.is_empty() {
        claims.sort_by_key(|c| natural_key(&c.id));
        let anchor = |e: &str| format!("#{}", e.to_lowercase());
        out += "## Verdicts\n\n";
        out += &crate::claims::table(&claims, Some(&anchor));
        let count = |v: &str| claims.iter().filter(|c| c.verdict == v).count();
        let _ = writeln!(
            out,
            "\n{} thesis claims: {} reproduced, {} explained, {} not reproduced; {} explanations: {} confirmed, {} refuted. Rates carry Wilson 95% intervals, medians and radii percentile-bootstrap intervals, means Student-t intervals; *n* counts trials (lock-in) or poses (mapping: the runs at a pose are averaged first, as they share its terrain, and the t interval is over poses). A thesis claim is reproduced when driftlock's point figure lies in the expected range; it is explained when it does not but an experiment (named in the last column) shows why; notes on claims not reproduced are readings of the data, not demonstrations.\n",
            claims.iter().filter(|c| c.role == "thesis").count(),
            count("reproduced"),
            count("explained"),
            count("not reproduced"),
            claims.iter().filter(|c| c.role == "explanation").count(),
            count("confirmed"),
            count("refuted"),
        );
        let ex = crate::claims::explanations(&claims);
        if !ex.is_empty() {
            out += "### Why the results differ\n\n";
            out += &ex;
        }
    }
    let _ = writeln!(
        out,
        "Experiments: {}.\n",
        experiments.iter().map(|e| format!("[{e}](#{})", e.to_lowercase())).collect::<Vec<_>>().join(", ")
    );
    for name in experiments {
        let text = std::fs::read_to_string(suite_dir.join(name).join("report.md")).unwrap_or_default();
        for line in text.lines() {
            // Demote headings one level and prefix relative links.
            let line = if line.starts_with('#') { format!("#{line}") } else { line.to_string() };
            let line = drop_svg_links(&line);
            out += &line
                .replace("](plots/", &format!("]({name}/plots/"))
                .replace("](cells.", &format!("]({name}/cells."))
                .replace("](map_", &format!("]({name}/map_"));
            out.push('\n');
        }
        out.push('\n');
    }
    let path = suite_dir.join("report.md");
    crate::output::write_atomic(&path, out.as_bytes())?;
    Ok(path)
}

/// `1a` < `2` < `10b`: digits compare as numbers.
fn natural_key(id: &str) -> (u64, String) {
    let digits: String = id.chars().take_while(|c| c.is_ascii_digit()).collect();
    (digits.parse().unwrap_or(u64::MAX), id[digits.len()..].to_string())
}

/// Removes ` ([SVG](...))` from a line.
fn drop_svg_links(line: &str) -> String {
    let mut out = line.to_string();
    while let Some(i) = out.find(" ([SVG](") {
        match out[i..].find("))") {
            Some(j) => out.replace_range(i..i + j + 2, ""),
            None => break,
        }
    }
    out
}
