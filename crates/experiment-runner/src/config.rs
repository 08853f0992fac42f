//! Experiment files: TOML, validated completely before any trial runs.
//!
//! One file is one experiment of one kind, `lock-in` (a sweep) or
//! `mapping` (a walker fusing scans into an altitude map). Results go to
//! `OUT/[SUITE/]NAME/`. See `experiments/*.toml` and the README.

use anyhow::{bail, Context, Result};
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig};
use serde::{Deserialize, Serialize};
use std::path::Path;
use terrain_sim::{NoiseKind, Pose, RangeVariance, Ranging, ScanPattern, TerrainSpec};

/// An experiment file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Experiment {
    /// A lock-in sweep.
    LockIn(LockInConfig),
    /// A walker building an altitude map.
    Mapping(MappingConfig),
}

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
}

fn one() -> u64 {
    1
}

/// The simulated world shared by both kinds.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Scan pattern: `thesis`, `erim` or `rect:...`.
    #[serde(default = "thesis")]
    pub pattern: String,
    /// Ranging: `march`, `exact`, `exact-bilinear`.
    #[serde(default)]
    pub ranging: Ranging,
    /// Noise: `none`, `gaussian`, `listing`.
    #[serde(default)]
    pub noise: NoiseKind,
    /// Range-variance constants: `listing` or `text`.
    #[serde(default = "listing")]
    pub noise_constants: String,
    /// Quantize ranges to 1.5 in.
    #[serde(default)]
    pub quantize: bool,
}

fn thesis() -> String {
    "thesis".into()
}
fn listing() -> String {
    "listing".into()
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            pattern: thesis(),
            ranging: Ranging::March,
            noise: NoiseKind::Gaussian,
            noise_constants: listing(),
            quantize: false,
        }
    }
}

/// True poses: the reference pose, a list, or a seeded sample over the map.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PosesConfig {
    /// `"reference"`: (150, -303.125, -120), level.
    Named(String),
    /// `[[x, y, z], ...]` or with angles `[x, y, z, az, el, roll]`.
    List(Vec<Vec<f64>>),
    /// `{ sample = N, seed = S, z_in = -120 }`.
    Sample(PoseSample),
}

/// A seeded sample of level poses whose noise-free scan has every beam on the map.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSample {
    /// Number of poses.
    pub sample: usize,
    /// Sampling seed.
    #[serde(default = "one")]
    pub seed: u64,
    /// Scanner z, inches (default -120: 120 in above the datum).
    #[serde(default = "z_default")]
    pub z_in: f64,
    /// Keep the scan footprint this far inside the map edges, inches (default 48).
    #[serde(default = "margin_default")]
    pub margin_in: f64,
}

fn z_default() -> f64 {
    -120.0
}
fn margin_default() -> f64 {
    48.0
}

impl Default for PosesConfig {
    fn default() -> Self {
        PosesConfig::Named("reference".into())
    }
}

/// Offset directions: N evenly spaced, or `"random"` (one uniform draw per trial).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Directions {
    /// N evenly spaced directions starting at +x; trial r uses direction r mod N.
    Even(usize),
    /// `"random"`.
    Random(String),
}

/// A rectangular grid of offsets: from `min_in` to `max_in` by `step_in`, on both axes.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetGrid {
    /// Smallest offset component, inches.
    pub min_in: f64,
    /// Largest offset component, inches.
    pub max_in: f64,
    /// Spacing, inches.
    pub step_in: f64,
}

/// Estimators: `"all"`, or a list of names, `name:key=value` strings or tables.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EstimatorsConfig {
    /// `"all"` (every registered estimator but `listing-grid`) or one name.
    One(String),
    /// A list.
    List(Vec<toml::Value>),
}

