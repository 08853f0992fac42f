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
