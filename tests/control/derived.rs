//! The hierarchy's settings are never silently replaced: each field the controller used to
//! overwrite (`tracking.tick_s`, `reso.wheel_output_max`, `reso.dt_s`,
//! `reso.command_period_s`, and the RESO's adaptation and envelope) is either honoured or a
//! `BadSetting` naming it.

use agv_controllers::control::hierarchy::{
    HierarchyController, HierarchyControllerSettings, HierarchyError, HIGH_TICK_S, LOW_TICK_S,
};
use agv_runtime::observer::VelocityEnvelope;

fn refused(settings: HierarchyControllerSettings) -> &'static str {
    let e = settings
        .derive()
        .expect_err("a setting the controller cannot honour");
    match HierarchyController::new(settings) {
        Err(HierarchyError::Setting(b)) => {
            assert_eq!(
                (b.name, b.allowed),
                (e.name, e.allowed),
                "as derive() refuses"
            );
        }
        Err(other) => panic!("expected a BadSetting, got {other}"),
        Ok(_) => panic!("new() accepted what derive() refused"),
    }
    e.name
}

#[test]
fn the_defaults_derive_the_ticks_and_the_vehicles_wheel_limit() {
    let s = HierarchyControllerSettings::default();
    let d = s.derive().expect("the defaults are valid");
    assert_eq!(d.tracking.tick_s, HIGH_TICK_S);
    assert_eq!(d.reso.dt_s, LOW_TICK_S);
    assert_eq!(d.reso.command_period_s, HIGH_TICK_S);
    assert_eq!(d.reso.wheel_output_max, s.params.wheel_torque_max_nm);
    assert!(d.reso.adaptation.is_some() && d.reso.envelope.is_some());
    let motors = s.with_motors().derive().expect("valid");
    assert_eq!(motors.reso.wheel_output_max, s.params.motor.voltage_max_v);
    let c = HierarchyController::new(s).expect("valid");
    assert_eq!(c.derived(), &d);
}

#[test]
fn a_tick_other_than_the_controllers_is_refused() {
    let mut s = HierarchyControllerSettings::default();
    s.tracking.tick_s = 0.1;
    assert_eq!(refused(s), "tracking.tick_s");
}

#[test]
fn a_reso_step_other_than_the_controllers_is_refused() {
    let mut s = HierarchyControllerSettings::default();
    s.reso.dt_s = 0.002;
    assert_eq!(refused(s), "reso.dt_s");
}

#[test]
fn a_command_period_other_than_the_controllers_is_refused() {
    let mut s = HierarchyControllerSettings::default();
    s.reso.command_period_s = 0.1;
    assert_eq!(refused(s), "reso.command_period_s");
}

#[test]
fn a_wheel_bound_is_honoured_below_the_vehicles_limit_and_refused_above() {
    let mut s = HierarchyControllerSettings::default();
    s.reso.wheel_output_max = 8.0;
    let d = s.derive().expect("a tighter bound is honoured");
    assert_eq!(d.reso.wheel_output_max, 8.0);
    assert!(d.wheel_cap <= 8.0);
    s.reso.wheel_output_max = s.params.wheel_torque_max_nm + 1.0;
    assert_eq!(refused(s), "reso.wheel_output_max");
    s.reso.wheel_output_max = f64::NAN;
    assert_eq!(refused(s), "reso.wheel_output_max");
}

#[test]
fn the_adaptation_and_the_envelope_are_the_controllers_to_set() {
    let mut s = HierarchyControllerSettings::default();
    s.reso.envelope = Some(VelocityEnvelope::new(s.tracking.limits));
    assert_eq!(refused(s), "reso.envelope");
    let mut s = HierarchyControllerSettings::default();
    s.reso.adaptation = HierarchyControllerSettings::default()
        .derive()
        .expect("valid")
        .reso
        .adaptation;
    assert_eq!(refused(s), "reso.adaptation");
}
