//! Build provenance: the git revision of the source tree and whether it had
//! uncommitted changes, recorded at build time (vergen-gitcl) so that every
//! manifest names the build that wrote it, wherever it runs.

use vergen_gitcl::{Emitter, GitclBuilder};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Outside a git checkout (a source tarball) vergen emits placeholders and a warning.
    Emitter::default().add_instructions(&GitclBuilder::default().sha(false).dirty(true).build()?)?.emit()?;
    Ok(())
}