/// A lock-in sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockInConfig {
    /// Name, suite, description, seed (top-level keys of the file, read
    /// separately so that unknown keys are reported with their path).
    #[serde(skip_deserializing)]
    pub header: Header,
    /// Terrains (names as `--terrain` takes them).
    #[serde(default = "thesis_list")]
    pub terrains: Vec<String>,
    /// Stored map: `truth` (the default: a pre-stored map of the terrain) or
    /// `built:N` (a map fused from N stationary scans at the true pose, with
    /// unobserved cells read as altitude 0, the thesis's no-pre-stored-map case).
    #[serde(default = "truth")]
    pub map: String,
    /// True poses.
    #[serde(default)]
    pub poses: PosesConfig,
    /// Scanner and noise.
    #[serde(default)]
    pub world: WorldConfig,
    /// Criterion.
    #[serde(default)]
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    #[serde(default)]
    pub dropouts: DropoutPolicy,
    /// Assumed INS sigmas, inches.
    pub sigmas_in: Vec<f64>,
    /// Offset magnitudes, inches (with `directions`); or use `offset_grid`.
    #[serde(default)]
    pub offsets_in: Vec<f64>,
    /// Offset directions (default 8 evenly spaced).
    #[serde(default = "eight")]
    pub directions: Directions,
    /// Offsets on a grid instead of magnitudes and directions.
    #[serde(default)]
    pub offset_grid: Option<OffsetGrid>,
    /// Explicit offsets `[[dx, dy], ...]`, inches: a third way to give
    /// offsets (instead of `offsets_in` or `offset_grid`).
    #[serde(default)]
    pub offsets_xy_in: Vec<[f64; 2]>,
    /// Extra trials per axis point at the reference pose (150, -303.125,
    /// -120), after the `trials` on the sampled or listed poses: the
    /// thesis's pose is reported beside the many-pose figure.
    #[serde(default)]
    pub reference_trials: usize,
    /// Estimators.
    pub estimators: EstimatorsConfig,
    /// Frames per trial; each search starts from the last estimate.
    #[serde(default = "one_u32")]
    pub scans: u32,
    /// Trials per axis point.
    pub trials: usize,
    /// Lock-in tolerance on each axis, inches.
    #[serde(default = "three")]
    pub tolerance_in: f64,
    /// Claims checked against the results (see [`crate::claims`]).
    #[serde(default)]
    pub claims: Vec<ClaimConfig>,
}

fn thesis_list() -> Vec<String> {
    vec![thesis()]
}
fn truth() -> String {
    "truth".into()
}
fn eight() -> Directions {
    Directions::Even(8)
}
fn one_u32() -> u32 {
    1
}
fn three() -> f64 {
    3.0
}

/// A walker fusing scans into an altitude map.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MappingConfig {
    /// Name, suite, description, seed (top-level keys of the file, read
    /// separately so that unknown keys are reported with their path).
    #[serde(skip_deserializing)]
    pub header: Header,
    /// Terrain.
    #[serde(default = "thesis")]
    pub terrain: String,
    /// True pose `[x, y, z]` or `[x, y, z, az, el, roll]`.
    #[serde(default = "reference_pose")]
    pub pose: Vec<f64>,
    /// Scanner and noise.
    #[serde(default)]
    pub world: WorldConfig,
    /// Number of scans.
    pub scans: u32,
    /// Variance model: `listing`, `text`, `propagated`.
    #[serde(default = "listing")]
    pub variance: String,
    /// Mahalanobis gate in sigmas: omit for the variance model's preset
    /// (off for `listing` and `text`, 2.5 for `propagated`), 0 for off.
    #[serde(default)]
    pub gate: Option<f64>,
    /// Tracked cells: `beam:N` or `ROW:COL`.
    #[serde(default = "default_cells")]
    pub cells: Vec<String>,
    /// True displacement per scan `[dx, dy]`, inches (default: stationary).
    #[serde(default)]
    pub step_in: [f64; 2],
    /// INS error `[dx, dy]`, inches: without `correction` the map believes
    /// the INS pose, true pose plus this (default 0: the listing's belief).
    #[serde(default)]
    pub ins_offset_in: [f64; 2],
    /// For a walker whose pose is corrected by an estimator before each fusion.
    #[serde(default)]
    pub correction: Option<CorrectionConfig>,
    /// More true poses (a list or `{ sample = N, seed = S }`), run after
    /// `pose`; omit for `pose` alone. The pictures show the first run
    /// (`pose`, repeat 0); `runs.csv` and the claims cover every run.
    #[serde(default)]
    pub poses: Option<PosesConfig>,
    /// Runs per pose, each with its own noise seed (default 1).
    #[serde(default = "one_usize")]
    pub repeats: usize,
    /// Claims checked against the runs (see [`crate::claims`]).
    #[serde(default)]
    pub claims: Vec<ClaimConfig>,
}

