//! The differential-drive vehicle of `eq1` with payload, external force and torque, wheel
//! limits (`equ:constraint`, `equ:constraint3`), optional DC motors and measurement noise.

use super::integrate::rk4_step;
use super::noise::GaussianNoise;
use agv_runtime::setting::{finite, non_negative, positive, BadSetting};
use agv_runtime::vehicle::{Actuation, Payload, VehicleParams, WheelInput};

/// External force `f_e` and torque `tau_e` of `eq1` (positive values decelerate).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Disturbance {
    /// None.
    #[default]
    None,
    /// Constant `f_e`, `tau_e`.
    Constant {
        /// `f_e` (N).
        force_n: f64,
        /// `tau_e` (N m).
        torque_nm: f64,
    },
    /// Viscous friction `f_e = c_v v`, `tau_e = c_w omega`.
    Viscous {
        /// `c_v` (N s/m), >= 0.
        force_n_per_mps: f64,
        /// `c_w` (N m s/rad), >= 0.
        torque_nm_per_radps: f64,
    },
    /// Zero before `at_s`, constant after.
    Step {
        /// Time of the step (s).
        at_s: f64,
        /// `f_e` after the step (N).
        force_n: f64,
        /// `tau_e` after the step (N m).
        torque_nm: f64,
    },
}

impl Disturbance {
    /// `(f_e, tau_e)` at time `t_s` and velocities `(v, omega)`.
    #[inline]
    pub fn at(&self, t_s: f64, v: f64, omega: f64) -> (f64, f64) {
        match *self {
            Disturbance::None => (0.0, 0.0),
            Disturbance::Constant { force_n, torque_nm } => (force_n, torque_nm),
            Disturbance::Viscous {
                force_n_per_mps,
                torque_nm_per_radps,
            } => (force_n_per_mps * v, torque_nm_per_radps * omega),
            Disturbance::Step {
                at_s,
                force_n,
                torque_nm,
            } => {
                if t_s >= at_s {
                    (force_n, torque_nm)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }

    /// Check the fields (finite; viscous coefficients >= 0).
    ///
    /// # Errors
    /// [`BadSetting`] naming the field, prefixed `disturbance.`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        match *self {
            Disturbance::None => Ok(()),
            Disturbance::Constant { force_n, torque_nm } => {
                finite("disturbance.force_n", force_n)?;
                finite("disturbance.torque_nm", torque_nm)
            }
            Disturbance::Viscous {
                force_n_per_mps,
                torque_nm_per_radps,
            } => {
                non_negative("disturbance.force_n_per_mps", force_n_per_mps)?;
                non_negative("disturbance.torque_nm_per_radps", torque_nm_per_radps)
            }
            Disturbance::Step {
                at_s,
                force_n,
                torque_nm,
            } => {
                finite("disturbance.at_s", at_s)?;
                finite("disturbance.force_n", force_n)?;
                finite("disturbance.torque_nm", torque_nm)
            }
        }
    }
}

/// Measurement noise on `v` and `omega` (Gaussian, seeded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSettings {
    /// Standard deviation on `v` (m/s), >= 0. Default 0.
    pub v_std_mps: f64,
    /// Standard deviation on `omega` (rad/s), >= 0. Default 0.
    pub omega_std_radps: f64,
    /// Seed of the ChaCha8 generator. Default 0.
    pub seed: u64,
}

impl NoiseSettings {
    /// Check the fields (standard deviations finite and >= 0).
    ///
    /// # Errors
    /// [`BadSetting`] naming `noise.v_std_mps` or `noise.omega_std_radps`.
    pub fn validate(&self) -> Result<(), BadSetting> {
        non_negative("noise.v_std_mps", self.v_std_mps)?;
        non_negative("noise.omega_std_radps", self.omega_std_radps)
    }
}

impl Default for NoiseSettings {
    fn default() -> Self {
        Self {
            v_std_mps: 0.0,
            omega_std_radps: 0.0,
            seed: 0,
        }
    }
}

/// Everything [`Plant::new`] needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantSettings {
    /// Vehicle parameters.
    pub params: VehicleParams,
    /// Payload. Default none.
    pub payload: Payload,
    /// External force and torque. Default none.
    pub disturbance: Disturbance,
    /// Input kind. Default [`Actuation::Torque`].
    pub actuation: Actuation,
    /// RK4 step (s), > 0. Default 0.001 (1 kHz).
    pub dt_s: f64,
    /// Measurement noise. Default none.
    pub noise: NoiseSettings,
}

