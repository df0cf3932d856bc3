//! The controller from C and C++: the hierarchy (tracking MPC at 20 Hz, RESO at 100 Hz) and
//! the RESO controller alone, behind opaque handles.
//!
//! ```c
//! AgvControllerSettings s;
//! agv_controller_settings_default(AGV_ACTUATION_TORQUE, &s);
//! AgvController *c = NULL;
//! if (agv_controller_new(&s, &c) != AGV_STATUS_OK) { puts(agv_last_error()); return 1; }
//! agv_controller_set_reference(c, samples, n);
//! every 50 ms:  agv_controller_step_high(c, &pose, &command);
//! every 10 ms:  agv_controller_step_low(c, &velocity, &wheels);
//! agv_controller_free(c);
//! ```
//!
//! Every function returns an [`AgvStatus`]; [`agv_status_message`] names it and
//! [`agv_last_error`] says what went wrong last on this thread (the setting and its range,
//! say). No panic crosses the boundary: one is caught and returned as
//! [`AgvStatus::Panic`]. The step functions do not allocate. The header `agv.h` is generated
//! by cbindgen from this file (`tests/header.rs` checks that the committed one is current;
//! `AGV_BLESS=1 cargo test -p agv-capi --test header` rewrites it).

use agv_controllers::control::hierarchy::{
    CommandStatus, HierarchyController, HierarchyControllerSettings, PoseMeasurement,
    VelocityMeasurement, HIGH_TICK_S,
};
use agv_controllers::planning::velocity::{Trajectory, TrajectorySample};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::observer::{ResoController, ResoOutput, ResoSettings, SampleStatus};
use agv_runtime::vehicle::Actuation;
use std::cell::RefCell;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a call did.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgvStatus {
    /// Done.
    Ok = 0,
    /// A pointer argument was null.
    NullPointer = 1,
    /// A setting is out of range ([`agv_last_error`] names it).
    BadSetting = 2,
    /// The reference is not a trajectory (empty, not finite, time not increasing).
    BadReference = 3,
    /// A value is not finite where it must be (a command to the RESO).
    NotFinite = 4,
    /// A panic inside the library, caught at the boundary (a bug: please report it).
    Panic = 5,
}

/// What the wheel inputs are.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgvActuation {
    /// Wheel torques (N m), as in the paper's `eq1`.
    Torque = 0,
    /// DC-motor voltages (V), as on the paper's vehicle.
    Voltage = 1,
}

/// How the high-level command came about.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgvCommandStatus {
    /// The MPC's solve was applied.
    Solved = 0,
    /// The solve was not usable: the last good plan's stage (or a stop).
    Fallback = 1,
    /// The pose was invalid, stale or not finite: the last good plan's stage (or a stop).
    PoseRejected = 2,
    /// No reference set: a stop.
    NoReference = 3,
}

/// What the RESO did with one channel's velocity sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AgvSampleStatus {
    /// A finite sample, the control law.
    Nominal = 0,
    /// A non-finite sample: the previous output held.
    Held = 1,
    /// Non-finite for too long: the channel outputs 0.
    Zeroed = 2,
}

/// The RESO's settings (`eq18`-`eq22`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvResoSettings {
    /// The saturation's `epsilon` (and the observer's time scale).
    pub eps: f64,
    /// Observer gain (`l`).
    pub observer_gain: f64,
    /// Nominal control gain of the `v` channel (`b0`).
    pub b0_v: f64,
    /// Nominal control gain of the `omega` channel.
    pub b0_omega: f64,
    /// Feedback gain of the `v` channel (negative).
    pub k_v: f64,
    /// Feedback gain of the `omega` channel (negative).
    pub k_omega: f64,
    /// Output bound of the `v` channel (`M_v`).
    pub m_v: f64,
    /// Output bound of the `omega` channel (`M_omega`).
    pub m_omega: f64,
    /// Per-wheel output limit (N m or V). In a controller: at most the vehicle's limit,
    /// infinity for that limit.
    pub wheel_output_max: f64,
    /// Step (s). In a controller: 0.01 (others are a bad setting).
    pub dt_s: f64,
    /// Period of the velocity commands (s). In a controller: 0.05 (others are a bad setting).
    pub command_period_s: f64,
}

