//! Terrain generators and the [`TerrainSpec`] that names one.
//!
//! | name | what | random |
//! |---|---|---|
//! | `thesis` | the listing's concentric rings, rand1..rand4 from its `ran()` | no |
//! | `flat` | constant altitude | no |
//! | `plane` | a tilted plane | no |
//! | `ridges` | periodic straight cosine ridges | no |
//! | `ripples` | a sum of random radial cosines, like the thesis's rings | seed |
//! | `fbm` | fractal Brownian surface (octaves of smooth value noise) | seed |
//! | `dem:PATH` | an ESRI ASCII grid, see [`crate::dem`] | no |

mod synthetic;
mod thesis;

pub use synthetic::{FbmTerrain, FlatTerrain, PlaneTerrain, RidgesTerrain, RipplesTerrain};
pub use thesis::{ListingRan, ThesisDraws, ThesisTerrain};

use crate::dem::{DemError, DemOptions};
use crate::terrain::{Terrain, TerrainParam};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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

pub(crate) fn param(name: &str, value: impl ToString) -> TerrainParam {
    TerrainParam { name: name.to_string(), value: value.to_string() }
}

/// Every terrain name `--terrain` and experiment files accept (`dem` takes `dem:PATH`).
pub const TERRAIN_NAMES: &[&str] = &["thesis", "flat", "plane", "ridges", "ripples", "fbm", "dem:PATH"];

/// One line describing each terrain, with its defaults, for `driftlock list terrains`.
pub fn terrain_descriptions() -> Vec<(&'static str, String)> {
    vec![
        ("thesis", "the listing's rings: rand1..rand4 = 13, 17, 1, 31 from ran(); 128 x 128 cells of 6 in".into()),
        ("flat", format!("{:?}", FlatTerrain::default())),
        ("plane", format!("{:?}", PlaneTerrain::default())),
        ("ridges", format!("{:?}", RidgesTerrain::default())),
        ("ripples", format!("{:?}", RipplesTerrain::default())),
        ("fbm", format!("{:?}", FbmTerrain::default())),
        ("dem:PATH", format!("ESRI ASCII grid; options {:?}", DemOptions::default())),
    ]
}

/// A terrain by name with its parameters: what an experiment file or the
/// command line selects. Deserialises from `{ kind = "ripples", seed = 3, ... }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TerrainSpec {
    /// The thesis terrain.
    Thesis(ThesisTerrain),
    /// Constant altitude.
    Flat(FlatTerrain),
    /// A tilted plane.
    Plane(PlaneTerrain),
    /// Periodic ridges.
    Ridges(RidgesTerrain),
    /// Random radial ripples.
    Ripples(RipplesTerrain),
    /// Fractal Brownian motion.
    Fbm(FbmTerrain),
    /// A DEM file.
    Dem {
        /// Path of the `.asc` file.
        path: PathBuf,
        /// Cell size and vertical scale.
        #[serde(flatten)]
        options: DemOptions,
    },
}

impl Default for TerrainSpec {
    fn default() -> Self {
        TerrainSpec::Thesis(ThesisTerrain::default())
    }
}

impl TerrainSpec {
    /// Parses `NAME[:key=value,...]` (or `dem:PATH[,key=value,...]`), with
    /// values read as TOML scalars. Unknown keys are rejected with the allowed ones.
    pub fn parse(text: &str) -> Result<Self, GeneratorError> {
        let (name, rest) = match text.split_once(':') {
            Some((n, r)) => (n.trim(), r),
            None => (text.trim(), ""),
        };
        let mut table = toml::Table::new();
        let mut pairs: Vec<&str> = rest.split(',').filter(|s| !s.trim().is_empty()).collect();
        if name == "dem" {
            if pairs.is_empty() {
                return Err(GeneratorError::BadOption {
                    generator: "dem".into(),
                    message: "needs a path: dem:PATH".into(),
                });
            }
            table.insert("path".into(), toml::Value::String(pairs.remove(0).trim().to_string()));
        }
        for p in pairs {
            let (k, v) = p.split_once('=').ok_or_else(|| GeneratorError::BadOption {
                generator: name.to_string(),
                message: format!("option `{p}` is not key=value"),
            })?;
            let value = parse_scalar(v.trim());
            table.insert(k.trim().to_string(), value);
        }
        if !TERRAIN_NAMES.iter().any(|n| n.split(':').next() == Some(name)) {
            return Err(GeneratorError::UnknownTerrain(name.to_string()));
        }
        table.insert("kind".into(), toml::Value::String(name.to_string()));
        Self::from_table(table)
    }

