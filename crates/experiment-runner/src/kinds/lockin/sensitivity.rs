//! How the starts and the tolerance shape a lock-in rate (the experiment's
//! `[sensitivity]` table, [`Sensitivity`]): three views of the same trial
//! rows, each a CSV, a report section and (for the first two) a figure.
//!
//! 1. **Tolerance** (`tolerance.csv`, `plots/tolerance.png`): the rate
//!    recomputed at each listed tolerance, 0 standing for the thesis's "zero
//!    error" (within [`ZERO_ERROR_IN`] on each axis). At each tolerance the
//!    starts already within it are counted apart and left out of the rate.
//! 2. **Residues** (`residues.csv`, `plots/residues_<estimator>_sigma<s>.png`),
//!    for `[dx, dy]` offsets: the rate by the start's residue modulo the
//!    map's cell size, in bins of a sixth of a cell on each axis. Starts on
//!    a lattice whose step divides the cell fill only some bins; if the rate
//!    differs between them, the lattice, not the distance, is making the
//!    pattern.
//! 3. **Distance bands** (`distance_bands.csv`), for `[dx, dy]` offsets: the
//!    rate in bands of the start's distance.
//!
//! Residues and bands leave out starts within the experiment's tolerance.
//! Their intervals are Wilson's, which treat trials as independent: with
//! one pose (the reference pose) that is the pose's own rate; over sampled
//! poses it is too narrow (trials that share a pose are not independent).

use super::plots::PlotContext;
use super::row::TrialRow;
use super::spec::{LockInSpec, Sensitivity};
use super::trial::locked_in;
use crate::exec::output::write_atomic;
use crate::sinks::stats::wilson;
use crate::sinks::{file_safe, pct};
use anyhow::{Context, Result};
use driftlock_plots::{ColorMap, HeatMap, LineChart, Series};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use terrain_sim::csv_float as fmt;

/// What "zero error" means at tolerance 0: within this on each axis, inches
/// (the searches' arithmetic leaves errors of 1e-13 in where they land on
/// the truth).
pub const ZERO_ERROR_IN: f64 = 1e-6;

/// Residue bins per cell on each axis.
pub const RESIDUE_BINS: usize = 6;

/// One line of `tolerance.csv`: an estimator's rate at one sigma and tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToleranceRow {
    /// Estimator index (experiment order).
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// Tolerance on each axis, inches (0: zero error).
    #[serde(with = "fmt::float")]
    pub tolerance_in: f64,
    /// Trials whose start was already within the tolerance (left out).
    pub started_within: u64,
    /// Trials counted.
    pub trials: u64,
    /// Of them locked in at this tolerance.
    pub locked_trials: u64,
    /// Lock-in rate.
    #[serde(with = "fmt::fixed6")]
    pub lock_rate: f64,
    /// Wilson 95% interval, lower end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_lo: f64,
    /// Wilson 95% interval, upper end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_hi: f64,
}

/// One line of `residues.csv`: the rate of starts whose offset falls in one
/// residue bin modulo the cell size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidueRow {
    /// Estimator index.
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// The bins' width, inches (a sixth of the cell).
    #[serde(with = "fmt::float")]
    pub bin_in: f64,
    /// Lower edge of the bin of `dx mod cell`, inches.
    #[serde(with = "fmt::float")]
    pub residue_x_in: f64,
    /// Lower edge of the bin of `dy mod cell`, inches.
    #[serde(with = "fmt::float")]
    pub residue_y_in: f64,
    /// Trials counted (starts within the tolerance left out).
    pub trials: u64,
    /// Of them locked in.
    pub locked_trials: u64,
    /// Lock-in rate.
    #[serde(with = "fmt::fixed6")]
    pub lock_rate: f64,
    /// Wilson 95% interval, lower end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_lo: f64,
    /// Wilson 95% interval, upper end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_hi: f64,
}

