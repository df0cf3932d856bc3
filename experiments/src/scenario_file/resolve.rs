//! Per-section resolution of a parsed scenario file: every value checked against its range
//! (the message names the dotted key, the value and the range), every absent key given the
//! paper's default, and the settings assembled.

use super::schema::{
    ActuationKey, BaselinesSection, ControllerSection, LimitsSection, LoadSection, MapSection,
    NoiseSection, ScenarioFile, VehicleSection, Waypoint,
};
use super::{MapSource, Scenario, ScenarioFileError, CONTROLLER_FREQUENCY_HZ};
use crate::table1::{BaselineSettings, ScenarioSettings};
use agv_controllers::control::tracking::HORIZON;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::map::OccupancyGrid;
use agv_controllers::planning::route::RouteSettings;
use agv_controllers::planning::warehouse;
use agv_runtime::limits::KinematicLimits;
use agv_runtime::vehicle::{MotorParams, VehicleParams};
use agv_sim::hierarchy::HierarchySettings;
use agv_sim::load::Load;
use std::path::{Path, PathBuf};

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

impl VehicleSection {
    /// `[vehicle]` and `[vehicle.motor]`: every field positive, bounded generously.
    fn resolve(&self) -> Result<VehicleParams, ScenarioFileError> {
        let (d, dm) = (VehicleParams::default(), MotorParams::default());
        let (v, m) = (self, &self.motor);
        let get = |hi: f64, key: &str, value: Option<f64>, default: f64| {
            Range::positive(hi).get(key, value, default)
        };
        Ok(VehicleParams {
            mass_kg: get(1000.0, "vehicle.mass_kg", v.mass_kg, d.mass_kg)?,
            inertia_kgm2: get(
                1000.0,
                "vehicle.inertia_kgm2",
                v.inertia_kgm2,
                d.inertia_kgm2,
            )?,
            deck_length_m: get(
                5.0,
                "vehicle.deck_length_m",
                v.deck_length_m,
                d.deck_length_m,
            )?,
            deck_width_m: get(5.0, "vehicle.deck_width_m", v.deck_width_m, d.deck_width_m)?,
            wheel_radius_m: get(
                1.0,
                "vehicle.wheel_radius_m",
                v.wheel_radius_m,
                d.wheel_radius_m,
            )?,
            half_track_m: get(2.0, "vehicle.half_track_m", v.half_track_m, d.half_track_m)?,
            wheel_speed_max_mps: get(
                10.0,
                "vehicle.wheel_speed_max_mps",
                v.wheel_speed_max_mps,
                d.wheel_speed_max_mps,
            )?,
            wheel_torque_max_nm: get(
                1000.0,
                "vehicle.wheel_torque_max_nm",
                v.wheel_torque_max_nm,
                d.wheel_torque_max_nm,
            )?,
            motor: MotorParams {
                resistance_ohm: get(
                    1000.0,
                    "vehicle.motor.resistance_ohm",
                    m.resistance_ohm,
                    dm.resistance_ohm,
                )?,
                inductance_h: get(
                    10.0,
                    "vehicle.motor.inductance_h",
                    m.inductance_h,
                    dm.inductance_h,
                )?,
                torque_constant_nm_per_a: get(
                    1000.0,
                    "vehicle.motor.torque_constant_nm_per_a",
                    m.torque_constant_nm_per_a,
                    dm.torque_constant_nm_per_a,
                )?,
                back_emf_v_s_per_rad: get(
                    1000.0,
                    "vehicle.motor.back_emf_v_s_per_rad",
                    m.back_emf_v_s_per_rad,
                    dm.back_emf_v_s_per_rad,
                )?,
                voltage_max_v: get(
                    1000.0,
                    "vehicle.motor.voltage_max_v",
                    m.voltage_max_v,
                    dm.voltage_max_v,
                )?,
            },
        })
    }
}

/// Slowest speed limit a scenario may set (m/s, rad/s): the planned reference's duration, and
/// with it the run's time and memory, grow as its inverse (the paper's task takes about 700 s
/// of simulated time at this speed, a few seconds to run).
const MIN_SPEED: f64 = 0.05;

