//! The full hierarchy (issue 4 item 7): tracking MPC at 20 Hz, RESO at 100 Hz, plant at
//! 1 kHz, seeded localisation noise, on the paper's scenario with payloads of 0 and 60 kg and
//! case 2 (payload 3 M0, f_e = 0.2 M, tau_e = 0.2 I).
//!
//! Bounds are 1.5x the figures measured with seed 1 (the same in the dev and release
//! profiles); the paper's experiment (0.071 / 0.019 m at 0 kg, 0.105 / 0.029 m at 60 kg) must
//! be beaten. They hold seed 1 only: e_max depends on the noise draw (the sweep of
//! `the_true_vehicle_stays_inside_its_limits`, seeds 1-4, 0-90 kg: 0.0101 to 0.0129 m). The figures are printed by
//! `cargo run --release --example hierarchy_figures`; the allocation-free
//! tick is checked in `tests/alloc_hierarchy.rs`.

use agv_controllers::control::hierarchy::HIGH_TICK_S;
use agv_controllers::planning::route::PlannedRoute;
use agv_experiments::table1::{plan_paper, ScenarioSettings};
use agv_sim::hierarchy::{run_hierarchy, Hierarchy, HierarchyReport, HierarchySettings};
use agv_sim::load::Load;
use agv_sim::SimError;
use std::sync::OnceLock;

const LOADS: [Load; 3] = [
    Load::Payload { mass_kg: 0.0 },
    Load::Payload { mass_kg: 60.0 },
    Load::Case2,
];

/// Measured with seed 1 (dev profile, the defaults of issue 12: adaptive `b0`, speed limiter,
/// reference at 0.96 of the limits): `[e_max, e_mean, e_rmse]` per load of [`LOADS`].
const MEASURED: [[f64; 3]; 3] = [
    [0.01093, 0.00351, 0.00409],
    [0.01137, 0.00351, 0.00409],
    [0.01182, 0.00351, 0.00408],
];

/// The paper's experiment, `[e_max, e_mean]`, at 0 kg and 60 kg.
const PAPER: [[f64; 2]; 2] = [[0.071, 0.019], [0.105, 0.029]];

struct Runs {
    plan: PlannedRoute,
    reports: Vec<HierarchyReport>,
}

fn runs() -> &'static Runs {
    static R: OnceLock<Runs> = OnceLock::new();
    R.get_or_init(|| {
        let plan = plan_paper(&ScenarioSettings::plain().lag_aware()).expect("scenario plans");
        let reports = LOADS
            .iter()
            .map(|&l| run_hierarchy(&plan, l, 1).expect("hierarchy runs"))
            .collect();
        Runs { plan, reports }
    })
}

#[test]
fn three_runs_finish_and_reach_the_goals() {
    let rs = runs();
    let expected_ticks = ((rs.plan.mpc_reference.duration() + 3.0) / HIGH_TICK_S).ceil() as usize;
    for r in &rs.reports {
        let name = r.load.name();
        assert!(r.ticks >= expected_ticks, "{name}: {} ticks", r.ticks);
        assert_eq!(r.goals.len(), 2, "{name}");
        for g in &r.goals {
            assert!(
                g.reached && g.position_error_m <= 0.05 && g.heading_error_rad <= 0.05,
                "{name}: goal {:?} missed by {} m, {} rad",
                g.goal,
                g.position_error_m,
                g.heading_error_rad
            );
        }
        assert_eq!(r.fallbacks, 0, "{name}: MPC fallbacks");
        assert_eq!(
            r.command_violations, 0,
            "{name}: commands outside the limits"
        );
        assert!(
            r.collision_free,
            "{name}: driven path hits the footprint grid"
        );
    }
}

#[test]
fn wheel_torques_are_finite_and_within_limits() {
    for r in &runs().reports {
        let name = r.load.name();
        assert_eq!(r.non_finite_torques, 0, "{name}");
        assert!(
            r.max_torque_nm.is_finite() && r.max_torque_nm <= r.torque_limit_nm,
            "{name}: {} N m > {} N m",
            r.max_torque_nm,
            r.torque_limit_nm
        );
        // The loads show in the torques: heavier runs need more.
        assert!(r.max_torque_nm > 0.5, "{name}: {} N m", r.max_torque_nm);
    }
    let t: Vec<f64> = runs().reports.iter().map(|r| r.max_torque_nm).collect();
    assert!(t[0] < t[1] && t[1] < t[2], "{t:?}");
}

