//! A directory's tables read back by unit and checked against its ledger.

use super::ledger::{self, LedgerRow};
use super::{table, ExperimentKind};
use anyhow::Result;
use std::collections::BTreeMap;
use std::path::Path;

/// The units of a directory's tables: rows (complete: one for every place)
/// and detail rows, each unit's in their sort order.
pub struct Tables<R, D> {
    /// Main rows by unit.
    pub rows: BTreeMap<u64, Vec<R>>,
    /// Detail rows by unit.
    pub details: BTreeMap<u64, Vec<D>>,
}

impl<R: Clone, D: Clone> Tables<R, D> {
    /// No units.
    pub fn empty() -> Self {
        Tables { rows: BTreeMap::new(), details: BTreeMap::new() }
    }

    /// Every row, by unit then place.
    pub fn all_rows(&self) -> Vec<R> {
        self.rows.values().flatten().cloned().collect()
    }

    /// Every detail row of the units with rows, by unit then key.
    pub fn all_details(&self) -> Vec<D> {
        self.rows.keys().filter_map(|u| self.details.get(u)).flatten().cloned().collect()
    }

    /// Keeps only the units `keep` says yes to.
    pub fn retain(&mut self, mut keep: impl FnMut(u64) -> bool) {
        self.rows.retain(|&u, _| keep(u));
        self.details.retain(|&u, _| keep(u));
    }
}

/// Reads both tables of `dir` by unit, unchecked: main rows of units that
/// have one row for every place, detail rows of any unit.
pub fn read_units<K: ExperimentKind>(kind: &K, dir: &Path) -> Result<Tables<K::Row, K::Detail>> {
    let units = kind.units();
    let per = kind.rows_per_unit();
    let main: Vec<K::Row> =
        table::read_rows(&dir.join(kind.table()), &kind.header(), units.saturating_mul(per as u64))?;
    let mut by_unit: BTreeMap<u64, BTreeMap<usize, K::Row>> = BTreeMap::new();
    for r in main {
        let (unit, place) = kind.row_key(&r);
        by_unit.entry(unit).or_default().insert(place, r);
    }
    let rows = by_unit
        .into_iter()
        .filter(|(_, m)| m.len() == per && m.keys().all(|&k| k < per))
        .map(|(u, m)| (u, m.into_values().collect()))
        .collect();
    let mut details: BTreeMap<u64, BTreeMap<usize, K::Detail>> = BTreeMap::new();
    if let Some((file, header)) = kind.detail() {
        let max = units.saturating_mul(kind.max_details_per_unit());
        for d in table::read_rows::<K::Detail>(&dir.join(file), &header, max)? {
            let (unit, place) = kind.detail_key(&d);
            details.entry(unit).or_default().insert(place, d);
        }
    }
    let details = details.into_iter().map(|(u, m)| (u, m.into_values().collect())).collect();
    Ok(Tables { rows, details })
}

/// The ledger line that unit `unit`'s rows in `t` would have.
pub fn line_of<K: ExperimentKind>(t: &Tables<K::Row, K::Detail>, unit: u64) -> Result<Option<LedgerRow>> {
    let Some(rows) = t.rows.get(&unit) else { return Ok(None) };
    let none = Vec::new();
    let details = t.details.get(&unit).unwrap_or(&none);
    Ok(Some(LedgerRow::of(unit, rows, details)?))
}

/// What a check of the tables against the ledger found.
pub struct Checked<R, D> {
    /// The units whose rows match their ledger line.
    pub tables: Tables<R, D>,
    /// Their ledger lines, by unit.
    pub ledger: BTreeMap<u64, LedgerRow>,
    /// Units with rows in the tables that do not match (or have no) ledger line.
    pub damaged: Vec<u64>,
}

/// Reads `dir`'s tables and keeps the units whose rows match the ledger.
/// With `vouch` (`--resume --force` over a directory that lost its ledger
/// or manifest), a unit complete in the table without a ledger line is
/// kept and given one; a unit whose line does not match is never kept.
pub fn checked<K: ExperimentKind>(kind: &K, dir: &Path, vouch: bool) -> Result<Checked<K::Row, K::Detail>> {
    let mut t = read_units(kind, dir)?;
    let lines = ledger::read(dir, kind.units())?.unwrap_or_default();
    let mut ledger = BTreeMap::new();
    let mut damaged = Vec::new();
    let units: Vec<u64> = t.rows.keys().copied().collect();
    for u in units {
        let have = line_of::<K>(&t, u)?.expect("a unit with rows");
        match lines.get(&u) {
            Some(l) if *l == have => {
                ledger.insert(u, have);
            }
            None if vouch => {
                ledger.insert(u, have);
            }
            _ => damaged.push(u),
        }
    }
    t.retain(|u| ledger.contains_key(&u));
    Ok(Checked { tables: t, ledger, damaged })
}

/// Reads `dir`'s tables for `kind`: every unit of `owned` must be there and
/// match its ledger line, or the error says how many are missing or
/// damaged and names the first (complete it with `--resume`).
pub fn read_tables<K: ExperimentKind>(kind: &K, dir: &Path, owned: &[u64]) -> Result<Tables<K::Row, K::Detail>> {
    let c = checked(kind, dir, false)?;
    let missing: Vec<u64> = owned.iter().copied().filter(|u| !c.tables.rows.contains_key(u)).collect();
    if let Some(first) = missing.first() {
        anyhow::bail!(
            "{}: {} of its {} {} are missing, incomplete or do not match {} (first: {} {first}); complete it with `driftlock run ... --resume`",
            dir.join(kind.table()).display(),
            missing.len(),
            owned.len(),
            kind.unit_name(),
            ledger::LEDGER_FILE,
            kind.unit_singular(),
        );
    }
    let mut t = c.tables;
    t.retain(|u| owned.binary_search(&u).is_ok());
    Ok(t)
}
