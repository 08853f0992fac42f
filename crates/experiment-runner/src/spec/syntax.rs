//! Values that experiment files write as text (`"ripples:count=8"`,
//! `"beam:61"`, `"built:20"`), deserialized straight into their domain
//! types and kept with the text they were written as (which names them in
//! result files).

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A type that experiment files write as one string.
pub trait Syntax: Sized {
    /// Parses the text; the error says what is allowed.
    fn parse_text(text: &str) -> Result<Self, String>;
}

/// A value read from text, with the text.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed<T> {
    /// The text as written in the file.
    pub text: String,
    /// The value.
    pub value: T,
}

impl<T: Syntax> Parsed<T> {
    /// Parses `text`.
    pub fn new(text: &str) -> Result<Self, String> {
        Ok(Parsed { text: text.to_string(), value: T::parse_text(text)? })
    }
}

impl<T> std::ops::Deref for Parsed<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.value
    }
}

impl<T> fmt::Display for Parsed<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl<'de, T: Syntax> Deserialize<'de> for Parsed<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Parsed::new(&text).map_err(serde::de::Error::custom)
    }
}

impl<T> Serialize for Parsed<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl Syntax for terrain_sim::TerrainSpec {
    fn parse_text(text: &str) -> Result<Self, String> {
        terrain_sim::TerrainSpec::parse(text).map_err(|e| e.to_string())
    }
}

impl Syntax for terrain_sim::ScanPattern {
    fn parse_text(text: &str) -> Result<Self, String> {
        terrain_sim::ScanPattern::parse(text)
    }
}

impl Syntax for terrain_sim::RangeVariance {
    fn parse_text(text: &str) -> Result<Self, String> {
        terrain_sim::RangeVariance::parse(text)
    }
}

impl Syntax for estimators::EstimatorConfig {
    fn parse_text(text: &str) -> Result<Self, String> {
        let config = estimators::EstimatorConfig::parse(text).map_err(|e| e.to_string())?;
        config.build().map_err(|e| e.to_string())?;
        Ok(config)
    }
}

impl Syntax for elevation_map::TrackedCell {
    fn parse_text(text: &str) -> Result<Self, String> {
        let t = text.trim();
        let t = t.strip_prefix("beam:").map(|n| format!("beam{n}")).unwrap_or_else(|| t.to_string());
        elevation_map::TrackedCell::parse(&t)
    }
}

impl Syntax for elevation_map::VarianceModel {
    fn parse_text(text: &str) -> Result<Self, String> {
        elevation_map::VarianceModel::parse(text)
    }
}

impl Syntax for elevation_map::UnmodelledVariance {
    fn parse_text(text: &str) -> Result<Self, String> {
        elevation_map::UnmodelledVariance::parse(text)
    }
}

/// The stored map a lock-in sweep matches against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoredMap {
    /// The terrain itself: the thesis's pre-stored map.
    Truth,
    /// A map fused from N stationary scans at the true pose, unobserved cells at altitude 0.
    Built(u32),
    /// The same map, and every search scan of a trial fused into it at the
    /// estimated position before the next search (`built:N:fusing`, as the
    /// thesis ran its no-pre-stored-map case; each estimator's trial fuses
    /// into its own copy).
    BuiltFusing(u32),
}

impl Syntax for StoredMap {
    fn parse_text(text: &str) -> Result<Self, String> {
        if text == "truth" {
            return Ok(StoredMap::Truth);
        }
        let (body, fusing) = match text.strip_suffix(":fusing") {
            Some(body) => (body, true),
            None => (text, false),
        };
        match body.strip_prefix("built:").and_then(|n| n.parse::<u32>().ok()) {
            Some(n @ 1..=1000) if fusing => Ok(StoredMap::BuiltFusing(n)),
            Some(n @ 1..=1000) => Ok(StoredMap::Built(n)),
            _ => Err(format!("{text:?}: must be \"truth\", \"built:N\" or \"built:N:fusing\" with N in 1..=1000")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsed_values_keep_their_text_and_name_what_is_allowed() {
        #[derive(Deserialize)]
        struct T {
            map: Parsed<StoredMap>,
        }
        let t: T = toml::from_str("map = \"built:20\"").unwrap();
        assert_eq!((t.map.text.as_str(), t.map.value), ("built:20", StoredMap::Built(20)));
        let e = toml::from_str::<T>("map = \"built:0\"").err().unwrap().to_string();
        assert!(e.contains("built:N") && e.contains("1..=1000"), "{e}");
        let t: T = toml::from_str("map = \"built:20:fusing\"").unwrap();
        assert_eq!(t.map.value, StoredMap::BuiltFusing(20));
        let e = toml::from_str::<T>("map = \"built:20:fused\"").err().unwrap().to_string();
        assert!(e.contains("built:N:fusing"), "{e}");
    }

    #[test]
    fn cells_parse_in_every_accepted_form() {
        use elevation_map::TrackedCell;
        assert_eq!(TrackedCell::parse_text("beam:61").unwrap(), TrackedCell::Beam(61));
        assert_eq!(TrackedCell::parse_text("204").unwrap(), TrackedCell::Beam(204));
        assert_eq!(TrackedCell::parse_text("3:4").unwrap(), TrackedCell::Cell { row: 3, col: 4 });
        assert!(TrackedCell::parse_text("beam:x").is_err());
    }
}
