//! The one list of estimators: TOML / CLI name -> params -> boxed
//! [`Estimator`].
//!
//! Every estimator is one line of the `estimators!` macro below:
//! `Variant(ParamsType);`. Everything else about it is written once, as
//! constants of its params' [`EstimatorParams`] impl: the name (`NAME`; the
//! variant must be its CamelCase, which is checked at compile time, because
//! the serde tag is the kebab-case variant), the description, whether it is
//! stochastic and whether `estimators = "all"` includes it. The line makes
//! the [`EstimatorConfig`] variant (serde tag `kind = "name"`), its arms of
//! [`name`](EstimatorConfig::name), [`description`](EstimatorConfig::description),
//! [`build`](EstimatorConfig::build) and
//! [`params_table`](EstimatorConfig::params_table), and its
//! [`RegistryEntry`]. Registry order is the order of [`names`],
//! [`describe`] and [`all_defaults`] (the order of `estimators = "all"`
//! sweeps).
//!
//! Two ways to name a configuration:
//!
//! - CLI: `NAME` or `NAME:key=value,key=value`, values read as TOML values
//!   (`12`, `0.5`, `true`, `"text"`; a bare word is a string):
//!   [`EstimatorConfig::parse`].
//! - TOML: a table with `kind` and the params:
//!   [`EstimatorConfig::from_toml_table`], or serde directly.
//!
//! ```
//! use estimators::EstimatorConfig;
//! let c = EstimatorConfig::parse("grid:levels=5,sigma_scale=0.5").unwrap();
//! assert_eq!(c.name(), "grid");
//! let t: toml::Table = "kind = \"grid\"\nlevels = 5\nsigma_scale = 0.5".parse().unwrap();
//! assert_eq!(EstimatorConfig::from_toml_table(&t).unwrap(), c);
//! let e = EstimatorConfig::parse("thesis-grd").unwrap_err().to_string();
//! assert!(e.contains("did you mean `thesis-grid`?"), "{e}");
//! ```

use crate::argmin_based::{
    GaussNewtonParams, GradientDescentParams, LbfgsParams, NelderMeadParams, ParticleSwarmParams,
    SimulatedAnnealingParams,
};
use crate::branch_and_bound::BranchAndBoundParams;
use crate::core::{Estimator, EstimatorError, EstimatorParams};
use crate::exhaustive::ExhaustiveParams;
use crate::filters::{ParticleParams, PointMassParams};
use crate::gradient::{NewtonParams, ThesisNewtonParams};
use crate::grid::{CoarseToFineParams, ExpandingGridParams, GridParams, ListingGridParams, ThesisGridParams};
use serde::{Deserialize, Serialize};
use std::borrow::Borrow;

/// One registered estimator: its params' [`EstimatorParams`] constants and
/// its default configuration.
#[derive(Debug, Clone, Copy)]
pub struct RegistryEntry {
    /// The name `kind = "..."` and the CLI use ([`EstimatorParams::NAME`]).
    pub name: &'static str,
    /// One line for `driftlock list estimators` ([`EstimatorParams::DESCRIPTION`]).
    pub description: &'static str,
    /// Whether `estimators = "all"` ([`all_defaults`]) includes it
    /// ([`EstimatorParams::IN_ALL`]).
    pub in_all: bool,
    /// Whether its results depend on the search seed
    /// ([`EstimatorParams::STOCHASTIC`]).
    pub stochastic: bool,
    /// How close the default configuration must end to the conformance
    /// suite's bowl minimum, inches; `None` for one not meant to find it
    /// ([`EstimatorParams::BOWL_TOLERANCE_IN`]).
    pub bowl_tolerance_in: Option<f64>,
    /// Whether it is a sequential filter with its own tracker
    /// ([`EstimatorParams::SEQUENTIAL`]).
    pub sequential: bool,
    /// Whether it estimates heading too ([`EstimatorParams::HEADING`]).
    pub heading: bool,
    /// The default configuration.
    pub default: fn() -> EstimatorConfig,
    /// Reads the params from a table without `kind`.
    from_table: fn(&toml::Table) -> Result<EstimatorConfig, EstimatorError>,
}

