//! Faults in the loop: what goes wrong during a hierarchy run (localisation, the load, the
//! wheels, the timing), injected by the simulator around the controller, and a run scored for
//! what the supervisor (`control::supervisor`) made of it.
//!
//! A fault is written `KIND@T[,KEY=VALUE...]` (`agv faults`, `--fault`): `T` the start (s,
//! on the reference's clock) and the keys of its kind, `for` its duration (s; infinite when
//! left out for a lasting fault).
//!
//! | kind | keys (defaults) | what |
//! |---|---|---|
//! | `dropout` | `for` (1) | no pose (marked invalid) |
//! | `jump` | `for` (1), `m` (0.5), `rad` (0.2) | the measured pose jumps sideways and turns |
//! | `noise_burst` | `for` (1), `std` (0.05) | extra localisation noise per axis (m; heading std/0.3 rad/m) |
//! | `nan_pose` | `for` (1) | NaN poses marked valid |
//! | `stale_pose` | `for` (0.3) | the same pose and stamp repeated |
//! | `payload_step` | `kg` (90) | the payload becomes `kg` |
//! | `force_step` | `n` (20), `nm` (0) | a lasting external force and torque |
//! | `impulse` | `for` (0.1), `n` (100), `nm` (0) | a short push |
//! | `torque_saturation` | `for` (inf), `fraction` (0.5) | both wheels limited to a fraction |
//! | `weak_motor` | `for` (inf), `wheel` (right), `fraction` (0.5) | one wheel's input scaled |
//! | `wheel_slip` | `for` (1), `wheel` (right), `fraction` (0.3) | one wheel transmits a fraction (traction) |
//! | `stuck_motor` | `for` (inf), `wheel` (right) | one wheel's input zero |
//! | `tick_jitter` | `for` (inf), `ms` (40) | the high-level step up to `ms` late (seeded) |
//! | `mpc_iteration_cap` | `for` (inf), `iterations` (1) | the MPC's QP capped at `iterations` per solve |
//! | `mpc_failure` | `ticks` (2) | the MPC's solve discarded as failed for `ticks` high-level ticks |
//! | `obstacle` | `m` (2), `size` (0.4), `across` (`size`) | a box on the planned path `m` ahead of the vehicle (its centre, along the reference; its near face at least [`MIN_OBSTACLE_AHEAD_M`]), `size` deep and `across` wide; sensed within [`SENSING_RANGE_M`] |

use super::hierarchy::{Hierarchy, HierarchySettings};
use super::noise::LocalisationNoise;
use super::SimError;
use crate::plant::Disturbance;
use agv_controllers::control::hierarchy::{PoseMeasurement, HIGH_TICK_S, LOW_TICKS, LOW_TICK_S};
use agv_controllers::control::obstacles::ObstacleBox;
use agv_controllers::control::supervisor::{StopReason, SupervisorState, Transition};
use agv_controllers::control::tracker::Tracker;
use agv_controllers::geometry::Pose;
use agv_controllers::planning::route::{plan_around, PlannedRoute};
use agv_controllers::planning::velocity::Trajectory;
use agv_runtime::vehicle::{Payload, WheelInput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn wheel_mut(u: &mut WheelInput, wheel: usize) -> &mut f64 {
    if wheel == 0 {
        &mut u.right
    } else {
        &mut u.left
    }
}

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

    /// The keys this kind takes (besides `for`).
    fn keys(self) -> &'static [&'static str] {
        match self {
            FaultKind::Jump => &["m", "rad"],
            FaultKind::NoiseBurst => &["std"],
            FaultKind::PayloadStep => &["kg"],
            FaultKind::ForceStep | FaultKind::Impulse => &["n", "nm"],
            FaultKind::TorqueSaturation => &["fraction"],
            FaultKind::WeakMotor | FaultKind::WheelSlip => &["wheel", "fraction"],
            FaultKind::StuckMotor => &["wheel"],
            FaultKind::TickJitter => &["ms"],
            FaultKind::MpcIterationCap => &["iterations"],
            FaultKind::MpcFailure => &["ticks"],
            FaultKind::Obstacle => &["m", "size", "across"],
            _ => &[],
        }
    }
}

