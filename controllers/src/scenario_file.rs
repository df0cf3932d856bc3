//! Scenario files (TOML): a map, waypoints, the vehicle, its limits, the controller, the load
//! and the noise, read into a [`Scenario`] that [`crate::scenario::plan_scenario`],
//! [`crate::scenario::run_scheme`] and [`crate::hierarchy::run_hierarchy_with`] run.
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
//! ```
//!
//! Everything but `[map]` and `[[waypoints]]` is optional, with the paper's values as defaults
//! ([`Scenario::paper`]); `scenarios/default.toml` at the workspace root spells the paper's
//! scenario out. Every table rejects unknown keys. Errors ([`ScenarioFileError`]) name the key
//! as a dotted path (`load.payload_kg`, `waypoints[1].x`), the value, and what is allowed.

use crate::hierarchy::{HierarchySettings, Load};
use crate::map::{MapError, OccupancyGrid, Pose};
use crate::scenario::{plan_scenario, PlannedScenario, ScenarioError, ScenarioSettings};
use crate::warehouse;
use agv_runtime::limits::KinematicLimits;
use agv_runtime::plant::{MotorParams, VehicleParams};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The only high-level rate the controllers are built for (Hz).
pub const CONTROLLER_FREQUENCY_HZ: f64 = 20.0;

/// A scenario file as written: every optional key `None` when absent. [`ScenarioFile::resolve`]
/// checks the values and fills in the defaults.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name, printed as `scenario` in `agv simulate`'s JSON. Default the file's stem.
    pub name: Option<String>,
    /// The map.
    pub map: MapSection,
    /// Start, then the goals in order; at least 2.
    pub waypoints: Vec<Waypoint>,
    /// The vehicle.
    #[serde(default)]
    pub vehicle: VehicleSection,
    /// Kinematic limits.
    #[serde(default)]
    pub limits: LimitsSection,
    /// Controller.
    #[serde(default)]
    pub controller: ControllerSection,
    /// Load of the hierarchy run.
    #[serde(default)]
    pub load: LoadSection,
    /// Localisation and velocity-measurement noise.
    #[serde(default)]
    pub noise: NoiseSection,
    /// Seed of all noise. Default 1.
    pub seed: Option<u64>,
}

/// `[map]`: exactly one of `builtin` and `file`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSection {
    /// A built-in map: `"paper"` ([`warehouse::paper_map`]).
    pub builtin: Option<BuiltinMap>,
    /// A ROS map_server YAML file, relative to the scenario file's directory.
    pub file: Option<String>,
    /// Inflation radius of the planning grid (m). Default [`warehouse::PAPER_INFLATION_M`].
    pub inflation_radius: Option<f64>,
    /// Robot radius (m): the footprint grid (collision checks) is the map inflated by this
    /// plus a cell's half-diagonal. Default 0.3.
    pub robot_radius: Option<f64>,
}

/// Built-in maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BuiltinMap {
    /// [`warehouse::paper_map`].
    Paper,
}

/// One `[[waypoints]]` entry.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad). Default 0.
    #[serde(default)]
    pub theta: f64,
}

/// `[vehicle]`: the fields of [`VehicleParams`].
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSection {
    /// Mass of the empty vehicle (kg). Default 30.
    pub mass_kg: Option<f64>,
    /// Yaw inertia of the empty vehicle (kg m^2). Default 30 (0.6^2 + 0.5^2) / 12.
    pub inertia_kgm2: Option<f64>,
    /// Deck length (m). Default 0.6.
    pub deck_length_m: Option<f64>,
    /// Deck width (m). Default 0.5.
    pub deck_width_m: Option<f64>,
    /// Wheel radius (m). Default 0.1.
    pub wheel_radius_m: Option<f64>,
    /// Half the distance between the wheels (m). Default 0.2.
    pub half_track_m: Option<f64>,
    /// Largest wheel speed (m/s). Default 1.
    pub wheel_speed_max_mps: Option<f64>,
    /// Largest |torque| per wheel (N m). Default 12.
    pub wheel_torque_max_nm: Option<f64>,
    /// `[vehicle.motor]`: the DC motors (used with `controller.actuation = "voltage"`).
    #[serde(default)]
    pub motor: MotorSection,
}

