//! The pictures of a walker directory, drawn from its files alone (plus
//! the terrain): `cells.png/svg` (the tracked cells against scan, the
//! thesis's Figures 10-15), `map_error.png/svg` and `map_std.png/svg`.

use anyhow::{Context, Result};
use driftlock_plots::{palette, ColorMap, HeatMap, LegendPosition, LineChart, Marker, PanelGrid, RefLine, Series};
use elevation_map::{FusedTip, MapCsvRow, TrackedSample};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use terrain_sim::Terrain;

/// A walker file's rows, typed (`cells.csv`: [`TrackedSample`], `map.csv`: [`MapCsvRow`]).
fn read<R: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<R>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    r.deserialize().map(|rec| rec.with_context(|| format!("{}: bad row", path.display()))).collect()
}

/// `map.csv` as dense altitude and variance grids (`NaN` where unobserved).
fn read_map(path: &Path, rows: usize, cols: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut alt = vec![f64::NAN; rows * cols];
    let mut var = vec![f64::NAN; rows * cols];
    for c in read::<MapCsvRow>(path)? {
        if c.row < rows && c.col < cols {
            alt[c.row * cols + c.col] = c.altitude_in;
            var[c.row * cols + c.col] = c.variance_in2;
        }
    }
    Ok((alt, var))
}