/// One fault: its kind, when and for how long, and its size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What.
    pub kind: FaultKind,
    /// Start (s, the reference's clock).
    pub at_s: f64,
    /// Duration (s; infinite: to the end).
    pub duration_s: f64,
    /// The size: metres (`jump`, `noise_burst`, `obstacle`'s distance ahead), kg, N, a
    /// fraction, ms, iterations or ticks by the kind.
    pub size: f64,
    /// A second size: radians (`jump`), N m (`force_step`, `impulse`), metres (`obstacle`'s
    /// depth along the path).
    pub size2: f64,
    /// A third size: metres (`obstacle`'s width across the path).
    pub size3: f64,
    /// The wheel (0 right, 1 left) of `weak_motor`, `wheel_slip`, `stuck_motor`.
    pub wheel: usize,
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

/// Longest fault start and duration accepted (s): a run is a few minutes.
pub const MAX_FAULT_TIME_S: f64 = 3600.0;

impl Fault {
    /// The kind's default fault at `at_s`.
    pub fn new(kind: FaultKind, at_s: f64) -> Self {
        let (duration_s, size, size2) = match kind {
            FaultKind::Dropout | FaultKind::NanPose => (1.0, 0.0, 0.0),
            FaultKind::Jump => (1.0, 0.5, 0.2),
            FaultKind::NoiseBurst => (1.0, 0.05, 0.0),
            FaultKind::StalePose => (0.3, 0.0, 0.0),
            FaultKind::PayloadStep => (f64::INFINITY, 90.0, 0.0),
            FaultKind::ForceStep => (f64::INFINITY, 20.0, 0.0),
            FaultKind::Impulse => (0.1, 100.0, 0.0),
            FaultKind::TorqueSaturation | FaultKind::WeakMotor => (f64::INFINITY, 0.5, 0.0),
            FaultKind::WheelSlip => (1.0, 0.3, 0.0),
            FaultKind::StuckMotor => (f64::INFINITY, 0.0, 0.0),
            FaultKind::TickJitter => (f64::INFINITY, 40.0, 0.0),
            FaultKind::MpcIterationCap => (f64::INFINITY, 1.0, 0.0),
            FaultKind::MpcFailure => (2.0 * HIGH_TICK_S, 2.0, 0.0),
            FaultKind::Obstacle => (f64::INFINITY, 2.0, 0.4),
        };
        Self {
            kind,
            at_s,
            duration_s,
            size,
            size2,
            size3: size2,
            wheel: 0,
        }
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
        let mut across = false;
        for kv in parts {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| bad(format!("{kv:?}: expected KEY=VALUE")))?;
            let k = k.trim();
            match k {
                "for" => f.duration_s = number(k, v)?,
                "wheel" if kind.keys().contains(&"wheel") => {
                    f.wheel = match v.trim() {
                        "right" => 0,
                        "left" => 1,
                        _ => return Err(bad(format!("wheel = {v:?}: right or left"))),
                    }
                }
                "rad" | "nm" if kind.keys().contains(&k) => f.size2 = number(k, v)?,
                "size" if kind == FaultKind::Obstacle => {
                    f.size2 = number(k, v)?;
                    if !across {
                        f.size3 = f.size2;
                    }
                }
                "across" if kind == FaultKind::Obstacle => {
                    f.size3 = number(k, v)?;
                    across = true;
                }
                "ticks" if kind == FaultKind::MpcFailure => {
                    f.size = number(k, v)?;
                    f.duration_s = f.size * HIGH_TICK_S;
                }
                _ if kind.keys().contains(&k) => f.size = number(k, v)?,
                _ => {
                    let mut keys = vec!["for"];
                    keys.extend_from_slice(kind.keys());
                    return Err(bad(format!(
                        "unknown key `{k}` for {}; known: {}",
                        kind.as_str(),
                        keys.join(", ")
                    )));
                }
            }
        }
        f.validate().map_err(bad)?;
        Ok(f)
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// What is out of range and the range allowed.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=MAX_FAULT_TIME_S).contains(&self.at_s) {
            return Err(format!(
                "T = {}: allowed 0 <= T <= {MAX_FAULT_TIME_S}",
                self.at_s
            ));
        }
        if self.kind == FaultKind::MpcFailure
            && !(1.0..=MAX_FAULT_TIME_S / HIGH_TICK_S).contains(&self.size)
        {
            return Err(format!(
                "ticks = {}: allowed 1 <= ticks <= {}",
                self.size,
                MAX_FAULT_TIME_S / HIGH_TICK_S
            ));
        }
        if !(self.duration_s > 0.0 && self.duration_s <= MAX_FAULT_TIME_S)
            && self.duration_s != f64::INFINITY
        {
            return Err(format!(
                "for = {}: allowed 0 < for <= {MAX_FAULT_TIME_S}",
                self.duration_s
            ));
        }
        let range = |name: &str, lo: f64, hi: f64, x: f64| {
            if (lo..=hi).contains(&x) {
                Ok(())
            } else {
                Err(format!("{name} = {x}: allowed {lo} <= {name} <= {hi}"))
            }
        };
        match self.kind {
            FaultKind::Jump => {
                range("m", 0.0, 5.0, self.size)?;
                range("rad", -3.2, 3.2, self.size2)
            }
            FaultKind::NoiseBurst => range("std", 0.0, 1.0, self.size),
            FaultKind::PayloadStep => range("kg", 0.0, 500.0, self.size),
            FaultKind::ForceStep | FaultKind::Impulse => {
                range("n", -1000.0, 1000.0, self.size)?;
                range("nm", -500.0, 500.0, self.size2)
            }
            FaultKind::TorqueSaturation | FaultKind::WeakMotor | FaultKind::WheelSlip => {
                range("fraction", 0.0, 1.0, self.size)
            }
            FaultKind::TickJitter => range("ms", 0.0, 40.0, self.size),
            FaultKind::MpcIterationCap => {
                range("iterations", 1.0, 1000.0, self.size)?;
                if self.size.fract() == 0.0 {
                    Ok(())
                } else {
                    Err(format!("iterations = {}: a whole number", self.size))
                }
            }
            FaultKind::MpcFailure => {
                range("ticks", 1.0, 72000.0, self.size)?;
                if self.size.fract() != 0.0 {
                    return Err(format!("ticks = {}: a whole number", self.size));
                }
                if (self.duration_s - self.size * HIGH_TICK_S).abs() > 1e-9 {
                    return Err(format!(
                        "for = {}: mpc_failure lasts `ticks` high-level ticks ({} s)",
                        self.duration_s,
                        self.size * HIGH_TICK_S
                    ));
                }
                Ok(())
            }
            FaultKind::Obstacle => {
                range("m", MIN_OBSTACLE_AHEAD_M, 50.0, self.size)?;
                range("size", 0.05, 10.0, self.size2)?;
                range("across", 0.05, 200.0, self.size3)?;
                if self.size - 0.5 * self.size2 < MIN_OBSTACLE_AHEAD_M {
                    return Err(format!(
                        "m = {}, size = {}: the box's near face m - size/2 must be at least {MIN_OBSTACLE_AHEAD_M} m ahead",
                        self.size, self.size2
                    ));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// The fault as `KIND@T[,for=D][,KEY=VALUE...]` with every key of its kind, which
    /// [`Fault::parse`] reads back to the same fault.
    pub fn text(&self) -> String {
        let mut s = format!("{}@{}", self.kind.as_str(), self.at_s);
        if self.duration_s.is_finite() && self.kind != FaultKind::MpcFailure {
            s += &format!(",for={}", self.duration_s);
        }
        for key in self.kind.keys() {
            let value = match *key {
                "wheel" => (if self.wheel == 0 { "right" } else { "left" }).to_string(),
                "rad" | "nm" => self.size2.to_string(),
                "size" if self.kind == FaultKind::Obstacle => self.size2.to_string(),
                "across" => self.size3.to_string(),
                _ => self.size.to_string(),
            };
            s += &format!(",{key}={value}");
        }
        s
    }

    fn active(&self, t: f64) -> bool {
        t >= self.at_s - 1e-9 && t < self.at_s + self.duration_s - 1e-9
    }
}

/// The faults of a run and their state (what has been applied, the pose kept for
/// `stale_pose`, the noise of `noise_burst`, the jitter's draws).
#[derive(Clone, Debug)]
pub struct FaultInjector {
    faults: Vec<Fault>,
    /// The plant faults (payload, force) in force: a change is applied once.
    plant_applied: Vec<bool>,
    base: Payload,
    base_disturbance: Disturbance,
    stale: Option<PoseMeasurement>,
    burst: LocalisationNoise,
    jitter: ChaCha8Rng,
    /// Per fault: the `obstacle` placed (once it has started) and whether it was sensed.
    placed: Vec<Option<ObstacleBox>>,
    sensed: Vec<bool>,
}

/// What the plant should carry and feel now, when it changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantChange {
    /// The payload.
    pub payload: Payload,
    /// The external force and torque.
    pub disturbance: Disturbance,
}

impl FaultInjector {
    /// The faults of a run with `settings` (their noise seeded from its seed).
    pub fn new(faults: &[Fault], settings: &HierarchySettings) -> Self {
        let plant = settings.plant_settings();
        Self {
            faults: faults.to_vec(),
            plant_applied: vec![false; faults.len()],
            base: plant.payload,
            base_disturbance: plant.disturbance,
            stale: None,
            burst: LocalisationNoise::new(1.0, 0.3, settings.seed.wrapping_add(7)),
            jitter: ChaCha8Rng::seed_from_u64(settings.seed.wrapping_add(11)),
            placed: vec![None; faults.len()],
            sensed: vec![false; faults.len()],
        }
    }

    /// The MPC faults at `t`: the iteration cap in force (`None`: the controller's own) and
    /// whether this tick's solve is to be discarded.
    ///
    /// # Allocation
    /// None.
    pub fn mpc(&self, t: f64) -> (Option<usize>, bool) {
        let (mut cap, mut fail) = (None::<usize>, false);
        for f in &self.faults {
            if !f.active(t) {
                continue;
            }
            match f.kind {
                FaultKind::MpcIterationCap => {
                    let c = f.size as usize;
                    cap = Some(cap.map_or(c, |x| x.min(c)));
                }
                FaultKind::MpcFailure => fail = true,
                _ => {}
            }
        }
        (cap, fail)
    }

    /// Places the `obstacle` faults that start at `t` on `reference` (the controller's, its
    /// clock `t - offset_s`): the box centred at the first sample at least `m` ahead along it
    /// of the sample nearest `position` whose near face is at least `m - size/2` from
    /// `position` (or at its last sample, when less is left), axis-aligned, `size` along and
    /// `across` across the axis nearer the path's direction there.
    ///
    /// # Allocation
    /// None.
    pub fn place_obstacles(
        &mut self,
        t: f64,
        reference: &Trajectory,
        offset_s: f64,
        position: [f64; 2],
    ) {
        for (i, f) in self.faults.iter().enumerate() {
            if f.kind != FaultKind::Obstacle || self.placed[i].is_some() || !f.active(t) {
                continue;
            }
            let s = reference.samples();
            let k = reference.index_at(t - offset_s).min(s.len() - 1);
            // From the sample nearest the vehicle around the clock's (it may lag).
            let near = (k.saturating_sub(200)..(k + 200).min(s.len()))
                .min_by(|&a, &b| {
                    let d = |j: usize| (s[j].x - position[0]).hypot(s[j].y - position[1]);
                    d(a).total_cmp(&d(b))
                })
                .unwrap_or(k);
            let (along, across) = (0.5 * f.size2, 0.5 * f.size3);
            let box_at = |j: usize| {
                let (c, th) = ([s[j].x, s[j].y], s[j].theta);
                if th.cos().abs() >= th.sin().abs() {
                    ObstacleBox::around(c[0], c[1], along, across)
                } else {
                    ObstacleBox::around(c[0], c[1], across, along)
                }
            };
            // `m` along the path, and its near face as far from the vehicle as on a straight
            // path (a path that turns back, at a goal, would bring it beside the vehicle).
            let (mut arc, mut j) = (0.0, near);
            while j + 1 < s.len()
                && (arc < f.size || box_at(j).distance(position[0], position[1]) < f.size - along)
            {
                arc += (s[j + 1].x - s[j].x).hypot(s[j + 1].y - s[j].y);
                j += 1;
            }
            self.placed[i] = Some(box_at(j));
        }
    }

    /// The obstacles placed so far (the true world).
    pub fn obstacles(&self) -> impl Iterator<Item = ObstacleBox> + '_ {
        self.placed.iter().flatten().copied()
    }

    /// The placed obstacles within [`SENSING_RANGE_M`] of `position` not sensed before, each
    /// once.
    ///
    /// # Allocation
    /// None.
    pub fn newly_sensed(&mut self, position: [f64; 2]) -> Option<ObstacleBox> {
        for i in 0..self.placed.len() {
            if let Some(b) = self.placed[i] {
                if !self.sensed[i] && b.distance(position[0], position[1]) <= SENSING_RANGE_M {
                    self.sensed[i] = true;
                    return Some(b);
                }
            }
        }
        None
    }

    /// No faults.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The faults.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// The measurement the controller gets at `t` instead of `m`.
    pub fn pose(&mut self, t: f64, mut m: PoseMeasurement) -> PoseMeasurement {
        let mut stale_now = false;
        for f in &self.faults {
            if !f.active(t) {
                continue;
            }
            match f.kind {
                FaultKind::Dropout => m.valid = false,
                FaultKind::NanPose => {
                    m.x_m = f64::NAN;
                    m.y_m = f64::NAN;
                    m.theta_rad = f64::NAN;
                }
                FaultKind::Jump => {
                    let (s, c) = m.theta_rad.sin_cos();
                    m.x_m -= f.size * s;
                    m.y_m += f.size * c;
                    m.theta_rad += f.size2;
                }
                FaultKind::NoiseBurst => {
                    let n = self.burst.measure(&[0.0; 3]);
                    m.x_m += f.size * n[0];
                    m.y_m += f.size * n[1];
                    m.theta_rad += f.size * n[2];
                }
                FaultKind::StalePose => stale_now = true,
                _ => {}
            }
        }
        if stale_now {
            if let Some(s) = self.stale {
                return PoseMeasurement { time_s: t, ..s };
            }
        }
        self.stale = Some(m);
        m
    }

    /// The payload and disturbance when a plant fault starts or ends at `t`.
    pub fn plant(&mut self, t: f64) -> Option<PlantChange> {
        let mut change = false;
        for (i, f) in self.faults.iter().enumerate() {
            let on = f.active(t);
            if matches!(
                f.kind,
                FaultKind::PayloadStep | FaultKind::ForceStep | FaultKind::Impulse
            ) && on != self.plant_applied[i]
            {
                self.plant_applied[i] = on;
                change = true;
            }
        }
        if !change {
            return None;
        }
        let mut out = PlantChange {
            payload: self.base,
            disturbance: self.base_disturbance,
        };
        let (mut force, mut torque) = match self.base_disturbance {
            Disturbance::Constant { force_n, torque_nm } => (force_n, torque_nm),
            _ => (0.0, 0.0),
        };
        for (i, f) in self.faults.iter().enumerate() {
            if !self.plant_applied[i] {
                continue;
            }
            match f.kind {
                FaultKind::PayloadStep => out.payload.mass_kg = f.size,
                FaultKind::ForceStep | FaultKind::Impulse => {
                    force += f.size;
                    torque += f.size2;
                    out.disturbance = Disturbance::Constant {
                        force_n: force,
                        torque_nm: torque,
                    };
                }
                _ => {}
            }
        }
        Some(out)
    }

    /// The wheel input the plant gets at `t` instead of `u` (`limit`: the wheels' limit).
    pub fn wheels(&self, t: f64, mut u: WheelInput, limit: f64) -> WheelInput {
        for f in &self.faults {
            if !f.active(t) {
                continue;
            }
            match f.kind {
                FaultKind::TorqueSaturation => {
                    let l = f.size * limit;
                    u.right = u.right.clamp(-l, l);
                    u.left = u.left.clamp(-l, l);
                }
                FaultKind::WeakMotor | FaultKind::WheelSlip => {
                    *wheel_mut(&mut u, f.wheel) *= f.size
                }
                FaultKind::StuckMotor => *wheel_mut(&mut u, f.wheel) = 0.0,
                _ => {}
            }
        }
        u
    }

    /// Low-level steps (of the tick at `t`) run before the high-level step: the jitter.
    pub fn delay_steps(&mut self, t: f64, low_tick_s: f64, max_steps: usize) -> usize {
        let mut steps = 0;
        for f in &self.faults {
            if f.kind == FaultKind::TickJitter && f.active(t) {
                let late = self.jitter.random::<f64>() * f.size * 1e-3;
                steps = steps.max(((late / low_tick_s).round() as usize).min(max_steps));
            }
        }
        steps
    }
}

