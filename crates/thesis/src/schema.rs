//! The claim schema: what a `[[claims]]` table of an experiment file says.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

pub use crate::metric::Metric;

/// Which true poses a claim covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseSelect {
    /// Every trial or run.
    #[default]
    All,
    /// All but those at the reference pose (the many-pose figure).
    Sampled,
    /// Only those at the reference pose (150, -303.125, -120).
    Reference,
}

/// How a claim's `ratio_min` / `ratio_max` band a start's offset against
/// sigma.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Band {
    /// The offset's norm over sigma.
    #[default]
    Norm,
    /// The larger axis component over sigma, as the thesis banded offsets
    /// ((21, 19) is below 2 sigma at sigma 12).
    PerAxis,
}

/// A claim's role: a thesis claim, or an explanation (a driftlock
/// hypothesis for why a thesis claim is contradicted, tested like any
/// claim). Both get reproduced / contradicted / inconclusive; only a thesis
/// claim can be explained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClaimRole {
    /// A claim of the thesis.
    #[default]
    Thesis,
    /// An explanation driftlock offers.
    Explanation,
}

/// One claim: what the thesis says, which trials or runs measure it, the
/// metric, the range of values that would reproduce it, and the
/// explanation shown when the result differs. Every selector is optional;
/// an omitted one selects everything. Offset bounds are inclusive.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimConfig {
    /// Short id, e.g. `3a`; the verdict table is sorted by it.
    pub id: String,
    /// The claim, in words.
    pub text: String,
    /// The thesis's figure, as text (e.g. "locked in after scan 1 (Fig. 16a)").
    pub thesis: String,
    /// `thesis` (default) or `explanation`.
    #[serde(default)]
    pub role: ClaimRole,
    /// What is measured.
    pub metric: Metric,
    /// Lock-in: the estimator label.
    #[serde(default)]
    pub estimator: Option<String>,
    /// Lock-in: the sigma, inches.
    #[serde(default)]
    pub sigma_in: Option<f64>,
    /// `rate-ratio`: the sigma of the denominator's selection (everything
    /// else selected as for the numerator), inches.
    #[serde(default)]
    pub versus_sigma_in: Option<f64>,
    /// Lock-in: smallest offset magnitude, inches.
    #[serde(default)]
    pub offset_min_in: Option<f64>,
    /// Lock-in: largest offset magnitude, inches.
    #[serde(default)]
    pub offset_max_in: Option<f64>,
    /// Lock-in: smallest offset / sigma.
    #[serde(default)]
    pub ratio_min: Option<f64>,
    /// Lock-in: largest offset / sigma.
    #[serde(default)]
    pub ratio_max: Option<f64>,
    /// Lock-in: how `ratio_min` / `ratio_max` measure the offset: `norm`
    /// (default) or `per-axis` (the thesis's bands).
    #[serde(default)]
    pub band: Band,
    /// Lock-in: exactly this offset `[dx, dy]`, inches.
    #[serde(default)]
    pub offset_xy_in: Option<[f64; 2]>,
    /// The scan after which to measure (1-based; default the last).
    #[serde(default)]
    pub scan: Option<u32>,
    /// Which poses: `all` (default), `sampled` or `reference`.
    #[serde(default)]
    pub poses: PoseSelect,
    /// Mapping: the tracked cell (`beam:N` or `ROW:COL`) for cell metrics.
    #[serde(default)]
    pub cell: Option<String>,
    /// The claim holds when the value is at least this.
    #[serde(default)]
    pub expect_min: Option<f64>,
    /// The claim holds when the value is at most this.
    #[serde(default)]
    pub expect_max: Option<f64>,
    /// A note on the result: a template whose figures are `{ID.FIELD}`
    /// references to claims of the suite (see [`crate::render`]), never
    /// typed by hand.
    #[serde(default)]
    pub explanation: String,
    /// Ids of explanation claims (`role = "explanation"`, in any experiment
    /// of the suite): a contradicted thesis claim is explained when all of
    /// them are reproduced.
    #[serde(default)]
    pub explained_by: Vec<String>,
}

