//! The walker of `elevation-map` run from a `mapping` experiment or from
//! `driftlock map`: its files (`cells.csv`, `summary.json`, `scans.csv`,
//! `map.csv`), its pictures and its report; and the stored maps that
//! lock-in sweeps match against (`map = "truth"` or `"built:N"`).
//!
//! Pictures and the report are drawn from the files alone (plus the
//! terrain, rebuilt from the config), so `driftlock plot DIR` can redraw
//! them without fusing again.

use crate::config::{pose_from_vec, MappingConfig};
use crate::manifest::{experiment_hash, Manifest};
use crate::run::{prepare_dir, scanner_and_noise, LoadedExperiment, RunOptions};
use crate::trial::mix_seed;
use anyhow::{bail, Context, Result};
use driftlock_plots::{palette, ColorMap, HeatMap, LegendPosition, LineChart, Marker, PanelGrid, RefLine, Series};
use elevation_map::{
    run_walker, run_walker_with, ElevationMapParams, TrackedCell, UnobservedCells, VarianceModel, WalkerConfig,
    WalkerResult,
};
use estimators::{CriterionKind, DropoutPolicy, Estimator, EstimatorConfig, SearchInput};
use serde_json::json;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain, TerrainSpec};

/// The thesis's figures for the stationary walker (Chapter V B.1): final
/// filtered error at the cells of beams 61, 204 and 336, inches, and the raw
/// altitude scatter (standard deviation), inches.
pub const THESIS_STATIONARY: ([(usize, f64); 3], f64) = ([(61, 0.25), (204, 1.1), (336, 0.25)], 2.95);

/// Parses a tracked cell: `beam:N`, `beamN`, `N` (1-based beam number) or `ROW:COL`.
pub fn parse_cell(text: &str) -> Result<TrackedCell> {
    let t = text.trim();
    let t = t.strip_prefix("beam:").map(|n| format!("beam{n}")).unwrap_or_else(|| t.to_string());
    TrackedCell::parse(&t).map_err(anyhow::Error::msg)
}

/// The filter: the variance model's preset (`listing` and `text` as the
/// thesis ran and wrote them, without a gate; `propagated` with the
/// corrected defaults, a 2.5-sigma gate), with `gate` overriding the preset's
/// gate (0 = off).
pub fn map_params(variance: &str, gate: Option<f64>) -> Result<ElevationMapParams> {
    let model = VarianceModel::parse(variance).map_err(anyhow::Error::msg)?;
    let params = match model {
        VarianceModel::Listing => ElevationMapParams::listing(),
        VarianceModel::Text => ElevationMapParams::text(),
        VarianceModel::Propagated => ElevationMapParams::new(),
    };
    let params = match gate {
        None => params,
        Some(g) => params.gate_sigma((g > 0.0).then_some(g)),
    };
    params.check_ref().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(params)
}

/// The estimator that corrects a moving walker's pose before each fusion.
pub struct Correction {
    /// Its configuration (for the report).
    pub config: EstimatorConfig,
    /// The built estimator.
    pub estimator: Box<dyn Estimator>,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Criterion.
    pub criterion: CriterionKind,
}

/// A walker run, fully built.
pub struct MappingSetup {
    /// The terrain scanned (and the pre-stored map a correction matches against).
    pub truth: Terrain,
    /// The walker.
    pub walker: WalkerConfig,
    /// Pose correction before fusion, if any.
    pub correction: Option<Correction>,
    /// Variance model name.
    pub variance: String,
    /// The gate in sigmas (`None` = off).
    pub gate: Option<f64>,
}

