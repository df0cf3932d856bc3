//! The vehicle plant of `eq1`: free motion, torque response, limits, RK4 order, payload,
//! disturbances, DC motors, noise and parameter validation.

use agv_runtime::setting::BadSetting;
use agv_runtime::vehicle::{Actuation, Payload, VehicleParams, WheelInput};
use agv_sim::plant::{Disturbance, NoiseSettings, Plant, PlantSettings, VehicleState};

fn plant(settings: PlantSettings) -> Plant {
    Plant::new(settings).expect("valid settings")
}

#[test]
fn default_vehicle_is_30kg_so_60kg_is_double() {
    let p = VehicleParams::default();
    p.validate().unwrap();
    assert_eq!(p.mass_kg, 30.0);
    assert_eq!(p.wheel_radius_m, 0.1);
    assert_eq!(p.half_track_m, 0.2);
    let loaded = Payload {
        mass_kg: 60.0,
        offset_m: [0.0, 0.0],
    };
    assert_eq!(p.loaded_mass_kg(&loaded), 3.0 * p.mass_kg);
    // A centred payload spread over the deck scales the inertia with the mass.
    assert!((p.loaded_inertia_kgm2(&loaded) - 3.0 * p.inertia_kgm2).abs() < 1e-12);
    let (b_v, b_w) = p.gains(&Payload::default());
    assert!((b_v - 1.0 / 3.0).abs() < 1e-12, "b_v {b_v}");
    assert!(
        b_v < 1.0 && b_w < 1.0,
        "the paper's b0 = 1 bounds the true gains"
    );
}

#[test]
fn coasting_with_no_force_keeps_v() {
    let mut p = plant(PlantSettings::default());
    p.set_state(VehicleState {
        v_mps: 0.3,
        theta_rad: 0.5,
        ..VehicleState::default()
    });
    p.advance(WheelInput::default(), 2.0);
    let s = *p.state();
    assert!((s.v_mps - 0.3).abs() < 1e-12);
    assert_eq!(s.omega_radps, 0.0);
    assert!((s.x_m - 0.6 * 0.5f64.cos()).abs() < 1e-9);
    assert!((s.y_m - 0.6 * 0.5f64.sin()).abs() < 1e-9);
    assert!((p.time_s() - 2.0).abs() < 1e-9);
}

#[test]
fn constant_torques_give_the_acceleration_of_eq1() {
    let settings = PlantSettings {
        payload: Payload {
            mass_kg: 20.0,
            offset_m: [0.1, -0.05],
        },
        ..PlantSettings::default()
    };
    let mut p = plant(settings);
    let (tr, tl) = (1.5, 0.5);
    let (m, i) = (p.mass_kg(), p.inertia_kgm2());
    let params = settings.params;
    let t = 0.5;
    p.advance(
        WheelInput {
            right: tr,
            left: tl,
        },
        t,
    );
    let a = (tr + tl) / (m * params.wheel_radius_m);
    let alpha = params.half_track_m * (tr - tl) / (2.0 * i * params.wheel_radius_m);
    assert!(
        (p.state().v_mps - a * t).abs() < 1e-12,
        "v {}",
        p.state().v_mps
    );
    assert!((p.state().omega_radps - alpha * t).abs() < 1e-12);
    assert_eq!(
        p.acceleration(WheelInput {
            right: tr,
            left: tl
        }),
        (a, alpha)
    );
}

#[test]
fn torque_limit_clamps() {
    let mut p = plant(PlantSettings::default());
    let lim = p.settings().params.wheel_torque_max_nm;
    let (a_big, _) = p.acceleration(WheelInput {
        right: 100.0,
        left: 100.0,
    });
    let (a_lim, _) = p.acceleration(WheelInput {
        right: lim,
        left: lim,
    });
    assert_eq!(a_big, a_lim);
    p.advance(
        WheelInput {
            right: 100.0,
            left: 100.0,
        },
        0.01,
    );
}

