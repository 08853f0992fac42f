use super::*;
use crate::core::Estimate;
use crate::criteria::{CriterionKind, DropoutPolicy};
use terrain_sim::generators::{FlatTerrain, PlaneTerrain, RidgesTerrain};
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

fn thesis_scan(ranging: Ranging) -> (Pose, PreparedScan) {
    let pose = Pose::reference();
    (pose, Scanner::new(ScanPattern::thesis(), ranging).prepare(&pose))
}

#[test]
fn range_derivatives_match_finite_differences_of_exact_bilinear_ranging() {
    let map = TerrainSpec::default().build().unwrap();
    let (pose, scan) = thesis_scan(Ranging::ExactBilinear);
    let h = 1e-5;
    let (mut checked, mut smooth) = (0, 0);
    for ray in scan.rays() {
        let at = |dx: f64, dy: f64| {
            let p = pose.position() + Vector3::new(dx, dy, 0.0);
            exact_bilinear(&map, &Ray { origin: ray.origin + p, direction: ray.direction }, 384.0).unwrap()
        };
        let s = range_sensitivity(&map, &Ray { origin: ray.origin + pose.position(), direction: ray.direction }, 384.0)
            .unwrap();
        let r0 = at(0.0, 0.0);
        assert!((s.range_in - r0).abs() < 1e-12);
        checked += 1;
        // One-sided differences on both sides agree where the hit is not on a patch edge.
        let (xp, xm) = ((at(h, 0.0) - r0) / h, (r0 - at(-h, 0.0)) / h);
        let (yp, ym) = ((at(0.0, h) - r0) / h, (r0 - at(0.0, -h)) / h);
        if (xp - xm).abs() > 1e-4 || (yp - ym).abs() > 1e-4 {
            continue;
        }
        smooth += 1;
        let (fx, fy) = (0.5 * (xp + xm), 0.5 * (yp + ym));
        assert!((s.gradient[0] - fx).abs() < 1e-5 * (1.0 + fx.abs()), "dR/dx {} vs {fx}", s.gradient[0]);
        assert!((s.gradient[1] - fy).abs() < 1e-5 * (1.0 + fy.abs()), "dR/dy {} vs {fy}", s.gradient[1]);
    }
    assert_eq!(checked, 385);
    assert!(smooth > 350, "only {smooth} beams away from patch edges");
}

#[test]
fn a_tilted_plane_is_unbounded_along_its_contour_and_matches_the_closed_form_across() {
    let (a, b, c) = (0.1, 0.05, 3.0);
    let map = PlaneTerrain { slope_x: a, slope_y: b, altitude_in: c, ..Default::default() }.generate().unwrap();
    let (pose, scan) = thesis_scan(Ranging::ExactBilinear);
    let noise = NoiseModel::LISTING;
    let j = fisher_information(&map, &scan, pose.position(), &noise);
    assert_eq!(j.beams, 385);
    assert!(j.is_singular() && j.crlb().is_none());
    let norm = a.hypot(b);
    let (across, contour) = ([a / norm, b / norm], [-b / norm, a / norm]);
    assert_eq!(j.bound_along(contour), f64::INFINITY);
    assert_eq!(j.crlb_std_in(), [f64::INFINITY, f64::INFINITY]);
    // Closed form: the ray o + t d meets -z = c + a x + b y at
    // t = -(o_z + c + a o_x + b o_y) / (d_z + a d_x + b d_y), and dt/dv = -(a, b) / D.
    let mut info_across = 0.0;
    for ray in scan.rays() {
        let o = ray.origin + pose.position();
        let d = ray.direction;
        let den = d.z + a * d.x + b * d.y;
        let t = -(o.z + c + a * o.x + b * o.y) / den;
        info_across += (a * a + b * b) / (den * den) / noise.range.variance(t);
    }
    let bound = j.bound_along(across);
    assert!((bound * info_across - 1.0).abs() < 1e-9, "bound {bound} vs closed form {}", 1.0 / info_across);
    let (lo, hi, weak) = j.eigen();
    assert!(lo.abs() <= 1e-12 * hi);
    assert!((weak[0] * contour[0] + weak[1] * contour[1]).abs() > 1.0 - 1e-9, "{weak:?}");
}