/// How a fault run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The vehicle reached its last goal (within the goal tolerance) and is tracking.
    GoalReached,
    /// The supervisor stopped the vehicle and it stayed stopped.
    ProtectiveStop,
    /// Neither: the run ended elsewhere, not stopped.
    Failed,
}

impl Outcome {
    /// The name in the campaign's output.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::GoalReached => "goal_reached",
            Outcome::ProtectiveStop => "protective_stop",
            Outcome::Failed => "failed",
        }
    }
}

/// The score of a run with faults ([`run_with_faults`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FaultRunReport {
    /// How it ended.
    pub outcome: Outcome,
    /// The reason of the supervisor's last stop or degradation (`none` if it never left
    /// tracking).
    pub stop_reason: StopReason,
    /// Samples of the driven path in blocked cells of the footprint grid.
    pub collisions: usize,
    /// Non-finite commands or wheel inputs.
    pub nan_count: usize,
    /// Commands outside the kinematic limits (tolerance 1e-9) or wheel inputs beyond the
    /// vehicle's limit.
    pub limit_violations: usize,
    /// Largest distance of the true position from the (re-timed) reference while tracking or
    /// degraded: before the first stop and from 2 s after the last return to tracking (m).
    pub e_max: f64,
    /// Smallest clearance of the driven path to the footprint grid's blocking cells (m).
    pub min_clearance_m: f64,
    /// Largest true |v| (m/s).
    pub max_v: f64,
    /// Largest deceleration of the true vehicle while the supervisor was stopping it (m/s^2,
    /// over 0.1 s).
    pub max_decel: f64,
    /// Every transition of the supervisor.
    pub events: Vec<Transition>,
    /// Run length (s).
    pub duration_s: f64,
    /// Routes planned again around sensed obstacles (tries, successful or not).
    pub replans: usize,
    /// Longest wall time of one of those plans (ms; 0 without one).
    pub replan_ms: f64,
    /// Smallest clearance of the footprint from the obstacles while stopping and stopped for
    /// one, before a route round it (m; `None` without a stop for an obstacle).
    pub stop_clearance_m: Option<f64>,
}