/// `[vehicle.motor]`: the fields of [`MotorParams`].
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSection {
    /// Armature resistance (ohm). Default 1.
    pub resistance_ohm: Option<f64>,
    /// Armature inductance (H). Default 0.005.
    pub inductance_h: Option<f64>,
    /// Torque constant at the wheel (N m / A). Default 1.
    pub torque_constant_nm_per_a: Option<f64>,
    /// Back-EMF constant at the wheel (V s / rad). Default 1.
    pub back_emf_v_s_per_rad: Option<f64>,
    /// Largest |voltage| (V). Default 24.
    pub voltage_max_v: Option<f64>,
}

/// `[limits]`: [`KinematicLimits`] (forward driving only, `v_min = 0`), in Nav2's names where
/// Nav2 has them.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Largest linear velocity (m/s). Default 0.4.
    pub max_linear_vel: Option<f64>,
    /// Largest |angular velocity| (rad/s). Default 0.4.
    pub max_angular_vel: Option<f64>,
    /// Diamond coefficient `k_vw` of `|v| + k_vw |w| <= diamond_v_lim` (m). Default 0.8.
    pub diamond_k_vw: Option<f64>,
    /// Diamond bound (m/s). Default 0.6.
    pub diamond_v_lim: Option<f64>,
}

/// `[controller]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// Rate of the tracking MPC (Hz, Nav2's name). Only 20.
    pub controller_frequency: Option<f64>,
    /// MPC horizon (steps). Only 20 (the generated solver's).
    pub horizon: Option<u32>,
    /// What the RESO drives in the hierarchy. Default torque.
    pub actuation: Option<ActuationKey>,
}

/// `controller.actuation`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActuationKey {
    /// Wheel torques ([`agv_runtime::plant::Actuation::Torque`]).
    Torque,
    /// Motor voltages through the DC motors ([`HierarchySettings::with_motors`]).
    Voltage,
}

/// `[load]`: `case = 2`, or any of the three quantities.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSection {
    /// Case of the RESO experiment: 1 (empty) or 2 ([`Load::Case2`]); excludes the others.
    pub case: Option<u32>,
    /// Payload (kg). Default 0.
    pub payload_kg: Option<f64>,
    /// External force along the heading (N). Default 0.
    pub force_n: Option<f64>,
    /// External torque (N m). Default 0.
    pub torque_nm: Option<f64>,
}

/// `[noise]`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSection {
    /// Standard deviation of the localisation noise per axis (m). Default 0.01.
    pub position_m: Option<f64>,
    /// Standard deviation of the heading noise (rad); excludes `heading_deg`. Default 0.5 deg.
    pub heading_rad: Option<f64>,
    /// Standard deviation of the heading noise (degrees); excludes `heading_rad`.
    pub heading_deg: Option<f64>,
    /// Standard deviation of the linear-velocity measurement (m/s; hierarchy). Default 0.001.
    pub velocity_mps: Option<f64>,
    /// Standard deviation of the angular-velocity measurement (rad/s; hierarchy). Default
    /// 0.003.
    pub velocity_radps: Option<f64>,
}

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
}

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
        }
    }

    /// Reads and checks a scenario file; `map.file` is resolved against the file's directory.
    ///
    /// # Errors
    /// [`ScenarioFileError`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioFileError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioFileError::Io {
            path: path.to_path_buf(),
            source,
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

    /// Plans the scenario ([`plan_scenario`] with the lag-aware settings; planning is the same
    /// with the plain ones).
    ///
    /// # Errors
    /// As [`plan_scenario`]: a start or goal outside the map, in an obstacle or unreachable
    /// is [`ScenarioError::Plan`].
    pub fn plan(&self) -> Result<PlannedScenario, ScenarioError> {
        plan_scenario(&self.map, &self.poses, &self.kinematic.lag_aware())
    }
}

/// A numeric range check: `lo <(=) name <= hi`.
struct Range {
    lo: f64,
    lo_inclusive: bool,
    hi: f64,
    note: String,
}

