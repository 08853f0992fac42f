//! Tests of `height` (kept beside it so that the module stays one job: the code).

use super::*;
use terrain_sim::generators::PlaneTerrain;
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

fn frame(map: &Terrain) -> (PreparedScan, Vec<Option<f64>>) {
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
    let measured = scan.ranges(map, pose.position());
    (scan, measured)
}

#[test]
fn gradient_matches_central_differences() {
    let map = TerrainSpec::default().build().unwrap();
    let (scan, measured) = frame(&map);
    let c = HeightCriterion::new(&map, &scan, &measured, -120.0);
    // Off patch edges: y = -303 is a cell centre, where the bilinear gradient jumps.
    for xy in [[153.3, -301.7], [146.2, -306.9], [150.4, -302.9]] {
        let g = c.gradient(xy).unwrap();
        let h = 1e-6;
        let fx = (c.value([xy[0] + h, xy[1]]).phi - c.value([xy[0] - h, xy[1]]).phi) / (2.0 * h);
        let fy = (c.value([xy[0], xy[1] + h]).phi - c.value([xy[0], xy[1] - h]).phi) / (2.0 * h);
        assert!((g[0] - fx).abs() < 1e-4 * (1.0 + fx.abs()), "x {} vs {}", g[0], fx);
        assert!((g[1] - fy).abs() < 1e-4 * (1.0 + fy.abs()), "y {} vs {}", g[1], fy);
    }
    assert_eq!(c.evaluations(), 15);
}

/// The evaluation loop gives, bit for bit, the sum of squares of the
/// residuals the gradient and residual paths see, inside the map, on its
/// border half-cells, half off it and over holes.
#[test]
fn the_evaluation_loop_matches_the_residual_path_bit_for_bit() {
    let map = TerrainSpec::parse("fbm:rows=40,cols=56").unwrap().build().unwrap();
    let mut alt = map.altitudes().to_vec();
    alt.iter_mut().step_by(29).for_each(|a| *a = f64::NAN);
    let holed = Terrain::from_rows(40, 56, 6.0, 0.0, 0.0, alt);
    let pose = Pose::level(170.0, -120.0, -120.0);
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(&pose);
    for m in [&map, &holed] {
        let measured = scan.ranges(&map, pose.position());
        let c = HeightCriterion::new(m, &scan, &measured, pose.z_in);
        for i in 0..2000 {
            let xy = [-20.0 + (i % 50) as f64 * 7.37, 20.0 - (i / 50) as f64 * 7.11];
            let mut sum = 0.0;
            let used = c.for_each_residual(xy, |_, r, _, _| sum += r * r);
            let want = super::super::mean_scale(c.beams_in_frame, used).map_or(f64::INFINITY, |s| s * sum);
            let got = c.value(xy);
            assert_eq!((got.phi.to_bits(), got.beams), (want.to_bits(), used), "at {xy:?}");
        }
    }
}

/// `value_at_most` exits only where Phi is above the bound, and otherwise
/// gives `value` bit for bit, on maps with and without holes and a frame
/// of many blocks of beams.
#[test]
fn value_at_most_is_value_or_a_proof_that_it_is_above() {
    let map = TerrainSpec::default().build().unwrap();
    let mut alt = map.altitudes().to_vec();
    alt.iter_mut().step_by(31).for_each(|a| *a = f64::NAN);
    let holed = Terrain::from_rows(map.rows(), map.cols(), map.cell_in(), map.x0_in(), map.y0_in(), alt);
    let pose = Pose::reference();
    let scan = Scanner::new(ScanPattern::erim(), Ranging::ExactBilinear).prepare(&pose);
    let measured = scan.ranges(&map, pose.position());
    assert!(measured.iter().flatten().count() > 8 * BLOCK);
    for m in [&map, &holed] {
        let c = HeightCriterion::new(m, &scan, &measured, pose.z_in);
        let (mut exits, mut kept) = (0, 0);
        for i in 0..30 {
            let xy = [pose.x_in + (i % 6) as f64 * 2.7 - 7.0, pose.y_in + (i / 6) as f64 * 3.1 - 6.0];
            let full = c.value(xy);
            for bound in [0.0, full.phi * 0.5, full.phi * 0.99, full.phi, f64::INFINITY] {
                match c.value_at_most(xy, bound) {
                    None => {
                        assert!(full.phi > bound, "{xy:?}: exited below the bound");
                        exits += 1;
                    }
                    Some(e) => {
                        assert_eq!((e.phi.to_bits(), e.beams), (full.phi.to_bits(), full.beams));
                        kept += 1;
                    }
                }
            }
        }
        assert!(exits > 0 && kept > 0, "{exits} exits, {kept} kept");
        assert_eq!(c.evaluations(), 30 * 6);
    }
}

#[test]
fn on_a_plane_phi_is_the_squared_height_error_of_the_shift() {
    let map = PlaneTerrain::default().generate().unwrap();
    let (scan, measured) = frame(&map);
    let c = HeightCriterion::new(&map, &scan, &measured, -120.0);
    let (_, gx, gy) = map.altitude_bilinear_with_gradient(200.0, -300.0).unwrap();
    let e = c.value([151.0, -303.125]);
    assert_eq!(e.beams, 385);
    assert!((e.phi - 385.0 * gx * gx).abs() < 1e-6 * (1.0 + e.phi), "phi {} slope {gx} {gy}", e.phi);
    let r = c.residuals([151.0, -303.125]);
    assert!((r.iter().map(|r| r * r).sum::<f64>() - e.phi).abs() < 1e-9 * (1.0 + e.phi));
}

#[test]
fn measured_dropouts_are_left_out_and_far_positions_have_no_data() {
    let map = TerrainSpec::default().build().unwrap();
    let (scan, mut measured) = frame(&map);
    measured[0] = None;
    let c = HeightCriterion::new(&map, &scan, &measured, -120.0);
    assert_eq!(c.residuals([150.0, -303.125]).len(), 384);
    assert_eq!(c.value([150.0, -303.125]).beams, 384);
    assert_eq!(c.value([1e5, 1e5]), Evaluation { phi: f64::INFINITY, beams: 0 });
    assert_eq!(c.gradient([1e5, 1e5]), None);
    assert!(!c.is_piecewise_constant());
}
