//! The simulated world every kind builds on: walkers set up from a scanner
//! and noise, and the stored maps lock-in sweeps match against.

use crate::seeds::mix_seed;
use crate::spec::StoredMap;
use anyhow::{anyhow, Result};
use elevation_map::{run_walker, ElevationMap, ElevationMapParams, TrackedCell, VarianceModel, WalkerConfig};
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain};

/// The filter of a variance model: the model's preset (`listing` and `text`
/// as the thesis ran and wrote them, without a gate; `propagated` with the
/// corrected defaults, a 2.5-sigma gate), with `gate` overriding the
/// preset's gate (0 = off).
pub fn map_params(model: VarianceModel, gate: Option<f64>) -> Result<ElevationMapParams> {
    let params = match model {
        VarianceModel::Listing => ElevationMapParams::listing(),
        VarianceModel::Text => ElevationMapParams::text(),
        VarianceModel::Propagated => ElevationMapParams::new(),
    };
    let params = match gate {
        None => params,
        Some(g) => params.gate_sigma((g > 0.0).then_some(g)),
    };
    params.check_ref().map_err(|e| anyhow!("{e}"))?;
    Ok(params)
}

/// A checked walker: `scans` frames from `pose` with `scanner` and `noise`,
/// fused with `map`, recording `cells`.
pub fn walker_config(
    scanner: &Scanner,
    noise: RangeNoise,
    pose: Pose,
    scans: usize,
    map: ElevationMapParams,
    cells: &[TrackedCell],
    seed: u64,
) -> Result<WalkerConfig> {
    let walker = WalkerConfig {
        pattern: scanner.pattern.name().to_string(),
        ranging: scanner.ranging,
        max_range_in: scanner.max_range_in,
        true_pose: pose,
        scans,
        noise,
        seed,
        map,
        tracked: cells.to_vec(),
        ..WalkerConfig::default()
    };
    walker.check().map_err(|e| anyhow!("{e}"))?;
    Ok(walker)
}

/// The filter state of a built stored map (`None` for the truth, the map
/// then being the terrain itself): N stationary scans at the true pose fused
/// with the listing's filter. Its terrain, unobserved cells read as altitude
/// 0 (as the thesis's no-pre-stored-map run initialised them), is what a
/// lock-in trial matches against; with `built:N:fusing` the searches go on
/// fusing into a copy of it. The fusion's noise seed derives from `seed`.
pub fn built_map(
    spec: StoredMap,
    truth: &Terrain,
    scanner: &Scanner,
    noise: &RangeNoise,
    pose: &Pose,
    seed: u64,
) -> Result<Option<ElevationMap>> {
    match spec {
        StoredMap::Truth => Ok(None),
        StoredMap::Built(n) | StoredMap::BuiltFusing(n) => {
            let params = map_params(VarianceModel::Listing, None)?;
            let walker = walker_config(scanner, *noise, *pose, n as usize, params, &[], mix_seed(seed, 0x006d_6170))?;
            let result = run_walker(&walker, truth).map_err(|e| anyhow!("{e}"))?;
            Ok(Some(result.map))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_zero_is_off_and_omitted_keeps_the_preset() {
        let g = |v, gate| map_params(v, gate).unwrap().check_ref().unwrap().gate_sigma();
        assert_eq!(g(VarianceModel::Listing, None), None);
        assert_eq!(g(VarianceModel::Propagated, None), Some(2.5));
        assert_eq!(g(VarianceModel::Propagated, Some(0.0)), None);
        assert_eq!(g(VarianceModel::Listing, Some(3.0)), Some(3.0));
    }
}
