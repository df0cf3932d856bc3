//! Scenario files (`scenarios/*.toml`, `agv_controllers::scenario_file`): every shipped file
//! parses, `default.toml` is the built-in paper scenario, bad values are rejected naming the key,
//! bad poses are bad input (exit code 2) through `agv simulate`, and `ros_warehouse.toml` runs on
//! the Nav2 warehouse map of `../shared` (skipped, saying so, where that is absent).

use agv_controllers::hierarchy::Load;
use agv_controllers::scenario_file::{MapSource, Scenario, ScenarioFile, ScenarioFileError};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenarios() -> PathBuf {
    root().join("scenarios")
}

fn shared_warehouse() -> Option<PathBuf> {
    let p = root().join("../shared/maps/warehouse.yaml");
    if p.is_file() {
        Some(p)
    } else {
        println!(
            "skipped: needs the Nav2 warehouse map at {} (the `shared` directory beside the repository)",
            p.display()
        );
        None
    }
}

fn agv() -> Command {
    Command::new(env!("CARGO_BIN_EXE_agv"))
}

/// A fresh temporary directory for this test.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("agv-scen-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The smallest valid file: the built-in map, A and B.
const MIN: &str = "[map]\nbuiltin = \"paper\"\n\n[[waypoints]]\nx = 1.0\ny = 1.0\ntheta = 0.0\n\n[[waypoints]]\nx = 17.0\ny = 5.8\ntheta = 0.0\n";

/// `MIN` followed by `extra`, parsed and resolved.
fn resolve(extra: &str) -> Result<Scenario, ScenarioFileError> {
    ScenarioFile::parse(&format!("{MIN}{extra}"))?.resolve(Path::new("."))
}

/// The error of `MIN` + `extra`, as printed.
fn error_of(extra: &str) -> String {
    match resolve(extra) {
        Ok(_) => panic!("accepted: {extra}"),
        Err(e) => e.to_string(),
    }
}