impl Default for PlantSettings {
    fn default() -> Self {
        Self {
            params: VehicleParams::default(),
            payload: Payload::default(),
            disturbance: Disturbance::None,
            actuation: Actuation::Torque,
            dt_s: 0.001,
            noise: NoiseSettings::default(),
        }
    }
}

impl PlantSettings {
    /// Check every field.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.params.validate()?;
        self.payload.validate()?;
        self.disturbance.validate()?;
        positive("dt_s", self.dt_s)?;
        self.noise.validate()
    }
}

/// State of the plant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VehicleState {
    /// Position x (m).
    pub x_m: f64,
    /// Position y (m).
    pub y_m: f64,
    /// Heading theta (rad).
    pub theta_rad: f64,
    /// Linear velocity v (m/s).
    pub v_mps: f64,
    /// Angular velocity omega (rad/s).
    pub omega_radps: f64,
    /// Right motor current (A); stays 0 under [`Actuation::Torque`].
    pub current_right_a: f64,
    /// Left motor current (A).
    pub current_left_a: f64,
}

impl VehicleState {
    fn to_array(self) -> [f64; 7] {
        [
            self.x_m,
            self.y_m,
            self.theta_rad,
            self.v_mps,
            self.omega_radps,
            self.current_right_a,
            self.current_left_a,
        ]
    }

    fn from_array(s: [f64; 7]) -> Self {
        Self {
            x_m: s[0],
            y_m: s[1],
            theta_rad: s[2],
            v_mps: s[3],
            omega_radps: s[4],
            current_right_a: s[5],
            current_left_a: s[6],
        }
    }
}

/// A noisy velocity measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Measured v (m/s).
    pub v_mps: f64,
    /// Measured omega (rad/s).
    pub omega_radps: f64,
}

/// The simulated vehicle: `eq1` integrated by RK4.
///
/// Wheel torques are clamped to `wheel_torque_max_nm`; after each RK4 step the wheel speeds
/// are projected onto `|v_L|, |v_R| <= wheel_speed_max_mps` (the drive cannot turn faster),
/// which keeps `equ:constraint3` exactly.
///
/// # Allocation
/// None after [`Plant::new`].
#[derive(Clone, Debug)]
pub struct Plant {
    settings: PlantSettings,
    mass_kg: f64,
    inertia_kgm2: f64,
    state: VehicleState,
    time_s: f64,
    noise: GaussianNoise,
}

impl Plant {
    /// A plant at rest at the origin.
    ///
    /// # Errors
    /// As [`PlantSettings::validate`].
    pub fn new(settings: PlantSettings) -> Result<Self, BadSetting> {
        settings.validate()?;
        Ok(Self {
            settings,
            mass_kg: settings.params.loaded_mass_kg(&settings.payload),
            inertia_kgm2: settings.params.loaded_inertia_kgm2(&settings.payload),
            state: VehicleState::default(),
            time_s: 0.0,
            noise: GaussianNoise::new(settings.noise.seed),
        })
    }

    /// The settings (with the current payload and disturbance).
    pub fn settings(&self) -> &PlantSettings {
        &self.settings
    }

