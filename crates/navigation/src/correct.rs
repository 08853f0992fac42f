//! Per-frame correction while walking.
//!
//! Every frame is measured once from its true pose (frame k's range noise
//! is `noise.apply(noise_seed, k)`), then handed to every estimator in
//! turn, so comparisons between estimators are paired. Each estimator keeps
//! its own [`Tracker`], started at the INS position of frame 0 with the
//! assumed INS sigma; frame k's `motion_in` is the dead-reckoned
//! displacement, so the search starts at the last corrected position plus
//! that displacement (this frame's INS position) and its estimate is fed
//! back. "No estimator" (`None`) is the INS-only baseline: the running sum
//! of the displacements.
//!
//! The scan is prepared with the true attitude (the vehicle knows its
//! attitude; the heading error acts on the dead reckoning only), and the
//! criterion is built with the true altitude, as in a lock-in trial.
//! A search that fails (no map data under the start, say) keeps the
//! frame's INS position and restarts the tracker there.
//!
//! Without a stored map ([`run_building`]) each estimator builds its own
//! map while walking: frame 0 is fused at the INS position (nothing to
//! match yet), every later frame is matched against a window of the map
//! built so far around the frame's INS position (unobserved cells are
//! holes, so only observed cells count) and then fused at the corrected
//! position. How far the built map is from the truth at the end is
//! [`MapError`]. [`BuiltMap::min_observations`] leaves cells observed
//! fewer times out of the match, and [`BuiltWeighting::Variance`] matches
//! with the variance-weighted height criterion
//! ([`crate::weighted::WeightedHeightCriterion`]) instead of the walk's
//! criterion, so the two variants differ in the weighting only when the
//! walk's criterion is `height`.

use crate::ins::DeadReckoning;
use crate::weighted::WeightedHeightCriterion;
use elevation_map::{ElevationMap, ElevationMapParams};
use estimators::{Criterion, CriterionKind, DropoutPolicy, Estimate, Estimator, EstimatorError, FrameInput, Tracker};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;
use terrain_sim::{Pose, PreparedScan, RangeNoise, Scanner, Terrain};

/// The default walking estimator: what a walk corrects with when its file
/// names no `estimators` (registry name). The thesis's grid search with
/// the listing's bugs fixed: on the `height` criterion
/// ([`DEFAULT_CRITERION`]) the cheapest trial of the estimators that leave
/// the INS position (the estimators bench: `listing-grid` is cheaper but
/// never moves). The `walk` bench of this crate times one ERIM frame
/// corrected with it.
pub const DEFAULT_ESTIMATOR: &str = "thesis-grid";

/// The default walking criterion: what a walk minimises when its file
/// names no `criterion` (the measured points against the map's bilinear
/// surface, no re-ranging per evaluation).
pub const DEFAULT_CRITERION: CriterionKind = CriterionKind::Height;

/// One frame as the correction sees it: the map, the beams and their
/// measured ranges, and how to match them.
#[derive(Debug, Clone, Copy)]
pub struct FrameMatch<'a> {
    /// The map matched against (the stored map, or a window of a built one).
    pub map: &'a Terrain,
    /// The beams for the frame's (known) attitude.
    pub scan: &'a PreparedScan,
    /// The frame's measured ranges, one per beam (`None`: a dropout).
    pub measured: &'a [Option<f64>],
    /// The vehicle's known z, inches.
    pub z_in: f64,
    /// Which criterion to build.
    pub criterion: CriterionKind,
    /// How the range criterion counts dropouts.
    pub dropouts: DropoutPolicy,
    /// The dead-reckoned displacement since the last frame, inches.
    pub motion_in: [f64; 2],
    /// The frame's search seed.
    pub seed: u64,
}