impl RegistryEntry {
    /// The parameter names with their default values, as TOML values.
    pub fn defaults(&self) -> toml::Table {
        (self.default)().params_table()
    }
}

/// Whether `name` is the kebab-case of the CamelCase `variant`, as serde's
/// `rename_all = "kebab-case"` makes it (`GaussNewton` -> `gauss-newton`).
const fn is_kebab_case_of(name: &str, variant: &str) -> bool {
    let (n, v) = (name.as_bytes(), variant.as_bytes());
    let (mut i, mut j) = (0, 0);
    while i < v.len() {
        let c = v[i];
        if c.is_ascii_uppercase() && i > 0 {
            if j >= n.len() || n[j] != b'-' {
                return false;
            }
            j += 1;
        }
        if j >= n.len() || n[j] != c.to_ascii_lowercase() {
            return false;
        }
        i += 1;
        j += 1;
    }
    j == n.len()
}

macro_rules! estimators {
    ($( $variant:ident($params:ty); )+) => {
        /// An estimator with its parameters, as experiment files name it:
        /// `kind = "thesis-grid"` plus the params' fields (serde tag `kind`,
        /// kebab-case names; each params struct rejects unknown fields).
        ///
        /// ```
        /// use estimators::{EstimatorConfig, GridParams};
        /// let c: EstimatorConfig = toml::from_str("kind = \"grid\"\nlevels = 5").unwrap();
        /// assert_eq!(c, EstimatorConfig::Grid(GridParams { levels: 5, ..Default::default() }));
        /// let bad = toml::from_str::<EstimatorConfig>("kind = \"grid\"\nlevles = 5").unwrap_err();
        /// assert!(bad.to_string().contains("levles"));
        /// ```
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind", rename_all = "kebab-case")]
        pub enum EstimatorConfig {
            $(
                #[doc = concat!("[`", stringify!($params), "`]; `kind` is its [`NAME`](EstimatorParams::NAME).")]
                $variant($params),
            )+
        }

        // The serde tag is the kebab-case variant: it must be the params' NAME.
        $(
            const _: () = assert!(
                is_kebab_case_of(<$params as EstimatorParams>::NAME, stringify!($variant)),
                concat!("estimators!: `", stringify!($params), "::NAME` must be the kebab-case of `", stringify!($variant), "`"),
            );
        )+

        static REGISTRY: &[RegistryEntry] = &[
            $(
                RegistryEntry {
                    name: <$params as EstimatorParams>::NAME,
                    description: <$params as EstimatorParams>::DESCRIPTION,
                    in_all: <$params as EstimatorParams>::IN_ALL,
                    stochastic: <$params as EstimatorParams>::STOCHASTIC,
                    bowl_tolerance_in: <$params as EstimatorParams>::BOWL_TOLERANCE_IN,
                    sequential: <$params as EstimatorParams>::SEQUENTIAL,
                    heading: <$params as EstimatorParams>::HEADING,
                    default: || EstimatorConfig::$variant(<$params>::default()),
                    from_table: |t| params_from_table::<$params>(t).map(EstimatorConfig::$variant),
                },
            )+
        ];

        impl EstimatorConfig {
            /// The registry name (`thesis-grid`, `nelder-mead`, ...).
            pub fn name(&self) -> &'static str {
                match self {
                    $( EstimatorConfig::$variant(_) => <$params as EstimatorParams>::NAME, )+
                }
            }

            /// The estimator's one-line description.
            pub fn description(&self) -> &'static str {
                match self {
                    $( EstimatorConfig::$variant(_) => <$params as EstimatorParams>::DESCRIPTION, )+
                }
            }

            /// Validates the parameters (the params' `check()`) and builds the
            /// estimator.
            pub fn build(&self) -> Result<Box<dyn Estimator>, EstimatorError> {
                match self {
                    $( EstimatorConfig::$variant(p) => Ok(Box::new(p.check()?)), )+
                }
            }

            /// The parameters as a TOML table (no `kind`).
            pub fn params_table(&self) -> toml::Table {
                match self {
                    $( EstimatorConfig::$variant(p) => to_table(p), )+
                }
            }
        }
    };
}

