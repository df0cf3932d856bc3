//! Scenario files (TOML): a map, waypoints, the vehicle, its limits, the controller, the load
//! and the noise, read into a [`Scenario`] that [`agv_controllers::planning::route::plan_route`],
//! [`crate::table1::run_scheme`] and [`agv_sim::hierarchy::run_hierarchy_with`]
//! run.
//!
//! ```toml
//! name = "tour"
//! seed = 1
//!
//! [map]
//! builtin = "paper"          # or: file = "maps/warehouse.yaml" (ROS map_server YAML,
//!                            # relative to the scenario file's directory)
//! inflation_radius = 0.4     # m, planning grid (Nav2 name)
//! robot_radius = 0.3         # m, footprint grid for collision checks (Nav2 name)
//!
//! [[waypoints]]              # the start, then the goals in order; at least 2
//! x = 1.0
//! y = 1.0
//! theta = 0.0                # rad
//!
//! [[waypoints]]
//! x = 17.0
//! y = 5.8
//! theta = 0.0
//!
//! [vehicle]                  # VehicleParams; [vehicle.motor] MotorParams
//! mass_kg = 30.0
//!
//! [limits]                   # Nav2 names and units
//! max_linear_vel = 0.4       # m/s
//! max_angular_vel = 0.4      # rad/s
//! diamond_k_vw = 0.8         # m, |v| + k_vw |w| <= diamond_v_lim
//! diamond_v_lim = 0.6        # m/s
//!
//! [controller]
//! controller_frequency = 20  # Hz (only 20)
//! horizon = 20               # MPC steps (only 20)
//! actuation = "torque"       # or "voltage"
//!
//! [load]
//! payload_kg = 60.0          # or: case = 2
//! force_n = 0.0
//! torque_nm = 0.0
//!
//! [noise]
//! position_m = 0.01
//! heading_deg = 0.5          # or heading_rad
//! velocity_mps = 0.001
//! velocity_radps = 0.003
//!
//! [baselines.mpc_pid]        # Table I's tuned baselines (agv tune-baselines)
//! v_kp = 1.0                 # the PID tracker's speed loop k_P, k_I, k_D
//! w_kp = 2.0                 # and its turn-rate loop's: w_kp, w_ki, w_kd
//!
//! [baselines.astar_mpc]
//! speed_mps = 0.2            # v_c of the constant-speed A* reference
//! accel_mps2 = 0.3           # its ramps at the legs' ends
//! ```
//!
//! Everything but `[map]` and `[[waypoints]]` is optional, with the paper's values as defaults
//! ([`Scenario::paper`]); `scenarios/default.toml` at the workspace root spells the paper's
//! scenario out. Every table rejects unknown keys. Errors ([`ScenarioFileError`]) name the key
//! as a dotted path (`load.payload_kg`, `waypoints[1].x`), the value, and what is allowed.
//!
//! In three steps: [`ScenarioFile::parse`] reads the schema (`schema.rs`: syntax, key names,
//! types), the TOML parser's own spans locating a rejected key (`locate.rs`);
//! [`ScenarioFile::resolve`] checks the values section by section and fills in the defaults
//! (`resolve.rs`), then the settings built from them pass their own `validate()`.

mod locate;
mod resolve;
mod schema;

pub use schema::{
    ActuationKey, AstarBaselineSection, BaselinesSection, BuiltinMap, ControllerSection,
    LimitsSection, LoadSection, MapSection, MotorSection, NoiseSection, PidBaselineSection,
    ScenarioFile, VehicleSection, Waypoint,
};

use super::table1::ScenarioSettings;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::map::{MapError, OccupancyGrid};
use agv_controllers::planning::route::{plan_route, PlannedRoute, RouteError};
use agv_controllers::planning::warehouse;
use agv_runtime::setting::BadSetting;
use agv_sim::faults::{Fault, FaultError};
use agv_sim::hierarchy::HierarchySettings;
use std::path::{Path, PathBuf};

/// The only high-level rate the controllers are built for (Hz).
pub const CONTROLLER_FREQUENCY_HZ: f64 = 20.0;

