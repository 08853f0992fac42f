//! The lock-in plots, drawn from the summary (PNG and SVG each):
//!
//! 1. `lockin_vs_offset`: lock-in rate against offset magnitude, one panel
//!    per sigma, one line per estimator, Wilson 95% bands (with more than
//!    [`OVERLAP_LIMIT`] estimators, one small-multiples figure per sigma
//!    instead: a panel per estimator, the others in grey);
//! 2. `heatmap_<estimator>`: lock-in rate over offset x sigma, cells at the
//!    sampled values;
//! 3. `lockin_vs_ratio`: lock-in rate against offset / sigma, one panel per
//!    estimator, all sigmas overlaid, with the thesis's "2 sigma" marked;
//! 4. `basin_<estimator>` (offset grids): median final error per starting offset;
//! 5. `cost_benefit`: median evaluations against lock-in rate per estimator,
//!    with the rate's Wilson interval and the evaluations' interquartile range.
//!
//! An estimator has the same colour and marker in every figure: its
//! category is its kind's position in the estimator registry.

use super::summary::SummaryRow;
use crate::sinks::file_safe;
use crate::sinks::stats::{quantile, wilson};
use anyhow::{Context, Result};
use driftlock_plots::{
    palette, ColorMap, Dash, HeatMap, LabelledPoint, LegendPosition, LineChart, Marker, PanelGrid, RefLine, Series,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// More estimators than this on one panel overlap: small multiples instead.
pub const OVERLAP_LIMIT: usize = 5;

/// What every title names, and each estimator's colour category.
pub struct PlotContext {
    /// Terrain label.
    pub terrain: String,
    /// Criterion, ranging and noise, e.g. `range / march / gaussian`.
    pub model: String,
    /// Trials per point.
    pub trials_per_point: u64,
    /// Each estimator's category (by experiment index): its registry position.
    pub categories: Vec<usize>,
}

impl PlotContext {
    pub(super) fn subtitle(&self) -> String {
        format!("{} terrain, {}, {} trials per point", self.terrain, self.model, self.trials_per_point)
    }

    fn category(&self, estimator_index: usize) -> usize {
        self.categories.get(estimator_index).copied().unwrap_or(estimator_index)
    }
}

fn unique_sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup();
    v
}

/// The estimators of the rows: (experiment index, label), in experiment order.
fn estimators_of(rows: &[SummaryRow]) -> Vec<(usize, String)> {
    let mut m = BTreeMap::new();
    for r in rows {
        m.entry(r.estimator_index).or_insert_with(|| r.estimator.clone());
    }
    m.into_iter().collect()
}

/// Draws every plot that applies into `plots_dir`; returns the PNG paths
/// (relative to `plots_dir`) with a caption each.
pub fn draw_all(
    rows: &[SummaryRow],
    grid: bool,
    ctx: &PlotContext,
    plots_dir: &Path,
) -> Result<Vec<(PathBuf, String)>> {
    std::fs::create_dir_all(plots_dir).context(crate::RuntimeFailure)?;
    let mut out = Vec::new();
    let estimators = estimators_of(rows);
    let sigmas = unique_sorted(rows.iter().map(|r| r.sigma_in));
    let offsets = unique_sorted(rows.iter().map(|r| r.offset_in));
    if grid {
        for (ei, name) in &estimators {
            let base = plots_dir.join(format!("basin_{}", file_safe(name)));
            for &s in &sigmas {
                let mine: Vec<&SummaryRow> =
                    rows.iter().filter(|r| r.estimator_index == *ei && r.sigma_in == s).collect();
                let base = if sigmas.len() > 1 {
                    PathBuf::from(format!("{}_sigma{}", base.display(), s))
                } else {
                    base.clone()
                };
                basin(&mine, name, s, ctx, &base)?;
                out.push((
                    rel(&base, plots_dir),
                    format!(
                        "Basin of attraction of {name} (sigma {s} in): median final error for each starting offset"
                    ),
                ));
            }
        }
    } else {
        out.extend(lockin_vs_offset(rows, &estimators, &sigmas, &offsets, ctx, plots_dir)?);
        let base = plots_dir.join("lockin_vs_ratio");
        lockin_vs_ratio(rows, &estimators, &sigmas, ctx, &base)?;
        out.push((
            rel(&base, plots_dir),
            "Lock-in rate against offset / sigma, all sigmas overlaid (the thesis's 2-sigma claim)".into(),
        ));
        if sigmas.len() > 1 && offsets.len() > 1 {
            for (ei, name) in &estimators {
                let base = plots_dir.join(format!("heatmap_{}", file_safe(name)));
                heatmap(rows, *ei, name, &sigmas, &offsets, ctx, &base)?;
                out.push((rel(&base, plots_dir), format!("Lock-in rate of {name} over offset and sigma")));
            }
        }
    }
    let base = plots_dir.join("cost_benefit");
    cost_benefit(rows, &estimators, ctx, &base)?;
    out.push((rel(&base, plots_dir), COST_BENEFIT_CAPTION.into()));
    Ok(out)
}

