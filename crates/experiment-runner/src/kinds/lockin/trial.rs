//! One trial: measure the frames from the true pose once, then let each
//! estimator track them in turn ([`estimators::Tracker`]; a single-frame
//! estimator searches each frame starting from the last estimate, as the
//! listing's main loop does). Estimators see identical frames, so
//! comparisons between them are paired.

use crate::seeds::mix_seed;
use elevation_map::{ElevationMap, UnobservedCells};
use estimators::uncertainty::{fisher_information, nees, Information, NoiseModel};
use estimators::{
    CriterionKind, DropoutPolicy, Estimate, Estimator, FrameInput, HeadingFrame, Status, TrajectoryPoint,
};
use serde::Serialize;
use std::time::Instant;
use terrain_sim::{NoiseKind, Pose, PreparedScan, RangeNoise, Scanner, Terrain};

/// Whether an error `[dx, dy]` counts as locked in: within `tolerance_in`
/// on each axis. Every "locked in" in driftlock is decided here.
pub fn locked_in(error: [f64; 2], tolerance_in: f64) -> bool {
    error[0].abs() <= tolerance_in && error[1].abs() <= tolerance_in
}

/// Everything that defines a trial except the estimator.
#[derive(Debug, Clone)]
pub struct TrialSetup<'a> {
    /// The terrain the scanner sees.
    pub truth: &'a Terrain,
    /// The stored map the estimators match against (usually the truth).
    pub map: &'a Terrain,
    /// With `built:N:fusing`: the filter state `map` was made from; each
    /// search's scan is fused into a copy of it at the estimated position
    /// (unobserved cells read as 0, as in `map`) before the next search.
    pub fusing: Option<&'a ElevationMap>,
    /// Pattern, ranging (also used for the predictions) and maximum range.
    pub scanner: &'a Scanner,
    /// Range noise of the measured frames.
    pub noise: RangeNoise,
    /// Which criterion the estimators minimise.
    pub criterion: CriterionKind,
    /// How the range criterion counts dropouts.
    pub dropouts: DropoutPolicy,
    /// The true pose.
    pub true_pose: Pose,
    /// INS error: INS position minus true position, inches.
    pub offset_in: [f64; 2],
    /// INS heading error: INS heading minus true heading, degrees. The
    /// frames are measured at the true heading and matched with the beams
    /// at the INS heading.
    pub heading_error_deg: f64,
    /// The INS heading sigma the estimators that search heading assume,
    /// degrees (0: no heading search, heading held at the INS value).
    pub heading_sigma_deg: f64,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Number of successive frames.
    pub scans: u32,
    /// The trial's seed: frame k's noise stream and each search's seed derive from it.
    pub seed: u64,
    /// Lock-in tolerance on each axis, inches.
    pub tolerance_in: f64,
}

/// Measured frames of a trial, shared by every estimator.
pub struct TrialFrames {
    /// The beams at the INS attitude (the true one but for the heading error).
    prepared: PreparedScan,
    /// The INS attitude.
    ins_pose: Pose,
    frames: Vec<Vec<Option<f64>>>,
    information: Option<Information>,
}

impl TrialFrames {
    /// Measures `setup.scans` frames from the true pose.
    pub fn measure(setup: &TrialSetup) -> Self {
        let true_scan = setup.scanner.prepare(&setup.true_pose);
        let frames = (0..u64::from(setup.scans))
            .map(|k| {
                let mut r = true_scan.ranges(setup.truth, setup.true_pose.position());
                setup.noise.apply(&mut r, setup.seed, k);
                r
            })
            .collect();
        let information = Self::information_of(setup, &true_scan);
        let ins_pose = Pose { azimuth_deg: setup.true_pose.azimuth_deg + setup.heading_error_deg, ..setup.true_pose };
        let prepared = if setup.heading_error_deg == 0.0 { true_scan } else { setup.scanner.prepare(&ins_pose) };
        TrialFrames { prepared, ins_pose, frames, information }
    }

