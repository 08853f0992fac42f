//! Resource limits on what an input can ask for, in one place: checked
//! before anything is allocated or written, and named in the message.
//! (Terrain grids have theirs in `terrain_sim`: `MAX_TERRAIN_CELLS`, and
//! lengths `terrain_sim::MAX_LENGTH_IN`.)

use anyhow::{bail, Result};

/// The most units of work (trials, walker runs) one experiment may have.
pub const MAX_UNITS: u64 = 1_000_000;

/// The most rows one experiment's table may have (units x rows per unit).
pub const MAX_ROWS: u64 = 10_000_000;

/// The most worker threads `--threads` may ask for.
pub const MAX_THREADS: usize = 4096;

/// The most values one list of an experiment file (`sigmas_in`,
/// `offsets_in`, `terrains`, ...) may have.
pub const MAX_LIST: usize = 10_000;

/// The most scans (frames) a walker or a trial may fuse.
pub const MAX_SCANS: u64 = 10_000;

/// The most beams a plan may cast while it prepares its poses (each pose's
/// footprint check and the scans of a map built at it), summed over
/// terrains: checked before any pose is sampled.
pub const MAX_PREPARED_BEAMS: u128 = 100_000_000;

/// The most map cells a plan may hold for its poses (one stored map per
/// pose and terrain, 8 bytes a cell): 1 GB.
pub const MAX_PREPARED_CELLS: u128 = 125_000_000;

/// Checks what preparing `poses` poses on a terrain of `cells` cells costs:
/// `beams` beams cast per pose (its footprint and any map built there) and
/// one stored map of `cells` cells per pose; `how` names the terrain. Sums
/// over terrains are checked by calling it with the running totals.
pub fn check_preparation(poses: u128, beams: u128, cells: u128, how: &str) -> Result<()> {
    let cast = poses.saturating_mul(beams);
    if cast > MAX_PREPARED_BEAMS {
        bail!(
            "preparing the poses casts {cast} beams ({poses} poses x {beams} beams{how}), more than the limit of {MAX_PREPARED_BEAMS}; sample fewer poses or use a smaller pattern"
        );
    }
    let held = poses.saturating_mul(cells);
    if held > MAX_PREPARED_CELLS {
        bail!(
            "the poses' stored maps hold {held} cells ({poses} poses x {cells} cells{how}), more than the limit of {MAX_PREPARED_CELLS}; sample fewer poses or use a smaller terrain"
        );
    }
    Ok(())
}

/// Checks the size of a plan: `units` units of `rows_per_unit` rows each;
/// `how` says where the count comes from (`1 terrain x 2 sigmas x ...`).
pub fn check_units(units: u128, rows_per_unit: u128, how: &str) -> Result<()> {
    let how = if how.is_empty() { String::new() } else { format!(" ({how})") };
    if units > u128::from(MAX_UNITS) {
        bail!(
            "the experiment has {units} units of work{how}, more than the limit of {MAX_UNITS}; split it into several experiments"
        );
    }
    let rows = units.saturating_mul(rows_per_unit);
    if rows > u128::from(MAX_ROWS) {
        bail!(
            "the experiment would write {rows} rows ({units} units x {rows_per_unit}){how}, more than the limit of {MAX_ROWS}; split it into several experiments"
        );
    }
    Ok(())
}

/// Checks that length `what` (inches) is within +-[`terrain_sim::MAX_LENGTH_IN`].
pub fn check_length(what: &str, v: f64) -> Result<()> {
    if v.is_nan() || v.abs() > terrain_sim::MAX_LENGTH_IN {
        bail!("`{what}` = {v:e}: must be within +-{:e} inches", terrain_sim::MAX_LENGTH_IN);
    }
    Ok(())
}

/// Checks that `estimator` can search at `sigma_in` within its limits
/// (the points of an exhaustive window; branch-and-bound shares its
/// lattices), before anything runs.
pub fn check_estimator_at(label: &str, estimator: &estimators::EstimatorConfig, sigma_in: f64) -> Result<()> {
    use estimators::exhaustive::ExhaustiveParams;
    use estimators::EstimatorConfig as C;
    let window = match estimator {
        C::Exhaustive(p) => p.clone(),
        C::BranchAndBound(p) => ExhaustiveParams {
            window_scale: p.window_scale,
            resolution_in: p.resolution_in,
            refine_in: p.refine_in,
            max_points: p.max_points,
            heading_window_scale: p.heading_window_scale,
            heading_resolution_deg: p.heading_resolution_deg,
        },
        _ => return Ok(()),
    };
    window
        .check_sigma(sigma_in)
        .map_err(|e| anyhow::anyhow!("{label}: estimator `{}`: parameter `{}` {}", estimator.name(), e.param, e.rule))
}

/// Checks `--threads`.
pub fn check_threads(threads: usize) -> Result<()> {
    if threads == 0 {
        bail!("--threads 0: must be at least 1");
    }
    if threads > MAX_THREADS {
        bail!("--threads {threads}: must be at most {MAX_THREADS}");
    }
    Ok(())
}

/// Checks the length of list `what`.
pub fn check_list(what: &str, len: usize) -> Result<()> {
    if len > MAX_LIST {
        bail!("`{what}` has {len} values, more than the limit of {MAX_LIST}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_named_in_the_messages() {
        assert!(check_units(1_000_000, 10, "").is_ok());
        let e = check_units(1_000_001, 1, "1 x 1000001").unwrap_err().to_string();
        assert!(e.contains("1000001") && e.contains("limit of 1000000") && e.contains("(1 x 1000001)"), "{e}");
        let e = check_units(1000, 100_000, "").unwrap_err().to_string();
        assert!(e.contains("100000000 rows") && e.contains("limit of 10000000"), "{e}");
        assert!(check_units(u128::MAX, u128::MAX, "").is_err());
        assert!(check_threads(4000).is_ok());
        assert!(check_threads(100_000).unwrap_err().to_string().contains("at most 4096"));
        assert!(check_threads(0).is_err());
        assert!(check_preparation(16, 385 * 2, 1 << 16, "").is_ok());
        let e = check_preparation(100_000, 16_384, 1, " on terrain t").unwrap_err().to_string();
        assert!(e.contains("1638400000 beams") && e.contains("on terrain t"), "{e}");
        let e = check_preparation(100_000, 385, 1 << 14, "").unwrap_err().to_string();
        assert!(e.contains("stored maps") && e.contains("limit of 125000000"), "{e}");
        assert!(check_list("offsets_in", 1_000_000).unwrap_err().to_string().contains("limit of 10000"));
    }
}