/// The hierarchy's settings; [`agv_controller_settings_default`] gives the paper's.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvControllerSettings {
    /// Largest forward speed (m/s).
    pub v_max_mps: f64,
    /// Largest turn rate (rad/s).
    pub w_max_radps: f64,
    /// The diamond's weight on the turn rate: `|v| + k_vw |w| <= v_lim`.
    pub k_vw: f64,
    /// The diamond's bound (m/s).
    pub v_lim_mps: f64,
    /// Oldest pose used (s).
    pub max_pose_age_s: f64,
    /// What the RESO drives: an [`AgvActuation`] value (0 torque, 1 voltage); others are a
    /// bad setting.
    pub actuation: u32,
    /// The RESO.
    pub reso: AgvResoSettings,
}

/// A pose from localisation (the input of [`agv_controller_step_high`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvPoseMeasurement {
    /// Time of this step (s), on the reference's clock.
    pub time_s: f64,
    /// x (m).
    pub x_m: f64,
    /// y (m).
    pub y_m: f64,
    /// Heading (rad).
    pub theta_rad: f64,
    /// When the pose was measured (s).
    pub stamp_s: f64,
    /// Localisation vouches for the pose.
    pub valid: bool,
}

/// The high-level command.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvVelocityCommand {
    /// Linear velocity (m/s).
    pub v_mps: f64,
    /// Angular velocity (rad/s).
    pub omega_radps: f64,
    /// How it came about.
    pub status: AgvCommandStatus,
    /// The last guard changed the command (it lay outside the limits).
    pub projected: bool,
}

/// Measured velocities (the input of [`agv_controller_step_low`] and [`agv_reso_step`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvVelocityMeasurement {
    /// Linear velocity (m/s).
    pub v_mps: f64,
    /// Angular velocity (rad/s).
    pub omega_radps: f64,
}

/// The wheel inputs and the RESO's estimates.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvWheelCommand {
    /// Right wheel: torque (N m) or voltage (V).
    pub right: f64,
    /// Left wheel.
    pub left: f64,
    /// Estimate of the total uncertainty of `v` (m/s^2).
    pub d_v_hat: f64,
    /// Estimate of the total uncertainty of `omega` (rad/s^2).
    pub d_omega_hat: f64,
    /// What `right` and `left` are.
    pub actuation: AgvActuation,
    /// The `v` sample.
    pub v_status: AgvSampleStatus,
    /// The `omega` sample.
    pub omega_status: AgvSampleStatus,
}

/// One sample of the timed reference (the velocity planner's output).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgvTrajectorySample {
    /// Time (s), strictly increasing.
    pub t: f64,
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Arc length (m), not decreasing.
    pub s: f64,
    /// Reference speed (m/s).
    pub v_ref: f64,
    /// Reference turn rate (rad/s).
    pub w_ref: f64,
}

/// The hierarchical controller (opaque).
pub struct AgvController(HierarchyController);

/// The RESO controller alone (opaque), for a low-level board that receives velocity commands.
pub struct AgvReso(ResoController);

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn fail(status: AgvStatus, message: impl std::fmt::Display) -> AgvStatus {
    // An interior NUL cannot come from our messages; fall back to the status's name.
    let text = CString::new(message.to_string()).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
    status
}

/// Runs `f`, turning a panic into [`AgvStatus::Panic`].
fn guard(f: impl FnOnce() -> AgvStatus) -> AgvStatus {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| fail(AgvStatus::Panic, "a panic inside agv (a bug)"))
}

macro_rules! non_null {
    ($($p:ident),+) => {
        $(if $p.is_null() {
            return fail(AgvStatus::NullPointer, concat!("`", stringify!($p), "` is null"));
        })+
    };
}

impl From<AgvActuation> for Actuation {
    fn from(a: AgvActuation) -> Self {
        match a {
            AgvActuation::Torque => Actuation::Torque,
            AgvActuation::Voltage => Actuation::DcMotor,
        }
    }
}

impl From<Actuation> for AgvActuation {
    fn from(a: Actuation) -> Self {
        match a {
            Actuation::Torque => AgvActuation::Torque,
            Actuation::DcMotor => AgvActuation::Voltage,
        }
    }
}

impl From<SampleStatus> for AgvSampleStatus {
    fn from(s: SampleStatus) -> Self {
        match s {
            SampleStatus::Nominal => AgvSampleStatus::Nominal,
            SampleStatus::Held => AgvSampleStatus::Held,
            SampleStatus::Zeroed => AgvSampleStatus::Zeroed,
        }
    }
}

impl From<CommandStatus> for AgvCommandStatus {
    fn from(s: CommandStatus) -> Self {
        match s {
            CommandStatus::Solved => AgvCommandStatus::Solved,
            CommandStatus::Fallback => AgvCommandStatus::Fallback,
            CommandStatus::PoseRejected => AgvCommandStatus::PoseRejected,
            CommandStatus::NoReference => AgvCommandStatus::NoReference,
        }
    }
}