    /// The Fisher information of one frame at the true pose on the stored
    /// map's bilinear surface, under the trial's range noise (`None`
    /// without noise, where the bound is zero and NEES undefined).
    fn information_of(setup: &TrialSetup, prepared: &PreparedScan) -> Option<Information> {
        if setup.noise.kind == NoiseKind::None {
            return None;
        }
        let model = NoiseModel { range: setup.noise.variance, model_variance_in2: 0.0 };
        Some(fisher_information(setup.map, prepared, setup.true_pose.position(), &model))
    }

    /// The frames.
    pub fn frames(&self) -> &[Vec<Option<f64>>] {
        &self.frames
    }

    /// The beams at the INS attitude the frames are matched with.
    pub fn scan(&self) -> &PreparedScan {
        &self.prepared
    }
}

/// What one estimator did in one trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialOutcome {
    /// True position `[x, y]`.
    pub true_position: [f64; 2],
    /// INS position `[x, y]` (where the first search starts).
    pub ins_position: [f64; 2],
    /// Final estimate `[x, y]`.
    pub estimate: [f64; 2],
    /// Estimate minus truth.
    pub error_in: [f64; 2],
    /// Euclidean norm of the error.
    pub error_norm_in: f64,
    /// The last estimate's heading minus the true heading, degrees (`None`
    /// where the estimator held heading at the INS value).
    pub heading_error_deg: Option<f64>,
    /// Whether the error is within the tolerance on each axis ([`locked_in`]).
    pub locked_in: bool,
    /// The estimate after each scan, with that scan's evaluations.
    pub per_scan: Vec<ScanOutcome>,
    /// Criterion evaluations over all scans.
    pub evaluations: u64,
    /// Iterations over all scans.
    pub iterations: u64,
    /// Status of the last search.
    pub status: Status,
    /// Accepted points of all searches, in order.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Wall time of the corrections, seconds: building each frame's
    /// criterion from its measured ranges and the search, not the
    /// simulation of the frames ([`TrialFrames::measure`]).
    pub wall_s: f64,
    /// How sure the last estimate is.
    pub uncertainty: Uncertainty,
}

/// What an estimate says of its own accuracy, and the bound at the truth.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Uncertainty {
    /// The estimate's 2 x 2 covariance, square inches (`None` where the
    /// estimator gives none).
    pub covariance_in2: Option<[[f64; 2]; 2]>,
    /// The Cramer-Rao bound at the true pose after the frames so far: the
    /// square roots of the diagonal of `(k J)^-1`, inches (`None` without
    /// range noise or where `J` is singular).
    pub crlb_in: Option<[f64; 2]>,
    /// The normalised estimation error squared under `covariance_in2`.
    pub nees: Option<f64>,
    /// The estimator's false-fix flag (consistency test or multimodality).
    pub suspect: bool,
    /// The estimator's degeneracy flag at the estimate (`None` where it
    /// cannot tell).
    pub degenerate: Option<bool>,
    /// The weak axis of a degenerate estimate's information, degrees from
    /// +x toward +y in `(-90, 90]` (`None` unless it is degenerate).
    pub weak_axis_deg: Option<f64>,
}

impl Uncertainty {
    /// The uncertainty of `est` with error `error` after `frames` frames of
    /// information `j` per frame.
    fn of(est: &Estimate, error: [f64; 2], j: Option<&Information>, frames: usize) -> Self {
        let crlb_in = j.and_then(|j| {
            let jk = j.times(frames);
            jk.crlb().map(|_| jk.crlb_std_in()).filter(|s| s.iter().all(|v| v.is_finite()))
        });
        Uncertainty {
            covariance_in2: est.covariance.filter(|c| c.iter().flatten().all(|v| v.is_finite())),
            crlb_in,
            nees: est.covariance.and_then(|c| nees(error, c)).filter(|v| v.is_finite()),
            suspect: est.suspect,
            degenerate: est.degeneracy.map(|d| d.degenerate),
            weak_axis_deg: est.degeneracy.filter(|d| d.degenerate).map(|d| d.weak_axis_deg()).filter(|a| a.is_finite()),
        }
    }
}