fn one_usize() -> usize {
    1
}

fn reference_pose() -> Vec<f64> {
    vec![150.0, -303.125, -120.0]
}
fn default_cells() -> Vec<String> {
    vec!["beam:61".into(), "beam:204".into(), "beam:336".into()]
}

/// The estimator that corrects the believed pose before each fusion.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrectionConfig {
    /// Estimator (`name` or `name:key=value,...`). Each scan's search starts
    /// from the last estimate moved by `step_in` (the first from the INS
    /// pose) and matches against the pre-stored map (the terrain).
    pub estimator: String,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Criterion.
    #[serde(default)]
    pub criterion: CriterionKind,
}

/// What a claim measures. Lock-in: `lock-rate` (locked-in fraction after
/// `scan`, Wilson 95% interval), `stay-rate` (fraction whose final estimate
/// is the INS position, Wilson), `median-error` (median error norm after
/// `scan`, inches, bootstrap interval), `radius50` (the offset magnitude at
/// which the lock-in rate first falls below 50%, interpolated, bootstrap
/// interval). Mapping (means over runs, t interval): `cell-error` (signed
/// filtered error at `cell` after `scan`), `cell-abs-error`,
/// `mean-abs-cell-error` (|error| averaged over the tracked cells),
/// `raw-sd` (raw altitude scatter over all scans of a run), `map-bias`,
/// `map-rms`, `position-error` (believed minus true position after `scan`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Metric {
    /// Locked-in fraction.
    LockRate,
    /// Fraction that never left the INS position.
    StayRate,
    /// Median error norm.
    MedianError,
    /// 50% lock-in radius.
    Radius50,
    /// Signed cell error.
    CellError,
    /// Absolute cell error.
    CellAbsError,
    /// Mean absolute error over the tracked cells.
    MeanAbsCellError,
    /// Raw altitude scatter.
    RawSd,
    /// Map bias.
    MapBias,
    /// Map rms error.
    MapRms,
    /// Position error of the believed pose.
    PositionError,
}

impl Metric {
    /// The kebab-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Metric::LockRate => "lock-rate",
            Metric::StayRate => "stay-rate",
            Metric::MedianError => "median-error",
            Metric::Radius50 => "radius50",
            Metric::CellError => "cell-error",
            Metric::CellAbsError => "cell-abs-error",
            Metric::MeanAbsCellError => "mean-abs-cell-error",
            Metric::RawSd => "raw-sd",
            Metric::MapBias => "map-bias",
            Metric::MapRms => "map-rms",
            Metric::PositionError => "position-error",
        }
    }

    /// Whether the metric applies to lock-in sweeps (else to mapping runs).
    pub fn is_lockin(&self) -> bool {
        matches!(self, Metric::LockRate | Metric::StayRate | Metric::MedianError | Metric::Radius50)
    }

    /// Whether the value is a fraction (shown as a percentage).
    pub fn is_rate(&self) -> bool {
        matches!(self, Metric::LockRate | Metric::StayRate)
    }
}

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

/// A claim's role: a thesis claim (verdict reproduced / not reproduced /
/// explained) or a driftlock hypothesis that explains one (confirmed / refuted).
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
    /// Why the result differs from the thesis (turns "not reproduced" into "explained").
    #[serde(default)]
    pub explanation: String,
    /// Experiments (names in the same suite) that show the explanation.
    #[serde(default)]
    pub explained_by: Vec<String>,
}

