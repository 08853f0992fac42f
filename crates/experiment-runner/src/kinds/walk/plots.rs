//! The walk plots, drawn from the rows (PNG and SVG each):
//!
//! 1. `error_vs_time`: position error against time, one line per estimator
//!    (the median over runs) with a band from the 10th to the 90th
//!    percentile over runs, the INS-only baseline dashed; log scale (errors
//!    below 0.01 in are drawn at 0.01 in);
//! 2. `trajectory_<estimator>`: the terrain around the walk with the true
//!    path, run 0's INS-only path and run 0's corrected path;
//! 3. with a built map, `map_error_vs_time`: the RMS error against the
//!    truth of the window of the built map each frame was matched against,
//!    one line per estimator (median over runs, 10th-90th percentile band).

use super::report::SummaryRow;
use super::row::FrameRow;
use crate::sinks::file_safe;
use crate::sinks::stats::quantile;
use anyhow::{Context, Result};
use driftlock_plots::{palette, ColorMap, Dash, HeatMap, LineChart, Marker, Overlay, Series};
use navigation::Walk;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use terrain_sim::Terrain;

/// Errors below this are drawn at it on the log axis, inches.
pub const ERROR_FLOOR_IN: f64 = 0.01;

/// The most cells a side of the trajectory figure's terrain has (coarser terrains are subsampled).
const MAX_SIDE: usize = 300;

/// Draws every plot into `dir/plots`; returns the PNG paths relative to `dir` with a caption each.
pub fn draw_all(
    dir: &Path,
    terrain: &Terrain,
    walk: &Walk,
    summary: &[SummaryRow],
    frames: &[FrameRow],
    subtitle: &str,
) -> Result<Vec<(PathBuf, String)>> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).context(crate::RuntimeFailure)?;
    let mut out = Vec::new();
    error_vs_time(summary, frames, subtitle, &plots.join("error_vs_time"))?;
    out.push((
        PathBuf::from("plots/error_vs_time.png"),
        format!(
            "Position error against time: median over runs with the 10th-90th percentile band, INS only dashed (log scale; errors below {ERROR_FLOOR_IN} in drawn at {ERROR_FLOOR_IN} in)"
        ),
    ));
    if frames.iter().any(|f| f.window_map_rms_error_in.is_some()) {
        map_error_vs_time(summary, frames, subtitle, &plots.join("map_error_vs_time"))?;
        out.push((
            PathBuf::from("plots/map_error_vs_time.png"),
            "The built map's error against the truth while walking: RMS of map minus truth over the window each frame was matched against (its cells observed often enough, before the frame is fused), median over runs with the 10th-90th percentile band".to_string(),
        ));
    }
    for r in summary.iter().filter(|r| r.estimator_index != 0) {
        let name = format!("trajectory_{}", file_safe(&r.estimator));
        trajectory(terrain, walk, frames, r, subtitle, &plots.join(&name))?;
        out.push((
            PathBuf::from(format!("plots/{name}.png")),
            format!(
                "Run 0 over the terrain: the true path, the INS-only path and the path corrected by {}",
                r.estimator
            ),
        ));
    }
    Ok(out)
}

/// Per estimator: frame -> errors over runs.
fn errors_by_frame(frames: &[FrameRow], estimator_index: usize) -> BTreeMap<usize, (f64, Vec<f64>)> {
    let mut m: BTreeMap<usize, (f64, Vec<f64>)> = BTreeMap::new();
    for f in frames.iter().filter(|f| f.estimator_index == estimator_index) {
        m.entry(f.frame).or_insert_with(|| (f.time_s, Vec::new())).1.push(f.error_in.max(ERROR_FLOOR_IN));
    }
    m
}

fn error_vs_time(summary: &[SummaryRow], frames: &[FrameRow], subtitle: &str, base: &Path) -> Result<()> {
    let mut chart = LineChart::new(format!("Position error while walking\n{subtitle}"))
        .x_label("time (s)")
        .y_label("position error (in)")
        .log_y(true)
        .size(1200, 760);
    let names = estimators::names();
    for r in summary {
        let m = errors_by_frame(frames, r.estimator_index);
        let pts: Vec<(f64, f64)> = m.values().map(|(t, e)| (*t, quantile(e, 0.5))).collect();
        let lo: Vec<f64> = m.values().map(|(_, e)| quantile(e, 0.1)).collect();
        let hi: Vec<f64> = m.values().map(|(_, e)| quantile(e, 0.9)).collect();
        let mut s = Series::line(r.estimator.clone(), pts).band(lo, hi);
        s = if r.estimator_index == 0 {
            s.color(palette::BLACK).dash(Dash::Dashed)
        } else {
            // An estimator named by its registry name keeps its lock-in colour.
            s.category(names.iter().position(|n| *n == r.estimator).unwrap_or(names.len() + r.estimator_index))
        };
        chart = chart.series(s);
    }
    chart.save_png_and_svg(base).context(crate::RuntimeFailure)?;
    Ok(())
}