impl LimitsSection {
    /// `[limits]`: bounded by what the wheels of `params` can do.
    fn resolve(&self, params: &VehicleParams) -> Result<KinematicLimits, ScenarioFileError> {
        let dl = KinematicLimits::default();
        let w_wheels = params.wheel_speed_max_mps / params.half_track_m;
        Ok(KinematicLimits {
            v_min: 0.0,
            v_max: Range::closed(MIN_SPEED, params.wheel_speed_max_mps)
                .note("vehicle.wheel_speed_max_mps; slower, a run has no bounded duration")
                .get("limits.max_linear_vel", self.max_linear_vel, dl.v_max)?,
            w_max: Range::closed(MIN_SPEED, w_wheels)
                .note("vehicle.wheel_speed_max_mps / vehicle.half_track_m; slower, a turn has no bounded duration")
                .get("limits.max_angular_vel", self.max_angular_vel, dl.w_max)?,
            k_vw: Range::closed(0.0, 10.0).get(
                "limits.diamond_k_vw",
                self.diamond_k_vw,
                dl.k_vw,
            )?,
            v_lim: Range::closed(MIN_SPEED, 10.0).note("slower, a run has no bounded duration").get(
                "limits.diamond_v_lim",
                self.diamond_v_lim,
                dl.v_lim,
            )?,
        })
    }
}

