//! One `height` evaluation of the thesis pattern at the reference pose, and
//! one trial (build the criterion + estimate) of every registered estimator
//! with both criteria at the reference pose, sigma 12, INS offset (10, -8).
//! Evaluation counts per trial: `cargo run --release -p estimators --example bench_table`.
//!
//! `erim`: one full ERIM frame (16,384 beams) at the reference pose of the
//! thesis terrain, noisy (the listing's Gaussian noise, seed 1): one
//! evaluation of each criterion (`height`; `range` with `march` and `exact`
//! ranging) at the INS position, and one correction by `thesis-grid` and by
//! `coarse-to-fine` (building the criterion from the measured frame plus the
//! search; the simulation of the frame is outside the timing); the
//! `-parallel` ids are the same evaluation and `thesis-grid` correction with
//! the criterion summed over blocks of beams on rayon's threads
//! (`CriterionKind::build_in_parallel`; all cores, 2 here).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use estimators::{registry, CriterionKind, DropoutPolicy, HeightCriterion, RangeCriterion, SearchInput};
use std::hint::black_box;
use std::time::Duration;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

fn evaluations(c: &mut Criterion) {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    let xy = [pose.x_in + 10.0, pose.y_in - 8.0];
    let height = HeightCriterion::new(&map, &scan, &measured, pose.z_in);
    let range = RangeCriterion::new(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
    let mut group = c.benchmark_group("evaluation");
    group.bench_function("height", |b| b.iter(|| estimators::Criterion::value(&height, black_box(xy))));
    group.bench_function("range", |b| b.iter(|| estimators::Criterion::value(&range, black_box(xy))));
    group.finish();
}

fn trials(c: &mut Criterion) {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    let start = [pose.x_in + 10.0, pose.y_in - 8.0];
    let mut group = c.benchmark_group("trial");
    for entry in registry() {
        let estimator = (entry.default)().build().unwrap();
        for kind in [CriterionKind::Range, CriterionKind::Height] {
            group.bench_function(BenchmarkId::new(entry.name, kind.name()), |b| {
                b.iter(|| {
                    let criterion = kind.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
                    let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 7 };
                    estimator.estimate(black_box(&input)).unwrap()
                })
            });
        }
    }
    group.finish();
}

fn erim(c: &mut Criterion) {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let start = [pose.x_in + 10.0, pose.y_in - 8.0];
    let grid = registry().iter().find(|e| e.name == "thesis-grid").expect("thesis-grid is registered");
    let grid = (grid.default)().build().unwrap();
    let coarse = registry().iter().find(|e| e.name == "coarse-to-fine").expect("coarse-to-fine is registered");
    let coarse = (coarse.default)().build().unwrap();
    let mut group = c.benchmark_group("erim");
    for (ranging, kind) in [
        (Ranging::March, CriterionKind::Height),
        (Ranging::March, CriterionKind::Range),
        (Ranging::Exact, CriterionKind::Range),
    ] {
        let scanner = Scanner::new(ScanPattern::erim(), ranging);
        let scan = scanner.prepare(&pose);
        let measured = scanner.measure(&map, &pose, &RangeNoise::default(), 1, 0);
        let label = format!("{}-{}", kind.name(), ranging.name());
        let criterion = kind.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        group.bench_function(BenchmarkId::new("evaluation", &label), |b| b.iter(|| criterion.value(black_box(start))));
        group.bench_function(BenchmarkId::new("thesis-grid", &label), |b| {
            b.iter(|| {
                let criterion = kind.build(&map, &scan, black_box(&measured), pose.z_in, DropoutPolicy::MeanScaled);
                let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 7 };
                grid.estimate(&input).unwrap()
            })
        });
        let parallel = kind.build_in_parallel(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        group.bench_function(BenchmarkId::new("evaluation-parallel", &label), |b| {
            b.iter(|| parallel.value(black_box(start)))
        });
        group.bench_function(BenchmarkId::new("thesis-grid-parallel", &label), |b| {
            b.iter(|| {
                let criterion =
                    kind.build_in_parallel(&map, &scan, black_box(&measured), pose.z_in, DropoutPolicy::MeanScaled);
                let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 7 };
                grid.estimate(&input).unwrap()
            })
        });
        group.bench_function(BenchmarkId::new("coarse-to-fine", &label), |b| {
            b.iter(|| {
                let criterion = kind.build(&map, &scan, black_box(&measured), pose.z_in, DropoutPolicy::MeanScaled);
                let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 7 };
                coarse.estimate(&input).unwrap()
            })
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1))
        .without_plots()
}

criterion_group! { name = benches; config = config(); targets = evaluations, trials, erim }
criterion_main!(benches);
