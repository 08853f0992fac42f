//! The stationary / moving walker driver shared by `driftlock map` and the
//! experiment runner (thesis Chapter V B).
//!
//! Scan k (0-based) is measured from the true pose `config.true_pose_at(k)`
//! with noise frame index k, and fused at the pose the map believes. The
//! belief comes from a closure ([`run_walker_with`], or
//! [`try_run_walker_with`] when it can fail) that sees the frame, the
//! true and INS poses and the map so far, so an estimator can correct the
//! INS pose before fusion; [`run_walker`] believes the INS pose (the true
//! pose plus `ins_offset_in`). A fixed list of poses is
//! `run_walker_with(&cfg, &truth, |ctx| poses[ctx.scan - 1])`.
//!
//! ```
//! use elevation_map::{run_walker, ElevationMapParams, WalkerConfig};
//! let truth = terrain_sim::TerrainSpec::default().build().unwrap();
//! let cfg = WalkerConfig { scans: 2, map: ElevationMapParams::listing(), ..Default::default() };
//! let result = run_walker(&cfg, &truth).unwrap();
//! assert_eq!(result.tracked.len(), 3);
//! assert_eq!(result.samples.len(), 2 * 3);
//! assert!(result.map_error.rms_in < 3.0);
//! ```

mod config;
mod result;

pub(crate) use result::write_rows;

pub use config::{TrackedCell, WalkerConfig, THESIS_TRACKED_BEAMS};
pub use result::{FusedTip, ScanCsvRow, ScanRecord, TrackedCellSummary, TrackedSample, WalkerResult};

use crate::beams::FusionBeams;
use crate::error::WalkerError;
use crate::map::{BeamFusion, ElevationMap};
use crate::stats::ErrorAccumulator;
use std::convert::Infallible;
use terrain_sim::{Pose, Scanner, Terrain};

/// What the belief closure sees before scan `scan` is fused.
#[derive(Debug, Clone, Copy)]
pub struct ScanContext<'a> {
    /// Scan number, 1-based.
    pub scan: usize,
    /// The noise frame index of this scan (`scan - 1`).
    pub frame_index: u64,
    /// Where the vehicle really is.
    pub true_pose: Pose,
    /// What the INS reports: the true pose plus the config's `ins_offset_in`.
    pub ins_pose: Pose,
    /// This scan's measured ranges (from the true pose), pattern order.
    pub ranges: &'a [Option<f64>],
    /// The scanner (pattern, ranging, maximum range).
    pub scanner: &'a Scanner,
    /// The map before this scan is fused (a stored map for the no-pre-stored-map case).
    pub map: &'a ElevationMap,
}

/// Runs the walker believing the INS pose. See the [module docs](self).
pub fn run_walker(config: &WalkerConfig, truth: &Terrain) -> Result<WalkerResult, WalkerError> {
    run_walker_with(config, truth, |ctx| ctx.ins_pose)
}

/// One tracked cell, resolved to its grid index.
struct Tracked {
    spec: TrackedCell,
    row: usize,
    col: usize,
    /// Beam index (0-based) for `TrackedCell::Beam`.
    beam: Option<usize>,
}

