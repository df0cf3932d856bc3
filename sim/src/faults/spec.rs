//! What a fault is: its kind, when, for how long, and its sizes as typed fields per kind;
//! read from and written as `KIND@T[,KEY=VALUE...]`.

use agv_controllers::control::hierarchy::{HierarchyControllerSettings, HIGH_TICK_S};
use agv_runtime::setting::{require, BadSetting};
use agv_runtime::vehicle::Actuation;

/// The kinds of [`Fault`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// No pose.
    Dropout,
    /// A localisation glitch: the pose jumps and returns.
    Jump,
    /// Extra localisation noise.
    NoiseBurst,
    /// NaN poses marked valid.
    NanPose,
    /// The same pose and stamp repeated.
    StalePose,
    /// The payload changes.
    PayloadStep,
    /// A lasting external force and torque.
    ForceStep,
    /// A short push.
    Impulse,
    /// Both wheels limited to a fraction of their limit.
    TorqueSaturation,
    /// One wheel's input scaled.
    WeakMotor,
    /// One wheel transmits a fraction of its input (loss of traction).
    WheelSlip,
    /// One wheel's input zero.
    StuckMotor,
    /// The high-level step late by up to a bound.
    TickJitter,
    /// The MPC's QP iterations capped.
    MpcIterationCap,
    /// The MPC's solve discarded as failed for some ticks.
    MpcFailure,
    /// A box appears on the planned path ahead.
    Obstacle,
}

/// Distance within which the vehicle senses an `obstacle` (m, from its centre to the box).
pub const SENSING_RANGE_M: f64 = 2.0;
/// Least distance ahead an `obstacle`'s near face appears at (m, along the reference).
pub const MIN_OBSTACLE_AHEAD_M: f64 = 1.0;

impl FaultKind {
    /// Every kind, in the campaign's order.
    pub const ALL: [FaultKind; 16] = [
        FaultKind::Dropout,
        FaultKind::Jump,
        FaultKind::NoiseBurst,
        FaultKind::NanPose,
        FaultKind::StalePose,
        FaultKind::PayloadStep,
        FaultKind::ForceStep,
        FaultKind::Impulse,
        FaultKind::TorqueSaturation,
        FaultKind::WeakMotor,
        FaultKind::WheelSlip,
        FaultKind::StuckMotor,
        FaultKind::TickJitter,
        FaultKind::MpcIterationCap,
        FaultKind::MpcFailure,
        FaultKind::Obstacle,
    ];

    /// The name in `KIND@T`.
    pub fn as_str(self) -> &'static str {
        match self {
            FaultKind::Dropout => "dropout",
            FaultKind::Jump => "jump",
            FaultKind::NoiseBurst => "noise_burst",
            FaultKind::NanPose => "nan_pose",
            FaultKind::StalePose => "stale_pose",
            FaultKind::PayloadStep => "payload_step",
            FaultKind::ForceStep => "force_step",
            FaultKind::Impulse => "impulse",
            FaultKind::TorqueSaturation => "torque_saturation",
            FaultKind::WeakMotor => "weak_motor",
            FaultKind::WheelSlip => "wheel_slip",
            FaultKind::StuckMotor => "stuck_motor",
            FaultKind::TickJitter => "tick_jitter",
            FaultKind::MpcIterationCap => "mpc_iteration_cap",
            FaultKind::MpcFailure => "mpc_failure",
            FaultKind::Obstacle => "obstacle",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// One of the two driven wheels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wheel {
    /// The right wheel (the default).
    #[default]
    Right,
    /// The left wheel.
    Left,
}

impl Wheel {
    /// `right` or `left`.
    pub fn as_str(self) -> &'static str {
        match self {
            Wheel::Right => "right",
            Wheel::Left => "left",
        }
    }
}

