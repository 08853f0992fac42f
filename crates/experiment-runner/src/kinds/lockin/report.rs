//! Summary, plots and `report.md` of a lock-in directory, all derived from
//! its rows, so `driftlock plot DIR` can redraw them without recomputing.
//! Every file is written to a temporary name and renamed when complete.

use super::plots::{self, PlotContext};
use super::row::TrialRow;
use super::sensitivity;
use super::spec::{LockInSpec, Offsets};
use super::summary::{self, SummaryRow};
use super::uncertainty::{self, UncertaintyRow};
use crate::exec::output::write_atomic;
use crate::kinds::checks::{CheckSet, Results};
use crate::sinks::stats::{quantile, wilson};
use crate::sinks::{file_safe, pct};
use anyhow::Result;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

/// Writes `summary.csv`, the checks' files, `plots/` and `report.md` of a
/// lock-in directory from its complete rows.
pub fn write_outputs(dir: &Path, c: &LockInSpec, checks: &[Box<dyn CheckSet>], rows: &[TrialRow]) -> Result<()> {
    let grid = c.grid();
    let xy = c.xy_offsets();
    let summary = summary::summarise(rows, xy);
    let mut checked = String::new();
    for check in checks {
        checked += &check.evaluate(dir, Results::LockIn { spec: c, rows })?;
    }
    write_atomic(&dir.join("summary.csv"), &summary::to_csv(&summary)?)?;
    let sensitive = sensitivity::Outputs::compute(c, rows)?;
    sensitive.write(dir)?;
    let certainty: Vec<UncertaintyRow> = uncertainty::summarise(rows);
    if !certainty.is_empty() {
        write_atomic(&dir.join("uncertainty.csv"), &uncertainty::to_csv(&certainty)?)?;
    }
    let mut sections = String::new();
    let terrains: Vec<String> = {
        let mut seen = BTreeSet::new();
        summary.iter().map(|r| r.terrain.clone()).filter(|t| seen.insert(t.clone())).collect()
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
            categories: categories(c),
        };
        let plots_dir = if terrains.len() > 1 { dir.join("plots").join(file_safe(terrain)) } else { dir.join("plots") };
        let mut figures = if xy && !grid {
            plots::draw_cost_benefit(&mine, &ctx, &plots_dir)?
        } else {
            plots::draw_all(&mine, grid, &ctx, &plots_dir)?
        };
        let sure: Vec<UncertaintyRow> = certainty.iter().filter(|r| &r.terrain == terrain).cloned().collect();
        figures.extend(plots::draw_uncertainty(&sure, &ctx, &plots_dir)?);
        let prefix = plots_dir.strip_prefix(dir).unwrap_or(&plots_dir).to_path_buf();
        sections += &terrain_section(terrain, &mine, xy, &ctx);
        let (extra, extra_figures) = sensitive.section(terrain, &ctx, &plots_dir)?;
        sections += &extra;
        figures.extend(extra_figures);
        sections += &uncertainty::section(&certainty, terrain, c.world.ranging.name());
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
    let offsets = match &c.offsets {
        Offsets::Grid(_) => "offsets on a grid".to_string(),
        Offsets::Points(p) => format!("offsets {p:?} in"),
        Offsets::Uniform(u) => {
            format!("{} real-valued offsets drawn uniformly in [-{m}, {m}] in on each axis", u.count, m = u.max_in)
        }
        Offsets::Magnitudes { values, .. } => format!("offsets {values:?} in"),
    };
    let _ = writeln!(
        report,
        "Lock-in sweep: {} trials x {} estimators; sigma {:?} in; {}; {} criterion, {} ranging, {} noise, {} scan(s) per trial; lock-in = error within {} in on each axis. Seed {}.\n",
        rows.iter().map(|r| r.trial).collect::<BTreeSet<_>>().len(),
        summary.iter().map(|r| r.estimator_index).max().map_or(0, |m| m + 1),
        c.sigmas_in,
        offsets,
        c.criterion.name(),
        c.world.ranging.name(),
        c.world.noise.name(),
        c.scans,
        c.tolerance_in,
        c.header.seed
    );
    if c.reference_trials > 0 {
        let p = terrain_sim::Pose::reference();
        let _ = writeln!(
            report,
            "Each axis point has {} trials on the sampled poses and {} at the reference pose ({}, {}, {}).\n",
            c.trials, c.reference_trials, p.x_in, p.y_in, p.z_in
        );
    }
    let found = super::findings::compute(rows);
    super::findings::write(dir, &found)?;
    let trials = rows.iter().map(|r| r.trial).collect::<BTreeSet<_>>().len();
    let banner = if c.header.quick {
        format!("Smoke run (--quick): the experiment shrunk to {trials} trials; its figures are not results to quote.")
    } else {
        String::new()
    };
    report += &super::findings::section(&found, &banner);
    report += &checked;
    report += &sections;
    write_atomic(&dir.join("report.md"), report.as_bytes())
}

