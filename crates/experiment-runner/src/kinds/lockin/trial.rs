//! One trial: measure the frames from the true pose once, then let each
//! estimator track them in turn ([`estimators::Tracker`]; a single-frame
//! estimator searches each frame starting from the last estimate, as the
//! listing's main loop does). Estimators see identical frames, so
//! comparisons between them are paired.

use crate::seeds::mix_seed;
use estimators::{CriterionKind, DropoutPolicy, Estimator, FrameInput, Status, TrajectoryPoint};
use serde::Serialize;
use std::time::Instant;
use terrain_sim::{Pose, PreparedScan, RangeNoise, Scanner, Terrain};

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
    prepared: PreparedScan,
    frames: Vec<Vec<Option<f64>>>,
}

impl TrialFrames {
    /// Measures `setup.scans` frames from the true pose.
    pub fn measure(setup: &TrialSetup) -> Self {
        let prepared = setup.scanner.prepare(&setup.true_pose);
        let frames = (0..u64::from(setup.scans))
            .map(|k| {
                let mut r = prepared.ranges(setup.truth, setup.true_pose.position());
                setup.noise.apply(&mut r, setup.seed, k);
                r
            })
            .collect();
        TrialFrames { prepared, frames }
    }

    /// The frames.
    pub fn frames(&self) -> &[Vec<Option<f64>>] {
        &self.frames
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
    /// Wall time of the searches, seconds.
    pub wall_s: f64,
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
    for (k, measured) in frames.frames.iter().enumerate() {
        let criterion =
            setup.criterion.build(setup.map, &frames.prepared, measured, setup.true_pose.z_in, setup.dropouts);
        let frame = FrameInput {
            criterion: criterion.as_ref(),
            motion_in: [0.0, 0.0],
            seed: mix_seed(setup.seed, 1 + k as u64),
        };
        let est = tracker.update(&frame)?;
        evaluations += est.evaluations;
        iterations += est.iterations;
        status = est.status;
        let scan_evaluations = est.evaluations;
        trajectory.extend(est.trajectory);
        let p = tracker.position();
        let error = [p[0] - truth[0], p[1] - truth[1]];
        per_scan.push(ScanOutcome {
            estimate: p,
            error_in: error,
            locked_in: locked_in(error, setup.tolerance_in),
            evaluations: scan_evaluations,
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
        locked_in: locked_in(error_in, setup.tolerance_in),
        per_scan,
        evaluations,
        iterations,
        status,
        trajectory,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
