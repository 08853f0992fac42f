//! The `cells` and `floor` unmodelled-variance terms do what their formulas
//! say (`crates/elevation-map/src/variance.rs`):
//!
//! - `cells`: each of the `n` measurements a frame gives one cell is fused
//!   with `n R`; a cell hit by one beam keeps `R`.
//! - `floor`: after a frame every updated cell's `P` is at or above the
//!   mean systematic variance `S` of the frame's tips on it, and repeated
//!   noise-free scans stop shrinking `P` there, where without it `P` falls below.
//! - with the terms off, a frame fuses exactly as `none` always has.

use elevation_map::{ElevationMap, ElevationMapParams, FusionBeams, UnmodelledVariance};
use std::collections::HashMap;
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

/// One scan's fusion: per fused beam (cell, R), and the cells' tip counts.
fn fuse(map: &mut ElevationMap, scanner: &Scanner, seed: u64, k: u64, noise: NoiseKind) -> Vec<((usize, usize), f64)> {
    let truth = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let beams = FusionBeams::new(scanner, &pose);
    let ranges = scanner.measure(&truth, &pose, &RangeNoise::of_kind(noise), seed, k);
    let mut out = Vec::new();
    map.update_with(&beams, &pose, &ranges, |f| {
        if let (Some(c), Some(r)) = (f.cell, f.variance_in2) {
            out.push((c, r));
        }
    })
    .unwrap();
    out
}

fn map_with(unmodelled: UnmodelledVariance) -> ElevationMap {
    let truth = TerrainSpec::default().build().unwrap();
    ElevationMapParams::new().unmodelled(unmodelled).range_quantum_in(1.0).build(&truth).unwrap()
}

#[test]
fn cells_multiplies_r_by_the_frames_tips_in_the_cell_and_leaves_single_beams_alone() {
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    for base in [UnmodelledVariance::None, UnmodelledVariance::Walls] {
        let with =
            if base == UnmodelledVariance::None { UnmodelledVariance::Cells } else { UnmodelledVariance::WallsCells };
        // The truth as slope terrain: R depends on the geometry only, not on the estimates fused so far.
        let truth = TerrainSpec::default().build().unwrap();
        let (mut a, mut b) =
            (map_with(base).with_slope_terrain(truth.clone()), map_with(with).with_slope_terrain(truth));
        let (mut single, mut shared) = (0, 0);
        let plain = fuse(&mut a, &scanner, 5, 0, NoiseKind::Gaussian);
        let corr = fuse(&mut b, &scanner, 5, 0, NoiseKind::Gaussian);
        assert_eq!(plain.len(), corr.len());
        let mut n: HashMap<(usize, usize), u32> = HashMap::new();
        for (c, _) in &plain {
            *n.entry(*c).or_default() += 1;
        }
        for ((c, r), (c2, r2)) in plain.iter().zip(&corr) {
            assert_eq!(c, c2);
            let k = n[c];
            if k == 1 {
                single += 1;
                assert_eq!(r, r2, "one beam in cell {c:?}: R unchanged");
            } else {
                shared += 1;
                assert!((r2 - r * f64::from(k)).abs() <= 1e-12 * r2, "cell {c:?}, {k} tips: {r2} vs {k} x {r}");
            }
        }
        assert!(single > 10 && shared > 100, "the thesis frame has both: {single} single, {shared} shared");
    }
}

#[test]
fn n_updates_with_n_r_carry_the_information_of_one_with_r() {
    let truth = TerrainSpec::default().build().unwrap();
    let mut one = ElevationMapParams::new().gate_sigma(None).build(&truth).unwrap();
    let mut many = one.clone();
    one.update_cell(3, 4, 1.0, 100.0).unwrap();
    many.update_cell(3, 4, 1.0, 100.0).unwrap();
    one.update_cell(3, 4, 2.0, 0.5).unwrap();
    for _ in 0..5 {
        many.update_cell(3, 4, 2.0, elevation_map::variance::cell_correlation_variance(0.5, 5)).unwrap();
    }
    let (p1, p5) = (one.variance(3, 4).unwrap(), many.variance(3, 4).unwrap());
    assert!((p1 - p5).abs() < 1e-12, "{p1} vs {p5}");
    assert!((one.altitude(3, 4).unwrap() - many.altitude(3, 4).unwrap()).abs() < 1e-12);
}