/// The error of top-level keys `top` + `MIN`, as printed.
fn error_of_top(top: &str) -> String {
    match ScenarioFile::parse(&format!("{top}{MIN}")).and_then(|f| f.resolve(Path::new("."))) {
        Ok(_) => panic!("accepted: {top}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_shipped_file_parses() {
    let mut names: Vec<String> = std::fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for want in [
        "case2.toml",
        "default.toml",
        "heavy_payload.toml",
        "ros_warehouse.toml",
        "tour.toml",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} missing: {names:?}");
    }
    for n in &names {
        let path = scenarios().join(n);
        let text = std::fs::read_to_string(&path).unwrap();
        let file = ScenarioFile::parse(&text).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert!(file.waypoints.len() >= 2, "{n}");
        if file.map.file.is_some() && shared_warehouse().is_none() {
            continue;
        }
        let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert_eq!(s.poses.len(), file.waypoints.len());
    }
    let load = |n: &str| Scenario::load(scenarios().join(n)).unwrap().hierarchy.load;
    assert_eq!(load("heavy_payload.toml"), Load::Payload { mass_kg: 60.0 });
    assert_eq!(load("heavy_payload.toml").scheme_key(), "hierarchy_60kg");
    assert_eq!(load("case2.toml"), Load::Case2);
    assert!(
        Scenario::load(scenarios().join("tour.toml"))
            .unwrap()
            .poses
            .len()
            >= 5
    );
}

#[test]
fn default_file_is_the_builtin_scenario() {
    let s = Scenario::load(scenarios().join("default.toml")).unwrap();
    let paper = Scenario::paper();
    assert_eq!(s.kinematic, paper.kinematic);
    assert_eq!(s.hierarchy, paper.hierarchy);
    assert_eq!(s.poses, paper.poses);
    assert_eq!(
        s.map_source,
        MapSource::Builtin(agv_controllers::scenario_file::BuiltinMap::Paper)
    );
    assert_eq!(s, paper);
    // The file's every key is the default: the minimal file resolves to the same settings.
    let min = resolve("").unwrap();
    assert_eq!(min.kinematic, paper.kinematic);
    assert_eq!(min.hierarchy, paper.hierarchy);
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    let e = error_of("\n[load]\npayload = 3\n");
    assert!(e.starts_with("load.payload: unknown key"), "{e}");
    assert!(e.contains("payload_kg"), "lists the allowed keys: {e}");
    let e = error_of_top("speed = 1\n");
    assert!(e.starts_with("speed: unknown key"), "{e}");
    let e = error_of("\n[vehicle.motor]\nresistance = 1\n");
    assert!(
        e.starts_with("vehicle.motor.resistance: unknown key"),
        "{e}"
    );
    let e = error_of("\n[[waypoints]]\nx = 1\ny = 2\nphi = 0\n");
    assert!(e.starts_with("waypoints[2].phi: unknown key"), "{e}");
    let e = error_of("\n[gripper]\nforce = 1\n");
    assert!(e.starts_with("gripper: unknown key"), "{e}");
}

#[test]
fn wrong_types_are_rejected_by_name_and_value() {
    let e = error_of("\n[load]\npayload_kg = \"heavy\"\n");
    assert!(
        e.starts_with("load.payload_kg = \"heavy\": wrong type"),
        "{e}"
    );
    let e = error_of("\n[controller]\nactuation = \"hydraulic\"\n");
    assert!(
        e.starts_with("controller.actuation = \"hydraulic\"") && e.contains("voltage"),
        "{e}"
    );
    let e = error_of_top("seed = -1\n");
    assert!(e.starts_with("seed = -1"), "{e}");
    let e = error_of("\n[controller]\nhorizon = 20.5\n");
    assert!(e.starts_with("controller.horizon = 20.5"), "{e}");
    let e = ScenarioFile::parse("[map]\nbuiltin = \"paper\"\n").unwrap_err();
    assert_eq!(e.to_string(), "waypoints: missing");
    let e = ScenarioFile::parse(&format!("{MIN}\n[[waypoints]]\ny = 1\n")).unwrap_err();
    assert_eq!(e.to_string(), "waypoints[2].x: missing");
    let e = ScenarioFile::parse("[map\nbuiltin = 1").unwrap_err();
    assert!(
        matches!(e, ScenarioFileError::Syntax { line: 1, .. }),
        "{e}"
    );
}

#[test]
fn out_of_range_values_name_key_value_and_range() {
    assert_eq!(
        error_of("\n[load]\npayload_kg = -3\n"),
        "load.payload_kg = -3: out of range, allowed 0 <= payload_kg <= 90 (three times the vehicle's mass)"
    );
    // The allowed payload follows the vehicle's mass.
    let e = error_of("\n[vehicle]\nmass_kg = 10\n[load]\npayload_kg = 31\n");
    assert!(e.contains("allowed 0 <= payload_kg <= 30"), "{e}");
    let e = error_of("\n[controller]\ncontroller_frequency = 10\n");
    assert!(
        e.starts_with("controller.controller_frequency = 10: out of range, allowed controller_frequency = 20 only"),
        "{e}"
    );
    let e = error_of("\n[load]\ncase = 3\n");
    assert!(e.starts_with("load.case = 3: out of range"), "{e}");
    let e = error_of("\n[load]\ncase = 2\npayload_kg = 10\n");
    assert!(
        e.starts_with("load.payload_kg: give either load.case"),
        "{e}"
    );
    let e = error_of("\n[noise]\nheading_rad = 0.01\nheading_deg = 0.5\n");
    assert!(e.starts_with("noise.heading_deg: give either"), "{e}");
    let e = error_of("\n[vehicle]\nwheel_radius_m = 0\n");
    assert!(
        e.starts_with("vehicle.wheel_radius_m = 0: out of range, allowed 0 < wheel_radius_m"),
        "{e}"
    );
    let e = ScenarioFile::parse(
        "[map]\ninflation_radius = 0.4\n[[waypoints]]\nx = 1\ny = 1\n[[waypoints]]\nx = 2\ny = 1\n",
    )
    .unwrap()
    .resolve(Path::new("."))
    .unwrap_err();
    assert_eq!(e.to_string(), "map.builtin or map.file: missing");
    let e = ScenarioFile::parse("[map]\nbuiltin = \"paper\"\nfile = \"m.yaml\"\n[[waypoints]]\nx = 1\ny = 1\n[[waypoints]]\nx = 2\ny = 1\n")
        .unwrap()
        .resolve(Path::new("."))
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("map.file: give either map.builtin or map.file"),
        "{e}"
    );
    let e = ScenarioFile::parse("[map]\nbuiltin = \"paper\"\n[[waypoints]]\nx = 1\ny = 1\n")
        .unwrap()
        .resolve(Path::new("."))
        .unwrap_err();
    assert!(
        matches!(e, ScenarioFileError::TooFewWaypoints { found: 1 }),
        "{e}"
    );
}

#[test]
fn nan_and_infinities_are_rejected() {
    let e = error_of("\n[noise]\nposition_m = nan\n");
    assert!(
        e.starts_with(
            "noise.position_m = NaN: not a finite number, allowed 0 <= position_m <= 0.5"
        ),
        "{e}"
    );
    let e = error_of("\n[limits]\nmax_angular_vel = inf\n");
    assert!(
        e.starts_with("limits.max_angular_vel = inf: not a finite number"),
        "{e}"
    );
    let e = error_of("\n[load]\nforce_n = -inf\n");
    assert!(
        e.starts_with("load.force_n = -inf: not a finite number"),
        "{e}"
    );
    let e = error_of("\n[[waypoints]]\nx = nan\ny = 1\n");
    assert!(
        e.starts_with("waypoints[2].x = NaN: not a finite number"),
        "{e}"
    );
}