impl ClaimConfig {
    /// Checks the claim for an experiment of the given kind and number of scans.
    pub fn validate(&self, lockin: bool, scans: u32) -> Result<()> {
        let id = &self.id;
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.') {
            bail!("`claims`: id {id:?} must be non-empty letters, digits, '-', '_' or '.'");
        }
        if self.metric.is_lockin() != lockin {
            bail!(
                "`claims` {id}: metric `{}` applies to {} experiments; this is a {} experiment",
                self.metric.name(),
                if self.metric.is_lockin() { "lock-in" } else { "mapping" },
                if lockin { "lock-in" } else { "mapping" }
            );
        }
        if self.expect_min.is_none() && self.expect_max.is_none() {
            bail!("`claims` {id}: give `expect_min`, `expect_max` or both");
        }
        for (k, v) in [("expect_min", self.expect_min), ("expect_max", self.expect_max)] {
            if v.is_some_and(|v| !v.is_finite()) {
                bail!("`claims` {id}: `{k}` = {}: must be a finite number", v.unwrap_or_default());
            }
        }
        if let (Some(a), Some(b)) = (self.expect_min, self.expect_max) {
            if a > b {
                bail!("`claims` {id}: expect_min {a} > expect_max {b}");
            }
        }
        if let Some(v) = self.sigma_in {
            if !(v.is_finite() && v > 0.0) {
                bail!("`claims` {id}: `sigma_in` = {v}: must be a positive number of inches (one of the experiment's sigmas)");
            }
        }
        for (k, v) in [
            ("offset_min_in", self.offset_min_in),
            ("offset_max_in", self.offset_max_in),
            ("ratio_min", self.ratio_min),
            ("ratio_max", self.ratio_max),
        ] {
            if v.is_some_and(|v| !(v.is_finite() && v >= 0.0)) {
                bail!("`claims` {id}: `{k}` = {}: must be a finite number >= 0", v.unwrap_or_default());
            }
        }
        for (lo, hi, a, b) in [
            ("offset_min_in", "offset_max_in", self.offset_min_in, self.offset_max_in),
            ("ratio_min", "ratio_max", self.ratio_min, self.ratio_max),
        ] {
            if let (Some(a), Some(b)) = (a, b) {
                if a > b {
                    bail!("`claims` {id}: `{lo}` = {a} > `{hi}` = {b}: the range is empty");
                }
            }
        }
        match (self.metric == Metric::RateRatio, self.sigma_in, self.versus_sigma_in) {
            (true, Some(a), Some(b)) => {
                if !(b.is_finite() && b > 0.0) {
                    bail!("`claims` {id}: `versus_sigma_in` = {b}: must be a positive number of inches (one of the experiment's sigmas)");
                }
                if (a - b).abs() < 1e-9 {
                    bail!("`claims` {id}: `versus_sigma_in` = {b} is `sigma_in`: the ratio would be 1");
                }
            }
            (true, _, _) => {
                bail!("`claims` {id}: rate-ratio needs `sigma_in` (numerator) and `versus_sigma_in` (denominator)")
            }
            (false, _, Some(_)) => bail!("`claims` {id}: `versus_sigma_in` applies only to the rate-ratio metric"),
            (false, _, None) => {}
        }
        if let Some(k) = self.scan {
            if k == 0 || k > scans {
                bail!("`claims` {id}: scan {k} must be in 1..={scans}");
            }
        }
        if !lockin {
            for (k, set) in [
                ("estimator", self.estimator.is_some()),
                ("sigma_in", self.sigma_in.is_some()),
                ("offset_min_in", self.offset_min_in.is_some()),
                ("offset_max_in", self.offset_max_in.is_some()),
                ("ratio_min", self.ratio_min.is_some()),
                ("ratio_max", self.ratio_max.is_some()),
                ("band", self.band != Band::Norm),
                ("offset_xy_in", self.offset_xy_in.is_some()),
            ] {
                if set {
                    bail!("`claims` {id}: `{k}` selects lock-in trials; a mapping experiment has none");
                }
            }
            let needs_cell = matches!(self.metric, Metric::CellError | Metric::CellAbsError);
            match (&self.cell, needs_cell) {
                (None, true) => bail!("`claims` {id}: metric `{}` needs `cell`", self.metric.name()),
                (Some(_), false) => bail!("`claims` {id}: `cell` applies only to cell-error and cell-abs-error"),
                (Some(c), true) => {
                    elevation_map::TrackedCell::parse(c)
                        .map_err(anyhow::Error::msg)
                        .with_context(|| format!("`claims` {id}: `cell`"))?;
                }
                _ => {}
            }
        } else if self.cell.is_some() {
            bail!("`claims` {id}: `cell` applies to mapping experiments");
        }
        crate::explain::references(&self.explanation).with_context(|| format!("`claims` {id}: `explanation`"))?;
        if self.role == ClaimRole::Explanation && !self.explained_by.is_empty() {
            bail!("`claims` {id}: an explanation claim cannot itself be explained; drop `explained_by`");
        }
        if self.explained_by.iter().any(|e| e == id) {
            bail!("`claims` {id}: `explained_by` names the claim itself");
        }
        if self.metric == Metric::Radius50 && (self.offset_xy_in.is_some()) {
            bail!("`claims` {id}: radius50 needs several offset magnitudes; drop `offset_xy_in`");
        }
        Ok(())
    }
}