/// Why a scenario file was rejected.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioFileError {
    /// The file cannot be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Larger than a scenario file may be, or not text.
    #[error(transparent)]
    Read(agv_controllers::files::ReadError),
    /// Not TOML.
    #[error("line {line}: {message}")]
    Syntax {
        /// Line (1-based).
        line: usize,
        /// The parser's message.
        message: String,
    },
    /// A key no table of the format has.
    #[error("{key}: unknown key (line {line}): {message}")]
    UnknownKey {
        /// Dotted path of the key.
        key: String,
        /// Line (1-based).
        line: usize,
        /// The parser's message, with the keys allowed.
        message: String,
    },
    /// A required key is absent.
    #[error("{key}: missing")]
    MissingKey {
        /// Dotted path of the key.
        key: String,
    },
    /// A value of the wrong type (or an unknown name where a name is expected).
    #[error("{key} = {value}: wrong type or value (line {line}): {message}")]
    WrongType {
        /// Dotted path of the key.
        key: String,
        /// The value as written.
        value: String,
        /// Line (1-based).
        line: usize,
        /// The parser's message.
        message: String,
    },
    /// A number outside its range, or not finite.
    #[error("{key} = {value}: {}, allowed {allowed}", range_word(*.value))]
    OutOfRange {
        /// Dotted path of the key.
        key: String,
        /// The value.
        value: f64,
        /// The range allowed, e.g. `0 <= payload_kg <= 90 (three times the vehicle's mass)`.
        allowed: String,
    },
    /// Two keys that exclude each other, or neither of two where one is needed.
    #[error("{key}: {message}")]
    Conflict {
        /// Dotted path of the key (or table).
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Fewer than two waypoints.
    #[error("waypoints: {found} given, at least 2 needed (a start and a goal)")]
    TooFewWaypoints {
        /// Waypoints given.
        found: usize,
    },
    /// The settings built from the file's values fail their own check (the file's ranges
    /// should have caught it first).
    #[error("resolved settings: {0}")]
    Setting(#[from] BadSetting),
    /// A `[[faults]]` entry that does not parse or is out of range (its index from 0).
    #[error("faults[{index}]: {source}")]
    Fault {
        /// Index of the entry.
        index: usize,
        /// What is wrong with it.
        source: FaultError,
    },
    /// The map file of `map.file` cannot be loaded.
    #[error("map.file = {path}: {source}")]
    Map {
        /// The resolved path.
        path: PathBuf,
        /// The map loader's error.
        source: MapError,
    },
}

fn range_word(v: f64) -> &'static str {
    if v.is_finite() {
        "out of range"
    } else {
        "not a finite number"
    }
}

/// Where a scenario's map came from.
#[derive(Clone, Debug, PartialEq)]
pub enum MapSource {
    /// A built-in map.
    Builtin(BuiltinMap),
    /// A ROS map YAML file (the resolved path).
    File(PathBuf),
}

/// A checked scenario with every default filled in: what [`Scenario::plan`] and the runs need.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Where the map came from.
    pub map_source: MapSource,
    /// The map.
    pub map: OccupancyGrid,
    /// Start, then the goals.
    pub poses: Vec<Pose>,
    /// Planners, kinematic simulator and trackers: [`ScenarioSettings::plain`] with this
    /// scenario's values; [`ScenarioSettings::lag_aware`] of it for the lag-aware trackers.
    pub kinematic: ScenarioSettings,
    /// The hierarchy run (vehicle, load, actuation, noise, seed).
    pub hierarchy: HierarchySettings,
    /// `[[faults]]`: the faults of the supervised runs (none for the paper's scenario).
    pub faults: Vec<Fault>,
}

/// Most `[[faults]]` entries a scenario file may hold.
pub const MAX_FAULTS: usize = 100;

/// Largest scenario file read (bytes); a scenario of the format is a few kilobytes.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

impl Scenario {
    /// The paper's scenario: A -> B -> C on [`warehouse::paper_map`] with the paper's settings
    /// (`ScenarioSettings::plain()`, `HierarchySettings::default()`, no payload, seed 1), the
    /// same as `scenarios/default.toml`.
    pub fn paper() -> Self {
        Self {
            name: "paper".to_string(),
            map_source: MapSource::Builtin(BuiltinMap::Paper),
            map: warehouse::paper_map(),
            poses: warehouse::paper_poses().as_array().to_vec(),
            kinematic: ScenarioSettings::plain(),
            hierarchy: HierarchySettings::default(),
            faults: Vec::new(),
        }
    }

