//! The [`Criterion`] trait: what an estimator minimises over `[x, y]`.
//!
//! Implementations live in `crate::criteria` (`range`, Eq. 3.10; `height`).

use serde::{Deserialize, Serialize};
use terrain_sim::{PreparedScan, Terrain};

/// One evaluation of a criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The criterion value; `f64::INFINITY` when no beam is usable there.
    pub phi: f64,
    /// Beams that contributed.
    pub beams: usize,
}

/// A criterion over horizontal positions. Every call of
/// [`value`](Criterion::value) and [`residuals`](Criterion::residuals), and
/// of [`gradient`](Criterion::gradient) where the criterion has an analytic
/// one, is counted in [`evaluations`](Criterion::evaluations); a criterion
/// without one answers `None` at no cost, uncounted.
pub trait Criterion {
    /// `range` or `height`.
    fn name(&self) -> &'static str;

    /// Phi at `xy`.
    fn value(&self, xy: [f64; 2]) -> Evaluation;

    /// The analytic gradient of Phi at `xy`, if the criterion has one.
    fn gradient(&self, xy: [f64; 2]) -> Option<[f64; 2]>;

    /// The residual vector at `xy` (Phi is the sum of their squares under the
    /// criterion's dropout policy), with a fixed length for a given frame so
    /// that Gauss-Newton can use it; unusable beams give 0.
    fn residuals(&self, xy: [f64; 2]) -> Vec<f64>;

    /// Evaluations so far.
    fn evaluations(&self) -> u64;

    /// Whether Phi is piecewise constant in `xy` (blocky map or quantized
    /// march): finite differences then see only jumps.
    fn is_piecewise_constant(&self) -> bool;
}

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
    pub fn build<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
    ) -> Box<dyn Criterion + 'a> {
        match self {
            CriterionKind::Range => Box::new(crate::criteria::RangeCriterion::new(map, scan, measured, z_in, dropouts)),
            CriterionKind::Height => Box::new(crate::criteria::HeightCriterion::new(map, scan, measured, z_in)),
        }
    }
}
