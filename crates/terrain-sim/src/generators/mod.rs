//! Terrain generators, the [`Generator`] trait they implement and the
//! [`TerrainSpec`] that names one.
//!
//! | name | what | random |
//! |---|---|---|
//! | `thesis` | the listing's concentric rings, rand1..rand4 from its `ran()` | no |
//! | `flat` | constant altitude | no |
//! | `plane` | a tilted plane | no |
//! | `ridges` | periodic straight cosine ridges | no |
//! | `ripples` | a sum of random radial cosines, like the thesis's rings | seed |
//! | `fbm` | fractal Brownian surface (octaves of smooth value noise) | seed |
//! | `dem:PATH` | an ESRI ASCII grid read by the `dem` module ([`DemTerrain`]) | no |
//!
//! Every generator is a params struct implementing [`Generator`] and one
//! line of the `generators!` list in `registry.rs`, which makes its
//! [`TerrainSpec`] variant, its arms of [`TerrainSpec::label`],
//! [`TerrainSpec::set_seed`] and [`TerrainSpec::build`], its entry of
//! [`TERRAIN_NAMES`], [`registry`], [`describe`] and [`terrain_descriptions`].
//!
//! ```
//! use terrain_sim::generators::{describe, Generator, RipplesTerrain};
//! use terrain_sim::TerrainSpec;
//! let mut spec = TerrainSpec::parse("ripples:count=3").unwrap();
//! spec.set_seed(7);
//! assert_eq!(spec, TerrainSpec::Ripples(RipplesTerrain { count: 3, seed: 7, ..Default::default() }));
//! assert_eq!(spec.label(), RipplesTerrain::NAME);
//! let (name, text) = &describe()[4];
//! assert_eq!(name, "ripples");
//! assert!(text.contains("; defaults: ") && text.contains("seed=1"), "{text}");
//! ```

mod dem_terrain;
mod registry;
mod synthetic;
mod thesis;

pub use dem_terrain::DemTerrain;
pub use registry::{
    check_altitudes, describe, names, registry, terrain_descriptions, GeneratorEntry, TerrainSpec, TERRAIN_NAMES,
};
pub use synthetic::{FbmTerrain, FlatTerrain, PlaneTerrain, RidgesTerrain, RipplesTerrain, MAX_FBM_LATTICE_VALUES};
pub use thesis::{ListingRan, ThesisDraws, ThesisTerrain};

use crate::dem::DemError;
use crate::terrain::{Terrain, MAX_TERRAIN_CELLS};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// A terrain generator: a params struct that makes a [`Terrain`].
///
/// The struct is what `NAME:key=value,...` and `{ kind = "NAME", ... }`
/// deserialise into, so it must reject unknown fields
/// (`#[serde(deny_unknown_fields)]`), give every field but a
/// [`POSITIONAL`](Self::POSITIONAL) one a serde default, and serialise
/// every field (its serialised [`Default`] is the list of allowed keys and
/// the `defaults:` of [`describe`]). Register it with one line of the
/// `generators!` list in `registry.rs`; a line whose literal differs from
/// [`NAME`](Self::NAME) does not compile.
pub trait Generator: Default + Clone + PartialEq + Serialize + DeserializeOwned {
    /// The name `--terrain` and `kind = "..."` use: `thesis`, `ripples`, ...
    const NAME: &'static str;
    /// One line for `driftlock list terrains` (the defaults are appended).
    const DESCRIPTION: &'static str;
    /// The field a leading `NAME:VALUE` item fills (`dem:PATH` fills
    /// `path`); `None` when every item is `key=value`.
    const POSITIONAL: Option<&'static str> = None;
    /// How the name is written in lists: `NAME`, or `dem:PATH` for a
    /// generator with a positional field.
    const USAGE: &'static str = Self::NAME;

    /// Makes the terrain, validating the parameters first.
    fn generate(&self) -> Result<Terrain, GeneratorError>;

    /// The seed of a random generator, `None` for a deterministic one.
    /// `--seed` ([`TerrainSpec::set_seed`]) writes through it.
    fn seed_mut(&mut self) -> Option<&mut u64> {
        None
    }

    /// Short name for reports: [`NAME`](Self::NAME) by default
    /// (`dem:PATH` for a DEM).
    fn label(&self) -> String {
        Self::NAME.to_string()
    }
}

/// Why a terrain could not be made.
#[derive(Debug, thiserror::Error)]
pub enum GeneratorError {
    /// A generator parameter is out of range.
    #[error("terrain `{generator}`: parameter `{param}` {rule}")]
    InvalidParam {
        /// Generator name.
        generator: &'static str,
        /// Parameter name.
        param: &'static str,
        /// What is allowed.
        rule: String,
    },
    /// The name is not a known generator.
    #[error("unknown terrain `{0}`; valid terrains: {names}", names = TERRAIN_NAMES.join(", "))]
    UnknownTerrain(String),
    /// A `key=value` option could not be applied.
    #[error("terrain `{generator}`: {message}")]
    BadOption {
        /// Generator name.
        generator: String,
        /// What went wrong (unknown key with the allowed keys, bad value).
        message: String,
    },
    /// Reading a DEM failed.
    #[error(transparent)]
    Dem(#[from] DemError),
}

impl GeneratorError {
    pub(crate) fn invalid(generator: &'static str, param: &'static str, rule: impl Into<String>) -> Self {
        GeneratorError::InvalidParam { generator, param, rule: rule.into() }
    }
}

/// The most rows or columns a generated grid may have: 8192, so that a
/// grid stays within [`MAX_TERRAIN_CELLS`].
pub const MAX_GRID_SIDE: usize = 8192;

/// Checks a generator's grid before anything is allocated: `rows` and
/// `cols` in `1..=MAX_GRID_SIDE`, at most [`MAX_TERRAIN_CELLS`] cells, a
/// positive finite cell size.
pub(crate) fn check_grid(name: &'static str, rows: usize, cols: usize, cell_in: f64) -> Result<(), GeneratorError> {
    let side = format!("must be in 1..={MAX_GRID_SIDE}");
    if rows == 0 || rows > MAX_GRID_SIDE {
        return Err(GeneratorError::invalid(name, "rows", side));
    }
    if cols == 0 || cols > MAX_GRID_SIDE {
        return Err(GeneratorError::invalid(name, "cols", side));
    }
    if rows.checked_mul(cols).is_none_or(|n| n > MAX_TERRAIN_CELLS) {
        return Err(GeneratorError::invalid(
            name,
            "rows",
            format!("x cols = {rows} x {cols} exceeds the limit of {MAX_TERRAIN_CELLS} cells (64 Mi)"),
        ));
    }
    if !(cell_in.is_finite() && cell_in > 0.0) {
        return Err(GeneratorError::invalid(name, "cell_in", "must be a positive number of inches"));
    }
    Ok(())
}
