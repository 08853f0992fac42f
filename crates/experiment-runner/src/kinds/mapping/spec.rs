//! A `mapping` experiment file: its keys as written ([`MappingFile`]) and
//! checked ([`MappingSpec`]), and how `--quick` shrinks it.

use crate::exec::limits;
use crate::spec::{pose_from_vec, Header, Parsed, PosesFile, PosesSpec, WorldSpec};
use anyhow::{bail, Context, Result};
use elevation_map::{TrackedCell, UnmodelledVariance, VarianceModel};
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig};
use serde::Deserialize;
use terrain_sim::{Pose, TerrainSpec};

/// The keys of a mapping file (besides the header), as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MappingFile {
    /// Terrain.
    #[serde(default = "thesis")]
    pub terrain: Parsed<TerrainSpec>,
    /// True pose `[x, y, z]` or `[x, y, z, az, el, roll]`.
    #[serde(default = "reference_pose")]
    pub pose: Vec<f64>,
    /// Scanner and noise.
    #[serde(default)]
    pub world: WorldSpec,
    /// Number of scans.
    pub scans: u32,
    /// Variance model: `listing`, `text`, `propagated`.
    #[serde(default = "listing")]
    pub variance: Parsed<VarianceModel>,
    /// Variance added for what the model leaves out: `none` (the default)
    /// or `walls`, or a list of them (`["none", "walls"]`): every run is
    /// repeated with each, on the same scans.
    #[serde(default)]
    pub unmodelled: Option<UnmodelledFile>,
    /// Mahalanobis gate in sigmas: omit for the variance model's preset
    /// (off for `listing` and `text`, 2.5 for `propagated`), 0 for off.
    #[serde(default)]
    pub gate: Option<f64>,
    /// Tracked cells: `beam:N` or `ROW:COL` (default: the walker's, beams 61, 204 and 336).
    #[serde(default = "default_cells")]
    pub cells: Vec<Parsed<TrackedCell>>,
    /// True displacement per scan `[dx, dy]`, inches (default: stationary).
    #[serde(default)]
    pub step_in: [f64; 2],
    /// INS error `[dx, dy]`, inches.
    #[serde(default)]
    pub ins_offset_in: [f64; 2],
    /// A correction of the believed pose before each fusion.
    #[serde(default)]
    pub correction: Option<CorrectionFile>,
    /// More true poses, run after `pose`.
    #[serde(default)]
    pub poses: Option<PosesFile>,
    /// Runs per pose, each with its own noise seed (default 1).
    #[serde(default = "one_usize")]
    pub repeats: usize,
    /// Published figures the first run's report shows beside its own.
    #[serde(default)]
    pub expected: Option<ExpectedFile>,
}

/// `unmodelled` as written: one name or a list of names.
#[derive(Debug, Clone)]
pub enum UnmodelledFile {
    /// One term for every run.
    One(Parsed<UnmodelledVariance>),
    /// Every run repeated with each term.
    Many(Vec<Parsed<UnmodelledVariance>>),
}

/// A name, or a list of names, each parsed with its valid names in the error.
impl<'de> Deserialize<'de> for UnmodelledFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = UnmodelledFile;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "a name ({}) or a list of names", elevation_map::variance::UNMODELLED_NAMES.join(", "))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<UnmodelledFile, E> {
                Parsed::new(v).map(UnmodelledFile::One).map_err(E::custom)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<UnmodelledFile, A::Error> {
                let mut list = Vec::new();
                while let Some(item) = seq.next_element::<Parsed<UnmodelledVariance>>()? {
                    list.push(item);
                }
                Ok(UnmodelledFile::Many(list))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `[expected]` as written: figures from elsewhere (a paper, a thesis) for
/// the report to show beside the walker's own.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpectedFile {
    /// Where the figures come from; it heads the report's column (`thesis`).
    pub source: String,
    /// Final filtered error per tracked cell (`"beam:61" = 0.25`), inches.
    #[serde(default)]
    pub final_error_in: std::collections::BTreeMap<String, f64>,
    /// Raw altitude scatter (standard deviation over all scans), inches.
    #[serde(default)]
    pub raw_sd_in: Option<f64>,
}

/// Checked `[expected]` figures.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpectedSpec {
    /// Where the figures come from.
    pub source: String,
    /// Final filtered error per tracked cell, inches.
    pub final_error_in: Vec<(TrackedCell, f64)>,
    /// Raw altitude scatter, inches.
    pub raw_sd_in: Option<f64>,
}

