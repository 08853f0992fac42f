//! The experiment kinds, one module each, and the one list of them.
//!
//! A kind is a module with a spec type (its keys of an experiment file,
//! checked), a plan that implements [`crate::exec::ExperimentKind`] (its
//! units of work, how a unit becomes rows, what it writes at the end), and
//! `redraw` for `driftlock plot`.
//! Adding a kind is its module plus one line in `kinds!` below.

pub mod checks;
pub mod lockin;
pub mod mapping;
pub mod walk;

use crate::exec::manifest::Manifest;
use crate::exec::{execute, output, ExperimentKind, RunHead, RunOptions};
use crate::spec::{self, Header};
use anyhow::{Context, Result};
use checks::{CheckSet, Checks};
use std::path::{Path, PathBuf};

macro_rules! kinds {
    ($( $variant:ident($module:ident, $file:ty => $spec:ty, $plan:ident) = $name:literal; )+) => {
        /// Every kind name, in list order.
        pub const KIND_NAMES: &[&str] = &[$($name),+];

        /// A checked experiment of any kind.
        #[derive(Debug, Clone)]
        #[allow(clippy::large_enum_variant)] // one per loaded file: size does not matter
        pub enum Experiment {
            $(
                #[doc = concat!("`kind = \"", $name, "\"`.")]
                $variant($spec),
            )+
        }

        impl Experiment {
            /// Reads the kind's keys into its checked spec.
            fn from_parts(parts: spec::FileParts, source: &str) -> Result<Experiment> {
                let spec::FileParts { kind, header, table, .. } = parts;
                match kind.as_str() {
                    $(
                        $name => {
                            let file: $file = spec::kind_table(table, source)?;
                            header.validate().with_context(|| source.to_string())?;
                            Ok(Experiment::$variant(file.check(header).with_context(|| source.to_string())?))
                        }
                    )+
                    other => unreachable!("kind {other} was checked by spec::split"),
                }
            }

            /// The header.
            pub fn header(&self) -> &Header {
                match self {
                    $( Experiment::$variant(s) => &s.header, )+
                }
            }

            /// The kind's name.
            pub fn kind(&self) -> &'static str {
                match self {
                    $( Experiment::$variant(_) => $name, )+
                }
            }

            /// Shrinks to a smoke run (`--quick`).
            pub fn shrink(&mut self, keep_axes: bool) {
                match self {
                    $( Experiment::$variant(s) => s.shrink(keep_axes), )+
                }
            }
        }

        impl Loaded {
            /// Builds the plan: terrains, poses, maps, estimators and the
            /// units of work, everything checked, before any output.
            pub fn plan(&self) -> Result<Plan<'_>> {
                let runner: Box<dyn PlanRunner + '_> = match &self.experiment {
                    $( Experiment::$variant(s) => Box::new($module::$plan::new(s, &self.checks).with_context(|| self.source.clone())?), )+
                };
                Ok(Plan { loaded: self, runner })
            }

            /// Redraws a finished experiment directory from its tables.
            pub fn redraw(&self, dir: &Path) -> Result<()> {
                self.plan()?.runner.redraw(dir)
            }

            /// Merges shard directories (with their manifests) into `out`; returns the units merged.
            pub fn merge(&self, dirs: &[PathBuf], manifests: &[Manifest], out: &Path, force: bool) -> Result<u64> {
                self.plan()?.runner.merge(dirs, manifests, out, force)
            }
        }
    };
}

kinds! {
    LockIn(lockin, lockin::LockInFile => lockin::LockInSpec, LockInPlan) = "lock-in";
    Mapping(mapping, mapping::MappingFile => mapping::MappingSpec, MappingPlan) = "mapping";
    Walk(walk, walk::WalkFile => walk::WalkSpec, WalkPlan) = "walk";
}

/// A plan the executor can run, whatever its kind.
trait PlanRunner {
    /// Runs it into `dir`; returns the units run now and the units in all.
    fn execute(&self, head: &RunHead<'_>, dir: &Path, opts: &RunOptions) -> Result<(u64, u64)>;

    /// Redraws a finished directory ([`crate::exec::redraw`]).
    fn redraw(&self, dir: &Path) -> Result<()>;

    /// Merges shard directories into `out` ([`crate::exec::merge`]).
    fn merge(&self, dirs: &[PathBuf], manifests: &[Manifest], out: &Path, force: bool) -> Result<u64>;

    /// The name of its table (`trials.csv`) and of its units (`trials`).
    fn names(&self) -> (&'static str, &'static str);
}

impl<K: ExperimentKind> PlanRunner for K {
    fn execute(&self, head: &RunHead<'_>, dir: &Path, opts: &RunOptions) -> Result<(u64, u64)> {
        Ok((execute(self, head, dir, opts)?, self.units()))
    }

