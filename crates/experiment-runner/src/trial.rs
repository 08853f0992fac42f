//! One trial: measure the frames from the true pose once, then let each
//! estimator search them in turn, every scan starting from the last
//! estimate, as the listing's main loop does. Estimators see identical
//! frames, so comparisons between them are paired.

use estimators::{CriterionKind, DropoutPolicy, Estimator, SearchInput, Status, TrajectoryPoint};
use serde::Serialize;
use std::time::Instant;
use terrain_sim::{Pose, PreparedScan, RangeNoise, Scanner, Terrain};

/// splitmix64: a well-mixed 64-bit hash, used to derive seeds from an
/// experiment seed and indices so that they never depend on thread order.
pub fn mix_seed(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_add(0x9E37_79B9_7F4A_7C15).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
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
    /// Number of successive frames (searches).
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
    /// Whether both error components are within the tolerance.
    pub locked_in: bool,
    /// Error norm after each scan.
    pub error_per_scan_in: Vec<f64>,
    /// Whether the estimate was locked in after each scan.
    pub locked_per_scan: Vec<bool>,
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

/// Runs one estimator over a trial's frames.
pub fn search(
    setup: &TrialSetup,
    frames: &TrialFrames,
    estimator: &dyn Estimator,
) -> Result<TrialOutcome, estimators::EstimatorError> {
    let truth = [setup.true_pose.x_in, setup.true_pose.y_in];
    let ins = [truth[0] + setup.offset_in[0], truth[1] + setup.offset_in[1]];
    let started = Instant::now();
    let mut position = ins;
    let (mut evaluations, mut iterations) = (0, 0);
    let mut status = Status::Converged;
    let mut trajectory = Vec::new();
    let mut error_per_scan_in = Vec::with_capacity(frames.frames.len());
    let mut locked_per_scan = Vec::with_capacity(frames.frames.len());
    for (k, measured) in frames.frames.iter().enumerate() {
        let criterion =
            setup.criterion.build(setup.map, &frames.prepared, measured, setup.true_pose.z_in, setup.dropouts);
        let input = SearchInput {
            criterion: criterion.as_ref(),
            start: position,
            sigma_in: setup.sigma_in,
            seed: mix_seed(setup.seed, 1 + k as u64),
        };
        let est = estimator.estimate(&input)?;
        position = est.position;
        evaluations += est.evaluations;
        iterations += est.iterations;
        status = est.status;
        trajectory.extend(est.trajectory);
        error_per_scan_in.push((position[0] - truth[0]).hypot(position[1] - truth[1]));
        locked_per_scan.push(
            (position[0] - truth[0]).abs() <= setup.tolerance_in
                && (position[1] - truth[1]).abs() <= setup.tolerance_in,
        );
    }
    let error_in = [position[0] - truth[0], position[1] - truth[1]];
    Ok(TrialOutcome {
        true_position: truth,
        ins_position: ins,
        estimate: position,
        error_in,
        error_norm_in: error_in[0].hypot(error_in[1]),
        locked_in: error_in[0].abs() <= setup.tolerance_in && error_in[1].abs() <= setup.tolerance_in,
        error_per_scan_in,
        locked_per_scan,
        evaluations,
        iterations,
        status,
        trajectory,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_seeds_differ_and_repeat() {
        assert_eq!(mix_seed(1, 2), mix_seed(1, 2));
        assert_ne!(mix_seed(1, 2), mix_seed(2, 1));
        assert_ne!(mix_seed(1, 2), mix_seed(1, 3));
    }
}