fn thesis() -> Parsed<TerrainSpec> {
    Parsed { text: "thesis".into(), value: TerrainSpec::default() }
}
fn reference_pose() -> Vec<f64> {
    let p = Pose::reference();
    vec![p.x_in, p.y_in, p.z_in]
}
fn listing() -> Parsed<VarianceModel> {
    Parsed { text: "listing".into(), value: VarianceModel::Listing }
}
fn default_cells() -> Vec<Parsed<TrackedCell>> {
    let text = |c: &TrackedCell| match c {
        TrackedCell::Beam(n) => format!("beam:{n}"),
        other => other.to_string(),
    };
    TrackedCell::thesis_defaults().into_iter().map(|c| Parsed { text: text(&c), value: c }).collect()
}
fn one_usize() -> usize {
    1
}

/// `correction = { ... }` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrectionFile {
    /// Estimator (`name` or `name:key=value,...`).
    pub estimator: Parsed<EstimatorConfig>,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Criterion.
    #[serde(default)]
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    #[serde(default)]
    pub dropouts: DropoutPolicy,
}

/// The estimator that corrects the believed pose before each fusion: a
/// tracker started at the first INS pose, each frame's motion the true
/// displacement per scan, matched against the pre-stored map (the terrain).
#[derive(Debug, Clone)]
pub struct CorrectionSpec {
    /// The estimator.
    pub estimator: EstimatorConfig,
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// Criterion.
    pub criterion: CriterionKind,
    /// Dropout policy of the range criterion.
    pub dropouts: DropoutPolicy,
}

/// A checked mapping experiment.
#[derive(Debug, Clone)]
pub struct MappingSpec {
    /// Name, suite, description, seed.
    pub header: Header,
    /// Terrain, with its text.
    pub terrain: Parsed<TerrainSpec>,
    /// The first run's true pose.
    pub pose: Pose,
    /// Scanner and noise.
    pub world: WorldSpec,
    /// Scans per run.
    pub scans: u32,
    /// Variance model.
    pub variance: VarianceModel,
    /// Gate override in sigmas (`None`: the model's preset; 0: off).
    pub gate: Option<f64>,
    /// The unmodelled-variance terms, each run once per term on the same
    /// scans; the first decides the first run's files and the statistics
    /// over runs (never empty, `[none]` by default).
    pub unmodelled: Vec<UnmodelledVariance>,
    /// Tracked cells, with their text.
    pub cells: Vec<Parsed<TrackedCell>>,
    /// True displacement per scan.
    pub step_in: [f64; 2],
    /// INS error.
    pub ins_offset_in: [f64; 2],
    /// Pose correction before fusion.
    pub correction: Option<CorrectionSpec>,
    /// More true poses after `pose`.
    pub poses: Option<PosesSpec>,
    /// Runs per pose.
    pub repeats: usize,
    /// Figures from elsewhere for the report.
    pub expected: Option<ExpectedSpec>,
}

