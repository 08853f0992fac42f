//! Real time while walking: correcting one full ERIM frame (128 x 128 =
//! 16,384 beams, Gaussian range noise) with the default walking estimator
//! ([`navigation::DEFAULT_ESTIMATOR`]) on a 256 x 256 fBm, on both
//! criteria. What is timed is what a walk spends per frame besides
//! measuring it ([`navigation::correct_frame`]): building the criterion
//! from the measured frame and the tracker's search (from a fresh tracker
//! at the INS position, 4 in and -3 in off, sigma 12 in). The measured
//! frame is simulated once, outside the timing.
//!
//! Bench names: `walk/erim-frame/<estimator>/<criterion>`. The issue's
//! target is 10 ms on one core (the 2 Hz scanner kept 50 times over).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig};
use navigation::{correct_frame, FrameMatch, DEFAULT_ESTIMATOR};
use std::hint::black_box;
use std::time::Duration;
use terrain_sim::generators::FbmTerrain;
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner};

fn erim_frame(c: &mut Criterion) {
    let terrain = FbmTerrain { rows: 256, cols: 256, ..Default::default() }.generate().expect("a valid fBm");
    // The first frame of experiments/walk/walk-erim-cost.toml's line, heading 20 degrees.
    let pose = Pose { azimuth_deg: 20.0, ..Pose::level(300.0, -700.0, -120.0) };
    let scan = Scanner::new(ScanPattern::erim(), Ranging::March).prepare(&pose);
    let mut measured = scan.ranges(&terrain, pose.position());
    RangeNoise::of_kind(NoiseKind::Gaussian).apply(&mut measured, 1, 0);
    let ins = [pose.x_in + 4.0, pose.y_in - 3.0];
    let estimator = EstimatorConfig::parse(DEFAULT_ESTIMATOR).expect("registered").build().expect("its defaults");
    let mut group = c.benchmark_group("walk");
    for kind in [CriterionKind::Height, CriterionKind::Range] {
        let frame = FrameMatch {
            map: &terrain,
            scan: &scan,
            measured: &measured,
            z_in: pose.z_in,
            criterion: kind,
            dropouts: DropoutPolicy::MeanScaled,
            motion_in: [0.0, 0.0],
            seed: 7,
        };
        let id = BenchmarkId::new(format!("erim-frame/{DEFAULT_ESTIMATOR}"), kind.name());
        group.bench_function(id, |b| {
            b.iter(|| {
                let mut tracker = estimator.tracker(ins, 12.0);
                let (result, evaluations) = correct_frame(tracker.as_mut(), black_box(&frame));
                (result.expect("the frame is over the map"), evaluations)
            })
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .without_plots()
}

criterion_group! { name = benches; config = config(); targets = erim_frame }
criterion_main!(benches);
