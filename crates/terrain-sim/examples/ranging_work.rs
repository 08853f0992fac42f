//! The ranging cost model: cells crossed and looked up per beam for each pattern and
//! ranging method at the reference pose on the thesis terrain, and the
//! time per look-up (median of 101 timed frames on this machine).
//!
//! `cargo run --release -p terrain-sim --example ranging_work`

use std::time::Instant;
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

fn main() {
    let terrain = TerrainSpec::default().build().expect("the thesis terrain builds");
    let pose = Pose::reference();
    println!("| pattern | ranging | beams | returns | cells crossed per beam | of them looked up | frame (median) | ns per beam | ns per cell crossed |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for pattern in [ScanPattern::thesis(), ScanPattern::erim()] {
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let scan = Scanner::new(pattern.clone(), ranging).prepare(&pose);
            let mut out = vec![None; scan.len()];
            let work = scan.ranges_counting(&terrain, pose.position(), &mut out);
            let mut times: Vec<f64> = (0..101)
                .map(|_| {
                    let t = Instant::now();
                    scan.ranges_into(&terrain, std::hint::black_box(pose.position()), &mut out);
                    t.elapsed().as_secs_f64()
                })
                .collect();
            times.sort_by(f64::total_cmp);
            let median = times[times.len() / 2];
            println!(
                "| {} | {} | {} | {} | {:.1} | {:.1} | {:.1} us | {:.1} | {:.2} |",
                pattern.name(),
                ranging.name(),
                work.beams,
                work.returns,
                work.crossed_per_beam(),
                work.steps_per_beam(),
                median * 1e6,
                median * 1e9 / work.beams as f64,
                median * 1e9 / (work.cell_steps + work.skipped_boundaries) as f64
            );
        }
    }
}
