//! The estimators of an experiment as written (`estimators = ...`) and
//! checked into labelled configurations: shared by lock-in sweeps and walks.

use anyhow::{bail, Context, Result};
use estimators::EstimatorConfig;
use serde::{Deserialize, Serialize};

/// Estimators as written: `"all"`, one name, or a list of names,
/// `name:key=value` strings or tables (with an optional `label`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EstimatorsFile {
    /// `"all"` (every registered estimator `all` includes) or one name.
    One(String),
    /// A list.
    List(Vec<toml::Value>),
}

/// One estimator of the sweep, with the label its rows carry.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorChoice {
    /// The label (the name, or a table's `label`); unique in the experiment.
    pub label: String,
    /// The validated configuration.
    pub config: EstimatorConfig,
}

/// The estimators with their labels (a table may carry `label = "..."` to
/// tell two configurations of one kind apart). Labels must be unique.
pub(crate) fn estimator_choices(e: &EstimatorsFile) -> Result<Vec<EstimatorChoice>> {
    let choice = |label: String, config: EstimatorConfig| EstimatorChoice { label, config };
    let out: Vec<EstimatorChoice> = match e {
        EstimatorsFile::One(s) if s == "all" => {
            estimators::all_defaults().into_iter().map(|c| choice(c.name().to_string(), c)).collect()
        }
        EstimatorsFile::One(s) => {
            let c = EstimatorConfig::parse(s).context("`estimators`")?;
            vec![choice(c.name().to_string(), c)]
        }
        EstimatorsFile::List(list) => {
            if list.is_empty() {
                bail!("`estimators` is empty: give \"all\" or a list");
            }
            list.iter()
                .map(|v| match v {
                    toml::Value::String(s) => Ok(choice(s.clone(), EstimatorConfig::parse(s).context("`estimators`")?)),
                    toml::Value::Table(t) => {
                        let mut t = t.clone();
                        let label = match t.remove("label") {
                            None => None,
                            Some(toml::Value::String(l)) => Some(l),
                            Some(other) => bail!("`estimators`: `label` = {other}: must be a string"),
                        };
                        let c = EstimatorConfig::from_toml_table(t).context("`estimators`")?;
                        Ok(choice(label.unwrap_or_else(|| c.name().to_string()), c))
                    }
                    other => bail!("`estimators`: {other} is neither a name nor a table"),
                })
                .collect::<Result<_>>()?
        }
    };
    let mut seen = std::collections::BTreeSet::new();
    // Figures are named after labels made file-safe: two labels that become
    // one file name would draw one figure under two captions.
    let mut files = std::collections::BTreeMap::new();
    for c in &out {
        if crate::exec::output::non_finite(&c.label) {
            bail!("`estimators`: label `{}` reads as a number that is not finite in a table; choose another", c.label);
        }
        if !seen.insert(c.label.clone()) {
            bail!("`estimators`: `{}` appears twice; give one a `label`", c.label);
        }
        if let Some(other) = files.insert(crate::sinks::file_safe(&c.label), c.label.clone()) {
            bail!(
                "`estimators`: labels `{other}` and `{}` name the same figure files (`{}`); use letters, digits, `-` and `_` to tell them apart",
                c.label,
                crate::sinks::file_safe(&c.label)
            );
        }
    }
    Ok(out)
}