impl MappingSetup {
    /// Builds a walker from its parts and checks it.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        truth: Terrain,
        scanner: &Scanner,
        noise: RangeNoise,
        pose: Pose,
        scans: usize,
        variance: &str,
        gate: Option<f64>,
        cells: &[TrackedCell],
        seed: u64,
    ) -> Result<Self> {
        let map = map_params(variance, gate)?;
        let gate = map.check_ref().map_err(|e| anyhow::anyhow!("{e}"))?.gate_sigma();
        let walker = WalkerConfig {
            pattern: scanner.pattern.name().to_string(),
            ranging: scanner.ranging,
            max_range_in: scanner.max_range_in,
            true_pose: pose,
            scans,
            noise,
            seed,
            map,
            tracked: cells.to_vec(),
            ..WalkerConfig::default()
        };
        walker.check().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(MappingSetup { truth, walker, correction: None, variance: variance.to_string(), gate })
    }

    /// A mapping experiment's walker.
    pub fn from_config(c: &MappingConfig) -> Result<Self> {
        let truth = TerrainSpec::parse(&c.terrain)?.build().context("`terrain`")?;
        let (scanner, noise) = scanner_and_noise(&c.world)?;
        let pose = pose_from_vec(&c.pose).context("`pose`")?;
        let cells = c.cells.iter().map(|s| parse_cell(s)).collect::<Result<Vec<_>>>().context("`cells`")?;
        let mut setup = MappingSetup::new(
            truth,
            &scanner,
            noise,
            pose,
            c.scans as usize,
            &c.variance,
            c.gate,
            &cells,
            c.header.seed,
        )?;
        setup.walker.step_in = c.step_in;
        setup.walker.ins_offset_in = c.ins_offset_in;
        if let Some(k) = &c.correction {
            let config = EstimatorConfig::parse(&k.estimator).context("`correction.estimator`")?;
            let estimator = config.build().context("`correction.estimator`")?;
            setup.correction = Some(Correction { config, estimator, sigma_in: k.sigma_in, criterion: k.criterion });
        }
        Ok(setup)
    }

    /// Runs the walker: believing the INS pose, or the estimate of the correction.
    pub fn run(&self) -> Result<WalkerResult> {
        self.run_walker(&self.walker)
    }

    /// Runs this setup's walker from another true pose with another seed.
    pub fn run_at(&self, pose: Pose, seed: u64) -> Result<WalkerResult> {
        let walker = WalkerConfig { true_pose: pose, seed, ..self.walker.clone() };
        self.run_walker(&walker)
    }

    fn run_walker(&self, walker: &WalkerConfig) -> Result<WalkerResult> {
        let result = match &self.correction {
            None => run_walker(walker, &self.truth),
            Some(corr) => {
                let mut last: Option<[f64; 2]> = None;
                let step = walker.step_in;
                let seed = walker.seed;
                run_walker_with(walker, &self.truth, |ctx| {
                    let start = match last {
                        None => [ctx.ins_pose.x_in, ctx.ins_pose.y_in],
                        Some(p) => [p[0] + step[0], p[1] + step[1]],
                    };
                    // The attitude is known; rays are relative to the position.
                    let prepared = ctx.scanner.prepare(&ctx.ins_pose);
                    let criterion = corr.criterion.build(
                        &self.truth,
                        &prepared,
                        ctx.ranges,
                        ctx.ins_pose.z_in,
                        DropoutPolicy::default(),
                    );
                    let input = SearchInput {
                        criterion: criterion.as_ref(),
                        start,
                        sigma_in: corr.sigma_in,
                        seed: mix_seed(seed, ctx.frame_index),
                    };
                    let position = corr.estimator.estimate(&input).map(|e| e.position).unwrap_or(start);
                    last = Some(position);
                    ctx.ins_pose.with_xy(position[0], position[1])
                })
            }
        };
        result.map_err(|e| anyhow::anyhow!("{e}"))
    }
}

/// The stored map a lock-in sweep matches against: `truth` (the terrain
/// itself, the thesis's pre-stored map) or `built:N` (N stationary scans at
/// the true pose fused with the listing's filter, unobserved cells read as
/// altitude 0 as the thesis's no-pre-stored-map run initialised them).
pub fn stored_map(
    spec: &str,
    truth: &Terrain,
    scanner: &Scanner,
    noise: &RangeNoise,
    pose: &Pose,
    seed: u64,
) -> Result<Terrain> {
    if spec == "truth" {
        return Ok(truth.clone());
    }
    let n: usize = spec
        .strip_prefix("built:")
        .and_then(|n| n.parse().ok())
        .with_context(|| format!("map `{spec}`: must be truth or built:N"))?;
    let setup =
        MappingSetup::new(truth.clone(), scanner, *noise, *pose, n, "listing", None, &[], mix_seed(seed, 0x006d_6170))?;
    Ok(setup.run()?.map.to_terrain(UnobservedCells::Zero))
}