impl ControllerSection {
    /// `[controller]`: the rate and horizon the controllers are built for; returns whether the
    /// RESO drives motor voltages.
    fn resolve(&self) -> Result<bool, ScenarioFileError> {
        if let Some(f) = self.controller_frequency {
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
        if let Some(h) = self.horizon {
            if h as usize != HORIZON {
                return Err(ScenarioFileError::OutOfRange {
                    key: "controller.horizon".into(),
                    value: f64::from(h),
                    allowed: format!("horizon = {HORIZON} only (the generated MPC solver's)"),
                });
            }
        }
        Ok(self.actuation == Some(ActuationKey::Voltage))
    }
}

impl LoadSection {
    /// `[load]`: `case`, or the payload and the external force and torque, bounded by what
    /// the wheels of `params` can take.
    fn resolve(&self, params: &VehicleParams) -> Result<Load, ScenarioFileError> {
        if let Some(case) = self.case {
            for (k, x) in [
                ("payload_kg", self.payload_kg),
                ("force_n", self.force_n),
                ("torque_nm", self.torque_nm),
            ] {
                if x.is_some() {
                    return Err(ScenarioFileError::Conflict {
                        key: format!("load.{k}"),
                        message: "give either load.case or the load's quantities, not both".into(),
                    });
                }
            }
            return match case {
                1 => Ok(Load::Payload { mass_kg: 0.0 }),
                2 => Ok(Load::Case2),
                _ => Err(ScenarioFileError::OutOfRange {
                    key: "load.case".into(),
                    value: f64::from(case),
                    allowed: "case = 1 (empty) or case = 2 (payload 3 M, f_e = 0.2 M, \
                              tau_e = 0.2 I)"
                        .into(),
                }),
            };
        }
        let mass_kg = Range::closed(0.0, 3.0 * params.mass_kg)
            .note("three times the vehicle's mass")
            .get("load.payload_kg", self.payload_kg, 0.0)?;
        let f_max = 2.0 * params.wheel_torque_max_nm / params.wheel_radius_m;
        let force_n = Range::closed(-f_max, f_max)
            .note("the wheels' largest total force 2 T_max / r_w")
            .get("load.force_n", self.force_n, 0.0)?;
        let t_max = f_max * params.half_track_m;
        let torque_nm = Range::closed(-t_max, t_max)
            .note("the wheels' largest yaw torque 2 T_max l_w / r_w")
            .get("load.torque_nm", self.torque_nm, 0.0)?;
        Ok(if force_n == 0.0 && torque_nm == 0.0 {
            Load::Payload { mass_kg }
        } else {
            Load::Custom {
                mass_kg,
                force_n,
                torque_nm,
            }
        })
    }
}

/// The noise of `[noise]`.
struct Noise {
    position_m: f64,
    heading_rad: f64,
    velocity: [f64; 2],
}

impl NoiseSection {
    /// `[noise]`: localisation (position, heading in radians or degrees) and velocity noise.
    fn resolve(&self) -> Result<Noise, ScenarioFileError> {
        let dh = HierarchySettings::default();
        let position_m = Range::closed(0.0, 0.5).get(
            "noise.position_m",
            self.position_m,
            dh.position_noise_m,
        )?;
        let heading_rad = match (self.heading_rad, self.heading_deg) {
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
        let velocity = [
            Range::closed(0.0, 0.5).get(
                "noise.velocity_mps",
                self.velocity_mps,
                dh.velocity_noise[0],
            )?,
            Range::closed(0.0, 1.0).get(
                "noise.velocity_radps",
                self.velocity_radps,
                dh.velocity_noise[1],
            )?,
        ];
        Ok(Noise {
            position_m,
            heading_rad,
            velocity,
        })
    }
}

impl BaselinesSection {
    /// `[baselines]`: gains within `0 <= k <= 100`, the reference's speed within the
    /// scenario's `limits`, its acceleration within `0 < a <= 10`.
    fn resolve(&self, limits: &KinematicLimits) -> Result<BaselineSettings, ScenarioFileError> {
        let d = BaselineSettings::TUNED;
        let (p, a) = (&self.mpc_pid, &self.astar_mpc);
        let gain = Range::closed(0.0, 100.0);
        let mut b = d;
        b.pid_v_gains.k_p = gain.get("baselines.mpc_pid.v_kp", p.v_kp, d.pid_v_gains.k_p)?;
        b.pid_v_gains.k_i = gain.get("baselines.mpc_pid.v_ki", p.v_ki, d.pid_v_gains.k_i)?;
        b.pid_v_gains.k_d = gain.get("baselines.mpc_pid.v_kd", p.v_kd, d.pid_v_gains.k_d)?;
        b.pid_w_gains.k_p = gain.get("baselines.mpc_pid.w_kp", p.w_kp, d.pid_w_gains.k_p)?;
        b.pid_w_gains.k_i = gain.get("baselines.mpc_pid.w_ki", p.w_ki, d.pid_w_gains.k_i)?;
        b.pid_w_gains.k_d = gain.get("baselines.mpc_pid.w_kd", p.w_kd, d.pid_w_gains.k_d)?;
        let v_hi = limits.v_max.min(limits.v_lim);
        b.astar.speed_mps = Range::closed(MIN_SPEED, v_hi)
            .note("limits.max_linear_vel and limits.diamond_v_lim")
            .get(
                "baselines.astar_mpc.speed_mps",
                a.speed_mps,
                d.astar.speed_mps.min(v_hi),
            )?;
        b.astar.accel_mps2 = Range::positive(10.0).get(
            "baselines.astar_mpc.accel_mps2",
            a.accel_mps2,
            d.astar.accel_mps2,
        )?;
        b.astar.turn_rate_radps = Range::positive(limits.w_max)
            .note("limits.max_angular_vel")
            .get(
                "baselines.astar_mpc.turn_rate_radps",
                a.turn_rate_radps,
                d.astar.turn_rate_radps.min(limits.w_max),
            )?;
        b.astar.stop_angle_rad = match a.stop_angle_rad {
            Some(x) => Range::closed(0.0, 4.0)
                .note("above pi: no stops")
                .check("baselines.astar_mpc.stop_angle_rad", x)?,
            None => d.astar.stop_angle_rad,
        };
        Ok(b)
    }
}

/// `[[waypoints]]`: at least two, finite and within a megametre, headings within a turn.
fn resolve_waypoints(waypoints: &[Waypoint]) -> Result<Vec<Pose>, ScenarioFileError> {
    if waypoints.len() < 2 {
        return Err(ScenarioFileError::TooFewWaypoints {
            found: waypoints.len(),
        });
    }
    let any = Range::closed(-1e6, 1e6);
    let tau = 2.0 * std::f64::consts::PI;
    let turn = Range::closed(-tau, tau);
    waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| {
            Ok(Pose::new(
                any.check(&format!("waypoints[{i}].x"), w.x)?,
                any.check(&format!("waypoints[{i}].y"), w.y)?,
                turn.check(&format!("waypoints[{i}].theta"), w.theta)?,
            ))
        })
        .collect()
}

/// The map of `[map]` and its radii.
struct Map {
    source: MapSource,
    grid: OccupancyGrid,
    inflation_m: f64,
    robot_radius_m: f64,
}

impl MapSection {
    /// `[map]`: exactly one of `builtin` and `file` (loaded relative to `base_dir`), and the
    /// inflation and robot radii.
    fn resolve(&self, base_dir: &Path) -> Result<Map, ScenarioFileError> {
        let inflation_m = Range::closed(0.0, 5.0).get(
            "map.inflation_radius",
            self.inflation_radius,
            warehouse::PAPER_INFLATION_M,
        )?;
        let robot_radius_m =
            Range::positive(5.0).get("map.robot_radius", self.robot_radius, 0.3)?;
        let (source, grid) = match (&self.builtin, &self.file) {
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
                let path: PathBuf = base_dir.join(f);
                let grid = OccupancyGrid::load(&path).map_err(|source| ScenarioFileError::Map {
                    path: path.clone(),
                    source,
                })?;
                (MapSource::File(path), grid)
            }
        };
        Ok(Map {
            source,
            grid,
            inflation_m,
            robot_radius_m,
        })
    }
}