estimators! {
    ThesisGrid(ThesisGridParams);
    ListingGrid(ListingGridParams);
    Grid(GridParams);
    ExpandingGrid(ExpandingGridParams);
    ThesisNewton(ThesisNewtonParams);
    Newton(NewtonParams);
    Exhaustive(ExhaustiveParams);
    NelderMead(NelderMeadParams);
    Lbfgs(LbfgsParams);
    GaussNewton(GaussNewtonParams);
    ParticleSwarm(ParticleSwarmParams);
    SimulatedAnnealing(SimulatedAnnealingParams);
    BranchAndBound(BranchAndBoundParams);
    PointMass(PointMassParams);
    Particle(ParticleParams);
    GradientDescent(GradientDescentParams);
    NewtonStep(crate::gradient::NewtonStepParams);
    NewtonIterated(crate::gradient::NewtonIteratedParams);
    CoarseToFine(CoarseToFineParams);
}

/// Every registered estimator, in registry order (including those not in
/// [`all_defaults`], such as `listing-grid`).
pub fn registry() -> &'static [RegistryEntry] {
    REGISTRY
}

/// Every registered name, in registry order.
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.name).collect()
}

/// Every estimator `estimators = "all"` runs, with default parameters, in
/// registry order: the entries with [`in_all`](RegistryEntry::in_all) (all
/// but `listing-grid`, which never leaves the INS position).
pub fn all_defaults() -> Vec<EstimatorConfig> {
    REGISTRY.iter().filter(|e| e.in_all).map(|e| (e.default)()).collect()
}

/// `(name, "description; defaults: key=value, ...")` for every registered
/// estimator; stochastic ones are marked `(stochastic)`, sequential filters
/// `(sequential filter)`, those that estimate heading `(x, y, heading)` and
/// the others `(x, y: heading held at the INS value)`, and those not in
/// [`all_defaults`] `(not in all)`.
pub fn describe() -> Vec<(&'static str, String)> {
    REGISTRY
        .iter()
        .map(|e| {
            let defaults = e.defaults().iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(", ");
            let stochastic = if e.stochastic { " (stochastic)" } else { "" };
            let sequential = if e.sequential { " (sequential filter)" } else { "" };
            let heading = if e.heading { " (x, y, heading)" } else { " (x, y: heading held at the INS value)" };
            let not_in_all = if e.in_all { "" } else { " (not in all)" };
            (e.name, format!("{}; defaults: {defaults}{stochastic}{sequential}{heading}{not_in_all}", e.description))
        })
        .collect()
}

impl EstimatorConfig {
    /// Reads `NAME` or `NAME:key=value,key=value` (the CLI form). Values are
    /// TOML values (`12`, `0.5`, `true`, `"text"`); a value that is not one
    /// is taken as a string.
    ///
    /// # Errors
    /// [`EstimatorError::UnknownEstimator`] for an unknown name (with the
    /// closest name as a hint), [`EstimatorError::BadConfig`] for an unknown
    /// or ill-typed parameter (naming it and the allowed ones) or a
    /// malformed list. Parameter *values* are checked by
    /// [`build`](EstimatorConfig::build).
    pub fn parse(text: &str) -> Result<EstimatorConfig, EstimatorError> {
        let name = text.split_once(':').map_or(text, |(n, _)| n).trim();
        let entry = lookup(name)?;
        let named = terrain_sim::named::parse(text, false).map_err(|m| bad(entry.name, m))?;
        (entry.from_table)(&named.options)
    }

