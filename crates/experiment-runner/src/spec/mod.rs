//! What every experiment file shares: reading TOML with key-path errors,
//! the header keys, values written as text (`"ripples:count=8"`), the
//! simulated world and the true poses. The keys of each kind live with the
//! kind (`kinds::lockin::spec`, `kinds::mapping::spec`).
//!
//! A file is read in two steps: the TOML table is split into its `kind`,
//! its header (`name`, `suite`, `description`, `seed`) and the kind's keys,
//! and the kind's keys are deserialized straight into typed values through
//! `serde_path_to_error`, so an unknown or bad key is named with its path
//! (`world.patern`). serde's `flatten` and internally tagged enums lose the
//! path, hence the split.

mod poses;
mod syntax;
mod world;

pub use poses::{pose_from_vec, PoseSample, PosesFile, PosesSpec};
pub use syntax::{Parsed, StoredMap, Syntax};
pub use world::WorldSpec;

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// Keys every experiment has.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Name: the results folder.
    pub name: String,
    /// Optional suite: results go to `OUT/SUITE/NAME`, and a suite report to `OUT/SUITE/report.md`.
    #[serde(default)]
    pub suite: Option<String>,
    /// One line on what the experiment asks.
    #[serde(default)]
    pub description: String,
    /// Experiment seed; every trial's seed derives from it and the trial's index.
    #[serde(default = "one")]
    pub seed: u64,
    /// Whether the experiment was shrunk to a smoke run (`--quick`): not a
    /// key of the file; reports say so in a banner.
    #[serde(skip)]
    pub quick: bool,
}

fn one() -> u64 {
    1
}

/// The keys of [`Header`], read from the top level of every file.
const HEADER_KEYS: [&str; 4] = ["name", "suite", "description", "seed"];

impl Header {
    /// Checks the name and suite (they become directory names).
    pub fn validate(&self) -> Result<()> {
        if self.name.is_empty() || !self.name.chars().all(safe_char) {
            bail!("`name` = {:?}: must be non-empty letters, digits, '-' or '_'", self.name);
        }
        if let Some(s) = &self.suite {
            if s.is_empty() || !s.chars().all(safe_char) {
                bail!("`suite` = {s:?}: must be non-empty letters, digits, '-' or '_'");
            }
        }
        Ok(())
    }
}

fn safe_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '-' || c == '_'
}

/// An experiment file split into its parts.
#[derive(Debug, Clone)]
pub struct FileParts {
    /// The `kind` key.
    pub kind: String,
    /// The header keys.
    pub header: Header,
    /// The keys of extensions (for example `claims`), removed from `table`.
    pub extensions: Vec<(String, toml::Value)>,
    /// Every other key: the kind's own.
    pub table: toml::Table,
}

/// Splits experiment text into kind, header, extension keys and the rest;
/// `source` names the file in errors, `kinds` lists the valid kinds and
/// `extension_keys` the top-level keys an extension reads.
pub fn split(text: &str, source: &str, kinds: &[&str], extension_keys: &[&str]) -> Result<FileParts> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{source}: TOML syntax error: {}", one_line(&e.to_string())))?;
    let valid = kinds.iter().map(|k| format!("\"{k}\"")).collect::<Vec<_>>().join(" or ");
    let kind = match table.remove("kind") {
        Some(toml::Value::String(k)) => k,
        Some(other) => bail!("{source}: key `kind` = {other}: must be {valid}"),
        None => bail!(
            "{source}: missing key `kind`: give {}",
            kinds.iter().map(|k| format!("kind = \"{k}\"")).collect::<Vec<_>>().join(" or ")
        ),
    };
    if !kinds.contains(&kind.as_str()) {
        bail!("{source}: key `kind` = {kind:?}: must be {valid}");
    }
    let mut head = toml::Table::new();
    for k in HEADER_KEYS {
        if let Some(v) = table.remove(k) {
            head.insert(k.to_string(), v);
        }
    }
    let header: Header = from_table(head, source)?;
    let extensions = extension_keys.iter().filter_map(|k| table.remove(*k).map(|v| (k.to_string(), v))).collect();
    Ok(FileParts { kind, header, extensions, table })
}

/// Deserializes the kind's keys as `T`, naming the key's path in errors; an
/// unknown top-level key's message also lists the header keys.
pub fn kind_table<T: serde::de::DeserializeOwned>(table: toml::Table, source: &str) -> Result<T> {
    from_table(table, source).map_err(|e| {
        let m = e.to_string();
        let top_level =
            m.split("key `").nth(1).and_then(|r| r.split('`').next()).is_some_and(|path| !path.contains('.'));
        if m.contains("unknown field") && top_level {
            let header = " (and the header keys `name`, `suite`, `description`, `seed`, `kind`)";
            match m.split_once("; did you mean") {
                Some((list, mean)) => anyhow::anyhow!("{list}{header}; did you mean{mean}"),
                None => anyhow::anyhow!("{m}{header}"),
            }
        } else {
            e
        }
    })
}