impl AgvResoSettings {
    /// The C view of `s`.
    pub fn from_rust(s: &ResoSettings) -> Self {
        Self {
            eps: s.eps,
            observer_gain: s.observer_gain,
            b0_v: s.b0_v,
            b0_omega: s.b0_omega,
            k_v: s.k_v,
            k_omega: s.k_omega,
            m_v: s.m_v,
            m_omega: s.m_omega,
            wheel_output_max: s.wheel_output_max,
            dt_s: s.dt_s,
            command_period_s: s.command_period_s,
        }
    }

    /// These settings on the Rust side (the rest as [`ResoSettings::default`]).
    pub fn to_rust(&self) -> ResoSettings {
        ResoSettings {
            eps: self.eps,
            observer_gain: self.observer_gain,
            b0_v: self.b0_v,
            b0_omega: self.b0_omega,
            k_v: self.k_v,
            k_omega: self.k_omega,
            m_v: self.m_v,
            m_omega: self.m_omega,
            wheel_output_max: self.wheel_output_max,
            dt_s: self.dt_s,
            command_period_s: self.command_period_s,
            ..ResoSettings::default()
        }
    }
}

impl AgvControllerSettings {
    /// The C view of `s`.
    pub fn from_rust(s: &HierarchyControllerSettings) -> Self {
        let l = s.tracking.limits;
        Self {
            v_max_mps: l.v_max,
            w_max_radps: l.w_max,
            k_vw: l.k_vw,
            v_lim_mps: l.v_lim,
            max_pose_age_s: s.max_pose_age_s,
            actuation: AgvActuation::from(s.actuation) as u32,
            reso: AgvResoSettings::from_rust(&s.reso),
        }
    }

    /// These settings on the Rust side: the vehicle and the tracking MPC as
    /// [`HierarchyControllerSettings::default`], with these limits, RESO and actuation.
    ///
    /// # Errors
    /// The actuation is not an [`AgvActuation`] value.
    pub fn to_rust(&self) -> Result<HierarchyControllerSettings, String> {
        let d = HierarchyControllerSettings::default();
        let actuation = actuation(self.actuation)?;
        Ok(HierarchyControllerSettings {
            tracking: agv_controllers::control::tracking::TrackingSettings {
                limits: KinematicLimits {
                    v_max: self.v_max_mps,
                    w_max: self.w_max_radps,
                    k_vw: self.k_vw,
                    v_lim: self.v_lim_mps,
                    ..d.tracking.limits
                },
                ..d.tracking
            },
            reso: self.reso.to_rust(),
            actuation: actuation.into(),
            max_pose_age_s: self.max_pose_age_s,
            ..d
        })
    }
}

fn actuation(value: u32) -> Result<AgvActuation, String> {
    match value {
        0 => Ok(AgvActuation::Torque),
        1 => Ok(AgvActuation::Voltage),
        v => Err(format!(
            "actuation = {v}: allowed 0 (torque) or 1 (voltage)"
        )),
    }
}

fn wheel_command(u: &ResoOutput, actuation: Actuation) -> AgvWheelCommand {
    AgvWheelCommand {
        right: u.right,
        left: u.left,
        d_v_hat: u.d_v_hat,
        d_omega_hat: u.d_omega_hat,
        actuation: actuation.into(),
        v_status: u.v_status.into(),
        omega_status: u.omega_status.into(),
    }
}

/// The paper's settings for `actuation` (an [`AgvActuation`] value) into `out` (torque drive, or voltage drive with
/// `M_v = M_omega = 20`).
///
/// # Safety
/// `out` is null or points to writable memory for one `AgvControllerSettings`.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_settings_default(
    actuation: u32,
    out: *mut AgvControllerSettings,
) -> AgvStatus {
    guard(|| {
        non_null!(out);
        let d = HierarchyControllerSettings::default();
        let a = match self::actuation(actuation) {
            Ok(a) => a,
            Err(e) => return fail(AgvStatus::BadSetting, e),
        };
        let s = match a {
            AgvActuation::Torque => d,
            AgvActuation::Voltage => d.with_motors(),
        };
        // SAFETY: checked non-null; the caller vouches for the memory.
        unsafe { out.write(AgvControllerSettings::from_rust(&s)) };
        AgvStatus::Ok
    })
}

