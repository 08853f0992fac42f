//! The thesis reference pose (SPEC section 11) with the thesis terrain and pattern.

use terrain_sim::ranging::march;
use terrain_sim::{Pose, Ranging, Ray, ScanPattern, Scanner, TerrainSpec};

fn ranges(ranging: Ranging) -> Vec<f64> {
    let t = TerrainSpec::default().build().unwrap();
    Scanner::new(ScanPattern::thesis(), ranging)
        .ranges(&t, &Pose::reference())
        .into_iter()
        .map(|r| r.expect("all 385 beams hit"))
        .collect()
}

#[test]
fn listing_march_ranges_are_integers_minus_half_from_127_5_to_375_5() {
    let m = ranges(Ranging::March);
    assert_eq!(m.len(), 385);
    assert!(m.iter().all(|r| (r + 0.5).fract() == 0.0));
    assert_eq!(m.iter().cloned().fold(f64::INFINITY, f64::min), 127.5);
    assert_eq!(m.iter().cloned().fold(0.0, f64::max), 375.5);
}

/// March against exact at the reference pose. The march reports the first
/// integer length whose tip is at or below the cell under it, minus 0.5, so
/// where the exact hit lies on a cell top the two agree within 0.5 in. Where
/// the beam clips the upper corner of a cell wall, the exact caster hits the
/// wall but the 1-in steps can jump over the corner (the tip is above the cell
/// at one step and already in the next, lower cell at the next), and the
/// march returns a longer range. With a cold start for every beam this happens
/// at 10 beams; the listing's row warm start (back up while at or below the
/// terrain, then forward) can also land its back-up inside a different cell
/// and skip a corner the cold march would find, adding 3 more (123, 145, 288).
/// Every disagreement is the march being long, never short.
#[test]
fn march_is_within_one_inch_of_exact_except_at_13_clipped_corners() {
    let m = ranges(Ranging::March);
    let e = ranges(Ranging::Exact);
    let long: Vec<usize> = (0..385).filter(|&i| (m[i] - e[i]).abs() > 1.0).map(|i| i + 1).collect();
    assert_eq!(long, vec![9, 123, 145, 287, 288, 315, 318, 319, 343, 351, 352, 360, 361]);
    assert!(long.iter().all(|&b| m[b - 1] > e[b - 1]));

    let t = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let prepared = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
    let cold_long = (0..385)
        .filter(|&i| {
            let r = prepared.ray(i);
            let world = Ray { origin: r.origin + pose.position(), direction: r.direction };
            let cold = march(&t, &world, None, 384.0).unwrap() as f64 - 0.5;
            (cold - e[i]).abs() > 1.0
        })
        .count();
    assert_eq!(cold_long, 10);
}

#[test]
fn erim_exact_frame_has_dropouts_not_errors() {
    let t = TerrainSpec::default().build().unwrap();
    let r = Scanner::new(ScanPattern::erim(), Ranging::Exact).ranges(&t, &Pose::reference());
    assert_eq!(r.len(), 16384);
    let hits = r.iter().filter(|r| r.is_some()).count();
    assert!(hits > 15000 && hits < 16384, "{hits} hits");
}

#[test]
fn shipped_dem_reads_with_its_documented_size_and_range() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/data/jacksboro_fault_dem.asc");
    let opts = terrain_sim::DemOptions { vertical_scale: 1.0, subtract_mean: false, cell_in: 6.0 };
    let t = terrain_sim::read_dem(&path, &opts).unwrap();
    assert_eq!((t.cols(), t.rows()), (403, 344));
    let s = t.stats();
    assert_eq!((s.min_in, s.max_in, s.holes), (236.0, 1076.0, 0));
}
