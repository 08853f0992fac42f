//! Fusing one frame into a map, on one core: one ERIM frame (128 x 128 =
//! 16,384 beams, exact ranging) and one thesis-pattern frame (385 beams,
//! listing march), from the reference pose over the thesis terrain, for each
//! variance model. Target: an ERIM frame in under 1 ms.
//!
//! `cargo bench -p elevation-map`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use elevation_map::{ElevationMapParams, FusionBeams};
use std::hint::black_box;
use std::time::Duration;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

fn fusion(c: &mut Criterion) {
    let truth = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let mut group = c.benchmark_group("fuse_frame");
    group.sample_size(20).measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    for (pattern, ranging) in [(ScanPattern::erim(), Ranging::Exact), (ScanPattern::thesis(), Ranging::March)] {
        let scanner = Scanner::new(pattern, ranging);
        let beams = FusionBeams::new(&scanner, &pose);
        let ranges = scanner.measure(&truth, &pose, &RangeNoise::default(), 1, 0);
        let hits = ranges.iter().flatten().count();
        // A map that has already seen a few frames, so that updates (and the
        // gate) run, not only first measurements.
        for (name, params) in [
            ("listing", ElevationMapParams::listing()),
            ("text", ElevationMapParams::text()),
            ("propagated", ElevationMapParams::default()),
        ] {
            let mut warm = params.build(&truth).unwrap();
            for k in 1..4 {
                warm.update(&beams, &pose, &scanner.measure(&truth, &pose, &RangeNoise::default(), 1, k)).unwrap();
            }
            let id = BenchmarkId::new(name, format!("{}-{}beams-{}hits", scanner.pattern.name(), beams.len(), hits));
            group.bench_with_input(id, &ranges, |b, ranges| {
                let mut map = warm.clone();
                b.iter(|| map.update(&beams, black_box(&pose), black_box(ranges)).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, fusion);
criterion_main!(benches);