const COST_BENEFIT_CAPTION: &str = "Cost against benefit: median criterion evaluations per trial (with the interquartile range over axis points) against overall lock-in rate (with its Wilson 95% interval)";

/// Only the cost-against-benefit plot (for explicit offset lists, where
/// rate-against-offset lines would mix directions).
pub fn draw_cost_benefit(rows: &[SummaryRow], ctx: &PlotContext, plots_dir: &Path) -> Result<Vec<(PathBuf, String)>> {
    std::fs::create_dir_all(plots_dir).context(crate::RuntimeFailure)?;
    let base = plots_dir.join("cost_benefit");
    cost_benefit(rows, &estimators_of(rows), ctx, &base)?;
    Ok(vec![(rel(&base, plots_dir), COST_BENEFIT_CAPTION.into())])
}

fn rel(base: &Path, dir: &Path) -> PathBuf {
    base.strip_prefix(dir).unwrap_or(base).with_extension("png")
}

fn save(chart_png_svg: impl Fn(&Path) -> Result<(), driftlock_plots::PlotError>, base: &Path) -> Result<()> {
    chart_png_svg(&base.with_extension("png")).context(crate::RuntimeFailure)?;
    chart_png_svg(&base.with_extension("svg")).context(crate::RuntimeFailure)?;
    Ok(())
}

fn rate_series(name: &str, pts: &[(f64, &SummaryRow)]) -> Series {
    Series::new(name, pts.iter().map(|(x, r)| (*x, r.lock_rate)).collect())
        .band(pts.iter().map(|(_, r)| r.wilson_lo).collect(), pts.iter().map(|(_, r)| r.wilson_hi).collect())
}

/// The lock-in rate against offset of one sigma, every estimator a line.
fn offset_panel(
    title: String,
    rows: &[SummaryRow],
    estimators: &[(usize, String)],
    s: f64,
    offsets: &[f64],
    ctx: &PlotContext,
) -> LineChart {
    let mut chart =
        LineChart::new(title).x_label("offset (in)").y_label("lock-in rate").y_range(0.0, 1.0).x_ticks_at(offsets);
    for (ei, name) in estimators {
        let pts: Vec<(f64, &SummaryRow)> =
            rows.iter().filter(|r| r.estimator_index == *ei && r.sigma_in == s).map(|r| (r.offset_in, r)).collect();
        chart = chart.series(rate_series(name, &pts).category(ctx.category(*ei)));
    }
    chart
        .ref_line(RefLine::vertical(s).label("sigma").dash(Dash::Dashed))
        .ref_line(RefLine::vertical(2.0 * s).label("2 sigma").dash(Dash::Dotted))
}

fn lockin_vs_offset(
    rows: &[SummaryRow],
    estimators: &[(usize, String)],
    sigmas: &[f64],
    offsets: &[f64],
    ctx: &PlotContext,
    plots_dir: &Path,
) -> Result<Vec<(PathBuf, String)>> {
    if estimators.len() > OVERLAP_LIMIT {
        // One figure per sigma, a panel per estimator.
        let mut out = Vec::new();
        for &s in sigmas {
            let chart = offset_panel(format!("sigma = {s} in"), rows, estimators, s, offsets, ctx);
            let grid = PanelGrid::small_multiples(
                format!("Lock-in rate against offset, sigma = {s} in\n{}", ctx.subtitle()),
                &chart,
                4,
            )
            .context_label("other estimators")
            .share_x(true)
            .share_y(true);
            let base = plots_dir.join(if sigmas.len() > 1 {
                format!("lockin_vs_offset_sigma{s}")
            } else {
                "lockin_vs_offset".into()
            });
            save(|p| grid.save(p).map(|_| ()), &base)?;
            out.push((
                rel(&base, plots_dir),
                format!("Lock-in rate against offset magnitude at sigma {s} in, one panel per estimator (the others in grey), with Wilson 95% bands"),
            ));
        }
        return Ok(out);
    }
    let panels: Vec<LineChart> =
        sigmas.iter().map(|&s| offset_panel(format!("sigma = {s} in"), rows, estimators, s, offsets, ctx)).collect();
    let cols = sigmas.len().min(3);
    let grid = PanelGrid::new(format!("Lock-in rate against offset\n{}", ctx.subtitle()), cols)
        .panels(panels)
        .share_x(true)
        .share_y(true)
        .legend(true);
    let base = plots_dir.join("lockin_vs_offset");
    save(|p| grid.save(p).map(|_| ()), &base)?;
    Ok(vec![(
        rel(&base, plots_dir),
        "Lock-in rate against offset magnitude, one panel per sigma, with Wilson 95% bands".into(),
    )])
}

