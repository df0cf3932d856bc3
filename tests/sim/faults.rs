//! Faults in the loop (issue 11): the supervisor's answer to each fault on the paper's task at
//! 0 kg, and the supervisor on and off giving the same run when nothing goes wrong.

use agv_controllers::control::supervisor::{StopReason, SupervisorSettings, SupervisorState};
use agv_controllers::planning::route::PlannedRoute;
use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_sim::faults::{
    run_with_faults, Fault, FaultKind, FaultRunReport, FaultSpec, Outcome, Wheel,
};
use agv_sim::hierarchy::{run_hierarchy_with, HierarchySettings};
use agv_sim::load::Load;
use std::sync::OnceLock;

fn plan() -> &'static PlannedRoute {
    static PLAN: OnceLock<PlannedRoute> = OnceLock::new();
    PLAN.get_or_init(|| plan_paper(&ScenarioSettings::default()).expect("the paper's task plans"))
}

fn run(fault: &str) -> FaultRunReport {
    let f = Fault::parse(fault).unwrap();
    run_with_faults(plan(), &HierarchySettings::default(), &[f]).unwrap()
}

/// Zero collisions, NaN and commands outside the limits.
fn clean(r: &FaultRunReport, what: &str) {
    assert_eq!(r.collisions, 0, "{what}: {r:?}");
    assert_eq!(r.nan_count, 0, "{what}: {r:?}");
    assert_eq!(r.limit_violations, 0, "{what}: {r:?}");
}

#[test]
fn short_faults_are_ridden_through_to_the_goal() {
    for fault in [
        "dropout@10,for=0.3",
        "stale_pose@10,for=0.3",
        "noise_burst@10,for=1,std=0.05",
        "payload_step@10,kg=90",
        "force_step@10,n=20",
        "impulse@10,for=0.1,n=100",
        "weak_motor@10,fraction=0.5",
        "wheel_slip@10,for=1",
        "tick_jitter@10,ms=40",
        "mpc_iteration_cap@10,iterations=1",
        "mpc_failure@10,ticks=2",
    ] {
        let r = run(fault);
        assert_eq!(r.outcome, Outcome::GoalReached, "{fault}: {r:?}");
        assert!(
            !r.events.iter().any(|e| e.to == SupervisorState::Stopping),
            "{fault}: no stop: {:?}",
            r.events
        );
        assert!(r.e_max <= 0.05, "{fault}: e_max {}", r.e_max);
        clean(&r, fault);
    }
}

#[test]
fn long_pose_faults_stop_within_the_limits_and_resume_when_the_pose_returns() {
    for (fault, reason) in [
        ("dropout@10,for=2", StopReason::PoseLost),
        ("nan_pose@10,for=1", StopReason::PoseLost),
        ("jump@10,for=1,m=0.5,rad=0.2", StopReason::TrackingError),
        ("mpc_failure@10,ticks=10", StopReason::MpcFailures),
    ] {
        let r = run(fault);
        assert_eq!(r.outcome, Outcome::GoalReached, "{fault}: {r:?}");
        assert_eq!(r.stop_reason, reason, "{fault}");
        let states: Vec<SupervisorState> = r.events.iter().map(|e| e.to).collect();
        assert!(
            states.windows(3).any(|w| w
                == [
                    SupervisorState::Stopping,
                    SupervisorState::Stopped,
                    SupervisorState::Tracking
                ]),
            "{fault}: {:?}",
            r.events
        );
        assert!(
            r.e_max <= 0.05,
            "{fault}: e_max {} after the return",
            r.e_max
        );
        assert!(r.max_decel <= 0.5, "{fault}: deceleration {}", r.max_decel);
        clean(&r, fault);
    }
}

#[test]
fn an_obstacle_stops_the_vehicle_before_it_and_the_route_goes_round_it() {
    let r = run("obstacle@10,m=2,size=0.4");
    assert_eq!(r.outcome, Outcome::GoalReached, "{r:?}");
    assert_eq!(r.stop_reason, StopReason::Obstacle);
    let stop = r.stop_clearance_m.expect("a stop for the obstacle");
    assert!(stop >= 0.3, "stopped {stop} m before the box");
    assert_eq!(r.replans, 1);
    assert!(r.e_max <= 0.05, "e_max {} after the return", r.e_max);
    assert!(r.max_decel <= 0.5, "deceleration {}", r.max_decel);
    clean(&r, "obstacle");
    // Nearer (its near face 1 m ahead), and where the path turns back at B beside the vehicle:
    // still stopped 0.3 m before it, and round it.
    for fault in ["obstacle@10,m=1.2,size=0.4", "obstacle@50"] {
        let r = run(fault);
        assert_eq!(r.outcome, Outcome::GoalReached, "{fault}: {r:?}");
        assert!(r.stop_clearance_m.unwrap() >= 0.3, "{fault}: {r:?}");
        clean(&r, fault);
    }
    // A wall across the whole map: no way round, the vehicle stays stopped before it.
    let r = run("obstacle@10,m=2,size=0.4,across=100");
    assert_eq!(r.outcome, Outcome::ProtectiveStop, "{r:?}");
    assert_eq!(r.stop_reason, StopReason::Obstacle);
    assert!(r.stop_clearance_m.unwrap() >= 0.3);
    assert_eq!(r.replans, 1);
    clean(&r, "obstacle_blocking");
}

