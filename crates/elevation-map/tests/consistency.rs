//! The map's consistency statistics and the `walls` variance term.
//!
//! - A filter fed exactly its modelled noise has NEES near 1, about 4.6% of
//!   its cells beyond |z| = 2, and a 2.5-sigma gate rejects about 1.2% of
//!   the measurements it judges (`2 (1 - Phi(2.5))`).
//! - The `walls` term adds variance only where a tip can land across a wall
//!   with an altitude step: nothing on flat ground, nothing in cells away
//!   from the step, more the closer the tip is to the step's wall.

use elevation_map::stats::GAUSSIAN_OVER_TWO;
use elevation_map::{nees_band_95, ElevationMap, ElevationMapParams, FusionBeams, UnmodelledVariance};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn grid(rows: usize, cols: usize, alt: impl Fn(usize, usize) -> f64) -> Terrain {
    let alt_in = (0..rows * cols).map(|i| alt(i / cols, i % cols)).collect();
    Terrain::from_rows(rows, cols, 6.0, 0.0, 0.0, alt_in)
}

/// Every cell gets `per_cell` measurements `truth + N(0, R)` with R drawn in
/// [0.2, 2] in^2 per measurement: the filter's model is exactly right.
fn fed_its_model(params: ElevationMapParams, seed: u64, per_cell: usize) -> (Terrain, ElevationMap, usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let truth = grid(40, 40, |r, c| ((r * 7 + c * 13) % 23) as f64 - 11.0);
    let mut map = params.build(&truth).unwrap();
    let (mut offered, mut rejected) = (0, 0);
    for r in 0..40 {
        for c in 0..40 {
            let h = truth.cell_altitude(r, c).unwrap();
            for _ in 0..per_cell {
                let var = 0.2 + 1.8 * rng.random::<f64>();
                let outcome = map.update_cell(r, c, h + var.sqrt() * normal(&mut rng), var).unwrap();
                offered += 1;
                rejected += usize::from(!outcome.applied());
            }
        }
    }
    (truth, map, offered, rejected)
}

#[test]
fn a_filter_fed_its_modelled_noise_is_consistent() {
    // Flat prior, no gate: each cell's error is exactly N(0, P).
    let params = ElevationMapParams::new().prior_variance_in2(Some(f64::INFINITY)).gate_sigma(None);
    // The new terms are off by default: this is the filter every term leaves alone.
    assert_eq!(params.check().unwrap().unmodelled(), UnmodelledVariance::None);
    for seed in [1, 2, 3] {
        let (truth, map, _, _) = fed_its_model(params, seed, 5);
        let c = map.consistency_against(&truth);
        assert_eq!(c.count, 1600);
        // sd of the mean of 1600 chi-square(1) is sqrt(2/1600) = 0.035: 5 sd either side.
        assert!((c.nees - 1.0).abs() < 0.18, "seed {seed}: NEES {}", c.nees);
        let (lo, hi) = nees_band_95(c.count);
        assert!(lo < 1.0 && hi > 1.0 && hi - lo < 0.16, "band [{lo}, {hi}]");
        // sd of the |z| > 2 share is sqrt(0.0455 x 0.9545 / 1600) = 0.0052: 4 sd.
        assert!((c.over_two_fraction - GAUSSIAN_OVER_TWO).abs() < 0.021, "seed {seed}: {}", c.over_two_fraction);
        for (r, col, e, z) in map.normalised_errors_against(&truth) {
            assert_eq!(z, e / map.variance(r, col).unwrap().sqrt());
        }
    }
}

#[test]
fn an_overconfident_filter_shows_it() {
    // The same data told R/4: P is four times too small, NEES about 4.
    let params = ElevationMapParams::new().prior_variance_in2(Some(f64::INFINITY)).gate_sigma(None);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let truth = grid(30, 30, |r, c| (r + c) as f64);
    let mut map = params.build(&truth).unwrap();
    for r in 0..30 {
        for c in 0..30 {
            for _ in 0..4 {
                let z = truth.cell_altitude(r, c).unwrap() + normal(&mut rng);
                map.update_cell(r, c, z, 0.25).unwrap();
            }
        }
    }
    let c = map.consistency_against(&truth);
    assert!((c.nees - 4.0).abs() < 0.8, "NEES {}", c.nees);
    assert!(c.nees > nees_band_95(c.count).1);
    assert!(c.over_two_fraction > 0.25, "{}", c.over_two_fraction);
}

#[test]
fn a_consistent_filter_is_gated_at_the_gaussian_rate() {
    // Judged measurements: 3 of 5 per cell (the gate engages after 2). Their
    // innovations are N(0, P + R), so 2.5 sigma rejects 2 (1 - Phi(2.5)) = 1.24%.
    let params = ElevationMapParams::new().prior_variance_in2(Some(f64::INFINITY)).gate_sigma(Some(2.5));
    let (_, _, offered, rejected) = fed_its_model(params, 4, 5);
    let judged = offered * 3 / 5;
    let rate = rejected as f64 / judged as f64;
    // sd of the rate over 4800 judged is 0.0016: 4 sd.
    assert!((rate - 0.0124).abs() < 0.0065, "rejected {rejected} of {judged}: {rate}");
}

