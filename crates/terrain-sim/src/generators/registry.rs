//! The one list of terrain generators: name -> params -> [`Terrain`].
//!
//! Every generator is one line of the `generators!` macro below:
//! `Variant(ParamsType) = "name",` where `ParamsType: Generator` and the
//! literal is its [`Generator::NAME`] (checked at compile time; the literal
//! is needed because serde's tag renames must be literals). The line makes
//! the [`TerrainSpec`] variant (serde tag `kind = "name"`), its arms of
//! [`name`](TerrainSpec::name), [`label`](TerrainSpec::label),
//! [`set_seed`](TerrainSpec::set_seed), [`build`](TerrainSpec::build) and
//! [`params_table`](TerrainSpec::params_table), its [`TERRAIN_NAMES`]
//! entry and its [`GeneratorEntry`].

use super::{
    DemTerrain, FbmTerrain, FlatTerrain, Generator, GeneratorError, PlaneTerrain, RidgesTerrain, RipplesTerrain,
    ThesisTerrain,
};
use crate::geometry::MAX_LENGTH_IN;
use crate::terrain::Terrain;
use serde::{Deserialize, Serialize};

/// One registered generator.
#[derive(Debug, Clone, Copy)]
pub struct GeneratorEntry {
    /// The name `--terrain` and `kind = "..."` use ([`Generator::NAME`]).
    pub name: &'static str,
    /// How lists write it ([`Generator::USAGE`]: `dem:PATH` for the DEM).
    pub usage: &'static str,
    /// One line for `driftlock list terrains` ([`Generator::DESCRIPTION`]).
    pub description: &'static str,
    /// The field a leading positional item fills ([`Generator::POSITIONAL`]).
    pub positional: Option<&'static str>,
    /// The default configuration.
    pub default: fn() -> TerrainSpec,
    /// Reads the params from a table without `kind`.
    from_table: fn(&toml::Table) -> Result<TerrainSpec, GeneratorError>,
}

impl GeneratorEntry {
    /// The parameter names with their default values, as TOML values.
    pub fn defaults(&self) -> toml::Table {
        (self.default)().params_table()
    }

    /// Whether the generator is random ([`Generator::seed_mut`] gives a seed).
    pub fn is_random(&self) -> bool {
        (self.default)().seed().is_some()
    }
}

/// Whether two strings are equal, in a `const` context.
const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Checks a built terrain's altitudes, the one check every generator and
/// the DEM reader pass through: each cell within +-[`MAX_LENGTH_IN`] (so
/// that ranges, Phi and map statistics stay finite), a hole (NaN) only
/// where `holes` allows them (a DEM's NODATA cells), and at least one cell
/// with data. Parameters that overflow (`plane:slope_y=8.9e307`, a DEM of
/// 1e308 cells or `vertical_scale=1e300`, `fbm:base_period_in=1e-320`)
/// fail here instead of giving NaN results.
pub fn check_altitudes(label: &str, t: &Terrain, holes: bool) -> Result<(), GeneratorError> {
    let bad = |message: String| GeneratorError::BadOption { generator: label.to_string(), message };
    let cols = t.cols();
    let mut data = 0usize;
    for (i, &a) in t.altitudes().iter().enumerate() {
        let (row, col) = (i / cols, i % cols);
        if a.is_nan() {
            if !holes {
                return Err(bad(format!(
                    "no altitude (NaN) at row {row}, col {col}: its parameters are out of any useful range"
                )));
            }
            continue;
        }
        if a.abs() > MAX_LENGTH_IN {
            return Err(bad(format!(
                "altitude {a:e} in at row {row}, col {col} is beyond the limit of +-{MAX_LENGTH_IN:e} in (check its parameters, or a file's values and vertical_scale)"
            )));
        }
        data += 1;
    }
    if data == 0 {
        return Err(bad("no cell has an altitude".into()));
    }
    Ok(())
}

