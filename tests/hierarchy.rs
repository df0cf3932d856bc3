//! The full hierarchy (issue 4 item 7): tracking MPC at 20 Hz, RESO at 100 Hz, plant at
//! 1 kHz, seeded localisation noise, on the paper's scenario with payloads of 0 and 60 kg and
//! case 2 (payload 3 M0, f_e = 0.2 M, tau_e = 0.2 I).
//!
//! Bounds are 1.5x the figures measured with seed 1 (the same in the dev and release
//! profiles); the paper's experiment (0.071 / 0.019 m at 0 kg, 0.105 / 0.029 m at 60 kg) must
//! be beaten. They hold seed 1 only: e_max depends on the noise draw (seeds 2-7 gave 0.010 to
//! 0.025 m, e_mean 0.0046 to 0.0057 m, every goal reached).

use agv_controllers::hierarchy::{
    run_hierarchy, Hierarchy, HierarchyReport, HierarchySettings, Load, HIGH_TICK_S, LOW_TICKS,
};
use agv_controllers::scenario::{plan_paper, PlannedScenario, ScenarioSettings};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::OnceLock;

// Allocations counted per thread, so that tests running in parallel do not disturb each other.
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const LOADS: [Load; 3] = [
    Load::Payload { mass_kg: 0.0 },
    Load::Payload { mass_kg: 60.0 },
    Load::Case2,
];

/// Measured with seed 1 (dev profile): `[e_max, e_mean, e_rmse]` per load of [`LOADS`].
const MEASURED: [[f64; 3]; 3] = [
    [0.00999, 0.00487, 0.00533],
    [0.01255, 0.00499, 0.00547],
    [0.01549, 0.00516, 0.00566],
];

/// The paper's experiment, `[e_max, e_mean]`, at 0 kg and 60 kg.
const PAPER: [[f64; 2]; 2] = [[0.071, 0.019], [0.105, 0.029]];

struct Runs {
    plan: PlannedScenario,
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
fn print_figures() {
    for r in &runs().reports {
        eprintln!(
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
fn a_tick_is_one_solve_five_reso_ticks_and_fifty_plant_steps_without_allocation() {
    let rs = runs();
    let settings = HierarchySettings::with(Load::Case2, 3);
    let before = ALLOCS.with(|c| c.get());
    let mut h = Hierarchy::new(&rs.plan.mpc_reference, &settings).unwrap();
    // The counter works: construction allocates.
    assert!(ALLOCS.with(|c| c.get()) > before);
    let t0 = rs.plan.mpc_reference.first().t;
    let start = h.pose();
    assert_eq!(start, rs.plan.mpc_reference.first().pose());
    let mut allocs = 0;
    let n = 400;
    for k in 0..n {
        let t = t0 + k as f64 * HIGH_TICK_S;
        let before = ALLOCS.with(|c| c.get());
        let out = h.tick(t);
        allocs += ALLOCS.with(|c| c.get()) - before;
        assert_eq!(out.torques.len(), LOW_TICKS);
        assert!(out.torques.iter().flatten().all(|x| x.is_finite()));
    }
    assert_eq!(allocs, 0, "allocations in {n} ticks");
    assert_eq!(h.mpc().stats().ticks, n);
    // 1 kHz: the plant's clock moved by n high-level periods.
    assert!((h.plant().time_s() - n as f64 * HIGH_TICK_S).abs() < 1e-9);
    assert_ne!(h.pose(), start);
}

#[test]
fn bad_settings_are_rejected() {
    let plan = &runs().plan;
    let bad = HierarchySettings {
        position_noise_m: f64::NAN,
        ..HierarchySettings::default()
    };
    assert!(Hierarchy::new(&plan.mpc_reference, &bad).is_err());
    let bad = HierarchySettings {
        load: Load::Payload { mass_kg: -1.0 },
        ..HierarchySettings::default()
    };
    assert!(Hierarchy::new(&plan.mpc_reference, &bad).is_err());
}
