//! The binary starts and describes itself. (This integration test also makes
//! `cargo test --workspace` build `target/<profile>/driftlock`, which the
//! workspace's end-to-end tests in `tests/` run.)

use std::process::Command;

#[test]
fn help_lists_every_command() {
    let out = Command::new(env!("CARGO_BIN_EXE_driftlock")).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for cmd in ["terrain", "scan", "estimate", "map", "run", "list", "plot", "merge"] {
        assert!(text.contains(cmd), "{cmd} missing from --help");
    }
}

#[test]
fn an_unknown_command_exits_with_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_driftlock")).arg("frobnicate").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
