use agv_controllers::scenario::*;
use agv_controllers::kinematic::SimSettings;
use agv_controllers::tracking::*;
use agv_runtime::nmpc::{NmpcMode, NmpcSettings};
#[test]
fn scratch() {
    let base = ScenarioSettings::default();
    let t0 = std::time::Instant::now();
    let plan = plan_paper(&base).unwrap();
    println!("plan {:?} {:?} {:.1}s", plan.smoothing, plan.smoothing_status, t0.elapsed().as_secs_f64());
    let sqp = NmpcSettings { mode: NmpcMode::Sqp, max_sqp_iter: 3, step_tol: 1e-6, ..NmpcSettings::default() };
    let cases: Vec<(&str, ScenarioSettings)> = vec![
        ("default", base),
        ("nonoise", ScenarioSettings { sim: SimSettings { position_noise_m: 0.0, heading_noise_rad: 0.0, ..base.sim }, ..base }),
        ("nolag", ScenarioSettings { sim: SimSettings { time_constant_s: 1e-6, accel_mps2: 1e6, angular_accel_radps2: 1e6, ..base.sim }, ..base }),
        ("waypoints", ScenarioSettings { tracking: TrackingSettings { timing: StepTiming::Waypoints, ..base.tracking }, ..base }),
        ("sqp3", ScenarioSettings { tracking: TrackingSettings { nmpc: sqp, ..base.tracking }, ..base }),
    ];
    for (name, s) in cases {
        for sc in Scheme::ALL {
            if name != "default" && sc != Scheme::MpcMpc { continue; }
            let t0 = std::time::Instant::now();
            let r = run_scheme(&plan, sc, &s).unwrap();
            let p = &r.report;
            println!("{name:10} {:9} pos {:.4}/{:.4}/{:.4} cross {:.4}/{:.4}/{:.4} goals {} fb {} viol {} coll_free {} clear {:.3} {:.1}s", sc.as_str(), p.position.max, p.position.mean, p.position.rmse, p.cross_track.max, p.cross_track.mean, p.cross_track.rmse, p.goals_reached(), p.fallbacks, p.limit_violations, p.collision_free, p.min_clearance_m, t0.elapsed().as_secs_f64());
        }
    }
}