impl ScenarioFile {
    /// Checks every value and fills in the defaults; loads the map (`map.file` relative to
    /// `base_dir`).
    ///
    /// # Errors
    /// [`ScenarioFileError::OutOfRange`] (also for NaN and infinities),
    /// [`ScenarioFileError::Conflict`], [`ScenarioFileError::TooFewWaypoints`],
    /// [`ScenarioFileError::Map`]; [`ScenarioFileError::Setting`] if the settings built fail
    /// their own check.
    pub fn resolve(&self, base_dir: &Path) -> Result<Scenario, ScenarioFileError> {
        let params = self.vehicle.resolve()?;
        let limits = self.limits.resolve(&params)?;
        let voltage = self.controller.resolve()?;
        let load = self.load.resolve(&params)?;
        let noise = self.noise.resolve()?;
        let dh = HierarchySettings::default();
        let seed = self.seed.unwrap_or(dh.seed);
        let poses = resolve_waypoints(&self.waypoints)?;
        let map = self.map.resolve(base_dir)?;

        let mut kinematic = ScenarioSettings::plain();
        let mut route = RouteSettings {
            limits,
            inflation_m: map.inflation_m,
            footprint_radius_m: map.robot_radius_m
                + 0.5 * map.grid.resolution_m() * std::f64::consts::SQRT_2,
            ..kinematic.route
        };
        route.smoothing.v_c = route.smoothing.v_c.min(limits.v_max).min(limits.v_lim);
        kinematic.route = route;
        kinematic.astar.speed_mps = route.smoothing.v_c;
        kinematic.baselines = self.baselines.resolve(&limits)?;
        kinematic.tracking.limits = limits;
        kinematic.pid.limits = limits;
        kinematic.sim.position_noise_m = noise.position_m;
        kinematic.sim.heading_noise_rad = noise.heading_rad;
        kinematic.sim.seed = seed;
        let mut hierarchy = HierarchySettings {
            load,
            velocity_noise: noise.velocity,
            position_noise_m: noise.position_m,
            heading_noise_rad: noise.heading_rad,
            seed,
            ..dh
        };
        hierarchy.controller.params = params;
        hierarchy.controller.tracking.limits = limits;
        if voltage {
            hierarchy = hierarchy.with_motors();
        }
        kinematic.validate()?;
        hierarchy.validate()?;
        if self.faults.len() > super::MAX_FAULTS {
            return Err(ScenarioFileError::Conflict {
                key: "faults".to_string(),
                message: format!(
                    "{} entries: allowed at most {}",
                    self.faults.len(),
                    super::MAX_FAULTS
                ),
            });
        }
        let faults = self
            .faults
            .iter()
            .enumerate()
            .map(|(index, f)| {
                // The names are single words: a `,`, `@` or `=` in them would read as more keys.
                for (key, value) in [("kind", Some(&f.kind)), ("wheel", f.wheel.as_ref())] {
                    if value.is_some_and(|v| v.contains([',', '@', '='])) {
                        return Err(ScenarioFileError::Conflict {
                            key: format!("faults[{index}].{key}"),
                            message: format!("{value:?}: a name, without `,`, `@` or `=`"),
                        });
                    }
                }
                // In range, and within what this scenario's vehicle is specified for.
                agv_sim::faults::Fault::parse(&f.text())
                    .and_then(|fault| fault.for_vehicle(&hierarchy.controller))
                    .map_err(|source| ScenarioFileError::Fault { index, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Scenario {
            name: self.name.clone().unwrap_or_else(|| "scenario".to_string()),
            map_source: map.source,
            map: map.grid,
            poses,
            kinematic,
            hierarchy,
            faults,
        })
    }
}