/// Beams of the thesis pattern at the reference pose over `truth`, fused
/// with and without the wall term; the two maps see the same ranges and
/// are given the truth as their slope terrain. Returns (R none, R walls) per fused beam.
fn variances_with_and_without_walls(truth: &Terrain, scans: u64) -> Vec<(f64, f64)> {
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    let pose = Pose::reference();
    let beams = FusionBeams::new(&scanner, &pose);
    let mut none = ElevationMapParams::listing().build(truth).unwrap().with_slope_terrain(truth.clone());
    let mut walls = ElevationMapParams::listing()
        .unmodelled(UnmodelledVariance::Walls)
        .build(truth)
        .unwrap()
        .with_slope_terrain(truth.clone());
    let mut out = Vec::new();
    for k in 0..scans {
        let ranges = scanner.measure(truth, &pose, &RangeNoise::of_kind(NoiseKind::Gaussian), 3, k);
        let mut a = Vec::new();
        none.update_with(&beams, &pose, &ranges, |f| a.push(f.variance_in2)).unwrap();
        let mut b = Vec::new();
        walls.update_with(&beams, &pose, &ranges, |f| b.push(f.variance_in2)).unwrap();
        out.extend(a.into_iter().zip(b).filter_map(|(x, y)| x.zip(y)));
    }
    out
}

#[test]
fn on_flat_ground_the_wall_term_adds_nothing() {
    let thesis = TerrainSpec::default().build().unwrap();
    let flat = Terrain::from_rows(
        thesis.rows(),
        thesis.cols(),
        thesis.cell_in(),
        thesis.x0_in(),
        thesis.y0_in(),
        vec![-20.0; thesis.rows() * thesis.cols()],
    );
    let pairs = variances_with_and_without_walls(&flat, 3);
    assert!(pairs.len() > 300);
    for (none, walls) in &pairs {
        assert_eq!(none, walls, "flat ground: the same R");
    }
    // On the thesis terrain the same beams gain variance, never lose it.
    let pairs = variances_with_and_without_walls(&thesis, 3);
    assert!(pairs.iter().all(|(n, w)| w >= n));
    let gained = pairs.iter().filter(|(n, w)| w > n).count();
    assert!(
        gained * 2 > pairs.len(),
        "most tips on the blocky thesis terrain are near some step: {gained} of {}",
        pairs.len()
    );
}

#[test]
fn the_wall_term_is_where_the_step_is_and_grows_toward_its_wall() {
    // Altitude 0 west of column 10, 12 in east of it: one step, at x = 60.
    let truth = grid(20, 20, |_, c| if c < 10 { 0.0 } else { 12.0 });
    let down = Vector3::new(0.5, 0.0, 0.866);
    let range_variance = 4.0;
    let with_stored = ElevationMapParams::listing()
        .unmodelled(UnmodelledVariance::Walls)
        .build(&truth)
        .unwrap()
        .with_slope_terrain(truth.clone());
    // The same from the map's own estimates, every cell observed at its truth.
    let mut own = ElevationMapParams::listing().unmodelled(UnmodelledVariance::Walls).build(&truth).unwrap();
    for r in 0..20 {
        for c in 0..20 {
            own.update_cell(r, c, truth.cell_altitude(r, c).unwrap(), 1e-9).unwrap();
        }
    }
    for map in [&with_stored, &own] {
        // Row 5 spans y in (-36, -30]; column 9 spans x in [54, 60).
        let at =
            |x: f64| map.wall_variance(5, (x / 6.0) as usize, &Vector3::new(x, -33.0, 10.0), &down, range_variance);
        let near = at(59.5);
        let mid = at(57.0);
        assert!(near > mid && mid > 0.0, "{near} > {mid} > 0");
        // Half a sigma from the wall: sigma^2 = 1 + 4 x 0.25 = 2.
        let p = elevation_map::variance::normal_upper_tail(0.5 / 2f64.sqrt());
        assert!((near - p * 144.0).abs() < 1e-6, "{near} vs {}", p * 144.0);
        // The step's other side sees it too; cells away from it see nothing.
        assert!(at(60.5) > 0.0);
        assert!(at(40.0) < 1e-20 && at(90.0) < 1e-20, "{} {}", at(40.0), at(90.0));
        // North-south walls have no step.
        assert_eq!(map.wall_variance(5, 3, &Vector3::new(21.0, -30.01, 0.0), &down, range_variance), 0.0);
    }
    // The model's own R is unchanged away from any step.
    let none = ElevationMapParams::listing().build(&truth).unwrap();
    assert_eq!(none.params().unmodelled(), UnmodelledVariance::None);
}
