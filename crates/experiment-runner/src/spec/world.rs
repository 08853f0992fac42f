//! `[world]`: the scanner and the range noise, shared by every kind.

use super::Parsed;
use serde::{Deserialize, Serialize};
use terrain_sim::{NoiseKind, RangeNoise, RangeVariance, Ranging, ScanPattern, Scanner};

/// The simulated scanner and its noise.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Scan pattern: `thesis`, `erim` or `rect:...`.
    #[serde(default = "thesis")]
    pub pattern: Parsed<ScanPattern>,
    /// Ranging: `march`, `exact`, `exact-bilinear`.
    #[serde(default)]
    pub ranging: Ranging,
    /// Noise: `none`, `gaussian`, `listing`.
    #[serde(default)]
    pub noise: NoiseKind,
    /// Range-variance constants: `listing` or `text`.
    #[serde(default = "listing")]
    pub noise_constants: Parsed<RangeVariance>,
    /// Quantize ranges to 1.5 in.
    #[serde(default)]
    pub quantize: bool,
}

fn thesis() -> Parsed<ScanPattern> {
    Parsed { text: "thesis".into(), value: ScanPattern::thesis() }
}

fn listing() -> Parsed<RangeVariance> {
    Parsed { text: "listing".into(), value: RangeVariance::LISTING }
}

impl Default for WorldSpec {
    fn default() -> Self {
        WorldSpec {
            pattern: thesis(),
            ranging: Ranging::March,
            noise: NoiseKind::Gaussian,
            noise_constants: listing(),
            quantize: false,
        }
    }
}

impl WorldSpec {
    /// The scanner (default maximum range).
    pub fn scanner(&self) -> Scanner {
        Scanner::new(self.pattern.value.clone(), self.ranging)
    }

    /// The range noise of measured frames.
    pub fn noise(&self) -> RangeNoise {
        RangeNoise {
            kind: self.noise,
            variance: self.noise_constants.value,
            quantize_in: self.quantize.then_some(terrain_sim::noise::ERIM_RANGE_RESOLUTION_IN),
        }
    }
}
