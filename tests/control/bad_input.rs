//! Bad input to the low level: non-finite measurements and commands, invalid parameters.

use agv_controllers::control::pid::{PidGains, PidSettings, VelocityPid};
use agv_runtime::observer::{
    ChannelSettings, ResoController, ResoError, ResoOutput, ResoSettings, SampleStatus,
};
use agv_runtime::setting::BadSetting;
use agv_runtime::vehicle::WheelInput;
use agv_sim::plant::{Plant, PlantSettings};

/// Run the RESO on the default plant towards (0.3 m/s, 0.2 rad/s); `corrupt(k, v, w)` may
/// replace the measurement of tick `k`. Returns the outputs and the final true velocities.
fn run(
    ticks: usize,
    corrupt: impl Fn(usize, f64, f64) -> (f64, f64),
) -> (Vec<ResoOutput>, [f64; 2]) {
    let settings = ResoSettings {
        wheel_output_max: 12.0,
        ..ResoSettings::default()
    };
    let mut ctrl = ResoController::new(settings).unwrap();
    let mut plant = Plant::new(PlantSettings::default()).unwrap();
    let mut outs = Vec::new();
    for k in 0..ticks {
        if k % 5 == 0 {
            ctrl.set_command(0.3, 0.2).unwrap();
        }
        let m = plant.measure();
        let (v, w) = corrupt(k, m.v_mps, m.omega_radps);
        let out = ctrl.step(v, w);
        plant.advance(
            WheelInput {
                right: out.right,
                left: out.left,
            },
            0.01,
        );
        outs.push(out);
    }
    (outs, [plant.state().v_mps, plant.state().omega_radps])
}

#[test]
fn a_nan_measurement_holds_the_output_and_the_next_sample_recovers() {
    let (clean, _) = run(200, |_, v, w| (v, w));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (outs, end) = run(300, |k, v, w| if k == 100 { (bad, w) } else { (v, w) });
        assert!(outs[..100].iter().all(ResoOutput::is_nominal));
        let held = outs[100];
        assert_eq!(held.v_status, SampleStatus::Held);
        assert_eq!(
            held.omega_status,
            SampleStatus::Nominal,
            "the other channel runs on"
        );
        assert_eq!(held.u_v, outs[99].u_v, "the previous u_v is held");
        assert!(held.right.is_finite() && held.left.is_finite());
        assert!(outs[101].is_nominal(), "the next finite sample recovers");
        // One held sample barely disturbs the loop.
        let dev = (outs[105].u_v - clean[105].u_v).abs();
        assert!(dev < 0.5, "u_v deviates by {dev} five ticks later");
        assert!(
            (end[0] - 0.3).abs() < 1e-3 && (end[1] - 0.2).abs() < 1e-3,
            "{end:?}"
        );
    }
}

#[test]
fn a_long_nan_streak_zeroes_the_channel_then_recovers() {
    let max_held = ResoSettings::default().max_held_ticks as usize;
    let (outs, end) = run(400, |k, v, w| {
        if (100..130).contains(&k) {
            (v, f64::NAN)
        } else {
            (v, w)
        }
    });
    for (i, out) in outs[100..130].iter().enumerate() {
        let expected = if i < max_held {
            SampleStatus::Held
        } else {
            SampleStatus::Zeroed
        };
        assert_eq!(out.omega_status, expected, "tick {}", 100 + i);
        if expected == SampleStatus::Zeroed {
            assert_eq!(out.u_omega, 0.0);
        }
    }
    assert!(outs[130].is_nominal());
    assert!(
        (end[0] - 0.3).abs() < 1e-3 && (end[1] - 0.2).abs() < 1e-3,
        "{end:?}"
    );
}