    /// Deserialises a spec from a TOML table holding `kind` and parameters.
    pub fn from_table(table: toml::Table) -> Result<Self, GeneratorError> {
        let kind = table.get("kind").and_then(|v| v.as_str()).unwrap_or("?").to_string();
        toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| GeneratorError::BadOption {
            generator: kind,
            message: e.message().to_string(),
        })
    }

    /// Short name: `thesis`, `ripples`, ..., `dem:PATH`.
    pub fn label(&self) -> String {
        match self {
            TerrainSpec::Thesis(_) => "thesis".into(),
            TerrainSpec::Flat(_) => "flat".into(),
            TerrainSpec::Plane(_) => "plane".into(),
            TerrainSpec::Ridges(_) => "ridges".into(),
            TerrainSpec::Ripples(_) => "ripples".into(),
            TerrainSpec::Fbm(_) => "fbm".into(),
            TerrainSpec::Dem { path, .. } => format!("dem:{}", path.display()),
        }
    }

    /// Sets the seed of a random generator (no effect on the others).
    pub fn set_seed(&mut self, seed: u64) {
        match self {
            TerrainSpec::Ripples(r) => r.seed = seed,
            TerrainSpec::Fbm(f) => f.seed = seed,
            _ => {}
        }
    }

    /// Makes the terrain.
    pub fn build(&self) -> Result<Terrain, GeneratorError> {
        match self {
            TerrainSpec::Thesis(g) => g.generate(),
            TerrainSpec::Flat(g) => g.generate(),
            TerrainSpec::Plane(g) => g.generate(),
            TerrainSpec::Ridges(g) => g.generate(),
            TerrainSpec::Ripples(g) => g.generate(),
            TerrainSpec::Fbm(g) => g.generate(),
            TerrainSpec::Dem { path, options } => Ok(crate::dem::read_dem(path, options)?),
        }
    }
}

fn parse_scalar(v: &str) -> toml::Value {
    if let Ok(i) = v.parse::<i64>() {
        toml::Value::Integer(i)
    } else if let Ok(f) = v.parse::<f64>() {
        toml::Value::Float(f)
    } else if let Ok(b) = v.parse::<bool>() {
        toml::Value::Boolean(b)
    } else {
        toml::Value::String(v.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_options() {
        assert_eq!(TerrainSpec::parse("thesis").unwrap(), TerrainSpec::default());
        let s = TerrainSpec::parse("ripples:count=3,amplitude_in=10").unwrap();
        match s {
            TerrainSpec::Ripples(r) => assert_eq!((r.count, r.amplitude_in), (3, 10.0)),
            other => panic!("{other:?}"),
        }
        let dem = TerrainSpec::parse("dem:a/b.asc,cell_in=12").unwrap();
        assert_eq!(dem.label(), "dem:a/b.asc");
    }

    #[test]
    fn unknown_names_and_keys_are_rejected_with_the_valid_ones() {
        let e = TerrainSpec::parse("hills").unwrap_err().to_string();
        assert!(e.contains("unknown terrain `hills`") && e.contains("ripples"), "{e}");
        let e = TerrainSpec::parse("flat:hieght=3").unwrap_err().to_string();
        assert!(e.contains("hieght") && e.contains("altitude_in"), "{e}");
    }
}
