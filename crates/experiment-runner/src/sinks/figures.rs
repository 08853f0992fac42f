//! Figures of single objects: the terrain as a colour map and as the
//! thesis's elevation-oblique drawing. The criterion landscape of
//! `driftlock estimate --plot` lives with that command; sweep and walker
//! plots with their kinds.

use anyhow::{bail, Result};
use driftlock_plots::{palette, ColorMap, HeatMap, LineDrawing};
use std::path::{Path, PathBuf};
use terrain_sim::Terrain;

/// Fails unless `path` ends in `.png` or `.svg` (checked before any work).
pub fn check_plot_path(path: &Path) -> Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") | Some("svg") => Ok(()),
        _ => bail!("plot file {}: the extension must be .png or .svg", path.display()),
    }
}

/// `dir/name.ext` -> `dir/name{suffix}.ext`.
pub fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!("{stem}{suffix}.{ext}"))
}

fn describe(t: &Terrain) -> String {
    let params: Vec<String> = t
        .params()
        .iter()
        .filter(|p| p.name.starts_with("rand") || p.name == "seed")
        .map(|p| format!("{}={}", p.name, p.value))
        .collect();
    if params.is_empty() {
        t.name().to_string()
    } else {
        format!("{} ({})", t.name(), params.join(", "))
    }
}

/// The terrain as a colour map: x and y in inches, altitude colour bar.
pub fn terrain_map(t: &Terrain, path: &Path) -> Result<()> {
    let (x0, x1, y0, y1) = t.extent_in();
    HeatMap::new(t.rows(), t.cols(), t.altitudes().to_vec())
        .title(format!("Terrain {}: {} x {} cells of {} in", describe(t), t.rows(), t.cols(), t.cell_in()))
        .extent(x0, x1, y0, y1)
        .rows_top_down(true)
        .equal_aspect(true)
        .x_label("x, forward (in)")
        .y_label("y, right (in)")
        .colorbar_label("altitude (in)")
        .colormap(ColorMap::Viridis)
        .size(1200, 1000)
        .save(path)?;
    Ok(())
}

/// The thesis's elevation-oblique line drawing (Eqs. 4.1-4.4, Figure 3):
/// `u = x + 0.5 d`, `v = altitude + 0.5 d` with `d = -y` the depth into the
/// picture, so lengths in vertical x-z planes are kept and depth is
/// foreshortened by 0.707. Lines run along rows and columns, at most about
/// 64 of each.
pub fn terrain_oblique(t: &Terrain, path: &Path) -> Result<()> {
    let (x0, _, _, y1) = t.extent_in();
    let c = t.cell_in();
    let stride_r = t.rows().div_ceil(64).max(1);
    let stride_c = t.cols().div_ceil(64).max(1);
    let project = |k: usize, l: usize| -> Option<(f64, f64)> {
        let a = t.cell_altitude(k, l)?;
        let x = x0 + (l as f64 + 0.5) * c - x0;
        let d = (k as f64 + 0.5) * c + (y1 - t.y0_in());
        Some((x + 0.5 * d, a + 0.5 * d))
    };
    let mut lines = Vec::new();
    let mut push_runs = |pts: Vec<Option<(f64, f64)>>| {
        let mut run = Vec::new();
        for p in pts {
            match p {
                Some(p) => run.push(p),
                None if run.len() > 1 => lines.push(std::mem::take(&mut run)),
                None => run.clear(),
            }
        }
        if run.len() > 1 {
            lines.push(run);
        }
    };
    for k in (0..t.rows()).step_by(stride_r) {
        push_runs((0..t.cols()).map(|l| project(k, l)).collect());
    }
    for l in (0..t.cols()).step_by(stride_c) {
        push_runs((0..t.rows()).map(|k| project(k, l)).collect());
    }
    LineDrawing::new(format!("Terrain {}: elevation-oblique view (thesis Eqs. 4.1-4.4)", describe(t)))
        .polylines(lines)
        .color(palette::BLUE)
        .width(1)
        .axes(true)
        .equal_aspect(true)
        .x_label("u = x + 0.5 depth (in)")
        .y_label("v = altitude + 0.5 depth (in)")
        .save(path)?;
    Ok(())
}