macro_rules! generators {
    ($( $variant:ident($params:ty) = $name:literal, )+) => {
        $(
            const _: () = assert!(
                same(<$params as Generator>::NAME, $name),
                concat!("generators!: the literal of `", stringify!($variant), "` must be its Generator::NAME")
            );
        )+

        /// A terrain by name with its parameters: what an experiment file or the
        /// command line selects. Deserialises from `{ kind = "ripples", seed = 3, ... }`
        /// (each params struct rejects unknown fields).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind")]
        pub enum TerrainSpec {
            $(
                #[doc = concat!("`", $name, "`: [`", stringify!($params), "`].")]
                #[serde(rename = $name)]
                $variant($params),
            )+
        }

        /// Every terrain name `--terrain` and experiment files accept, as
        /// lists write them (`dem` takes `dem:PATH`).
        pub const TERRAIN_NAMES: &[&str] = &[$( <$params as Generator>::USAGE, )+];

        static REGISTRY: &[GeneratorEntry] = &[
            $(
                GeneratorEntry {
                    name: <$params as Generator>::NAME,
                    usage: <$params as Generator>::USAGE,
                    description: <$params as Generator>::DESCRIPTION,
                    positional: <$params as Generator>::POSITIONAL,
                    default: || TerrainSpec::$variant(<$params>::default()),
                    from_table: |t| params_from_table::<$params>(t).map(TerrainSpec::$variant),
                },
            )+
        ];

        impl TerrainSpec {
            /// The registry name (`thesis`, `ripples`, ..., `dem`).
            pub fn name(&self) -> &'static str {
                match self {
                    $( TerrainSpec::$variant(_) => <$params as Generator>::NAME, )+
                }
            }

            /// Short name: `thesis`, `ripples`, ..., `dem:PATH`.
            pub fn label(&self) -> String {
                match self {
                    $( TerrainSpec::$variant(g) => g.label(), )+
                }
            }

            /// The seed of a random generator, `None` for the others.
            pub fn seed(&self) -> Option<u64> {
                let mut spec = self.clone();
                spec.seed_mut().map(|s| *s)
            }

            fn seed_mut(&mut self) -> Option<&mut u64> {
                match self {
                    $( TerrainSpec::$variant(g) => g.seed_mut(), )+
                }
            }

            /// Sets the seed of a random generator (no effect on the others).
            pub fn set_seed(&mut self, seed: u64) {
                if let Some(s) = self.seed_mut() {
                    *s = seed;
                }
            }

            /// Makes the terrain; its altitudes are checked ([`check_altitudes`]).
            pub fn build(&self) -> Result<Terrain, GeneratorError> {
                let t = match self {
                    $( TerrainSpec::$variant(g) => g.generate(), )+
                }?;
                check_altitudes(&self.label(), &t, matches!(self, TerrainSpec::Dem(_)))?;
                Ok(t)
            }

            /// The parameters as a TOML table (no `kind`).
            pub fn params_table(&self) -> toml::Table {
                match self {
                    $( TerrainSpec::$variant(g) => to_table(g), )+
                }
            }
        }
    };
}

generators! {
    Thesis(ThesisTerrain) = "thesis",
    Flat(FlatTerrain) = "flat",
    Plane(PlaneTerrain) = "plane",
    Ridges(RidgesTerrain) = "ridges",
    Ripples(RipplesTerrain) = "ripples",
    Fbm(FbmTerrain) = "fbm",
    Dem(DemTerrain) = "dem",
}

/// Every registered generator, in registry order.
pub fn registry() -> &'static [GeneratorEntry] {
    REGISTRY
}

/// Every registered name ([`Generator::NAME`]), in registry order.
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.name).collect()
}

/// `(usage, "description; defaults: key=value, ...")` for every registered
/// generator, values as TOML values, in the shape of the estimators' list.
/// A positional field (the DEM's `path`) has no default and is left out.
pub fn describe() -> Vec<(String, String)> {
    REGISTRY
        .iter()
        .map(|e| {
            let defaults = e
                .defaults()
                .iter()
                .filter(|(k, _)| Some(k.as_str()) != e.positional)
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(", ");
            (e.usage.to_string(), format!("{}; defaults: {defaults}", e.description))
        })
        .collect()
}

