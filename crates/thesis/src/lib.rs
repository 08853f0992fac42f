//! # thesis
//!
//! M. D. Rickenbach, *Correction of Inertial Navigation System Drift Errors
//! for an Autonomous Land Vehicle Using Optical Radar Terrain Data*, M.S.
//! thesis, Naval Postgraduate School, 1987, checked against driftlock's
//! results.
//!
//! An experiment file may carry `[[claims]]` tables ([`ClaimConfig`]). After
//! the run, each claim selects trials (`trials.csv`) or walker runs
//! (`runs.csv`), computes its metric with a 95% interval and gives a
//! verdict:
//!
//! - a claim is **reproduced** when its 95% interval lies inside
//!   `[expect_min, expect_max]`, **contradicted** when it lies outside,
//!   **inconclusive** when it straddles an end ([`interval_verdict`]); the
//!   report names the interval that decided;
//! - an explanation is itself a claim (`role = "explanation"`: a metric, a
//!   selection, an expected range and a verdict); a contradicted thesis
//!   claim is **explained** only when every explanation claim its
//!   `explained_by` names (ids, in any experiment of the suite) is
//!   reproduced ([`resolve`]). The `explanation` note is a template whose
//!   figures come from the results ([`render`]).
//!
//! Intervals: for lock-in rates a pose-clustered percentile bootstrap
//! (poses resampled with replacement, [`pose_bootstrap`]) beside Wilson's;
//! the clustered one decides, Wilson's when there are fewer than
//! [`MIN_CLUSTERS`] poses or the clustered one is narrower. A percentile
//! bootstrap over trials for the median error and the 50% lock-in radius;
//! Student's t for mapping claims, over poses: the runs (repeats) at one
//! pose are averaged first, because they share its terrain, and `n` counts
//! poses. Every bootstrap draws from a seed derived from the experiment's
//! seed and the claim id, so reruns are identical. The results go to
//! `claims.json` of the experiment (own verdicts), and the suite report
//! opens with a table of them (final verdicts).
//!
//! The runner knows nothing of this crate: [`Claims`] implements its
//! extension hook ([`experiment_runner::kinds::checks::Checks`]) and the
//! `driftlock` binary registers it.
#![warn(missing_docs)]

mod evaluate;
mod explain;
mod metric;
pub mod observability;
mod results;
mod schema;
mod suite;
mod verdict;

pub use evaluate::{evaluate_lockin, evaluate_mapping, radius50};
pub use explain::{references, render, resolve, FIELDS};
pub use results::{read, section, table, write, ClaimResult};
pub use schema::{Band, ClaimConfig, ClaimRole, Metric, PoseSelect};
pub use suite::{explanations, suite_section};
pub use verdict::{interval_verdict, pose_bootstrap, Verdict, MIN_CLUSTERS};

use anyhow::{bail, Result};
use experiment_runner::kinds::checks::{CheckSet, Checks, Results};
use experiment_runner::kinds::Experiment;
use std::path::Path;

/// The `[[claims]]` extension.
#[derive(Debug, Clone, Copy, Default)]
pub struct Claims;

/// The claims of one experiment.
#[derive(Debug, Clone)]
pub struct ClaimSet {
    claims: Vec<ClaimConfig>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ClaimsKey {
    claims: Vec<ClaimConfig>,
}

impl Checks for Claims {
    fn key(&self) -> &'static str {
        "claims"
    }

    fn parse(&self, value: &toml::Value, experiment: &Experiment) -> Result<Box<dyn CheckSet>> {
        let table = toml::Value::Table(toml::Table::from_iter([("claims".to_string(), value.clone())]));
        let key: ClaimsKey = serde_path_to_error::deserialize(table).map_err(|e| {
            let path = e.path().to_string();
            anyhow::anyhow!("key `{path}`: {}", experiment_runner::spec::one_line(&e.into_inner().to_string()))
        })?;
        let claims = key.claims;
        let (lockin, scans) = match experiment {
            Experiment::LockIn(s) => (true, s.scans),
            Experiment::Mapping(s) => (false, s.scans),
            Experiment::Walk(_) => bail!("`claims` apply to lock-in and mapping experiments, not to kind \"walk\""),
        };
        let mut seen = std::collections::BTreeSet::new();
        for c in &claims {
            c.validate(lockin, scans)?;
            if !seen.insert(c.id.clone()) {
                bail!("`claims`: id {:?} appears twice", c.id);
            }
        }
        match experiment {
            Experiment::LockIn(s) => {
                let labels = s.labels();
                for c in &claims {
                    if let Some(e) = &c.estimator {
                        if !labels.contains(&e.as_str()) {
                            bail!(
                                "`claims` {}: estimator `{e}` is not among the experiment's estimators ({})",
                                c.id,
                                labels.join(", ")
                            );
                        }
                    }
                }
            }
            Experiment::Mapping(s) => {
                for c in &claims {
                    if let Some(cell) = &c.cell {
                        let want = elevation_map::TrackedCell::parse(cell).ok();
                        if !s.cells.iter().any(|t| Some(t.value) == want) {
                            bail!(
                                "`claims` {}: cell `{cell}` is not among the tracked `cells` ({})",
                                c.id,
                                s.cells.iter().map(|t| t.text.as_str()).collect::<Vec<_>>().join(", ")
                            );
                        }
                    }
                }
            }
            Experiment::Walk(_) => unreachable!("refused above"),
        }
        Ok(Box::new(ClaimSet { claims }))
    }

    fn suite_section(&self, suite_dir: &Path, experiments: &[String]) -> Result<String> {
        suite_section(suite_dir, experiments)
    }
}

impl CheckSet for ClaimSet {
    fn quick_keeps_axes(&self) -> bool {
        !self.claims.is_empty()
    }

    fn evaluate(&self, dir: &Path, results: Results<'_>) -> Result<String> {
        let evaluated = match results {
            Results::LockIn { spec, rows } => {
                evaluate_lockin(&self.claims, rows, &spec.header.name, spec.scans, spec.header.seed, spec.tolerance_in)
            }
            Results::Mapping { spec, runs } => {
                let cells: Vec<String> = spec.tracked().iter().map(ToString::to_string).collect();
                evaluate_mapping(&self.claims, runs, &cells, &spec.header.name, spec.scans)
            }
        };
        if !evaluated.is_empty() {
            write(dir, &evaluated)?;
        }
        Ok(section(&evaluated))
    }
}
