//! No heap allocation in the hierarchy's steps after construction: the
//! [`HierarchyController`]'s 20 Hz and 100 Hz steps (with rejected poses among them), and the
//! simulated hierarchy's tick (controller, plant, noise), under a counting allocator alone in
//! this test binary.

use agv_controllers::control::hierarchy::{
    CommandStatus, HierarchyController, HierarchyControllerSettings, PoseMeasurement,
    VelocityMeasurement, HIGH_TICK_S, LOW_TICKS,
};
use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_runtime::nmpc::unicycle_step;
use agv_sim::faults::Fault;
use agv_sim::hierarchy::{Hierarchy, HierarchySettings};
use agv_sim::load::Load;

#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

// One test: the controller and the simulated hierarchy, on this thread.
#[test]
fn hierarchy_steps_do_not_allocate() {
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).expect("the paper's scenario");
    let reference = &plan.mpc_reference;

    // The controller alone, closed on a unicycle: 300 high-level steps, every 37th pose stale
    // and every 53rd invalid.
    let before = allocations();
    let mut c = HierarchyController::new(HierarchyControllerSettings::default()).unwrap();
    c.set_reference(reference);
    assert!(
        allocations() > before,
        "the counter works: construction allocates"
    );
    let mut z = reference.first().pose();
    let t0 = reference.first().t;
    let (mut during, mut rejected) = (0, 0);
    for k in 0..300 {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let mut m = PoseMeasurement::fresh(t, z);
        if k % 37 == 36 {
            m.stamp_s = t - 1.0;
        }
        m.valid = k % 53 != 52;
        let before = allocations();
        let cmd = c.step_high(&m);
        let mut wheels = [0.0; 2];
        for _ in 0..LOW_TICKS {
            let w = c.step_low(&VelocityMeasurement {
                v_mps: cmd.v_mps,
                omega_radps: cmd.omega_radps,
            });
            wheels = [w.wheels.right, w.wheels.left];
        }
        during += allocations() - before;
        rejected += usize::from(cmd.status == CommandStatus::PoseRejected);
        assert!(wheels.iter().all(|x| x.is_finite()));
        for _ in 0..10 {
            z = unicycle_step(&z, &[cmd.v_mps, cmd.omega_radps], 0.005);
        }
    }
    assert_eq!(during, 0, "allocations in 300 controller steps");
    assert_eq!(rejected, 8 + 5, "stale and invalid poses are rejected");

    // The simulated hierarchy: one solve, five RESO ticks and fifty plant steps a tick.
    let settings = HierarchySettings::with(Load::Case2, 3);
    let mut h = Hierarchy::new(reference, &settings).unwrap();
    let start = h.pose();
    assert_eq!(start, reference.first().pose());
    let n = 400;
    let before = allocations();
    for k in 0..n {
        let out = h.tick(t0 + k as f64 * HIGH_TICK_S);
        assert!(out.torques.iter().flatten().all(|x| x.is_finite()));
    }
    assert_eq!(allocations() - before, 0, "allocations in {n} ticks");
    assert_eq!(h.controller().mpc().stats().ticks, n);
    // 1 kHz: the plant's clock moved by n high-level periods.
    assert!((h.plant().time_s() - n as f64 * HIGH_TICK_S).abs() < 1e-9);
    assert_ne!(h.pose(), start);

    // The supervisor through degraded, stopping and stopped (a 3 s dropout from the 10th
    // second, with the plant): nothing allocated until it resumes (which replans the
    // reference, outside the stopped state's ticks).
    let dropout = Fault::parse("dropout@10,for=3").unwrap();
    let mut h = Hierarchy::with_faults(reference, &settings, &[dropout]).unwrap();
    let before = allocations();
    let mut states = [false; 4];
    for k in 0..(12.9 / HIGH_TICK_S) as usize {
        h.tick(t0 + k as f64 * HIGH_TICK_S);
        states[h.controller().supervisor().state() as usize] = true;
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations through a protective stop"
    );
    assert_eq!(
        states, [true; 4],
        "tracking, degraded, stopping and stopped all visited"
    );

    // The collision monitor (an obstacle sensed, a stop in front of it) and the MPC faults
    // (the QP capped at one iteration, solves discarded): nothing allocated.
    let faults = [
        "obstacle@10",
        "mpc_iteration_cap@2,for=5",
        "mpc_failure@8,ticks=2",
    ]
    .map(|f| Fault::parse(f).unwrap());
    let mut h = Hierarchy::with_faults(reference, &settings, &faults).unwrap();
    let before = allocations();
    for k in 0..(14.0 / HIGH_TICK_S) as usize {
        h.tick(t0 + k as f64 * HIGH_TICK_S);
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations with the collision monitor and the MPC faults"
    );
    assert!(h.controller().needs_route(), "stopped in front of the box");
    assert!(h.controller().mpc().stats().capped > 0);
}