impl ClaimConfig {
    fn validate(&self, lockin: bool, scans: u32) -> Result<()> {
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
        if let (Some(a), Some(b)) = (self.expect_min, self.expect_max) {
            if a > b {
                bail!("`claims` {id}: expect_min {a} > expect_max {b}");
            }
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
                    crate::mapping::parse_cell(c).with_context(|| format!("`claims` {id}: `cell`"))?;
                }
                _ => {}
            }
        } else if self.cell.is_some() {
            bail!("`claims` {id}: `cell` applies to mapping experiments");
        }
        if self.metric == Metric::Radius50 && (self.offset_xy_in.is_some()) {
            bail!("`claims` {id}: radius50 needs several offset magnitudes; drop `offset_xy_in`");
        }
        Ok(())
    }
}

fn validate_claims(claims: &[ClaimConfig], lockin: bool, scans: u32) -> Result<()> {
    let mut seen = std::collections::BTreeSet::new();
    for c in claims {
        c.validate(lockin, scans)?;
        if !seen.insert(c.id.clone()) {
            bail!("`claims`: id {:?} appears twice", c.id);
        }
    }
    Ok(())
}

/// Reads and fully validates an experiment file.
pub fn load(path: &Path) -> Result<Experiment> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("experiment file {}: cannot read", path.display()))?;
    parse(&text, &path.display().to_string())
}

/// The keys of [`Header`], read from the top level of every file.
const HEADER_KEYS: [&str; 4] = ["name", "suite", "description", "seed"];

/// Deserializes `table` as `T`, naming the key's path in errors.
fn from_table<T: serde::de::DeserializeOwned>(table: toml::Table, source: &str) -> Result<T> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let inner = one_line(&e.into_inner().to_string());
        if path == "." || path.is_empty() {
            anyhow::anyhow!("{source}: {inner}")
        } else {
            anyhow::anyhow!("{source}: key `{path}`: {inner}")
        }
    })
}

/// Parses and validates experiment text; `source` names it in errors.
pub fn parse(text: &str, source: &str) -> Result<Experiment> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{source}: TOML syntax error: {}", one_line(&e.to_string())))?;
    let kind = match table.remove("kind") {
        Some(toml::Value::String(k)) => k,
        Some(other) => bail!("{source}: key `kind` = {other}: must be \"lock-in\" or \"mapping\""),
        None => bail!("{source}: missing key `kind`: give kind = \"lock-in\" or kind = \"mapping\""),
    };
    let mut head = toml::Table::new();
    for k in HEADER_KEYS {
        if let Some(v) = table.remove(k) {
            head.insert(k.to_string(), v);
        }
    }
    let header: Header = from_table(head, source)?;
    let with_header_keys = |e: anyhow::Error| {
        let m = e.to_string();
        let top_level =
            m.split("key `").nth(1).and_then(|r| r.split('`').next()).is_some_and(|path| !path.contains('.'));
        if m.contains("unknown field") && top_level {
            anyhow::anyhow!("{m} (and the header keys `name`, `suite`, `description`, `seed`, `kind`)")
        } else {
            e
        }
    };
    let exp = match kind.as_str() {
        "lock-in" => {
            let mut c: LockInConfig = from_table(table, source).map_err(with_header_keys)?;
            c.header = header;
            Experiment::LockIn(c)
        }
        "mapping" => {
            let mut c: MappingConfig = from_table(table, source).map_err(with_header_keys)?;
            c.header = header;
            Experiment::Mapping(c)
        }
        other => bail!("{source}: key `kind` = {other:?}: must be \"lock-in\" or \"mapping\""),
    };
    exp.validate().with_context(|| source.to_string())?;
    Ok(exp)
}

/// Folds a multi-line message (toml's snippets) into one line.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('|') && !l.chars().all(|c| c == '^' || c == ' '))
        .collect::<Vec<_>>()
        .join(" ")
}

fn positive(what: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("`{what}` = {v}: must be a positive finite number");
    }
    Ok(())
}

impl Experiment {
    /// The header.
    pub fn header(&self) -> &Header {
        match self {
            Experiment::LockIn(c) => &c.header,
            Experiment::Mapping(c) => &c.header,
        }
    }

