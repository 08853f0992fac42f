//! `summary.csv`, plots and `report.md` of a walk directory, all derived
//! from its rows, so `driftlock plot DIR` redraws them.

use super::plots;
use super::row::{FrameRow, WalkRow};
use super::spec::WalkSpec;
use crate::exec::output::write_atomic;
use crate::exec::table;
use crate::sinks::pct;
use crate::sinks::stats::quantile;
use anyhow::Result;
use estimators::uncertainty::nees_mean_band;
use navigation::Walk;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use terrain_sim::csv_float as fmt;
use terrain_sim::Terrain;

/// Which share of the frames is "early" and "late" for the boundedness columns.
pub const WINDOW_FRACTION: f64 = 0.1;

/// One row of `summary.csv`: one estimator over every run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// Estimator index (0: INS only).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Runs.
    pub runs: usize,
    /// Median over runs of the final error, inches.
    #[serde(with = "fmt::float")]
    pub median_final_error_in: f64,
    /// Median over runs of the largest error, inches.
    #[serde(with = "fmt::float")]
    pub median_max_error_in: f64,
    /// Fraction of runs that diverged (final error above the threshold).
    #[serde(with = "fmt::float")]
    pub divergence_rate: f64,
    /// Fraction of all frames locked in.
    #[serde(with = "fmt::float")]
    pub locked_fraction: f64,
    /// Median over the runs that locked of the time to the first lock, seconds (empty: none locked).
    #[serde(with = "fmt::float::opt")]
    pub median_first_lock_s: Option<f64>,
    /// 95th percentile of the error over runs and the first tenth of the frames, inches.
    #[serde(with = "fmt::float")]
    pub p95_error_early_in: f64,
    /// 95th percentile of the error over runs and the last tenth of the frames, inches.
    #[serde(with = "fmt::float")]
    pub p95_error_late_in: f64,
    /// Criterion evaluations per frame.
    #[serde(with = "fmt::float")]
    pub evaluations_per_frame: f64,
    /// Built map: median over runs of the map's RMS error against the truth at the end, inches (empty: stored map).
    #[serde(with = "fmt::float::opt")]
    pub median_map_rms_error_in: Option<f64>,
    /// Built map: median over runs of the map's mean error (vertical drift) at the end, inches.
    #[serde(with = "fmt::float::opt")]
    pub median_map_mean_error_in: Option<f64>,
    /// Locked-in frames (over every run) whose estimate has a covariance: the NEES sample.
    pub nees_frames: u64,
    /// Mean NEES over those frames (empty: none).
    #[serde(with = "fmt::float::opt")]
    pub mean_nees: Option<f64>,
    /// Lower end of the 95% band of a consistent 2-D estimator's mean NEES
    /// over that many independent frames (chi-square with 2n degrees of freedom).
    #[serde(with = "fmt::float::opt")]
    pub nees_band_lo: Option<f64>,
    /// Upper end of the band.
    #[serde(with = "fmt::float::opt")]
    pub nees_band_hi: Option<f64>,
}

/// The summary, one row per estimator in experiment order.
pub fn summarise(rows: &[WalkRow], frames: &[FrameRow]) -> Vec<SummaryRow> {
    let mut by_est: BTreeMap<usize, Vec<&WalkRow>> = BTreeMap::new();
    for r in rows {
        by_est.entry(r.estimator_index).or_default().push(r);
    }
    let n_frames = frames.iter().map(|f| f.frame + 1).max().unwrap_or(0);
    let window = ((n_frames as f64 * WINDOW_FRACTION).ceil() as usize).max(1);
    by_est
        .into_iter()
        .map(|(i, runs)| {
            let mine: Vec<&FrameRow> = frames.iter().filter(|f| f.estimator_index == i).collect();
            let errors_in = |keep: &dyn Fn(usize) -> bool| -> Vec<f64> {
                mine.iter().filter(|f| keep(f.frame)).map(|f| f.error_in).collect()
            };
            let early = errors_in(&|k| k < window);
            let late = errors_in(&|k| k + window >= n_frames);
            let med = |v: Vec<f64>| quantile(&v, 0.5);
            let total_frames: usize = runs.iter().map(|r| r.frames).sum();
            let locked: f64 = runs.iter().map(|r| r.locked_fraction * r.frames as f64).sum();
            let first: Vec<f64> = runs.iter().filter_map(|r| r.first_lock_s).collect();
            let opt_median = |v: Vec<f64>| (!v.is_empty()).then(|| quantile(&v, 0.5));
            let map_rms = opt_median(runs.iter().filter_map(|r| r.map_rms_error_in).collect());
            let map_mean = opt_median(runs.iter().filter_map(|r| r.map_mean_error_in).collect());
            // As the lock-in kind's uncertainty table: only locked-in estimates, a false fix is not averaged in.
            let nees: Vec<f64> = mine.iter().filter(|f| f.locked_in).filter_map(|f| f.nees).collect();
            let band = (!nees.is_empty()).then(|| nees_mean_band(nees.len(), 2, 0.95));
            SummaryRow {
                estimator_index: i,
                estimator: runs[0].estimator.clone(),
                runs: runs.len(),
                median_final_error_in: med(runs.iter().map(|r| r.final_error_in).collect()),
                median_max_error_in: med(runs.iter().map(|r| r.max_error_in).collect()),
                divergence_rate: runs.iter().filter(|r| r.diverged).count() as f64 / runs.len() as f64,
                locked_fraction: if total_frames > 0 { locked / total_frames as f64 } else { 0.0 },
                median_first_lock_s: (!first.is_empty()).then(|| quantile(&first, 0.5)),
                p95_error_early_in: if early.is_empty() { 0.0 } else { quantile(&early, 0.95) },
                p95_error_late_in: if late.is_empty() { 0.0 } else { quantile(&late, 0.95) },
                evaluations_per_frame: if total_frames > 0 {
                    runs.iter().map(|r| r.evaluations as f64).sum::<f64>() / total_frames as f64
                } else {
                    0.0
                },
                median_map_rms_error_in: map_rms,
                median_map_mean_error_in: map_mean,
                nees_frames: nees.len() as u64,
                mean_nees: (!nees.is_empty()).then(|| nees.iter().sum::<f64>() / nees.len() as f64),
                nees_band_lo: band.map(|b| b.0),
                nees_band_hi: band.map(|b| b.1),
            }
        })
        .collect()
}

