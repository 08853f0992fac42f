//! # elevation-map
//!
//! A per-cell Kalman altitude map fused from optical-radar frames, after
//! Rickenbach (1987), Chapter III D and Chapter IV C (SPEC section 7). Every
//! cell of a terrain's grid holds an altitude estimate `zhat`, its variance
//! `P` and an update count; a beam's measurement is the altitude `-z` of its
//! tip computed with the measured range at the pose the map *believes*, and
//! it goes to the cell under that tip (floor rounding):
//! `K = P/(P+R)`, `zhat += K (z - zhat)`, `P = R P/(R+P)`.
//!
//! Units are inches and square inches; world x forward, y right, z down.
//!
//! | module | what |
//! |---|---|
//! | [`params`] | [`ElevationMapParams`] (builder, serde) -> [`ElevationMapValidParams`] -> [`ElevationMap`] |
//! | [`variance`] | [`VarianceModel`]: `listing`, `text`, `propagated`; [`UnmodelledVariance`] (`walls`: tips across a cell wall; `cells`: a scan's beams in one cell count as one; `floor`: `P` at or above the systematic tip variance); [`GateMode`]; where the text's 0.232 goes |
//! | [`cell`] | [`Cell`] state, [`kalman_update`], [`UpdateOutcome`] |
//! | [`map`] | [`ElevationMap`]: `update` (a frame), `update_cell`, `altitude`, `predict`, `to_terrain` |
//! | [`beams`] | [`FusionBeams`]: a pattern's rays and `sin^2(theta7)` at one attitude |
//! | [`grid`] | [`MapGeometry`]: the terrain's grid and its cell look-up |
//! | [`stats`] | [`ErrorStats`]: bias, rms, max error against a truth terrain; [`ConsistencyStats`]: NEES and the `\|z\| > 2` share, [`nees_band_95`] |
//! | [`export`] | [`ElevationMap::write_csv`]: `row,col,altitude,variance,count`; [`ElevationMap::write_csv_against`] adds the truth, the error and `z` |
//! | [`walker`] | [`run_walker`] / [`run_walker_with`] / [`try_run_walker_with`]: the stationary or moving walker of Chapter V B |
//!
//! ```
//! use elevation_map::{ElevationMapParams, FusionBeams};
//! use terrain_sim::{NoiseKind, Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};
//!
//! let truth = TerrainSpec::default().build().unwrap();
//! let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
//! let pose = Pose::reference();
//! let mut map = ElevationMapParams::listing().build(&truth).unwrap();
//! let beams = FusionBeams::new(&scanner, &pose);
//! for k in 0..4 {
//!     let ranges = scanner.measure(&truth, &pose, &RangeNoise::of_kind(NoiseKind::Gaussian), 7, k);
//!     map.update(&beams, &pose, &ranges).unwrap();
//! }
//! assert!(map.error_stats(&truth).rms_in < 2.0);
//! assert_eq!(map.altitude(0, 0), None, "never observed, not 0");
//! ```
//!
//! # Examples, tests and the bench
//!
//! - `examples/thesis_stationary.rs`: the stationary walker of Chapter V B.1
//!   (8 and 40 scans, listing and Gaussian noise) with the three tracked cells.
//! - `examples/noise_bias.rs`: the 40-scan bias with the listing's noise
//!   generator versus Gaussian noise, and march versus exact ranging.
//! - `tests/`: the Kalman algebra (`kalman_algebra`), unobserved cells, the
//!   propagated variance and the gate through the map (`map_fusion`), the
//!   believed pose (`believed_pose`), bitwise determinism (`determinism`) and
//!   the listing-noise bias (`thesis_noise_bias`), the NEES of a filter fed
//!   its modelled noise and the `walls` term (`consistency`), the `cells` and `floor` terms (`unmodelled_terms`).
//! - `benches/fusion.rs`: one ERIM frame (16,384 beams) and one thesis frame
//!   fused per variance model.
//!
//! # References
//!
//! M. D. Rickenbach, *Correction of Inertial Navigation System Drift Errors
//! for an Autonomous Land Vehicle Using Optical Radar Terrain Data*, M.S.
//! thesis, Naval Postgraduate School, 1987: Eqs. (3.5)-(3.9), (4.12)-(4.15),
//! listing lines 1576-1621.
#![warn(missing_docs)]

pub mod beams;
pub mod cell;
mod error;
pub mod export;
pub mod grid;
pub mod map;
pub mod params;
pub mod stats;
pub mod variance;
pub mod walker;

pub use beams::FusionBeams;
pub use cell::{kalman_update, Cell, UpdateOutcome};
pub use error::{ElevationMapError, ElevationMapParamsError, WalkerError};
pub use export::{MapCsvRow, MapErrorCsvRow};
pub use grid::MapGeometry;
pub use map::{BeamFusion, CellEstimate, ElevationMap, FrameReport, UnobservedCells};
pub use params::{ElevationMapParams, ElevationMapValidParams};
pub use stats::{nees_band_95, ConsistencyStats, ErrorAccumulator, ErrorStats};
pub use variance::{GateMode, UnmodelledVariance, VarianceModel};
pub use walker::{
    run_walker, run_walker_with, try_run_walker_with, FusedTip, ScanContext, ScanCsvRow, TrackedCell, TrackedSample,
    WalkerConfig, WalkerResult,
};