/// One line describing each terrain, with its defaults, for `driftlock list
/// terrains`: [`describe`] with the names borrowed.
pub fn terrain_descriptions() -> Vec<(&'static str, String)> {
    REGISTRY.iter().zip(describe()).map(|(e, (_, text))| (e.usage, text)).collect()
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
        let name = text.split_once(':').map_or(text, |(n, _)| n).trim();
        let entry = lookup(name)?;
        let named = crate::named::parse(text, entry.positional.is_some()).map_err(|m| bad(entry.name, m))?;
        let mut table = named.options;
        if let Some(key) = entry.positional {
            let Some(value) = named.positional else {
                return Err(bad(entry.name, format!("needs a {key}: {}", entry.usage)));
            };
            table.insert(key.into(), toml::Value::String(value));
        }
        (entry.from_table)(&table)
    }

    /// Deserialises a spec from a TOML table holding `kind` and parameters.
    pub fn from_table(mut table: toml::Table) -> Result<Self, GeneratorError> {
        let kind = match table.remove("kind") {
            Some(toml::Value::String(kind)) => kind,
            Some(other) => return Err(bad("?", format!("`kind` must be a string, got {other}"))),
            None => return Err(bad("?", format!("missing `kind`; valid terrains: {}", names().join(", ")))),
        };
        (lookup(&kind)?.from_table)(&table)
    }
}

fn bad(generator: &str, message: String) -> GeneratorError {
    GeneratorError::BadOption { generator: generator.to_string(), message }
}

fn lookup(name: &str) -> Result<&'static GeneratorEntry, GeneratorError> {
    REGISTRY.iter().find(|e| e.name == name).ok_or_else(|| GeneratorError::UnknownTerrain(name.to_string()))
}

/// A params struct as a TOML table.
fn to_table<P: Serialize>(params: &P) -> toml::Table {
    match toml::Value::try_from(params) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    }
}