/// One line of `distance_bands.csv`: the rate of starts in one band of distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandRow {
    /// Estimator index.
    pub estimator_index: usize,
    /// Estimator label.
    pub estimator: String,
    /// Terrain.
    pub terrain: String,
    /// Sigma, inches.
    #[serde(with = "fmt::float")]
    pub sigma_in: f64,
    /// The band's lower edge (included), inches.
    #[serde(with = "fmt::float")]
    pub from_in: f64,
    /// Its upper edge (excluded), inches.
    #[serde(with = "fmt::float")]
    pub to_in: f64,
    /// Trials counted (starts within the tolerance left out).
    pub trials: u64,
    /// Of them locked in.
    pub locked_trials: u64,
    /// Lock-in rate.
    #[serde(with = "fmt::fixed6")]
    pub lock_rate: f64,
    /// Wilson 95% interval, lower end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_lo: f64,
    /// Wilson 95% interval, upper end.
    #[serde(with = "fmt::fixed6")]
    pub wilson_hi: f64,
}

/// `(locked, n)` as a rate with its Wilson interval.
fn rate(locked: u64, n: u64) -> (f64, f64, f64) {
    let (lo, hi) = wilson(locked, n);
    (if n == 0 { f64::NAN } else { locked as f64 / n as f64 }, lo, hi)
}

/// Groups rows by (estimator, terrain, sigma), in that order.
fn groups(rows: &[TrialRow]) -> Vec<Vec<&TrialRow>> {
    // Sigmas are positive, so their bits sort as the numbers do.
    let mut map: BTreeMap<(usize, &str, u64), Vec<&TrialRow>> = BTreeMap::new();
    for r in rows {
        map.entry((r.estimator_index, &r.terrain, r.sigma_in.to_bits())).or_default().push(r);
    }
    map.into_values().collect()
}

/// The rate at each tolerance (0: zero error), per estimator, terrain and
/// sigma; no row where every start was within the tolerance.
pub fn tolerance_rows(rows: &[TrialRow], tolerances_in: &[f64]) -> Vec<ToleranceRow> {
    let mut out = Vec::new();
    for g in groups(rows) {
        for &t in tolerances_in {
            let tol = if t == 0.0 { ZERO_ERROR_IN } else { t };
            let within = |r: &&&TrialRow| locked_in([r.offset_dx_in, r.offset_dy_in], tol);
            let started_within = g.iter().filter(within).count() as u64;
            let counted: Vec<&&TrialRow> = g.iter().filter(|r| !within(r)).collect();
            if counted.is_empty() {
                continue; // every start was within it: no rate
            }
            let locked = counted.iter().filter(|r| locked_in([r.error_dx_in, r.error_dy_in], tol)).count() as u64;
            let (lock_rate, wilson_lo, wilson_hi) = rate(locked, counted.len() as u64);
            out.push(ToleranceRow {
                estimator_index: g[0].estimator_index,
                estimator: g[0].estimator.clone(),
                terrain: g[0].terrain.clone(),
                sigma_in: g[0].sigma_in,
                tolerance_in: t,
                started_within,
                trials: counted.len() as u64,
                locked_trials: locked,
                lock_rate,
                wilson_lo,
                wilson_hi,
            });
        }
    }
    out
}

/// The rate by the start's residue modulo `cell_in` (bins of a sixth of a
/// cell), per estimator, terrain and sigma; only bins with trials.
pub fn residue_rows(rows: &[TrialRow], cell_in: f64, tolerance_in: f64) -> Vec<ResidueRow> {
    let width = cell_in / RESIDUE_BINS as f64;
    let bin = |v: f64| ((v.rem_euclid(cell_in) / width).floor() as usize).min(RESIDUE_BINS - 1);
    let mut out = Vec::new();
    for g in groups(rows) {
        let mut counts = vec![(0u64, 0u64); RESIDUE_BINS * RESIDUE_BINS];
        for r in g.iter().filter(|r| !locked_in([r.offset_dx_in, r.offset_dy_in], tolerance_in)) {
            let c = &mut counts[bin(r.offset_dy_in) * RESIDUE_BINS + bin(r.offset_dx_in)];
            c.0 += 1;
            c.1 += u64::from(r.locked_in);
        }
        for (k, &(n, locked)) in counts.iter().enumerate().filter(|(_, c)| c.0 > 0) {
            let (lock_rate, wilson_lo, wilson_hi) = rate(locked, n);
            out.push(ResidueRow {
                estimator_index: g[0].estimator_index,
                estimator: g[0].estimator.clone(),
                terrain: g[0].terrain.clone(),
                sigma_in: g[0].sigma_in,
                bin_in: width,
                residue_x_in: (k % RESIDUE_BINS) as f64 * width,
                residue_y_in: (k / RESIDUE_BINS) as f64 * width,
                trials: n,
                locked_trials: locked,
                lock_rate,
                wilson_lo,
                wilson_hi,
            });
        }
    }
    out
}