/// Writes `summary.csv`, `plots/` and `report.md` from the complete tables.
pub fn write_outputs(
    dir: &Path,
    spec: &WalkSpec,
    terrain: &Terrain,
    walk: &Walk,
    rows: &[WalkRow],
    frames: &[FrameRow],
) -> Result<()> {
    let summary = summarise(rows, frames);
    table::write_all(&dir.join("summary.csv"), &table::struct_header::<SummaryRow>(), &summary)?;
    let subtitle = format!(
        "{} terrain ({} map), {} path at {} in/s, {} frames at {} Hz, sigma {} in, {} run(s)",
        spec.terrain.text,
        spec.map.name(),
        spec.trajectory_label,
        spec.speed_in_s,
        spec.frames,
        spec.scan_rate_hz,
        spec.sigma_in,
        spec.runs
    );
    let figures = plots::draw_all(dir, terrain, walk, &summary, frames, &subtitle)?;
    let mut report = format!("# {}\n\n{}\n\n", spec.header.name, spec.header.description);
    let ins = &spec.ins;
    let _ = writeln!(
        report,
        "Walk: `{}` terrain; map {}; `{}` path, {} in/s, {} frames at {} Hz, {} ({:.0} s, {:.0} in walked), z = {} in, {} attitude; {} pattern, {} ranging, {} noise, {} criterion; INS sigma {} in. \
         INS errors: initial offset {:?} in, velocity random walk {} in/sqrt(s), velocity bias {:?} in/s, heading error {} deg drifting {} deg/h. \
         {} run(s), seed {}. Locked = error within {} in on each axis; diverged = final error above {} in.\n",
        spec.terrain.text,
        match spec.map {
            super::spec::MapMode::Stored => "stored (the terrain itself)".to_string(),
            super::spec::MapMode::Built => format!(
                "built while walking by each estimator (the listing's filter, fused at its corrected positions, matched within {} cells, cells observed at least {} time(s), {})",
                spec.map_window_cells,
                spec.min_observations,
                match spec.built_weighting {
                    navigation::BuiltWeighting::None => "every matched cell alike",
                    navigation::BuiltWeighting::Variance => "residuals weighted by the inverse of the cells' filtered variance",
                }
            ),
        },
        spec.trajectory_label,
        spec.speed_in_s,
        spec.frames,
        spec.scan_rate_hz,
        match spec.mode {
            navigation::WalkMode::Continuous => "walking continuously".to_string(),
            navigation::WalkMode::StopAndScan { frame_time_s } =>
                format!("stopping {frame_time_s} s at each frame to scan (stop-and-scan)"),
        },
        walk.time_s(spec.frames - 1),
        walk.distance_in(spec.frames - 1),
        spec.z_in,
        match spec.attitude {
            navigation::AttitudeMode::Fixed => "fixed level",
            navigation::AttitudeMode::Slope => "slope (pitch and roll from the terrain under the vehicle)",
        },
        spec.world.pattern.text,
        spec.world.ranging.name(),
        spec.world.noise.name(),
        spec.criterion.name(),
        spec.sigma_in,
        ins.initial_offset_in,
        ins.random_walk_in_per_sqrt_s,
        ins.velocity_bias_in_s,
        ins.heading_error_deg,
        ins.heading_drift_deg_per_h,
        spec.runs,
        spec.header.seed,
        spec.tolerance_in,
        spec.divergence_in
    );
    report += &summary_table(&summary, rows);
    report += &bounded_section(&summary, frames);
    report += &map_section(&summary);
    report += &nees_section(&summary);
    for (png, caption) in figures {
        let _ = writeln!(
            report,
            "\n![{caption}]({})\n\n*{caption}.* ([SVG]({}))",
            png.display(),
            png.with_extension("svg").display()
        );
    }
    write_atomic(&dir.join("report.md"), report.as_bytes())
}