/// Reads params `P` from `table` (no `kind`): an unknown key or a value of
/// the wrong type is a `BadOption` naming the key and listing the allowed ones.
fn params_from_table<P: Generator>(table: &toml::Table) -> Result<P, GeneratorError> {
    let allowed = to_table(&P::default());
    let allowed_list = || allowed.keys().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
    if let Some(key) = table.keys().find(|k| !allowed.contains_key(k.as_str())) {
        return Err(bad(P::NAME, format!("unknown parameter `{key}`; allowed parameters: {}", allowed_list())));
    }
    toml::Value::Table(table.clone()).try_into::<P>().map_err(|e| {
        let message = e.message().trim().to_string();
        // Name the offending key: the first that fails on its own over the defaults.
        let key = table.iter().find(|(k, v)| {
            let mut one = allowed.clone();
            one.insert((*k).clone(), (*v).clone());
            toml::Value::Table(one).try_into::<P>().is_err()
        });
        match key {
            Some((k, v)) => {
                bad(P::NAME, format!("parameter `{k}` = {v}: {message}; allowed parameters: {}", allowed_list()))
            }
            None => bad(P::NAME, format!("{message}; allowed parameters: {}", allowed_list())),
        }
    })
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
        assert_eq!(
            dem,
            TerrainSpec::Dem(DemTerrain { path: "a/b.asc".into(), cell_in: 12.0, ..DemTerrain::default() })
        );
    }

    #[test]
    fn unknown_names_and_keys_are_rejected_with_the_valid_ones() {
        let e = TerrainSpec::parse("hills").unwrap_err().to_string();
        assert!(e.contains("unknown terrain `hills`") && e.contains("ripples"), "{e}");
        let e = TerrainSpec::parse("flat:hieght=3").unwrap_err().to_string();
        assert!(e.contains("hieght") && e.contains("altitude_in"), "{e}");
        let e = TerrainSpec::parse("dem:f.asc,foo=1").unwrap_err().to_string();
        assert!(e.contains("unknown parameter `foo`") && e.contains("`vertical_scale`"), "{e}");
        let e = TerrainSpec::parse("dem").unwrap_err().to_string();
        assert!(e.contains("needs a path: dem:PATH"), "{e}");
        let e = TerrainSpec::parse("ripples:count=many").unwrap_err().to_string();
        assert!(e.contains("parameter `count` = \"many\"") && e.contains("`seed`"), "{e}");
        let e = TerrainSpec::parse("ripples:count").unwrap_err().to_string();
        assert!(e.contains("expected `key=value`, got `count`"), "{e}");
    }

    /// Every registered generator: its name gives its default spec, whose
    /// label parses back to it and which survives a TOML round trip;
    /// `set_seed` changes the terrain of every random one and nothing else;
    /// an unknown key is rejected naming the allowed ones.
    #[test]
    fn every_registered_generator_round_trips_seeds_and_rejects_unknown_keys() {
        assert_eq!(TERRAIN_NAMES, registry().iter().map(|e| e.usage).collect::<Vec<_>>().as_slice());
        assert_eq!(describe().len(), registry().len());
        let dem_text = "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n";
        let dem_file = std::env::temp_dir().join(format!("terrain-sim-registry-{}.asc", std::process::id()));
        std::fs::write(&dem_file, dem_text).unwrap();
        for entry in registry() {
            let name = entry.name;
            let mut spec = (entry.default)();
            assert_eq!(spec.name(), name);
            if let Some(key) = entry.positional {
                // `NAME:VALUE` fills the positional field.
                let text = format!("{name}:{}", dem_file.display());
                let mut table = spec.params_table();
                table.insert(key.into(), toml::Value::String(dem_file.display().to_string()));
                spec = (entry.from_table)(&table).unwrap();
                assert_eq!(TerrainSpec::parse(&text).unwrap(), spec, "{name}");
            } else {
                assert_eq!(TerrainSpec::parse(name).unwrap(), spec, "{name}");
            }
            assert!(spec.label().starts_with(name), "{name}: {}", spec.label());
            assert_eq!(TerrainSpec::parse(&spec.label()).unwrap(), spec, "{name}");
            let value = toml::Value::try_from(&spec).unwrap();
            assert_eq!(value.get("kind").and_then(|k| k.as_str()), Some(name));
            let mut table = value.as_table().unwrap().clone();
            assert_eq!(value.clone().try_into::<TerrainSpec>().unwrap(), spec, "{name}");
            assert_eq!(TerrainSpec::from_table(table.clone()).unwrap(), spec, "{name}");

            let terrain = spec.build().unwrap();
            let mut reseeded = spec.clone();
            reseeded.set_seed(spec.seed().map_or(5, |s| s + 1));
            if entry.is_random() {
                assert_ne!(reseeded, spec, "{name}: set_seed must change the spec");
                assert_ne!(reseeded.build().unwrap().altitudes(), terrain.altitudes(), "{name}: same terrain");
            } else {
                assert_eq!(reseeded, spec, "{name}: set_seed must leave a deterministic generator alone");
            }

            let text = match entry.positional {
                Some(_) => format!("{name}:{},unknown=1", dem_file.display()),
                None => format!("{name}:unknown=1"),
            };
            let e = TerrainSpec::parse(&text).unwrap_err().to_string();
            let allowed = entry.defaults();
            assert!(e.contains("unknown parameter `unknown`"), "{name}: {e}");
            assert!(allowed.keys().all(|k| e.contains(&format!("`{k}`"))), "{name}: {e}");
            table.insert("unknown".into(), toml::Value::Integer(1));
            let e = TerrainSpec::from_table(table).unwrap_err().to_string();
            assert!(e.contains("unknown parameter `unknown`"), "{name}: {e}");
        }
        std::fs::remove_file(&dem_file).unwrap();
    }

    #[test]
    fn describe_gives_the_description_and_toml_defaults() {
        let d = describe();
        let ripples = &d.iter().find(|(n, _)| n == "ripples").unwrap().1;
        assert_eq!(
            ripples,
            "a sum of random radial cosines, like the thesis's rings; defaults: amplitude_in=31.0, cell_in=6.0, \
             cols=128, count=6, period_max_in=360.0, period_min_in=90.0, rows=128, seed=1"
        );
        let dem = &d.iter().find(|(n, _)| n == "dem:PATH").unwrap().1;
        assert!(dem.ends_with("defaults: cell_in=6.0, subtract_mean=true, vertical_scale=0.1"), "{dem}");
        assert_eq!(terrain_descriptions()[6].0, "dem:PATH");
    }

    #[test]
    fn tables_need_a_string_kind() {
        let t: toml::Table = "seed = 2".parse().unwrap();
        assert!(TerrainSpec::from_table(t).unwrap_err().to_string().contains("missing `kind`"));
        let t: toml::Table = "kind = 3".parse().unwrap();
        assert!(TerrainSpec::from_table(t).unwrap_err().to_string().contains("must be a string"));
        let t: toml::Table = "kind = \"dem\"\ncell_in = 3".parse().unwrap();
        let e = TerrainSpec::from_table(t).unwrap_err().to_string();
        assert!(e.contains("path"), "{e}");
    }
}