    /// Reads and checks a scenario file; `map.file` is resolved against the file's directory.
    ///
    /// # Errors
    /// [`ScenarioFileError`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioFileError> {
        let path = path.as_ref();
        let text =
            agv_controllers::files::read_text_bounded(path, MAX_SCENARIO_BYTES, "scenario file")
                .map_err(|e| match e {
                    agv_controllers::files::ReadError::Io { path, source } => {
                        ScenarioFileError::Io { path, source }
                    }
                    e => ScenarioFileError::Read(e),
                })?;
        let file = ScenarioFile::parse(&text)?;
        let base = path.parent().unwrap_or(Path::new(""));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_string());
        let mut s = file.resolve(base)?;
        if file.name.is_none() {
            s.name = stem;
        }
        Ok(s)
    }

    /// The seed of all noise (kinematic simulator and hierarchy).
    pub fn seed(&self) -> u64 {
        self.kinematic.sim.seed
    }

    /// This scenario with the seed of all noise replaced.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.kinematic.sim.seed = seed;
        self.hierarchy.seed = seed;
        self
    }

    /// Plans the scenario ([`plan_route`] with the scenario's route settings).
    ///
    /// # Errors
    /// As [`plan_route`]: a start or goal outside the map, in an obstacle or unreachable
    /// is [`RouteError::Plan`].
    pub fn plan(&self) -> Result<PlannedRoute, RouteError> {
        plan_route(&self.map, &self.poses, &self.kinematic.route)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = "[map]\nbuiltin = \"paper\"\n[[waypoints]]\nx = 1\ny = 1\n[[waypoints]]\nx = 17.0\ny = 5.8\n";

    #[test]
    fn minimal_file_gets_the_papers_settings() {
        let s = ScenarioFile::parse(MIN)
            .unwrap()
            .resolve(Path::new("."))
            .unwrap();
        let p = Scenario::paper();
        assert_eq!(s.kinematic, p.kinematic);
        assert_eq!(s.hierarchy, p.hierarchy);
        assert_eq!(s.poses.len(), 2);
    }

    #[test]
    fn errors_name_the_key() {
        let e = ScenarioFile::parse(&format!("{MIN}[load]\npayload = 3\n")).unwrap_err();
        assert!(
            e.to_string().starts_with("load.payload: unknown key"),
            "{e}"
        );
        let e = ScenarioFile::parse(&format!("{MIN}[load]\npayload_kg = \"x\"\n")).unwrap_err();
        assert!(e.to_string().starts_with("load.payload_kg = \"x\""), "{e}");
        let e = ScenarioFile::parse(&format!("{MIN}[[waypoints]]\nx = 1\ny = true\n")).unwrap_err();
        assert!(e.to_string().starts_with("waypoints[2].y = true"), "{e}");
        let e = ScenarioFile::parse(&format!("{MIN}[load]\npayload_kg = -3\n"))
            .unwrap()
            .resolve(Path::new("."))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "load.payload_kg = -3: out of range, allowed 0 <= payload_kg <= 90 (three times the vehicle's mass)"
        );
    }

    #[test]
    fn faults_are_read_and_bad_ones_named() {
        let resolve = |extra: &str| {
            ScenarioFile::parse(&format!("{MIN}{extra}"))
                .map_err(|e| e.to_string())
                .and_then(|f| f.resolve(Path::new(".")).map_err(|e| e.to_string()))
        };
        let s = resolve(
            "[[faults]]\nkind = \"dropout\"\nat = 10\nfor = 2\n[[faults]]\nkind = \"weak_motor\"\nat = 5\nwheel = \"left\"\nfraction = 0.4\n",
        )
        .unwrap();
        assert_eq!(s.faults.len(), 2);
        assert_eq!(s.faults[0], Fault::parse("dropout@10,for=2").unwrap());
        assert_eq!(
            s.faults[1],
            Fault::parse("weak_motor@5,wheel=left,fraction=0.4").unwrap()
        );
        assert!(Scenario::paper().faults.is_empty());
        let e = resolve("[[faults]]\nkind = \"dropout\"\nat = 1\nkg = 3\n").unwrap_err();
        assert!(
            e.starts_with("faults[0]: fault `dropout@1,kg=3`: unknown key `kg`"),
            "{e}"
        );
        let e =
            resolve("[[faults]]\nkind = \"weak_motor\"\nat = 1\nwheel = \"right,fraction=1\"\n")
                .unwrap_err();
        assert!(e.starts_with("faults[0].wheel: "), "{e}");
        let e = resolve("[[faults]]\nkind = \"melt\"\nat = 1\n").unwrap_err();
        assert!(e.contains("unknown kind"), "{e}");
        let e = resolve("[[faults]]\nkind = \"dropout\"\nat = 1\ncolour = 3\n").unwrap_err();
        assert!(e.starts_with("faults[0].colour: unknown key"), "{e}");
        // Within what the scenario's vehicle is specified for: three times its mass.
        let e = resolve("[[faults]]\nkind = \"payload_step\"\nat = 1\nkg = 120\n").unwrap_err();
        assert!(e.contains("kg = 120") && e.contains("0 <= kg <= 90"), "{e}");
        let heavier =
            "[vehicle]\nmass_kg = 40.0\n[[faults]]\nkind = \"payload_step\"\nat = 1\nkg = 120\n";
        assert!(resolve(heavier).is_ok(), "{:?}", resolve(heavier));
        let e = resolve("[[faults]]\nkind = \"torque_saturation\"\nat = 1\nfraction = 0.1\n")
            .unwrap_err();
        assert!(e.contains("0.25 <= fraction <= 1"), "{e}");
    }
}
