//! What a claim measures ([`Metric`]): its own module, so that results can
//! name a metric's unit without the schema.

use serde::{Deserialize, Serialize};

/// What a claim measures. Lock-in: `lock-rate` (locked-in fraction after
/// `scan`, Wilson 95% interval), `stay-rate` (fraction whose final estimate
/// is the INS position, Wilson), `median-error` (median error norm after
/// `scan`, inches, bootstrap interval), `radius50` (the offset magnitude at
/// which the lock-in rate first falls below 50%, interpolated, bootstrap
/// interval), `rate-ratio` (the lock-in rate of the selection over that of
/// the same selection at `versus_sigma_in`; bootstrap interval, over poses
/// when there are enough, else over trials within each selection).
/// Mapping (means over runs, t interval): `cell-error` (signed
/// filtered error at `cell` after `scan`), `cell-abs-error`,
/// `mean-abs-cell-error` (|error| averaged over the tracked cells),
/// `raw-sd` (raw altitude scatter over all scans of a run), `map-bias`,
/// `map-rms`, `position-error` (believed minus true position after `scan`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// Locked-in fraction.
    LockRate,
    /// Fraction that never left the INS position.
    StayRate,
    /// Median error norm.
    MedianError,
    /// 50% lock-in radius.
    Radius50,
    /// Lock-in rate over the rate at another sigma.
    RateRatio,
    /// Signed cell error.
    CellError,
    /// Absolute cell error.
    CellAbsError,
    /// Mean absolute error over the tracked cells.
    MeanAbsCellError,
    /// Raw altitude scatter.
    RawSd,
    /// Map bias.
    MapBias,
    /// Map rms error.
    MapRms,
    /// Position error of the believed pose.
    PositionError,
}

impl Metric {
    /// The kebab-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Metric::LockRate => "lock-rate",
            Metric::StayRate => "stay-rate",
            Metric::MedianError => "median-error",
            Metric::Radius50 => "radius50",
            Metric::RateRatio => "rate-ratio",
            Metric::CellError => "cell-error",
            Metric::CellAbsError => "cell-abs-error",
            Metric::MeanAbsCellError => "mean-abs-cell-error",
            Metric::RawSd => "raw-sd",
            Metric::MapBias => "map-bias",
            Metric::MapRms => "map-rms",
            Metric::PositionError => "position-error",
        }
    }

    /// Whether the metric applies to lock-in sweeps (else to mapping runs).
    pub fn is_lockin(&self) -> bool {
        matches!(self, Metric::LockRate | Metric::StayRate | Metric::MedianError | Metric::Radius50 | Metric::RateRatio)
    }

    /// The unit of a figure that is not a rate: ` in`, or nothing for a ratio.
    pub fn unit(&self) -> &'static str {
        if *self == Metric::RateRatio {
            ""
        } else {
            " in"
        }
    }

    /// The unit of a metric by name (as [`crate::ClaimResult`] stores it).
    pub fn unit_of(name: &str) -> &'static str {
        if name == Metric::RateRatio.name() {
            ""
        } else {
            " in"
        }
    }

    /// Whether the value is a fraction (shown as a percentage).
    pub fn is_rate(&self) -> bool {
        matches!(self, Metric::LockRate | Metric::StayRate)
    }
}