/// The estimate after one scan of a trial.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ScanOutcome {
    /// The estimate `[x, y]`.
    pub estimate: [f64; 2],
    /// Estimate minus truth.
    pub error_in: [f64; 2],
    /// Whether the error is within the tolerance on each axis.
    pub locked_in: bool,
    /// Criterion evaluations of this scan's search.
    pub evaluations: u64,
    /// How sure this scan's estimate is.
    pub uncertainty: Uncertainty,
}

/// Runs one estimator over a trial's frames, as a tracker started at the
/// INS position; frame k's search seed is `mix_seed(seed, 1 + k)`.
pub fn track(
    setup: &TrialSetup,
    frames: &TrialFrames,
    estimator: &dyn Estimator,
) -> Result<TrialOutcome, estimators::EstimatorError> {
    let truth = [setup.true_pose.x_in, setup.true_pose.y_in];
    let ins = [truth[0] + setup.offset_in[0], truth[1] + setup.offset_in[1]];
    let started = Instant::now();
    let mut tracker = estimator.tracker(ins, setup.sigma_in);
    let (mut evaluations, mut iterations) = (0, 0);
    let mut status = Status::Converged;
    let mut trajectory = Vec::new();
    let mut per_scan = Vec::with_capacity(frames.frames.len());
    let mut last = Uncertainty::default();
    let mut heading_error_deg = None;
    // With `built:N:fusing`, the filter state fused so far, and its terrain
    // once a scan has been fused (until then `setup.map` is it).
    let mut fused: Option<(ElevationMap, Option<Terrain>)> = setup.fusing.map(|m| (m.clone(), None));
    for (k, measured) in frames.frames.iter().enumerate() {
        let z = setup.true_pose.z_in;
        let map = fused.as_ref().and_then(|(_, t)| t.as_ref()).unwrap_or(setup.map);
        let criterion = if setup.heading_sigma_deg > 0.0 {
            let heading =
                HeadingFrame { scanner: setup.scanner, attitude: frames.ins_pose, sigma_deg: setup.heading_sigma_deg };
            setup.criterion.build_with_heading(map, &frames.prepared, measured, z, setup.dropouts, heading)
        } else {
            setup.criterion.build(map, &frames.prepared, measured, z, setup.dropouts)
        };
        let frame = FrameInput {
            criterion: criterion.as_ref(),
            motion_in: [0.0, 0.0],
            seed: mix_seed(setup.seed, 1 + k as u64),
        };
        let est = tracker.update(&frame)?;
        heading_error_deg = est.heading.map(|h| setup.heading_error_deg + h.offset_deg);
        evaluations += est.evaluations;
        iterations += est.iterations;
        status = est.status;
        let scan_evaluations = est.evaluations;
        let p = tracker.position();
        drop(criterion);
        if let Some((state, terrain)) = fused.as_mut() {
            // The scan, fused where the search believes the vehicle is.
            let believed = Pose { x_in: p[0], y_in: p[1], ..frames.ins_pose };
            state
                .fuse_scan(setup.scanner, &believed, measured)
                .expect("a trial's frame has one range per beam of its scanner");
            *terrain = Some(state.to_terrain(UnobservedCells::Zero));
        }
        let error = [p[0] - truth[0], p[1] - truth[1]];
        last = Uncertainty::of(&est, error, frames.information.as_ref(), k + 1);
        trajectory.extend(est.trajectory);
        per_scan.push(ScanOutcome {
            estimate: p,
            error_in: error,
            locked_in: locked_in(error, setup.tolerance_in),
            evaluations: scan_evaluations,
            uncertainty: last,
        });
    }
    let estimate = tracker.position();
    let error_in = [estimate[0] - truth[0], estimate[1] - truth[1]];
    Ok(TrialOutcome {
        true_position: truth,
        ins_position: ins,
        estimate,
        error_in,
        error_norm_in: error_in[0].hypot(error_in[1]),
        heading_error_deg,
        locked_in: locked_in(error_in, setup.tolerance_in),
        per_scan,
        evaluations,
        iterations,
        status,
        trajectory,
        wall_s: started.elapsed().as_secs_f64(),
        uncertainty: last,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use estimators::EstimatorConfig;
    use terrain_sim::{Ranging, ScanPattern, TerrainSpec};

    /// With `built:N:fusing` the first search matches the built map as it
    /// is (nothing fused yet), so its estimate is the frozen map's; each
    /// later search matches a map with the earlier scans fused in, which
    /// moves some estimates.
    #[test]
    fn fusing_shares_the_first_scan_with_the_frozen_map_and_moves_later_ones() {
        use crate::spec::StoredMap;
        let truth = TerrainSpec::default().build().unwrap();
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
        let noise = RangeNoise::of_kind(NoiseKind::Gaussian);
        let pose = Pose::reference();
        let state =
            crate::world::built_map(StoredMap::BuiltFusing(4), &truth, &scanner, &noise, &pose, 1).unwrap().unwrap();
        let map = state.to_terrain(UnobservedCells::Zero);
        let estimator = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
        let mut moved = 0;
        for (i, offset) in [[5.0, -4.0], [8.0, 6.0], [-10.0, 3.0], [2.0, 9.0]].into_iter().enumerate() {
            let setup = |fusing: bool| TrialSetup {
                truth: &truth,
                map: &map,
                fusing: fusing.then_some(&state),
                scanner: &scanner,
                noise,
                criterion: CriterionKind::Range,
                dropouts: DropoutPolicy::PlainSum,
                true_pose: pose,
                offset_in: offset,
                heading_error_deg: 0.0,
                heading_sigma_deg: 0.0,
                sigma_in: 6.0,
                scans: 4,
                seed: 40 + i as u64,
                tolerance_in: 3.0,
            };
            let (frozen, fusing) = (setup(false), setup(true));
            let a = track(&frozen, &TrialFrames::measure(&frozen), estimator.as_ref()).unwrap();
            let b = track(&fusing, &TrialFrames::measure(&fusing), estimator.as_ref()).unwrap();
            assert_eq!(a.per_scan[0].estimate, b.per_scan[0].estimate, "offset {offset:?}: scan 1 is shared");
            assert_eq!(a.per_scan[0].evaluations, b.per_scan[0].evaluations);
            moved += usize::from(
                a.per_scan
                    .iter()
                    .zip(&b.per_scan)
                    .any(|(x, y)| x.evaluations != y.evaluations || x.estimate != y.estimate),
            );
        }
        assert!(moved > 0, "fusing changed no later search: the scans are not fused");
    }

    /// A 2 degree INS heading error on a noise-free fBm frame: with a heading
    /// search (sigma 1 degree) `exhaustive` and `branch-and-bound` find it
    /// (the 0.25 degree lattice holds -2) and the true position; without one
    /// every estimator holds heading at the INS value and says so.
    #[test]
    fn a_heading_error_is_found_with_a_heading_search_and_held_without() {
        let map = TerrainSpec::parse("fbm").unwrap().build().unwrap();
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let setup = |heading_sigma_deg: f64| TrialSetup {
            truth: &map,
            map: &map,
            fusing: None,
            scanner: &scanner,
            noise: RangeNoise::of_kind(NoiseKind::None),
            criterion: CriterionKind::Height,
            dropouts: DropoutPolicy::MeanScaled,
            true_pose: Pose::reference(),
            offset_in: [2.0, -1.0],
            heading_error_deg: 2.0,
            heading_sigma_deg,
            sigma_in: 1.5,
            scans: 1,
            seed: 7,
            tolerance_in: 3.0,
        };
        for name in ["exhaustive", "branch-and-bound"] {
            let estimator = EstimatorConfig::parse(name).unwrap().build().unwrap();
            let on = setup(1.0);
            let o = track(&on, &TrialFrames::measure(&on), estimator.as_ref()).unwrap();
            assert_eq!(o.heading_error_deg, Some(0.0), "{name}: {o:?}");
            assert!(o.error_norm_in < 1e-9, "{name}: error {:?}", o.error_in);
            let off = setup(0.0);
            let o = track(&off, &TrialFrames::measure(&off), estimator.as_ref()).unwrap();
            assert_eq!(o.heading_error_deg, None, "{name}: heading held");
            assert!(o.error_norm_in > 0.1, "{name}: a 2 degree heading error moves the fix: {:?}", o.error_in);
        }
    }
}