#[test]
fn wheel_speed_limits_hold() {
    for (tr, tl) in [(12.0, 12.0), (12.0, -12.0), (12.0, 3.0), (-12.0, -5.0)] {
        let mut p = plant(PlantSettings::default());
        let params = p.settings().params;
        for _ in 0..3000 {
            p.rk4_step(
                WheelInput {
                    right: tr,
                    left: tl,
                },
                0.001,
            );
            let s = p.state();
            let (vl, vr) = params.wheel_speeds(s.v_mps, s.omega_radps);
            assert!(vl.abs() <= params.wheel_speed_max_mps + 1e-12, "v_L {vl}");
            assert!(vr.abs() <= params.wheel_speed_max_mps + 1e-12, "v_R {vr}");
            // equ:constraint3
            assert!(
                s.v_mps.abs() + params.half_track_m * s.omega_radps.abs()
                    <= params.wheel_speed_max_mps + 1e-12
            );
        }
        let s = p.state();
        let (vl, vr) = params.wheel_speeds(s.v_mps, s.omega_radps);
        assert!(
            (vl.abs().max(vr.abs()) - params.wheel_speed_max_mps).abs() < 1e-9,
            "the faster wheel ends at its limit: {vl} {vr}"
        );
    }
}

/// Final state after `t_end` with steps of `dt`, from a turning, viscously damped start.
fn final_state(dt: f64, t_end: f64) -> [f64; 5] {
    let settings = PlantSettings {
        disturbance: Disturbance::Viscous {
            force_n_per_mps: 8.0,
            torque_nm_per_radps: 2.0,
        },
        ..PlantSettings::default()
    };
    let mut p = plant(settings);
    p.set_state(VehicleState {
        v_mps: 0.4,
        omega_radps: 0.6,
        theta_rad: 0.3,
        ..VehicleState::default()
    });
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        p.rk4_step(
            WheelInput {
                right: 1.0,
                left: 0.2,
            },
            dt,
        );
    }
    let s = p.state();
    [s.x_m, s.y_m, s.theta_rad, s.v_mps, s.omega_radps]
}

#[test]
fn rk4_converges_at_fourth_order() {
    let t = 2.0;
    let reference = final_state(1e-4, t);
    let err = |dt: f64| {
        let s = final_state(dt, t);
        s.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2, e3) = (err(0.04), err(0.02), err(0.01));
    for (coarse, fine) in [(e1, e2), (e2, e3)] {
        let order = (coarse / fine).log2();
        assert!(
            (3.7..4.3).contains(&order),
            "observed order {order} ({e1:e} {e2:e} {e3:e})"
        );
    }
}

#[test]
fn disturbances_act_as_specified() {
    let base = PlantSettings::default();
    let m = base.params.mass_kg;
    let i = base.params.inertia_kgm2;
    let c = plant(PlantSettings {
        disturbance: Disturbance::Constant {
            force_n: 3.0,
            torque_nm: 0.5,
        },
        ..base
    });
    assert_eq!(c.acceleration(WheelInput::default()), (-3.0 / m, -0.5 / i));

    let mut v = plant(PlantSettings {
        disturbance: Disturbance::Viscous {
            force_n_per_mps: 6.0,
            torque_nm_per_radps: 0.0,
        },
        ..base
    });
    v.set_state(VehicleState {
        v_mps: 0.5,
        ..VehicleState::default()
    });
    v.advance(WheelInput::default(), 1.0);
    let expected = 0.5 * (-6.0 / m * 1.0f64).exp();
    assert!((v.state().v_mps - expected).abs() < 1e-9);

    let mut s = plant(PlantSettings {
        disturbance: Disturbance::Step {
            at_s: 0.5,
            force_n: 3.0,
            torque_nm: 0.0,
        },
        ..base
    });
    s.advance(WheelInput::default(), 0.4);
    assert_eq!(s.state().v_mps, 0.0);
    s.advance(WheelInput::default(), 0.6);
    // The step falls inside one RK4 step of 1 ms: exact up to that step.
    assert!((s.state().v_mps + 3.0 / m * 0.5).abs() <= 3.0 / m * 1e-3);
}

#[test]
fn payload_changes_mass_inertia_and_gains() {
    let mut p = plant(PlantSettings::default());
    let (b_v0, b_w0) = p.gains();
    let load = Payload {
        mass_kg: 90.0,
        offset_m: [0.1, 0.0],
    };
    p.set_payload(load).unwrap();
    assert_eq!(p.mass_kg(), 120.0);
    let (b_v, b_w) = p.gains();
    assert!((b_v0 / b_v - 4.0).abs() < 1e-12);
    assert!(b_w0 / b_w > 4.0, "an offset payload adds inertia beyond 4x");
    let bad = Payload {
        mass_kg: -1.0,
        ..load
    };
    assert_eq!(p.set_payload(bad).unwrap_err().name, "payload.mass_kg");
    assert_eq!(p.mass_kg(), 120.0, "a rejected payload changes nothing");
}

