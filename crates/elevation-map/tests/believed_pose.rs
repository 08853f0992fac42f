//! The pose the map believes matters: fusing at a horizontally wrong pose
//! puts every measurement in the wrong cell.
//!
//! Measured (thesis terrain, reference pose, listing filter, 8 scans,
//! Gaussian noise, seeds 1-5): rms error at the true pose 1.35-1.91 in; the
//! ratio wrong/true is 1.90-2.64 for a 6-in offset along x or y and
//! 3.28-5.01 for 12 in. The assertions below are 1.5 and 2.5.

use elevation_map::{run_walker, run_walker_with, try_run_walker_with, ElevationMapParams, WalkerConfig, WalkerError};
use terrain_sim::TerrainSpec;

fn config(seed: u64) -> WalkerConfig {
    WalkerConfig { scans: 8, seed, map: ElevationMapParams::listing(), ..Default::default() }
}

#[test]
fn a_map_fused_at_a_wrong_pose_is_worse_than_at_the_true_pose() {
    let truth = TerrainSpec::default().build().unwrap();
    for seed in 1..=3 {
        let at_truth = run_walker(&config(seed), &truth).unwrap().map_error.rms_in;
        for (offset, min_ratio) in [([6.0, 0.0], 1.5), ([0.0, 6.0], 1.5), ([12.0, 0.0], 2.5), ([0.0, -12.0], 2.5)] {
            let cfg = WalkerConfig { ins_offset_in: offset, ..config(seed) };
            let wrong = run_walker(&cfg, &truth).unwrap();
            let ratio = wrong.map_error.rms_in / at_truth;
            assert!(
                ratio >= min_ratio,
                "seed {seed}, offset {offset:?}: rms {:.3} vs {at_truth:.3} (x{ratio:.2} < x{min_ratio})",
                wrong.map_error.rms_in
            );
            assert!(wrong.scans.iter().all(|s| s.believed_pose.x_in - s.true_pose.x_in == offset[0]
                && s.believed_pose.y_in - s.true_pose.y_in == offset[1]));
        }
    }
}

/// `run_walker` believes the INS pose; the closure form with the same poses
/// gives the same map, and a closure that corrects the INS pose back to the
/// truth gives the true-pose map.
#[test]
fn the_belief_closure_decides_where_frames_are_fused() {
    let truth = TerrainSpec::default().build().unwrap();
    let cfg = WalkerConfig { ins_offset_in: [6.0, -6.0], ..config(2) };
    let ins = run_walker(&cfg, &truth).unwrap();
    let same = run_walker_with(&cfg, &truth, |ctx| ctx.ins_pose).unwrap();
    assert_eq!(ins.map, same.map);
    let corrected = run_walker_with(&cfg, &truth, |ctx| ctx.true_pose).unwrap();
    let at_truth = run_walker(&config(2), &truth).unwrap();
    assert_eq!(corrected.map, at_truth.map);
    assert_ne!(corrected.map, ins.map);
    assert!(corrected.map_error.rms_in < ins.map_error.rms_in);
}

#[derive(Debug)]
struct NoLock(usize);

impl std::fmt::Display for NoLock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "estimator did not lock in after {} moves", self.0)
    }
}

impl std::error::Error for NoLock {}

/// An error from the belief closure at scan 2 stops the run there and comes
/// back with the scan number and the closure's error as its source; the
/// closure is not called again and nothing panics.
#[test]
fn a_failing_belief_is_returned_with_its_scan() {
    let truth = TerrainSpec::default().build().unwrap();
    let cfg = WalkerConfig { scans: 5, ..config(1) };
    let mut calls = Vec::new();
    let e = try_run_walker_with(&cfg, &truth, |ctx| {
        calls.push(ctx.scan);
        if ctx.scan == 2 {
            Err(NoLock(7))
        } else {
            Ok(ctx.ins_pose)
        }
    })
    .unwrap_err();
    assert_eq!(calls, [1, 2]);
    assert_eq!(e.to_string(), "scan 2: the pose correction failed: estimator did not lock in after 7 moves");
    match &e {
        WalkerError::Belief { scan, source } => {
            assert_eq!(*scan, 2);
            assert_eq!(source.downcast_ref::<NoLock>().map(|n| n.0), Some(7));
        }
        other => panic!("{other:?}"),
    }
    let source = std::error::Error::source(&e).expect("the closure's error is the source");
    assert_eq!(source.to_string(), "estimator did not lock in after 7 moves");

    // A belief that never fails gives what run_walker_with gives.
    let ok = try_run_walker_with(&cfg, &truth, |ctx| Ok::<_, NoLock>(ctx.ins_pose)).unwrap();
    assert_eq!(ok.map, run_walker_with(&cfg, &truth, |ctx| ctx.ins_pose).unwrap().map);
    assert_eq!(ok.scans, run_walker(&cfg, &truth).unwrap().scans);
}
