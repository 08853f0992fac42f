//! Where the stationary walker's bias after 40 scans comes from: the
//! listing's noise generator versus seeded Gaussian noise, and the listing's
//! 1-in march versus exact ranging (thesis terrain, reference pose, thesis
//! pattern, listing filter).
//!
//! `cargo run --release -p elevation-map --example noise_bias [SCANS] [SEEDS]`

use elevation_map::{run_walker, ElevationMapParams, WalkerConfig};
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

fn main() {
    let mut args = std::env::args().skip(1);
    let scans: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(40);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let truth = TerrainSpec::default().build().expect("thesis terrain");

    println!("{scans} scans, listing filter; bias = mean(final - truth) over observed cells; tracked = final error at beams 61/204/336");
    println!(
        "{:8} {:9} {:>4} {:>5} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "ranging", "noise", "seed", "cells", "bias", "rms", "raw_mean", "b61", "b204", "b336"
    );
    for ranging in [Ranging::March, Ranging::Exact] {
        for kind in [NoiseKind::Listing, NoiseKind::Gaussian, NoiseKind::None] {
            let n_seeds = if kind == NoiseKind::Gaussian { seeds } else { 1 };
            let mut biases = Vec::new();
            for seed in 1..=n_seeds {
                let cfg = WalkerConfig {
                    scans,
                    seed,
                    ranging,
                    noise: RangeNoise::of_kind(kind),
                    map: ElevationMapParams::listing(),
                    ..Default::default()
                };
                let r = run_walker(&cfg, &truth).expect("walker run");
                let t: Vec<f64> = r.tracked.iter().map(|t| t.final_error_in.unwrap_or(f64::NAN)).collect();
                biases.push((r.map_error.mean_in, t.clone()));
                println!(
                    "{:8} {:9} {:4} {:5} {:8.4} {:8.4} {:8.4} {:8.3} {:8.3} {:8.3}",
                    ranging.name(),
                    kind.name(),
                    seed,
                    r.map_error.count,
                    r.map_error.mean_in,
                    r.map_error.rms_in,
                    r.raw_scatter.mean_in,
                    t[0],
                    t[1],
                    t[2]
                );
            }
            if n_seeds > 1 {
                let max_bias = biases.iter().map(|b| b.0.abs()).fold(0.0, f64::max);
                let mean_tracked: Vec<f64> =
                    (0..3).map(|j| biases.iter().map(|b| b.1[j]).sum::<f64>() / n_seeds as f64).collect();
                println!(
                    "  -> max |bias| {max_bias:.4}; tracked error averaged over seeds {:.3} {:.3} {:.3}",
                    mean_tracked[0], mean_tracked[1], mean_tracked[2]
                );
            }
        }
    }

    // The listing's noise over the frames: each beam's value repeats every 7 scans.
    let pose = Pose::reference();
    let march = Scanner::new(ScanPattern::thesis(), Ranging::March);
    let clean = march.ranges(&truth, &pose);
    let mut sum = 0.0;
    let mut n = 0usize;
    for k in 0..scans as u64 {
        let noisy = march.measure(&truth, &pose, &RangeNoise::of_kind(NoiseKind::Listing), 0, k);
        for (a, b) in noisy.iter().zip(&clean) {
            if let (Some(a), Some(b)) = (a, b) {
                sum += a - b;
                n += 1;
            }
        }
    }
    println!(
        "listing noise: mean range error over {scans} scans x 385 beams = {:.4} in (negative = short = altitude high)",
        sum / n as f64
    );

    // March minus exact range, noise-free.
    let exact = Scanner::new(ScanPattern::thesis(), Ranging::Exact).ranges(&truth, &pose);
    let d: Vec<f64> = clean.iter().zip(&exact).filter_map(|(m, e)| Some(m.as_ref()? - e.as_ref()?)).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let (lo, hi) = d.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    println!("march - exact range (noise-free, {} beams): mean {mean:.4} in, min {lo:.4}, max {hi:.4}", d.len());
}
