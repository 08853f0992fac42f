//! Fusing frames through `ElevationMap::update`: which cells change, the
//! propagated variance the map really applies, and the gate.

use elevation_map::{BeamFusion, ElevationMapParams, FusionBeams, GateMode, UpdateOutcome};
use std::collections::HashMap;
use terrain_sim::geometry::tip_closed_form;
use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

/// Cells no beam reaches keep no estimate, and every reached cell counts
/// exactly the beams that landed in it (computed independently from the
/// terrain's own look-up).
#[test]
fn cells_no_beam_reaches_stay_unobserved() {
    let truth = TerrainSpec::default().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
    let pose = Pose::reference();
    let beams = FusionBeams::new(&scanner, &pose);
    let prepared = scanner.prepare(&pose);
    let mut map = ElevationMapParams::listing().build(&truth).unwrap();
    let mut landed: HashMap<(usize, usize), u32> = HashMap::new();
    for k in 0..6 {
        let ranges = scanner.measure(&truth, &pose, &RangeNoise::default(), 11, k);
        for (i, r) in ranges.iter().enumerate() {
            let tip = prepared.tip(i, pose.position(), r.unwrap());
            *landed.entry(truth.cell_at(tip.x, tip.y).unwrap()).or_default() += 1;
        }
        map.update(&beams, &pose, &ranges).unwrap();
    }
    let mut holes_inside_footprint = 0;
    for row in 0..map.rows() {
        for col in 0..map.cols() {
            match landed.get(&(row, col)) {
                Some(&n) => {
                    assert_eq!(map.count(row, col), n, "cell {row}:{col}");
                    assert!(map.altitude(row, col).is_some());
                }
                None => {
                    assert_eq!(map.altitude(row, col), None, "cell {row}:{col} was never reached");
                    assert_eq!(map.variance(row, col), None);
                    assert_eq!(map.count(row, col), 0);
                    assert!(map
                        .predict(map.geometry().cell_centre(row, col).0, map.geometry().cell_centre(row, col).1)
                        .is_none());
                    if (46..=55).contains(&row) && (34..=84).contains(&col) {
                        holes_inside_footprint += 1;
                    }
                }
            }
        }
    }
    assert_eq!(map.observed_cells(), landed.len());
    assert!(holes_inside_footprint > 100, "the footprint has gaps between beams ({holes_inside_footprint})");
    let terrain = map.to_terrain(elevation_map::UnobservedCells::Hole);
    assert_eq!(terrain.altitudes().iter().filter(|a| a.is_finite()).count(), landed.len());
    let mut csv = Vec::new();
    map.write_csv(&mut csv).unwrap();
    assert_eq!(String::from_utf8(csv).unwrap().lines().count(), landed.len() + 1, "header + observed cells only");
}

/// Through the map, the propagated model's R is `(dalt/dR)^2 sigma_scan^2`
/// (horizontal variance 0) with dalt/dR a finite difference of the closed-form
/// tip at the believed, tilted pose, not `sin^2(theta7)`.
#[test]
fn propagated_variance_in_the_map_matches_a_finite_difference_of_the_geometry() {
    let truth = TerrainSpec::parse("flat:altitude_in=-5").unwrap().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::Exact);
    let pose =
        Pose { x_in: 150.0, y_in: -303.125, z_in: -120.0, azimuth_deg: 12.0, elevation_deg: -7.0, roll_deg: 5.0 };
    let beams = FusionBeams::new(&scanner, &pose);
    let params = ElevationMapParams::new().gate_sigma(None).horizontal_variance_in2(0.0);
    let mut map = params.build(&truth).unwrap();
    let ranges = scanner.ranges(&truth, &pose);
    let pattern = scanner.pattern.beams();
    let mut checked = 0;
    map.update_with(&beams, &pose, &ranges, |f: &BeamFusion| {
        let Some(r) = f.variance_in2 else { return };
        let b = pattern[f.beam];
        let alt = |d9: f64| -tip_closed_form(&pose, b.elevation_deg, b.azimuth_deg, d9).z;
        let h = 1e-3;
        let dalt = (alt(f.range_in + h) - alt(f.range_in - h)) / (2.0 * h);
        let want = dalt * dalt * (0.02 + 0.0001 * f.range_in * f.range_in);
        assert!((r - want).abs() < 1e-6 * want, "beam {}: R {r} vs {want}", f.beam);
        let level = b.elevation_deg.to_radians().sin().powi(2) * (0.02 + 0.0001 * f.range_in * f.range_in);
        assert!((r - level).abs() > 1e-3 * level, "beam {}: the tilt changes R", f.beam);
        checked += 1;
    })
    .unwrap();
    assert!(checked > 300, "{checked} beams checked");
}

