//! Low-level benchmarks: one RESO controller tick (`reso/step`, target <= 50 ns), one PID
//! tick, one RK4 step of the plant (`plant/rk4_step`) and one 100 Hz plant interval
//! (10 RK4 steps); the controller's 20 Hz step with and without the supervisor
//! (`tick/controller`). `cargo bench --bench dynamics`.

use std::hint::black_box;

use agv_controllers::control::pid::{PidSettings, VelocityPid};
use agv_runtime::observer::{ResoController, ResoSettings};
use agv_runtime::vehicle::WheelInput;
use agv_sim::plant::{Disturbance, Plant, PlantSettings, VehicleState};
use criterion::{criterion_group, criterion_main, Criterion};

fn reso(c: &mut Criterion) {
    let mut ctrl = ResoController::new(ResoSettings::default()).unwrap();
    ctrl.set_command(0.3, 0.1).unwrap();
    let mut k = 0u32;
    c.bench_function("reso/step", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            // Vary the measurement so the work is not constant-folded.
            let v = 0.29 + 1e-4 * (k & 15) as f64;
            black_box(ctrl.step(black_box(v), black_box(0.1)))
        })
    });
}

fn pid(c: &mut Criterion) {
    let s = PidSettings::default();
    let mut pid = VelocityPid::new(s, s, 12.0).unwrap();
    c.bench_function("pid/step", |b| {
        b.iter(|| black_box(pid.step(black_box(0.3), black_box(0.1), black_box(0.29), 0.1)))
    });
}

fn plant(c: &mut Criterion) {
    let settings = PlantSettings {
        disturbance: Disturbance::Viscous {
            force_n_per_mps: 2.0,
            torque_nm_per_radps: 0.5,
        },
        ..PlantSettings::default()
    };
    let start = VehicleState {
        v_mps: 0.3,
        omega_radps: 0.1,
        ..VehicleState::default()
    };
    let mut p = Plant::new(settings).unwrap();
    p.set_state(start);
    let input = WheelInput {
        right: 1.0,
        left: 0.8,
    };
    c.bench_function("plant/rk4_step", |b| {
        b.iter(|| {
            p.rk4_step(black_box(input), black_box(0.001));
            black_box(p.state().x_m)
        })
    });
    let mut p = Plant::new(settings).unwrap();
    p.set_state(start);
    c.bench_function("plant/advance_10ms", |b| {
        b.iter(|| {
            p.advance(black_box(input), black_box(0.01));
            black_box(p.state().x_m)
        })
    });
}

/// The controller's 20 Hz step without the plant (`tick/controller`): one MPC solve on a
/// measured pose along the paper's reference, with the supervisor on (the default) and off,
/// in one sitting. The poses are the reference's own (plus a small offset), so the MPC works
/// as in a run and the supervisor stays in `tracking`.
fn tick(c: &mut Criterion) {
    use agv_controllers::control::hierarchy::{
        HierarchyController, HierarchyControllerSettings, PoseMeasurement, HIGH_TICK_S,
    };
    use agv_controllers::control::supervisor::SupervisorSettings;
    use agv_experiments::table1::{plan_paper, ScenarioSettings};
    let plan = plan_paper(&ScenarioSettings::default()).expect("the paper's task plans");
    let tr = plan.mpc_reference;
    let ticks = (tr.duration() / HIGH_TICK_S) as usize;
    for (name, enabled) in [
        ("tick/controller", true),
        ("tick/controller_unsupervised", false),
    ] {
        let settings = HierarchyControllerSettings {
            supervisor: SupervisorSettings {
                enabled,
                ..SupervisorSettings::default()
            },
            ..HierarchyControllerSettings::default()
        };
        let mut ctl = HierarchyController::new(settings).unwrap();
        ctl.set_reference(&tr);
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                let t = tr.first().t + (k % ticks) as f64 * HIGH_TICK_S;
                if k.is_multiple_of(ticks) {
                    ctl.set_reference(&tr);
                }
                let r = tr.sample_at(t);
                k += 1;
                ctl.step_high(&PoseMeasurement::fresh(
                    t,
                    [r.x + 0.005, r.y - 0.003, r.theta],
                ))
            })
        });
    }
}

criterion_group!(benches, reso, pid, plant, tick);
criterion_main!(benches);
