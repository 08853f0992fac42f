//! A cell's Kalman recursion is inverse-variance weighting: after n
//! measurements z_i of variances R_i the estimate is
//! `sum(z_i / R_i) / sum(1 / R_i)` and its variance `1 / sum(1 / R_i)`.

use elevation_map::{ElevationMapParams, UpdateOutcome, VarianceModel};
use terrain_sim::TerrainSpec;

/// Measurements of deliberately unequal variances (0.05 to 40 in^2).
fn measurements() -> Vec<(f64, f64)> {
    (0..25)
        .map(|i| {
            let i = i as f64;
            (12.0 + 3.0 * (1.7 * i).sin() - 0.4 * i, 0.05 + 40.0 * (0.5 + 0.5 * (0.9 * i).cos()).powi(3))
        })
        .collect()
}

/// `(weighted mean, 1 / sum(1/R))` over `(z, R)` terms.
fn inverse_variance(terms: &[(f64, f64)]) -> (f64, f64) {
    let w: f64 = terms.iter().map(|(_, r)| 1.0 / r).sum();
    let wz: f64 = terms.iter().map(|(z, r)| z / r).sum();
    (wz / w, 1.0 / w)
}

fn assert_close(got: f64, want: f64, what: &str) {
    let tol = 1e-12 * want.abs().max(1.0);
    assert!((got - want).abs() <= tol, "{what}: got {got}, want {want} (diff {:e})", got - want);
}

/// With an infinite prior (`P0 = inf`, a flat prior) the prior carries no
/// weight: the map's cell equals the weighted mean of the measurements alone.
#[test]
fn cell_ends_at_the_inverse_variance_weighted_mean_with_a_flat_prior() {
    let terrain = TerrainSpec::default().build().unwrap();
    for model in [VarianceModel::Listing, VarianceModel::Propagated] {
        let params =
            ElevationMapParams::new().variance_model(model).gate_sigma(None).prior_variance_in2(Some(f64::INFINITY));
        let mut map = params.build(&terrain).unwrap();
        let zs = measurements();
        for (k, &(z, r)) in zs.iter().enumerate() {
            let outcome = map.update_cell(50, 60, z, r).unwrap();
            assert_eq!(outcome, if k == 0 { UpdateOutcome::Initialised } else { UpdateOutcome::Updated });
            let (mean, var) = inverse_variance(&zs[..=k]);
            assert_close(map.altitude(50, 60).unwrap(), mean, &format!("{model:?} mean after {}", k + 1));
            assert_close(map.variance(50, 60).unwrap(), var, &format!("{model:?} variance after {}", k + 1));
        }
        assert_eq!(map.count(50, 60), zs.len() as u32);
    }
}

/// With the listing's finite prior (mean 0, `P0 = 144000`), the prior is one
/// more term of the weighted mean.
#[test]
fn the_finite_prior_is_one_more_term_of_the_weighted_mean() {
    let terrain = TerrainSpec::default().build().unwrap();
    let mut map = ElevationMapParams::listing().build(&terrain).unwrap();
    let mut terms = vec![(0.0, 144_000.0)];
    for (z, r) in measurements() {
        map.update_cell(3, 4, z, r).unwrap();
        terms.push((z, r));
        let (mean, var) = inverse_variance(&terms);
        assert_close(map.altitude(3, 4).unwrap(), mean, "mean");
        assert_close(map.variance(3, 4).unwrap(), var, "variance");
    }
    // The prior's weight is visible: dropping it moves the estimate.
    let (without_prior, _) = inverse_variance(&terms[1..]);
    assert!((map.altitude(3, 4).unwrap() - without_prior).abs() > 1e-9);
}

/// The text model adds 0.232 in^2 to `P` before every update, so it is not
/// the plain weighted mean: old measurements are forgotten.
#[test]
fn the_text_model_adds_process_noise_before_each_update() {
    let terrain = TerrainSpec::default().build().unwrap();
    let mut map = ElevationMapParams::text().build(&terrain).unwrap();
    let (mut zhat, mut p) = (0.0, 14_400.0);
    for (z, r) in measurements() {
        map.update_cell(7, 7, z, r).unwrap();
        let pm = p + 0.232;
        zhat += pm / (pm + r) * (z - zhat);
        p = r * pm / (r + pm);
        assert_close(map.altitude(7, 7).unwrap(), zhat, "text mean");
        assert_close(map.variance(7, 7).unwrap(), p, "text variance");
    }
    let (_, plain) = inverse_variance(&measurements());
    assert!(map.variance(7, 7).unwrap() > plain * 1.05, "process noise keeps P above the plain 1/sum(1/R)");
}
