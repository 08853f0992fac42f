//! Same seed, same map, bit for bit; and the types can cross threads.

use elevation_map::{run_walker, ElevationMap, ElevationMapParams, WalkerConfig, WalkerResult};
use terrain_sim::{NoiseKind, RangeNoise, Ranging, TerrainSpec};

/// Every cell's `(altitude bits, variance bits, count, rejected, inflated)`.
fn fingerprint(map: &ElevationMap) -> Vec<(u64, u64, u32, u32, u32)> {
    (0..map.rows())
        .flat_map(|r| (0..map.cols()).map(move |c| (r, c)))
        .map(|(r, c)| {
            let cell = map.cell(r, c).unwrap();
            (cell.altitude_in.to_bits(), cell.variance_in2.to_bits(), cell.count, cell.rejected, cell.inflated)
        })
        .collect()
}

#[test]
fn same_seed_runs_are_bitwise_identical() {
    let truth = TerrainSpec::default().build().unwrap();
    for (ranging, kind, map) in [
        (Ranging::March, NoiseKind::Gaussian, ElevationMapParams::default()),
        (Ranging::Exact, NoiseKind::Gaussian, ElevationMapParams::text()),
        (Ranging::March, NoiseKind::Listing, ElevationMapParams::listing()),
    ] {
        let cfg = WalkerConfig {
            scans: 12,
            seed: 42,
            ranging,
            noise: RangeNoise::of_kind(kind),
            map,
            ins_offset_in: [1.5, -2.0],
            ..Default::default()
        };
        let a = run_walker(&cfg, &truth).unwrap();
        let b = run_walker(&cfg, &truth).unwrap();
        assert_eq!(fingerprint(&a.map), fingerprint(&b.map), "{ranging:?} {kind:?}");
        assert_eq!(a.samples, b.samples);
        let (mut ca, mut cb) = (Vec::new(), Vec::new());
        a.map.write_csv(&mut ca).unwrap();
        b.map.write_csv(&mut cb).unwrap();
        assert_eq!(ca, cb);
        if kind == NoiseKind::Gaussian {
            let other = run_walker(&WalkerConfig { seed: 43, ..cfg.clone() }, &truth).unwrap();
            assert_ne!(fingerprint(&a.map), fingerprint(&other.map), "the seed reaches the noise");
        }
    }
}

#[test]
fn map_and_walker_types_are_send_sync_clone() {
    fn check<T: Send + Sync + Clone>() {}
    check::<ElevationMap>();
    check::<ElevationMapParams>();
    check::<WalkerConfig>();
    check::<WalkerResult>();
}