/// A controller from `settings` into `*out` (free it with [`agv_controller_free`]); it
/// commands a stop until a reference is set.
///
/// # Safety
/// `settings` and `out` are null or valid pointers.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_new(
    settings: *const AgvControllerSettings,
    out: *mut *mut AgvController,
) -> AgvStatus {
    guard(|| {
        non_null!(settings, out);
        // SAFETY: checked non-null; the caller vouches for the memory.
        let s = match unsafe { *settings }.to_rust() {
            Ok(s) => s,
            Err(e) => return fail(AgvStatus::BadSetting, format!("hierarchy controller: {e}")),
        };
        match HierarchyController::new(s) {
            Ok(c) => {
                let handle = Box::into_raw(Box::new(AgvController(c)));
                // SAFETY: as above.
                unsafe { out.write(handle) };
                AgvStatus::Ok
            }
            Err(e) => fail(AgvStatus::BadSetting, e),
        }
    })
}

/// Frees a controller (null is ignored).
///
/// # Safety
/// `c` is null or came from [`agv_controller_new`] and is not used again.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_free(c: *mut AgvController) {
    if !c.is_null() {
        // SAFETY: the caller gives back what agv_controller_new made, once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(c) })));
    }
}

/// Tracks the `n` samples from now on (copied).
///
/// # Safety
/// `c` is null or a live controller; `samples` is null or points to `n` samples.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_set_reference(
    c: *mut AgvController,
    samples: *const AgvTrajectorySample,
    n: usize,
) -> AgvStatus {
    guard(|| {
        non_null!(c, samples);
        // SAFETY: checked non-null; the caller vouches for n samples.
        let given = unsafe { std::slice::from_raw_parts(samples, n) };
        let samples: Vec<TrajectorySample> = given
            .iter()
            .map(|s| TrajectorySample {
                t: s.t,
                x: s.x,
                y: s.y,
                theta: s.theta,
                s: s.s,
                v_ref: s.v_ref,
                w_ref: s.w_ref,
            })
            .collect();
        match Trajectory::from_samples(samples) {
            Ok(t) => {
                // SAFETY: checked non-null, a live controller.
                unsafe { &mut *c }.0.set_reference(&t);
                AgvStatus::Ok
            }
            Err(e) => fail(AgvStatus::BadReference, format!("the reference: {e}")),
        }
    })
}

/// One 20 Hz step (every 0.05 s): the MPC on the measured pose, the command into `*out` and
/// to the RESO. Does not allocate.
///
/// # Safety
/// `c` is null or a live controller; `m` and `out` are null or valid.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_step_high(
    c: *mut AgvController,
    m: *const AgvPoseMeasurement,
    out: *mut AgvVelocityCommand,
) -> AgvStatus {
    guard(|| {
        non_null!(c, m, out);
        // SAFETY: checked non-null; the caller vouches for the memory.
        let (c, m) = unsafe { (&mut *c, *m) };
        let cmd = c.0.step_high(&PoseMeasurement {
            time_s: m.time_s,
            x_m: m.x_m,
            y_m: m.y_m,
            theta_rad: m.theta_rad,
            stamp_s: m.stamp_s,
            valid: m.valid,
        });
        let v = AgvVelocityCommand {
            v_mps: cmd.v_mps,
            omega_radps: cmd.omega_radps,
            status: cmd.status.into(),
            projected: cmd.projected,
        };
        // SAFETY: as above.
        unsafe { out.write(v) };
        AgvStatus::Ok
    })
}

/// One 100 Hz step (every 0.01 s): the RESO on the measured velocities, the wheel inputs into
/// `*out`. Does not allocate.
///
/// # Safety
/// `c` is null or a live controller; `m` and `out` are null or valid.
#[no_mangle]
pub unsafe extern "C" fn agv_controller_step_low(
    c: *mut AgvController,
    m: *const AgvVelocityMeasurement,
    out: *mut AgvWheelCommand,
) -> AgvStatus {
    guard(|| {
        non_null!(c, m, out);
        // SAFETY: checked non-null; the caller vouches for the memory.
        let (c, m) = unsafe { (&mut *c, *m) };
        let u = c.0.step_low(&VelocityMeasurement {
            v_mps: m.v_mps,
            omega_radps: m.omega_radps,
        });
        let w = AgvWheelCommand {
            right: u.wheels.right,
            left: u.wheels.left,
            d_v_hat: u.d_v_hat,
            d_omega_hat: u.d_omega_hat,
            actuation: u.actuation.into(),
            v_status: u.v_status.into(),
            omega_status: u.omega_status.into(),
        };
        // SAFETY: as above.
        unsafe { out.write(w) };
        AgvStatus::Ok
    })
}