/// A fault's kind with its sizes, each in its own unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultSpec {
    /// No pose.
    Dropout,
    /// The measured pose jumps sideways by `m` and turns by `rad`.
    Jump {
        /// Sideways (m).
        m: f64,
        /// Turn (rad).
        rad: f64,
    },
    /// Extra localisation noise of standard deviation `std` per axis (m).
    NoiseBurst {
        /// Standard deviation (m; the heading's `std / 0.3` rad).
        std: f64,
    },
    /// NaN poses marked valid.
    NanPose,
    /// The same pose and stamp repeated.
    StalePose,
    /// The payload becomes `kg`.
    PayloadStep {
        /// The new payload (kg).
        kg: f64,
    },
    /// A lasting external force and torque.
    ForceStep {
        /// Force (N).
        n: f64,
        /// Torque (N m).
        nm: f64,
    },
    /// A short push.
    Impulse {
        /// Force (N).
        n: f64,
        /// Torque (N m).
        nm: f64,
    },
    /// Both wheels limited to `fraction` of their limit.
    TorqueSaturation {
        /// In `[0, 1]`.
        fraction: f64,
    },
    /// One wheel's input scaled by `fraction`.
    WeakMotor {
        /// The wheel.
        wheel: Wheel,
        /// In `[0, 1]`.
        fraction: f64,
    },
    /// One wheel transmits `fraction` of its input (loss of traction).
    WheelSlip {
        /// The wheel.
        wheel: Wheel,
        /// In `[0, 1]`.
        fraction: f64,
    },
    /// One wheel's input zero.
    StuckMotor {
        /// The wheel.
        wheel: Wheel,
    },
    /// The high-level step up to `ms` late (seeded).
    TickJitter {
        /// Largest delay (ms).
        ms: f64,
    },
    /// The MPC's QP capped at `iterations` per solve.
    MpcIterationCap {
        /// At least 1.
        iterations: u32,
    },
    /// The MPC's solve discarded as failed for `ticks` high-level ticks.
    MpcFailure {
        /// At least 1.
        ticks: u32,
    },
    /// A box on the planned path `m` ahead of the vehicle, `size` deep and `across` wide.
    Obstacle {
        /// Its centre ahead of the vehicle along the reference (m).
        m: f64,
        /// Depth along the path (m).
        size: f64,
        /// Width across the path (m).
        across: f64,
    },
}

impl FaultSpec {
    /// The kind.
    pub fn kind(&self) -> FaultKind {
        match self {
            FaultSpec::Dropout => FaultKind::Dropout,
            FaultSpec::Jump { .. } => FaultKind::Jump,
            FaultSpec::NoiseBurst { .. } => FaultKind::NoiseBurst,
            FaultSpec::NanPose => FaultKind::NanPose,
            FaultSpec::StalePose => FaultKind::StalePose,
            FaultSpec::PayloadStep { .. } => FaultKind::PayloadStep,
            FaultSpec::ForceStep { .. } => FaultKind::ForceStep,
            FaultSpec::Impulse { .. } => FaultKind::Impulse,
            FaultSpec::TorqueSaturation { .. } => FaultKind::TorqueSaturation,
            FaultSpec::WeakMotor { .. } => FaultKind::WeakMotor,
            FaultSpec::WheelSlip { .. } => FaultKind::WheelSlip,
            FaultSpec::StuckMotor { .. } => FaultKind::StuckMotor,
            FaultSpec::TickJitter { .. } => FaultKind::TickJitter,
            FaultSpec::MpcIterationCap { .. } => FaultKind::MpcIterationCap,
            FaultSpec::MpcFailure { .. } => FaultKind::MpcFailure,
            FaultSpec::Obstacle { .. } => FaultKind::Obstacle,
        }
    }