impl Range {
    fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_inclusive: true,
            hi,
            note: String::new(),
        }
    }
    fn positive(hi: f64) -> Self {
        Self {
            lo: 0.0,
            lo_inclusive: false,
            hi,
            note: String::new(),
        }
    }
    fn note(mut self, note: impl Into<String>) -> Self {
        self.note = format!(" ({})", note.into());
        self
    }
    fn check(&self, key: &str, value: f64) -> Result<f64, ScenarioFileError> {
        let lo_ok = if self.lo_inclusive {
            value >= self.lo
        } else {
            value > self.lo
        };
        if value.is_finite() && lo_ok && value <= self.hi {
            return Ok(value);
        }
        let name = key.rsplit('.').next().unwrap_or(key);
        let op = if self.lo_inclusive { "<=" } else { "<" };
        Err(ScenarioFileError::OutOfRange {
            key: key.to_string(),
            value,
            allowed: format!("{} {op} {name} <= {}{}", self.lo, self.hi, self.note),
        })
    }
    /// The value, checked, or the default (not checked).
    fn get(&self, key: &str, value: Option<f64>, default: f64) -> Result<f64, ScenarioFileError> {
        value.map_or(Ok(default), |v| self.check(key, v))
    }
}

impl ScenarioFile {
    /// Parses TOML text: syntax, key names and types only; [`ScenarioFile::resolve`] checks the
    /// values.
    ///
    /// # Errors
    /// [`ScenarioFileError::Syntax`], [`ScenarioFileError::UnknownKey`],
    /// [`ScenarioFileError::MissingKey`] or [`ScenarioFileError::WrongType`], naming the key's
    /// dotted path and line.
    pub fn parse(text: &str) -> Result<Self, ScenarioFileError> {
        toml::from_str(text).map_err(|e| classify(text, &e))
    }