#[test]
fn flat_terrain_has_no_information_and_ridges_name_their_weak_axis() {
    let (pose, scan) = thesis_scan(Ranging::ExactBilinear);
    let flat = FlatTerrain::default().generate().unwrap();
    let j = fisher_information(&flat, &scan, pose.position(), &NoiseModel::LISTING);
    assert_eq!(j.matrix, [[0.0; 2]; 2]);
    assert!(j.degeneracy(3.0).degenerate && j.crlb_std_in()[0].is_infinite());
    // Ridges across 30 degrees: the weak axis runs along them, at -60 degrees.
    let ridges = RidgesTerrain::default().generate().unwrap();
    let j = fisher_information(&ridges, &scan, pose.position(), &NoiseModel::LISTING);
    let d = j.degeneracy(3.0);
    assert!(d.degenerate, "{d:?}");
    assert!((d.weak_axis_deg() + 60.0).abs() < 1.0, "weak axis {} deg", d.weak_axis_deg());
    assert!(d.max_eigenvalue > 1.0, "{d:?}");
    // The thesis terrain is not degenerate.
    let thesis = TerrainSpec::default().build().unwrap();
    let j = fisher_information(&thesis, &scan, pose.position(), &NoiseModel::LISTING);
    assert!(!j.degeneracy(3.0).degenerate && j.crlb().is_some());
    let eight = j.times(8).crlb_std_in();
    let one = j.crlb_std_in();
    assert!((one[0] / eight[0] - 8f64.sqrt()).abs() < 1e-9);
}

#[test]
fn eigen_of_symmetric_matrices() {
    let (lo, hi, v) = symmetric_eigen([[2.0, 1.0], [1.0, 2.0]]);
    assert!((lo - 1.0).abs() < 1e-12 && (hi - 3.0).abs() < 1e-12);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!((v[0] - s).abs() < 1e-12 && (v[1] + s).abs() < 1e-12, "{v:?}");
    assert_eq!(symmetric_eigen([[3.0, 0.0], [0.0, 1.0]]), (1.0, 3.0, [0.0, 1.0]));
    assert_eq!(symmetric_eigen([[1.0, 0.0], [0.0, 3.0]]), (1.0, 3.0, [1.0, 0.0]));
}

/// The checks of an estimate at `xy` on a frame measured at the reference pose.
fn checked_at(map: &Terrain, kind: CriterionKind, ranging: Ranging, noisy: bool, xy: [f64; 2]) -> Estimate {
    let (pose, scan) = thesis_scan(ranging);
    let mut measured = scan.ranges(map, pose.position());
    if noisy {
        terrain_sim::RangeNoise::default().apply(&mut measured, 5, 0);
    }
    let criterion = kind.build(map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
    let mut e = Estimate::new(xy, criterion.value(xy).phi, 1, 0, crate::Status::Converged, Vec::new());
    let before = criterion.evaluations();
    assess(&*criterion, &mut e, &Checks::DEFAULT, true);
    assert_eq!(criterion.evaluations() - before, e.check_evaluations);
    e
}

#[test]
fn a_true_fix_is_consistent_and_a_false_fix_is_suspect() {
    let map = TerrainSpec::default().build().unwrap();
    let truth = [150.0, -303.125];
    for kind in [CriterionKind::Range, CriterionKind::Height] {
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let e = checked_at(&map, kind, ranging, true, truth);
            let c = e.consistency.unwrap();
            assert!(!e.suspect, "{kind:?} {ranging:?}: {c:?}");
            assert!(c.dof > 300.0 && c.statistic > 0.2 * c.dof, "{kind:?} {ranging:?}: {c:?}");
            assert!(!e.is_degenerate());
            let far = checked_at(&map, kind, ranging, true, [truth[0] + 30.0, truth[1] - 24.0]);
            assert!(far.suspect, "{kind:?} {ranging:?}: {:?}", far.consistency);
        }
    }
}

#[test]
fn the_laplace_covariance_is_near_the_crlb_on_exact_bilinear_ranging() {
    // At the truth with noisy ranges the unweighted fit's covariance is no
    // better than the bound, and not much worse (it weighs the beams
    // equally where their noise differs by up to 9 times).
    let map = TerrainSpec::default().build().unwrap();
    let (pose, scan) = thesis_scan(Ranging::ExactBilinear);
    let crlb = fisher_information(&map, &scan, pose.position(), &NoiseModel::LISTING).crlb().unwrap();
    for kind in [CriterionKind::Range, CriterionKind::Height] {
        let e = checked_at(&map, kind, Ranging::ExactBilinear, true, [150.0, -303.125]);
        let cov = e.covariance.unwrap();
        for i in 0..2 {
            let ratio = cov[i][i] / crlb[i][i];
            assert!((0.9..3.0).contains(&ratio), "{kind:?} axis {i}: {} vs {}", cov[i][i], crlb[i][i]);
        }
    }
}

#[test]
fn every_estimate_on_flat_terrain_is_degenerate_with_no_covariance() {
    let map = FlatTerrain::default().generate().unwrap();
    for kind in [CriterionKind::Range, CriterionKind::Height] {
        let e = checked_at(&map, kind, Ranging::Exact, true, [150.0, -303.125]);
        assert!(e.is_degenerate(), "{kind:?}");
        assert_eq!(e.covariance, None);
    }
}
