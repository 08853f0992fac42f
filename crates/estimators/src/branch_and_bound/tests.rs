use super::*;
use crate::criteria::{CriterionKind, DropoutPolicy};
use crate::exhaustive::ExhaustiveParams;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

fn frame(
    map: &Terrain,
    ranging: Ranging,
    noisy: bool,
    seed: u64,
) -> (Pose, terrain_sim::PreparedScan, Vec<Option<f64>>) {
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), ranging).prepare(&pose);
    let mut measured = scan.ranges(map, pose.position());
    if noisy {
        RangeNoise::default().apply(&mut measured, seed, 0);
    }
    (pose, scan, measured)
}

fn both<'a>(
    criterion: &dyn Fn() -> Box<dyn Criterion + 'a>,
    p: &BranchAndBoundParams,
    start: [f64; 2],
    sigma: f64,
) -> (Estimate, Estimate) {
    let e = ExhaustiveParams {
        window_scale: p.window_scale,
        resolution_in: p.resolution_in,
        refine_in: p.refine_in,
        max_points: p.max_points,
        heading_window_scale: p.heading_window_scale,
        heading_resolution_deg: p.heading_resolution_deg,
    };
    let (a, b) = (criterion(), criterion());
    let ex = e.check().unwrap().estimate(&SearchInput { criterion: &*a, start, sigma_in: sigma, seed: 0 }).unwrap();
    let bb = p.check().unwrap().estimate(&SearchInput { criterion: &*b, start, sigma_in: sigma, seed: 0 }).unwrap();
    (ex, bb)
}

/// The thesis terrain with holes (NaN cells) in and around the footprint.
fn holey(map: &Terrain) -> Terrain {
    let mut alt = map.altitudes().to_vec();
    for (k, a) in alt.iter_mut().enumerate() {
        let (row, col) = (k / map.cols(), k % map.cols());
        if (47..50).contains(&row) && (40..46).contains(&col) || (row + 3 * col) % 41 == 0 {
            *a = f64::NAN;
        }
    }
    Terrain::from_rows(map.rows(), map.cols(), map.cell_in(), map.x0_in(), map.y0_in(), alt)
}

/// The maps of the property test, built once: six generators and the
/// thesis terrain with holes.
fn property_maps() -> &'static [(String, Terrain)] {
    static MAPS: std::sync::OnceLock<Vec<(String, Terrain)>> = std::sync::OnceLock::new();
    MAPS.get_or_init(|| {
        let mut maps: Vec<(String, Terrain)> = ["thesis", "ripples:count=6", "fbm", "ridges", "plane", "flat"]
            .iter()
            .map(|t| (t.to_string(), TerrainSpec::parse(t).unwrap().build().unwrap()))
            .collect();
        let holes = holey(&maps[0].1);
        maps.push(("thesis with holes".into(), holes));
        maps
    })
}

proptest::proptest! {
    // A fixed seed and no failure file: the same 64 cases on every run.
    #![proptest_config(proptest::test_runner::Config {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20240601),
        failure_persistence: None,
        ..proptest::test_runner::Config::default()
    })]

    /// Terrain, ranging, noise, start, sigma, window, resolution and
    /// refinement at random: branch and bound returns exhaustive's point,
    /// Phi and trajectory bit for bit, with at most its evaluations.
    #[test]
    fn equals_exhaustive_on_random_small_windows(
        t in 0..7usize,
        ranging in 0..3usize,
        noisy in proptest::bool::weighted(0.7),
        seed in 0..1000u64,
        sigma in 1.0..4.0f64,
        resolution in 0.4..1.5f64,
        window_scale in 1.0..3.0f64,
        refine_div in 1..5u32,
        small in proptest::bool::weighted(0.2),
        dx in -8.0..8.0f64,
        dy in -8.0..8.0f64,
    ) {
        let (name, map) = &property_maps()[t];
        let ranging = [Ranging::March, Ranging::Exact, Ranging::ExactBilinear][ranging];
        let (pose, scan, measured) = frame(map, ranging, noisy, seed);
        let p = BranchAndBoundParams {
            window_scale,
            resolution_in: resolution,
            refine_in: resolution / f64::from(refine_div),
            max_points: if small { 200 } else { 250_000 },
            ..Default::default()
        };
        let start = [pose.x_in + dx, pose.y_in + dy];
        let build = || CriterionKind::Height.build(map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let (ex, bb) = both(&build, &p, start, sigma);
        let what = format!("{name} {ranging:?} noisy {noisy} {p:?} start {start:?} sigma {sigma}");
        proptest::prop_assert_eq!(bb.position.map(f64::to_bits), ex.position.map(f64::to_bits), "{}: {:?} vs {:?}", what, bb, ex);
        proptest::prop_assert_eq!(bb.phi.to_bits(), ex.phi.to_bits(), "{}", what);
        proptest::prop_assert_eq!(&bb.trajectory, &ex.trajectory, "{}", what);
        proptest::prop_assert!(bb.evaluations <= ex.evaluations, "{}: {} > {}", what, bb.evaluations, ex.evaluations);
    }
}