/// Writes the walker's files into `dir`: `cells.csv`, `scans.csv`,
/// `map.csv` and `summary.json`, each atomically.
pub fn write_walker_files(dir: &Path, setup: &MappingSetup, result: &WalkerResult) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = |f: &dyn Fn(&mut Vec<u8>) -> Result<(), elevation_map::ElevationMapError>| -> Result<Vec<u8>> {
        let mut buf = Vec::new();
        f(&mut buf).map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(buf)
    };
    crate::output::write_atomic(&dir.join("cells.csv"), &csv(&|b| result.write_tracked_csv(b))?)?;
    crate::output::write_atomic(&dir.join("scans.csv"), &csv(&|b| result.write_scans_csv(b))?)?;
    crate::output::write_atomic(&dir.join("map.csv"), &csv(&|b| result.map.write_csv(b))?)?;
    let stats = |s: &elevation_map::ErrorStats| json!({"count": s.count, "mean_in": s.mean_in, "std_in": s.std_in, "rms_in": s.rms_in, "max_abs_in": s.max_abs_in});
    let w = &setup.walker;
    let doc = json!({
        "scans": w.scans,
        "terrain": setup.truth.name(),
        "pose": [w.true_pose.x_in, w.true_pose.y_in, w.true_pose.z_in, w.true_pose.azimuth_deg, w.true_pose.elevation_deg, w.true_pose.roll_deg],
        "step_in": w.step_in,
        "ins_offset_in": w.ins_offset_in,
        "pattern": w.pattern,
        "ranging": w.ranging.name(),
        "noise": w.noise.kind.name(),
        "seed": w.seed,
        "variance": setup.variance,
        "gate_sigma": setup.gate,
        "correction": setup.correction.as_ref().map(|c| json!({"estimator": c.config.name(), "params": c.config, "sigma_in": c.sigma_in, "criterion": c.criterion.name()})),
        "tracked": result.tracked.iter().map(|t| json!({
            "cell": t.cell, "row": t.row, "col": t.col, "beam": t.beam,
            "elevation_deg": t.elevation_deg, "azimuth_deg": t.azimuth_deg,
            "true_altitude_in": t.true_altitude_in, "final_altitude_in": t.final_altitude_in,
            "final_error_in": t.final_error_in, "final_variance_in2": t.final_variance_in2,
            "count": t.count, "raw_error": stats(&t.raw),
        })).collect::<Vec<_>>(),
        "raw_altitude_error": stats(&result.raw_scatter),
        "map_error": {
            "observed_cells": result.map_error.count,
            "mean_in": result.map_error.mean_in,
            "bias_in": result.map_error.mean_in,
            "rms_in": result.map_error.rms_in,
            "max_abs_in": result.map_error.max_abs_in,
        },
        "final_believed_position": result.scans.last().map(|s| [s.believed_pose.x_in, s.believed_pose.y_in]),
        "final_true_position": result.scans.last().map(|s| [s.true_pose.x_in, s.true_pose.y_in]),
    });
    crate::output::write_atomic(&dir.join("summary.json"), (serde_json::to_string_pretty(&doc)? + "\n").as_bytes())
}

/// One row of `cells.csv`.
struct CellSample {
    scan: f64,
    cell: String,
    filtered: Option<f64>,
    variance: Option<f64>,
    truth: f64,
    raw: Option<f64>,
}

fn read_cells(path: &Path) -> Result<Vec<CellSample>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let opt = |s: &str| s.parse::<f64>().ok();
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.with_context(|| format!("{}: bad row", path.display()))?;
        out.push(CellSample {
            scan: opt(&rec[0]).unwrap_or(f64::NAN),
            cell: rec[1].to_string(),
            filtered: opt(&rec[4]),
            variance: opt(&rec[5]),
            truth: opt(&rec[6]).unwrap_or(f64::NAN),
            raw: opt(&rec[7]),
        });
    }
    Ok(out)
}

/// `map.csv` as dense altitude and variance grids (`NaN` where unobserved).
fn read_map(path: &Path, rows: usize, cols: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut alt = vec![f64::NAN; rows * cols];
    let mut var = vec![f64::NAN; rows * cols];
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    for rec in r.records() {
        let rec = rec.with_context(|| format!("{}: bad row", path.display()))?;
        let (row, col): (usize, usize) = (rec[0].parse()?, rec[1].parse()?);
        if row < rows && col < cols {
            alt[row * cols + col] = rec[2].parse()?;
            var[row * cols + col] = rec[3].parse()?;
        }
    }
    Ok((alt, var))
}

