//! The schema of a scenario file, as written: every optional key `None` when absent.

use serde::Deserialize;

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
    /// The tuned baselines of Table I.
    #[serde(default)]
    pub baselines: BaselinesSection,
    /// `[[faults]]`: faults injected into the supervised hierarchy runs (`agv simulate`,
    /// `agv faults`), each as `agv simulate --fault KIND@T,...` writes it.
    #[serde(default)]
    pub faults: Vec<FaultEntry>,
}

/// One `[[faults]]` entry: `kind` and `at` (s), and the keys of its kind
/// ([`agv_sim::faults`]); a key its kind does not take is refused.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultEntry {
    /// The kind (`dropout`, `jump`, ... `obstacle`).
    pub kind: String,
    /// Start (s, on the reference's clock).
    pub at: f64,
    /// Duration (s).
    #[serde(rename = "for")]
    pub for_s: Option<f64>,
    /// Metres (`jump`, `obstacle`'s distance ahead).
    pub m: Option<f64>,
    /// Radians (`jump`).
    pub rad: Option<f64>,
    /// Standard deviation (`noise_burst`, m).
    pub std: Option<f64>,
    /// Payload (`payload_step`, kg).
    pub kg: Option<f64>,
    /// Force (`force_step`, `impulse`, N).
    pub n: Option<f64>,
    /// Torque (`force_step`, `impulse`, N m).
    pub nm: Option<f64>,
    /// Fraction (`torque_saturation`, `weak_motor`, `wheel_slip`).
    pub fraction: Option<f64>,
    /// `right` or `left` (`weak_motor`, `wheel_slip`, `stuck_motor`).
    pub wheel: Option<String>,
    /// Lateness (`tick_jitter`, ms).
    pub ms: Option<f64>,
    /// Iterations (`mpc_iteration_cap`).
    pub iterations: Option<f64>,
    /// Ticks (`mpc_failure`).
    pub ticks: Option<f64>,
    /// Depth along the path (`obstacle`, m).
    pub size: Option<f64>,
    /// Width across the path (`obstacle`, m).
    pub across: Option<f64>,
}

impl FaultEntry {
    /// The entry as `KIND@T[,KEY=VALUE...]`, for [`agv_sim::faults::Fault::parse`].
    pub fn text(&self) -> String {
        let mut s = format!("{}@{}", self.kind, self.at);
        let numbers = [
            ("for", self.for_s),
            ("m", self.m),
            ("rad", self.rad),
            ("std", self.std),
            ("kg", self.kg),
            ("n", self.n),
            ("nm", self.nm),
            ("fraction", self.fraction),
            ("ms", self.ms),
            ("iterations", self.iterations),
            ("ticks", self.ticks),
            ("size", self.size),
            ("across", self.across),
        ];
        for (k, v) in numbers {
            if let Some(v) = v {
                s += &format!(",{k}={v}");
            }
        }
        if let Some(w) = &self.wheel {
            s += &format!(",wheel={w}");
        }
        s
    }
}

/// `[baselines]`: the baselines' own parts of Table I at the values `agv tune-baselines`
/// found ([`BaselineSettings`](crate::table1::BaselineSettings)); every key
/// defaults to [`BaselineSettings::TUNED`](crate::table1::BaselineSettings::TUNED).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselinesSection {
    /// `[baselines.mpc_pid]`: the PID tracker's gains.
    #[serde(default)]
    pub mpc_pid: PidBaselineSection,
    /// `[baselines.astar_mpc]`: the constant-speed reference's timing.
    #[serde(default)]
    pub astar_mpc: AstarBaselineSection,
}

/// `[baselines.mpc_pid]`: `(k_P, k_I, k_D)` of the speed loop (`v_*`) and of the turn-rate
/// loop (`w_*`).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidBaselineSection {
    /// Speed loop `k_P` ((m/s) / m).
    pub v_kp: Option<f64>,
    /// Speed loop `k_I` ((m/s) / (m s)).
    pub v_ki: Option<f64>,
    /// Speed loop `k_D` ((m/s) s / m).
    pub v_kd: Option<f64>,
    /// Turn-rate loop `k_P` ((rad/s) / rad).
    pub w_kp: Option<f64>,
    /// Turn-rate loop `k_I`.
    pub w_ki: Option<f64>,
    /// Turn-rate loop `k_D`.
    pub w_kd: Option<f64>,
}

/// `[baselines.astar_mpc]`: the timing of scheme b's constant-speed reference.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AstarBaselineSection {
    /// Cruise speed `v_c` (m/s).
    pub speed_mps: Option<f64>,
    /// Acceleration of the ramps at each leg's ends (m/s^2).
    pub accel_mps2: Option<f64>,
    /// Peak turn rate of the in-place turns (rad/s).
    pub turn_rate_radps: Option<f64>,
    /// Corners turning by more than this are stopped at and turned in place (rad; above pi:
    /// none).
    pub stop_angle_rad: Option<f64>,
}

/// `[map]`: exactly one of `builtin` and `file`.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSection {
    /// A built-in map: `"paper"` ([`paper_map`](agv_controllers::planning::warehouse::paper_map)).
    pub builtin: Option<BuiltinMap>,
    /// A ROS map_server YAML file, relative to the scenario file's directory.
    pub file: Option<String>,
    /// Inflation radius of the planning grid (m). Default
    /// [`PAPER_INFLATION_M`](agv_controllers::planning::warehouse::PAPER_INFLATION_M).
    pub inflation_radius: Option<f64>,
    /// Robot radius (m): the footprint grid (collision checks) is the map inflated by this
    /// plus a cell's half-diagonal. Default 0.3.
    pub robot_radius: Option<f64>,
}

/// Built-in maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BuiltinMap {
    /// [`paper_map`](agv_controllers::planning::warehouse::paper_map).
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

/// `[vehicle]`: the fields of [`VehicleParams`](agv_runtime::vehicle::VehicleParams).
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

/// `[vehicle.motor]`: the fields of [`MotorParams`](agv_runtime::vehicle::MotorParams).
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

/// `[limits]`: [`KinematicLimits`](agv_runtime::limits::KinematicLimits) (forward driving only,
/// `v_min = 0`), in Nav2's names where Nav2 has them.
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
    /// Wheel torques ([`agv_runtime::vehicle::Actuation::Torque`]).
    Torque,
    /// Motor voltages through the DC motors
    /// ([`HierarchySettings::with_motors`](agv_sim::hierarchy::HierarchySettings::with_motors)).
    Voltage,
}

/// `[load]`: `case = 2`, or any of the three quantities.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSection {
    /// Case of the RESO experiment: 1 (empty) or 2
    /// ([`Load::Case2`](agv_sim::load::Load::Case2)); excludes the others.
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
