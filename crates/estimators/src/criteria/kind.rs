//! Which criterion to build ([`CriterionKind`]) and how the range criterion
//! counts dropouts ([`DropoutPolicy`]), as experiment files and the command
//! line name them.

use super::{Framed, HeightCriterion, RangeCriterion};
use crate::core::{Criterion, FrameView, HeadingFrame, ResidualKind};
use serde::{Deserialize, Serialize};
use terrain_sim::{PreparedScan, Terrain};

/// How the `range` criterion counts a beam when the measurement, the
/// prediction or both are dropouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum DropoutPolicy {
    /// Only beams present on both sides count, and Phi is scaled by
    /// `beams_in_frame / beams_used` so that losing beams does not lower Phi
    /// (the default).
    #[default]
    MeanScaled,
    /// The thesis's plain sum over beams present on both sides.
    PlainSum,
}

/// Which criterion to build, as experiment files and `--criterion` name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CriterionKind {
    /// Eq. 3.10: re-range the stored map from the hypothesised position.
    #[default]
    Range,
    /// Measured ranges turned into points at the hypothesised position,
    /// compared with the bilinearly interpolated map.
    Height,
}

impl CriterionKind {
    /// Parses `range` or `height`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "range" => Ok(CriterionKind::Range),
            "height" => Ok(CriterionKind::Height),
            _ => Err(format!("unknown criterion `{text}`; valid criteria: range, height")),
        }
    }

    /// The name `parse` accepts.
    pub fn name(&self) -> &'static str {
        match self {
            CriterionKind::Range => "range",
            CriterionKind::Height => "height",
        }
    }

    /// Builds the criterion for one frame: the stored `map`, the scanner's
    /// beams for the known attitude (`scan`, whose ranging method the range
    /// criterion re-ranges with), the `measured` ranges and the vehicle's
    /// known `z_in`.
    ///
    /// The criterion is the [`RangeCriterion`] or [`HeightCriterion`] (Phi
    /// bit for bit) wrapped in a [`Framed`], which also exposes the frame
    /// ([`Criterion::frame`], [`Criterion::beam_residuals`],
    /// [`Criterion::on_scan`]) to the estimators that need more than Phi.
    pub fn build<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
    ) -> Box<dyn Criterion + 'a> {
        self.build_framed(map, scan, measured, z_in, dropouts, None)
    }

    /// As [`build`](CriterionKind::build), with what a heading search needs
    /// ([`HeadingFrame`]: the scanner, the INS attitude `scan` was prepared
    /// with, and the INS heading sigma). Estimators that estimate heading
    /// search it when `heading.sigma_deg > 0`; the others ignore it.
    ///
    /// ```
    /// use estimators::{CriterionKind, DropoutPolicy, HeadingFrame};
    /// use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
    /// let map = TerrainSpec::default().build().unwrap();
    /// let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
    /// let truth = Pose::reference();
    /// // The INS believes the heading is 2 degrees more than it is.
    /// let ins = Pose { azimuth_deg: truth.azimuth_deg + 2.0, ..truth };
    /// let measured = scanner.prepare(&truth).ranges(&map, truth.position());
    /// let scan = scanner.prepare(&ins);
    /// let heading = HeadingFrame { scanner: &scanner, attitude: ins, sigma_deg: 1.5 };
    /// let c = CriterionKind::Height.build_with_heading(&map, &scan, &measured, truth.z_in, DropoutPolicy::MeanScaled, heading);
    /// assert_eq!(c.frame().unwrap().heading.unwrap().sigma_deg, 1.5);
    /// ```
    pub fn build_with_heading<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
        heading: HeadingFrame<'a>,
    ) -> Box<dyn Criterion + 'a> {
        self.build_framed(map, scan, measured, z_in, dropouts, Some(heading))
    }

    /// As [`build`](CriterionKind::build), with Phi summed over blocks of
    /// beams in parallel ([`RangeCriterion::in_parallel`],
    /// [`HeightCriterion::in_parallel`]): the same value for any number of
    /// threads, equal to the serial one to rounding but not bit for bit. For
    /// a correction that is the unit of work, such as a walking vehicle's.
    pub fn build_in_parallel<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
    ) -> Box<dyn Criterion + 'a> {
        let view = FrameView::new(map, scan, measured, z_in, self.residual_kind());
        match self {
            CriterionKind::Range => {
                let inner = RangeCriterion::new(map, scan, measured, z_in, dropouts).in_parallel();
                Box::new(Framed::new(inner, view, *self, dropouts))
            }
            CriterionKind::Height => {
                let inner = HeightCriterion::new(map, scan, measured, z_in).in_parallel();
                Box::new(Framed::new(inner, view, *self, dropouts))
            }
        }
    }

    pub(crate) fn build_framed<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
        heading: Option<HeadingFrame<'a>>,
    ) -> Box<dyn Criterion + 'a> {
        let view = FrameView::new(map, scan, measured, z_in, self.residual_kind()).with_heading(heading);
        match self {
            CriterionKind::Range => {
                let inner = RangeCriterion::new(map, scan, measured, z_in, dropouts);
                Box::new(Framed::new(inner, view, *self, dropouts))
            }
            CriterionKind::Height => {
                let inner = HeightCriterion::new(map, scan, measured, z_in);
                Box::new(Framed::new(inner, view, *self, dropouts))
            }
        }
    }

    /// The residual this criterion forms.
    pub fn residual_kind(&self) -> ResidualKind {
        match self {
            CriterionKind::Range => ResidualKind::Range,
            CriterionKind::Height => ResidualKind::Height,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};

    /// The parallel criteria give the same Phi, bit for bit, on 1, 2 and 3
    /// threads, equal to the serial Phi to rounding, on a noisy ERIM frame
    /// with dropouts; `value_at_most` evaluates in full.
    #[test]
    fn the_parallel_value_is_the_same_for_any_thread_count() {
        let map = TerrainSpec::default().build().unwrap();
        let pose = Pose::reference();
        for (kind, ranging) in [(CriterionKind::Height, Ranging::March), (CriterionKind::Range, Ranging::Exact)] {
            let scan = Scanner::new(ScanPattern::erim(), ranging).prepare(&pose);
            let mut measured =
                Scanner::new(ScanPattern::erim(), ranging).measure(&map, &pose, &RangeNoise::default(), 3, 0);
            measured.iter_mut().step_by(11).for_each(|m| *m = None);
            let serial = kind.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
            let parallel = kind.build_in_parallel(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
            let points: Vec<[f64; 2]> =
                (0..6).map(|i| [pose.x_in + 3.3 * i as f64 - 8.0, pose.y_in - 2.1 * i as f64 + 5.0]).collect();
            let on = |threads: usize| -> Vec<(u64, usize)> {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                // A criterion is not Sync (it counts evaluations): build one in the pool.
                pool.install(|| {
                    let c = kind.build_in_parallel(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
                    points
                        .iter()
                        .map(|&xy| {
                            let e = c.value(xy);
                            (e.phi.to_bits(), e.beams)
                        })
                        .collect()
                })
            };
            let one = on(1);
            assert_eq!(one, on(2), "{kind:?}");
            assert_eq!(one, on(3), "{kind:?}");
            let mut differ = 0;
            for (&xy, &(bits, beams)) in points.iter().zip(&one) {
                let s = serial.value(xy);
                let p = f64::from_bits(bits);
                assert_eq!(beams, s.beams);
                assert!((p - s.phi).abs() <= 1e-12 * s.phi, "{kind:?} {xy:?}: {p} against {}", s.phi);
                differ += usize::from(p.to_bits() != s.phi.to_bits());
                assert_eq!(parallel.value_at_most(xy, 0.0).map(|e| e.phi.to_bits()), Some(bits));
            }
            // Not a copy of the serial sum: its grouping shows in the last bits somewhere.
            assert!(differ > 0, "{kind:?}: every parallel Phi has the serial bits");
        }
    }
}