    /// The state.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// Overwrite the state.
    pub fn set_state(&mut self, state: VehicleState) {
        self.state = state;
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Change the payload (mass and inertia change at once).
    ///
    /// # Errors
    /// As [`Payload::validate`]; the payload is unchanged then.
    pub fn set_payload(&mut self, payload: Payload) -> Result<(), BadSetting> {
        payload.validate()?;
        self.settings.payload = payload;
        self.mass_kg = self.settings.params.loaded_mass_kg(&payload);
        self.inertia_kgm2 = self.settings.params.loaded_inertia_kgm2(&payload);
        Ok(())
    }

    /// Change the external disturbance.
    ///
    /// # Errors
    /// As [`Disturbance::validate`].
    pub fn set_disturbance(&mut self, disturbance: Disturbance) -> Result<(), BadSetting> {
        disturbance.validate()?;
        self.settings.disturbance = disturbance;
        Ok(())
    }

    /// Total mass `M` (kg).
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Total yaw inertia `I` (kg m^2).
    pub fn inertia_kgm2(&self) -> f64 {
        self.inertia_kgm2
    }

    /// True control gains `(b_v, b_omega)` of `eq17` with the current payload.
    pub fn gains(&self) -> (f64, f64) {
        self.settings.params.gains(&self.settings.payload)
    }

    /// Wheel torques `(T_r, T_l)` (N m) that `input` produces at state `s`, after the limits.
    #[inline]
    fn torques(&self, input: WheelInput, s: &[f64; 7]) -> (f64, f64) {
        let p = &self.settings.params;
        let (tr, tl) = match self.settings.actuation {
            Actuation::Torque => (input.right, input.left),
            Actuation::DcMotor => (p.motor.torque(s[5]), p.motor.torque(s[6])),
        };
        let lim = p.wheel_torque_max_nm;
        (tr.clamp(-lim, lim), tl.clamp(-lim, lim))
    }

    #[inline]
    fn derivative(&self, t: f64, s: &[f64; 7], input: WheelInput) -> [f64; 7] {
        let p = &self.settings.params;
        let (theta, v, w) = (s[2], s[3], s[4]);
        let (tr, tl) = self.torques(input, s);
        let (fe, te) = self.settings.disturbance.at(t, v, w);
        let rw = p.wheel_radius_m;
        let v_dot = (tr + tl) / (self.mass_kg * rw) - fe / self.mass_kg;
        let w_dot =
            p.half_track_m * (tr - tl) / (2.0 * self.inertia_kgm2 * rw) - te / self.inertia_kgm2;
        let (di_r, di_l) = match self.settings.actuation {
            Actuation::Torque => (0.0, 0.0),
            Actuation::DcMotor => {
                let (vl, vr) = p.wheel_speeds(v, w);
                (
                    p.motor.current_rate(input.right, s[5], vr / rw),
                    p.motor.current_rate(input.left, s[6], vl / rw),
                )
            }
        };
        [
            v * libm::cos(theta),
            v * libm::sin(theta),
            w,
            v_dot,
            w_dot,
            di_r,
            di_l,
        ]
    }

    /// Wheel torques `[T_r, T_l]` (N m) that `input` produces at the current state, after the
    /// torque limit: `input` itself under [`Actuation::Torque`], the motors' `k_t i` under
    /// [`Actuation::DcMotor`].
    pub fn wheel_torques(&self, input: WheelInput) -> [f64; 2] {
        let (tr, tl) = self.torques(input, &self.state.to_array());
        [tr, tl]
    }

    /// `(v', omega')` at the current state and time under `input`.
    pub fn acceleration(&self, input: WheelInput) -> (f64, f64) {
        let d = self.derivative(self.time_s, &self.state.to_array(), input);
        (d[3], d[4])
    }

    /// One RK4 step of length `dt_s` with `input` held, then the wheel-speed projection.
    ///
    /// # Allocation
    /// None.
    #[inline]
    pub fn rk4_step(&mut self, input: WheelInput, dt_s: f64) {
        let x = self.state.to_array();
        let mut next = rk4_step(self.time_s, &x, dt_s, |t, s| self.derivative(t, s, input));
        let p = &self.settings.params;
        let vmax = p.wheel_speed_max_mps;
        let (vl, vr) = p.wheel_speeds(next[3], next[4]);
        if vl.abs() > vmax || vr.abs() > vmax {
            let (vl, vr) = (vl.clamp(-vmax, vmax), vr.clamp(-vmax, vmax));
            next[3] = 0.5 * (vl + vr);
            next[4] = (vr - vl) / (2.0 * p.half_track_m);
        }
        self.state = VehicleState::from_array(next);
        self.time_s += dt_s;
    }

    /// Advance by `duration_s` with `input` held (a zero-order hold), in RK4 steps of at most
    /// `dt_s`.
    ///
    /// # Allocation
    /// None.
    pub fn advance(&mut self, input: WheelInput, duration_s: f64) {
        self.advance_observed(input, duration_s, |_| {});
    }

    /// [`Plant::advance`], calling `observe` with the state after every RK4 step (at 1 kHz by
    /// default), e.g. to find the true peak speeds between control samples.
    ///
    /// # Allocation
    /// None.
    pub fn advance_observed(
        &mut self,
        input: WheelInput,
        duration_s: f64,
        mut observe: impl FnMut(&VehicleState),
    ) {
        let n = libm::ceil(duration_s / self.settings.dt_s - 1e-9).max(1.0) as usize;
        let h = duration_s / n as f64;
        for _ in 0..n {
            self.rk4_step(input, h);
            observe(&self.state);
        }
    }

    /// A measurement of `(v, omega)` with the seeded noise.
    pub fn measure(&mut self) -> Measurement {
        let n = self.settings.noise;
        let (zv, zw) = if n.v_std_mps > 0.0 || n.omega_std_radps > 0.0 {
            (self.noise.sample(), self.noise.sample())
        } else {
            (0.0, 0.0)
        };
        Measurement {
            v_mps: self.state.v_mps + n.v_std_mps * zv,
            omega_radps: self.state.omega_radps + n.omega_std_radps * zw,
        }
    }
}