fn lockin_vs_ratio(
    rows: &[SummaryRow],
    estimators: &[(usize, String)],
    sigmas: &[f64],
    ctx: &PlotContext,
    base: &Path,
) -> Result<()> {
    let panels: Vec<LineChart> = estimators
        .iter()
        .map(|(ei, name)| {
            let mut chart =
                LineChart::new(name.clone()).x_label("offset / sigma").y_label("lock-in rate").y_range(0.0, 1.0);
            for (k, &s) in sigmas.iter().enumerate() {
                let pts: Vec<(f64, &SummaryRow)> = rows
                    .iter()
                    .filter(|r| r.estimator_index == *ei && r.sigma_in == s)
                    .map(|r| (r.offset_in / s, r))
                    .collect();
                chart = chart.series(
                    rate_series(&format!("sigma {s} in"), &pts)
                        .color(palette::ordered(k, sigmas.len()))
                        .marker(Marker::nth(k)),
                );
            }
            chart.ref_line(RefLine::vertical(2.0).label("2 sigma").dash(Dash::Dotted))
        })
        .collect();
    let cols = estimators.len().clamp(1, 4);
    let grid = PanelGrid::new(format!("Lock-in rate against offset / sigma\n{}", ctx.subtitle()), cols)
        .panels(panels)
        .share_x(true)
        .share_y(true)
        .legend(true);
    save(|p| grid.save(p).map(|_| ()), base)
}

#[allow(clippy::too_many_arguments)]
fn heatmap(
    rows: &[SummaryRow],
    ei: usize,
    name: &str,
    sigmas: &[f64],
    offsets: &[f64],
    ctx: &PlotContext,
    base: &Path,
) -> Result<()> {
    let mut values = vec![f64::NAN; sigmas.len() * offsets.len()];
    for r in rows.iter().filter(|r| r.estimator_index == ei) {
        let (Some(i), Some(j)) =
            (sigmas.iter().position(|&s| s == r.sigma_in), offsets.iter().position(|&o| o == r.offset_in))
        else {
            continue;
        };
        values[i * offsets.len() + j] = r.lock_rate;
    }
    let map = HeatMap::new(sigmas.len(), offsets.len(), values)
        .title(format!("{name}: lock-in rate\n{}", ctx.subtitle()))
        .x_centers(offsets)
        .y_centers(sigmas)
        .x_label("offset (in)")
        .y_label("INS sigma (in)")
        .colorbar_label("lock-in rate")
        .colormap(ColorMap::Viridis)
        .value_range(0.0, 1.0)
        .size(1200, 560);
    save(|p| map.save(p).map(|_| ()), base)
}

fn basin(rows: &[&SummaryRow], name: &str, sigma: f64, ctx: &PlotContext, base: &Path) -> Result<()> {
    let xs = unique_sorted(rows.iter().filter_map(|r| r.offset().map(|o| o[0])));
    let ys = unique_sorted(rows.iter().filter_map(|r| r.offset().map(|o| o[1])));
    if xs.is_empty() || ys.is_empty() {
        return Ok(());
    }
    let mut values = vec![f64::NAN; xs.len() * ys.len()];
    for r in rows {
        let Some(o) = r.offset() else { continue };
        let (Some(j), Some(i)) = (xs.iter().position(|&x| x == o[0]), ys.iter().position(|&y| y == o[1])) else {
            continue;
        };
        values[i * xs.len() + j] = r.median_error_in;
    }
    let hi = values.iter().copied().filter(|v| v.is_finite()).fold(1.0f64, f64::max);
    let map = HeatMap::new(ys.len(), xs.len(), values)
        .title(format!("{name}, sigma {sigma} in: median final error\n{}", ctx.subtitle()))
        .x_centers(&xs)
        .y_centers(&ys)
        .equal_aspect(true)
        .x_label("starting offset dx (in)")
        .y_label("starting offset dy (in)")
        .colorbar_label("median final error (in)")
        .colormap(ColorMap::Viridis)
        .value_range(0.0, hi)
        .point(LabelledPoint::new(0.0, 0.0, "truth").color(palette::WHITE).marker(Marker::Star))
        .size(1100, 1000);
    save(|p| map.save(p).map(|_| ()), base)
}

