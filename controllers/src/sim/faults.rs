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

use super::hierarchy::{Hierarchy, HierarchySettings};
use super::noise::LocalisationNoise;
use super::SimError;
use crate::control::hierarchy::{PoseMeasurement, HIGH_TICK_S, LOW_TICKS, LOW_TICK_S};
use crate::control::supervisor::{StopReason, SupervisorState, Transition};
use crate::control::tracker::Tracker;
use crate::planning::route::PlannedRoute;
use agv_runtime::plant::Disturbance;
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
}

impl FaultKind {
    /// Every kind, in the campaign's order.
    pub const ALL: [FaultKind; 13] = [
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
    /// The size: metres (`jump`, `noise_burst`), kg, N, a fraction or ms by the kind.
    pub size: f64,
    /// A second size: radians (`jump`), N m (`force_step`, `impulse`).
    pub size2: f64,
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
        };
        Self {
            kind,
            at_s,
            duration_s,
            size,
            size2,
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
            _ => Ok(()),
        }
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
        }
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
}

/// Longest extra time a fault run may take beyond the reference's end and settle time (s).
pub const MAX_EXTRA_S: f64 = 60.0;

/// Runs the hierarchy on `plan.mpc_reference` with `faults` until the (re-timed) reference's
/// end plus the settle time, at most [`MAX_EXTRA_S`] more, and scores it.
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
    let limits = settings.controller.tracking.limits;
    let wheel_max = settings.controller.wheel_output_max();
    let t0 = tr.first().t;
    let cap = tr.last().t + settings.settle_s + MAX_EXTRA_S;
    let goal = plan.poses.last().copied();
    let (mut nan_count, mut violations) = (0, 0);
    let (mut e_max, mut max_v, mut max_decel) = (0.0f64, 0.0f64, 0.0f64);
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
    }
    let last = h.pose();
    path.push([last[0], last[1]]);
    let check = plan.footprint.check_polyline(&path);
    let sup = h.controller().supervisor();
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
        collisions: check.blocked_samples,
        nan_count,
        limit_violations: violations,
        e_max,
        min_clearance_m: check.min_clearance_m,
        max_v,
        max_decel,
        events,
        duration_s: k as f64 * HIGH_TICK_S,
    })
}