/// Margin by which a route planned around a sensed obstacle keeps off it beyond the collision
/// monitor's footprint and margin (m): the new route must not stop the vehicle again.
pub const REPLAN_MARGIN_M: f64 = 0.05;

/// Longest extra time a fault run may take beyond the reference's end and settle time (s).
pub const MAX_EXTRA_S: f64 = 60.0;

/// Runs the hierarchy on `plan.mpc_reference` with `faults` until the (re-timed) reference's
/// end plus the settle time, at most [`MAX_EXTRA_S`] more, and scores it. When the controller
/// has stopped for a sensed obstacle ([`HierarchyController::needs_route`]), the route to the
/// goals not yet reached (a goal counts as reached once passed within 0.1 m) is planned again
/// around the obstacles sensed, between two ticks, once per set of obstacles ([`plan_around`];
/// the boxes grown by the collision monitor's footprint and margin plus [`REPLAN_MARGIN_M`]
/// less the planner's inflation, but to no nearer than 0.15 m, three cells, outside the
/// inflation around the vehicle), and handed to the controller
/// ([`HierarchyController::set_reference_from`]); where there is no way round the vehicle
/// stays stopped.
///
/// [`HierarchyController::needs_route`]:
///     agv_controllers::control::hierarchy::HierarchyController::needs_route
/// [`HierarchyController::set_reference_from`]:
///     agv_controllers::control::hierarchy::HierarchyController::set_reference_from
///
/// # Errors
/// [`SimError`] for bad settings or faults.
pub fn run_with_faults(
    plan: &PlannedRoute,
    settings: &HierarchySettings,
    faults: &[Fault],
) -> Result<FaultRunReport, SimError> {
    let tr = &super::hierarchy::hierarchy_reference(plan, settings)?;
    let mut h = Hierarchy::with_faults(tr, settings, faults)?;
    let cs = &settings.controller;
    let limits = cs.tracking.limits;
    let wheel_max = cs.wheel_output_max();
    let radius = cs.collision.footprint_radius_m;
    // Boxes are marked on the map grown so that the planner's inflation keeps the route as far
    // from them as the collision monitor asks.
    let grow =
        (radius + cs.collision.margin_m + REPLAN_MARGIN_M - plan.settings.inflation_m).max(0.0);
    let t0 = tr.first().t;
    let mut cap = tr.last().t + settings.settle_s + MAX_EXTRA_S;
    let mut next_goal = 1;
    let (mut nan_count, mut violations, mut box_collisions) = (0, 0, 0);
    let (mut e_max, mut max_v, mut max_decel) = (0.0f64, 0.0f64, 0.0f64);
    let mut box_clearance = f64::INFINITY;
    let mut stop_clearance: Option<f64> = None;
    let (mut replans, mut replan_ms, mut tried_with) = (0, 0.0f64, 0usize);
    let mut events = Vec::new();
    let mut path: Vec<[f64; 2]> = Vec::new();
    let mut speeds: Vec<f64> = Vec::new();
    let mut score_from = t0;
    let lag = (0.1 / LOW_TICK_S).round() as usize;
    let mut k = 0usize;
    loop {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let c = h.controller();
        let end = c.mpc().trajectory().last().t + c.time_offset_s() + settings.settle_s;
        if t >= end || t >= cap {
            break;
        }
        let out = h.tick(t);
        let sup = h.controller().supervisor();
        for &tr in sup.transitions() {
            if tr.to == SupervisorState::Tracking && tr.from == SupervisorState::Stopped {
                score_from = tr.t + 2.0;
            }
            events.push(tr);
        }
        let c = [out.command.v_mps, out.command.omega_radps];
        if !c.iter().all(|x| x.is_finite()) {
            nan_count += 1;
        } else if !limits.contains(c[0], c[1], 1e-9) {
            violations += 1;
        }
        let stopping = sup.state() == SupervisorState::Stopping;
        let for_obstacle = sup.reason() == StopReason::Obstacle
            && matches!(
                sup.state(),
                SupervisorState::Stopping | SupervisorState::Stopped
            );
        let offset = h.controller().time_offset_s();
        for j in 0..LOW_TICKS {
            let tj = t + j as f64 * LOW_TICK_S;
            let u = out.torques[j];
            if !u.iter().all(|x| x.is_finite()) {
                nan_count += 1;
            } else if u.iter().any(|x| x.abs() > wheel_max * (1.0 + 1e-9)) {
                violations += 1;
            }
            let p = out.poses[j];
            path.push([p[0], p[1]]);
            let clear = h
                .faults()
                .obstacles()
                .map(|b| b.distance(p[0], p[1]) - radius)
                .fold(f64::INFINITY, f64::min);
            box_clearance = box_clearance.min(clear);
            box_collisions += usize::from(clear < 0.0);
            if for_obstacle && (stopping || h.controller().needs_route()) {
                stop_clearance = Some(stop_clearance.map_or(clear, |s: f64| s.min(clear)));
            }
            if let Some(g) = plan.poses.get(next_goal) {
                if (g.x - p[0]).hypot(g.y - p[1]) <= 0.1 {
                    next_goal += 1;
                }
            }
            let v = out.velocities[j][0].abs();
            max_v = max_v.max(v);
            speeds.push(v);
            if stopping && speeds.len() > lag {
                let before = speeds[speeds.len() - 1 - lag];
                max_decel = max_decel.max((before - v) / (lag as f64 * LOW_TICK_S));
            }
            let tracking = matches!(
                sup.state(),
                SupervisorState::Tracking | SupervisorState::Degraded
            );
            if tj >= score_from && tracking {
                let r = h.controller().mpc().trajectory().sample_at(tj - offset);
                e_max = e_max.max((r.x - p[0]).hypot(r.y - p[1]));
            }
        }
        k += 1;
        // Stopped in front of an obstacle: the route planned again around what was sensed,
        // between ticks (once per set of obstacles), due from the next tick.
        let c = h.controller();
        let sensed = c.collision_monitor().obstacles().len();
        if c.needs_route() && sensed != tried_with && next_goal < plan.poses.len() {
            tried_with = sensed;
            replans += 1;
            let m = out.measured_pose;
            // Each box grown by `grow`, but never over the vehicle where it stopped (its start
            // would then lie within the planner's inflation of the box).
            let boxes: Vec<[f64; 4]> = c
                .collision_monitor()
                .obstacles()
                .iter()
                .map(|b| {
                    let room = b.distance(m[0], m[1]) - plan.settings.inflation_m - 0.15;
                    let g = grow.min(room.max(0.0));
                    [b.x_min_m - g, b.y_min_m - g, b.x_max_m + g, b.y_max_m + g]
                })
                .collect();
            let clock = std::time::Instant::now();
            let route = plan_around(
                plan,
                &boxes,
                0.0,
                Pose::new(m[0], m[1], m[2]),
                &plan.poses[next_goal..],
            );
            let new = route.ok().and_then(|r| {
                r.mpc_reference_for(&cs.cruise_limits(), &cs.replan_velocity)
                    .ok()
            });
            replan_ms = replan_ms.max(clock.elapsed().as_secs_f64() * 1e3);
            if let Some(new) = new {
                let now = t0 + k as f64 * HIGH_TICK_S;
                h.controller_mut().set_reference_from(&new, now);
                cap = cap.max(now + new.duration() + settings.settle_s + MAX_EXTRA_S);
            }
        }
    }
    let last = h.pose();
    path.push([last[0], last[1]]);
    let check = plan.footprint.check_polyline(&path);
    let sup = h.controller().supervisor();
    let goal = plan.poses.last().copied();
    let reached =
        goal.is_some_and(|g| (g.x - last[0]).hypot(g.y - last[1]) <= settings.goal_tolerance_m);
    let outcome = match sup.state() {
        SupervisorState::Stopped | SupervisorState::Stopping => Outcome::ProtectiveStop,
        _ if reached => Outcome::GoalReached,
        _ => Outcome::Failed,
    };
    Ok(FaultRunReport {
        outcome,
        stop_reason: sup.reason(),
        collisions: check.blocked_samples + box_collisions,
        nan_count,
        limit_violations: violations,
        e_max,
        min_clearance_m: check.min_clearance_m.min(box_clearance),
        max_v,
        max_decel,
        events,
        duration_s: k as f64 * HIGH_TICK_S,
        replans,
        replan_ms,
        stop_clearance_m: stop_clearance,
    })
}