/// Draws `cells.png/svg`, `map_error.png/svg` and `map_std.png/svg` into
/// `dir` from its `cells.csv` and `map.csv`; returns (file, caption) pairs.
pub fn draw_walker_plots(dir: &Path, truth: &Terrain, subtitle: &str) -> Result<Vec<(PathBuf, String)>> {
    let samples = read_cells(&dir.join("cells.csv"))?;
    let mut by_cell: BTreeMap<usize, (String, Vec<&CellSample>)> = BTreeMap::new();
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
                let filtered: Vec<(f64, f64)> = rows.iter().filter_map(|r| r.filtered.map(|f| (r.scan, f))).collect();
                let sd: Vec<f64> =
                    rows.iter().filter(|r| r.filtered.is_some()).map(|r| r.variance.unwrap_or(0.0).sqrt()).collect();
                let lo = filtered.iter().zip(&sd).map(|((_, f), s)| f - s).collect();
                let hi = filtered.iter().zip(&sd).map(|((_, f), s)| f + s).collect();
                let raw: Vec<(f64, f64)> = rows.iter().filter_map(|r| r.raw.map(|v| (r.scan, v))).collect();
                let truth_alt = rows.first().map_or(f64::NAN, |r| r.truth);
                let label = cell.replace("beam", "beam ");
                let mut chart = LineChart::new(format!("cell of {label}"))
                    .x_label("scan")
                    .y_label("altitude (in)")
                    .legend(LegendPosition::UpperRight);
                chart = chart
                    .series(Series::points("raw measurement", raw).color(palette::SKY_BLUE).marker(Marker::Circle));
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
            .size(560 * cols as u32, 440 * n.div_ceil(cols) as u32 + 60);
        grid.save_png_and_svg(dir.join("cells"))?;
        out.push((PathBuf::from("cells.png"), "Filtered altitude of the tracked cells against scan, ±1 filter standard deviation, raw measurements as points and the true altitude as a line (the thesis's Figures 10-15)".to_string()));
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

/// A one-line description of the walker for titles.
pub fn subtitle(summary: &serde_json::Value) -> String {
    let s = |k: &str| summary[k].as_str().unwrap_or("?").to_string();
    let corr = summary["correction"]
        .get("estimator")
        .and_then(|e| e.as_str())
        .map(|e| format!(", pose corrected by {e}"))
        .unwrap_or_default();
    format!(
        "{} scans, {} terrain, {} ranging, {} noise, {} variance{corr}",
        summary["scans"],
        s("terrain"),
        s("ranging"),
        s("noise"),
        s("variance")
    )
}

fn f2(v: &serde_json::Value) -> String {
    v.as_f64().map_or("–".into(), |x| format!("{x:.3}"))
}

/// The walker's report section from `summary.json` and the figures.
pub fn walker_report(
    title: &str,
    description: &str,
    summary: &serde_json::Value,
    figures: &[(PathBuf, String)],
) -> String {
    let mut s = format!("# {title}\n\n{description}\n\n{}.\n\n", subtitle(summary));
    s += "| tracked cell | elevation (deg) | true altitude (in) | filtered (in) | final error (in) | filter sd (in) | measurements | raw error sd (in) | thesis final error (in) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for t in summary["tracked"].as_array().into_iter().flatten() {
        let thesis = t["beam"]
            .as_u64()
            .and_then(|b| THESIS_STATIONARY.0.iter().find(|(n, _)| *n as u64 == b))
            .map_or("–".into(), |(_, e)| format!("{e}"));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {thesis} |",
            t["cell"].as_str().unwrap_or("?"),
            t["elevation_deg"].as_f64().map_or("–".into(), |x| format!("{x:.1}")),
            f2(&t["true_altitude_in"]),
            f2(&t["final_altitude_in"]),
            f2(&t["final_error_in"]),
            t["final_variance_in2"].as_f64().map_or("–".into(), |v| format!("{:.3}", v.sqrt())),
            t["count"],
            f2(&t["raw_error"]["std_in"]),
        );
    }
    let raw = &summary["raw_altitude_error"];
    let m = &summary["map_error"];
    let _ = writeln!(
        s,
        "\nRaw altitude error over all beams and scans: standard deviation {} in (thesis: {} in), mean {} in, {} measurements.\n",
        f2(&raw["std_in"]),
        THESIS_STATIONARY.1,
        f2(&raw["mean_in"]),
        raw["count"]
    );
    let _ = writeln!(
        s,
        "Filtered map over {} observed cells: mean error (bias) {} in, rms {} in, maximum |error| {} in.\n",
        m["observed_cells"],
        f2(&m["mean_in"]),
        f2(&m["rms_in"]),
        f2(&m["max_abs_in"])
    );
    for (png, caption) in figures {
        let _ = writeln!(
            s,
            "![{caption}]({})\n\n*{caption}.* ([SVG]({}))\n",
            png.display(),
            png.with_extension("svg").display()
        );
    }
    s
}

