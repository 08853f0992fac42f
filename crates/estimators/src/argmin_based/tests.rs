//! Tests of `argmin_based` (kept beside it so that the module stays one job: the code).

use super::*;
use crate::core::EstimatorParams;

#[test]
fn infinite_phi_becomes_a_large_finite_cost_and_back() {
    assert_eq!(finite_cost(f64::INFINITY), OFF_MAP_COST);
    assert_eq!(finite_cost(f64::NAN), OFF_MAP_COST);
    assert_eq!(finite_cost(2.5), 2.5);
    assert_eq!(cost_to_phi(OFF_MAP_COST), f64::INFINITY);
    assert_eq!(cost_to_phi(2.5), 2.5);
}

#[test]
fn termination_reasons_map_to_statuses() {
    assert_eq!(status_of(Some(&TerminationReason::MaxItersReached)), Status::IterationLimit);
    assert_eq!(status_of(Some(&TerminationReason::SolverConverged)), Status::Converged);
    assert_eq!(status_of(Some(&TerminationReason::SolverExit("stall".into()))), Status::Converged);
    assert_eq!(status_of(None), Status::Failed);
}

#[test]
fn bad_params_are_rejected_by_name() {
    fn bad<T: std::fmt::Debug>(checked: Result<T, crate::core::ParamError>) -> &'static str {
        checked.unwrap_err().param
    }
    assert_eq!(bad(NelderMeadParams { sigma_scale: 0.0, ..Default::default() }.check()), "sigma_scale");
    assert_eq!(bad(NelderMeadParams { max_iters: 0, ..Default::default() }.check()), "max_iters");
    assert_eq!(bad(NelderMeadParams { sd_tolerance: -1.0, ..Default::default() }.check()), "sd_tolerance");
    assert_eq!(bad(LbfgsParams { memory: 0, ..Default::default() }.check()), "memory");
    assert_eq!(bad(LbfgsParams { h_in: 0.0, ..Default::default() }.check()), "h_in");
    assert_eq!(bad(LbfgsParams { tolerance_grad: -1.0, ..Default::default() }.check()), "tolerance_grad");
    assert_eq!(bad(GaussNewtonParams { max_iters: 0, ..Default::default() }.check()), "max_iters");
    assert_eq!(bad(GaussNewtonParams { h_in: -1.0, ..Default::default() }.check()), "h_in");
    assert_eq!(bad(GaussNewtonParams { window_scale: 0.0, ..Default::default() }.check()), "window_scale");
    assert_eq!(bad(ParticleSwarmParams { particles: 1, ..Default::default() }.check()), "particles");
    assert_eq!(bad(ParticleSwarmParams { bound_scale: -1.0, ..Default::default() }.check()), "bound_scale");
    assert_eq!(bad(ParticleSwarmParams { social: 0.0, ..Default::default() }.check()), "social");
    assert_eq!(bad(SimulatedAnnealingParams { cooling: 1.0, ..Default::default() }.check()), "cooling");
    assert_eq!(
        bad(SimulatedAnnealingParams { initial_temperature: 0.0, ..Default::default() }.check()),
        "initial_temperature"
    );
    assert_eq!(bad(SimulatedAnnealingParams { stall_best: 0, ..Default::default() }.check()), "stall_best");
}

#[test]
fn central_differences_fall_back_to_one_side_and_to_zero() {
    let f = |xy: [f64; 2]| {
        let v = 3.0 * xy[0] + 2.0 * xy[1];
        (v, xy[0] < 1.5)
    };
    // Both sides on x and y; then only the minus side on x.
    assert_eq!(central_differences([0.0, 0.0], 1.0, f), [3.0, 2.0]);
    assert_eq!(central_differences([1.0, 0.0], 1.0, f), [3.0, 2.0]);
    // No data at the centre or on either side: zero.
    assert_eq!(central_differences([5.0, 0.0], 1.0, f), [0.0, 0.0]);
}