    /// The kind's defaults.
    pub fn default_for(kind: FaultKind) -> Self {
        match kind {
            FaultKind::Dropout => FaultSpec::Dropout,
            FaultKind::Jump => FaultSpec::Jump { m: 0.5, rad: 0.2 },
            FaultKind::NoiseBurst => FaultSpec::NoiseBurst { std: 0.05 },
            FaultKind::NanPose => FaultSpec::NanPose,
            FaultKind::StalePose => FaultSpec::StalePose,
            FaultKind::PayloadStep => FaultSpec::PayloadStep { kg: 90.0 },
            FaultKind::ForceStep => FaultSpec::ForceStep { n: 20.0, nm: 0.0 },
            FaultKind::Impulse => FaultSpec::Impulse { n: 100.0, nm: 0.0 },
            FaultKind::TorqueSaturation => FaultSpec::TorqueSaturation { fraction: 0.5 },
            FaultKind::WeakMotor => FaultSpec::WeakMotor {
                wheel: Wheel::Right,
                fraction: 0.5,
            },
            FaultKind::WheelSlip => FaultSpec::WheelSlip {
                wheel: Wheel::Right,
                fraction: 0.3,
            },
            FaultKind::StuckMotor => FaultSpec::StuckMotor {
                wheel: Wheel::Right,
            },
            FaultKind::TickJitter => FaultSpec::TickJitter { ms: 40.0 },
            FaultKind::MpcIterationCap => FaultSpec::MpcIterationCap { iterations: 1 },
            FaultKind::MpcFailure => FaultSpec::MpcFailure { ticks: 2 },
            FaultKind::Obstacle => FaultSpec::Obstacle {
                m: 2.0,
                size: 0.4,
                across: 0.4,
            },
        }
    }