/// Draws the pictures and writes `report.md` of a walker directory.
pub fn write_walker_report(dir: &Path, truth: &Terrain, title: &str, description: &str) -> Result<()> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let figures = draw_walker_plots(dir, truth, &subtitle(&summary))?;
    crate::output::write_atomic(
        &dir.join("report.md"),
        walker_report(title, description, &summary, &figures).as_bytes(),
    )
}

/// Runs a mapping experiment into `dir`.
pub fn run_mapping(c: &MappingConfig, loaded: &LoadedExperiment, dir: &Path, opts: &RunOptions) -> Result<()> {
    let setup = MappingSetup::from_config(c)?;
    if opts.shard.is_some() {
        bail!("--shard applies to lock-in experiments; `{}` is a mapping experiment", c.header.name);
    }
    let hash = experiment_hash(&loaded.text, opts.quick);
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    prepare_dir(dir, &hash, opts, 1)?;
    let mut manifest = Manifest::begin(loaded, hash, opts, 1, u64::from(c.scans));
    manifest.write(dir)?;
    let runs = mapping_runs(c, &setup)?;
    manifest.trials = runs.len() as u64;
    let threads = opts.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    manifest.threads = threads;
    manifest.write(dir)?;
    let result = setup.run()?;
    write_walker_files(dir, &setup, &result)?;
    if runs.len() > 1 || !c.claims.is_empty() {
        use rayon::prelude::*;
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start worker threads")?;
        let progress = crate::progress::Progress::new(&c.header.name, runs.len() as u64, 1);
        let results: Vec<Result<Vec<Vec<String>>>> = pool.install(|| {
            runs.par_iter()
                .enumerate()
                .map(|(i, run)| {
                    let rows =
                        if i == 0 { run_rows(run, &result) } else { run_rows(run, &setup.run_at(run.pose, run.seed)?) };
                    if i > 0 {
                        progress.inc();
                    }
                    Ok(rows)
                })
                .collect()
        });
        progress.finish();
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header: Vec<String> = RUNS_COLUMNS.iter().map(|s| s.to_string()).collect();
        header.extend(result.tracked.iter().map(|t| crate::claims::cell_column(&t.cell)));
        w.write_record(&header)?;
        for rows in results {
            for row in rows? {
                w.write_record(&row)?;
            }
        }
        crate::output::write_atomic(&dir.join("runs.csv"), &w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?)?;
    }
    write_mapping_report(dir, c, &setup.truth)?;
    manifest.finished = crate::manifest::now_rfc3339();
    manifest.write(dir)
}

/// One walker run of a mapping experiment.
#[derive(Debug, Clone)]
pub struct MappingRun {
    /// `reference` (the experiment's `pose`) or `sampled` (from `poses`).
    pub pose_set: &'static str,
    /// Index within its set.
    pub pose_index: usize,
    /// The true pose.
    pub pose: Pose,
    /// Repeat at this pose.
    pub repeat: usize,
    /// The run's seed (run 0 keeps the experiment seed).
    pub seed: u64,
}

