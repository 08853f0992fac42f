//! The filters on real terrains (the thesis terrain, fBm): consistency, posteriors, the grid floor.

use super::*;
use crate::criteria::{CriterionKind, DropoutPolicy};
use crate::uncertainty::{fisher_information, NoiseModel};
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

/// Eight noisy exact-bilinear frames at the reference pose, tracked from 10 in off.
fn track(estimator: &dyn Estimator, kind: CriterionKind) -> (Vec<crate::Estimate>, [[f64; 2]; 2]) {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
    let frames: Vec<_> = (0..8)
        .map(|k| {
            let mut m = scan.ranges(&map, pose.position());
            RangeNoise::default().apply(&mut m, 17, k);
            m
        })
        .collect();
    let mut tracker = estimator.tracker([pose.x_in + 10.0, pose.y_in - 8.0], 12.0);
    let estimates = frames
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let c = kind.build(&map, &scan, m, pose.z_in, DropoutPolicy::MeanScaled);
            tracker.update(&FrameInput { criterion: &*c, motion_in: [0.0, 0.0], seed: k as u64 }).unwrap()
        })
        .collect();
    let j = fisher_information(&map, &scan, pose.position(), &NoiseModel::LISTING).times(8);
    (estimates, j.crlb().unwrap())
}

/// On the range criterion the point-mass posterior is near the bound
/// after eight frames. On the (faster) height criterion both filters
/// lock in with a covariance no better than the bound but are held to it
/// only loosely: the measured tip moves along the beam with the range
/// noise (inches at long range) over the bilinear surface's kinks, so the
/// height residual is neither linear in the noise nor unbiased, and its
/// one-frame posteriors scatter more than they claim.
#[test]
fn both_filters_lock_in_on_the_thesis_terrain_with_a_covariance_near_the_bound() {
    let pm = PointMassParams::default().check().unwrap();
    let pf = ParticleParams::default().check().unwrap();
    let cases = [
        (&pm as &dyn Estimator, CriterionKind::Range, 4.0, (0.7, 1.5)),
        (&pf, CriterionKind::Height, 3.0 / 0.2, (0.8, 5.0)),
        (&pm, CriterionKind::Height, 3.0 / 0.2, (0.8, 5.0)),
    ];
    for (estimator, kind, error_sds, (lo, hi)) in cases {
        let (estimates, crlb) = track(estimator, kind);
        let last = estimates.last().unwrap();
        let error = [last.position[0] - 150.0, last.position[1] + 303.125];
        let cov = last.covariance.unwrap();
        for i in 0..2 {
            let sd = crlb[i][i].sqrt();
            assert!(error[i].abs() < error_sds * sd, "{} {kind:?}: error {error:?}, bound sd {sd}", estimator.name());
            let ratio = cov[i][i] / crlb[i][i];
            assert!((lo..hi).contains(&ratio), "{} {kind:?} axis {i}: cov {cov:?} vs bound {crlb:?}", estimator.name());
        }
        assert!(!last.suspect && !last.is_degenerate(), "{} {kind:?}: {last:?}", estimator.name());
        assert!(last.multimodality.unwrap() < 0.01);
        // Later frames need fewer evaluations than the first.
        assert!(estimates[7].evaluations < estimates[0].evaluations, "{}", estimator.name());
    }
}

/// With a heading error of 1 degree, four noisy frames on fBm terrain
/// (not the thesis rings, which a rotation about their centre leaves
/// unchanged, so that heading trades against position along a valley):
/// the particle filter's heading posterior and the point-mass filter's
/// bank over headings narrow over the frames and hold the truth, and
/// the position is found.
#[test]
fn both_filters_track_a_heading_error() {
    use crate::core::HeadingFrame;
    let map = TerrainSpec::parse("fbm").unwrap().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
    let truth = Pose::reference();
    let ins = Pose { azimuth_deg: truth.azimuth_deg + 1.0, ..truth };
    let scan = scanner.prepare(&ins);
    let frames: Vec<_> = (0..4)
        .map(|k| {
            let mut m = scanner.prepare(&truth).ranges(&map, truth.position());
            RangeNoise::default().apply(&mut m, 23, k);
            m
        })
        .collect();
    let h = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 1.0 };
    let pf = ParticleParams::default().check().unwrap();
    let pm = PointMassParams::default().check().unwrap();
    for estimator in [&pf as &dyn Estimator, &pm] {
        let mut tracker = estimator.tracker([truth.x_in + 3.0, truth.y_in - 2.0], 6.0);
        let mut variances = Vec::new();
        for (k, m) in frames.iter().enumerate() {
            let c = CriterionKind::Height.build_with_heading(&map, &scan, m, truth.z_in, DropoutPolicy::MeanScaled, h);
            let e = tracker.update(&FrameInput { criterion: &*c, motion_in: [0.0, 0.0], seed: k as u64 }).unwrap();
            let hd = e.heading.unwrap();
            let var = hd.variance_deg2.unwrap();
            assert!((hd.offset_deg + 1.0).abs() < 3.0 * var.sqrt() + 0.05, "{} frame {k}: {hd:?}", estimator.name());
            variances.push(var);
            let error = [e.position[0] - truth.x_in, e.position[1] - truth.y_in];
            assert!(error[0].hypot(error[1]) < 1.5, "{} frame {k}: error {error:?}", estimator.name());
        }
        assert!(variances[3] < 0.6 * variances[0], "{}: {variances:?}", estimator.name());
    }
}