    /// Reads a TOML table with `kind = "NAME"` and the parameters (an
    /// experiment file's `[[estimators]]` entry with any `label` removed).
    ///
    /// Takes the table by value or by reference.
    ///
    /// # Errors
    /// As [`parse`](EstimatorConfig::parse); also `BadConfig` for a missing
    /// or non-string `kind`.
    pub fn from_toml_table(table: impl Borrow<toml::Table>) -> Result<EstimatorConfig, EstimatorError> {
        let table = table.borrow();
        let kind = match table.get("kind") {
            Some(toml::Value::String(kind)) => kind,
            Some(other) => return Err(bad("?", format!("`kind` must be a string, got {other}"))),
            None => return Err(bad("?", format!("missing `kind`; valid estimators: {}", names().join(", ")))),
        };
        let entry = lookup(kind)?;
        let mut params = table.clone();
        params.remove("kind");
        (entry.from_table)(&params)
    }
}

fn bad(name: &str, message: String) -> EstimatorError {
    EstimatorError::BadConfig { name: name.to_string(), message }
}

/// The entry for `name`, or `UnknownEstimator` with the closest name.
fn lookup(name: &str) -> Result<&'static RegistryEntry, EstimatorError> {
    if let Some(entry) = REGISTRY.iter().find(|e| e.name == name) {
        return Ok(entry);
    }
    let closest = REGISTRY
        .iter()
        .map(|e| (strsim::damerau_levenshtein(name, e.name), e.name))
        .min()
        .filter(|(d, n)| *d <= 3.max(n.len() / 3));
    Err(EstimatorError::UnknownEstimator {
        name: name.to_string(),
        hint: closest.map_or_else(String::new, |(_, n)| format!(", did you mean `{n}`?")),
        valid: names().join(", "),
    })
}

/// A params struct as a TOML table.
fn to_table<P: Serialize>(params: &P) -> toml::Table {
    match toml::Value::try_from(params) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    }
}