/// The paper's RESO settings into `out`: torque drive, the vehicle's torque limit, a 0.01 s
/// step and commands every 0.05 s.
///
/// # Safety
/// `out` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn agv_reso_settings_default(out: *mut AgvResoSettings) -> AgvStatus {
    guard(|| {
        non_null!(out);
        let s = match HierarchyControllerSettings::default().derive() {
            Ok(d) => d.reso,
            Err(e) => return fail(AgvStatus::BadSetting, format!("defaults: {e}")),
        };
        debug_assert_eq!(s.command_period_s, HIGH_TICK_S);
        // SAFETY: checked non-null.
        unsafe { out.write(AgvResoSettings::from_rust(&s)) };
        AgvStatus::Ok
    })
}

/// A RESO controller from `settings` into `*out` (free it with [`agv_reso_free`]).
///
/// # Safety
/// `settings` and `out` are null or valid.
#[no_mangle]
pub unsafe extern "C" fn agv_reso_new(
    settings: *const AgvResoSettings,
    out: *mut *mut AgvReso,
) -> AgvStatus {
    guard(|| {
        non_null!(settings, out);
        // SAFETY: checked non-null.
        let s = unsafe { *settings }.to_rust();
        match ResoController::new(s) {
            Ok(r) => {
                // SAFETY: checked non-null.
                unsafe { out.write(Box::into_raw(Box::new(AgvReso(r)))) };
                AgvStatus::Ok
            }
            Err(e) => fail(AgvStatus::BadSetting, format!("reso: {e}")),
        }
    })
}

/// Frees a RESO controller (null is ignored).
///
/// # Safety
/// `r` is null or came from [`agv_reso_new`] and is not used again.
#[no_mangle]
pub unsafe extern "C" fn agv_reso_free(r: *mut AgvReso) {
    if !r.is_null() {
        // SAFETY: the caller gives back what agv_reso_new made, once.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(r) })));
    }
}

/// The velocity command the RESO tracks until the next one (finite).
///
/// # Safety
/// `r` is null or a live RESO controller.
#[no_mangle]
pub unsafe extern "C" fn agv_reso_set_command(
    r: *mut AgvReso,
    v_mps: f64,
    omega_radps: f64,
) -> AgvStatus {
    guard(|| {
        non_null!(r);
        // SAFETY: checked non-null.
        match unsafe { &mut *r }.0.set_command(v_mps, omega_radps) {
            Ok(()) => AgvStatus::Ok,
            Err(e) => fail(AgvStatus::NotFinite, e),
        }
    })
}

/// One RESO step on the measured velocities, the wheel inputs (torques) into `*out`. Does not
/// allocate.
///
/// # Safety
/// `r` is null or a live RESO controller; `m` and `out` are null or valid.
#[no_mangle]
pub unsafe extern "C" fn agv_reso_step(
    r: *mut AgvReso,
    m: *const AgvVelocityMeasurement,
    out: *mut AgvWheelCommand,
) -> AgvStatus {
    guard(|| {
        non_null!(r, m, out);
        // SAFETY: checked non-null; the caller vouches for the memory.
        let (r, m) = unsafe { (&mut *r, *m) };
        let u = r.0.step(m.v_mps, m.omega_radps);
        // SAFETY: as above.
        unsafe { out.write(wheel_command(&u, Actuation::Torque)) };
        AgvStatus::Ok
    })
}

/// What a status (an [`AgvStatus`] value) means, as a static NUL-terminated string.
#[no_mangle]
pub extern "C" fn agv_status_message(status: i32) -> *const c_char {
    const NAMES: [(AgvStatus, &[u8]); 6] = [
        (AgvStatus::Ok, b"ok\0"),
        (AgvStatus::NullPointer, b"a pointer argument is null\0"),
        (AgvStatus::BadSetting, b"a setting is out of range\0"),
        (
            AgvStatus::BadReference,
            b"the reference is not a trajectory\0",
        ),
        (AgvStatus::NotFinite, b"a value is not finite\0"),
        (AgvStatus::Panic, b"a panic inside agv (a bug)\0"),
    ];
    let s = NAMES
        .iter()
        .find(|(k, _)| *k as i32 == status)
        .map_or(&b"not a status\0"[..], |(_, s)| s);
    s.as_ptr().cast()
}

/// What went wrong last on this thread (empty if nothing has): valid until the next failing
/// call on this thread.
#[no_mangle]
pub extern "C" fn agv_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}