    /// `lock-in` or `mapping`.
    pub fn kind(&self) -> &'static str {
        match self {
            Experiment::LockIn(_) => "lock-in",
            Experiment::Mapping(_) => "mapping",
        }
    }

    /// Checks every value before anything runs.
    pub fn validate(&self) -> Result<()> {
        let h = self.header();
        if h.name.is_empty() || !h.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            bail!("`name` = {:?}: must be non-empty letters, digits, '-' or '_'", h.name);
        }
        if let Some(s) = &h.suite {
            if s.is_empty() || !s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
                bail!("`suite` = {s:?}: must be non-empty letters, digits, '-' or '_'");
            }
        }
        match self {
            Experiment::LockIn(c) => c.validate(),
            Experiment::Mapping(c) => c.validate(),
        }
    }
}

impl WorldConfig {
    /// Validates the names.
    pub fn validate(&self) -> Result<()> {
        ScanPattern::parse(&self.pattern).map_err(|e| anyhow::anyhow!("`world.pattern`: {e}"))?;
        RangeVariance::parse(&self.noise_constants).map_err(|e| anyhow::anyhow!("`world.noise_constants`: {e}"))?;
        Ok(())
    }
}

impl LockInConfig {
    fn validate(&self) -> Result<()> {
        self.world.validate()?;
        if self.terrains.is_empty() {
            bail!("`terrains` is empty: give at least one terrain");
        }
        for t in &self.terrains {
            TerrainSpec::parse(t).map_err(|e| anyhow::anyhow!("`terrains`: {e}"))?;
        }
        if self.map != "truth" {
            let n = self.map.strip_prefix("built:").and_then(|n| n.parse::<u32>().ok());
            if !matches!(n, Some(1..=1000)) {
                bail!("`map` = {:?}: must be \"truth\" or \"built:N\" with N in 1..=1000", self.map);
            }
        }
        if self.sigmas_in.is_empty() {
            bail!("`sigmas_in` is empty: give at least one sigma");
        }
        for s in &self.sigmas_in {
            positive("sigmas_in", *s)?;
        }
        let ways = usize::from(self.offset_grid.is_some())
            + usize::from(!self.offsets_in.is_empty())
            + usize::from(!self.offsets_xy_in.is_empty());
        if ways > 1 {
            bail!("give one of `offsets_in` (with `directions`), `offset_grid` and `offsets_xy_in`, not several");
        }
        for o in &self.offsets_xy_in {
            if !o.iter().all(|v| v.is_finite()) {
                bail!("`offsets_xy_in`: {o:?} must be two finite numbers of inches");
            }
        }
        match (&self.offset_grid, self.offsets_in.is_empty()) {
            (None, true) if self.offsets_xy_in.is_empty() => {
                bail!("`offsets_in` is empty: give offset magnitudes, an `offset_grid` or `offsets_xy_in`")
            }
            (None, true) => {}
            (Some(_), false) => unreachable!(),
            (Some(g), true) => {
                positive("offset_grid.step_in", g.step_in)?;
                if !(g.min_in.is_finite() && g.max_in.is_finite() && g.min_in <= g.max_in) {
                    bail!("`offset_grid`: need finite min_in <= max_in, got {} and {}", g.min_in, g.max_in);
                }
                if ((g.max_in - g.min_in) / g.step_in) > 400.0 {
                    bail!("`offset_grid`: at most 401 x 401 points");
                }
            }
            (None, false) => {
                for o in &self.offsets_in {
                    if !(o.is_finite() && *o >= 0.0) {
                        bail!("`offsets_in` = {o}: must be a non-negative finite number of inches");
                    }
                }
                match &self.directions {
                    Directions::Even(0) => bail!("`directions` = 0: must be at least 1 (or \"random\")"),
                    Directions::Random(s) if s != "random" => {
                        bail!("`directions` = {s:?}: must be a count or \"random\"")
                    }
                    _ => {}
                }
            }
        }
        if self.trials == 0 {
            bail!("`trials` = 0: must be at least 1");
        }
        if self.scans == 0 || self.scans > 1000 {
            bail!("`scans` = {}: must be in 1..=1000", self.scans);
        }
        if !(self.tolerance_in.is_finite() && self.tolerance_in >= 0.0) {
            bail!("`tolerance_in` = {}: must be a non-negative number of inches", self.tolerance_in);
        }
        let estimators = self.estimator_configs()?;
        for (label, e) in &estimators {
            e.build().with_context(|| format!("`estimators`: `{label}`"))?;
        }
        validate_poses(Some(&self.poses))?;
        if self.reference_trials > 0 && matches!(self.poses, PosesConfig::Named(_)) {
            bail!("`reference_trials` adds reference-pose trials to sampled or listed `poses`; with poses = \"reference\" use `trials`");
        }
        validate_claims(&self.claims, true, self.scans)?;
        for c in &self.claims {
            if let Some(e) = &c.estimator {
                if !estimators.iter().any(|(l, _)| l == e) {
                    bail!(
                        "`claims` {}: estimator `{e}` is not among the experiment's estimators ({})",
                        c.id,
                        estimators.iter().map(|(l, _)| l.as_str()).collect::<Vec<_>>().join(", ")
                    );
                }
            }
        }
        Ok(())
    }

