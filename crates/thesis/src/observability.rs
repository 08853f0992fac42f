//! Observability by pose: the Fisher information of one thesis scan for x
//! and y on the bilinear thesis terrain
//! ([`estimators::uncertainty::fisher_information`]), its eigenvalues, the
//! weak direction and the Cramér-Rao bound per axis, so the report can
//! tell an axis the scan cannot see from a search that gets stuck.

use anyhow::{Context, Result};
use estimators::uncertainty::{fisher_information, Information, NoiseModel};
use std::fmt::Write as _;
use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, Terrain, TerrainSpec};

/// The poses of the note: the thesis's reference pose, and (300, -153.125)
/// where the grid search recovers x far more often than y.
pub const POSES: [[f64; 3]; 2] = [[150.0, -303.125, -120.0], [300.0, -153.125, -120.0]];

/// Bound (inches) on an axis's Cramér-Rao standard deviation above which it
/// counts as weakly observed: the default lock-in tolerance.
pub const WEAK_STD_IN: f64 = 3.0;

/// Scans of a lock-in trial in the thesis suite's grid experiment, for the
/// bound after repeated scans.
const SCANS: usize = 8;

/// The Fisher information of one thesis scan from `pose` on `map`, ranged
/// noise-free on the bilinear surface, with the listing's range-noise model.
pub fn scan_information(map: &Terrain, pose: &Pose) -> Information {
    let scan = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear).prepare(pose);
    fisher_information(map, &scan, pose.position(), &NoiseModel::LISTING)
}

/// The observability section of the suite report: one row per pose of
/// [`POSES`], every figure computed here.
pub fn section() -> Result<String> {
    let map = TerrainSpec::default().build().context("the thesis terrain")?;
    let mut s = String::from("### Observability by pose\n\n");
    s += &format!(
        "The Fisher information J of one scan for the horizontal position (thesis scan pattern, noise-free ranges on the bilinear surface, the listing's range-noise model), its eigenvalues, the weak direction (eigenvector of the smaller eigenvalue, degrees from +x toward +y) and the Cramér-Rao standard deviation per axis after 1 and {SCANS} scans. An axis is observable when its bound is below {WEAK_STD_IN} in (the lock-in tolerance); where a search still fails on an observable axis, the search got stuck.\n\n"
    );
    s += "| pose (x, y) | beams | eigenvalues of J (1/in²) | weak direction (deg) | bound sd x, y, 1 scan (in) | bound sd x, y, 8 scans (in) | observed after 1 scan | after 8 scans |\n|---|---:|---|---:|---|---|---|---|\n";
    let mut sentences = Vec::new();
    for p in POSES {
        let pose = Pose::level(p[0], p[1], p[2]);
        let j = scan_information(&map, &pose);
        let d = j.degeneracy(WEAK_STD_IN);
        let one = j.crlb_std_in();
        let many = j.times(SCANS).crlb_std_in();
        let observed = |sd: [f64; 2]| -> Vec<&'static str> {
            [("x", sd[0]), ("y", sd[1])].into_iter().filter(|(_, v)| *v < WEAK_STD_IN).map(|(a, _)| a).collect()
        };
        let words = |axes: &[&str]| match axes.len() {
            2 => "x and y".to_string(),
            1 => format!("{} only", axes[0]),
            _ => "neither".to_string(),
        };
        let (o1, o8) = (observed(one), observed(many));
        let sd = |v: [f64; 2]| {
            let f = |x: f64| if x.is_finite() { format!("{x:.3}") } else { "unbounded".into() };
            format!("{}, {}", f(v[0]), f(v[1]))
        };
        let _ = writeln!(
            s,
            "| ({}, {}) | {} | {:.4}, {:.4} | {:.1} | {} | {} | {} | {} |",
            p[0],
            p[1],
            j.beams,
            d.min_eigenvalue,
            d.max_eigenvalue,
            d.weak_axis_deg(),
            sd(one),
            sd(many),
            words(&o1),
            words(&o8),
        );
        let at = format!("({}, {})", p[0], p[1]);
        let weak_once: Vec<&str> = o8.iter().filter(|a| !o1.contains(a)).copied().collect();
        sentences.push(if o1.len() == 2 {
            format!("at {at} one scan observes both axes, so a search that fails there is stuck, not blind")
        } else if o8.len() == 2 {
            format!(
                "at {at} one scan observes {} only weakly (bound above {WEAK_STD_IN} in) but {SCANS} scans observe both axes: a failure on {} after one scan may be the scan's, one that persists over {SCANS} scans is the search's",
                weak_once.join(" and "),
                weak_once.join(" and ")
            )
        } else {
            format!("at {at} even {SCANS} scans observe {} only: failures on the other axis are the scan's, not the search's", words(&o8))
        });
    }
    let _ = writeln!(s, "\nSo {}.\n", sentences.join("; "));
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::generators::PlaneTerrain;

    #[test]
    fn a_plane_tilted_along_x_has_a_zero_eigenvalue_along_y() {
        let map = PlaneTerrain { slope_x: 0.1, slope_y: 0.0, ..Default::default() }.generate().unwrap();
        let j = scan_information(&map, &Pose::reference());
        assert!(j.beams > 300, "{} beams", j.beams);
        let (lo, hi, weak) = j.eigen();
        assert!(hi > 0.0, "no information at all");
        assert!(lo.abs() <= 1e-12 * hi, "smaller eigenvalue {lo} against {hi}");
        assert!(weak[0].abs() < 1e-9 && (weak[1] - 1.0).abs() < 1e-9, "weak direction {weak:?}");
        let sd = j.crlb_std_in();
        assert!(sd[0].is_finite() && sd[1].is_infinite(), "{sd:?}");
    }

    #[test]
    fn the_thesis_terrain_observes_both_axes_at_the_reference_pose() {
        let map = TerrainSpec::default().build().unwrap();
        let j = scan_information(&map, &Pose::reference());
        assert!(!j.degeneracy(WEAK_STD_IN).degenerate);
        let s = section().unwrap();
        assert!(s.contains("| (300, -153.125) |"), "{s}");
    }
}