    /// Checks every value and fills in the defaults; loads the map (`map.file` relative to
    /// `base_dir`).
    ///
    /// # Errors
    /// [`ScenarioFileError::OutOfRange`] (also for NaN and infinities),
    /// [`ScenarioFileError::Conflict`], [`ScenarioFileError::TooFewWaypoints`],
    /// [`ScenarioFileError::Map`].
    pub fn resolve(&self, base_dir: &Path) -> Result<Scenario, ScenarioFileError> {
        // Vehicle.
        let d = VehicleParams::default();
        let v = &self.vehicle;
        let big = |hi: f64| Range::positive(hi);
        let dm = MotorParams::default();
        let m = &v.motor;
        let params = VehicleParams {
            mass_kg: big(1000.0).get("vehicle.mass_kg", v.mass_kg, d.mass_kg)?,
            inertia_kgm2: big(1000.0).get(
                "vehicle.inertia_kgm2",
                v.inertia_kgm2,
                d.inertia_kgm2,
            )?,
            deck_length_m: big(5.0).get(
                "vehicle.deck_length_m",
                v.deck_length_m,
                d.deck_length_m,
            )?,
            deck_width_m: big(5.0).get("vehicle.deck_width_m", v.deck_width_m, d.deck_width_m)?,
            wheel_radius_m: big(1.0).get(
                "vehicle.wheel_radius_m",
                v.wheel_radius_m,
                d.wheel_radius_m,
            )?,
            half_track_m: big(2.0).get("vehicle.half_track_m", v.half_track_m, d.half_track_m)?,
            wheel_speed_max_mps: big(10.0).get(
                "vehicle.wheel_speed_max_mps",
                v.wheel_speed_max_mps,
                d.wheel_speed_max_mps,
            )?,
            wheel_torque_max_nm: big(1000.0).get(
                "vehicle.wheel_torque_max_nm",
                v.wheel_torque_max_nm,
                d.wheel_torque_max_nm,
            )?,
            motor: MotorParams {
                resistance_ohm: big(1000.0).get(
                    "vehicle.motor.resistance_ohm",
                    m.resistance_ohm,
                    dm.resistance_ohm,
                )?,
                inductance_h: big(10.0).get(
                    "vehicle.motor.inductance_h",
                    m.inductance_h,
                    dm.inductance_h,
                )?,
                torque_constant_nm_per_a: big(1000.0).get(
                    "vehicle.motor.torque_constant_nm_per_a",
                    m.torque_constant_nm_per_a,
                    dm.torque_constant_nm_per_a,
                )?,
                back_emf_v_s_per_rad: big(1000.0).get(
                    "vehicle.motor.back_emf_v_s_per_rad",
                    m.back_emf_v_s_per_rad,
                    dm.back_emf_v_s_per_rad,
                )?,
                voltage_max_v: big(1000.0).get(
                    "vehicle.motor.voltage_max_v",
                    m.voltage_max_v,
                    dm.voltage_max_v,
                )?,
            },
        };

        // Limits: bounded by what the wheels can do.
        let dl = KinematicLimits::default();
        let l = &self.limits;
        let w_wheels = params.wheel_speed_max_mps / params.half_track_m;
        let limits = KinematicLimits {
            v_min: 0.0,
            v_max: Range::positive(params.wheel_speed_max_mps)
                .note("vehicle.wheel_speed_max_mps; 0 allows no motion")
                .get("limits.max_linear_vel", l.max_linear_vel, dl.v_max)?,
            w_max: Range::positive(w_wheels)
                .note("vehicle.wheel_speed_max_mps / vehicle.half_track_m; 0 allows no turning")
                .get("limits.max_angular_vel", l.max_angular_vel, dl.w_max)?,
            k_vw: Range::closed(0.0, 10.0).get("limits.diamond_k_vw", l.diamond_k_vw, dl.k_vw)?,
            v_lim: Range::positive(10.0).note("0 allows no motion").get(
                "limits.diamond_v_lim",
                l.diamond_v_lim,
                dl.v_lim,
            )?,
        };

        // Controller.
        let c = &self.controller;
        if let Some(f) = c.controller_frequency {
            if f != CONTROLLER_FREQUENCY_HZ || !f.is_finite() {
                return Err(ScenarioFileError::OutOfRange {
                    key: "controller.controller_frequency".into(),
                    value: f,
                    allowed: "controller_frequency = 20 only (the tracking MPC and the RESO's \
                              command period are built for 20 Hz)"
                        .into(),
                });
            }
        }
        if let Some(h) = c.horizon {
            if h as usize != crate::tracking::HORIZON {
                return Err(ScenarioFileError::OutOfRange {
                    key: "controller.horizon".into(),
                    value: f64::from(h),
                    allowed: format!(
                        "horizon = {} only (the generated MPC solver's)",
                        crate::tracking::HORIZON
                    ),
                });
            }
        }

        // Load.
        let ld = &self.load;
        let load = match ld.case {
            Some(case) => {
                for (k, x) in [
                    ("payload_kg", ld.payload_kg),
                    ("force_n", ld.force_n),
                    ("torque_nm", ld.torque_nm),
                ] {
                    if x.is_some() {
                        return Err(ScenarioFileError::Conflict {
                            key: format!("load.{k}"),
                            message: "give either load.case or the load's quantities, not both"
                                .into(),
                        });
                    }
                }
                match case {
                    1 => Load::Payload { mass_kg: 0.0 },
                    2 => Load::Case2,
                    _ => {
                        return Err(ScenarioFileError::OutOfRange {
                            key: "load.case".into(),
                            value: f64::from(case),
                            allowed: "case = 1 (empty) or case = 2 (payload 3 M, f_e = 0.2 M, \
                                      tau_e = 0.2 I)"
                                .into(),
                        })
                    }
                }
            }
            None => {
                let mass_kg = Range::closed(0.0, 3.0 * params.mass_kg)
                    .note("three times the vehicle's mass")
                    .get("load.payload_kg", ld.payload_kg, 0.0)?;
                let f_max = 2.0 * params.wheel_torque_max_nm / params.wheel_radius_m;
                let force_n = Range::closed(-f_max, f_max)
                    .note("the wheels' largest total force 2 T_max / r_w")
                    .get("load.force_n", ld.force_n, 0.0)?;
                let t_max = f_max * params.half_track_m;
                let torque_nm = Range::closed(-t_max, t_max)
                    .note("the wheels' largest yaw torque 2 T_max l_w / r_w")
                    .get("load.torque_nm", ld.torque_nm, 0.0)?;
                if force_n == 0.0 && torque_nm == 0.0 {
                    Load::Payload { mass_kg }
                } else {
                    Load::Custom {
                        mass_kg,
                        force_n,
                        torque_nm,
                    }
                }
            }
        };

        // Noise.
        let dh = HierarchySettings::default();
        let n = &self.noise;
        let position_noise_m =
            Range::closed(0.0, 0.5).get("noise.position_m", n.position_m, dh.position_noise_m)?;
        let heading_noise_rad = match (n.heading_rad, n.heading_deg) {
            (Some(_), Some(_)) => {
                return Err(ScenarioFileError::Conflict {
                    key: "noise.heading_deg".into(),
                    message: "give either noise.heading_rad or noise.heading_deg, not both".into(),
                })
            }
            (Some(r), None) => {
                Range::closed(0.0, std::f64::consts::FRAC_PI_4).check("noise.heading_rad", r)?
            }
            (None, Some(deg)) => Range::closed(0.0, 45.0)
                .check("noise.heading_deg", deg)?
                .to_radians(),
            (None, None) => dh.heading_noise_rad,
        };
        let velocity_noise = [
            Range::closed(0.0, 0.5).get(
                "noise.velocity_mps",
                n.velocity_mps,
                dh.velocity_noise[0],
            )?,
            Range::closed(0.0, 1.0).get(
                "noise.velocity_radps",
                n.velocity_radps,
                dh.velocity_noise[1],
            )?,
        ];
        let seed = self.seed.unwrap_or(dh.seed);

        // Waypoints.
        if self.waypoints.len() < 2 {
            return Err(ScenarioFileError::TooFewWaypoints {
                found: self.waypoints.len(),
            });
        }
        let mut poses = Vec::with_capacity(self.waypoints.len());
        for (i, w) in self.waypoints.iter().enumerate() {
            let any = Range::closed(-1e6, 1e6);
            let tau = 2.0 * std::f64::consts::PI;
            poses.push(Pose::new(
                any.check(&format!("waypoints[{i}].x"), w.x)?,
                any.check(&format!("waypoints[{i}].y"), w.y)?,
                Range::closed(-tau, tau).check(&format!("waypoints[{i}].theta"), w.theta)?,
            ));
        }

        // Map.
        let mp = &self.map;
        let inflation_m = Range::closed(0.0, 5.0).get(
            "map.inflation_radius",
            mp.inflation_radius,
            warehouse::PAPER_INFLATION_M,
        )?;
        let robot_radius_m = Range::positive(5.0).get("map.robot_radius", mp.robot_radius, 0.3)?;
        let (map_source, map) = match (&mp.builtin, &mp.file) {
            (Some(_), Some(_)) => {
                return Err(ScenarioFileError::Conflict {
                    key: "map.file".into(),
                    message: "give either map.builtin or map.file, not both".into(),
                })
            }
            (None, None) => {
                return Err(ScenarioFileError::MissingKey {
                    key: "map.builtin or map.file".into(),
                })
            }
            (Some(b), None) => (MapSource::Builtin(*b), warehouse::paper_map()),
            (None, Some(f)) => {
                let path = base_dir.join(f);
                let map = OccupancyGrid::load(&path).map_err(|source| ScenarioFileError::Map {
                    path: path.clone(),
                    source,
                })?;
                (MapSource::File(path), map)
            }
        };

        // Settings.
        let plain = ScenarioSettings::plain();
        let mut kinematic = ScenarioSettings {
            limits,
            inflation_m,
            footprint_radius_m: robot_radius_m
                + 0.5 * map.resolution_m() * std::f64::consts::SQRT_2,
            ..plain
        };
        kinematic.smoothing.v_c = kinematic.smoothing.v_c.min(limits.v_max).min(limits.v_lim);
        kinematic.tracking.limits = limits;
        kinematic.pid.limits = limits;
        kinematic.sim.position_noise_m = position_noise_m;
        kinematic.sim.heading_noise_rad = heading_noise_rad;
        kinematic.sim.seed = seed;
        let mut hierarchy = HierarchySettings {
            params,
            load,
            limits,
            velocity_noise,
            position_noise_m,
            heading_noise_rad,
            seed,
            ..dh
        };
        if c.actuation == Some(ActuationKey::Voltage) {
            hierarchy = hierarchy.with_motors();
        }
        Ok(Scenario {
            name: self.name.clone().unwrap_or_else(|| "scenario".to_string()),
            map_source,
            map,
            poses,
            kinematic,
            hierarchy,
        })
    }
}

