//! The thesis's own numbers and failures, reproduced.

mod common;

use common::{distance, Bowl};
use estimators::gradient::{fit_matrix, PRINTED_B};
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig, SearchInput, Status};
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

#[test]
fn fit_matrix_equals_the_printed_b() {
    let b = fit_matrix();
    for (i, row) in PRINTED_B.iter().enumerate() {
        for (j, want) in row.iter().enumerate() {
            assert!((b[(i, j)] - want).abs() < 1e-12, "B[{i}][{j}] = {} vs printed {want}", b[(i, j)]);
        }
    }
}

const MIN: [f64; 2] = [3.3, -2.1];
const START: [f64; 2] = [7.0, -5.0];

#[test]
fn corrected_newton_solves_a_quadratic_in_one_step() {
    let bowl = Bowl::at(MIN);
    let input = SearchInput { criterion: &bowl, start: START, sigma_in: 12.0, seed: 0 };
    let e = EstimatorConfig::parse("newton").unwrap().build().unwrap().estimate(&input).unwrap();
    let first_step = e.trajectory[1].position;
    assert!(distance(first_step, MIN) < 1e-9, "first step to {first_step:?}");
    assert!(distance(e.position, MIN) < 1e-9);
}

#[test]
fn thesis_newton_steps_away_from_the_minimum() {
    let bowl = Bowl::at(MIN);
    let input = SearchInput { criterion: &bowl, start: START, sigma_in: 12.0, seed: 0 };
    let e = EstimatorConfig::parse("thesis-newton").unwrap().build().unwrap().estimate(&input).unwrap();
    assert_eq!(e.iterations, 1);
    let (before, after) = (distance(START, MIN), distance(e.position, MIN));
    assert!(after > before, "moved from {before:.3} to {after:.3} in from the minimum");
    assert!(bowl.phi(e.position) > bowl.phi(START));
}

/// Thesis terrain, thesis pattern, listing (march) ranging, no noise, at
/// the reference pose; the range criterion.
fn reference_search(name: &str, offset: [f64; 2]) -> (estimators::Estimate, [f64; 2]) {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    assert_eq!([pose.x_in, pose.y_in, pose.z_in], [150.0, -303.125, -120.0]);
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    let criterion = CriterionKind::Range.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
    let truth = [pose.x_in, pose.y_in];
    let start = [truth[0] + offset[0], truth[1] + offset[1]];
    let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 0 };
    (EstimatorConfig::parse(name).unwrap().build().unwrap().estimate(&input).unwrap(), truth)
}

#[test]
fn thesis_grid_reaches_zero_error_from_5_m4_and_18_m17() {
    for offset in [[5.0, -4.0], [18.0, -17.0]] {
        let (e, truth) = reference_search("thesis-grid", offset);
        assert_eq!(e.position, truth, "offset {offset:?}: {e:?}");
        assert_eq!(e.phi, 0.0);
        assert_eq!(e.evaluations, 1 + 8 * e.iterations);
    }
}

#[test]
fn listing_grid_ends_where_it_started() {
    for offset in [[5.0, -4.0], [18.0, -17.0]] {
        let (e, truth) = reference_search("listing-grid", offset);
        assert_eq!(e.position, [truth[0] + offset[0], truth[1] + offset[1]]);
        assert_eq!((e.iterations, e.evaluations, e.status), (4, 33, Status::Converged));
        assert!(e.phi > 0.0);
    }
}