/// Reads params `P` from `table` (no `kind`): an unknown key or a value of the
/// wrong type is a `BadConfig` naming the estimator and the key and listing
/// the allowed ones.
fn params_from_table<P: EstimatorParams>(table: &toml::Table) -> Result<P, EstimatorError> {
    let name = P::NAME;
    let allowed = to_table(&P::default());
    let allowed_list = || allowed.keys().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
    if let Some(key) = table.keys().find(|k| !allowed.contains_key(k.as_str())) {
        return Err(bad(name, format!("unknown parameter `{key}`; allowed parameters: {}", allowed_list())));
    }
    toml::Value::Table(table.clone()).try_into::<P>().map_err(|e| {
        // Name the offending key: the first that fails on its own.
        let key = table.iter().find(|(k, v)| {
            let one = toml::Table::from_iter([((*k).clone(), (*v).clone())]);
            toml::Value::Table(one).try_into::<P>().is_err()
        });
        let message = e.to_string().trim().to_string();
        match key {
            Some((k, v)) => {
                bad(name, format!("parameter `{k}` = {v}: {message}; allowed parameters: {}", allowed_list()))
            }
            None => bad(name, format!("{message}; allowed parameters: {}", allowed_list())),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serde_tag_equals_the_registry_name_for_every_entry() {
        for entry in registry() {
            let config = (entry.default)();
            assert_eq!(config.name(), entry.name);
            let value = toml::Value::try_from(&config).unwrap();
            assert_eq!(value.get("kind").and_then(|k| k.as_str()), Some(entry.name));
            let back: EstimatorConfig = value.try_into().unwrap();
            assert_eq!(back, config);
        }
    }

    #[test]
    fn all_defaults_leaves_out_listing_grid_and_the_entries_not_in_all() {
        let all: Vec<_> = all_defaults().iter().map(EstimatorConfig::name).collect();
        assert!(!all.contains(&"listing-grid"));
        let left_out: Vec<_> = registry().iter().filter(|e| !e.in_all).map(|e| e.name).collect();
        assert!(left_out.contains(&"listing-grid"));
        assert_eq!(all.len(), names().len() - left_out.len());
        assert!(names().contains(&"listing-grid"));
        let d = describe();
        assert_eq!(d.len(), names().len());
        let listing = d.iter().find(|(n, _)| *n == "listing-grid").unwrap();
        assert!(listing.1.contains("(not in all)") && listing.1.contains("s=12"), "{}", listing.1);
    }

    #[test]
    fn describe_marks_the_stochastic_estimators() {
        for ((name, text), entry) in describe().iter().zip(registry()) {
            assert_eq!(text.contains("(stochastic)"), entry.stochastic, "{name}: {text}");
        }
        assert!(registry().iter().any(|e| e.stochastic) && registry().iter().any(|e| !e.stochastic));
    }

    #[test]
    fn kebab_case_is_serdes() {
        assert!(is_kebab_case_of("gauss-newton", "GaussNewton"));
        assert!(is_kebab_case_of("lbfgs", "Lbfgs"));
        assert!(is_kebab_case_of("grid", "Grid"));
        assert!(!is_kebab_case_of("gauss_newton", "GaussNewton"));
        assert!(!is_kebab_case_of("gauss-newto", "GaussNewton"));
        assert!(!is_kebab_case_of("gauss-newtons", "GaussNewton"));
        assert!(!is_kebab_case_of("l-bfgs", "Lbfgs"));
        assert!(!is_kebab_case_of("", "Grid"));
    }

    #[test]
    fn cli_form_errors_name_the_problem() {
        let e = EstimatorConfig::parse("grid:levels").unwrap_err().to_string();
        assert!(e.contains("expected `key=value`"), "{e}");
        let e = EstimatorConfig::parse("grid:levels=2,levels=3").unwrap_err().to_string();
        assert!(e.contains("`levels` given twice"), "{e}");
        let e = EstimatorConfig::parse("grid:levels=1.5").unwrap_err().to_string();
        assert!(e.contains("parameter `levels` = 1.5") && e.contains("`max_moves`"), "{e}");
        let e = EstimatorConfig::parse("grid:stepm=1").unwrap_err().to_string();
        assert!(e.contains("unknown parameter `stepm`") && e.contains("`sigma_scale`"), "{e}");
        // An integer is accepted for a float parameter.
        assert_eq!(
            EstimatorConfig::parse("grid:sigma_scale=2").unwrap(),
            EstimatorConfig::Grid(GridParams { sigma_scale: 2.0, ..Default::default() })
        );
    }

    #[test]
    fn toml_tables_need_a_string_kind_and_reject_a_label() {
        let t: toml::Table = "levels = 2".parse().unwrap();
        assert!(EstimatorConfig::from_toml_table(&t).unwrap_err().to_string().contains("missing `kind`"));
        let t: toml::Table = "kind = 3".parse().unwrap();
        assert!(EstimatorConfig::from_toml_table(t).unwrap_err().to_string().contains("must be a string"));
        let t: toml::Table = "kind = \"grid\"\nlabel = \"x\"".parse().unwrap();
        assert!(EstimatorConfig::from_toml_table(&t).unwrap_err().to_string().contains("unknown parameter `label`"));
    }

    #[test]
    fn far_names_get_no_hint() {
        match EstimatorConfig::parse("zzzzzzzzzzzzzzzzzzz").unwrap_err() {
            EstimatorError::UnknownEstimator { hint, valid, .. } => {
                assert_eq!(hint, "");
                assert!(valid.contains("thesis-grid, listing-grid"));
            }
            other => panic!("{other}"),
        }
    }
}