/// Corrects one frame: builds the criterion from the measured frame and
/// folds it into `tracker` (whose search starts at its position plus the
/// motion). Returns the tracker's estimate (or its error) and the
/// criterion evaluations the frame made. This is the whole per-frame cost
/// of a walk besides measuring the frame; the `walk` bench times it.
pub fn correct_frame(tracker: &mut (dyn Tracker + '_), frame: &FrameMatch) -> (Result<Estimate, EstimatorError>, u64) {
    let criterion = frame.criterion.build(frame.map, frame.scan, frame.measured, frame.z_in, frame.dropouts);
    update_with(tracker, criterion.as_ref(), frame.motion_in, frame.seed)
}

/// Folds a built criterion into `tracker`; returns the estimate (or the error) and the evaluations.
fn update_with(
    tracker: &mut (dyn Tracker + '_),
    criterion: &dyn Criterion,
    motion_in: [f64; 2],
    seed: u64,
) -> (Result<Estimate, EstimatorError>, u64) {
    let input = FrameInput { criterion, motion_in, seed };
    let result = tracker.update(&input);
    let evaluations = match &result {
        Ok(e) => e.evaluations,
        Err(_) => criterion.evaluations(),
    };
    (result, evaluations)
}

/// Everything a walk's correction needs besides the estimators.
#[derive(Debug, Clone)]
pub struct WalkSetup<'a> {
    /// The terrain the scanner sees.
    pub truth: &'a Terrain,
    /// The stored map the estimators match against.
    pub map: &'a Terrain,
    /// Pattern, ranging and maximum range.
    pub scanner: &'a Scanner,
    /// Range noise of the measured frames.
    pub noise: RangeNoise,
    /// Which criterion the estimators minimise.
    pub criterion: CriterionKind,
    /// How the range criterion counts dropouts.
    pub dropouts: DropoutPolicy,
    /// The true pose of every frame.
    pub poses: &'a [Pose],
    /// The INS: frame 0's position and each frame's dead-reckoned displacement.
    pub dead_reckoning: &'a DeadReckoning,
    /// Assumed INS sigma, inches (each tracker's start).
    pub sigma_in: f64,
    /// Seed of the range noise.
    pub noise_seed: u64,
    /// Seed of the searches: frame k's is [`frame_seed`]`(search_seed, k)`.
    pub search_seed: u64,
}

/// What one estimator did at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrameOutcome {
    /// The frame's INS position: the last corrected position plus the dead-reckoned displacement.
    pub ins: [f64; 2],
    /// The corrected position after the frame (the INS position for INS only or a failed search).
    pub estimate: [f64; 2],
    /// Criterion evaluations of this frame's update.
    pub evaluations: u64,
    /// The estimate's 2 x 2 covariance, square inches (a filter's
    /// posterior, an optimizer's Laplace approximation); `None` for INS
    /// only, a failed search, an estimator that gives none or one that is
    /// not finite.
    pub covariance_in2: Option<[[f64; 2]; 2]>,
    /// Whether the search failed (the INS position was kept).
    pub failed: bool,
    /// Built map: how far the window this frame was matched against is
    /// from the truth, over its cells observed at least
    /// [`BuiltMap::min_observations`] times, before the frame is fused (the
    /// map's drift as the match sees it); `None` with a stored map, for INS
    /// only and at frame 0 (nothing built yet).
    pub map_error: Option<MapError>,
    /// Wall time of the update, seconds.
    pub wall_s: f64,
}

/// Frame `k`'s search seed: the first word of ChaCha8 stream `k` of `seed`.
pub fn frame_seed(seed: u64, k: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    rng.next_u64()
}

/// Measures frame `k` from the true pose through `prepared` (the beams for that pose's attitude).
pub fn measure(setup: &WalkSetup, prepared: &PreparedScan, k: usize) -> Vec<Option<f64>> {
    let pose = &setup.poses[k];
    let mut r = prepared.ranges(setup.truth, pose.position());
    setup.noise.apply(&mut r, setup.noise_seed, k as u64);
    r
}

/// Whether two poses share an attitude (so one prepared scan serves both).
fn same_attitude(a: &Pose, b: &Pose) -> bool {
    a.azimuth_deg == b.azimuth_deg && a.elevation_deg == b.elevation_deg && a.roll_deg == b.roll_deg
}

/// Walks every estimator (`None`: INS only) over the frames against the
/// stored map; returns one outcome per estimator and frame (`out[i][k]`).
pub fn run(setup: &WalkSetup, estimators: &[Option<&dyn Estimator>]) -> Vec<Vec<FrameOutcome>> {
    walk(setup, estimators, None).0
}

/// How a map is built while walking.
#[derive(Debug, Clone, Copy)]
pub struct BuiltMap<'a> {
    /// The per-cell Kalman filter's parameters (the map takes the truth's grid: its rows, columns and cell size).
    pub params: &'a ElevationMapParams,
    /// Half the side of the window matched against, cells (the window follows the vehicle, so cost per frame does not grow with the map).
    pub window_cells: usize,
    /// Cells with fewer observations than this are left out of the match
    /// (holes); 1 matches every observed cell.
    pub min_observations: u32,
    /// How the matched cells count.
    pub weighting: BuiltWeighting,
}

