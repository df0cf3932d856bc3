//! No allocation in a RESO step, a PID step or a plant step: a counting global allocator,
//! alone in this test binary.

use agv_controllers::control::pid::{PidSettings, VelocityPid};
use agv_runtime::observer::{ResoController, ResoSettings};
use agv_runtime::vehicle::WheelInput;
use agv_sim::plant::{NoiseSettings, Plant, PlantSettings};

#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

#[test]
fn reso_pid_and_plant_steps_do_not_allocate() {
    let mut reso = ResoController::new(ResoSettings::default()).unwrap();
    let s = PidSettings::default();
    let mut pid = VelocityPid::new(s, s, 12.0).unwrap();
    let mut plant = Plant::new(PlantSettings {
        noise: NoiseSettings {
            v_std_mps: 0.001,
            omega_std_radps: 0.003,
            seed: 1,
        },
        ..PlantSettings::default()
    })
    .unwrap();

    let before = allocations();
    let mut acc = 0.0;
    for k in 0..2000 {
        if k % 5 == 0 {
            reso.set_command(0.3, 0.1 * (k as f64 * 0.01).sin())
                .unwrap();
        }
        let m = plant.measure();
        let v = if k == 700 { f64::NAN } else { m.v_mps };
        let out = reso.step(v, m.omega_radps);
        let p = pid.step(0.3, 0.1, v, m.omega_radps);
        acc += p.u_v;
        plant.advance(
            WheelInput {
                right: out.right,
                left: out.left,
            },
            0.01,
        );
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(
        after - before,
        0,
        "steps allocated {} times",
        after - before
    );
}
