//! No heap allocation in a control tick after construction: the tracking MPC (plain and
//! lag-aware, both step timings, with a fallback on bad input) and the PID tracker, under a
//! counting allocator.

use agv_controllers::control::pid_tracker::{PidTracker, PidTrackingSettings};
use agv_controllers::control::pose_filter::PoseFilter;
use agv_controllers::control::tracker::Tracker;
use agv_controllers::control::tracking::{StepTiming, TrackingMpc, TrackingSettings};
use agv_controllers::planning::velocity::{self, VelocitySettings};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::nmpc::unicycle_step;
use agv_sim::kinematic::SimSettings;
use agv_sim::noise::LocalisationNoise;

#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

/// An L-shaped reference: 2 m along x, a quarter turn, 1 m along y.
fn reference() -> velocity::Trajectory {
    let mut poses: Vec<[f64; 3]> = (0..=40).map(|i| [0.05 * i as f64, 0.0, 0.0]).collect();
    for i in 1..=20 {
        let a = std::f64::consts::FRAC_PI_2 * i as f64 / 20.0;
        poses.push([2.0 + 0.5 * a.sin(), 0.5 - 0.5 * a.cos(), a]);
    }
    poses.extend((1..=20).map(|i| [2.5, 0.5 + 0.05 * i as f64, std::f64::consts::FRAC_PI_2]));
    velocity::plan(
        &poses,
        &KinematicLimits::default(),
        &VelocitySettings::default(),
    )
    .unwrap()
}

/// Runs `c` closed loop for the trajectory's duration; returns allocations during the ticks.
fn count_ticks(c: &mut dyn Tracker, noise: &mut LocalisationNoise) -> usize {
    let end = c.trajectory().duration() + 1.0;
    let mut z = c.trajectory().first().pose();
    let mut t = 0.0;
    let mut total = 0;
    let mut n = 0;
    while t < end {
        let m = if n == 37 {
            [f64::NAN, 0.0, 0.0]
        } else {
            noise.measure(&z)
        };
        let before = allocations();
        let u = c.tick(t, &m);
        total += allocations() - before;
        for _ in 0..10 {
            z = unicycle_step(&z, &[u.v, u.w], 0.005);
        }
        t += 0.05;
        n += 1;
    }
    total
}

#[test]
fn control_ticks_do_not_allocate() {
    let tr = reference();
    let sim = SimSettings::default();
    let filter = Some(PoseFilter {
        gain: 0.3,
        response: sim.response,
        step_s: 0.005,
    });
    let mut noise = LocalisationNoise::new(0.01, 0.5f64.to_radians(), 3);
    for timing in [StepTiming::Uniform, StepTiming::Waypoints] {
        for (lead_s, pose_filter) in [(0.0, None), (0.1, filter)] {
            let mut c = TrackingMpc::new(
                &tr,
                TrackingSettings {
                    timing,
                    lead_s,
                    pose_filter,
                    ..TrackingSettings::default()
                },
            )
            .unwrap();
            let n = count_ticks(&mut c, &mut noise);
            assert_eq!(
                n,
                0,
                "{timing:?}, lead {lead_s}: {n} allocations in {} ticks",
                c.stats().ticks
            );
            assert!(c.stats().fallbacks >= 1, "the NaN pose is a fallback");
        }
    }
    let mut p = PidTracker::new(
        &tr,
        PidTrackingSettings {
            lead_s: 0.1,
            pose_filter: filter,
            ..PidTrackingSettings::default()
        },
    )
    .unwrap();
    assert_eq!(count_ticks(&mut p, &mut noise), 0);
}