#[test]
fn the_floor_keeps_p_at_or_above_the_frames_systematic_variance() {
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    let truth = TerrainSpec::default().build().unwrap();
    let pose = Pose::reference();
    let beams = FusionBeams::new(&scanner, &pose);
    let mut floor = map_with(UnmodelledVariance::Floor);
    let mut none = map_with(UnmodelledVariance::None);
    let mut below_without = 0;
    for k in 0..20 {
        let ranges = scanner.measure(&truth, &pose, &RangeNoise::of_kind(NoiseKind::None), 1, k);
        // S of every tip from the map before the frame, averaged per cell.
        let mut s: HashMap<(usize, usize), (f64, f64)> = HashMap::new();
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = *r else { continue };
            let ray = beams.ray(i);
            let tip = pose.position() + ray.origin + ray.direction * r;
            let Some((row, col)) = floor.geometry().cell_at(tip.x, tip.y) else { continue };
            let e = s.entry((row, col)).or_default();
            e.0 += floor.systematic_variance(&beams, i, r, row, col, &tip);
            e.1 += 1.0;
        }
        let mut applied: HashMap<(usize, usize), bool> = HashMap::new();
        floor
            .update_with(&beams, &pose, &ranges, |f| {
                if let (Some(c), Some(o)) = (f.cell, f.outcome) {
                    *applied.entry(c).or_default() |= o.applied();
                }
            })
            .unwrap();
        none.update(&beams, &pose, &ranges).unwrap();
        for (c, (sum, n)) in &s {
            if applied[c] {
                let f = sum / n;
                assert!(f > 0.0, "march tips have a quantisation variance");
                assert!(floor.variance(c.0, c.1).unwrap() >= f, "scan {k}, cell {c:?}: P below its floor {f}");
                if k == 19 && none.variance(c.0, c.1).unwrap() < f {
                    below_without += 1;
                }
            }
        }
    }
    assert!(below_without > 50, "without the floor 20 scans take P below it: {below_without} cells");
}

#[test]
fn the_floor_is_the_quantisation_and_wall_bias_formula() {
    use elevation_map::variance::{systematic_variance, wall_bias, wall_crossing_chance};
    // Quantum 1 in, dalt/dR 0.5: 0.25 / 12; no quantum and no bias: nothing.
    assert!((systematic_variance(0.5, 1.0, 0.0) - 0.25 / 12.0).abs() < 1e-15);
    assert_eq!(systematic_variance(0.7, 0.0, 0.0), 0.0);
    assert!((systematic_variance(0.0, 1.0, 0.3) - 0.09).abs() < 1e-15);
    // On a wall of step 4 in: half the step; far away nothing; signs ignored.
    assert!((wall_bias(&[(0.0, 1.0, 16.0)]) - 2.0).abs() < 1e-7);
    assert!(wall_bias(&[(40.0, 1.0, 16.0)]) < 1e-100);
    let walls = [(1.0, 2.0, 9.0), (2.0, 1.0, 4.0)];
    let want = 3.0 * wall_crossing_chance(1.0, 2.0) + 2.0 * wall_crossing_chance(2.0, 1.0);
    assert!((wall_bias(&walls) - want).abs() < 1e-15);
}

#[test]
fn with_the_terms_off_a_frame_fuses_as_none_always_has() {
    // The quantum only enters through `floor`: a `none` map with it fuses bit for bit like one without.
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    let truth = TerrainSpec::default().build().unwrap();
    let mut with_q = map_with(UnmodelledVariance::None);
    let mut without = ElevationMapParams::new().build(&truth).unwrap();
    for k in 0..5 {
        fuse(&mut with_q, &scanner, 2, k, NoiseKind::Gaussian);
        fuse(&mut without, &scanner, 2, k, NoiseKind::Gaussian);
    }
    let a: Vec<_> = with_q.cells().collect();
    let b: Vec<_> = without.cells().collect();
    assert_eq!(a, b);
}