    /// Whether offsets are given as `[dx, dy]` points (a grid or a list).
    pub fn xy_offsets(&self) -> bool {
        self.offset_grid.is_some() || !self.offsets_xy_in.is_empty()
    }

    /// The estimators with their labels (a table may carry `label = "..."`
    /// to tell two configurations of one kind apart). Labels are unique.
    pub fn estimator_configs(&self) -> Result<Vec<(String, EstimatorConfig)>> {
        let mut out: Vec<(String, EstimatorConfig)> = match &self.estimators {
            EstimatorsConfig::One(s) if s == "all" => {
                estimators::all_defaults().into_iter().map(|c| (c.name().to_string(), c)).collect()
            }
            EstimatorsConfig::One(s) => {
                let c = EstimatorConfig::parse(s).context("`estimators`")?;
                vec![(c.name().to_string(), c)]
            }
            EstimatorsConfig::List(list) => {
                if list.is_empty() {
                    bail!("`estimators` is empty: give \"all\" or a list");
                }
                list.iter()
                    .map(|v| match v {
                        toml::Value::String(s) => {
                            let c = EstimatorConfig::parse(s).context("`estimators`")?;
                            Ok((s.clone(), c))
                        }
                        toml::Value::Table(t) => {
                            let mut t = t.clone();
                            let label = t.remove("label").and_then(|l| l.as_str().map(String::from));
                            let c = EstimatorConfig::from_toml_table(t).context("`estimators`")?;
                            Ok((label.unwrap_or_else(|| c.name().to_string()), c))
                        }
                        other => bail!("`estimators`: {other} is neither a name nor a table"),
                    })
                    .collect::<Result<_>>()?
            }
        };
        let mut seen = std::collections::BTreeSet::new();
        for (l, _) in &out {
            if !seen.insert(l.clone()) {
                bail!("`estimators`: `{l}` appears twice; give one a `label`");
            }
        }
        out.shrink_to_fit();
        Ok(out)
    }
}

fn parse_cell_eq(a: &str, b: &str) -> bool {
    matches!((crate::mapping::parse_cell(a), crate::mapping::parse_cell(b)), (Ok(x), Ok(y)) if x == y)
}

/// Checks a `poses` value (lock-in or mapping).
pub fn validate_poses(poses: Option<&PosesConfig>) -> Result<()> {
    match poses {
        None => {}
        Some(PosesConfig::Named(n)) if n != "reference" => {
            bail!("`poses` = {n:?}: must be \"reference\", a list of poses or {{ sample = N, seed = S }}")
        }
        Some(PosesConfig::List(l)) if l.is_empty() => bail!("`poses` is empty"),
        Some(PosesConfig::List(l)) => {
            for p in l {
                pose_from_vec(p).context("`poses`")?;
            }
        }
        Some(PosesConfig::Sample(s)) => {
            if s.sample == 0 || s.sample > 100_000 {
                bail!("`poses.sample` = {}: must be in 1..=100000", s.sample);
            }
            if !s.z_in.is_finite() || !s.margin_in.is_finite() || s.margin_in < 0.0 {
                bail!("`poses`: z_in and margin_in must be finite, margin_in >= 0");
            }
        }
        _ => {}
    }
    Ok(())
}