/// The allowed name closest to `unknown` in a serde "unknown field `X`,
/// expected one of `a`, `b`" message, if one is close (a typo).
pub fn did_you_mean(message: &str) -> Option<String> {
    let rest = message.split("unknown field `").nth(1)?;
    let (unknown, rest) = rest.split_once('`')?;
    let allowed = rest.split("expected").nth(1)?;
    let candidates = allowed.split('`').skip(1).step_by(2);
    let (distance, best) =
        candidates.map(|c| (strsim::damerau_levenshtein(unknown, c), c.to_string())).min_by_key(|(d, _)| *d)?;
    (distance <= 2.max(unknown.len() / 4) && distance < unknown.len()).then_some(best)
}

/// The line of `text` on which the key path `path` (`world.patern`) is
/// written: its last part as a key (`patern =`) or a table (`[world]`).
pub fn line_of_key(text: &str, path: &str) -> Option<usize> {
    let last = path.rsplit('.').next()?.trim_matches('`');
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            let key = l.split(['=', '.']).next().unwrap_or("").trim().trim_matches('"');
            (key == last && (l.contains('=') || l.contains('.')))
                || l.trim_start_matches('[').trim_end_matches(']') == last
        })
        .map(|i| i + 1)
}

/// Deserializes `table` as `T`, naming the key's path in errors.
fn from_table<T: serde::de::DeserializeOwned>(table: toml::Table, source: &str) -> Result<T> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let mut inner = one_line(&e.into_inner().to_string());
        if let Some(best) = did_you_mean(&inner) {
            inner = format!("{inner}; did you mean `{best}`?");
        }
        if path == "." || path.is_empty() {
            anyhow::anyhow!("{source}: {inner}")
        } else {
            anyhow::anyhow!("{source}: key `{path}`: {inner}")
        }
    })
}

/// Folds a multi-line message (toml's snippets) into one line.
pub fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('|') && !l.chars().all(|c| c == '^' || c == ' '))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `what` = `v` must be a positive finite number.
pub fn positive(what: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("`{what}` = {v}: must be a positive finite number");
    }
    Ok(())
}

/// The smallest INS sigma an input may give, inches: below it the
/// inverse variances the estimators form overflow.
pub const MIN_SIGMA_IN: f64 = 1e-6;

/// Checks an INS sigma `what` (inches): positive, finite and at least [`MIN_SIGMA_IN`].
pub fn sigma(what: &str, v: f64) -> Result<()> {
    positive(what, v)?;
    if v < MIN_SIGMA_IN {
        bail!("`{what}` = {v:e}: must be at least {MIN_SIGMA_IN:e} inches");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_gets_a_suggestion_and_its_line() {
        let m = "unknown field `patern`, expected one of `pattern`, `ranging`, `noise`";
        assert_eq!(did_you_mean(m).as_deref(), Some("pattern"));
        assert_eq!(did_you_mean("unknown field `zzzzzz`, expected one of `pattern`, `ranging`"), None);
        let text = "kind = \"lock-in\"\n[world]\npatern = \"erim\"\n";
        assert_eq!(line_of_key(text, "world.patern"), Some(3));
        assert_eq!(line_of_key(text, "world"), Some(2));
    }

    #[test]
    fn syntax_errors_give_line_and_column() {
        let e = split("kind = \"lock-in\"\nname = = 3\n", "s.toml", &["lock-in"], &[]).unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn kind_and_header_are_taken_out_and_extensions_set_aside() {
        let p = split("kind = \"a\"\nname = \"n\"\nx = 1\n[[claims]]\nid = \"1\"\n", "f", &["a", "b"], &["claims"])
            .unwrap();
        assert_eq!((p.kind.as_str(), p.header.name.as_str(), p.header.seed), ("a", "n", 1));
        assert_eq!(p.extensions.len(), 1);
        assert_eq!(p.table.keys().collect::<Vec<_>>(), vec!["x"]);
        let e = split("kind = \"c\"\nname = \"n\"", "f", &["a", "b"], &[]).unwrap_err().to_string();
        assert!(e.contains("\"a\" or \"b\""), "{e}");
        let e = split("name = \"n\"", "f", &["a", "b"], &[]).unwrap_err().to_string();
        assert!(e.contains("missing key `kind`"), "{e}");
    }
}
