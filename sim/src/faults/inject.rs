//! Faults injected around the controller: what the controller measures, what the plant
//! carries and feels, what the wheels get, and the timing.

use super::spec::{Fault, FaultKind, FaultSpec, Wheel, SENSING_RANGE_M};
use crate::hierarchy::HierarchySettings;
use crate::noise::LocalisationNoise;
use crate::plant::Disturbance;
use agv_controllers::control::hierarchy::PoseMeasurement;
use agv_controllers::control::obstacles::ObstacleBox;
use agv_controllers::planning::velocity::Trajectory;
use agv_runtime::vehicle::{Payload, WheelInput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn wheel_mut(u: &mut WheelInput, wheel: Wheel) -> &mut f64 {
    match wheel {
        Wheel::Right => &mut u.right,
        Wheel::Left => &mut u.left,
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
            match f.spec {
                FaultSpec::MpcIterationCap { iterations } => {
                    let c = iterations as usize;
                    cap = Some(cap.map_or(c, |x| x.min(c)));
                }
                FaultSpec::MpcFailure { .. } => fail = true,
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
            let FaultSpec::Obstacle { m, size, across } = f.spec else {
                continue;
            };
            if self.placed[i].is_some() || !f.active(t) {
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
            let (along, across) = (0.5 * size, 0.5 * across);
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
                && (arc < m || box_at(j).distance(position[0], position[1]) < m - along)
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
            match f.spec {
                FaultSpec::Dropout => m.valid = false,
                FaultSpec::NanPose => {
                    m.x_m = f64::NAN;
                    m.y_m = f64::NAN;
                    m.theta_rad = f64::NAN;
                }
                FaultSpec::Jump { m: side, rad } => {
                    let (s, c) = m.theta_rad.sin_cos();
                    m.x_m -= side * s;
                    m.y_m += side * c;
                    m.theta_rad += rad;
                }
                FaultSpec::NoiseBurst { std } => {
                    let n = self.burst.measure(&[0.0; 3]);
                    m.x_m += std * n[0];
                    m.y_m += std * n[1];
                    m.theta_rad += std * n[2];
                }
                FaultSpec::StalePose => stale_now = true,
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
                f.kind(),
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
            match f.spec {
                FaultSpec::PayloadStep { kg } => out.payload.mass_kg = kg,
                FaultSpec::ForceStep { n, nm } | FaultSpec::Impulse { n, nm } => {
                    force += n;
                    torque += nm;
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
            match f.spec {
                FaultSpec::TorqueSaturation { fraction } => {
                    let l = fraction * limit;
                    u.right = u.right.clamp(-l, l);
                    u.left = u.left.clamp(-l, l);
                }
                FaultSpec::WeakMotor { wheel, fraction }
                | FaultSpec::WheelSlip { wheel, fraction } => *wheel_mut(&mut u, wheel) *= fraction,
                FaultSpec::StuckMotor { wheel } => *wheel_mut(&mut u, wheel) = 0.0,
                _ => {}
            }
        }
        u
    }

    /// Low-level steps (of the tick at `t`) run before the high-level step: the jitter.
    pub fn delay_steps(&mut self, t: f64, low_tick_s: f64, max_steps: usize) -> usize {
        let mut steps = 0;
        for f in &self.faults {
            if let (FaultSpec::TickJitter { ms }, true) = (f.spec, f.active(t)) {
                let late = self.jitter.random::<f64>() * ms * 1e-3;
                steps = steps.max(((late / low_tick_s).round() as usize).min(max_steps));
            }
        }
        steps
    }
}
