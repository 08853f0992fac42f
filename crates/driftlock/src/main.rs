//! `driftlock`: INS drift correction by optical-radar terrain matching.
//! Run `driftlock --help` for the commands; with no command it runs the
//! embedded default suite into `results/default/`.
//!
//! The binary is the runner ([`experiment_runner::cli`]) with the
//! extensions registered: the thesis's `[[claims]]` ([`thesis::Claims`]).

fn main() {
    experiment_runner::cli::main(&[&thesis::Claims])
}