/// Each estimator's plot category: its kind's position in the estimator
/// registry, so that it keeps its colour and marker in every figure; a
/// second configuration of one kind takes a category past the registry's.
fn categories(c: &LockInSpec) -> Vec<usize> {
    let names = estimators::names();
    let mut used = std::collections::BTreeSet::new();
    let mut extra = names.len();
    c.estimators
        .iter()
        .map(|e| {
            let id = names.iter().position(|n| *n == e.config.name()).unwrap_or(names.len());
            if used.insert(id) {
                id
            } else {
                extra += 1;
                extra - 1
            }
        })
        .collect()
}

/// The per-estimator table and, for sweeps, a rate table per sigma; for
/// `[dx, dy]` offsets (`xy`), a row per estimator and offset.
fn terrain_section(terrain: &str, rows: &[SummaryRow], xy: bool, ctx: &PlotContext) -> String {
    let mut s = format!("## Terrain `{terrain}`\n\n{}\n\n", ctx.model);
    s += "| estimator | trials | lock-in rate [95% CI] | median error (in) | 90th pct error (in) | median evaluations |\n|---|---:|---:|---:|---:|---:|\n";
    let mut by_est: BTreeMap<usize, Vec<&SummaryRow>> = BTreeMap::new();
    for r in rows {
        by_est.entry(r.estimator_index).or_default().push(r);
    }
    for group in by_est.values() {
        let (n, k) = group.iter().fold((0, 0), |(n, k), r| (n + r.trials, k + r.locked_in));
        let (lo, hi) = wilson(k, n);
        let med = |f: fn(&SummaryRow) -> f64| quantile(&group.iter().map(|r| f(r)).collect::<Vec<_>>(), 0.5);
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
        for o in rows.iter().filter_map(SummaryRow::offset) {
            if !v.contains(&o) {
                v.push(o);
            }
        }
        v
    };
    let sigmas = {
        let mut v: Vec<f64> = rows.iter().map(|r| r.sigma_in).collect();
        v.sort_by(|a, b| a.total_cmp(b));
        v.dedup();
        v
    };
    if xy && !points.is_empty() && points.len() <= 20 {
        for &sigma in &sigmas {
            let _ = writeln!(
                s,
                "**Lock-in rate [95% CI] and median error, sigma = {sigma} in** (offset (dx, dy) in inches)\n"
            );
            s += "| estimator | offset | trials | lock-in rate [95% CI] | median error (in) |\n|---|---|---:|---:|---:|\n";
            for group in by_est.values() {
                for o in &points {
                    if let Some(r) = group.iter().find(|r| r.sigma_in == sigma && r.offset() == Some(*o)) {
                        let _ = writeln!(
                            s,
                            "| {} | ({}, {}) | {} | {} [{}, {}] | {:.2} |",
                            r.estimator,
                            o[0],
                            o[1],
                            r.trials,
                            pct(r.lock_rate),
                            pct(r.wilson_lo),
                            pct(r.wilson_hi),
                            r.median_error_in
                        );
                    }
                }
            }
            s += "\n";
        }
    }
    if !xy {
        let mut offsets: Vec<f64> = rows.iter().map(|r| r.offset_in).collect();
        offsets.sort_by(|a, b| a.total_cmp(b));
        offsets.dedup();
        if offsets.len() <= 20 {
            for &sigma in &sigmas {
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
                            .map_or("–".into(), |r| pct(r.lock_rate));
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