/// The rate in bands of the start's distance of width `band_in`, per
/// estimator, terrain and sigma; only bands with trials.
pub fn band_rows(rows: &[TrialRow], band_in: f64, tolerance_in: f64) -> Vec<BandRow> {
    let mut out = Vec::new();
    for g in groups(rows) {
        let mut bands: BTreeMap<u64, (u64, u64)> = BTreeMap::new();
        for r in g.iter().filter(|r| !locked_in([r.offset_dx_in, r.offset_dy_in], tolerance_in)) {
            let b = bands.entry((r.offset_dx_in.hypot(r.offset_dy_in) / band_in).floor() as u64).or_default();
            b.0 += 1;
            b.1 += u64::from(r.locked_in);
        }
        for (k, (n, locked)) in bands {
            let (lock_rate, wilson_lo, wilson_hi) = rate(locked, n);
            out.push(BandRow {
                estimator_index: g[0].estimator_index,
                estimator: g[0].estimator.clone(),
                terrain: g[0].terrain.clone(),
                sigma_in: g[0].sigma_in,
                from_in: k as f64 * band_in,
                to_in: (k + 1) as f64 * band_in,
                trials: n,
                locked_trials: locked,
                lock_rate,
                wilson_lo,
                wilson_hi,
            });
        }
    }
    out
}