/// Flat terrain, exact ranging, Gaussian noise; after six frames, frame
/// seven carries one planted outlier (beam 204's range 25 in short, its tip
/// 16 in high). The default gate (2.5 sigma, reject) drops it: the map ends
/// exactly as if that beam had been a dropout, apart from the cell's
/// `rejected` count, and nearly all good measurements are kept. Without the
/// gate the same frame drags the cell up; in inflate mode it moves by at
/// most `g^2 P / |d|`.
#[test]
fn the_gate_rejects_a_planted_outlier_and_keeps_good_measurements() {
    let truth = TerrainSpec::parse("flat:altitude_in=-5").unwrap().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::Exact);
    let pose = Pose::reference();
    let beams = FusionBeams::new(&scanner, &pose);
    let noise = RangeNoise::of_kind(NoiseKind::Gaussian);
    let planted = 203; // beam 204, theta7 = -41
                       // Fuses six frames, then frame seven with beam `planted` replaced by `r -> f(r)`.
    let run = |params: ElevationMapParams, plant: &dyn Fn(f64) -> Option<f64>| {
        let mut map = params.build(&truth).unwrap();
        let mut good_rejected = 0;
        let mut good_total = 0;
        for k in 0..6 {
            let report = map.update(&beams, &pose, &scanner.measure(&truth, &pose, &noise, 5, k)).unwrap();
            good_rejected += report.rejected;
            good_total += report.beams;
        }
        let mut ranges = scanner.measure(&truth, &pose, &noise, 5, 6);
        ranges[planted] = ranges[planted].and_then(plant);
        let mut outlier: Option<BeamFusion> = None;
        map.update_with(&beams, &pose, &ranges, |f| {
            if f.beam == planted {
                outlier = Some(*f);
            } else {
                good_total += 1;
                good_rejected += usize::from(f.outcome == Some(UpdateOutcome::Rejected));
            }
        })
        .unwrap();
        (map, outlier, good_rejected, good_total)
    };
    let short = |r: f64| Some(r - 25.0);

    let (dropped, _, _, _) = run(ElevationMapParams::default(), &|_| None);
    let (gated, outlier, good_rejected, good_total) = run(ElevationMapParams::default(), &short);
    let outlier = outlier.expect("the planted beam has a range");
    let (row, col) = outlier.cell.expect("the outlier lands on the map");
    assert!(dropped.count(row, col) >= 3, "its cell was observed enough for the gate to judge it");
    assert!(outlier.altitude_in - (-5.0) > 10.0, "the planted measurement is {} in high", outlier.altitude_in + 5.0);
    assert_eq!(outlier.outcome, Some(UpdateOutcome::Rejected));
    for r in 0..gated.rows() {
        for c in 0..gated.cols() {
            let (g, d) = (gated.cell(r, c).unwrap(), dropped.cell(r, c).unwrap());
            assert_eq!(
                (g.altitude_in.to_bits(), g.variance_in2.to_bits(), g.count),
                (d.altitude_in.to_bits(), d.variance_in2.to_bits(), d.count),
                "cell {r}:{c}"
            );
            assert_eq!(g.rejected, d.rejected + u32::from((r, c) == (row, col)), "cell {r}:{c}");
        }
    }
    assert!((gated.altitude(row, col).unwrap() + 5.0).abs() < 1.0, "the cell stays near the truth");
    // 2.5 sigma rejects about 1.2% of Gaussian measurements; allow 3%.
    assert!(
        (good_rejected as f64) < 0.03 * good_total as f64,
        "{good_rejected} of {good_total} good measurements rejected"
    );

    let (ungated, _, _, _) = run(ElevationMapParams::default().gate_sigma(None), &short);
    let (ungated_dropped, _, _, _) = run(ElevationMapParams::default().gate_sigma(None), &|_| None);
    let dragged = ungated.altitude(row, col).unwrap() - ungated_dropped.altitude(row, col).unwrap();
    assert!(dragged > 1.0, "without the gate the outlier drags the cell up ({dragged:.3} in)");

    // Inflate: the outlier is applied at the gate. Fuse frame seven up to
    // the outlier, record its cell, then fuse the outlier alone.
    let mut inflated = ElevationMapParams::default().gate_mode(GateMode::Inflate).build(&truth).unwrap();
    for k in 0..6 {
        inflated.update(&beams, &pose, &scanner.measure(&truth, &pose, &noise, 5, k)).unwrap();
    }
    let mut ranges = scanner.measure(&truth, &pose, &noise, 5, 6);
    ranges[planted] = ranges[planted].and_then(short);
    let mut head = ranges.clone();
    head[planted..].iter_mut().for_each(|r| *r = None);
    inflated.update(&beams, &pose, &head).unwrap();
    let (zhat, p) = inflated.cell(row, col).map(|c| (c.altitude_in, c.variance_in2)).unwrap();
    let mut alone = vec![None; ranges.len()];
    alone[planted] = ranges[planted];
    let mut outlier = None;
    inflated.update_with(&beams, &pose, &alone, |f| outlier = Some(*f)).unwrap();
    let outlier = outlier.unwrap();
    assert_eq!(outlier.outcome, Some(UpdateOutcome::Inflated));
    let d = outlier.altitude_in - zhat;
    let moved = inflated.altitude(row, col).unwrap() - zhat;
    let limit = 2.5 * 2.5 * p / d.abs();
    assert!(moved > 0.0 && moved <= limit * (1.0 + 1e-12), "moved {moved}, bound {limit}");
    assert!(moved < 0.5 * dragged, "down-weighted: {moved:.3} vs ungated {dragged:.3}");
}
