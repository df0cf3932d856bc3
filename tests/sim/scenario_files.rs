//! Scenario files (`scenarios/*.toml`, `agv_experiments::scenario_file`): every
//! shipped file parses, `default.toml` is the built-in paper scenario, bad keys, types and
//! values are rejected naming the key (through `agv simulate`: `cli::scenarios`).

use crate::common;
use agv_experiments::baseline_tuning::{baselines_toml, tuning_scenario};
use agv_experiments::scenario_file::{
    BuiltinMap, MapSource, Scenario, ScenarioFile, ScenarioFileError,
};
use agv_experiments::table1::BaselineSettings;
use agv_sim::load::Load;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scenarios() -> PathBuf {
    root().join("scenarios")
}

/// The Nav2 warehouse map of `../shared`, or `None` (`test` skips, saying so).
fn shared_warehouse(test: &str) -> Option<PathBuf> {
    common::shared_dir_or_skip(test).map(|s| s.join("maps/warehouse.yaml"))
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
        "tuning.toml",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} missing: {names:?}");
    }
    for n in &names {
        let path = scenarios().join(n);
        let text = std::fs::read_to_string(&path).unwrap();
        let file = ScenarioFile::parse(&text).unwrap_or_else(|e| panic!("{n}: {e}"));
        assert!(file.waypoints.len() >= 2, "{n}");
        if file.map.file.is_some() && shared_warehouse("every_shipped_file_parses").is_none() {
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
    assert_eq!(s.map_source, MapSource::Builtin(BuiltinMap::Paper));
    assert_eq!(s, paper);
    // The file's every key is the default: the minimal file resolves to the same settings.
    let min = resolve("").unwrap();
    assert_eq!(min.kinematic, paper.kinematic);
    assert_eq!(min.hierarchy, paper.hierarchy);
}

#[test]
fn tuning_file_is_the_builtin_tuning_scenario() {
    let s = Scenario::load(scenarios().join("tuning.toml")).unwrap();
    assert_eq!(s, tuning_scenario());
    // Another task and another seed than the evaluated one.
    let paper = Scenario::paper();
    assert_ne!(s.poses, paper.poses);
    assert_ne!(s.seed(), paper.seed());
}

#[test]
fn baselines_round_trip_through_a_file() {
    // default.toml freezes the built-in tuned values.
    let d = Scenario::load(scenarios().join("default.toml")).unwrap();
    assert_eq!(d.kinematic.baselines, BaselineSettings::TUNED);
    assert_ne!(BaselineSettings::TUNED, BaselineSettings::paper());
    // Other values, written as `agv tune-baselines` writes them, read back exactly.
    let mut b = BaselineSettings::paper();
    b.pid_v_gains.k_p = 0.1 + 0.2;
    b.pid_w_gains.k_d = 1.0 / 3.0;
    b.astar.speed_mps = 0.25;
    b.astar.stop_angle_rad = 1.0;
    b.astar.turn_rate_radps = 0.3;
    let text = baselines_toml(&b);
    let s = resolve(&format!("\n{text}")).unwrap();
    assert_eq!(s.kinematic.baselines, b, "{text}");
    // Keys left out keep the tuned defaults.
    let s = resolve("\n[baselines.astar_mpc]\nspeed_mps = 0.3\n").unwrap();
    assert_eq!(s.kinematic.baselines.astar.speed_mps, 0.3);
    assert_eq!(
        s.kinematic.baselines.pid_v_gains,
        BaselineSettings::TUNED.pid_v_gains
    );
    // Bad keys and values name the key.
    let e = error_of("\n[baselines.mpc_pid]\nv_kq = 1\n");
    assert!(e.starts_with("baselines.mpc_pid.v_kq: unknown key"), "{e}");
    let e = error_of("\n[baselines.mpc_pid]\nw_kp = -1\n");
    assert!(
        e.starts_with("baselines.mpc_pid.w_kp = -1: out of range, allowed 0 <= w_kp <= 100"),
        "{e}"
    );
    let e = error_of("\n[baselines.astar_mpc]\nspeed_mps = 0.5\n");
    assert!(
        e.starts_with(
            "baselines.astar_mpc.speed_mps = 0.5: out of range, allowed 0.05 <= speed_mps <= 0.4"
        ),
        "{e}"
    );
    let e = error_of("\n[baselines.astar_mpc]\naccel_mps2 = nan\n");
    assert!(e.contains("not a finite number"), "{e}");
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
        e.starts_with(
            "limits.max_linear_vel = 0: out of range, allowed 0.05 <= max_linear_vel <= 1"
        ),
        "{e}"
    );
    assert!(e.contains("no bounded duration"), "{e}");
    // Slow enough to plan a reference of unbounded length (it once asked for 29 TB): rejected.
    let e = error_of("\n[limits]\nmax_linear_vel = 1e-9\n");
    assert!(e.starts_with("limits.max_linear_vel = "), "{e}");
    assert!(e.contains("0.05 <= max_linear_vel"), "{e}");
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
