//! exploratory
use agv_controllers::hierarchy::{run_hierarchy, Load};
use agv_controllers::scenario::{plan_paper, ScenarioSettings};

#[test]
fn explore() {
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).unwrap();
    eprintln!("duration {}", plan.mpc_reference.duration());
    for load in [Load::Payload { mass_kg: 0.0 }, Load::Payload { mass_kg: 60.0 }, Load::Case2] {
        let t0 = std::time::Instant::now();
        let r = run_hierarchy(&plan, load, 1).unwrap();
        eprintln!("{:?} {:?} cross {:?} goals {:?} fb {} viol {} tmax {} nf {} vel {:?} cf {} clr {} time {:?}",
            load, r.position, r.cross_track.max, r.goals.iter().map(|g| (g.position_error_m, g.heading_error_rad, g.reached)).collect::<Vec<_>>(),
            r.fallbacks, r.command_violations, r.max_torque_nm, r.non_finite_torques, r.max_velocity, r.collision_free, r.min_clearance_m, t0.elapsed());
    }
}

#[test]
fn explore_lead() {
    use agv_controllers::hierarchy::{run_hierarchy_with, HierarchySettings};
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).unwrap();
    for lead in [0.0, 0.05, 0.1, 0.15] {
        for load in [Load::Payload { mass_kg: 0.0 }, Load::Case2] {
            let mut s = HierarchySettings::with(load, 1);
            s.tracking.lead_s = lead;
            let r = run_hierarchy_with(&plan, &s).unwrap();
            eprintln!("lead {lead} {:?} {:?}", load, r.position);
        }
    }
    let mut s = HierarchySettings::with(Load::Payload { mass_kg: 0.0 }, 1);
    s.tracking.pose_filter = None;
    eprintln!("nofilter {:?}", run_hierarchy_with(&plan, &s).unwrap().position);
}

#[test]
fn explore_tau() {
    use agv_controllers::hierarchy::{run_hierarchy_with, HierarchySettings};
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).unwrap();
    for tau in [0.01, 0.03, 0.05, 0.1] {
        for load in [Load::Payload { mass_kg: 0.0 }, Load::Payload { mass_kg: 60.0 }, Load::Case2] {
            let mut s = HierarchySettings::with(load, 1);
            s.tracking.lead_s = 0.0;
            if let Some(f) = s.tracking.pose_filter.as_mut() { f.response.time_constant_s = tau; }
            let r = run_hierarchy_with(&plan, &s).unwrap();
            eprintln!("tau {tau} {:?} {:?} goals {}", load, r.position, r.goals_reached());
        }
    }
}
