//! The RESO-vs-PID experiment of the paper's Section V (`Fig_sim_ADRC_0`, `Fig_sim_ADRC_3`).
//!
//! A velocity command `(v_r, omega_r)` at 20 Hz (piecewise constant,
//! [`CommandProfile::mpc_like`](super::command_profile::CommandProfile::mpc_like)) is tracked at
//! 100 Hz by the RESO controller ([`agv_runtime::observer::ResoController`]) and by the PID
//! baseline ([`agv_controllers::control::pid::VelocityPid`]) on the plant of `eq1`
//! ([`agv_sim::plant::Plant`], RK4 at 1 kHz, seeded noise; [`super::harness`]), in two
//! cases:
//!
//! * case 1: no payload, no disturbance;
//! * case 2: a payload of three times the vehicle's own mass and `f_e = 0.2 M`,
//!   `tau_e = 0.2 I` with `M`, `I` the loaded vehicle's total mass and inertia.
//!
//! The PID is tuned ([`tune_vehicle_pid`], [`super::pid_tuning`]) on the unloaded vehicle to
//! the paper's specification (zero overshoot, 0.2 s rise time); the RESO uses the paper's
//! parameters unchanged.

use super::command_profile::CommandProfile;
use super::harness::{
    run_pid, run_pid_traced, run_reso, run_reso_traced, TraceRow, TrackingReport,
};
use super::pid_tuning::{tune_pid, Channel, PidSpec, TunedPid};
use super::DynamicsError;
use agv_controllers::control::pid::PidGains;
use agv_runtime::observer::{PayloadAdaptation, ResoSettings};
use agv_runtime::setting::{non_negative, positive, BadSetting};
use agv_runtime::vehicle::VehicleParams;
use agv_sim::load::Load;
use agv_sim::plant::{NoiseSettings, PlantSettings};

/// The two cases of the paper's comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// No payload, no disturbance.
    One,
    /// Payload of three times the vehicle's mass, `f_e = 0.2 M`, `tau_e = 0.2 I`
    /// ([`Load::Case2`]).
    Two,
}

impl Case {
    /// Case 1 or 2 by number.
    pub fn from_number(n: u32) -> Option<Case> {
        match n {
            1 => Some(Case::One),
            2 => Some(Case::Two),
            _ => None,
        }
    }

    /// The load of this case: none, or [`Load::Case2`].
    pub fn load(self) -> Load {
        match self {
            Case::One => Load::Payload { mass_kg: 0.0 },
            Case::Two => Load::Case2,
        }
    }

    /// The plant of this case for vehicle `params` with `noise`: [`Load::plant_settings`].
    pub fn plant_settings(self, params: &VehicleParams, noise: NoiseSettings) -> PlantSettings {
        self.load().plant_settings(params, noise)
    }
}
/// Both controllers on one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseReport {
    /// The RESO controller.
    pub reso: TrackingReport,
    /// The PID baseline.
    pub pid: TrackingReport,
}

/// Settings shared by the experiment's runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExperimentSettings {
    /// The vehicle. Default [`VehicleParams::default`].
    pub params: VehicleParams,
    /// The RESO controller; its `wheel_output_max` is replaced by the vehicle's torque limit.
    /// Default the paper's ([`ResoSettings::default`]) with the payload-adaptive `b0`
    /// ([`payload_adaptation`]); `adaptation: None` is the paper's fixed `b0 = 1`.
    pub reso: ResoSettings,
    /// PID tuning target. Default [`PidSpec::default`].
    pub pid_spec: PidSpec,
    /// PID output limit per loop (N m), the RESO's `M_v` for a fair comparison. Default 10.
    pub pid_output_max: f64,
    /// Measurement noise: default 0.001 m/s and 0.003 rad/s (about what 100 Hz encoder
    /// differences give), seed 1.
    pub noise: NoiseSettings,
}

impl Default for ExperimentSettings {
    fn default() -> Self {
        let params = VehicleParams::default();
        Self {
            params,
            reso: ResoSettings {
                adaptation: Some(payload_adaptation(&params)),
                ..ResoSettings::default()
            },
            pid_spec: PidSpec::default(),
            pid_output_max: 10.0,
            noise: NoiseSettings {
                v_std_mps: 0.001,
                omega_std_radps: 0.003,
                seed: 1,
            },
        }
    }
}

