//! Table I (`tab:tracking_error`) on the kinematic simulator: the paper's scenario (A to B, back
//! to C) with the three schemes on the same simulator (held 20 Hz commands, 0.1 s velocity lag,
//! rate limits, seeded 1 cm / 0.5 degree localisation noise).
//!
//! `tuned` is the default: the lag-aware trackers with the tuned baselines (MPC + MPC as in
//! `lag_aware`); `plain` the paper's controllers as written.
//!
//! Bounds are 1.5x the figures measured with seed 1 (`agv simulate --seed 1`; the larger of the
//! dev and release profiles, whose floating-point differences change whether the corridor
//! smoothing of leg A-B succeeds), and the paper's MPC + MPC figures (0.028 / 0.008 / 0.011 m)
//! must be beaten.

use agv_controllers::geometry::wrap_angle;
use agv_controllers::planning::route::{LegSmoothing, PlannedRoute};
use agv_controllers::planning::velocity::Trajectory;
use agv_experiments::table1::{plan_paper, run_scheme, ScenarioSettings, Scheme};
use agv_runtime::limits::KinematicLimits;
use agv_sim::kinematic::{RunReport, SimSettings};
use std::sync::OnceLock;

struct Table {
    plan: PlannedRoute,
    lag_aware: Vec<RunReport>,
    plain: Vec<RunReport>,
    /// Scheme b's references, tuned and plain.
    astar_references: [Trajectory; 2],
}

fn table() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| {
        let s = ScenarioSettings::default();
        let plan = plan_paper(&s).expect("the paper's scenario plans");
        let run = |s: &ScenarioSettings| Scheme::ALL.iter().map(|&k| run_scheme(&plan, k, s).unwrap().report).collect::<Vec<_>>();
        let lag_aware = run(&s);
        let plain = run(&ScenarioSettings::plain());
        let astar_references = [&s, &ScenarioSettings::plain()].map(|s| s.reference(&plan, Scheme::AstarMpc).unwrap());
        for (name, rows) in [("tuned", &lag_aware), ("plain", &plain)] {
            for (k, r) in Scheme::ALL.iter().zip(rows) {
                println!(
                    "{name:9} {:9} e_max {:.4} e_mean {:.4} e_rmse {:.4} | cross {:.4} {:.4} {:.4} | goals {} collision-free {} fallbacks {}",
                    k.as_str(), r.position.max, r.position.mean, r.position.rmse, r.cross_track.max, r.cross_track.mean, r.cross_track.rmse,
                    r.goals_reached(), r.collision_free, r.fallbacks
                );
            }
        }
        Table { plan, lag_aware, plain, astar_references }
    })
}

fn report(rows: &[RunReport], s: Scheme) -> &RunReport {
    &rows[Scheme::ALL.iter().position(|&k| k == s).unwrap()]
}

#[test]
fn mpc_mpc_is_best_on_e_max_and_e_rmse() {
    let t = table();
    // Against the tuned baselines e_max and e_rmse (e_mean is within 1e-4 of A* + MPC's, which
    // stops at every corner: the default run's table says when a baseline is better); against
    // the paper's as written, all three.
    for (rows, all) in [(&t.lag_aware, false), (&t.plain, true)] {
        let best = report(rows, Scheme::MpcMpc);
        for other in [Scheme::MpcPid, Scheme::AstarMpc] {
            let o = report(rows, other);
            assert!(
                best.position.max < o.position.max,
                "{other:?}: e_max {} vs {}",
                o.position.max,
                best.position.max
            );
            assert!(
                best.position.rmse < o.position.rmse,
                "{other:?}: e_rmse {} vs {}",
                o.position.rmse,
                best.position.rmse
            );
            assert!(
                !all || best.position.mean < o.position.mean,
                "{other:?}: e_mean {} vs {}",
                o.position.mean,
                best.position.mean
            );
        }
    }
}

#[test]
fn tuned_baselines_reach_every_goal_collision_free() {
    let t = table();
    let best = report(&t.lag_aware, Scheme::MpcMpc).position.max;
    // Measured (seed 1, release): MPC + PID e_max 0.0238 m (2.21x MPC + MPC's 0.0108), A* +
    // MPC 0.0164 m (1.52x).
    for (k, measured) in [(Scheme::MpcPid, 0.0238), (Scheme::AstarMpc, 0.0164)] {
        let r = report(&t.lag_aware, k);
        assert!(r.goals_reached(), "{k:?}: {:?}", r.goals);
        assert!(r.collision_free, "{k:?}: clearance {}", r.min_clearance_m);
        assert!(
            r.min_clearance_m > t.plan.footprint.radius_m(),
            "{k:?}: {}",
            r.min_clearance_m
        );
        assert_eq!((r.fallbacks, r.non_finite_commands), (0, 0), "{k:?}");
        let e = r.position.max;
        assert!(e <= 1.5 * measured, "{k:?}: e_max {e}");
        assert!(
            e <= 2.5 * best,
            "{k:?}: e_max {e} is {:.2}x MPC + MPC's {best}",
            e / best
        );
    }
    // The paper's as written do not: the reason for tuning them.
    let plain_pid = report(&t.plain, Scheme::MpcPid);
    assert!(!plain_pid.goals_reached());
}

