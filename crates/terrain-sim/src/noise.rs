//! Range noise (SPEC section 6, Eqs. 4.7-4.11):
//! `sigma_scan^2 = sigma0^2 + sigma1^2 R^2`, `R_measured = R + n sigma_scan`.
//!
//! - [`NoiseKind::Gaussian`]: n from rand_distr's `StandardNormal` on a
//!   ChaCha8 stream; frame `f` of seed `s` uses `ChaCha8Rng::seed_from_u64(s)`
//!   with stream `f`, one draw per beam in pattern order (dropouts included,
//!   so a beam's noise does not depend on other beams' dropouts).
//! - [`NoiseKind::Listing`]: the listing's `noise()` with 32-bit state,
//!   called 3 times per beam and frame as the listing calls it.
//! - [`NoiseKind::None`].

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The ERIM's range resolution, 0.125 ft.
pub const ERIM_RANGE_RESOLUTION_IN: f64 = 1.5;

/// The range-variance model `sigma_scan^2 = sigma0_sq + sigma1_sq R^2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeVariance {
    /// sigma0^2, square inches.
    pub sigma0_sq: f64,
    /// sigma1^2, dimensionless (per square inch of range).
    pub sigma1_sq: f64,
}

impl RangeVariance {
    /// The listing's constants (line 1341): 0.02 and 0.0001. The default.
    pub const LISTING: RangeVariance = RangeVariance { sigma0_sq: 0.02, sigma1_sq: 0.0001 };
    /// The text's constants (Eq. 4.9): 0.02 and 0.04.
    pub const TEXT: RangeVariance = RangeVariance { sigma0_sq: 0.02, sigma1_sq: 0.04 };

    /// `sigma_scan^2` at range `r_in`.
    #[inline]
    pub fn variance(&self, r_in: f64) -> f64 {
        self.sigma0_sq + self.sigma1_sq * r_in * r_in
    }

    /// Parses `listing` or `text`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "listing" => Ok(Self::LISTING),
            "text" => Ok(Self::TEXT),
            _ => Err(format!("unknown range-variance constants `{text}`; valid: listing, text")),
        }
    }
}

impl Default for RangeVariance {
    fn default() -> Self {
        Self::LISTING
    }
}

/// Which generator draws n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseKind {
    /// Noise-free ranges.
    None,
    /// Seeded standard normal draws (the default).
    #[default]
    Gaussian,
    /// The listing's `noise()` (a sum of 12 poor uniforms, 49-call cycle).
    Listing,
}

/// Names `--noise` accepts.
pub const NOISE_NAMES: &[&str] = &["none", "gaussian", "listing"];

impl NoiseKind {
    /// Parses `none`, `gaussian` or `listing`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "none" => Ok(NoiseKind::None),
            "gaussian" => Ok(NoiseKind::Gaussian),
            "listing" => Ok(NoiseKind::Listing),
            _ => Err(format!("unknown noise `{text}`; valid noise models: {}", NOISE_NAMES.join(", "))),
        }
    }

    /// The name `parse` accepts.
    pub fn name(&self) -> &'static str {
        match self {
            NoiseKind::None => "none",
            NoiseKind::Gaussian => "gaussian",
            NoiseKind::Listing => "listing",
        }
    }
}

/// The listing's `noise()` generator with its 32-bit float state `seed3`.
///
/// `seed = (seed3 + 3.141634)^2` is evaluated in double and rounded to
/// float when stored; `seed3 = seed - (int)seed`; the call returns
/// `0.5 * sum_{12} (2 seed3 - 1)` accumulated in float.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ListingNoise {
    seed3: f32,
}

impl ListingNoise {
    /// The listing's initial state, `seed3 = 0`.
    pub fn new() -> Self {
        ListingNoise { seed3: 0.0 }
    }

    /// One call of `noise()`.
    pub fn next_value(&mut self) -> f32 {
        let mut xx: f32 = 0.0;
        for _ in 0..12 {
            let s = f64::from(self.seed3) + 3.141634;
            let seed = (s * s) as f32;
            let seed1 = seed as i32;
            self.seed3 = seed - seed1 as f32;
            let x: f32 = 2.0 * self.seed3 - 1.0;
            xx += x;
        }
        0.5 * xx
    }

    /// The generator after `calls` calls from the initial state.
    pub fn after_calls(calls: u64) -> Self {
        let mut g = Self::new();
        for _ in 0..calls {
            g.next_value();
        }
        g
    }
}

/// The noise applied to a frame of ranges.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeNoise {
    /// Which generator.
    pub kind: NoiseKind,
    /// The variance model.
    pub variance: RangeVariance,
    /// Round measured ranges to this resolution (e.g. 1.5 in), if set.
    pub quantize_in: Option<f64>,
}

impl Default for RangeNoise {
    fn default() -> Self {
        RangeNoise { kind: NoiseKind::Gaussian, variance: RangeVariance::LISTING, quantize_in: None }
    }
}