#[test]
fn errors_are_held_and_beat_the_paper() {
    for (i, r) in runs().reports.iter().enumerate() {
        let name = r.load.name();
        let [m_max, m_mean, m_rmse] = MEASURED[i];
        let e = r.position;
        assert!(
            e.max <= 1.5 * m_max,
            "{name}: e_max {} > 1.5 x {m_max}",
            e.max
        );
        assert!(
            e.mean <= 1.5 * m_mean,
            "{name}: e_mean {} > 1.5 x {m_mean}",
            e.mean
        );
        assert!(
            e.rmse <= 1.5 * m_rmse,
            "{name}: e_rmse {} > 1.5 x {m_rmse}",
            e.rmse
        );
        assert!(
            e.max >= e.rmse && e.rmse >= e.mean && e.mean > 0.0,
            "{name}: {e:?}"
        );
        if i < 2 {
            let [p_max, p_mean] = PAPER[i];
            assert!(e.max < p_max, "{name}: e_max {} >= paper {p_max}", e.max);
            assert!(
                e.mean < p_mean,
                "{name}: e_mean {} >= paper {p_mean}",
                e.mean
            );
        }
    }
}

#[test]
fn same_seed_same_result_other_seed_other_result() {
    let rs = runs();
    let again = run_hierarchy(&rs.plan, LOADS[0], 1).unwrap();
    assert_eq!(again, rs.reports[0]);
    let other = run_hierarchy(&rs.plan, LOADS[0], 2).unwrap();
    assert_ne!(other.position, rs.reports[0].position);
    assert!(other.goals_reached());
}

#[test]
fn bad_settings_are_rejected() {
    let plan = &runs().plan;
    let bad = HierarchySettings {
        position_noise_m: f64::NAN,
        ..HierarchySettings::default()
    };
    let name = |bad: &HierarchySettings| match Hierarchy::new(&plan.mpc_reference, bad) {
        Err(SimError::Setting(b)) => b.name,
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted"),
    };
    assert_eq!(name(&bad), "position_noise_m");
    let bad = HierarchySettings {
        load: Load::Payload { mass_kg: -1.0 },
        ..HierarchySettings::default()
    };
    assert_eq!(name(&bad), "payload.mass_kg");
    let mut bad = HierarchySettings::default();
    bad.controller.reso.k_omega = 0.0;
    assert_eq!(name(&bad), "k_omega");
}

/// The true vehicle inside its limits (issue 12): `|v| <= 1.01 v_max`, `|omega| <= 1.01 w_max`,
/// `|v| + k_vw |omega| <= 1.01 v_lim` at every 1 kHz plant step, in every nominal run (0 kg,
/// 60 kg, case 2 on wheel torques; 0 and 60 kg on motor voltages) and over a sweep of payloads
/// 0-90 kg, f = 0 and 0.2, seeds 1-4. Measured at seed 1 (`cargo run --release
/// --example limiter_study`): at most 0.997 v_max, 0.998 w_max, 0.998 v_lim;
/// without the limiter and the cruise margin up to 1.083, 1.106 and 1.100 (case 2).
#[test]
fn the_true_vehicle_stays_inside_its_limits() {
    let plan = &runs().plan;
    let mut cases: Vec<HierarchySettings> = Vec::new();
    for (load, motors) in [
        (Load::Payload { mass_kg: 0.0 }, false),
        (Load::Payload { mass_kg: 60.0 }, false),
        (Load::Case2, false),
        (Load::Payload { mass_kg: 0.0 }, true),
        (Load::Payload { mass_kg: 60.0 }, true),
    ] {
        let s = HierarchySettings::with(load, 1);
        cases.push(if motors { s.with_motors() } else { s });
    }
    let params = HierarchySettings::default().controller.params;
    for m in [0.0, 30.0, 60.0, 90.0] {
        for f in [0.0, 0.2] {
            for seed in 1..=4 {
                let payload = agv_runtime::vehicle::Payload {
                    mass_kg: m,
                    ..Default::default()
                };
                let load = Load::Custom {
                    mass_kg: m,
                    force_n: f * params.loaded_mass_kg(&payload),
                    torque_nm: f * params.loaded_inertia_kgm2(&payload),
                };
                cases.push(HierarchySettings::with(load, seed));
            }
        }
    }
    for s in &cases {
        let r = agv_sim::hierarchy::run_hierarchy_with(plan, s).unwrap();
        let l = s.controller.tracking.limits;
        let what = format!("{:?} seed {} {:?}", s.load, s.seed, s.controller.actuation);
        assert!(
            r.max_velocity[0] <= 1.01 * l.v_max,
            "{what}: v {}",
            r.max_velocity[0]
        );
        assert!(
            r.max_velocity[1] <= 1.01 * l.w_max,
            "{what}: omega {}",
            r.max_velocity[1]
        );
        assert!(
            r.max_diamond <= 1.01 * l.v_lim,
            "{what}: diamond {}",
            r.max_diamond
        );
        assert!(r.goals_reached() && r.collision_free, "{what}");
    }
}
