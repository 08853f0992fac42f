//! The one exit-code rule: bad input exits 2, a failure while running exits
//! 1, for every command. A command is running once it starts writing or
//! computing results ([`start`]: called by every write, and by a command
//! before work it does not write from); every check of its inputs comes
//! before that, so an error before [`start`] is bad input.

use std::sync::atomic::{AtomicBool, Ordering};

static RUNNING: AtomicBool = AtomicBool::new(false);

/// Marks the command as running: from now on an error is a failure while running.
pub fn start() {
    RUNNING.store(true, Ordering::Relaxed);
}

/// Whether the command is running (an error now exits 1).
pub fn running() -> bool {
    RUNNING.load(Ordering::Relaxed)
}