fn to_csv<T: Serialize>(rows: &[T]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The cell size of the experiment's first terrain, for the residues.
fn cell_of(c: &LockInSpec, terrain: &str) -> Result<f64> {
    let spec = c.terrains.iter().find(|t| t.text == terrain).unwrap_or(&c.terrains[0]);
    Ok(spec.value.build().with_context(|| format!("terrain `{}`", spec.text))?.cell_in())
}

/// The CSVs of every terrain (written when asked for), and per terrain its
/// report section and figures, drawn into `plots_dir`.
pub struct Outputs {
    tolerance: Vec<ToleranceRow>,
    residues: Vec<ResidueRow>,
    bands: Vec<BandRow>,
}

impl Outputs {
    /// Computes every view the experiment asks for.
    pub fn compute(c: &LockInSpec, rows: &[TrialRow]) -> Result<Self> {
        let s: &Sensitivity = &c.sensitivity;
        let tolerance = tolerance_rows(rows, &s.tolerances_in);
        let mut residues = Vec::new();
        let mut bands = Vec::new();
        if c.xy_offsets() {
            if s.residues {
                let terrains: std::collections::BTreeSet<&str> = rows.iter().map(|r| r.terrain.as_str()).collect();
                for t in terrains {
                    let mine: Vec<TrialRow> = rows.iter().filter(|r| r.terrain == t).cloned().collect();
                    residues.extend(residue_rows(&mine, cell_of(c, t)?, c.tolerance_in));
                }
            }
            if s.distance_band_in > 0.0 {
                bands = band_rows(rows, s.distance_band_in, c.tolerance_in);
            }
        }
        Ok(Outputs { tolerance, residues, bands })
    }

    /// Writes the CSVs that have rows.
    pub fn write(&self, dir: &Path) -> Result<()> {
        if !self.tolerance.is_empty() {
            write_atomic(&dir.join("tolerance.csv"), &to_csv(&self.tolerance)?)?;
        }
        if !self.residues.is_empty() {
            write_atomic(&dir.join("residues.csv"), &to_csv(&self.residues)?)?;
        }
        if !self.bands.is_empty() {
            write_atomic(&dir.join("distance_bands.csv"), &to_csv(&self.bands)?)?;
        }
        Ok(())
    }

    /// The report section of one terrain, and its figures (drawn into
    /// `plots_dir`, paths relative to it, with captions).
    pub fn section(
        &self,
        terrain: &str,
        ctx: &PlotContext,
        plots_dir: &Path,
    ) -> Result<(String, Vec<(PathBuf, String)>)> {
        let mut s = String::new();
        let mut figures = Vec::new();
        let tolerance: Vec<&ToleranceRow> = self.tolerance.iter().filter(|r| r.terrain == terrain).collect();
        if !tolerance.is_empty() {
            s += "\n### Lock-in against the tolerance\n\nAt each tolerance (0: zero error, within 1e-6 in on each axis, as the thesis counted) the starts already within it are left out.\n\n";
            s += "| estimator | sigma (in) | tolerance (in) | left out | trials | lock-in rate [95% CI] |\n|---|---:|---:|---:|---:|---:|\n";
            for r in &tolerance {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} [{}, {}] |",
                    r.estimator,
                    r.sigma_in,
                    if r.tolerance_in == 0.0 { "0 (zero error)".to_string() } else { r.tolerance_in.to_string() },
                    r.started_within,
                    r.trials,
                    pct(r.lock_rate),
                    pct(r.wilson_lo),
                    pct(r.wilson_hi)
                );
            }
            figures.push(tolerance_figure(&tolerance, ctx, plots_dir)?);
        }
        let residues: Vec<&ResidueRow> = self.residues.iter().filter(|r| r.terrain == terrain).collect();
        if !residues.is_empty() {
            s += "\n### Lock-in by the start's residue modulo the cell\n\nStarts within the tolerance left out; bins of a sixth of a cell on each axis. The lowest and highest rate of each estimator and sigma:\n\n";
            s += "| estimator | sigma (in) | bins | lowest: residue (dx, dy) in, rate [95% CI] (trials) | highest |\n|---|---:|---:|---|---|\n";
            let mut by: BTreeMap<(usize, u64), Vec<&ResidueRow>> = BTreeMap::new();
            for r in &residues {
                by.entry((r.estimator_index, r.sigma_in.to_bits())).or_default().push(r);
            }
            let cell = |r: &ResidueRow| {
                format!(
                    "({}, {}): {} [{}, {}] ({})",
                    r.residue_x_in,
                    r.residue_y_in,
                    pct(r.lock_rate),
                    pct(r.wilson_lo),
                    pct(r.wilson_hi),
                    r.trials
                )
            };
            for g in by.values() {
                let by_rate = |a: &&&ResidueRow, b: &&&ResidueRow| a.lock_rate.total_cmp(&b.lock_rate);
                let (lo, hi) = (g.iter().min_by(by_rate).expect("a bin"), g.iter().max_by(by_rate).expect("a bin"));
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    g[0].estimator,
                    g[0].sigma_in,
                    g.len(),
                    cell(lo),
                    cell(hi)
                );
                figures.push(residue_figure(g, ctx, plots_dir)?);
            }
        }
        let bands: Vec<&BandRow> = self.bands.iter().filter(|r| r.terrain == terrain).collect();
        if !bands.is_empty() {
            s += "\n### Lock-in by the start's distance\n\nStarts within the tolerance left out.\n\n";
            s += "| estimator | sigma (in) | distance (in) | trials | lock-in rate [95% CI] |\n|---|---:|---|---:|---:|\n";
            for r in &bands {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} to {} | {} | {} [{}, {}] |",
                    r.estimator,
                    r.sigma_in,
                    r.from_in,
                    r.to_in,
                    r.trials,
                    pct(r.lock_rate),
                    pct(r.wilson_lo),
                    pct(r.wilson_hi)
                );
            }
        }
        Ok((s, figures))
    }
}