/// How the cells of a built map count in the match.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BuiltWeighting {
    /// Every matched cell alike: the walk's criterion on the window.
    #[default]
    None,
    /// Each residual weighted by the inverse of its cells' filtered
    /// variance: the [`WeightedHeightCriterion`] (a height criterion; the
    /// walk's `criterion` is not used).
    Variance,
}

impl BuiltWeighting {
    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            BuiltWeighting::None => "none",
            BuiltWeighting::Variance => "variance",
        }
    }
}

/// How far a built map is from the truth over its observed cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapError {
    /// Observed cells.
    pub cells: usize,
    /// Mean of map minus truth, inches (a vertical drift).
    pub mean_in: f64,
    /// Root mean square of map minus truth, inches.
    pub rms_in: f64,
}

impl MapError {
    /// The error of `map` against `truth` (on the same grid).
    pub fn of(map: &ElevationMap, truth: &Terrain) -> MapError {
        let (mut n, mut sum, mut sum_sq) = (0usize, 0.0, 0.0);
        for r in 0..map.rows() {
            for c in 0..map.cols() {
                if let (Some(a), Some(t)) = (map.altitude(r, c), truth.cell_altitude(r, c)) {
                    n += 1;
                    sum += a - t;
                    sum_sq += (a - t) * (a - t);
                }
            }
        }
        let d = n.max(1) as f64;
        MapError { cells: n, mean_in: sum / d, rms_in: (sum_sq / d).sqrt() }
    }
}

/// A walk that built its maps: the outcomes per estimator and frame, and each estimator's map error.
pub type BuiltWalk = (Vec<Vec<FrameOutcome>>, Vec<Option<MapError>>);

/// As [`run`], but without a stored map: each estimator builds its own
/// map while walking ([`BuiltMap`]); also returns each estimator's map
/// error at the end (`None` for the INS-only baseline, which builds none).
pub fn run_building(
    setup: &WalkSetup,
    estimators: &[Option<&dyn Estimator>],
    built: BuiltMap,
) -> Result<BuiltWalk, elevation_map::ElevationMapError> {
    // Fail on bad parameters before walking.
    built.params.build(setup.truth)?;
    let (frames, maps) = walk(setup, estimators, Some(built));
    Ok((frames, maps.iter().map(|m| m.as_ref().map(|m| MapError::of(m, setup.truth))).collect()))
}

/// The window of `map` within `half` cells of `at`, as a terrain, each
/// of its cells' filtered variance (cells with fewer than
/// `min_observations` observations are holes in both: NaN), and the
/// error of its other cells against `truth`.
fn window(
    map: &ElevationMap,
    truth: &Terrain,
    at: [f64; 2],
    half: usize,
    min_observations: u32,
) -> (Terrain, Vec<f64>, MapError) {
    let cell = truth.cell_in();
    let (fr, fc) = ((truth.y0_in() - at[1]) / cell, (at[0] - truth.x0_in()) / cell);
    let clamp = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n);
    let (r0, r1) = (clamp(fr - half as f64, map.rows()), clamp(fr + half as f64 + 1.0, map.rows()));
    let (c0, c1) = (clamp(fc - half as f64, map.cols()), clamp(fc + half as f64 + 1.0, map.cols()));
    let (r1, c1) = (r1.max(r0 + 1).min(map.rows()), c1.max(c0 + 1).min(map.cols()));
    let mut alt = Vec::with_capacity((r1 - r0) * (c1 - c0));
    let mut var = Vec::with_capacity((r1 - r0) * (c1 - c0));
    let (mut n, mut sum, mut sum_sq) = (0usize, 0.0, 0.0);
    for r in r0..r1 {
        for c in c0..c1 {
            let enough = map.count(r, c) >= min_observations.max(1);
            let a = map.altitude(r, c).filter(|_| enough);
            if let (Some(a), Some(t)) = (a, truth.cell_altitude(r, c)) {
                n += 1;
                sum += a - t;
                sum_sq += (a - t) * (a - t);
            }
            alt.push(a.unwrap_or(f64::NAN));
            var.push(map.variance(r, c).filter(|_| enough).unwrap_or(f64::NAN));
        }
    }
    let d = n.max(1) as f64;
    let error = MapError { cells: n, mean_in: sum / d, rms_in: (sum_sq / d).sqrt() };
    let (x0, y0) = (truth.x0_in() + c0 as f64 * cell, truth.y0_in() - r0 as f64 * cell);
    (Terrain::from_rows(r1 - r0, c1 - c0, cell, x0, y0, alt), var, error)
}