#[test]
fn on_range_every_lattice_point_is_evaluated_as_exhaustive_does() {
    let map = TerrainSpec::default().build().unwrap();
    let (pose, scan, measured) = frame(&map, Ranging::Exact, true, 1);
    let build = || CriterionKind::Range.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
    let p = BranchAndBoundParams { window_scale: 1.0, ..Default::default() };
    let (ex, bb) = both(&build, &p, [pose.x_in + 2.0, pose.y_in - 1.0], 4.0);
    assert_eq!((bb.position, bb.phi, bb.evaluations, bb.iterations), (ex.position, ex.phi, ex.evaluations, 0));
}

#[test]
fn the_bound_is_below_phi_everywhere_in_a_rectangle() {
    let map = TerrainSpec::default().build().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for ranging in [Ranging::March, Ranging::ExactBilinear] {
        let (pose, scan, measured) = frame(&map, ranging, true, 3);
        let c = CriterionKind::Height.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let view = c.frame().unwrap();
        let bound =
            HeightBound::new(&view, pose.x_in - 60.0, pose.x_in + 60.0, pose.y_in - 60.0, pose.y_in + 60.0).unwrap();
        for _ in 0..200 {
            let w = [0.0, 0.3, 2.0, 7.0, 25.0][rng.random_range(0..5)];
            let x = pose.x_in + rng.random_range(-30.0..30.0);
            let y = pose.y_in + rng.random_range(-30.0..30.0);
            let lb = bound.lower(x, x + w, y, y + w);
            let mut min = f64::INFINITY;
            for i in 0..=6 {
                for j in 0..=6 {
                    min = min.min(c.value([x + w * i as f64 / 6.0, y + w * j as f64 / 6.0]).phi);
                }
            }
            assert!(lb <= min, "{ranging:?} [{x}, +{w}] x [{y}, +{w}]: bound {lb} > {min}");
            if w == 0.0 {
                assert!(lb >= 0.999 * min - 1e-6, "a point's bound is its Phi: {lb} vs {min}");
            }
        }
    }
}

#[test]
fn at_the_default_window_it_evaluates_a_few_percent_of_the_points() {
    let map = TerrainSpec::default().build().unwrap();
    let mut fractions = Vec::new();
    for (k, offset) in [[10.0, -8.0], [-20.0, 15.0], [3.0, 30.0], [0.0, 0.0]].into_iter().enumerate() {
        let (pose, scan, measured) = frame(&map, Ranging::ExactBilinear, true, k as u64);
        let build = || CriterionKind::Height.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let start = [pose.x_in + offset[0], pose.y_in + offset[1]];
        let (ex, bb) = both(&build, &BranchAndBoundParams::default(), start, 12.0);
        let time = |e: &dyn Estimator| {
            (0..5)
                .map(|_| {
                    let c = build();
                    let t = std::time::Instant::now();
                    e.estimate(&SearchInput { criterion: &*c, start, sigma_in: 12.0, seed: 0 }).unwrap();
                    t.elapsed()
                })
                .min()
                .unwrap()
        };
        let exhaustive = ExhaustiveParams::default().check().unwrap();
        let bnb = BranchAndBoundParams::default().check().unwrap();
        eprintln!("wall: exhaustive {:?}, branch-and-bound {:?}", time(&exhaustive), time(&bnb));
        assert_eq!(bb.position, ex.position);
        fractions.push((bb.evaluations as f64 / ex.evaluations as f64, bb.iterations));
    }
    eprintln!("branch-and-bound / exhaustive evaluations, nodes: {fractions:?}");
    assert!(fractions.iter().all(|f| f.0 <= 0.05), "{fractions:?}");
}