#[test]
fn a_non_finite_command_is_rejected_and_the_old_one_kept() {
    let mut ctrl = ResoController::new(ResoSettings::default()).unwrap();
    ctrl.set_command(0.2, 0.0).unwrap();
    assert!(matches!(
        ctrl.set_command(f64::NAN, 0.0),
        Err(ResoError::NonFiniteCommand { name: "v_r", .. })
    ));
    assert_eq!(
        ctrl.set_command(0.1, f64::INFINITY).unwrap_err().name(),
        "omega_r"
    );
    // Still driving towards 0.2 m/s: positive u_v from rest.
    assert!(ctrl.step(0.0, 0.0).u_v > 0.0);
}

#[test]
fn invalid_reso_settings_are_named() {
    let d = ResoSettings::default();
    let name = |s: ResoSettings| ResoController::new(s).unwrap_err().name();
    assert_eq!(name(ResoSettings { eps: 0.0, ..d }), "eps");
    assert_eq!(name(ResoSettings { eps: -0.01, ..d }), "eps");
    assert_eq!(name(ResoSettings { eps: f64::NAN, ..d }), "eps");
    assert_eq!(
        name(ResoSettings {
            observer_gain: 0.0,
            ..d
        }),
        "observer_gain"
    );
    assert_eq!(name(ResoSettings { k_v: 0.0, ..d }), "k_v");
    assert_eq!(name(ResoSettings { k_v: 5.0, ..d }), "k_v");
    assert_eq!(
        name(ResoSettings {
            k_omega: f64::NEG_INFINITY,
            ..d
        }),
        "k_omega"
    );
    assert_eq!(name(ResoSettings { b0_v: 0.0, ..d }), "b0_v");
    assert_eq!(name(ResoSettings { b0_v: -1.0, ..d }), "b0_v");
    assert_eq!(
        name(ResoSettings {
            b0_omega: -1.0,
            ..d
        }),
        "b0_omega"
    );
    assert_eq!(name(ResoSettings { m_v: 0.0, ..d }), "m_v");
    assert_eq!(
        name(ResoSettings {
            m_omega: f64::INFINITY,
            ..d
        }),
        "m_omega"
    );
    assert_eq!(name(ResoSettings { dt_s: 0.0, ..d }), "dt_s");
    assert_eq!(
        name(ResoSettings {
            wheel_output_max: f64::NAN,
            ..d
        }),
        "wheel_output_max"
    );
    let err = ResoController::new(ResoSettings { k_v: 1.0, ..d }).unwrap_err();
    assert_eq!(
        err,
        ResoError::Setting(BadSetting {
            name: "k_v",
            value: 1.0,
            allowed: "must be finite and < 0"
        })
    );
    assert!(err.to_string().contains("k_v"), "{err}");

    let c = ChannelSettings::default();
    let name = |s: ChannelSettings| s.validate().unwrap_err().name;
    assert_eq!(name(ChannelSettings { b0: -1.0, ..c }), "b0");
    assert_eq!(name(ChannelSettings { k: 0.0, ..c }), "k");
    assert_eq!(name(ChannelSettings { eps: f64::NAN, ..c }), "eps");
}

#[test]
fn the_pid_holds_its_output_on_a_nan_measurement() {
    let s = PidSettings::default();
    let mut pid = VelocityPid::new(s, s, 12.0).unwrap();
    let first = pid.step(0.3, 0.1, 0.0, 0.0);
    let held = pid.step(0.3, 0.1, f64::NAN, 0.0);
    assert!(!held.nominal);
    assert_eq!(held.u_v, first.u_v);
    assert!(pid.step(0.3, 0.1, 0.0, 0.0).nominal);
    let bad = PidSettings {
        gains: PidGains {
            k_d: -1.0,
            ..PidGains::PAPER
        },
        ..s
    };
    assert_eq!(VelocityPid::new(bad, s, 12.0).unwrap_err().name, "k_d");
    assert_eq!(
        VelocityPid::new(s, s, 0.0).unwrap_err().name,
        "wheel_output_max"
    );
}