/// The walk, against the stored map or building one per estimator.
fn walk(
    setup: &WalkSetup,
    estimators: &[Option<&dyn Estimator>],
    built: Option<BuiltMap>,
) -> (Vec<Vec<FrameOutcome>>, Vec<Option<ElevationMap>>) {
    let dr = setup.dead_reckoning;
    assert_eq!(dr.motions.len(), setup.poses.len(), "one displacement per frame");
    let mut trackers: Vec<Option<Box<dyn Tracker + '_>>> =
        estimators.iter().map(|e| e.map(|e| e.tracker(dr.start, setup.sigma_in))).collect();
    let mut maps: Vec<Option<ElevationMap>> = estimators
        .iter()
        .map(|e| match (e, built) {
            (Some(_), Some(b)) => Some(b.params.build(setup.truth).expect("checked by run_building")),
            _ => None,
        })
        .collect();
    let mut positions = vec![dr.start; estimators.len()];
    let mut out: Vec<Vec<FrameOutcome>> = estimators.iter().map(|_| Vec::with_capacity(setup.poses.len())).collect();
    let mut prepared: Option<(Pose, PreparedScan)> = None;
    for (k, pose) in setup.poses.iter().enumerate() {
        if !prepared.as_ref().is_some_and(|(p, _)| same_attitude(p, pose)) {
            prepared = Some((*pose, setup.scanner.prepare(pose)));
        }
        let scan = &prepared.as_ref().expect("prepared above").1;
        let measured = measure(setup, scan, k);
        let motion = dr.motions[k];
        let seed = frame_seed(setup.search_seed, k as u64);
        for (i, estimator) in estimators.iter().enumerate() {
            let ins = [positions[i][0] + motion[0], positions[i][1] + motion[1]];
            let started = Instant::now();
            let window_map = match (&maps[i], built) {
                // Nothing built yet: frame 0 is only fused.
                (Some(_), Some(_)) if k == 0 => None,
                (Some(m), Some(b)) => Some(window(m, setup.truth, ins, b.window_cells, b.min_observations)),
                _ => None,
            };
            let weighted = built.is_some_and(|b| b.weighting == BuiltWeighting::Variance);
            let map = match (&window_map, built) {
                (Some((w, _, _)), _) => Some(w),
                (None, None) => Some(setup.map),
                (None, Some(_)) => None,
            };
            let (estimate, evaluations, covariance_in2, failed) = match (estimator, trackers[i].as_mut(), map) {
                (Some(estimator), Some(tracker), Some(map)) => {
                    let frame = FrameMatch {
                        map,
                        scan,
                        measured: &measured,
                        z_in: pose.z_in,
                        criterion: setup.criterion,
                        dropouts: setup.dropouts,
                        motion_in: motion,
                        seed,
                    };
                    let corrected = match &window_map {
                        Some((w, var, _)) if weighted => {
                            let criterion = WeightedHeightCriterion::new(w, var, scan, &measured, pose.z_in);
                            update_with(tracker.as_mut(), &criterion, motion, seed)
                        }
                        _ => correct_frame(tracker.as_mut(), &frame),
                    };
                    match corrected {
                        (Ok(e), evaluations) => {
                            let cov = e.covariance.filter(|c| c.iter().flatten().all(|v| v.is_finite()));
                            (tracker.position(), evaluations, cov, false)
                        }
                        (Err(_), evaluations) => {
                            trackers[i] = Some(estimator.tracker(ins, setup.sigma_in));
                            (ins, evaluations, None, true)
                        }
                    }
                }
                _ => (ins, 0, None, false),
            };
            if let Some(m) = maps[i].as_mut() {
                let believed = Pose { x_in: estimate[0], y_in: estimate[1], ..*pose };
                // A frame whose beams all miss the grid fuses nothing; that is not a failure of the walk.
                let _ = m.fuse_scan(setup.scanner, &believed, &measured);
            }
            positions[i] = estimate;
            out[i].push(FrameOutcome {
                ins,
                estimate,
                evaluations,
                covariance_in2,
                failed,
                map_error: window_map.as_ref().map(|w| w.2),
                wall_s: started.elapsed().as_secs_f64(),
            });
        }
    }
    (out, maps)
}

#[cfg(test)]
#[path = "correct_tests.rs"]
mod tests;