impl RangeNoise {
    /// Noise of a kind with the listing's variance and no quantization.
    pub fn of_kind(kind: NoiseKind) -> Self {
        RangeNoise { kind, ..Default::default() }
    }

    /// Adds frame `frame_index`'s noise to noise-free `ranges` in place
    /// (dropouts stay dropouts). For `Gaussian` the stream is derived from
    /// `seed` and `frame_index`; for `Listing` the generator is advanced
    /// `3 * beams * frame_index` calls from `seed3 = 0` (`seed` unused), and
    /// beam b (0-based) of the frame uses the second of its two calls.
    pub fn apply(&self, ranges: &mut [Option<f64>], seed: u64, frame_index: u64) {
        match self.kind {
            NoiseKind::None => {}
            NoiseKind::Gaussian => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(frame_index);
                for r in ranges.iter_mut() {
                    let n: f64 = rng.sample(StandardNormal);
                    if let Some(v) = r {
                        *v += n * self.variance.variance(*v).sqrt();
                    }
                }
            }
            NoiseKind::Listing => {
                let mut g = ListingNoise::after_calls(3 * ranges.len() as u64 * frame_index);
                for r in ranges.iter_mut() {
                    g.next_value();
                    let n = f64::from(g.next_value());
                    if let Some(v) = r {
                        // sigscan is a float in the listing.
                        let sigscan = (self.variance.variance(*v) as f32).sqrt();
                        *v += n * f64::from(sigscan);
                    }
                }
            }
        }
        if let Some(q) = self.quantize_in.filter(|q| *q > 0.0) {
            for v in ranges.iter_mut().flatten() {
                *v = (*v / q).round() * q;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listing_noise_repeats_every_49_calls() {
        let mut g = ListingNoise::new();
        let first: Vec<f32> = (0..200).map(|_| g.next_value()).collect();
        // Find the eventual period: the state cycles, so values do too.
        let tail = &first[100..];
        let period = (1..100).find(|&p| tail.iter().zip(&tail[p..]).all(|(a, b)| a == b)).unwrap();
        assert_eq!(period, 49);
    }

    #[test]
    fn listing_noise_is_reproducible_and_bounded() {
        let a: Vec<f32> = {
            let mut g = ListingNoise::new();
            (0..10).map(|_| g.next_value()).collect()
        };
        let mut g = ListingNoise::after_calls(5);
        assert_eq!(g.next_value(), a[5]);
        assert!(a.iter().all(|v| v.abs() <= 6.0));
    }

    #[test]
    fn gaussian_sample_variance_matches_sigma_scan() {
        // 200 frames x 385 beams at R = 200 in: sigma_scan^2 = 0.02 + 4 = 4.02.
        let noise = RangeNoise::default();
        let mut devs = Vec::new();
        for f in 0..200 {
            let mut r = vec![Some(200.0); 385];
            noise.apply(&mut r, 7, f);
            devs.extend(r.iter().map(|v| v.unwrap() - 200.0));
        }
        let n = devs.len() as f64;
        let mean = devs.iter().sum::<f64>() / n;
        let var = devs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // 77,000 draws: the sample variance's relative sd is sqrt(2/n) = 0.5%.
        assert!((var / 4.02 - 1.0).abs() < 0.03, "variance {var}");
        assert!(mean.abs() < 0.05, "mean {mean}");
    }

    #[test]
    fn gaussian_frames_are_seeded_and_independent() {
        let noise = RangeNoise::default();
        let draw = |seed, frame| {
            let mut r = vec![Some(100.0); 10];
            noise.apply(&mut r, seed, frame);
            r
        };
        assert_eq!(draw(1, 3), draw(1, 3));
        assert_ne!(draw(1, 3), draw(1, 4));
        assert_ne!(draw(1, 3), draw(2, 3));
    }

    #[test]
    fn dropouts_stay_dropouts_and_quantization_rounds() {
        let noise = RangeNoise { quantize_in: Some(ERIM_RANGE_RESOLUTION_IN), ..Default::default() };
        let mut r = vec![None, Some(100.2), Some(250.0)];
        noise.apply(&mut r, 1, 0);
        assert_eq!(r[0], None);
        for v in r.iter().flatten() {
            assert!((v / 1.5 - (v / 1.5).round()).abs() < 1e-12);
        }
    }

    #[test]
    fn listing_kind_uses_the_second_call_per_beam_and_repeats_every_seven_frames() {
        let noise = RangeNoise::of_kind(NoiseKind::Listing);
        let mut r = vec![Some(0.0); 385];
        noise.apply(&mut r, 0, 0);
        let mut g = ListingNoise::new();
        g.next_value();
        let second = f64::from(g.next_value()) * f64::from((0.02f64 as f32).sqrt());
        assert!((r[0].unwrap() - second).abs() < 1e-12);
        // 1155 calls per frame; 1155 * 7 = 8085 = 165 * 49.
        let frame = |f| {
            let mut r = vec![Some(100.0); 385];
            noise.apply(&mut r, 0, f);
            r
        };
        assert_eq!(frame(1), frame(8));
        assert_ne!(frame(1), frame(2));
    }
}