    fn redraw(&self, dir: &Path) -> Result<()> {
        crate::exec::redraw(self, dir)
    }

    fn merge(&self, dirs: &[PathBuf], manifests: &[Manifest], out: &Path, force: bool) -> Result<u64> {
        crate::exec::merge(self, dirs, manifests, out, force)
    }

    fn names(&self) -> (&'static str, &'static str) {
        (self.table(), self.unit_name())
    }
}

/// An experiment ready to run: checked, with its checks, its text and where it came from.
pub(crate) struct Loaded {
    /// The checked experiment (already shrunk with `--quick`).
    pub experiment: Experiment,
    /// The checks of the registered extensions whose keys the file uses.
    pub checks: Vec<Box<dyn CheckSet>>,
    /// The file's text.
    pub text: String,
    /// The file's path, or `<embedded:NAME>`.
    pub source: String,
}

impl Loaded {
    /// Parses and checks experiment text (`source` names it in errors),
    /// with the extensions `checks`, shrunk when `quick`.
    pub fn parse(text: &str, source: &str, extensions: &[&dyn Checks], quick: bool) -> Result<Loaded> {
        let keys: Vec<&str> = extensions.iter().map(|e| e.key()).collect();
        let parts = spec::split(text, source, KIND_NAMES, &keys)?;
        let values = parts.extensions.clone();
        let mut experiment = Experiment::from_parts(parts, source).map_err(|e| {
            // Say on which line an unknown key stands.
            let m = e.to_string();
            let path = m.split("key `").nth(1).and_then(|r| r.split('`').next());
            match path.and_then(|p| spec::line_of_key(text, p)) {
                Some(line) if m.contains("unknown field") && m.starts_with(&format!("{source}: ")) => {
                    anyhow::anyhow!("{source} line {line}: {}", &m[source.len() + 2..])
                }
                _ => e,
            }
        })?;
        let mut checks = Vec::new();
        for (key, value) in &values {
            let ext = extensions.iter().find(|e| e.key() == key).expect("split only sets aside registered keys");
            checks.push(ext.parse(value, &experiment).with_context(|| source.to_string())?);
        }
        if quick {
            experiment.shrink(checks.iter().any(|c| c.quick_keeps_axes()));
        }
        Ok(Loaded { experiment, checks, text: text.to_string(), source: source.to_string() })
    }

    /// The results directory under `out`: `OUT/[SUITE/]NAME`.
    pub fn output_dir(&self, out: &Path) -> PathBuf {
        let h = self.experiment.header();
        match &h.suite {
            Some(s) => out.join(s).join(&h.name),
            None => out.join(&h.name),
        }
    }
}

/// An experiment's plan, built once and handed to the executor.
pub(crate) struct Plan<'a> {
    loaded: &'a Loaded,
    runner: Box<dyn PlanRunner + 'a>,
}

impl Plan<'_> {
    /// The name of its table (`trials.csv`) and of its units (`trials`).
    pub fn names(&self) -> (&'static str, &'static str) {
        self.runner.names()
    }

    /// Runs the experiment into its directory under `opts.out`; returns the
    /// units run now and the units in all.
    pub fn run(&self, opts: &RunOptions) -> Result<(u64, u64)> {
        let l = self.loaded;
        let h = l.experiment.header();
        let head = RunHead { name: &h.name, kind: l.experiment.kind(), source: &l.source, text: &l.text, seed: h.seed };
        let dir = l.output_dir(&opts.out);
        self.runner.execute(&head, &dir, opts).with_context(|| l.source.clone())
    }
}

/// Writes `DIR/report.md` for a suite: each extension's section (the
/// verdict table of claims, say), the list of experiments, then each
/// experiment's report, in order, with headings demoted, image links
/// rewritten to point into the experiment's folder and SVG links dropped
/// (the PNGs are what a reader of the suite report sees).
pub(crate) fn write_suite_report(
    suite_dir: &Path,
    title: &str,
    experiments: &[String],
    extensions: &[&dyn Checks],
) -> Result<PathBuf> {
    let mut out = format!("# Suite `{title}`\n\n");
    for e in extensions {
        out += &e.suite_section(suite_dir, experiments)?;
    }
    out += &crate::sinks::markdown::suite_body(suite_dir, experiments);
    let path = suite_dir.join("report.md");
    output::write_atomic(&path, out.as_bytes())?;
    Ok(path)
}
