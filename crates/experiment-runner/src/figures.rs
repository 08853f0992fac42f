//! Figures of single objects: the terrain (colour map and the thesis's
//! elevation-oblique drawing) and the criterion landscape with a search's
//! trajectory. Sweep plots live in [`crate::sweep_plots`].

use crate::trial::{TrialFrames, TrialOutcome, TrialSetup};
use anyhow::{bail, Result};
use driftlock_plots::{palette, ColorMap, HeatMap, LabelledPoint, LineDrawing, Marker, Overlay};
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

/// log10(1 + Phi) of the first frame on a window around the truth as a colour map,
/// with the search's trajectory, the truth, the INS start and the estimate.
pub fn phi_landscape(
    setup: &TrialSetup,
    frames: &TrialFrames,
    outcome: &TrialOutcome,
    estimator: &str,
    path: &Path,
) -> Result<()> {
    let truth = outcome.true_position;
    let reach = outcome
        .trajectory
        .iter()
        .map(|p| (p.position[0] - truth[0]).abs().max((p.position[1] - truth[1]).abs()))
        .fold(setup.offset_in[0].abs().max(setup.offset_in[1].abs()), f64::max);
    let half = (reach + setup.sigma_in).max(3.0 * setup.sigma_in).min(200.0).ceil();
    let n = ((2.0 * half).min(120.0) as usize) + 1;
    let step = 2.0 * half / (n - 1) as f64;
    let prepared = setup.scanner.prepare(&setup.true_pose);
    let criterion =
        setup.criterion.build(setup.map, &prepared, &frames.frames()[0], setup.true_pose.z_in, setup.dropouts);
    let mut values = Vec::with_capacity(n * n);
    for i in 0..n {
        let y = truth[1] - half + i as f64 * step;
        for j in 0..n {
            let x = truth[0] - half + j as f64 * step;
            let phi = criterion.value([x, y]).phi;
            // log10(1 + Phi): Phi spans orders of magnitude, and its valleys are the story.
            values.push(if phi.is_finite() { phi.max(0.0).ln_1p() / std::f64::consts::LN_10 } else { f64::NAN });
        }
    }
    let path_points: Vec<(f64, f64)> = outcome.trajectory.iter().map(|p| (p.position[0], p.position[1])).collect();
    HeatMap::new(n, n, values)
        .title(format!(
            "Phi ({} criterion) around the truth: {} from offset ({}, {}), sigma {} in",
            setup.criterion.name(),
            estimator,
            setup.offset_in[0],
            setup.offset_in[1],
            setup.sigma_in
        ))
        .extent_from_centers(truth[0] - half, truth[0] + half, truth[1] - half, truth[1] + half)
        .equal_aspect(true)
        .x_label("x (in)")
        .y_label("y (in)")
        .colorbar_label("log10(1 + Phi), Phi in in²")
        .colormap(ColorMap::Viridis)
        .overlay(Overlay::new(path_points).color(palette::VERMILLION).marker(Marker::Circle).width(3).label(estimator))
        .point(LabelledPoint::new(truth[0], truth[1], "truth").color(palette::SKY_BLUE).marker(Marker::Cross))
        .point(
            LabelledPoint::new(outcome.ins_position[0], outcome.ins_position[1], "INS")
                .color(palette::ORANGE)
                .marker(Marker::Square),
        )
        .point(
            LabelledPoint::new(outcome.estimate[0], outcome.estimate[1], "estimate")
                .color(palette::VERMILLION)
                .marker(Marker::Triangle),
        )
        .size(1200, 1000)
        .save(path)?;
    Ok(())
}