fn cost_benefit(rows: &[SummaryRow], estimators: &[(usize, String)], ctx: &PlotContext, base: &Path) -> Result<()> {
    let mut chart = LineChart::new(format!("Cost against benefit\n{}", ctx.subtitle()))
        .x_label("median criterion evaluations per trial")
        .y_label("overall lock-in rate")
        .y_range(0.0, 1.0)
        .log_x(true)
        .legend(LegendPosition::Hidden);
    for (ei, name) in estimators {
        let mine: Vec<&SummaryRow> = rows.iter().filter(|r| r.estimator_index == *ei).collect();
        let (n, k): (u64, u64) = mine.iter().fold((0, 0), |(n, k), r| (n + r.trials, k + r.locked_in));
        let evals: Vec<f64> = mine.iter().map(|r| r.median_evaluations).collect();
        let x = quantile(&evals, 0.5).max(1.0);
        let (x_lo, x_hi) = (quantile(&evals, 0.25).max(1.0), quantile(&evals, 0.75).max(1.0));
        let y = if n > 0 { k as f64 / n as f64 } else { f64::NAN };
        let (y_lo, y_hi) = wilson(k, n);
        chart = chart.series(
            Series::points(name.clone(), vec![(x, y)])
                .category(ctx.category(*ei))
                .y_errors(vec![y_lo], vec![y_hi])
                .x_errors(vec![x_lo], vec![x_hi])
                .point_labels([name.clone()]),
        );
    }
    save(|p| chart.save(p).map(|_| ()), base)
}

