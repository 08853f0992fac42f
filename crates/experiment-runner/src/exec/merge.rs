//! [`merge`]: shard directories combined into one result, identical to an
//! unsharded run (timing aside).

use super::dir::{self, State};
use super::ledger::{LedgerRow, LEDGER_FILE};
use super::lock::DirLock;
use super::manifest::{Manifest, Status};
use super::provenance::{now_rfc3339, Provenance};
use super::{table, tables, ExperimentKind, Shard};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Merges the tables of shard directories `dirs` (their manifests
/// `manifests`, checked by the caller to be one complete set of one
/// finished experiment) into `out` and writes the kind's outputs from them;
/// returns the number of units.
///
/// Every shard must hold every unit it owns, matching its ledger (a shard
/// missing some or holding edited rows is refused, naming it and its table:
/// resume it first), and no unit may be in two directories: all of that is
/// checked before anything is written. `out` may be new, empty, or hold an
/// earlier merge of the same experiment (or anything, with `force`); the
/// merge is written beside what `out` holds and swapped in when complete,
/// so a killed merge leaves `out` as it was and can simply be rerun.
pub fn merge<K: ExperimentKind>(
    kind: &K,
    dirs: &[PathBuf],
    manifests: &[Manifest],
    out: &Path,
    force: bool,
) -> Result<u64> {
    let mut tables = tables::Tables::empty();
    for (d, m) in dirs.iter().zip(manifests) {
        let shard = m
            .shard
            .as_deref()
            .map(Shard::parse)
            .transpose()
            .with_context(|| format!("{}/manifest.json: bad `shard`", d.display()))?;
        let owned: Vec<u64> = (0..kind.units()).filter(|&u| shard.is_none_or(|s| s.owns(u))).collect();
        let t = tables::read_tables(kind, d, &owned).with_context(|| {
            format!(
                "{} of {}",
                shard.map_or("the whole experiment".to_string(), |s| format!("shard {}", s.text())),
                d.display()
            )
        })?;
        for (unit, rows) in t.rows {
            if tables.rows.insert(unit, rows).is_some() {
                bail!(
                    "{} {unit} appears in more than one shard ({}); were the same shards given twice?",
                    kind.unit_singular(),
                    d.display()
                );
            }
        }
        tables.details.extend(t.details);
    }
    super::lock::refuse_if_busy(out)?;
    refuse_destination(out, &manifests[0], force)?;
    crate::phase::start();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let lock = DirLock::acquire(out)?;
    dir::recover(out)?;
    refuse_destination(out, &manifests[0], force)?;
    let old = match State::of(out) {
        State::Ours(m) => m.outputs,
        _ => Vec::new(),
    };
    let work = dir::fresh_staging(out)?;
    let units = tables.rows.len() as u64;
    let (rows, details) = (tables.all_rows(), tables.all_details());
    table::write_all(&work.join(kind.table()), &kind.header(), &rows)?;
    if let Some((file, header)) = kind.detail() {
        table::write_all(&work.join(file), &header, &details)?;
    }
    let lines: Vec<LedgerRow> = tables
        .rows
        .keys()
        .map(|&u| tables::line_of::<K>(&tables, u).map(|l| l.expect("a unit with rows")))
        .collect::<Result<_>>()?;
    table::write_all(&work.join(LEDGER_FILE), &table::struct_header::<LedgerRow>(), &lines)?;
    kind.finish(&work, &rows, &details)?;
    let mut provenance = Provenance::begin(rayon::current_num_threads());
    provenance.finished = now_rfc3339();
    provenance.write(&work)?;
    let mut m = manifests[0].clone();
    m.shard = None;
    m.merged_from = dirs.iter().map(|d| d.display().to_string()).collect();
    m.units = units;
    m.units_total = kind.units();
    m.status = Status::Finished;
    m.outputs = dir::files_under(&work);
    lock.check_held()?;
    m.write(&work)?;
    dir::swap_in(out, &old)?;
    drop(lock);
    Ok(units)
}

/// Refuses a merge destination that holds another experiment's result, or
/// files that are not driftlock's, unless `force`.
fn refuse_destination(out: &Path, first: &Manifest, force: bool) -> Result<()> {
    dir::refuse_file_in_path(out)?;
    match State::of(out) {
        State::Empty => Ok(()),
        State::Ours(m) if m.experiment_sha256 == first.experiment_sha256 => Ok(()),
        _ if force => Ok(()),
        State::Ours(m) => bail!(
            "{} holds a different experiment (`{}`, sha256 {}…); use --force to replace it (the merge is written beside it and replaces it only when complete) or another --out",
            out.display(),
            m.experiment,
            m.short_hash()
        ),
        State::Foreign(why) => {
            bail!("{} exists and is not a driftlock results directory ({why}); use --force or another --out", out.display())
        }
    }
}
