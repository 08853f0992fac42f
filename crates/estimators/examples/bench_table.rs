//! Evaluations, error and time of one trial of every registered estimator
//! with both criteria at the reference pose (thesis terrain and pattern,
//! march ranging, no noise), sigma 12, INS offset (10, -8): the
//! evaluation counts that go with `cargo bench -p estimators`.
//!
//! `cargo run --release -p estimators --example bench_table`

use estimators::{registry, CriterionKind, DropoutPolicy, SearchInput};
use std::time::Instant;
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

fn main() {
    let map = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    let truth = [pose.x_in, pose.y_in];
    let start = [truth[0] + 10.0, truth[1] - 8.0];
    println!("| estimator | criterion | evaluations | iterations | status | error x, y (in) | median time |");
    println!("|---|---|---:|---:|---|---|---:|");
    for entry in registry() {
        let estimator = (entry.default)().build().unwrap();
        for kind in [CriterionKind::Range, CriterionKind::Height] {
            let mut times = Vec::new();
            let mut last = None;
            for _ in 0..7 {
                let t = Instant::now();
                let criterion = kind.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
                let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 7 };
                let e = estimator.estimate(&input).unwrap();
                times.push(t.elapsed().as_secs_f64());
                last = Some(e);
            }
            times.sort_by(f64::total_cmp);
            let e = last.unwrap();
            let (ex, ey) = (e.position[0] - truth[0], e.position[1] - truth[1]);
            println!(
                "| {} | {} | {} | {} | {} | {ex:+.3}, {ey:+.3} | {:.3} ms |",
                entry.name,
                kind.name(),
                e.evaluations,
                e.iterations,
                e.status.name(),
                times[times.len() / 2] * 1e3
            );
        }
    }
}