#[test]
fn dc_motor_reaches_the_no_load_speed() {
    let settings = PlantSettings {
        actuation: Actuation::DcMotor,
        ..PlantSettings::default()
    };
    let mut p = plant(settings);
    let motor = settings.params.motor;
    let volts = 4.0;
    p.advance(
        WheelInput {
            right: volts,
            left: volts,
        },
        3.0,
    );
    // No load: the current dies out and the wheel turns at V / k_e.
    let expected = volts / motor.back_emf_v_s_per_rad * settings.params.wheel_radius_m;
    assert!(
        (p.state().v_mps - expected).abs() < 1e-6,
        "v {}",
        p.state().v_mps
    );
    assert!(p.state().current_right_a.abs() < 1e-6);
    assert!(p.state().omega_radps.abs() < 1e-12);
    // Voltage beyond the driver's range is clamped.
    let mut q = plant(settings);
    let mut r = plant(settings);
    q.advance(
        WheelInput {
            right: 1e3,
            left: 1e3,
        },
        0.05,
    );
    r.advance(
        WheelInput {
            right: motor.voltage_max_v,
            left: motor.voltage_max_v,
        },
        0.05,
    );
    assert_eq!(q.state(), r.state());
}

#[test]
fn noise_is_seeded() {
    let noisy = |seed| PlantSettings {
        noise: NoiseSettings {
            v_std_mps: 0.01,
            omega_std_radps: 0.02,
            seed,
        },
        ..PlantSettings::default()
    };
    let sample = |seed| {
        let mut p = plant(noisy(seed));
        (0..1000).map(|_| p.measure()).collect::<Vec<_>>()
    };
    let a = sample(3);
    assert_eq!(a, sample(3));
    assert_ne!(a, sample(4));
    let n = a.len() as f64;
    let std_v = (a.iter().map(|m| m.v_mps * m.v_mps).sum::<f64>() / n).sqrt();
    let std_w = (a.iter().map(|m| m.omega_radps * m.omega_radps).sum::<f64>() / n).sqrt();
    assert!((std_v - 0.01).abs() < 0.001, "{std_v}");
    assert!((std_w - 0.02).abs() < 0.002, "{std_w}");
    let mut clean = plant(PlantSettings::default());
    assert_eq!(clean.measure().v_mps, 0.0);
}

#[test]
fn invalid_parameters_are_named() {
    let p = VehicleParams::default();
    let name = |params: VehicleParams| params.validate().unwrap_err().name;
    assert_eq!(name(VehicleParams { mass_kg: 0.0, ..p }), "mass_kg");
    assert_eq!(
        name(VehicleParams {
            mass_kg: -30.0,
            ..p
        }),
        "mass_kg"
    );
    assert_eq!(
        name(VehicleParams {
            inertia_kgm2: 0.0,
            ..p
        }),
        "inertia_kgm2"
    );
    assert_eq!(
        name(VehicleParams {
            inertia_kgm2: f64::NAN,
            ..p
        }),
        "inertia_kgm2"
    );
    assert_eq!(
        name(VehicleParams {
            wheel_radius_m: f64::INFINITY,
            ..p
        }),
        "wheel_radius_m"
    );
    assert_eq!(
        name(VehicleParams {
            half_track_m: -0.2,
            ..p
        }),
        "half_track_m"
    );
    let mut m = p;
    m.motor.inductance_h = 0.0;
    assert_eq!(name(m), "motor.inductance_h");

    let err = VehicleParams { mass_kg: -1.0, ..p }.validate().unwrap_err();
    assert_eq!(
        err,
        BadSetting {
            name: "mass_kg",
            value: -1.0,
            allowed: "must be finite and > 0"
        }
    );
    assert!(err.to_string().contains("mass_kg"), "{err}");
    let err = VehicleParams {
        mass_kg: f64::NAN,
        ..p
    }
    .validate()
    .unwrap_err();
    assert!(err.name == "mass_kg" && err.value.is_nan(), "{err}");

    let s = PlantSettings::default();
    let plant_err = |s: PlantSettings| Plant::new(s).unwrap_err().name;
    assert_eq!(plant_err(PlantSettings { dt_s: 0.0, ..s }), "dt_s");
    assert_eq!(
        plant_err(PlantSettings {
            disturbance: Disturbance::Constant {
                force_n: f64::NAN,
                torque_nm: 0.0
            },
            ..s
        }),
        "disturbance.force_n"
    );
    assert_eq!(
        plant_err(PlantSettings {
            noise: NoiseSettings {
                v_std_mps: -1.0,
                ..NoiseSettings::default()
            },
            ..s
        }),
        "noise.v_std_mps"
    );
}