/// The built maps' window error against time, one line per estimator that builds a map.
fn map_error_vs_time(summary: &[SummaryRow], frames: &[FrameRow], subtitle: &str, base: &Path) -> Result<()> {
    let mut chart = LineChart::new(format!("Built map's error against the truth while walking\n{subtitle}"))
        .x_label("time (s)")
        .y_label("RMS error of the matched window (in)")
        .size(1200, 760);
    let names = estimators::names();
    for r in summary.iter().filter(|r| r.estimator_index != 0) {
        let mut m: BTreeMap<usize, (f64, Vec<f64>)> = BTreeMap::new();
        for f in frames.iter().filter(|f| f.estimator_index == r.estimator_index) {
            if let Some(e) = f.window_map_rms_error_in {
                m.entry(f.frame).or_insert_with(|| (f.time_s, Vec::new())).1.push(e);
            }
        }
        if m.is_empty() {
            continue;
        }
        let pts: Vec<(f64, f64)> = m.values().map(|(t, e)| (*t, quantile(e, 0.5))).collect();
        let lo: Vec<f64> = m.values().map(|(_, e)| quantile(e, 0.1)).collect();
        let hi: Vec<f64> = m.values().map(|(_, e)| quantile(e, 0.9)).collect();
        let s = Series::line(r.estimator.clone(), pts)
            .band(lo, hi)
            .category(names.iter().position(|n| *n == r.estimator).unwrap_or(names.len() + r.estimator_index));
        chart = chart.series(s);
    }
    chart.save_png_and_svg(base).context(crate::RuntimeFailure)?;
    Ok(())
}

/// Run 0's path of estimator `i`: (INS-only, corrected) points.
fn path_of(frames: &[FrameRow], i: usize) -> Vec<(f64, f64)> {
    frames.iter().filter(|f| f.run == 0 && f.estimator_index == i).map(|f| (f.est_x_in, f.est_y_in)).collect()
}

fn trajectory(
    terrain: &Terrain,
    walk: &Walk,
    frames: &[FrameRow],
    r: &SummaryRow,
    subtitle: &str,
    base: &Path,
) -> Result<()> {
    let truth: Vec<(f64, f64)> =
        frames.iter().filter(|f| f.run == 0 && f.estimator_index == 0).map(|f| (f.true_x_in, f.true_y_in)).collect();
    let ins = path_of(frames, 0);
    let corrected = path_of(frames, r.estimator_index);
    // The box around every path with a margin, clipped to the terrain.
    // The path's vertices only where the walk reaches them (a loop walked part way is drawn whole).
    let vertices: Vec<(f64, f64)> =
        if truth.len() > 1 { Vec::new() } else { walk.vertices().iter().map(|v| (v[0], v[1])).collect() };
    let all = truth.iter().chain(&ins).chain(&corrected).chain(&vertices);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in all.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let (tx0, tx1, ty0, ty1) = terrain.extent_in();
    let margin = 0.1 * (x1 - x0).max(y1 - y0).max(terrain.cell_in() * 8.0);
    let cell = terrain.cell_in();
    let col = |x: f64| (((x - tx0) / cell).floor().max(0.0) as usize).min(terrain.cols());
    let row = |y: f64| (((ty1 - y) / cell).floor().max(0.0) as usize).min(terrain.rows());
    let (c0, c1) = (col((x0 - margin).max(tx0)), col((x1 + margin).min(tx1)).max(col((x0 - margin).max(tx0)) + 1));
    let (r0, r1) = (row((y1 + margin).min(ty1)), row((y0 - margin).max(ty0)).max(row((y1 + margin).min(ty1)) + 1));
    let (c1, r1) = (c1.min(terrain.cols()), r1.min(terrain.rows()));
    let step = ((c1 - c0).max(r1 - r0)).div_ceil(MAX_SIDE).max(1);
    let (nc, nr) = ((c1 - c0).div_ceil(step), (r1 - r0).div_ceil(step));
    let mut values = Vec::with_capacity(nr * nc);
    for i in 0..nr {
        for j in 0..nc {
            values.push(terrain.cell_altitude(r0 + i * step, c0 + j * step).unwrap_or(f64::NAN));
        }
    }
    let (ex0, ex1) = (tx0 + c0 as f64 * cell, tx0 + (c0 + nc * step) as f64 * cell);
    let (ey1, ey0) = (ty1 - r0 as f64 * cell, ty1 - (r0 + nr * step) as f64 * cell);
    let plain = |pts: Vec<(f64, f64)>, color, label: &str| {
        Overlay::new(pts).color(color).marker(Marker::None).width(2).label(label.to_string())
    };
    HeatMap::new(nr, nc, values)
        .title(format!("Run 0 with {}\n{subtitle}", r.estimator))
        .extent(ex0, ex1, ey0, ey1)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("terrain altitude (in)")
        .colormap(ColorMap::Viridis)
        .overlay(plain(truth, palette::WHITE, "true"))
        .overlay(plain(ins, palette::ORANGE, "INS only"))
        .overlay(plain(corrected, palette::SKY_BLUE, &format!("corrected ({})", r.estimator)))
        .size(1100, 1000)
        .save_png_and_svg(base)
        .context(crate::RuntimeFailure)?;
    Ok(())
}
