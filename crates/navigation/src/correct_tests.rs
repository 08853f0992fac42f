//! Tests of `correct` (kept beside it so that the module stays one job: the code).

use super::*;
use crate::ins::InsModel;
use crate::trajectory::{Trajectory, Walk};
use elevation_map::ElevationMapParams;
use estimators::EstimatorConfig;
use terrain_sim::generators::FbmTerrain;
use terrain_sim::{NoiseKind, ScanPattern};

/// The walk's true poses, their horizontal positions and frame times.
fn path(walk: &Walk) -> (Vec<Pose>, Vec<[f64; 2]>, Vec<f64>) {
    let poses = walk.poses();
    let xy = poses.iter().map(|p| [p.x_in, p.y_in]).collect();
    let times = (0..poses.len()).map(|k| walk.time_s(k)).collect();
    (poses, xy, times)
}

fn world() -> (Terrain, Scanner, Walk) {
    let terrain = FbmTerrain { rows: 256, cols: 256, ..Default::default() }.generate().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), terrain_sim::Ranging::March);
    let t = Trajectory::Line { start_in: [300.0, -700.0], heading_deg: 20.0, length_in: 400.0 };
    let walk = Walk::new(&t, 12.0, 2.0, 30, Pose::level(0.0, 0.0, -120.0)).unwrap();
    (terrain, scanner, walk)
}

fn setup<'a>(t: &'a Terrain, s: &'a Scanner, poses: &'a [Pose], dr: &'a DeadReckoning) -> WalkSetup<'a> {
    WalkSetup {
        truth: t,
        map: t,
        scanner: s,
        noise: RangeNoise::of_kind(NoiseKind::None),
        criterion: CriterionKind::Range,
        dropouts: DropoutPolicy::MeanScaled,
        poses,
        dead_reckoning: dr,
        sigma_in: 12.0,
        noise_seed: 1,
        search_seed: 2,
    }
}

#[test]
fn zero_drift_with_a_stored_map_gives_the_true_path() {
    let (terrain, scanner, walk) = world();
    let (poses, xy, times) = path(&walk);
    let dr = InsModel::default().dead_reckon(&xy, &times, 3);
    let grid = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
    let out = run(&setup(&terrain, &scanner, &poses, &dr), &[None, Some(grid.as_ref())]);
    for (i, frames) in out.iter().enumerate() {
        assert_eq!(frames.len(), poses.len());
        for (k, f) in frames.iter().enumerate() {
            assert!(!f.failed, "estimator {i} frame {k}");
            let e = (f.estimate[0] - xy[k][0]).hypot(f.estimate[1] - xy[k][1]);
            assert!(e < 1e-6, "estimator {i} frame {k}: error {e}");
        }
    }
    assert!(out[1].iter().all(|f| f.evaluations > 0), "the grid searched every frame");
    assert!(out.iter().flatten().all(|f| f.map_error.is_none()), "a stored map builds nothing");
}

#[test]
fn correction_is_fed_back_and_ins_only_drifts() {
    let (terrain, scanner, walk) = world();
    let (poses, xy, times) = path(&walk);
    let model = InsModel { velocity_bias_in_s: [0.8, -0.6], ..Default::default() };
    let dr = model.dead_reckon(&xy, &times, 3);
    let grid = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
    let out = run(&setup(&terrain, &scanner, &poses, &dr), &[None, Some(grid.as_ref())]);
    let last = poses.len() - 1;
    let err = |f: &FrameOutcome, k: usize| (f.estimate[0] - xy[k][0]).hypot(f.estimate[1] - xy[k][1]);
    // INS only: the bias times the time, 1 in/s for 14.5 s.
    assert!((err(&out[0][last], last) - times[last]).abs() < 1e-6);
    // Corrected: each frame's INS position is the last estimate plus the displacement.
    for k in 1..poses.len() {
        let (prev, f) = (out[1][k - 1], out[1][k]);
        assert_eq!(f.ins, [prev.estimate[0] + dr.motions[k][0], prev.estimate[1] + dr.motions[k][1]]);
    }
    assert!(err(&out[1][last], last) < 3.0, "corrected error {}", err(&out[1][last], last));
}

#[test]
fn a_map_built_while_walking_without_drift_matches_the_truth() {
    let (terrain, scanner, walk) = world();
    let (poses, xy, times) = path(&walk);
    let dr = InsModel::default().dead_reckon(&xy, &times, 3);
    let grid = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
    let params = ElevationMapParams::listing();
    let built = BuiltMap { params: &params, window_cells: 80, min_observations: 1, weighting: BuiltWeighting::None };
    let (out, errors) =
        run_building(&setup(&terrain, &scanner, &poses, &dr), &[None, Some(grid.as_ref())], built).unwrap();
    assert!(errors[0].is_none(), "the baseline builds no map");
    let e = errors[1].unwrap();
    // Noise-free ranges fused at the true positions: the map is the terrain up to the march's 1-in steps.
    assert!(e.cells > 300 && e.rms_in < 1.5, "{e:?}");
    assert_eq!(out[1][0].evaluations, 0, "frame 0 has no map to match");
    // The window matched at each later frame is the terrain too; nothing is built for the baseline or at frame 0.
    assert!(out[0].iter().all(|f| f.map_error.is_none()) && out[1][0].map_error.is_none());
    for (k, f) in out[1].iter().enumerate().skip(1) {
        let w = f.map_error.unwrap_or_else(|| panic!("frame {k} has no map error"));
        assert!(w.cells > 100 && w.cells <= e.cells && w.rms_in < 1.5, "frame {k}: {w:?}");
    }
    let last = poses.len() - 1;
    let err = (out[1][last].estimate[0] - xy[last][0]).hypot(out[1][last].estimate[1] - xy[last][1]);
    assert!(err < 3.0, "corrected against the built map: error {err}");
}

#[test]
fn the_variance_weighted_built_map_tracks_without_drift_and_min_observations_thins_the_match() {
    let (terrain, scanner, walk) = world();
    let (poses, xy, times) = path(&walk);
    let dr = InsModel::default().dead_reckon(&xy, &times, 3);
    let grid = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
    let params = ElevationMapParams::listing();
    let mut s = setup(&terrain, &scanner, &poses, &dr);
    s.criterion = CriterionKind::Height;
    let run = |min_observations, weighting| {
        let built = BuiltMap { params: &params, window_cells: 80, min_observations, weighting };
        run_building(&s, &[Some(grid.as_ref())], built).unwrap().0.remove(0)
    };
    let last = poses.len() - 1;
    for weighting in [BuiltWeighting::None, BuiltWeighting::Variance] {
        let out = run(1, weighting);
        let err = (out[last].estimate[0] - xy[last][0]).hypot(out[last].estimate[1] - xy[last][1]);
        assert!(err < 3.0, "{weighting:?}: error {err}");
        assert!(out[1..].iter().all(|f| !f.failed && f.evaluations > 0), "{weighting:?}");
    }
    // No cell is observed a million times: nothing to match, every search after frame 0 fails.
    let none = run(1_000_000, BuiltWeighting::Variance);
    assert!(none[1..].iter().all(|f| f.failed), "{:?}", &none[..3]);
}

#[test]
fn frame_seeds_differ_by_frame_and_repeat() {
    assert_eq!(frame_seed(5, 1), frame_seed(5, 1));
    assert_ne!(frame_seed(5, 1), frame_seed(5, 2));
    assert_ne!(frame_seed(5, 1), frame_seed(6, 1));
}