#[test]
fn limits_that_allow_no_motion_are_rejected() {
    let e = error_of("\n[limits]\nmax_linear_vel = 0\n");
    assert!(
        e.starts_with("limits.max_linear_vel = 0: out of range, allowed 0 < max_linear_vel <= 1"),
        "{e}"
    );
    assert!(e.contains("0 allows no motion"), "{e}");
    let e = error_of("\n[limits]\nmax_angular_vel = 0.0\n");
    assert!(
        e.starts_with("limits.max_angular_vel = 0: out of range"),
        "{e}"
    );
    let e = error_of("\n[limits]\ndiamond_v_lim = 0\n");
    assert!(
        e.starts_with("limits.diamond_v_lim = 0: out of range"),
        "{e}"
    );
    let e = error_of("\n[limits]\nmax_linear_vel = -0.4\n");
    assert!(
        e.starts_with("limits.max_linear_vel = -0.4: out of range"),
        "{e}"
    );
}

/// Runs `agv simulate --scenario FILE` on `text` written to a temp dir; returns the exit code
/// and stderr.
fn simulate_file(tag: &str, text: &str, extra_files: &[(&str, &[u8])]) -> (Option<i32>, String) {
    let dir = temp_dir(tag);
    for (name, bytes) in extra_files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let file = dir.join("scenario.toml");
    std::fs::write(&file, text).unwrap();
    let out = agv()
        .args(["simulate", "--scenario"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn start_in_a_wall_is_bad_input() {
    // (0.05, 0.05) is in the built-in map's outer wall.
    let text = "[map]\nbuiltin = \"paper\"\n[[waypoints]]\nx = 0.05\ny = 0.05\n[[waypoints]]\nx = 17.0\ny = 5.8\n";
    let (code, err) = simulate_file("wall", text, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("start (0.05, 0.05) is in an obstacle"),
        "{err}"
    );
    // A goal in a shelf, and outside the map, likewise.
    let text = "[map]\nbuiltin = \"paper\"\n[[waypoints]]\nx = 1\ny = 1\n[[waypoints]]\nx = 7.0\ny = 2.2\n";
    let (code, err) = simulate_file("shelf", text, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("goal (7, 2.2) is in an obstacle"), "{err}");
    let text =
        "[map]\nbuiltin = \"paper\"\n[[waypoints]]\nx = 1\ny = 1\n[[waypoints]]\nx = 30\ny = 1\n";
    let (code, err) = simulate_file("outside", text, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("outside the map"), "{err}");
}

#[test]
fn unreachable_goal_is_bad_input() {
    // Two rooms of a 10 m x 5 m map at 0.1 m, walled apart at x = 5 m (a map file relative to
    // the scenario file).
    let (w, h) = (100usize, 50usize);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for r in 0..h {
        for c in 0..w {
            let wall = r < 2 || r >= h - 2 || c < 2 || c >= w - 2 || (49..=51).contains(&c);
            pgm.push(if wall { 0 } else { 254 });
        }
    }
    let yaml = "image: rooms.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let text = "[map]\nfile = \"rooms.yaml\"\n[[waypoints]]\nx = 2\ny = 2.5\n[[waypoints]]\nx = 8\ny = 2.5\n";
    let (code, err) = simulate_file(
        "rooms",
        text,
        &[("rooms.pgm", &pgm), ("rooms.yaml", yaml.as_bytes())],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("unreachable"), "{err}");
    // A map file that is not there, and a bad key, are bad input too.
    let text = "[map]\nfile = \"nowhere.yaml\"\n[[waypoints]]\nx = 2\ny = 2.5\n[[waypoints]]\nx = 8\ny = 2.5\n";
    let (code, err) = simulate_file("nomap", text, &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("map.file") && err.contains("nowhere.yaml"),
        "{err}"
    );
    let (code, err) = simulate_file("badkey", &format!("{MIN}\n[load]\npayload = 3\n"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("load.payload: unknown key"), "{err}");
    let out = agv()
        .args([
            "simulate",
            "--scenario",
            "/nonexistent/x.toml",
            "--out",
            "/tmp/agv-never",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn ros_warehouse_runs_to_its_goals_collision_free() {
    if shared_warehouse().is_none() {
        return;
    }
    let dir = temp_dir("ros");
    let out = agv()
        .args(["simulate", "--scenario"])
        .arg(scenarios().join("ros_warehouse.toml"))
        .args(["--seed", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenario"], "ros_warehouse");
    assert_eq!(v["seed"], 3, "--seed overrides the file's");
    assert!(v["map"].as_str().unwrap().ends_with("warehouse.yaml"));
    let length = v["planning"]["length_m"].as_f64().unwrap();
    assert!(length > 20.0, "a few tens of metres: {length}");
    // The paper's scheme on the kinematic model and the full hierarchy with the file's 30 kg.
    for key in ["mpc_mpc", "hierarchy_30kg"] {
        let r = &v["schemes"][key];
        assert_eq!(r["goals_reached"], true, "{key}: {r}");
        assert_eq!(r["collision_free"], true, "{key}: {r}");
        assert!(r["e_max"].as_f64().unwrap() < 0.05, "{key}: {r}");
    }
    for g in ["schemes", "plain"] {
        for s in ["mpc_pid", "astar_mpc", "mpc_mpc"] {
            assert_eq!(v[g][s]["limit_violations"], 0, "{g}.{s}");
        }
    }
    assert!(dir.join("mpc_mpc.csv").is_file());
    std::fs::remove_dir_all(&dir).ok();
}