/// Runs the walker with the believed pose of each scan from `believe`:
/// [`try_run_walker_with`] with a belief that cannot fail.
pub fn run_walker_with<F>(config: &WalkerConfig, truth: &Terrain, mut believe: F) -> Result<WalkerResult, WalkerError>
where
    F: FnMut(&ScanContext<'_>) -> Pose,
{
    try_run_walker_with(config, truth, |ctx| Ok::<_, Infallible>(believe(ctx)))
}

/// Preallocated at most this many scans' records; longer runs grow them.
const PREALLOCATED_SCANS: usize = 4096;

/// Runs the walker with the believed pose of each scan from `believe`,
/// which may fail (an estimator that corrects the INS pose, say): its first
/// error stops the run and is returned as [`WalkerError::Belief`] with the
/// scan number, 1-based ("scan 3: the pose correction failed: ...").
///
/// ```
/// use elevation_map::{try_run_walker_with, WalkerConfig, WalkerError};
/// let truth = terrain_sim::TerrainSpec::default().build().unwrap();
/// let cfg = WalkerConfig { scans: 4, ..Default::default() };
/// let e = try_run_walker_with(&cfg, &truth, |ctx| {
///     if ctx.scan < 3 { Ok(ctx.ins_pose) } else { Err("no estimate") }
/// })
/// .unwrap_err();
/// assert!(matches!(e, WalkerError::Belief { scan: 3, .. }));
/// assert_eq!(e.to_string(), "scan 3: the pose correction failed: no estimate");
/// ```
pub fn try_run_walker_with<F, E>(
    config: &WalkerConfig,
    truth: &Terrain,
    mut believe: F,
) -> Result<WalkerResult, WalkerError>
where
    F: FnMut(&ScanContext<'_>) -> Result<Pose, E>,
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    config.check()?;
    let scanner = config.scanner()?;
    let mut map = config.map.build(truth)?;
    if config.slope_from_truth {
        map = map.with_slope_terrain(truth.clone());
    }
    let tracked = resolve_tracked(config, &scanner, truth)?;

    let mut raw_all = ErrorAccumulator::new();
    let mut raw_per_cell = vec![ErrorAccumulator::new(); tracked.len()];
    let preallocated = config.scans.min(PREALLOCATED_SCANS);
    let mut samples = Vec::with_capacity(preallocated * tracked.len());
    let mut fused = Vec::new();
    let mut scans = Vec::with_capacity(preallocated);
    let mut beams: Option<FusionBeams> = None;

    for k in 0..config.scans {
        let true_pose = config.true_pose_at(k);
        let ranges = scanner.measure(truth, &true_pose, &config.noise, config.seed, k as u64);
        let ctx = ScanContext {
            scan: k + 1,
            frame_index: k as u64,
            true_pose,
            ins_pose: config.ins_pose(&true_pose),
            ranges: &ranges,
            scanner: &scanner,
            map: &map,
        };
        let believed = believe(&ctx).map_err(|e| WalkerError::Belief { scan: k + 1, source: e.into() })?;
        if !beams.as_ref().is_some_and(|b| b.matches(&believed)) {
            beams = Some(FusionBeams::new(&scanner, &believed));
        }
        let beams = beams.as_ref().expect("prepared above");

        // Per tracked cell this scan: beam raw altitude, or sum/count of landings.
        let mut raw_now: Vec<(f64, usize)> = vec![(0.0, 0); tracked.len()];
        let mut raw_scan = ErrorAccumulator::new();
        let report = map.update_with(beams, &believed, &ranges, |f: &BeamFusion| {
            if let Some(t) = truth.altitude_blocky(f.tip.x, f.tip.y) {
                raw_scan.push(f.altitude_in - t);
                raw_all.push(f.altitude_in - t);
            }
            for (j, tc) in tracked.iter().enumerate() {
                let hit = match tc.beam {
                    Some(b) => b == f.beam,
                    None => f.cell == Some((tc.row, tc.col)),
                };
                if hit {
                    raw_now[j].0 += f.altitude_in;
                    raw_now[j].1 += 1;
                }
                if f.cell == Some((tc.row, tc.col)) && f.outcome.is_some() {
                    fused.push(FusedTip {
                        scan: k + 1,
                        cell: tc.spec.to_string(),
                        beam: f.beam + 1,
                        tracked_beam: tc.beam == Some(f.beam),
                        altitude_in: f.altitude_in,
                        outcome: f.outcome.map(|o| o.name().to_string()).unwrap_or_default(),
                    });
                }
            }
        })?;
        for (j, tc) in tracked.iter().enumerate() {
            let true_altitude_in = truth.cell_altitude(tc.row, tc.col).unwrap_or(f64::NAN);
            let raw_altitude_in = (raw_now[j].1 > 0).then(|| raw_now[j].0 / raw_now[j].1 as f64);
            if let Some(r) = raw_altitude_in {
                raw_per_cell[j].push(r - true_altitude_in);
            }
            samples.push(TrackedSample {
                scan: k + 1,
                cell: tc.spec.to_string(),
                row: tc.row,
                col: tc.col,
                filtered_altitude_in: map.altitude(tc.row, tc.col),
                variance_in2: map.variance(tc.row, tc.col),
                true_altitude_in,
                raw_altitude_in,
            });
        }
        scans.push(ScanRecord {
            scan: k + 1,
            true_pose,
            believed_pose: believed,
            report,
            raw: raw_scan.stats(),
            map_error: map.error_stats(truth),
            consistency: map.consistency_against(truth),
        });
    }

    let patterns = scanner.pattern.beams();
    let tracked = tracked
        .iter()
        .zip(&raw_per_cell)
        .map(|(tc, raw)| {
            let true_altitude_in = truth.cell_altitude(tc.row, tc.col).unwrap_or(f64::NAN);
            let final_altitude_in = map.altitude(tc.row, tc.col);
            TrackedCellSummary {
                cell: tc.spec.to_string(),
                row: tc.row,
                col: tc.col,
                beam: tc.beam.map(|b| b + 1),
                elevation_deg: tc.beam.map(|b| patterns[b].elevation_deg),
                azimuth_deg: tc.beam.map(|b| patterns[b].azimuth_deg),
                true_altitude_in,
                final_altitude_in,
                final_variance_in2: map.variance(tc.row, tc.col),
                final_error_in: final_altitude_in.map(|a| a - true_altitude_in),
                count: map.count(tc.row, tc.col),
                raw: raw.stats(),
            }
        })
        .collect();
    Ok(WalkerResult {
        config: config.clone(),
        tracked,
        samples,
        fused,
        scans,
        raw_scatter: raw_all.stats(),
        map_error: map.error_stats(truth),
        map,
    })
}

/// Resolves tracked beams to the cell each hits noise-free from the first true pose.
fn resolve_tracked(config: &WalkerConfig, scanner: &Scanner, truth: &Terrain) -> Result<Vec<Tracked>, WalkerError> {
    let pose = config.true_pose_at(0);
    let needs_ranges = config.tracked.iter().any(|t| matches!(t, TrackedCell::Beam(_)));
    let ranges = if needs_ranges { scanner.ranges(truth, &pose) } else { Vec::new() };
    let prepared = if needs_ranges { Some(scanner.prepare(&pose)) } else { None };
    config
        .tracked
        .iter()
        .map(|&spec| match spec {
            TrackedCell::Beam(n) => {
                if n == 0 || n > scanner.pattern.len() {
                    return Err(WalkerError::TrackedBeamOutOfRange {
                        beam: n,
                        pattern: scanner.pattern.name().to_string(),
                        beams: scanner.pattern.len(),
                    });
                }
                let prepared = prepared.as_ref().expect("prepared when a beam is tracked");
                let range = ranges[n - 1].ok_or(WalkerError::TrackedBeamMisses { beam: n })?;
                let tip = prepared.tip(n - 1, pose.position(), range);
                let (row, col) = truth.cell_at(tip.x, tip.y).ok_or(WalkerError::TrackedBeamMisses { beam: n })?;
                Ok(Tracked { spec, row, col, beam: Some(n - 1) })
            }
            TrackedCell::Cell { row, col } => {
                if row >= truth.rows() || col >= truth.cols() {
                    return Err(WalkerError::TrackedCellOutOfRange {
                        row,
                        col,
                        rows: truth.rows(),
                        cols: truth.cols(),
                    });
                }
                Ok(Tracked { spec, row, col, beam: None })
            }
        })
        .collect()
}
