//! Ranging one frame, for each ranging method and pattern, on one core.
//! `cargo bench -p terrain-sim`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

fn ranging(c: &mut Criterion) {
    let terrain = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let mut group = c.benchmark_group("frame");
    group.measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    for pattern in [ScanPattern::thesis(), ScanPattern::erim()] {
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let scanner = Scanner::new(pattern.clone(), ranging);
            let prepared = scanner.prepare(&pose);
            let mut out = vec![None; prepared.len()];
            group.bench_with_input(BenchmarkId::new(ranging.name(), pattern.name()), &prepared, |b, p| {
                b.iter(|| p.ranges_into(black_box(&terrain), black_box(pose.position()), &mut out))
            });
        }
    }
    group.finish();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    c.bench_function("noise/gaussian/thesis", |b| {
        let clean = scanner.ranges(&terrain, &pose);
        b.iter(|| {
            let mut r = clean.clone();
            RangeNoise::default().apply(&mut r, 1, black_box(3));
            r
        })
    });
}

criterion_group!(benches, ranging);
criterion_main!(benches);
