//! # terrain-sim
//!
//! The world driftlock simulates: terrain, the ERIM-like optical radar on a
//! walking vehicle, where its beams meet the ground and how noisy the ranges
//! are. Model: M. D. Rickenbach, *Correction of Inertial Navigation System
//! Drift Errors for an Autonomous Land Vehicle Using Optical Radar Terrain
//! Data*, NPS thesis, 1987; see `SPEC.md` sections 1-6.
//!
//! Units are inches and degrees; world x forward, y right, **z down**
//! (altitude = -z).
//!
//! | module | what |
//! |---|---|
//! | [`terrain`] | [`Terrain`]: height grid, listing look-up, bilinear interpolation, statistics |
//! | [`generators`] | the [`Generator`] trait, `thesis`, `flat`, `plane`, `ridges`, `ripples`, `fbm`, `dem:PATH` ([`DemTerrain`]) and [`TerrainSpec`] naming them |
//! | [`dem`] | ESRI ASCII grids (`.asc`) with NODATA holes and walker-scale options |
//! | [`geometry`] | [`Pose`], the nine-link D-H chain, beams as [`Ray`]s |
//! | [`pattern`] | [`ScanPattern`]: `thesis` (385 beams), `erim` (128 x 128), rectangular |
//! | [`ranging`] | [`Scanner`], [`Ranging`]: `march`, `exact`, `exact-bilinear`; dropouts |
//! | [`noise`] | [`RangeNoise`]: `gaussian`, `listing`, `none`; optional quantization |
//!
//! ```
//! use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
//! let terrain = TerrainSpec::parse("thesis").unwrap().build().unwrap();
//! let scanner = Scanner::new(ScanPattern::thesis(), Ranging::March);
//! let ranges = scanner.ranges(&terrain, &Pose::reference());
//! assert_eq!(ranges.len(), 385);
//! assert!(ranges.iter().all(|r| r.is_some()));
//! ```
#![warn(missing_docs)]

pub mod csv_float;
pub mod dem;
pub mod generators;
pub mod geometry;
pub mod input;
pub mod named;
pub mod noise;
pub mod pattern;
pub mod ranging;
pub mod terrain;

pub use dem::{read_dem, DemError, DemOptions};
pub use generators::{DemTerrain, Generator, GeneratorError, TerrainSpec, TERRAIN_NAMES};
pub use geometry::{BodyFrame, Pose, Ray, MAX_ANGLE_DEG, MAX_LENGTH_IN};
pub use noise::{NoiseKind, RangeNoise, RangeVariance};
pub use pattern::{BeamAngles, ScanPattern};
pub use ranging::{PreparedScan, Ranging, RangingWork, Scanner, DEFAULT_MAX_RANGE_IN};
pub use terrain::{Terrain, TerrainStats, MAX_TERRAIN_CELLS};