    /// The keys of this kind (besides `for`) with their values, in the kind's order.
    fn values(&self) -> ([(&'static str, Value); 3], usize) {
        use Value::{Number as N, Side as W};
        let none = ("", N(0.0));
        match *self {
            FaultSpec::Jump { m, rad } => ([("m", N(m)), ("rad", N(rad)), none], 2),
            FaultSpec::NoiseBurst { std } => ([("std", N(std)), none, none], 1),
            FaultSpec::PayloadStep { kg } => ([("kg", N(kg)), none, none], 1),
            FaultSpec::ForceStep { n, nm } | FaultSpec::Impulse { n, nm } => {
                ([("n", N(n)), ("nm", N(nm)), none], 2)
            }
            FaultSpec::TorqueSaturation { fraction } => {
                ([("fraction", N(fraction)), none, none], 1)
            }
            FaultSpec::WeakMotor { wheel, fraction } | FaultSpec::WheelSlip { wheel, fraction } => {
                ([("wheel", W(wheel)), ("fraction", N(fraction)), none], 2)
            }
            FaultSpec::StuckMotor { wheel } => ([("wheel", W(wheel)), none, none], 1),
            FaultSpec::TickJitter { ms } => ([("ms", N(ms)), none, none], 1),
            FaultSpec::MpcIterationCap { iterations } => {
                ([("iterations", N(f64::from(iterations))), none, none], 1)
            }
            FaultSpec::MpcFailure { ticks } => ([("ticks", N(f64::from(ticks))), none, none], 1),
            FaultSpec::Obstacle { m, size, across } => {
                ([("m", N(m)), ("size", N(size)), ("across", N(across))], 3)
            }
            FaultSpec::Dropout | FaultSpec::NanPose | FaultSpec::StalePose => {
                ([none, none, none], 0)
            }
        }
    }
}

/// A key's value in a fault's text.
#[derive(Clone, Copy)]
enum Value {
    Number(f64),
    Side(Wheel),
}

/// One fault: its kind and sizes, when and for how long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What, with its sizes.
    pub spec: FaultSpec,
    /// Start (s, the reference's clock).
    pub at_s: f64,
    /// Duration (s; infinite: to the end). `mpc_failure` lasts its `ticks` high-level ticks.
    pub duration_s: f64,
}

/// A fault that does not parse or is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fault `{text}`: {problem}")]
pub struct FaultError {
    /// The fault as written.
    pub text: String,
    /// What is wrong, with the range allowed.
    pub problem: String,
}

/// The heaviest payload a vehicle is specified for, in multiples of its own mass `M_0`: the
/// paper's payload range (its case 2 carries three times the vehicle's mass).
pub const MAX_PAYLOAD_RATIO: f64 = 3.0;

/// A fault's size outside what the vehicle it runs on is specified for ([`Fault::check_vehicle`]):
/// the range depends on the vehicle, so it is stated with numbers.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{key} = {value} is outside what the vehicle is specified for: allowed {lo} <= {key} <= {hi} ({why})")]
pub struct OutOfSpec {
    /// The key (`kg`, `fraction`).
    pub key: &'static str,
    /// The value given.
    pub value: f64,
    /// The least value allowed.
    pub lo: f64,
    /// The largest value allowed.
    pub hi: f64,
    /// Where the range comes from.
    pub why: &'static str,
}

/// `x` to nine decimals: a bound computed from the vehicle's parameters (`60 / 240`) is
/// stated and compared as the number it is meant to be, not `0.25000000000000006`.
fn tidy(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// The heaviest payload `controller`'s vehicle is specified for (kg):
/// [`MAX_PAYLOAD_RATIO`] times its mass.
pub fn max_payload_kg(controller: &HierarchyControllerSettings) -> f64 {
    tidy(MAX_PAYLOAD_RATIO * controller.params.mass_kg)
}

/// The least `torque_saturation` fraction `controller`'s vehicle is specified for: the
/// fraction of the wheels' limit at which they still brake the heaviest vehicle specified
/// (`M_0` plus [`max_payload_kg`]) at the supervisor's stop deceleration `decel_mps2`, i.e.
/// stop it within the distance the stop and the collision monitor plan for. Below it a
/// protective stop overruns that distance. The wheels' braking torque at the limit is the
/// torque limit (torque drive) or the motors' stall torque `k_t V_max / R_a` within it
/// (voltage drive). Default vehicle, torque drive: `120 kg * 0.5 m/s^2 / (2 * 12 N m / 0.1 m)
/// = 0.25`.
pub fn min_torque_fraction(controller: &HierarchyControllerSettings) -> f64 {
    let p = &controller.params;
    let torque_nm = match controller.actuation {
        Actuation::Torque => p.wheel_torque_max_nm,
        Actuation::DcMotor => p
            .wheel_torque_max_nm
            .min(p.motor.torque_constant_nm_per_a * p.motor.voltage_max_v / p.motor.resistance_ohm),
    };
    let force_n = 2.0 * torque_nm / p.wheel_radius_m;
    let heaviest_kg = p.mass_kg + max_payload_kg(controller);
    tidy(heaviest_kg * controller.supervisor.decel_mps2 / force_n)
}

/// Longest fault start and duration accepted (s): a run is a few minutes.
pub const MAX_FAULT_TIME_S: f64 = 3600.0;

/// A whole number of at least 1 (and at most `hi`), from a fault's text.
fn whole(x: f64, name: &'static str, allowed: &'static str, hi: f64) -> Result<u32, BadSetting> {
    require((1.0..=hi).contains(&x), name, x, allowed)?;
    require(x.fract() == 0.0, name, x, "must be a whole number")?;
    Ok(x as u32)
}

impl Fault {
    /// The kind's default fault at `at_s`.
    pub fn new(kind: FaultKind, at_s: f64) -> Self {
        let duration_s = match kind {
            FaultKind::Dropout | FaultKind::NanPose | FaultKind::Jump | FaultKind::NoiseBurst => {
                1.0
            }
            FaultKind::StalePose => 0.3,
            FaultKind::Impulse => 0.1,
            FaultKind::WheelSlip => 1.0,
            FaultKind::MpcFailure => 2.0 * HIGH_TICK_S,
            _ => f64::INFINITY,
        };
        Self {
            spec: FaultSpec::default_for(kind),
            at_s,
            duration_s,
        }
    }

    /// The kind.
    pub fn kind(&self) -> FaultKind {
        self.spec.kind()
    }

    /// Parses `KIND@T[,KEY=VALUE...]`.
    ///
    /// # Errors
    /// [`FaultError`] naming the fault and the range allowed.
    pub fn parse(text: &str) -> Result<Self, FaultError> {
        let bad = |problem: String| FaultError {
            text: text.to_string(),
            problem,
        };
        let mut parts = text.split(',');
        let head = parts.next().unwrap_or("");
        let (kind, at) = head
            .split_once('@')
            .ok_or_else(|| bad("expected KIND@T[,KEY=VALUE...]".to_string()))?;
        let kind = FaultKind::parse(kind.trim()).ok_or_else(|| {
            let names: Vec<&str> = FaultKind::ALL.iter().map(|k| k.as_str()).collect();
            bad(format!("unknown kind; known: {}", names.join(", ")))
        })?;
        let number = |key: &str, v: &str| -> Result<f64, FaultError> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("{key} = {v:?} is not a finite number")))
        };
        let mut f = Fault::new(kind, number("T", at)?);
        let (mut given, count) = f.spec.values();
        let (mut across, mut for_given) = (false, false);
        for kv in parts {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| bad(format!("{kv:?}: expected KEY=VALUE")))?;
            let k = k.trim();
            if k == "for" {
                f.duration_s = number(k, v)?;
                for_given = true;
                continue;
            }
            let Some(slot) = given[..count].iter_mut().find(|(key, _)| *key == k) else {
                let mut keys = vec!["for"];
                keys.extend(given[..count].iter().map(|(key, _)| *key));
                return Err(bad(format!(
                    "unknown key `{k}` for {}; known: {}",
                    kind.as_str(),
                    keys.join(", ")
                )));
            };
            slot.1 = match slot.1 {
                Value::Side(_) => Value::Side(match v.trim() {
                    "right" => Wheel::Right,
                    "left" => Wheel::Left,
                    _ => return Err(bad(format!("wheel = {v:?}: right or left"))),
                }),
                Value::Number(_) => Value::Number(number(k, v)?),
            };
            across |= k == "across";
        }
        // An obstacle's width follows its depth unless given.
        if kind == FaultKind::Obstacle && !across {
            given[2].1 = given[1].1;
        }
        let num = |i: usize| match given[i].1 {
            Value::Number(x) => x,
            Value::Side(_) => f64::NAN,
        };
        let side = |i: usize| match given[i].1 {
            Value::Side(w) => w,
            Value::Number(_) => Wheel::Right,
        };
        let spec = match kind {
            FaultKind::Dropout => Ok(FaultSpec::Dropout),
            FaultKind::NanPose => Ok(FaultSpec::NanPose),
            FaultKind::StalePose => Ok(FaultSpec::StalePose),
            FaultKind::Jump => Ok(FaultSpec::Jump {
                m: num(0),
                rad: num(1),
            }),
            FaultKind::NoiseBurst => Ok(FaultSpec::NoiseBurst { std: num(0) }),
            FaultKind::PayloadStep => Ok(FaultSpec::PayloadStep { kg: num(0) }),
            FaultKind::ForceStep => Ok(FaultSpec::ForceStep {
                n: num(0),
                nm: num(1),
            }),
            FaultKind::Impulse => Ok(FaultSpec::Impulse {
                n: num(0),
                nm: num(1),
            }),
            FaultKind::TorqueSaturation => Ok(FaultSpec::TorqueSaturation { fraction: num(0) }),
            FaultKind::WeakMotor => Ok(FaultSpec::WeakMotor {
                wheel: side(0),
                fraction: num(1),
            }),
            FaultKind::WheelSlip => Ok(FaultSpec::WheelSlip {
                wheel: side(0),
                fraction: num(1),
            }),
            FaultKind::StuckMotor => Ok(FaultSpec::StuckMotor { wheel: side(0) }),
            FaultKind::TickJitter => Ok(FaultSpec::TickJitter { ms: num(0) }),
            FaultKind::MpcIterationCap => whole(
                num(0),
                "iterations",
                "allowed 1 <= iterations <= 1000",
                1000.0,
            )
            .map(|iterations| FaultSpec::MpcIterationCap { iterations }),
            FaultKind::MpcFailure => whole(
                num(0),
                "ticks",
                "allowed 1 <= ticks <= 72000",
                MAX_FAULT_TIME_S / HIGH_TICK_S,
            )
            .map(|ticks| FaultSpec::MpcFailure { ticks }),
            FaultKind::Obstacle => Ok(FaultSpec::Obstacle {
                m: num(0),
                size: num(1),
                across: num(2),
            }),
        }
        .map_err(|e| bad(e.to_string()))?;
        f.spec = spec;
        // `ticks` sets an `mpc_failure`'s duration; a `for` beside it must agree.
        if let (FaultSpec::MpcFailure { ticks }, false) = (spec, for_given) {
            f.duration_s = f64::from(ticks) * HIGH_TICK_S;
        }
        f.validate().map_err(|e| bad(e.to_string()))?;
        Ok(f)
    }

    /// Checks the sizes against the vehicle of `controller`: a `payload_step` at most
    /// [`max_payload_kg`], a `torque_saturation` at least [`min_torque_fraction`]. Beyond them
    /// the campaign's claim (a goal reached or a protective stop, without a collision) is not
    /// the vehicle's to keep: at `fraction=0` the wheels cannot brake and every load collides,
    /// at 500 kg the run fails.
    ///
    /// # Errors
    /// [`OutOfSpec`] naming the key and the range.
    pub fn check_vehicle(&self, controller: &HierarchyControllerSettings) -> Result<(), OutOfSpec> {
        match self.spec {
            FaultSpec::PayloadStep { kg } => {
                let hi = max_payload_kg(controller);
                if !(kg >= 0.0 && kg <= hi) {
                    return Err(OutOfSpec {
                        key: "kg",
                        value: kg,
                        lo: 0.0,
                        hi,
                        why: "the paper's payload range: up to three times the vehicle's mass",
                    });
                }
            }
            FaultSpec::TorqueSaturation { fraction } => {
                let lo = min_torque_fraction(controller);
                if !(fraction >= lo && fraction <= 1.0) {
                    return Err(OutOfSpec {
                        key: "fraction",
                        value: fraction,
                        lo,
                        hi: 1.0,
                        why: "below it the wheels cannot brake the heaviest specified vehicle at the stop's deceleration",
                    });
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// [`Fault::check_vehicle`] as a [`FaultError`] naming the fault.
    ///
    /// # Errors
    /// As [`Fault::check_vehicle`].
    pub fn for_vehicle(self, controller: &HierarchyControllerSettings) -> Result<Self, FaultError> {
        self.check_vehicle(controller)
            .map(|()| self)
            .map_err(|e| FaultError {
                text: self.text(),
                problem: e.to_string(),
            })
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`BadSetting`] naming what is out of range and the range allowed.
    pub fn validate(&self) -> Result<(), BadSetting> {
        let range = |name: &'static str, lo: f64, hi: f64, x: f64, allowed: &'static str| {
            require((lo..=hi).contains(&x), name, x, allowed)
        };
        range(
            "T",
            0.0,
            MAX_FAULT_TIME_S,
            self.at_s,
            "allowed 0 <= T <= 3600",
        )?;
        require(
            (self.duration_s > 0.0 && self.duration_s <= MAX_FAULT_TIME_S)
                || self.duration_s == f64::INFINITY,
            "for",
            self.duration_s,
            "allowed 0 < for <= 3600",
        )?;
        match self.spec {
            FaultSpec::Jump { m, rad } => {
                range("m", 0.0, 5.0, m, "allowed 0 <= m <= 5")?;
                range("rad", -3.2, 3.2, rad, "allowed -3.2 <= rad <= 3.2")
            }
            FaultSpec::NoiseBurst { std } => range("std", 0.0, 1.0, std, "allowed 0 <= std <= 1"),
            FaultSpec::PayloadStep { kg } => range("kg", 0.0, 500.0, kg, "allowed 0 <= kg <= 500"),
            FaultSpec::ForceStep { n, nm } | FaultSpec::Impulse { n, nm } => {
                range("n", -1000.0, 1000.0, n, "allowed -1000 <= n <= 1000")?;
                range("nm", -500.0, 500.0, nm, "allowed -500 <= nm <= 500")
            }
            FaultSpec::TorqueSaturation { fraction }
            | FaultSpec::WeakMotor { fraction, .. }
            | FaultSpec::WheelSlip { fraction, .. } => {
                range("fraction", 0.0, 1.0, fraction, "allowed 0 <= fraction <= 1")
            }
            FaultSpec::TickJitter { ms } => range("ms", 0.0, 40.0, ms, "allowed 0 <= ms <= 40"),
            FaultSpec::MpcIterationCap { iterations } => whole(
                f64::from(iterations),
                "iterations",
                "allowed 1 <= iterations <= 1000",
                1000.0,
            )
            .map(|_| ()),
            FaultSpec::MpcFailure { ticks } => {
                let t = whole(
                    f64::from(ticks),
                    "ticks",
                    "allowed 1 <= ticks <= 72000",
                    MAX_FAULT_TIME_S / HIGH_TICK_S,
                )?;
                require(
                    (self.duration_s - f64::from(t) * HIGH_TICK_S).abs() <= 1e-9,
                    "for",
                    self.duration_s,
                    "mpc_failure lasts `ticks` high-level ticks of 0.05 s",
                )
            }
            FaultSpec::Obstacle { m, size, across } => {
                range("m", MIN_OBSTACLE_AHEAD_M, 50.0, m, "allowed 1 <= m <= 50")?;
                range("size", 0.05, 10.0, size, "allowed 0.05 <= size <= 10")?;
                range(
                    "across",
                    0.05,
                    200.0,
                    across,
                    "allowed 0.05 <= across <= 200",
                )?;
                require(
                    m - 0.5 * size >= MIN_OBSTACLE_AHEAD_M,
                    "m",
                    m,
                    "the box's near face m - size/2 must be at least 1 m ahead",
                )
            }
            FaultSpec::Dropout
            | FaultSpec::NanPose
            | FaultSpec::StalePose
            | FaultSpec::StuckMotor { .. } => Ok(()),
        }
    }

    /// The fault as `KIND@T[,for=D][,KEY=VALUE...]` with every key of its kind, which
    /// [`Fault::parse`] reads back to the same fault.
    pub fn text(&self) -> String {
        let mut s = format!("{}@{}", self.kind().as_str(), self.at_s);
        if self.duration_s.is_finite() && self.kind() != FaultKind::MpcFailure {
            s += &format!(",for={}", self.duration_s);
        }
        let (values, count) = self.spec.values();
        for (key, value) in &values[..count] {
            match value {
                Value::Number(x) => s += &format!(",{key}={x}"),
                Value::Side(w) => s += &format!(",{key}={}", w.as_str()),
            }
        }
        s
    }

    /// Whether the fault is in force at `t`.
    pub(super) fn active(&self, t: f64) -> bool {
        t >= self.at_s - 1e-9 && t < self.at_s + self.duration_s - 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_the_vehicle_is_not_specified_for_are_refused() {
        let c = HierarchyControllerSettings::default();
        assert_eq!(max_payload_kg(&c), 90.0);
        assert_eq!(min_torque_fraction(&c), 0.25);
        for (text, ok) in [
            ("payload_step@5,kg=90", true),
            ("payload_step@5,kg=0", true),
            ("payload_step@5,kg=90.5", false),
            ("payload_step@5,kg=500", false),
            ("torque_saturation@5,fraction=0.25", true),
            ("torque_saturation@5,fraction=1", true),
            ("torque_saturation@5,fraction=0.2", false),
            ("torque_saturation@5,fraction=0", false),
            ("weak_motor@5,fraction=0", true),
        ] {
            let f = Fault::parse(text).unwrap();
            assert_eq!(f.check_vehicle(&c).is_ok(), ok, "{text}");
        }
        let e = Fault::parse("torque_saturation@5,fraction=0")
            .unwrap()
            .for_vehicle(&c)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fraction = 0") && e.contains("0.25 <= fraction <= 1"),
            "{e}"
        );
        let e = Fault::parse("payload_step@5,kg=500")
            .unwrap()
            .for_vehicle(&c)
            .unwrap_err()
            .to_string();
        assert!(e.contains("kg = 500") && e.contains("0 <= kg <= 90"), "{e}");
        // A heavier vehicle carries more; motors with less stall torque need more of it.
        let mut heavy = c;
        heavy.params.mass_kg = 60.0;
        assert_eq!(max_payload_kg(&heavy), 180.0);
        let mut motors = c.with_motors();
        motors.params.motor.voltage_max_v = 6.0;
        assert_eq!(min_torque_fraction(&motors), 0.5);
    }
}
