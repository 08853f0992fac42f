//! # experiment-runner
//!
//! The `driftlock` command line and the machinery behind it, in layers
//! (each uses only those below it; see `ARCHITECTURE.md`):
//!
//! | layer | module | what |
//! |---|---|---|
//! | commands | [`cli`], `commands` | one module per subcommand; the one-line error contract |
//! | kinds | [`kinds`] | one module per experiment kind (`lockin`, `mapping`), the list of kinds, the extension hook for result checks |
//! | executor and sinks | `exec`, [`sinks`] | output directory, manifest, resume, shards, threads, progress, typed tables; statistics, markdown, figures |
//! | spec and world | [`spec`], `world`, `seeds` | typed experiment files; walkers and stored maps; seeds from indices |
//!
//! The thesis's claims are not here: `crates/thesis` implements
//! [`kinds::checks::Checks`] and the binary registers it.
#![warn(missing_docs)]

pub mod cli;
mod commands;
mod exec;
#[doc(hidden)]
pub mod fuzzing;
pub mod kinds;
pub mod phase;
mod seeds;
pub mod sinks;
pub mod spec;
mod world;

pub use kinds::KIND_NAMES;

pub use commands::scan::BeamCsvRow;
pub use exec::ledger::LedgerRow;
pub use exec::output::write_atomic;
pub use seeds::mix_seed;

/// Marks an error as a failure of a valid command while it ran. The exit
/// code is decided by phase ([`phase`]); this marker only covers a failure
/// raised before the phase starts, and adds no text to the message.
#[derive(Debug, Clone, Copy)]
pub struct RuntimeFailure;

impl std::fmt::Display for RuntimeFailure {
    fn fmt(&self, _: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        Ok(())
    }
}

impl std::error::Error for RuntimeFailure {}