/// The estimate of branch and bound with a heading search, and exhaustive
/// at every heading in the search order with the documented ties.
fn heading_case(noisy: bool) -> (Estimate, (f64, [f64; 2], f64), u64) {
    use crate::core::HeadingFrame;
    let map = TerrainSpec::default().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
    let truth = Pose::reference();
    // The INS heading is 1 degree more than the true one.
    let ins = Pose { azimuth_deg: truth.azimuth_deg + 1.0, ..truth };
    let mut measured = scanner.prepare(&truth).ranges(&map, truth.position());
    if noisy {
        RangeNoise::default().apply(&mut measured, 4, 0);
    }
    let scan = scanner.prepare(&ins);
    let heading = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 0.5 };
    let c = CriterionKind::Height.build_with_heading(
        &map,
        &scan,
        &measured,
        truth.z_in,
        DropoutPolicy::MeanScaled,
        heading,
    );
    // Noise-free, the truth is on the lattice; noisy, not.
    let offset = if noisy { [1.6, -2.3] } else { [2.0, -3.0] };
    let (start, sigma) = ([truth.x_in + offset[0], truth.y_in + offset[1]], 2.0);
    let p = BranchAndBoundParams { window_scale: 2.0, refine_in: 1.0, ..Default::default() };
    let bb = p.check().unwrap().estimate(&SearchInput { criterion: &*c, start, sigma_in: sigma, seed: 0 }).unwrap();
    let exhaustive = ExhaustiveParams { window_scale: 2.0, refine_in: 1.0, ..Default::default() }.check().unwrap();
    let mut best: Option<(f64, f64, usize, [f64; 2], f64)> = None;
    let mut evaluations = 0;
    for (rank, offset) in crate::heading::heading_lattice(1.5, 0.25).into_iter().enumerate() {
        let rotated_scan = heading.scan_at(offset);
        // Without the heading frame: exhaustive would search heading on it.
        let rotated =
            CriterionKind::Height.build(&map, &rotated_scan, &measured, truth.z_in, DropoutPolicy::MeanScaled);
        let e = exhaustive.estimate(&SearchInput { criterion: &*rotated, start, sigma_in: sigma, seed: 0 }).unwrap();
        evaluations += e.evaluations;
        let key = (e.phi, (e.position[0] - start[0]).hypot(e.position[1] - start[1]), rank, e.position, offset);
        if best.is_none_or(|b| (key.0, key.1, key.2) < (b.0, b.1, b.2)) {
            best = Some(key);
        }
    }
    let best = best.unwrap();
    // Exhaustive's own heading search finds the same (heading, position).
    let e = exhaustive.estimate(&SearchInput { criterion: &*c, start, sigma_in: sigma, seed: 0 }).unwrap();
    assert_eq!((e.position, e.phi.to_bits()), (best.3, best.0.to_bits()), "exhaustive with heading: {e:?}");
    assert_eq!(e.heading.unwrap().offset_deg, best.4);
    (bb, (best.0, best.3, best.4), evaluations)
}

#[test]
fn with_heading_it_equals_exhaustive_at_every_heading_and_finds_the_heading_error() {
    for noisy in [true, false] {
        let (bb, (phi, position, offset), evaluations) = heading_case(noisy);
        assert_eq!(bb.position, position, "noisy {noisy}: {bb:?}");
        assert_eq!(bb.phi.to_bits(), phi.to_bits());
        assert_eq!(bb.heading.unwrap().offset_deg, offset);
        assert!(bb.evaluations * 10 < evaluations, "{} of {evaluations}", bb.evaluations);
        assert!(bb.consistency.is_some());
        if !noisy {
            // The truth: 1 degree back, at (150, -303.125).
            assert_eq!(offset, -1.0);
            assert_eq!(position, [150.0, -303.125]);
            assert!(phi < 1e-9);
        }
    }
}