/// A pose from `[x, y, z]` or `[x, y, z, az, el, roll]`.
pub fn pose_from_vec(v: &[f64]) -> Result<Pose> {
    let text = v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",");
    Pose::parse(&text).map_err(anyhow::Error::msg)
}

impl MappingConfig {
    fn validate(&self) -> Result<()> {
        self.world.validate()?;
        TerrainSpec::parse(&self.terrain).map_err(|e| anyhow::anyhow!("`terrain`: {e}"))?;
        pose_from_vec(&self.pose).context("`pose`")?;
        if self.scans == 0 || self.scans > 10_000 {
            bail!("`scans` = {}: must be in 1..=10000", self.scans);
        }
        if !["listing", "text", "propagated"].contains(&self.variance.as_str()) {
            bail!("`variance` = {:?}: valid models are listing, text, propagated", self.variance);
        }
        if let Some(g) = self.gate {
            if !(g.is_finite() && g >= 0.0) {
                bail!("`gate` = {g}: must be a non-negative number of sigmas (0 = off)");
            }
        }
        if self.step_in.iter().chain(&self.ins_offset_in).any(|v| !v.is_finite()) {
            bail!("`step_in` and `ins_offset_in` must be finite");
        }
        for cell in &self.cells {
            crate::mapping::parse_cell(cell).context("`cells`")?;
        }
        if let Some(c) = &self.correction {
            EstimatorConfig::parse(&c.estimator)
                .context("`correction.estimator`")?
                .build()
                .context("`correction.estimator`")?;
            positive("correction.sigma_in", c.sigma_in)?;
        }
        if self.repeats == 0 || self.repeats > 10_000 {
            bail!("`repeats` = {}: must be in 1..=10000", self.repeats);
        }
        validate_poses(self.poses.as_ref())?;
        validate_claims(&self.claims, false, self.scans)?;
        for c in &self.claims {
            if let Some(cell) = &c.cell {
                if !self.cells.iter().any(|t| parse_cell_eq(t, cell)) {
                    bail!(
                        "`claims` {}: cell `{cell}` is not among the tracked `cells` ({})",
                        c.id,
                        self.cells.join(", ")
                    );
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
kind = "lock-in"
name = "t"
sigmas_in = [6, 12]
offsets_in = [0, 6]
estimators = ["thesis-grid"]
trials = 2
"#;

    #[test]
    fn a_minimal_file_parses_with_defaults() {
        let Experiment::LockIn(c) = parse(GOOD, "t.toml").unwrap() else { panic!() };
        assert_eq!(c.tolerance_in, 3.0);
        assert_eq!(c.scans, 1);
        assert_eq!(c.terrains, vec!["thesis"]);
    }

    #[test]
    fn unknown_keys_name_the_file_path_and_allowed_keys() {
        let e = parse(&GOOD.replace("trials = 2", "trials = 2\n[world]\npatern = \"erim\""), "x.toml").unwrap_err();
        let m = format!("{e:#}");
        assert!(m.contains("x.toml") && m.contains("world.patern") && m.contains("pattern"), "{m}");
    }

    #[test]
    fn bad_values_name_the_allowed_range() {
        for (from, to, want) in [
            ("sigmas_in = [6, 12]", "sigmas_in = [-6]", "sigmas_in"),
            ("sigmas_in = [6, 12]", "sigmas_in = []", "empty"),
            ("trials = 2", "trials = 0", "at least 1"),
            ("[\"thesis-grid\"]", "[\"thesis-gird\"]", "thesis-grid"),
        ] {
            let e = parse(&GOOD.replace(from, to), "x.toml").unwrap_err();
            let m = format!("{e:#}");
            assert!(m.contains("x.toml") && m.contains(want), "{to}: {m}");
        }
    }

    #[test]
    fn syntax_errors_give_line_and_column() {
        let e = parse("kind = \"lock-in\"\nname = = 3\n", "s.toml").unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("line 2"), "{e}");
    }
}