/// Sorts a TOML deserialisation error into a [`ScenarioFileError`], naming the key at its span.
fn classify(text: &str, e: &toml::de::Error) -> ScenarioFileError {
    let msg = e.message().trim().to_string();
    let at = e.span().map_or(0, |s| s.start);
    let loc = locate(text, at);
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or("");
        // On a header line the unknown key is the table itself (`[gripper]`).
        let key = if loc.is_header {
            loc.table
        } else if loc.key.is_empty() {
            join(&loc.table, field)
        } else {
            loc.key
        };
        return ScenarioFileError::UnknownKey {
            key,
            line: loc.line,
            message: msg,
        };
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let field = rest.split('`').next().unwrap_or("");
        // The span is that of the table lacking the key: empty for the document itself.
        let top = e.span().is_none_or(|s| s.is_empty());
        return ScenarioFileError::MissingKey {
            key: if top {
                field.to_string()
            } else {
                join(&loc.table, field)
            },
        };
    }
    if [
        "invalid type",
        "invalid value",
        "unknown variant",
        "invalid length",
    ]
    .iter()
    .any(|p| msg.starts_with(p))
    {
        return ScenarioFileError::WrongType {
            key: if loc.key.is_empty() {
                loc.table
            } else {
                loc.key
            },
            value: loc.value,
            line: loc.line,
            message: msg,
        };
    }
    ScenarioFileError::Syntax {
        line: loc.line,
        message: msg,
    }
}

