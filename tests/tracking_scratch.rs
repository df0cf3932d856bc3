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
    let tk = base.tracking;
    let _ = sqp;
    let tk = base.tracking;
    let _ = sqp;
    let pf = |g: f64| Some(PoseFilter { gain: g, response: agv_controllers::kinematic::VelocityResponse::of(&base.sim), step_s: 0.005 });
    let cases: Vec<(&str, ScenarioSettings)> = vec![
        ("lead0.1", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, ..tk }, ..base }),
        ("lead.1f.5", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, pose_filter: pf(0.5), ..tk }, ..base }),
        ("lead.1f.3", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, pose_filter: pf(0.3), ..tk }, ..base }),
        ("lead.1f.2", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, pose_filter: pf(0.2), ..tk }, ..base }),
        ("lead.1f.1", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, pose_filter: pf(0.1), ..tk }, ..base }),
        ("wp.1f.2", ScenarioSettings { tracking: TrackingSettings { lead_s: 0.1, timing: StepTiming::Waypoints, pose_filter: pf(0.2), ..tk }, ..base }),
    ];
    for (name, s) in cases {
        for sc in Scheme::ALL {
            if sc != Scheme::MpcMpc { continue; }
            let t0 = std::time::Instant::now();
            let r = run_scheme(&plan, sc, &s).unwrap();
            let p = &r.report;
            println!("{name:10} {:9} pos {:.4}/{:.4}/{:.4} cross {:.4}/{:.4}/{:.4} goals {} fb {} viol {} coll_free {} clear {:.3} {:.1}s", sc.as_str(), p.position.max, p.position.mean, p.position.rmse, p.cross_track.max, p.cross_track.mean, p.cross_track.rmse, p.goals_reached(), p.fallbacks, p.limit_violations, p.collision_free, p.min_clearance_m, t0.elapsed().as_secs_f64());
        }
    }
}
