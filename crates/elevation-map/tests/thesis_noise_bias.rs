//! Where the stationary walker's bias after 40 scans comes from (thesis
//! line 963 blames 1-in range quantization). Thesis terrain, reference
//! pose, thesis pattern, listing filter, 40 scans. Measured with
//! `examples/noise_bias.rs`:
//!
//! | ranging | noise | map bias (mean final error), in | error at beams 61 / 204 / 336, in |
//! |---|---|---|---|
//! | march | listing | +0.367 | +0.447 / +0.574 / +0.398 |
//! | march | gaussian, seeds 1-10 | -0.075 .. +0.100 | mean -0.30 / +0.22 / +0.27 |
//! | march | none | +0.004 | +0.08 / +0.14 / +0.07 |
//! | exact | listing | +0.408 | +0.321 / +0.361 / +0.438 |
//! | exact | gaussian, seeds 1-10 | -0.031 .. +0.106 | mean -0.44 / +0.30 / +0.26 |
//! | exact | none | -0.063 | +0.73 / -0.98 / 0.00 |
//!
//! The listing's `noise()` repeats every 49 calls, so each beam's noise
//! repeats every 7 scans; averaged over 40 scans its range error is -0.39 in
//! (ranges short, tips high). That, not the march, makes the map read high:
//! the bias is the same with exact ranging, and Gaussian noise gives none.

use elevation_map::{run_walker, ElevationMapParams, WalkerConfig, WalkerResult};
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

const SCANS: usize = 40;
const GAUSSIAN_SEEDS: std::ops::RangeInclusive<u64> = 1..=5;

fn walk(truth: &Terrain, ranging: Ranging, kind: NoiseKind, seed: u64) -> WalkerResult {
    let cfg = WalkerConfig {
        scans: SCANS,
        seed,
        ranging,
        noise: RangeNoise::of_kind(kind),
        map: ElevationMapParams::listing(),
        ..Default::default()
    };
    run_walker(&cfg, truth).unwrap()
}

fn tracked_errors(r: &WalkerResult) -> Vec<f64> {
    r.tracked.iter().map(|t| t.final_error_in.unwrap()).collect()
}

/// Listing noise: map bias >= +0.25 in and every tracked cell >= +0.25 in
/// high. Gaussian noise, each of seeds 1-5: |map bias| <= 0.15 in. The
/// listing bias beats the largest Gaussian |bias| by >= 0.15 in, and the
/// tracked cells' mean error by >= 0.2 in over the seed-averaged Gaussian one.
#[test]
fn listing_noise_biases_the_map_high_and_gaussian_noise_does_not() {
    let truth = TerrainSpec::default().build().unwrap();
    let listing = walk(&truth, Ranging::March, NoiseKind::Listing, 1);
    let listing_bias = listing.map_error.mean_in;
    assert!(listing_bias >= 0.25, "listing-noise map bias {listing_bias:.4}");
    let lt = tracked_errors(&listing);
    assert!(lt.iter().all(|&e| e >= 0.25), "listing-noise tracked errors {lt:?}");

    let mut max_gauss = 0.0f64;
    let mut gauss_tracked = 0.0;
    for seed in GAUSSIAN_SEEDS {
        let g = walk(&truth, Ranging::March, NoiseKind::Gaussian, seed);
        assert!(g.map_error.mean_in.abs() <= 0.15, "seed {seed}: gaussian map bias {:.4}", g.map_error.mean_in);
        max_gauss = max_gauss.max(g.map_error.mean_in.abs());
        gauss_tracked += tracked_errors(&g).iter().sum::<f64>() / 3.0;
    }
    gauss_tracked /= GAUSSIAN_SEEDS.count() as f64;
    assert!(listing_bias - max_gauss >= 0.15, "listing {listing_bias:.4} vs gaussian max |bias| {max_gauss:.4}");
    let listing_tracked = lt.iter().sum::<f64>() / 3.0;
    assert!(
        listing_tracked - gauss_tracked >= 0.2,
        "tracked mean error: listing {listing_tracked:.3}, gaussian {gauss_tracked:.3}"
    );
}

/// The cause: averaged over 40 scans, the listing generator's range error is
/// below -0.3 in (measured -0.39), where Gaussian noise averages near 0.
#[test]
fn the_listing_generator_shortens_ranges_on_average_over_40_scans() {
    let truth = TerrainSpec::default().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::Exact);
    let pose = Pose::reference();
    let clean = scanner.ranges(&truth, &pose);
    let mean_error = |kind: NoiseKind| {
        let mut sum = 0.0;
        let mut n = 0;
        for k in 0..SCANS as u64 {
            for (m, c) in scanner.measure(&truth, &pose, &RangeNoise::of_kind(kind), 3, k).iter().zip(&clean) {
                sum += m.unwrap() - c.unwrap();
                n += 1;
            }
        }
        sum / n as f64
    };
    let listing = mean_error(NoiseKind::Listing);
    let gaussian = mean_error(NoiseKind::Gaussian);
    assert!(listing < -0.3, "listing mean range error {listing:.4}");
    assert!(gaussian.abs() < 0.1, "gaussian mean range error {gaussian:.4}");
}

/// March ranging is not the source: noise-free, both rangings give a map
/// bias within 0.1 in; with listing noise, exact ranging is biased as much as
/// the march (>= +0.25 in); with Gaussian noise the seed-averaged bias of
/// march and exact differ by < 0.1 in.
#[test]
fn march_quantization_is_not_the_source_of_the_bias() {
    let truth = TerrainSpec::default().build().unwrap();
    for ranging in [Ranging::March, Ranging::Exact] {
        let clean = walk(&truth, ranging, NoiseKind::None, 1).map_error.mean_in;
        assert!(clean.abs() < 0.1, "{ranging:?} noise-free bias {clean:.4}");
    }
    let exact_listing = walk(&truth, Ranging::Exact, NoiseKind::Listing, 1).map_error.mean_in;
    assert!(exact_listing >= 0.25, "exact ranging, listing noise: bias {exact_listing:.4}");
    let avg = |ranging| {
        GAUSSIAN_SEEDS.map(|s| walk(&truth, ranging, NoiseKind::Gaussian, s).map_error.mean_in).sum::<f64>()
            / GAUSSIAN_SEEDS.count() as f64
    };
    let (m, e) = (avg(Ranging::March), avg(Ranging::Exact));
    assert!((m - e).abs() < 0.1, "gaussian bias: march {m:.4}, exact {e:.4}");
}
