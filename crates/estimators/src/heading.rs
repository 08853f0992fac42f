//! Heading: the criterion of a frame with the scan rotated in heading.
//!
//! A heading search needs the criterion rebuilt for beams prepared at
//! another body azimuth. A criterion built by
//! [`CriterionKind::build_with_heading`](crate::CriterionKind::build_with_heading)
//! carries a [`HeadingFrame`] (the scanner, the INS attitude and the INS
//! heading sigma); [`heading_frame`] finds it, and [`at_heading`] runs a
//! closure on the criterion at a heading offset (the criterion itself at 0,
//! otherwise [`Criterion::on_scan`] on the rotated beams) and reports the
//! evaluations made on the rebuilt one, which the caller adds to its count.

use crate::core::{Criterion, HeadingFrame};

/// The heading information of `criterion`'s frame when a heading search is
/// asked for (`sigma_deg > 0`).
pub(crate) fn heading_frame<'a>(criterion: &'a dyn Criterion) -> Option<HeadingFrame<'a>> {
    criterion.frame()?.heading.filter(|h| h.sigma_deg > 0.0 && h.sigma_deg.is_finite())
}

/// `f` on the criterion with the heading `offset_deg` from the INS heading,
/// and the evaluations made on a rebuilt criterion (0 at offset 0, where
/// `criterion` itself is used and counts its own); `None` where the
/// criterion cannot be rebuilt.
pub(crate) fn at_heading<R>(
    criterion: &dyn Criterion,
    heading: &HeadingFrame<'_>,
    offset_deg: f64,
    f: impl FnOnce(&dyn Criterion) -> R,
) -> Option<(R, u64)> {
    if offset_deg == 0.0 {
        return Some((f(criterion), 0));
    }
    let scan = heading.scan_at(offset_deg);
    let rotated = criterion.on_scan(&scan)?;
    let r = f(&*rotated);
    Some((r, rotated.evaluations()))
}

/// The heading offsets `k resolution`, `|k| <= floor(window / resolution)`,
/// in the order a search visits them: 0, then -1, +1, -2, +2, ... steps.
pub(crate) fn heading_lattice(window_deg: f64, resolution_deg: f64) -> Vec<f64> {
    let n = (window_deg / resolution_deg).floor() as i64;
    let mut v = vec![0.0];
    for k in 1..=n {
        v.push(-(k as f64) * resolution_deg);
        v.push(k as f64 * resolution_deg);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::{CriterionKind, DropoutPolicy};
    use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

    #[test]
    fn a_rotated_criterion_sees_the_true_heading_and_counts_its_evaluations() {
        let map = TerrainSpec::default().build().unwrap();
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let truth = Pose::reference();
        let ins = Pose { azimuth_deg: truth.azimuth_deg + 1.5, ..truth };
        let measured = scanner.prepare(&truth).ranges(&map, truth.position());
        let scan = scanner.prepare(&ins);
        for kind in [CriterionKind::Range, CriterionKind::Height] {
            let h = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 1.0 };
            let c = kind.build_with_heading(&map, &scan, &measured, truth.z_in, DropoutPolicy::MeanScaled, h);
            let h = heading_frame(&*c).unwrap();
            let xy = [truth.x_in, truth.y_in];
            let (at_ins, n0) = at_heading(&*c, &h, 0.0, |c| c.value(xy).phi).unwrap();
            let (at_truth, n1) = at_heading(&*c, &h, -1.5, |c| (c.value(xy).phi, c.value(xy).phi)).unwrap();
            assert_eq!((n0, n1), (0, 2));
            assert!(at_ins > 1.0, "{kind:?}: {at_ins}");
            assert!(at_truth.0 < 1e-9, "{kind:?}: {at_truth:?}");
            // Without a sigma there is no heading search.
            let h0 = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 0.0 };
            let c0 = kind.build_with_heading(&map, &scan, &measured, truth.z_in, DropoutPolicy::MeanScaled, h0);
            assert!(heading_frame(&*c0).is_none());
        }
        assert_eq!(heading_lattice(1.0, 0.5), vec![0.0, -0.5, 0.5, -1.0, 1.0]);
    }

    /// Every estimator registered as estimating heading finds a 1 degree
    /// INS heading error (noise-free, height criterion; a filter's posterior
    /// holds it), and the others leave the heading alone.
    #[test]
    fn every_heading_estimator_finds_the_heading_error() {
        // Not the thesis rings: a rotation about their centre leaves them
        // unchanged, so heading trades against position along a valley.
        let map = TerrainSpec::parse("fbm").unwrap().build().unwrap();
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let truth = Pose::reference();
        let ins = Pose { azimuth_deg: truth.azimuth_deg + 1.0, ..truth };
        let measured = scanner.prepare(&truth).ranges(&map, truth.position());
        let scan = scanner.prepare(&ins);
        let h = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 1.0 };
        let start = [truth.x_in + 2.0, truth.y_in - 1.0];
        let mut tested = Vec::new();
        for entry in crate::registry() {
            let c = CriterionKind::Height.build_with_heading(
                &map,
                &scan,
                &measured,
                truth.z_in,
                DropoutPolicy::MeanScaled,
                h,
            );
            let estimator = (entry.default)().build().unwrap();
            let e = estimator.estimate(&crate::SearchInput { criterion: &*c, start, sigma_in: 4.0, seed: 2 }).unwrap();
            if !entry.heading {
                assert_eq!(e.heading, None, "{}", entry.name);
                if entry.name == "coarse-to-fine" {
                    // It also counts its evaluations of the strided subset's criterion.
                    assert!(e.evaluations + e.check_evaluations > c.evaluations(), "{}", entry.name);
                } else {
                    assert_eq!(e.evaluations + e.check_evaluations, c.evaluations(), "{}", entry.name);
                }
                continue;
            }
            // Evaluations on the rebuilt criteria come on top of the base criterion's.
            assert!(e.evaluations + e.check_evaluations > c.evaluations(), "{}", entry.name);
            tested.push(entry.name);
            let offset = e.heading.unwrap_or_else(|| panic!("{}: no heading", entry.name)).offset_deg;
            let error = [e.position[0] - truth.x_in, e.position[1] - truth.y_in];
            if entry.sequential {
                // A filter's posterior (under its noise model, which this
                // noise-free frame beats) holds the truth: one frame trades
                // heading against position along a shallow valley.
                let var = e.heading.unwrap().variance_deg2.unwrap();
                assert!(var < 1.0, "{}: the heading variance {var} is no better than the prior", entry.name);
                assert!((offset + 1.0).abs() < 3.0 * var.sqrt(), "{}: heading offset {offset}, var {var}", entry.name);
                let nees = crate::uncertainty::nees(error, e.covariance.unwrap()).unwrap();
                assert!(nees < 13.8, "{}: error {error:?}, NEES {nees}", entry.name);
            } else {
                assert!((offset + 1.0).abs() < 0.1, "{}: heading offset {offset}", entry.name);
                assert!(error[0].hypot(error[1]) < 0.5, "{}: error {error:?}", entry.name);
            }
        }
        for name in ["branch-and-bound", "exhaustive", "nelder-mead", "particle"] {
            assert!(tested.contains(&name), "{tested:?}");
        }
    }
}
