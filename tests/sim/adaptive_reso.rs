//! The payload-adaptive RESO (`agv_runtime::observer::adaptive`, the default of `agv dynamics`
//! and of the hierarchy): the RESO-vs-PID cases, the estimate after payload steps both ways,
//! and a property test over payloads, steps and disturbances. Figures measured with seed 1
//! (`agv dynamics --case 1|2`); upper bounds at most 1.5x the measured value, ratios at the
//! issue's thresholds.

use agv_experiments::command_profile::CommandProfile;
use agv_experiments::harness::{run_reso_with_step, PayloadStep, TraceRow};
use agv_experiments::reso_vs_pid::{run_case_with_pid, tune_vehicle_pid, Case, ExperimentSettings};
use agv_runtime::observer::ResoSettings;
use agv_runtime::vehicle::Payload;
use agv_sim::plant::{Disturbance, PlantSettings};
use proptest::prelude::*;

fn reso_settings(s: &ExperimentSettings) -> ResoSettings {
    ResoSettings {
        wheel_output_max: s.params.wheel_torque_max_nm,
        ..s.reso
    }
}

/// A run of the adaptive RESO along the MPC-like profile starting with payload `from_kg`,
/// changed to `to_kg` at `at_s`, with `f_e = f M`, `tau_e = f I` of the loaded vehicle at the
/// start.
fn stepped_run(from_kg: f64, to_kg: f64, at_s: f64, f: f64) -> (Vec<TraceRow>, PlantSettings) {
    let s = ExperimentSettings::default();
    let payload = |m| Payload {
        mass_kg: m,
        ..Payload::default()
    };
    let mut plant = Case::One.plant_settings(&s.params, s.noise);
    plant.payload = payload(from_kg);
    let (m, i) = (
        s.params.loaded_mass_kg(&plant.payload),
        s.params.loaded_inertia_kgm2(&plant.payload),
    );
    plant.disturbance = Disturbance::Constant {
        force_n: f * m,
        torque_nm: f * i,
    };
    let mut rows = Vec::new();
    let step = PayloadStep {
        at_s,
        payload: payload(to_kg),
    };
    run_reso_with_step(
        plant,
        reso_settings(&s),
        &CommandProfile::mpc_like(),
        Some(step),
        Some(&mut rows),
    )
    .unwrap();
    (rows, plant)
}

/// Largest `b / b0` over both channels and every 100 Hz step.
fn worst_ratio(rows: &[TraceRow]) -> f64 {
    rows.iter()
        .flat_map(|r| [r.b[0] / r.b0[0], r.b[1] / r.b0[1]])
        .fold(0.0, f64::max)
}

/// The first time at or after `t` where the command changes (an acceleration starts).
fn first_acceleration_after(rows: &[TraceRow], t: f64) -> f64 {
    rows.windows(2)
        .find(|w| w[1].t_s >= t && w[1].reference != w[0].reference)
        .map(|w| w[1].t_s)
        .expect("the profile accelerates after t")
}

#[test]
fn adaptive_b0_makes_the_reso_payload_invariant() {
    let s = ExperimentSettings::default();
    let t = tune_vehicle_pid(&s).unwrap();
    let pid = [t[0].gains, t[1].gains];
    let p = CommandProfile::mpc_like();
    let c1 = run_case_with_pid(Case::One, &s, &p, pid).unwrap();
    let c2 = run_case_with_pid(Case::Two, &s, &p, pid).unwrap();
    // Measured: RESO case 1 v 0.00270, omega 0.00604; case 2 v 0.00315, omega 0.00697
    // (ratios 1.17 and 1.15; with b0 = 1: 2.51 and 2.04); PID unchanged (4.0x, 3.8x).
    let rv = c2.reso.v.rmse / c1.reso.v.rmse;
    let rw = c2.reso.omega.rmse / c1.reso.omega.rmse;
    assert!(rv <= 1.3 && rw <= 1.3, "ratios {rv} {rw}");
    assert!(c2.pid.v.rmse >= 3.0 * c1.pid.v.rmse);
    assert!(c2.pid.omega.rmse >= 3.0 * c1.pid.omega.rmse);
    assert!(c2.reso.v.rmse <= 0.5 * c2.pid.v.rmse);
    assert!(c2.reso.omega.rmse <= 0.5 * c2.pid.omega.rmse);
    assert!(c1.reso.v.rmse <= 0.0041 && c2.reso.v.rmse <= 0.0048);
    assert!(c1.reso.omega.rmse <= 0.0091 && c2.reso.omega.rmse <= 0.0105);
    // The final estimates (measured 30.5 kg / 1.55 and 122.5 kg / 7.10; true 30 / 1.525
    // and 120 / 7.0).
    for (c, m, i) in [(&c1, 30.0, 1.525), (&c2, 120.0, 7.0)] {
        let [me, ie] = c.reso.estimate.unwrap();
        assert!((me / m - 1.0).abs() <= 0.1, "mass {me} against {m}");
        assert!((ie / i - 1.0).abs() <= 0.15, "inertia {ie} against {i}");
    }
}

#[test]
fn the_mass_estimate_follows_a_payload_step_both_ways() {
    for (from, to) in [(0.0, 90.0), (90.0, 0.0)] {
        // At 3 s the vehicle cruises; the next acceleration starts at 6 s.
        let (rows, plant) = stepped_run(from, to, 3.0, 0.0);
        let params = plant.params;
        let truth = params.loaded_mass_kg(&Payload {
            mass_kg: to,
            ..Payload::default()
        });
        let t_acc = first_acceleration_after(&rows, 3.0);
        let late: Vec<&TraceRow> = rows.iter().filter(|r| r.t_s >= t_acc + 3.0).collect();
        assert!(!late.is_empty());
        for r in &late {
            let e = r.estimate[0] / truth - 1.0;
            assert!(
                e.abs() <= 0.1,
                "{from} -> {to} kg: at {:.2} s the estimate is {:.1} kg against {truth}",
                r.t_s,
                r.estimate[0]
            );
        }
        let worst = worst_ratio(&rows);
        assert!(worst < 1.9, "{from} -> {to} kg: b / b0 reached {worst}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: proptest::test_runner::RngSeed::Fixed(20261225), .. ProptestConfig::default() })]

    /// Payloads 0-90 kg, a step between two of them at any time, constant disturbances up to
    /// 0.2 M and 0.2 I either way: the loop stays stable (velocity errors bounded), b / b0
    /// stays below 1.9 at every step, and the final estimate is within 10 %.
    #[test]
    fn stable_and_within_ten_percent_for_any_payload_step(
        from in 0.0f64..=90.0,
        to in 0.0f64..=90.0,
        at in 2.0f64..20.0,
        f in -0.2f64..=0.2,
    ) {
        let (rows, plant) = stepped_run(from, to, at, f);
        let truth = plant.params.loaded_mass_kg(&Payload { mass_kg: to, ..Payload::default() });
        let worst = worst_ratio(&rows);
        prop_assert!(worst < 1.9, "b / b0 reached {}", worst);
        let err = rows
            .iter()
            .map(|r| (r.velocity[0] - r.reference[0]).abs())
            .fold(0.0, f64::max);
        prop_assert!(err < 0.1, "largest |v - v_r| {}", err);
        let last = rows.last().unwrap();
        prop_assert!(
            (last.estimate[0] / truth - 1.0).abs() <= 0.1,
            "final estimate {} kg against {}", last.estimate[0], truth
        );
        prop_assert!(rows.iter().all(|r| r.u.iter().all(|u| u.is_finite())));
    }
}
