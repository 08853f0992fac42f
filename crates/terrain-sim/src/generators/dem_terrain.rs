//! The DEM as a generator: `dem:PATH[,cell_in=...,vertical_scale=...,subtract_mean=...]`.

use super::{Generator, GeneratorError};
use crate::dem::{read_dem, DemOptions};
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// An ESRI ASCII grid file with its scaling to the walker's world (the
/// fields of [`DemOptions`]). Written `dem:PATH,key=value,...` or
/// `{ kind = "dem", path = "...", ... }`; `path` is required and any other
/// key than the four fields is rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemTerrain {
    /// Path of the `.asc` file (required; the default is empty).
    pub path: PathBuf,
    /// Cell size in the simulation, inches (default 6, the thesis's).
    #[serde(default = "defaults::cell_in")]
    pub cell_in: f64,
    /// Inches of altitude per unit of the file's values (default 0.1).
    #[serde(default = "defaults::vertical_scale")]
    pub vertical_scale: f64,
    /// Subtract the mean elevation first (default true).
    #[serde(default = "defaults::subtract_mean")]
    pub subtract_mean: bool,
}

mod defaults {
    use crate::dem::DemOptions;

    pub fn cell_in() -> f64 {
        DemOptions::default().cell_in
    }

    pub fn vertical_scale() -> f64 {
        DemOptions::default().vertical_scale
    }

    pub fn subtract_mean() -> bool {
        DemOptions::default().subtract_mean
    }
}

impl Default for DemTerrain {
    fn default() -> Self {
        DemTerrain::new(PathBuf::new(), DemOptions::default())
    }
}

impl DemTerrain {
    /// A DEM file with its options.
    pub fn new(path: impl Into<PathBuf>, options: DemOptions) -> Self {
        let DemOptions { cell_in, vertical_scale, subtract_mean } = options;
        DemTerrain { path: path.into(), cell_in, vertical_scale, subtract_mean }
    }

    /// The scaling options.
    pub fn options(&self) -> DemOptions {
        DemOptions { cell_in: self.cell_in, vertical_scale: self.vertical_scale, subtract_mean: self.subtract_mean }
    }
}

impl Generator for DemTerrain {
    const NAME: &'static str = "dem";
    const DESCRIPTION: &'static str =
        "an ESRI ASCII grid (.asc) placed like the thesis map, altitudes (value - mean) * vertical_scale";
    const POSITIONAL: Option<&'static str> = Some("path");
    const USAGE: &'static str = "dem:PATH";

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        if self.path.as_os_str().is_empty() {
            return Err(GeneratorError::BadOption {
                generator: Self::NAME.into(),
                message: format!("needs a path: {}", Self::USAGE),
            });
        }
        Ok(read_dem(&self.path, &self.options())?)
    }

    fn label(&self) -> String {
        format!("{}:{}", Self::NAME, self.path.display())
    }
}