/// The uncertainty figures of a terrain's `uncertainty.csv` rows (none when
/// there are none): `efficiency` (RMSE of the locked-in estimates over the
/// RMS Cramér-Rao bound; 1 is the bound), `nees` (mean NEES of the
/// locked-in estimates, shaded: the 95% band of a consistent estimator at
/// that many trials) and `false_fixes` (rate of estimates neither locked in
/// nor flagged suspect, Wilson 95% bands). Against frames, one panel per
/// sigma, when the trials have more than one scan; against sigma otherwise.
pub fn draw_uncertainty(
    rows: &[super::UncertaintyRow],
    ctx: &PlotContext,
    plots_dir: &Path,
) -> Result<Vec<(PathBuf, String)>> {
    if rows.is_empty() {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(plots_dir).context(crate::RuntimeFailure)?;
    let mut ests: BTreeMap<usize, String> = BTreeMap::new();
    for r in rows {
        ests.entry(r.estimator_index).or_insert_with(|| r.estimator.clone());
    }
    let last = rows.iter().map(|r| r.scan).max().unwrap_or(1);
    let by_frames = last > 1;
    let sigmas = unique_sorted(rows.iter().map(|r| r.sigma_in));
    // (panel title, rows of the panel) and the x of a row.
    let panels: Vec<(String, Vec<&super::UncertaintyRow>)> = if by_frames {
        sigmas.iter().map(|&s| (format!("sigma = {s} in"), rows.iter().filter(|r| r.sigma_in == s).collect())).collect()
    } else {
        vec![(String::new(), rows.iter().filter(|r| r.scan == last).collect())]
    };
    let x_of = |r: &super::UncertaintyRow| if by_frames { f64::from(r.scan) } else { r.sigma_in };
    let x_label = if by_frames { "frames" } else { "INS sigma (in)" };
    let x_ticks: Vec<f64> = if by_frames { (1..=last).map(f64::from).collect() } else { sigmas.clone() };
    let figures = [
        UncertaintyFigure {
            file: "efficiency",
            title: "Efficiency",
            y_label: "RMSE / CRLB",
            pick: |r| r.efficiency.map(|e| (e, None)),
            reference: Some((1.0, "Cramér-Rao bound")),
            log_y: true,
            caption: "Efficiency: RMSE of the locked-in estimates over the RMS Cramér-Rao bound at their true poses (1 is the bound)",
        },
        UncertaintyFigure {
            file: "nees",
            title: "NEES of the locked-in estimates",
            y_label: "mean NEES",
            pick: |r| Some((r.mean_nees?, Some((r.nees_band_lo?, r.nees_band_hi?)))),
            reference: Some((2.0, "expected (2)")),
            log_y: true,
            caption: "Mean NEES of the locked-in estimates with a covariance; grey, the 95% band a consistent estimator's mean falls in (at the largest sample's size)",
        },
        UncertaintyFigure {
            file: "false_fixes",
            title: "False fixes",
            y_label: "false-fix rate",
            pick: |r| Some((r.false_fix_rate, Some((r.false_fix_lo, r.false_fix_hi)))),
            reference: None,
            log_y: false,
            caption: "False-fix rate: estimates neither locked in nor flagged suspect, with Wilson 95% bands",
        },
    ];
    let mut out = Vec::new();
    for UncertaintyFigure { file, title, y_label, pick, reference, log_y, caption } in figures {
        let charts: Vec<LineChart> = panels
            .iter()
            .map(|(panel_title, mine)| {
                let mut chart =
                    LineChart::new(panel_title.clone()).x_label(x_label).y_label(y_label).x_ticks_at(&x_ticks);
                chart = if log_y { chart.log_y(true) } else { chart.y_range(0.0, 1.0) };
                for (ei, name) in &ests {
                    let pts: Vec<(f64, Picked)> = mine
                        .iter()
                        .filter(|r| r.estimator_index == *ei)
                        .filter_map(|r| pick(r).map(|p| (x_of(r), p)))
                        .filter(|(_, (y, _))| y.is_finite() && (!log_y || *y > 0.0))
                        .collect();
                    if pts.is_empty() {
                        continue;
                    }
                    let mut s = Series::new(name.clone(), pts.iter().map(|(x, (y, _))| (*x, *y)).collect())
                        .category(ctx.category(*ei));
                    if file != "nees" && pts.iter().all(|(_, (_, b))| b.is_some()) {
                        let (lo, hi): (Vec<f64>, Vec<f64>) = pts.iter().map(|(_, (_, b))| b.unwrap()).unzip();
                        s = s.band(lo, hi);
                    }
                    chart = chart.series(s);
                }
                if file == "nees" {
                    // One band: at each x, that of the largest NEES sample
                    // (the bands of the others are wider).
                    let mut best: BTreeMap<u64, (u64, f64, f64, f64)> = BTreeMap::new();
                    for r in mine.iter() {
                        if let (Some(lo), Some(hi)) = (r.nees_band_lo, r.nees_band_hi) {
                            let x = x_of(r);
                            let e = best.entry(x.to_bits()).or_insert((0, x, lo, hi));
                            if r.nees_trials > e.0 {
                                *e = (r.nees_trials, x, lo, hi);
                            }
                        }
                    }
                    let mut band: Vec<(f64, f64, f64)> = best.values().map(|&(_, x, lo, hi)| (x, lo, hi)).collect();
                    band.sort_by(|a, b| a.0.total_cmp(&b.0));
                    if !band.is_empty() {
                        chart = chart.series(
                            Series::line("consistent 95% band", band.iter().map(|b| (b.0, 2.0)).collect())
                                .color(palette::CONTEXT)
                                .width(1)
                                .band(band.iter().map(|b| b.1).collect(), band.iter().map(|b| b.2).collect()),
                        );
                    }
                }
                if let Some((y, label)) = reference {
                    chart = chart.ref_line(RefLine::horizontal(y).label(label).dash(Dash::Dashed));
                }
                chart
            })
            .collect();
        if charts.iter().all(|c| c.series_list().is_empty()) {
            continue;
        }
        let heading = format!("{title}\n{}", ctx.subtitle());
        let grid = if ests.len() > OVERLAP_LIMIT && charts.len() == 1 {
            PanelGrid::small_multiples(heading, &charts[0], 4).context_label("other estimators")
        } else {
            PanelGrid::new(heading, charts.len().min(3)).panels(charts).share_x(true).share_y(true).legend(true)
        };
        let base = plots_dir.join(file);
        save(|p| grid.save(p).map(|_| ()), &base)?;
        out.push((rel(&base, plots_dir), caption.to_string()));
    }
    Ok(out)
}

/// A value to plot and, where it has one, its band `(lo, hi)`.
type Picked = (f64, Option<(f64, f64)>);

/// One uncertainty figure: its file, texts, the value it draws and its
/// reference line.
struct UncertaintyFigure {
    file: &'static str,
    title: &'static str,
    y_label: &'static str,
    pick: fn(&super::UncertaintyRow) -> Option<Picked>,
    reference: Option<(f64, &'static str)>,
    log_y: bool,
    caption: &'static str,
}