impl MappingFile {
    /// Checks every value; returns the checked experiment.
    pub fn check(self, header: Header) -> Result<MappingSpec> {
        let pose = pose_from_vec(&self.pose).context("`pose`")?;
        if self.scans == 0 || self.scans > 10_000 {
            bail!("`scans` = {}: must be in 1..=10000", self.scans);
        }
        if let Some(g) = self.gate {
            if !(g.is_finite() && g >= 0.0) {
                bail!("`gate` = {g}: must be a non-negative number of sigmas (0 = off)");
            }
        }
        if self.step_in.iter().chain(&self.ins_offset_in).any(|v| !v.is_finite()) {
            bail!("`step_in` and `ins_offset_in` must be finite");
        }
        for (what, v) in [("step_in", self.step_in), ("ins_offset_in", self.ins_offset_in)] {
            for x in v {
                limits::check_length(what, x)?;
            }
        }
        limits::check_list("cells", self.cells.len())?;
        let unmodelled = match self.unmodelled {
            None => vec![UnmodelledVariance::None],
            Some(UnmodelledFile::One(u)) => vec![u.value],
            Some(UnmodelledFile::Many(list)) => {
                if list.is_empty() {
                    bail!(
                        "`unmodelled` = []: give at least one of {}",
                        elevation_map::variance::UNMODELLED_NAMES.join(", ")
                    );
                }
                let mut seen = Vec::new();
                for u in &list {
                    if seen.contains(&u.value) {
                        bail!("`unmodelled`: `{}` is listed twice", u.text);
                    }
                    seen.push(u.value);
                }
                seen
            }
        };
        let correction = match self.correction {
            None => None,
            Some(c) => {
                crate::spec::sigma("correction.sigma_in", c.sigma_in)?;
                limits::check_length("correction.sigma_in", c.sigma_in)?;
                limits::check_estimator_at("`correction.estimator`", &c.estimator.value, c.sigma_in)?;
                Some(CorrectionSpec {
                    estimator: c.estimator.value,
                    sigma_in: c.sigma_in,
                    criterion: c.criterion,
                    dropouts: c.dropouts,
                })
            }
        };
        if self.repeats == 0 || self.repeats > 10_000 {
            bail!("`repeats` = {}: must be in 1..=10000", self.repeats);
        }
        let poses = self.poses.as_ref().map(PosesFile::check).transpose()?;
        let pose_count = 1 + poses.as_ref().map_or(0, PosesSpec::len) as u128;
        limits::check_units(
            pose_count * self.repeats as u128 * unmodelled.len() as u128,
            u128::from(self.scans),
            &format!("{pose_count} poses x {} repeats, a row per scan", self.repeats),
        )?;
        let expected = match self.expected {
            None => None,
            Some(e) => {
                if e.source.trim().is_empty() {
                    bail!("`expected.source` is empty: name where the figures come from");
                }
                let mut cells = Vec::new();
                for (k, v) in &e.final_error_in {
                    let cell =
                        TrackedCell::parse(k).map_err(anyhow::Error::msg).context("`expected.final_error_in`")?;
                    if !self.cells.iter().any(|c| c.value == cell) {
                        bail!(
                            "`expected.final_error_in`: cell `{k}` is not among the tracked `cells` ({})",
                            self.cells.iter().map(|c| c.text.as_str()).collect::<Vec<_>>().join(", ")
                        );
                    }
                    if !v.is_finite() {
                        bail!("`expected.final_error_in` `{k}` = {v}: must be a finite number of inches");
                    }
                    cells.push((cell, *v));
                }
                if let Some(r) = e.raw_sd_in {
                    if !(r.is_finite() && r >= 0.0) {
                        bail!("`expected.raw_sd_in` = {r}: must be a non-negative number of inches");
                    }
                }
                Some(ExpectedSpec { source: e.source, final_error_in: cells, raw_sd_in: e.raw_sd_in })
            }
        };
        Ok(MappingSpec {
            header,
            terrain: self.terrain,
            pose,
            world: self.world,
            scans: self.scans,
            variance: self.variance.value,
            gate: self.gate,
            unmodelled,
            cells: self.cells,
            step_in: self.step_in,
            ins_offset_in: self.ins_offset_in,
            correction,
            poses,
            repeats: self.repeats,
            expected,
        })
    }
}

impl MappingSpec {
    /// Shrinks to a smoke run (`--quick`): at most 4 scans; with `keep_axes`
    /// (checks select on the runs) the scans are kept and at most 4 sampled
    /// poses and 2 repeats run instead.
    pub fn shrink(&mut self, keep_axes: bool) {
        if keep_axes {
            if let Some(p) = &mut self.poses {
                p.truncate(4);
            }
            self.repeats = self.repeats.min(2);
        } else {
            self.scans = self.scans.min(4);
        }
    }

    /// The tracked cells.
    pub fn tracked(&self) -> Vec<TrackedCell> {
        self.cells.iter().map(|c| c.value).collect()
    }
}