/// The runs: `pose` x `repeats`, then each of `poses` x `repeats`.
pub fn mapping_runs(c: &MappingConfig, setup: &MappingSetup) -> Result<Vec<MappingRun>> {
    let scanner =
        Scanner::new(terrain_sim::ScanPattern::parse(&c.world.pattern).map_err(anyhow::Error::msg)?, c.world.ranging);
    let mut sets: Vec<(&'static str, Vec<Pose>)> = vec![("reference", vec![setup.walker.true_pose])];
    if let Some(p) = &c.poses {
        sets.push(("sampled", crate::sweep::poses_of(p, &setup.truth, &scanner, 0)?));
    }
    let mut runs = Vec::new();
    for (set, poses) in sets {
        for (pi, pose) in poses.into_iter().enumerate() {
            for repeat in 0..c.repeats {
                let i = runs.len() as u64;
                let seed = if i == 0 { c.header.seed } else { mix_seed(c.header.seed, i) };
                runs.push(MappingRun { pose_set: set, pose_index: pi, pose, repeat, seed });
            }
        }
    }
    Ok(runs)
}

/// The fixed columns of `runs.csv`; one `error_<cell>_in` column per tracked cell follows.
pub const RUNS_COLUMNS: &[&str] = &[
    "run_seed",
    "pose_set",
    "pose_index",
    "repeat",
    "true_x_in",
    "true_y_in",
    "scan",
    "believed_dx_in",
    "believed_dy_in",
    "position_error_in",
    "map_cells",
    "map_bias_in",
    "map_rms_in",
    "raw_sd_in",
    "raw_mean_in",
];

/// A run's rows of `runs.csv`, one per scan. `true_x_in`, `true_y_in` are
/// the run's starting true position; `raw_sd_in` and `raw_mean_in` are over
/// all scans of the run.
fn run_rows(run: &MappingRun, r: &WalkerResult) -> Vec<Vec<String>> {
    r.scans
        .iter()
        .map(|s| {
            let (dx, dy) = (s.believed_pose.x_in - s.true_pose.x_in, s.believed_pose.y_in - s.true_pose.y_in);
            let mut row = vec![
                run.seed.to_string(),
                run.pose_set.to_string(),
                run.pose_index.to_string(),
                run.repeat.to_string(),
                run.pose.x_in.to_string(),
                run.pose.y_in.to_string(),
                s.scan.to_string(),
                format!("{dx:.6}"),
                format!("{dy:.6}"),
                format!("{:.6}", dx.hypot(dy)),
                s.map_error.count.to_string(),
                format!("{:.6}", s.map_error.mean_in),
                format!("{:.6}", s.map_error.rms_in),
                format!("{:.6}", r.raw_scatter.std_in),
                format!("{:.6}", r.raw_scatter.mean_in),
            ];
            for t in &r.tracked {
                let e = r
                    .samples
                    .iter()
                    .find(|x| x.scan == s.scan && x.cell == t.cell)
                    .and_then(|x| x.filtered_altitude_in.map(|f| f - x.true_altitude_in));
                row.push(e.map_or(String::new(), |e| format!("{e:.6}")));
            }
            row
        })
        .collect()
}

/// Draws the pictures and writes `report.md` of a mapping directory: the
/// first run's walker report, then, with `runs.csv`, the claims and the
/// statistics over runs.
pub fn write_mapping_report(dir: &Path, c: &MappingConfig, truth: &Terrain) -> Result<()> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let figures = draw_walker_plots(dir, truth, &subtitle(&summary))?;
    let mut report = walker_report(&c.header.name, &c.header.description, &summary, &figures);
    let runs_path = dir.join("runs.csv");
    if runs_path.is_file() {
        let runs = crate::claims::read_runs(&runs_path)?;
        let claims = crate::claims::evaluate_mapping(&c.claims, &runs, &c.header.name, c.scans);
        if !claims.is_empty() {
            crate::claims::write(dir, &claims)?;
        }
        // The walker report opens with the first run; put the claims first.
        let (head, rest) =
            report.split_once("\n\n").map_or((report.clone(), String::new()), |(h, r)| (h.to_string(), r.to_string()));
        let mut out = format!("{head}\n\n");
        let sets: Vec<&str> = ["reference", "sampled"]
            .into_iter()
            .filter(|s| runs.iter().any(|r| r.get("pose_set").map(String::as_str) == Some(*s)))
            .collect();
        let n_runs = |set: &str| {
            runs.iter()
                .filter(|r| {
                    r.get("pose_set").map(String::as_str) == Some(set) && r.get("scan").map(String::as_str) == Some("1")
                })
                .count()
        };
        let _ = writeln!(
            out,
            "{} walker runs: {}. Each run has its own noise seed; figures below the statistics are from the first run (the reference pose, repeat 0).\n",
            sets.iter().map(|s| n_runs(s)).sum::<usize>(),
            sets.iter().map(|s| format!("{} at {}", n_runs(s), if *s == "reference" { "the experiment's `pose`".to_string() } else { format!("{} other poses", runs.iter().filter(|r| r.get("pose_set").map(String::as_str) == Some("sampled")).map(|r| r.get("pose_index").cloned().unwrap_or_default()).collect::<std::collections::BTreeSet<_>>().len()) })).collect::<Vec<_>>().join(", ")
        );
        out += &crate::claims::section(&claims);
        out += &runs_statistics(&runs, c.scans, &sets);
        out += "## First run\n\n";
        out += &rest;
        report = out;
    }
    crate::output::write_atomic(&dir.join("report.md"), report.as_bytes())
}