#[test]
fn mpc_mpc_beats_the_paper() {
    let r = report(&table().lag_aware, Scheme::MpcMpc);
    // Measured (seed 1): dev 0.0077 / 0.0047 / 0.0051 m, cross-track 0.0077 / 0.0026 / 0.0033;
    // release binary 0.0113 / 0.0048 / 0.0053, cross-track 0.0096 / 0.0028 / 0.0036; release
    // test 0.0107 / 0.0048 / 0.0052, cross-track 0.0104 / 0.0031 / 0.0040.
    let (e_max, e_mean, e_rmse) = (r.position.max, r.position.mean, r.position.rmse);
    assert!(
        e_max < 0.028 && e_mean < 0.008 && e_rmse < 0.011,
        "{e_max} {e_mean} {e_rmse}"
    );
    assert!(
        e_max <= 1.5 * 0.0113 && e_mean <= 1.5 * 0.0048 && e_rmse <= 1.5 * 0.0053,
        "{e_max} {e_mean} {e_rmse}"
    );
    assert!(
        r.cross_track.max <= 1.5 * 0.0104 && r.cross_track.rmse <= 1.5 * 0.0040,
        "{:?}",
        r.cross_track
    );
    assert!(r.goals_reached(), "{:?}", r.goals);
    assert_eq!(r.fallbacks, 0);
    // The paper's controller without the lag-aware additions, on the same simulator. Measured:
    // dev 0.0335 / 0.0169 / 0.0181 m, release 0.0868 / 0.0198 / 0.0242 m (there the reference
    // runs along the diamond's edge at (0.4, 0.25) for a second, leaving no room to correct).
    let p = report(&table().plain, Scheme::MpcMpc);
    let (m, a, q) = (p.position.max, p.position.mean, p.position.rmse);
    assert!(
        m <= 1.5 * 0.0868 && a <= 1.5 * 0.0198 && q <= 1.5 * 0.0242,
        "{m} {a} {q}"
    );
    assert!(p.goals_reached(), "{:?}", p.goals);
}

#[test]
fn every_command_within_the_limits() {
    let lim = KinematicLimits::default();
    let t = table();
    for r in t.lag_aware.iter().chain(&t.plain) {
        assert_eq!((r.limit_violations, r.non_finite_commands), (0, 0));
        for row in &r.log {
            let [v, w] = row.command;
            assert!(v.is_finite() && w.is_finite());
            assert!(
                v >= lim.v_min - 1e-12 && v <= lim.v_max + 1e-12,
                "speed {v} at {}",
                row.t
            );
            assert!(w.abs() <= lim.w_max + 1e-12, "turn rate {w} at {}", row.t);
            assert!(
                v.abs() + lim.k_vw * w.abs() <= lim.v_lim + 1e-12,
                "diamond ({v}, {w}) at {}",
                row.t
            );
        }
    }
    // The references too.
    t.plan.mpc_reference.check_limits(&lim, 1e-9).unwrap();
    for r in &t.astar_references {
        r.check_limits(&lim, 1e-9).unwrap();
    }
}

#[test]
fn driven_path_is_collision_free() {
    let t = table();
    // The smoothed legs are collision-free against the footprint grid (the corridor smoothing
    // when it succeeds, else the checked corridor-free one).
    assert!(
        t.plan
            .smoothing
            .iter()
            .all(|s| *s != LegSmoothing::Original),
        "{:?}",
        t.plan.smoothing
    );
    assert!(t
        .plan
        .footprint
        .check_polyline(&t.plan.smoothed)
        .is_collision_free());
    for rows in [&t.lag_aware, &t.plain] {
        let r = report(rows, Scheme::MpcMpc);
        assert!(r.collision_free, "min clearance {}", r.min_clearance_m);
        assert!(
            r.min_clearance_m > t.plan.footprint.radius_m(),
            "{}",
            r.min_clearance_m
        );
    }
    // Independently: every logged true pose is free in the footprint grid.
    let r = report(&t.lag_aware, Scheme::MpcMpc);
    let xy: Vec<[f64; 2]> = r.log.iter().map(|row| [row.pose[0], row.pose[1]]).collect();
    assert!(t.plan.footprint.check_polyline(&xy).is_collision_free());
}

#[test]
fn goals_are_reached_with_set_headings() {
    let r = report(&table().lag_aware, Scheme::MpcMpc);
    let p = &table().plan.poses;
    assert_eq!(r.goals.len(), 2);
    for (g, want) in r.goals.iter().zip([p[1], p[2]]) {
        assert_eq!(g.goal, want);
        assert!(
            g.position_error_m <= 0.05 && g.heading_error_rad <= 0.05,
            "{g:?}"
        );
    }
    let last = r.log.last().unwrap().pose;
    assert!(
        (last[0] - p[2].x).hypot(last[1] - p[2].y) <= 0.05
            && wrap_angle(last[2] - p[2].theta).abs() <= 0.05,
        "{last:?}"
    );
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let t = table();
    let s = ScenarioSettings::default();
    let again = run_scheme(&t.plan, Scheme::MpcMpc, &s).unwrap().report;
    assert_eq!(&again, report(&t.lag_aware, Scheme::MpcMpc));
    let other = ScenarioSettings {
        sim: SimSettings { seed: 2, ..s.sim },
        ..s
    }
    .lag_aware();
    let r2 = run_scheme(&t.plan, Scheme::MpcMpc, &other).unwrap().report;
    assert_ne!(r2.position, again.position);
    // Another seed still beats the paper.
    assert!(
        r2.position.max < 0.028 && r2.position.mean < 0.008 && r2.position.rmse < 0.011,
        "{:?}",
        r2.position
    );
}