/// The per-estimator table (the wall time per frame from `walks.csv`).
pub fn summary_table(summary: &[SummaryRow], rows: &[WalkRow]) -> String {
    let mut s = String::from(
        "| estimator | runs | median final error (in) | median max error (in) | divergence rate | frames locked | median first lock (s) | p95 error, first 10% (in) | p95 error, last 10% (in) | evaluations per frame | ms per frame |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in summary {
        let ms: Vec<f64> = rows
            .iter()
            .filter(|w| w.estimator_index == r.estimator_index && w.frames > 0)
            .map(|w| w.wall_ms / w.frames as f64)
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {} | {} | {} | {:.2} | {:.2} | {:.0} | {:.3} |",
            r.estimator,
            r.runs,
            r.median_final_error_in,
            r.median_max_error_in,
            pct(r.divergence_rate),
            pct(r.locked_fraction),
            r.median_first_lock_s.map_or("-".to_string(), |v| format!("{v:.1}")),
            r.p95_error_early_in,
            r.p95_error_late_in,
            r.evaluations_per_frame,
            quantile(&ms, 0.5)
        );
    }
    s
}

/// The built maps' error against the truth (nothing with a stored map).
fn map_section(summary: &[SummaryRow]) -> String {
    let built: Vec<&SummaryRow> = summary.iter().filter(|r| r.median_map_rms_error_in.is_some()).collect();
    if built.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\nThe maps built while walking against the truth at the end (medians over runs; observed cells only; while walking, per frame, the window each frame was matched against: `window_map_*` in `frames.csv` and the map error figure):\n\n| estimator | map RMS error (in) | map mean error (in) |\n|---|---:|---:|\n",
    );
    for r in built {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} |",
            r.estimator,
            r.median_map_rms_error_in.unwrap_or(0.0),
            r.median_map_mean_error_in.unwrap_or(0.0)
        );
    }
    s
}

/// How sure the corrections say they are: the mean NEES per estimator
/// over its locked-in frames with a covariance, against the 95% band of a
/// consistent estimator (nothing when no estimator gives a covariance).
fn nees_section(summary: &[SummaryRow]) -> String {
    let with: Vec<&SummaryRow> = summary.iter().filter(|r| r.nees_frames > 0).collect();
    if with.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\nHow sure the corrections are: the mean NEES (the true error squared under the estimate's covariance) over the locked-in frames of every run whose estimate has a covariance, against the 95% band of a consistent 2-D estimator's mean over that many independent frames (chi-square with 2n degrees of freedom; the frames of one run are correlated, so the true band is wider). Per frame: `cov_*_in2` and `nees` in `frames.csv`.\n\n| estimator | frames with a covariance | mean NEES [95% band] |\n|---|---:|---|\n",
    );
    for r in with {
        let cell = match (r.mean_nees, r.nees_band_lo, r.nees_band_hi) {
            (Some(m), Some(lo), Some(hi)) => {
                let verdict = if m < lo {
                    " (pessimistic)"
                } else if m > hi {
                    " (overconfident)"
                } else {
                    " (consistent)"
                };
                format!("{} [{lo:.2}, {hi:.2}]{verdict}", nees_text(m))
            }
            _ => "-".to_string(),
        };
        let _ = writeln!(s, "| {} | {} | {} |", r.estimator, r.nees_frames, cell);
    }
    s
}

/// A mean NEES for the report: two decimals, or three significant digits
/// in scientific notation from 10^4 on (a collapsed covariance gives
/// values with hundreds of digits).
fn nees_text(m: f64) -> String {
    if m.abs() < 1e4 {
        format!("{m:.2}")
    } else {
        format!("{m:.2e}")
    }
}