/// Means over runs with Student-t 95% intervals, per pose set, at the last scan.
fn runs_statistics(runs: &[crate::claims::RunRow], scans: u32, sets: &[&str]) -> String {
    let last = scans.to_string();
    let cols: Vec<String> = runs
        .first()
        .map(|r| r.keys().filter(|k| k.starts_with("error_") && k.ends_with("_in")).cloned().collect())
        .unwrap_or_default();
    let mut metrics: Vec<(String, String)> = cols
        .iter()
        .map(|c| (format!("filtered error, {}", c.trim_start_matches("error_").trim_end_matches("_in")), c.clone()))
        .collect();
    metrics.extend([
        ("raw altitude scatter (sd over all scans)".to_string(), "raw_sd_in".to_string()),
        ("map bias (mean error)".to_string(), "map_bias_in".to_string()),
        ("map rms error".to_string(), "map_rms_in".to_string()),
        ("believed position error".to_string(), "position_error_in".to_string()),
    ]);
    let mut s = format!("## Over runs, after scan {scans}\n\n| quantity (in) |");
    for set in sets {
        let _ = write!(s, " {set} poses: mean [95% CI] | mean abs |");
    }
    s += "\n|---|";
    s += &"---:|---:|".repeat(sets.len());
    s += "\n";
    for (label, col) in &metrics {
        let _ = write!(s, "| {label} |");
        for set in sets {
            let v: Vec<f64> = runs
                .iter()
                .filter(|r| r.get("pose_set").map(String::as_str) == Some(*set) && r.get("scan") == Some(&last))
                .filter_map(|r| r.get(col).and_then(|v| v.parse::<f64>().ok()))
                .collect();
            let (m, (lo, hi)) = crate::claims::mean_t(&v);
            let abs = crate::claims::mean_t(&v.iter().map(|x| x.abs()).collect::<Vec<_>>()).0;
            if lo.is_nan() {
                let _ = write!(s, " {m:.3} (n = {}) | {abs:.3} |", v.len());
            } else {
                let _ = write!(s, " {m:.3} [{lo:.3}, {hi:.3}] (n = {}) | {abs:.3} |", v.len());
            }
        }
        s += "\n";
    }
    s += "\n";
    s
}

/// Redraws a mapping directory's pictures and report from its files.
pub fn redraw_mapping(dir: &Path, c: &MappingConfig) -> Result<()> {
    let truth = TerrainSpec::parse(&c.terrain)?.build().context("`terrain`")?;
    write_mapping_report(dir, c, &truth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_parse_in_every_accepted_form() {
        assert_eq!(parse_cell("beam:61").unwrap(), TrackedCell::Beam(61));
        assert_eq!(parse_cell("204").unwrap(), TrackedCell::Beam(204));
        assert_eq!(parse_cell("3:4").unwrap(), TrackedCell::Cell { row: 3, col: 4 });
        assert!(parse_cell("beam:x").is_err());
    }

    #[test]
    fn gate_zero_is_off_and_omitted_keeps_the_preset() {
        let g = |v: &str, gate| map_params(v, gate).unwrap().check_ref().unwrap().gate_sigma();
        assert_eq!(g("listing", None), None);
        assert_eq!(g("propagated", None), Some(2.5));
        assert_eq!(g("propagated", Some(0.0)), None);
        assert_eq!(g("listing", Some(3.0)), Some(3.0));
        assert!(map_params("kalman", None).is_err());
    }
}
