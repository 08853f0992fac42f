//! The thesis's stationary walker (Chapter V B.1, Figures 10-15): thesis
//! terrain and pattern, listing march, reference pose, listing filter, 8 and
//! 40 scans with the listing's noise generator and with Gaussian noise.
//!
//! `cargo run --release -p elevation-map --example thesis_stationary [SEED]`

use elevation_map::{run_walker, ElevationMapParams, WalkerConfig};
use terrain_sim::{NoiseKind, RangeNoise, TerrainSpec};

fn main() {
    let seed: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let truth = TerrainSpec::default().build().expect("thesis terrain");
    println!("noise     scans  cell     theta7  row col   true     final    error   raw_std | map: cells   bias     rms      max  | raw scatter: mean std");
    for kind in [NoiseKind::Listing, NoiseKind::Gaussian] {
        for scans in [8, 40] {
            let cfg = WalkerConfig {
                scans,
                seed,
                noise: RangeNoise::of_kind(kind),
                map: ElevationMapParams::listing(),
                ..Default::default()
            };
            let r = run_walker(&cfg, &truth).expect("walker run");
            for t in &r.tracked {
                println!(
                    "{:9} {:5}  {:8} {:6} {:4} {:3} {:8.3} {:8.3} {:8.3} {:8.3} | {:5} {:8.4} {:8.4} {:8.3} | {:.3} {:.3}",
                    kind.name(),
                    scans,
                    t.cell,
                    t.elevation_deg.unwrap_or(f64::NAN),
                    t.row,
                    t.col,
                    t.true_altitude_in,
                    t.final_altitude_in.unwrap_or(f64::NAN),
                    t.final_error_in.unwrap_or(f64::NAN),
                    t.raw.std_in,
                    r.map_error.count,
                    r.map_error.mean_in,
                    r.map_error.rms_in,
                    r.map_error.max_abs_in,
                    r.raw_scatter.mean_in,
                    r.raw_scatter.std_in,
                );
            }
        }
    }
}
