//! The figures behind the bounds of `tests/sim/hierarchy.rs`: the hierarchy on the paper's
//! scenario at 0 kg, 60 kg and in case 2, seed 1.
//!
//! `cargo run --release --example hierarchy_figures`

use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_sim::hierarchy::run_hierarchy;
use agv_sim::load::Load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plan = plan_paper(&ScenarioSettings::plain().lag_aware())?;
    for load in [
        Load::Payload { mass_kg: 0.0 },
        Load::Payload { mass_kg: 60.0 },
        Load::Case2,
    ] {
        let r = run_hierarchy(&plan, load, 1)?;
        println!(
            "{}: e_max {:.5} e_mean {:.5} e_rmse {:.5} cross_max {:.5} goals {:?} fallbacks {} \
             max_torque {:.3} max_v {:.4} max_w {:.4} clearance {:.3}",
            r.load.name(),
            r.position.max,
            r.position.mean,
            r.position.rmse,
            r.cross_track.max,
            r.goals
                .iter()
                .map(|g| (g.position_error_m, g.heading_error_rad))
                .collect::<Vec<_>>(),
            r.fallbacks,
            r.max_torque_nm,
            r.max_velocity[0],
            r.max_velocity[1],
            r.min_clearance_m,
        );
    }
    Ok(())
}