fn join(table: &str, key: &str) -> String {
    if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    }
}

/// The key at a byte offset of a TOML text, found line by line.
struct Located {
    line: usize,
    /// The table in force (`load`, `waypoints[1]`), `""` at the top.
    table: String,
    /// The dotted key of a `key = value` line, `""` otherwise.
    key: String,
    /// The value text of that line.
    value: String,
    /// The line is a table header.
    is_header: bool,
}

fn locate(text: &str, offset: usize) -> Located {
    let offset = offset.min(text.len());
    let line_no = text[..offset].bytes().filter(|&b| b == b'\n').count();
    let mut table = String::new();
    let mut arrays: Vec<(String, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        let is_header = l.starts_with('[');
        if let Some(name) = l.strip_prefix("[[") {
            let name = name.split("]]").next().unwrap_or("").trim().to_string();
            let n = match arrays.iter_mut().find(|(k, _)| *k == name) {
                Some((_, n)) => {
                    *n += 1;
                    *n
                }
                None => {
                    arrays.push((name.clone(), 0));
                    0
                }
            };
            table = format!("{name}[{n}]");
        } else if let Some(name) = l.strip_prefix('[') {
            let name = name.split(']').next().unwrap_or("").trim();
            // A sub-table of an array element keeps the element's index.
            table = match arrays
                .iter()
                .find(|(k, _)| name.starts_with(&format!("{k}.")))
            {
                Some((k, n)) => format!("{k}[{n}]{}", &name[k.len()..]),
                None => name.to_string(),
            };
        }
        if i == line_no {
            let (key, value) = match (is_header, l.split_once('=')) {
                (false, Some((k, v))) => {
                    let v = v.trim();
                    let v = if v.starts_with('"') || v.starts_with('\'') {
                        v
                    } else {
                        v.split('#').next().unwrap_or("").trim()
                    };
                    (join(&table, k.trim()), v.to_string())
                }
                _ => (String::new(), String::new()),
            };
            return Located {
                line: i + 1,
                table,
                key,
                value,
                is_header,
            };
        }
    }
    Located {
        line: line_no + 1,
        table,
        key: String::new(),
        value: String::new(),
        is_header: false,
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
}