/// Draws `cells.png/svg`, `map_error.png/svg` and `map_std.png/svg` into
/// `dir` from its `cells.csv` and `map.csv`; returns (file, caption) pairs.
pub fn draw_walker_plots(dir: &Path, truth: &Terrain, subtitle: &str) -> Result<Vec<(PathBuf, String)>> {
    let samples: Vec<TrackedSample> = read(&dir.join("cells.csv"))?;
    let fused_path = dir.join("fused_tips.csv");
    let fused: Vec<FusedTip> = if fused_path.is_file() { read(&fused_path)? } else { Vec::new() };
    let mut by_cell: BTreeMap<usize, (String, Vec<&TrackedSample>)> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for s in &samples {
        if !order.contains(&s.cell) {
            order.push(s.cell.clone());
        }
        let i = order.iter().position(|c| c == &s.cell).unwrap_or(0);
        by_cell.entry(i).or_insert_with(|| (s.cell.clone(), Vec::new())).1.push(s);
    }
    let mut out = Vec::new();
    if !by_cell.is_empty() {
        let panels: Vec<LineChart> = by_cell
            .values()
            .map(|(cell, rows)| {
                let filtered: Vec<(f64, f64)> =
                    rows.iter().filter_map(|r| r.filtered_altitude_in.map(|f| (r.scan as f64, f))).collect();
                let sd: Vec<f64> = rows
                    .iter()
                    .filter(|r| r.filtered_altitude_in.is_some())
                    .map(|r| r.variance_in2.unwrap_or(0.0).sqrt())
                    .collect();
                let lo = filtered.iter().zip(&sd).map(|((_, f), s)| f - s).collect();
                let hi = filtered.iter().zip(&sd).map(|((_, f), s)| f + s).collect();
                let mine: Vec<&FusedTip> = fused.iter().filter(|f| &f.cell == cell).collect();
                let others: Vec<(f64, f64)> =
                    mine.iter().filter(|f| !f.tracked_beam).map(|f| (f.scan as f64, f.altitude_in)).collect();
                let raw: Vec<(f64, f64)> = if mine.is_empty() {
                    rows.iter().filter_map(|r| r.raw_altitude_in.map(|v| (r.scan as f64, v))).collect()
                } else {
                    mine.iter().filter(|f| f.tracked_beam).map(|f| (f.scan as f64, f.altitude_in)).collect()
                };
                let truth_alt = rows.first().map_or(f64::NAN, |r| r.true_altitude_in);
                let label = cell.replace("beam", "beam ");
                let mut chart = LineChart::new(format!("cell of {label}"))
                    .x_label("scan")
                    .y_label("altitude (in)")
                    .legend(LegendPosition::UpperRight);
                if !others.is_empty() {
                    chart = chart.series(
                        Series::points("tip fused into the cell", others)
                            .color(palette::SKY_BLUE)
                            .marker(Marker::Circle)
                            .marker_size(3)
                            .outline(false)
                            .opacity(0.55),
                    );
                }
                let own = if cell.starts_with("beam") { "the tracked beam's tip" } else { "raw measurement" };
                chart = chart.series(
                    Series::points(own, raw).color(palette::BLUE).marker(Marker::Diamond).marker_size(5).outline(false),
                );
                chart =
                    chart.series(Series::line("filtered (±1 sd)", filtered).band(lo, hi).color(palette::VERMILLION));
                if truth_alt.is_finite() {
                    chart = chart.ref_line(RefLine::horizontal(truth_alt).label("truth"));
                }
                chart
            })
            .collect();
        let n = panels.len();
        let cols = n.min(3);
        let grid = PanelGrid::new(format!("Filtered altitude against scan\n{subtitle}"), cols)
            .panels(panels)
            .share_x(true)
            .size(560 * cols as u32, 440 * n.div_ceil(cols) as u32 + 60);
        grid.save_png_and_svg(dir.join("cells"))?;
        out.push((PathBuf::from("cells.png"), "Filtered altitude of the tracked cells against scan, ±1 filter standard deviation, every tip fused into the cell (the tracked beam's own as diamonds) and the true altitude as a line (the thesis's Figures 10-15)".to_string()));
    }

    let (alt, var) = read_map(&dir.join("map.csv"), truth.rows(), truth.cols())?;
    // Crop to the observed cells, with a margin of two cells.
    let observed: Vec<(usize, usize)> = (0..truth.rows())
        .flat_map(|r| (0..truth.cols()).map(move |c| (r, c)))
        .filter(|(r, c)| !alt[r * truth.cols() + c].is_nan())
        .collect();
    if observed.is_empty() {
        return Ok(out);
    }
    let r0 = observed.iter().map(|p| p.0).min().unwrap_or(0).saturating_sub(2);
    let r1 = (observed.iter().map(|p| p.0).max().unwrap_or(0) + 3).min(truth.rows());
    let c0 = observed.iter().map(|p| p.1).min().unwrap_or(0).saturating_sub(2);
    let c1 = (observed.iter().map(|p| p.1).max().unwrap_or(0) + 3).min(truth.cols());
    let (nr, nc) = (r1 - r0, c1 - c0);
    let crop = |f: &dyn Fn(usize, usize) -> f64| -> Vec<f64> {
        (r0..r1).flat_map(|r| (c0..c1).map(move |c| (r, c))).map(|(r, c)| f(r, c)).collect()
    };
    let err = crop(&|r, c| alt[r * truth.cols() + c] - truth.cell_altitude_raw(r, c));
    let sd = crop(&|r, c| var[r * truth.cols() + c].sqrt());
    let cell = truth.cell_in();
    let (x_min, x_max) = (truth.x0_in() + c0 as f64 * cell, truth.x0_in() + c1 as f64 * cell);
    let (y_max, y_min) = (truth.y0_in() - r0 as f64 * cell, truth.y0_in() - r1 as f64 * cell);
    let max_err = err.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-6);
    HeatMap::new(nr, nc, err)
        .title(format!("Filtered altitude error (map − truth)\n{subtitle}"))
        .extent(x_min, x_max, y_min, y_max)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("error (in)")
        .colormap(ColorMap::RdBu)
        .value_range(-max_err, max_err)
        .size(1100, 900)
        .save_png_and_svg(dir.join("map_error"))?;
    out.push((
        PathBuf::from("map_error.png"),
        "Altitude error of the filtered map against the truth over the observed cells (grey: never observed)"
            .to_string(),
    ));
    HeatMap::new(nr, nc, sd)
        .title(format!("Filter standard deviation\n{subtitle}"))
        .extent(x_min, x_max, y_min, y_max)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("standard deviation (in)")
        .colormap(ColorMap::Viridis)
        .size(1100, 900)
        .save_png_and_svg(dir.join("map_std"))?;
    out.push((
        PathBuf::from("map_std.png"),
        "Standard deviation of the filtered altitude, sqrt(P), over the observed cells".to_string(),
    ));
    Ok(out)
}
