//! The hierarchy's nominal runs (0 kg, 60 kg, case 2 on wheel torques; 0 and 60 kg on motor
//! voltages; paper's task, seed 1) with the payload-adaptive `b0` and the speed limiter each
//! off and on: e_max and the true vehicle's peaks at 1 kHz against the limits.
//!
//! `cargo run --release --example limiter_study`

use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_sim::hierarchy::{run_hierarchy_with, HierarchySettings};
use agv_sim::load::Load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plan = plan_paper(&ScenarioSettings::default())?;
    println!("run                      adaptive limiter   e_max    max_v  max_w  max_diamond goals collision_free");
    for (load, motors) in [
        (Load::Payload { mass_kg: 0.0 }, false),
        (Load::Payload { mass_kg: 60.0 }, false),
        (Load::Case2, false),
        (Load::Payload { mass_kg: 0.0 }, true),
        (Load::Payload { mass_kg: 60.0 }, true),
    ] {
        for (adaptive, limiter) in [(false, false), (false, true), (true, false), (true, true)] {
            let mut s = HierarchySettings::with(load, 1);
            if motors {
                s = s.with_motors();
            }
            s.controller.adaptive_b0 = adaptive;
            s.controller.speed_limiter = limiter;
            let r = run_hierarchy_with(&plan, &s)?;
            let l = s.controller.tracking.limits;
            println!(
                "{:<24} {:<8} {:<8} {:.5} {:.4} {:.4} {:.4}       {}  {}   (x limit: {:.3} {:.3} {:.3}) estimate {:?} true {:.1} {:.3}",
                format!("{}{}", load.name(), if motors { " motors" } else { "" }),
                adaptive,
                limiter,
                r.position.max,
                r.max_velocity[0],
                r.max_velocity[1],
                r.max_diamond,
                r.goals_reached(),
                r.collision_free,
                r.max_velocity[0] / l.v_max,
                r.max_velocity[1] / l.w_max,
                r.max_diamond / l.v_lim,
                r.estimate,
                s.plant_settings().params.loaded_mass_kg(&s.plant_settings().payload),
                s.plant_settings().params.loaded_inertia_kgm2(&s.plant_settings().payload),
            );
        }
    }
    Ok(())
}
