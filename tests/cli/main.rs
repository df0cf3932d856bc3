//! The `agv` program: every subcommand on small inputs, the files and JSON it writes, and bad
//! input (exit code 2 with a message naming the problem).

#[path = "../common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::process::Command;

mod all;
mod budget;
mod dynamics;
mod engine;
mod hostile_solvers;
mod inputs;
mod interrupt;
mod mcap;
mod planning;
mod scenarios;
mod simulate;

#[test]
fn absent_shared_skips_or_fails_as_ci_asks() {
    let nowhere = std::env::temp_dir().join(format!("agv-no-shared-{}", std::process::id()));
    assert_eq!(common::dir_or_skip(nowhere.clone(), "probe", false), None);
    let required = std::panic::catch_unwind(|| common::dir_or_skip(nowhere, "probe", true));
    assert!(required.is_err(), "AGV_REQUIRE_SHARED=1 must fail the test");
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    assert_eq!(common::dir_or_skip(here.clone(), "probe", true), Some(here));
}

/// The `agv` program under test.
fn agv_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_agv"))
}

/// Runs `agv args`: exit code (-1 for a signal), stdout, stderr.
fn agv(args: &[&str]) -> (i32, String, String) {
    let o = agv_command().args(args).output().expect("run agv");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A fresh, empty temporary directory for `tag` (unique within this test binary).
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("agv-cli-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
