//! What a C host links: the C ABI's normal dependency tree (`cargo tree -e normal -p
//! agv-capi`) holds the controller and the engine, and none of the simulator, the
//! experiments, the readers of TOML, YAML or PNG, plotting, rayon or clap.

use std::process::Command;

#[test]
fn the_c_abi_links_only_what_runs_on_the_vehicle() {
    let out = Command::new(env!("CARGO"))
        .args(["tree", "-e", "normal", "-p", "agv-capi", "--prefix", "none"])
        .args(["--format", "{p}", "--manifest-path"])
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8(out.stdout).expect("utf-8");
    let names: Vec<&str> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for needed in ["agv-controllers", "agv-runtime"] {
        assert!(names.contains(&needed), "{needed} missing from:\n{tree}");
    }
    let banned = [
        "agv-sim",
        "agv-experiments",
        "agv",
        "toml",
        "serde",
        "yaml-rust2",
        "png",
        "plotters",
        "rayon",
        "clap",
        "foxglove",
    ];
    let found: Vec<&&str> = banned.iter().filter(|b| names.contains(b)).collect();
    assert!(found.is_empty(), "the C ABI links {found:?}:\n{tree}");
}