/// The payload adaptation of the RESO's `b0` for the empty vehicle `params` driven by wheel
/// torques ([`agv_runtime::observer::adaptive`]).
pub fn payload_adaptation(params: &VehicleParams) -> PayloadAdaptation {
    PayloadAdaptation::for_torques(
        params.mass_kg,
        params.inertia_kgm2,
        params.wheel_radius_m,
        params.half_track_m,
    )
}

impl ExperimentSettings {
    /// Checks every field: the vehicle, the RESO (with the vehicle's torque limit), the PID
    /// target and output limit, the noise.
    ///
    /// # Errors
    /// [`BadSetting`] naming the first bad field.
    pub fn validate(&self) -> Result<(), BadSetting> {
        self.params.validate()?;
        ResoSettings {
            wheel_output_max: self.params.wheel_torque_max_nm,
            ..self.reso
        }
        .validate()?;
        positive("pid_spec.rise_time_s", self.pid_spec.rise_time_s)?;
        self.pid_spec.shape.validate()?;
        if let Some(x) = self.pid_spec.overshoot_max {
            non_negative("pid_spec.overshoot_max", x)?;
        }
        positive("pid_output_max", self.pid_output_max)?;
        self.noise.validate()
    }
}

/// Both loops of `settings.params` tuned by [`tune_pid`]: `[v, omega]`.
///
/// # Errors
/// As [`tune_pid`].
pub fn tune_vehicle_pid(settings: &ExperimentSettings) -> Result<[TunedPid; 2], DynamicsError> {
    settings.validate()?;
    let dt = settings.reso.dt_s;
    let out = settings.pid_output_max;
    Ok([
        tune_pid(
            &settings.params,
            Channel::Linear,
            &settings.pid_spec,
            dt,
            out,
        )?,
        tune_pid(
            &settings.params,
            Channel::Angular,
            &settings.pid_spec,
            dt,
            out,
        )?,
    ])
}

/// Run both controllers on `case` along `profile`; the PID with gains tuned on the unloaded
/// vehicle ([`tune_vehicle_pid`]).
///
/// # Errors
/// As [`ExperimentSettings::validate`], or bad settings of a run.
pub fn run_case(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
) -> Result<CaseReport, DynamicsError> {
    let tuned = tune_vehicle_pid(settings)?;
    run_case_with_pid(case, settings, profile, [tuned[0].gains, tuned[1].gains])
}

/// [`run_case`] with given PID gains `[v, omega]`.
///
/// # Errors
/// Bad settings.
pub fn run_case_with_pid(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
    pid_gains: [PidGains; 2],
) -> Result<CaseReport, DynamicsError> {
    settings.validate()?;
    let plant = case.plant_settings(&settings.params, settings.noise);
    let reso = ResoSettings {
        wheel_output_max: settings.params.wheel_torque_max_nm,
        ..settings.reso
    };
    Ok(CaseReport {
        reso: run_reso(plant, reso, profile)?,
        pid: run_pid(
            plant,
            pid_gains,
            settings.pid_output_max,
            reso.dt_s,
            profile,
        )?,
    })
}

/// [`run_case`] with one [`TraceRow`] per tick of each controller: `(report, RESO trace, PID
/// trace)`.
///
/// # Errors
/// Bad settings.
pub fn run_case_traced(
    case: Case,
    settings: &ExperimentSettings,
    profile: &CommandProfile,
) -> Result<(CaseReport, Vec<TraceRow>, Vec<TraceRow>), DynamicsError> {
    let tuned = tune_vehicle_pid(settings)?;
    let plant = case.plant_settings(&settings.params, settings.noise);
    let reso = ResoSettings {
        wheel_output_max: settings.params.wheel_torque_max_nm,
        ..settings.reso
    };
    let (mut tr, mut tp) = (Vec::new(), Vec::new());
    let report = CaseReport {
        reso: run_reso_traced(plant, reso, profile, Some(&mut tr))?,
        pid: run_pid_traced(
            plant,
            [tuned[0].gains, tuned[1].gains],
            settings.pid_output_max,
            reso.dt_s,
            profile,
            Some(&mut tp),
        )?,
    };
    Ok((report, tr, tp))
}
