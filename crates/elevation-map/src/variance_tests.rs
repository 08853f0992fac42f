//! Tests of `variance` (kept beside it so that the module stays one job: the code).

use super::*;
use terrain_sim::geometry::tip_closed_form;
use terrain_sim::{BodyFrame, Pose};

#[test]
fn models_parse_and_serialize_kebab_case() {
    for name in VARIANCE_MODEL_NAMES {
        let m = VarianceModel::parse(name).unwrap();
        assert_eq!(m.name(), *name);
        assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{name}\""));
    }
    assert!(VarianceModel::parse("kalman").unwrap_err().contains("propagated"));
    for m in [VarianceModel::Listing, VarianceModel::Text, VarianceModel::Propagated] {
        assert_eq!(m.to_string().parse::<VarianceModel>(), Ok(m));
    }
    assert_eq!("kalman".parse::<VarianceModel>(), VarianceModel::parse("kalman"));
    assert_eq!(serde_json::to_string(&GateMode::Inflate).unwrap(), "\"inflate\"");
}

#[test]
fn priors_and_process_noise_follow_the_thesis() {
    assert_eq!(VarianceModel::Listing.default_prior_variance_in2(), 144_000.0);
    assert_eq!(VarianceModel::Text.default_prior_variance_in2(), 120.0 * 120.0);
    assert_eq!(VarianceModel::Text.process_variance_in2(), 0.232);
    assert_eq!(VarianceModel::Listing.process_variance_in2(), 0.0);
    assert!((listing_variance(1.0, 0.25) - 0.482).abs() < 1e-15);
}

/// dalt/dR = -direction.z agrees with a central difference of the
/// closed-form tip on a tilted, rolled, turned body, where it is not
/// sin(theta7).
#[test]
fn propagated_derivative_matches_finite_difference_on_tilted_pose() {
    let pose =
        Pose { x_in: 150.0, y_in: -303.125, z_in: -120.0, azimuth_deg: 17.0, elevation_deg: -8.0, roll_deg: 6.0 };
    let frame = BodyFrame::new(&pose);
    for (th7, th8) in [(-26.0, 0.0), (-41.0, 4.0), (-61.0, -5.0), (-15.0, 40.0)] {
        let ray = frame.beam(th7, th8);
        let analytic = altitude_range_derivative(&ray.direction);
        let (r, h) = (200.0, 1e-3);
        let alt = |d9: f64| -tip_closed_form(&pose, th7, th8, d9).z;
        let numeric = (alt(r + h) - alt(r - h)) / (2.0 * h);
        assert!((analytic - numeric).abs() < 1e-8, "theta7 {th7} theta8 {th8}: {analytic} vs {numeric}");
        let level = -th7.to_radians().sin();
        assert!((analytic - level).abs() > 1e-3, "tilted pose differs from sin(theta7)");
    }
}

#[test]
fn unmodelled_names_round_trip_and_default_to_none() {
    for name in UNMODELLED_NAMES {
        let u = UnmodelledVariance::parse(name).unwrap();
        assert_eq!(u.name(), *name);
        assert_eq!(u.to_string().parse::<UnmodelledVariance>(), Ok(u));
        assert_eq!(serde_json::to_string(&u).unwrap(), format!("\"{name}\""));
    }
    assert_eq!(UnmodelledVariance::default(), UnmodelledVariance::None);
    assert!(UnmodelledVariance::parse("wall").unwrap_err().contains("none, walls"));
    for (i, u) in UnmodelledVariance::ALL.iter().enumerate() {
        assert_eq!(u.name(), UNMODELLED_NAMES[i]);
        assert_eq!(UnmodelledVariance::of_terms(u.walls(), u.cells(), u.floor()), *u);
    }
    // Terms in any order name the same value; each at most once, `none` alone.
    assert_eq!(UnmodelledVariance::parse("floor+walls"), Ok(UnmodelledVariance::WallsFloor));
    assert_eq!(UnmodelledVariance::parse("floor+cells+walls"), Ok(UnmodelledVariance::WallsCellsFloor));
    assert!(UnmodelledVariance::parse("walls+walls").unwrap_err().contains("twice"));
    for bad in ["none+walls", "walls+", "+cells", "cells+corners", ""] {
        assert!(UnmodelledVariance::parse(bad).is_err(), "{bad}");
    }
    let u = UnmodelledVariance::CellsFloor;
    assert!((!u.walls(), u.cells(), u.floor()) == (true, true, true));
}

#[test]
fn the_normal_tail_matches_known_values() {
    // 1 - Phi(x) for x = 0, 1, 1.96, 2.5, 4 (tables), and its symmetry.
    for (x, want) in [
        (0.0, 0.5),
        (1.0, 0.158_655_253_9),
        (1.96, 0.024_997_895_15),
        (2.5, 0.006_209_665_326),
        (4.0, 3.167_124_183e-5),
    ] {
        let got = normal_upper_tail(x);
        assert!((got - want).abs() <= 2e-7 * want, "x {x}: {got} vs {want}");
        assert!((normal_upper_tail(-x) - (1.0 - want)).abs() < 2e-7, "x -{x}");
    }
}

#[test]
fn the_wall_term_counts_near_walls_with_a_step_only() {
    // No step: nothing, however close the wall.
    assert_eq!(wall_variance(&[(0.0, 1.0, 0.0), (0.1, 3.0, 0.0)]), 0.0);
    // On the wall: half the squared step; one sigma away: Phi(-1) of it.
    assert!((wall_variance(&[(0.0, 1.0, 4.0)]) - 2.0).abs() < 1e-7);
    assert!((wall_variance(&[(2.0, 2.0, 4.0)]) - 4.0 * 0.158_655_25).abs() < 1e-6);
    // Far away it vanishes; zero sigma counts only on the wall.
    assert!(wall_variance(&[(30.0, 1.0, 100.0)]) < 1e-100);
    assert_eq!(wall_variance(&[(0.5, 0.0, 9.0), (0.0, 0.0, 2.0)]), 1.0);
}

#[test]
fn gate_keeps_inside_and_inflates_to_the_gate_outside() {
    assert_eq!(gate_inflation(1.0, 0.5, 0.5, 2.5), None);
    let r2 = gate_inflation(10.0, 0.5, 0.5, 2.5).unwrap();
    assert!((10.0 / (0.5 + r2).sqrt() - 2.5).abs() < 1e-12);
    assert!(r2 > 0.5);
}