fn save(draw: impl Fn(&Path) -> Result<(), driftlock_plots::PlotError>, base: &Path) -> Result<()> {
    draw(&base.with_extension("png")).context(crate::RuntimeFailure)?;
    draw(&base.with_extension("svg")).context(crate::RuntimeFailure)?;
    Ok(())
}

fn tolerance_figure(rows: &[&ToleranceRow], ctx: &PlotContext, plots_dir: &Path) -> Result<(PathBuf, String)> {
    std::fs::create_dir_all(plots_dir).context(crate::RuntimeFailure)?;
    let mut ticks: Vec<f64> = rows.iter().map(|r| r.tolerance_in).collect();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    let mut chart = LineChart::new(format!("Lock-in rate against the tolerance\n{}", ctx.subtitle()))
        .x_label("tolerance on each axis (in; 0 = zero error)")
        .y_label("lock-in rate")
        .y_range(0.0, 1.0)
        .x_ticks_at(&ticks);
    let mut series: BTreeMap<(usize, u64), Vec<&ToleranceRow>> = BTreeMap::new();
    for r in rows {
        series.entry((r.estimator_index, r.sigma_in.to_bits())).or_default().push(r);
    }
    for (k, g) in series.values().enumerate() {
        let name = format!("{}, sigma {} in", g[0].estimator, g[0].sigma_in);
        chart = chart.series(
            Series::new(name, g.iter().map(|r| (r.tolerance_in, r.lock_rate)).collect())
                .band(g.iter().map(|r| r.wilson_lo).collect(), g.iter().map(|r| r.wilson_hi).collect())
                .category(k),
        );
    }
    let base = plots_dir.join("tolerance");
    save(|p| chart.save(p).map(|_| ()), &base)?;
    Ok((
        PathBuf::from("tolerance.png"),
        "Lock-in rate against the tolerance (0: zero error), starts within each tolerance left out, with Wilson 95% bands".into(),
    ))
}

fn residue_figure(rows: &[&ResidueRow], ctx: &PlotContext, plots_dir: &Path) -> Result<(PathBuf, String)> {
    std::fs::create_dir_all(plots_dir).context(crate::RuntimeFailure)?;
    let width = rows[0].bin_in;
    let mut values = vec![f64::NAN; RESIDUE_BINS * RESIDUE_BINS];
    for r in rows {
        let (i, j) = ((r.residue_y_in / width).round() as usize, (r.residue_x_in / width).round() as usize);
        if i < RESIDUE_BINS && j < RESIDUE_BINS {
            values[i * RESIDUE_BINS + j] = r.lock_rate;
        }
    }
    let centers: Vec<f64> = (0..RESIDUE_BINS).map(|k| (k as f64 + 0.5) * width).collect();
    let (name, sigma) = (&rows[0].estimator, rows[0].sigma_in);
    let map = HeatMap::new(RESIDUE_BINS, RESIDUE_BINS, values)
        .title(format!(
            "{name}, sigma {sigma} in: lock-in rate by the start's residue modulo the cell (grey: no start)\n{}",
            ctx.subtitle()
        ))
        .x_centers(&centers)
        .y_centers(&centers)
        .equal_aspect(true)
        .x_label("dx mod cell (in)")
        .y_label("dy mod cell (in)")
        .colorbar_label("lock-in rate")
        .colormap(ColorMap::Viridis)
        .value_range(0.0, 1.0)
        .size(900, 820);
    let file = format!("residues_{}_sigma{}", file_safe(name), sigma);
    save(|p| map.save(p).map(|_| ()), &plots_dir.join(&file))?;
    Ok((
        PathBuf::from(format!("{file}.png")),
        format!("Lock-in rate of {name} at sigma {sigma} in by the start's residue modulo the cell size, starts within the tolerance left out (grey: no start in the bin)"),
    ))
}

#[cfg(test)]
#[path = "sensitivity_tests.rs"]
mod tests;
