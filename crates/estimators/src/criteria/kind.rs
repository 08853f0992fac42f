//! Which criterion to build ([`CriterionKind`]) and how the range criterion
//! counts dropouts ([`DropoutPolicy`]), as experiment files and the command
//! line name them.

use super::{HeightCriterion, RangeCriterion};
use crate::core::Criterion;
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
    pub fn build<'a>(
        &self,
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        dropouts: DropoutPolicy,
    ) -> Box<dyn Criterion + 'a> {
        match self {
            CriterionKind::Range => Box::new(RangeCriterion::new(map, scan, measured, z_in, dropouts)),
            CriterionKind::Height => Box::new(HeightCriterion::new(map, scan, measured, z_in)),
        }
    }
}