#[test]
fn without_the_supervisor_the_obstacle_is_hit() {
    let f = Fault::parse("obstacle@10").unwrap();
    let mut off = HierarchySettings::default();
    off.controller.supervisor.enabled = false;
    let r = run_with_faults(plan(), &off, &[f]).unwrap();
    assert!(r.collisions > 0, "{r:?}");
    assert_eq!(r.replans, 0);
}

#[test]
fn a_stuck_motor_ends_in_a_protective_stop_that_holds_the_translation() {
    let f = Fault::parse("stuck_motor@10,wheel=right").unwrap();
    for load in [Load::Payload { mass_kg: 0.0 }, Load::Case2] {
        let r = run_with_faults(plan(), &HierarchySettings::with(load, 1), &[f]).unwrap();
        assert_eq!(r.outcome, Outcome::ProtectiveStop, "{load:?}: {r:?}");
        assert_eq!(r.stop_reason, StopReason::MotorFault, "{load:?}");
        assert!(r.max_decel <= 0.5, "{load:?}: deceleration {}", r.max_decel);
        clean(&r, "stuck_motor");
    }
}

#[test]
fn without_faults_the_supervisor_changes_nothing() {
    for load in [Load::Payload { mass_kg: 0.0 }, Load::Case2] {
        let on = HierarchySettings::with(load, 1);
        let mut off = on;
        off.controller.supervisor = SupervisorSettings {
            enabled: false,
            ..SupervisorSettings::default()
        };
        let a = run_hierarchy_with(plan(), &on).unwrap();
        let b = run_hierarchy_with(plan(), &off).unwrap();
        assert_eq!(a.log, b.log, "{load:?}");
        let quiet = run_with_faults(plan(), &on, &[]).unwrap();
        assert!(quiet.events.is_empty(), "{:?}", quiet.events);
        assert_eq!(quiet.outcome, Outcome::GoalReached);
    }
}

#[test]
fn faults_are_parsed_and_bad_ones_named_with_the_range() {
    let f = Fault::parse("jump@12.5,for=1,m=0.4,rad=-0.1").unwrap();
    assert_eq!(f.kind(), FaultKind::Jump);
    assert_eq!([f.at_s, f.duration_s], [12.5, 1.0]);
    assert_eq!(f.spec, FaultSpec::Jump { m: 0.4, rad: -0.1 });
    assert_eq!(
        Fault::parse("stuck_motor@3,wheel=left").unwrap().spec,
        FaultSpec::StuckMotor { wheel: Wheel::Left }
    );
    // `ticks` sets an mpc_failure's duration; a `for` that agrees may stand beside it.
    let m = Fault::parse("mpc_failure@1,ticks=3").unwrap();
    assert_eq!(m.spec, FaultSpec::MpcFailure { ticks: 3 });
    assert!((m.duration_s - 0.15).abs() < 1e-12, "{}", m.duration_s);
    assert!(Fault::parse("mpc_failure@1,for=0.15,ticks=3").is_ok());
    // Every kind's text reads back to the same fault.
    for kind in FaultKind::ALL {
        let f = Fault::new(kind, 3.0);
        assert_eq!(Fault::parse(&f.text()).unwrap(), f, "{}", f.text());
    }
    let o = Fault::parse("obstacle@4,size=0.6").unwrap();
    assert_eq!(
        o.spec,
        FaultSpec::Obstacle {
            m: 2.0,
            size: 0.6,
            across: 0.6
        },
        "across follows size"
    );
    for (bad, says) in [
        ("dropout", "KIND@T"),
        ("melt@3", "unknown kind"),
        ("dropout@nan", "not a finite number"),
        ("dropout@-1", "allowed 0 <= T"),
        ("dropout@1,for=0", "allowed 0 < for"),
        ("jump@1,kg=3", "unknown key `kg`"),
        ("weak_motor@1,fraction=2", "allowed 0 <= fraction <= 1"),
        ("stuck_motor@1,wheel=middle", "right or left"),
        ("tick_jitter@1,ms=400", "allowed 0 <= ms <= 40"),
        ("mpc_failure@1,for=1", "lasts `ticks`"),
        ("mpc_failure@1,ticks=3,for=1", "lasts `ticks`"),
        ("mpc_failure@1,ticks=1.5", "a whole number"),
        (
            "mpc_iteration_cap@1,iterations=0",
            "allowed 1 <= iterations",
        ),
        ("obstacle@1,m=0.5", "allowed 1 <= m"),
        ("obstacle@1,across=1000", "allowed 0.05 <= across"),
        ("obstacle@1,m=1.5,size=2", "near face"),
    ] {
        let e = Fault::parse(bad).unwrap_err().to_string();
        assert!(e.contains(says), "{bad}: {e}");
    }
}