/// Which estimators keep the error bounded: the late 95th percentile no
/// more than twice the early one plus the lock tolerance, while the
/// INS-only error grows; and where each is worst (its largest error over
/// every run and frame, the first such frame).
fn bounded_section(summary: &[SummaryRow], frames: &[FrameRow]) -> String {
    let Some(ins) = summary.iter().find(|r| r.estimator_index == 0) else { return String::new() };
    let mut s = format!(
        "\nINS only: the 95th percentile of the error goes from {:.2} in (first 10% of frames) to {:.2} in (last 10%).\n\n",
        ins.p95_error_early_in, ins.p95_error_late_in
    );
    for r in summary.iter().filter(|r| r.estimator_index != 0) {
        let bounded =
            r.p95_error_late_in <= 2.0 * r.p95_error_early_in.max(1.0) && r.p95_error_late_in < ins.p95_error_late_in;
        let worst = frames
            .iter()
            .filter(|f| f.estimator_index == r.estimator_index)
            .fold(None::<&FrameRow>, |w, f| match w {
                Some(w) if w.error_in >= f.error_in => Some(w),
                _ => Some(f),
            })
            .map_or(String::new(), |w| {
                format!(
                    "; worst {:.2} in, run {} frame {} ({:.1} s, at ({:.0}, {:.0}) in)",
                    w.error_in, w.run, w.frame, w.time_s, w.true_x_in, w.true_y_in
                )
            });
        let _ = writeln!(
            s,
            "- `{}`: {} (95th percentile {:.2} in early, {:.2} in late; divergence rate {}{worst}).",
            r.estimator,
            if bounded { "bounded" } else { "not bounded" },
            r.p95_error_early_in,
            r.p95_error_late_in,
            pct(r.divergence_rate)
        );
    }
    s + "\n(Bounded: the late 95th percentile at most twice the early one, or 2 in, and below the INS-only one.)\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounded_section_names_each_estimators_worst_frame() {
        let frame = |e: usize, run: u64, k: usize, error_in: f64| FrameRow {
            estimator_index: e,
            estimator: if e == 0 { "none".into() } else { "grid".into() },
            run,
            frame: k,
            time_s: k as f64 / 2.0,
            true_x_in: 100.0 + k as f64,
            true_y_in: -50.0,
            error_in,
            ..Default::default()
        };
        let frames = vec![
            frame(0, 0, 0, 1.0),
            frame(0, 0, 1, 9.0),
            frame(1, 0, 0, 0.5),
            frame(1, 0, 1, 4.0),
            frame(1, 1, 0, 0.5),
            frame(1, 1, 1, 13.0),
            frame(1, 1, 2, 13.0),
        ];
        let rows: Vec<WalkRow> = [(0, 0), (1, 0), (1, 1)]
            .iter()
            .map(|&(e, run)| {
                let mine: Vec<FrameRow> =
                    frames.iter().filter(|f| f.estimator_index == e && f.run == run).cloned().collect();
                super::super::row::walk_row(run, 1, &mine, 36.0)
            })
            .collect();
        let section = bounded_section(&summarise(&rows, &frames), &frames);
        assert!(section.contains("; worst 13.00 in, run 1 frame 1 (0.5 s, at (101, -50) in))."), "{section}");
        assert!(section.starts_with("\nINS only: the 95th percentile"), "{section}");
    }

    #[test]
    fn the_mean_nees_counts_locked_frames_with_a_covariance_and_has_the_chi_square_band() {
        let frame = |e: usize, k: usize, nees: Option<f64>, locked: bool| FrameRow {
            estimator_index: e,
            estimator: if e == 0 { "none".into() } else { "grid".into() },
            frame: k,
            nees,
            locked_in: locked,
            ..Default::default()
        };
        let frames = vec![
            frame(0, 0, None, true),
            frame(1, 0, Some(1.0), true),
            frame(1, 1, Some(3.0), true),
            frame(1, 2, Some(100.0), false),
            frame(1, 3, None, true),
        ];
        let rows: Vec<WalkRow> = (0..2)
            .map(|e| {
                super::super::row::walk_row(
                    0,
                    1,
                    &frames.iter().filter(|f| f.estimator_index == e).cloned().collect::<Vec<_>>(),
                    36.0,
                )
            })
            .collect();
        let summary = summarise(&rows, &frames);
        assert_eq!((summary[0].nees_frames, summary[0].mean_nees), (0, None));
        assert_eq!((summary[1].nees_frames, summary[1].mean_nees), (2, Some(2.0)));
        let (lo, hi) = nees_mean_band(2, 2, 0.95);
        assert_eq!((summary[1].nees_band_lo, summary[1].nees_band_hi), (Some(lo), Some(hi)));
        let section = nees_section(&summary);
        assert!(section.contains(&format!("| grid | 2 | 2.00 [{lo:.2}, {hi:.2}] (consistent) |")), "{section}");
        assert!(!section.contains("| none |"), "{section}");
        assert_eq!(
            (nees_text(2.0), nees_text(9999.0), nees_text(3.6e95)),
            ("2.00".into(), "9999.00".into(), "3.60e95".into())
        );
    }
}
