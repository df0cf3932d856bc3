//! The reference velocity planner (`equ:constraint_new` to `equ:final_T`) on the paper's
//! scenario (A -> B, turn back, -> C on the built-in warehouse) and on A* paths of the shared
//! maps: limits at every sample and at interpolated times, rest at the ends, increasing T*,
//! in-place turns with v = 0, acceleration limits, and T* monotone in the limits.

use crate::common;
use agv_controllers::geometry::wrap_angle;
use agv_controllers::planning::astar;
use agv_controllers::planning::map::{InflatedGrid, OccupancyGrid};
use agv_controllers::planning::velocity::{self, Trajectory, VelocitySettings};
use agv_controllers::planning::warehouse;
use agv_experiments::testing::random_pairs;
use agv_runtime::limits::KinematicLimits;

/// Every property the planner promises; returns the number of in-place turn intervals.
fn check(
    tr: &Trajectory,
    lim: &KinematicLimits,
    set: &VelocitySettings,
    grid: &InflatedGrid,
    tag: &str,
) -> usize {
    tr.check_limits(lim, 1e-12)
        .unwrap_or_else(|e| panic!("{tag}: {e}"));
    let s = tr.samples();
    assert_eq!(
        (s[0].v_ref, s[0].w_ref),
        (0.0, 0.0),
        "{tag}: starts at rest"
    );
    let last = tr.last();
    assert_eq!((last.v_ref, last.w_ref), (0.0, 0.0), "{tag}: stops at rest");
    let mut turns = 0;
    for (i, w) in s.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let dt = b.t - a.t;
        assert!(dt > 0.0, "{tag}: T* increases at {i}");
        assert!(b.s >= a.s);
        let moved = (b.x - a.x).hypot(b.y - a.y);
        if b.s == a.s {
            // In-place turn (or no motion): no linear velocity, turn rate and its rate limited.
            assert!(
                moved == 0.0 && a.v_ref == 0.0 && b.v_ref == 0.0,
                "{tag}: turn at {i} moves"
            );
            assert!(
                ((b.w_ref - a.w_ref) / dt).abs() <= set.angular_accel_radps2 + 1e-9,
                "{tag}: {i}"
            );
            // Heading change equals the integral of the (linear) turn rate.
            assert!(
                (b.theta - a.theta - 0.5 * (a.w_ref + b.w_ref) * dt).abs() < 1e-9,
                "{tag}: {i}"
            );
            turns += 1;
        } else {
            assert!(
                (moved - (b.s - a.s)).abs() < 1e-9,
                "{tag}: arc length at {i}"
            );
            // Constant acceleration between samples: dt = 2 d / (v_a + v_b).
            assert!((dt - 2.0 * (b.s - a.s) / (a.v_ref + b.v_ref)).abs() < 1e-9 * dt.max(1.0));
            let acc = (b.v_ref - a.v_ref) / dt;
            assert!(
                acc <= set.accel_mps2 + 1e-9 && -acc <= set.decel_mps2 + 1e-9,
                "{tag}: accel {acc} at {i}"
            );
            let wacc = (b.w_ref - a.w_ref) / dt;
            if set.limit_drive_angular_accel {
                assert!(
                    wacc.abs() <= set.angular_accel_radps2 + 1e-9,
                    "{tag}: angular accel {wacc} at {i}"
                );
            }
        }
    }
    // Interpolated references stay inside the limits (the limit set is convex).
    let n = 997;
    for k in 0..=n {
        let t = tr.first().t + tr.duration() * k as f64 / n as f64;
        let r = tr.sample_at(t);
        assert!(
            lim.contains(r.v_ref, r.w_ref, 1e-12),
            "{tag}: interpolated at {t}"
        );
    }
    let c = grid.check_polyline(s);
    assert!(c.is_collision_free(), "{tag}: {:?}", c.first_collision);
    turns
}

#[test]
fn paper_scenario_a_to_b_back_to_c() {
    let lim = KinematicLimits::default();
    let set = VelocitySettings::default();
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    let p = warehouse::paper_poses();
    let ab = astar::plan(&grid, p.a, p.b).unwrap();
    let bc = astar::plan(&grid, p.b, p.c).unwrap();
    let mut poses = ab.poses();
    poses.extend(bc.poses());
    let t0 = std::time::Instant::now();
    let (tr, rep) = velocity::plan_with_report(&poses, &lim, &set).unwrap();
    let elapsed = t0.elapsed();
    let turn_intervals = check(&tr, &lim, &set, &grid, "paper");
    assert!(turn_intervals > 0);
    // The paper's planner alone (no drive angular-acceleration slowdown) keeps the rest.
    let paper = VelocitySettings {
        limit_drive_angular_accel: false,
        ..set
    };
    let tr_paper = velocity::plan(&poses, &lim, &paper).unwrap();
    check(&tr_paper, &lim, &paper, &grid, "paper planner");
    assert!(tr_paper.duration() <= tr.duration());
    // Turns: onto the first leg at A, to B's heading, back towards C, to C's heading.
    assert_eq!(rep.drive_segments, 2);
    assert!(rep.turns >= 3, "{rep:?}");
    // The vehicle stops at B with B's heading, and ends at C with C's heading.
    let at_b = tr
        .samples()
        .iter()
        .filter(|s| (s.x - p.b.x).hypot(s.y - p.b.y) < 1e-12)
        .collect::<Vec<_>>();
    assert!(at_b.iter().all(|s| s.v_ref == 0.0));
    assert!(at_b
        .iter()
        .any(|s| wrap_angle(s.theta - p.b.theta).abs() < 1e-9));
    assert!((tr.last().x, tr.last().y) == (p.c.x, p.c.y));
    assert!(wrap_angle(tr.last().theta - p.c.theta).abs() < 1e-9);
    // Slow in the turns, at the speed box on the straights.
    let vmax = tr.samples().iter().map(|s| s.v_ref).fold(0.0, f64::max);
    assert!((vmax - lim.v_max).abs() < 1e-12);
    let slow = tr
        .samples()
        .iter()
        .filter(|s| s.v_ref > 0.0 && s.v_ref < 0.2)
        .count();
    assert!(slow > 0);
    let (acc, wacc) = tr.max_accelerations();
    println!(
        "paper scenario: {:.2} m in {:.2} s, {} samples, {} drive segments, {} turns, max |dv/dt| {acc:.3}, \
         max |dw/dt| {wacc:.3}, heading fit error up to {:.3} rad, planned in {elapsed:?}",
        rep.length_m,
        rep.duration_s,
        tr.len(),
        rep.drive_segments,
        rep.turns,
        rep.max_heading_fit_error_rad
    );
    let mut csv = Vec::new();
    tr.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().next(), Some("t,x,y,theta,s,v_ref,w_ref"));
    assert_eq!(text.lines().count(), tr.len() + 1);
}

#[test]
fn astar_paths_on_shared_maps() {
    let Some(shared) = common::shared_dir_or_skip("astar_paths_on_shared_maps") else {
        return;
    };
    let dir = shared.join("maps");
    let lim = KinematicLimits::default();
    let set = VelocitySettings::default();
    for name in ["warehouse", "depot", "tb3_sandbox"] {
        let grid = OccupancyGrid::load(dir.join(format!("{name}.yaml")))
            .unwrap()
            .inflate(0.3)
            .unwrap();
        let mut planner = astar::Planner::new();
        let (mut total_t, mut total_s) = (0.0, 0.0);
        for (i, (start, goal)) in random_pairs(&grid, 5, 77, 1.0).into_iter().enumerate() {
            let path = planner.plan(&grid, start, goal).unwrap();
            let tr = velocity::plan(&path.poses(), &lim, &set).unwrap();
            check(&tr, &lim, &set, &grid, &format!("{name} {i}"));
            assert!((tr.length_m() - path.length_m).abs() < 1e-6);
            total_t += tr.duration();
            total_s += tr.length_m();
        }
        println!(
            "{name}: 5 A* paths, {total_s:.1} m in {total_t:.1} s, mean {:.3} m/s",
            total_s / total_t
        );
    }
}

/// T* is monotone in every limit for the paper's planner (`vref_con`, the speed box, the
/// turn-rate limit and the acceleration passes are each a pointwise minimum of terms that grow
/// with the limits). The optional drive angular-acceleration slowdown is not a minimum of that
/// kind (lowering one end of an interval can raise its rate of turn-rate change), so for it
/// only the speed and acceleration limits are checked.
#[test]
fn final_time_is_monotone_in_the_limits() {
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    let p = warehouse::paper_poses();
    let poses = astar::plan(&grid, p.a, p.b).unwrap().poses();
    let base = KinematicLimits::default();
    let duration = |lim: KinematicLimits, set: VelocitySettings| {
        velocity::plan(&poses, &lim, &set).unwrap().duration()
    };
    let paper = VelocitySettings {
        limit_drive_angular_accel: false,
        ..VelocitySettings::default()
    };
    for (set, all) in [(paper, true), (VelocitySettings::default(), false)] {
        let mut times = Vec::new();
        let mut last = f64::INFINITY;
        for v_max in [0.1, 0.2, 0.3, 0.4] {
            let d = duration(KinematicLimits { v_max, ..base }, set);
            assert!(d < last, "v_max {v_max}: {d} vs {last}");
            last = d;
            times.push(d);
        }
        let mut last = f64::INFINITY;
        for accel in [0.1, 0.2, 0.4, 0.8] {
            let d = duration(
                base,
                VelocitySettings {
                    accel_mps2: accel,
                    decel_mps2: accel,
                    ..set
                },
            );
            assert!(d < last, "accel {accel}");
            last = d;
        }
        if all {
            let mut last = f64::INFINITY;
            for w_max in [0.1, 0.2, 0.4, 0.8] {
                let d = duration(KinematicLimits { w_max, ..base }, set);
                assert!(d <= last + 1e-9, "w_max {w_max}");
                last = d;
            }
            let mut last = f64::INFINITY;
            for k_vw in [1.6, 0.8, 0.4, 0.0] {
                let d = duration(KinematicLimits { k_vw, ..base }, set);
                assert!(d <= last + 1e-9, "k_vw {k_vw}");
                last = d;
            }
        }
        println!(
            "A->B T* for v_max 0.1 / 0.2 / 0.3 / 0.4 m/s ({}): {:.2} / {:.2} / {:.2} / {:.2} s",
            if all {
                "paper planner"
            } else {
                "with the drive angular-acceleration limit"
            },
            times[0],
            times[1],
            times[2],
            times[3]
        );
    }
    // Along one trajectory T* strictly increases (checked by Trajectory::from_samples too).
    let tr = velocity::plan(&poses, &base, &VelocitySettings::default()).unwrap();
    assert!(tr.samples().windows(2).all(|w| w[1].t > w[0].t));
}

#[test]
fn short_legs_and_repeated_stops_have_finite_times() {
    let lim = KinematicLimits::default();
    let set = VelocitySettings::default();
    let grid = OccupancyGrid::filled(100, 100, 0.05, Default::default(), 0)
        .unwrap()
        .inflate(0.0)
        .unwrap();
    // Tiny steps between stops, turning on the spot at each.
    let poses = [
        [1.0, 1.0, 0.0],
        [1.01, 1.0, 0.0],
        [1.01, 1.0, 1.5],
        [1.01, 1.02, 1.5],
        [1.01, 1.02, -3.0],
        [1.01, 1.02, 3.0],
        [0.9, 1.0, 3.0],
    ];
    let (tr, rep) = velocity::plan_with_report(&poses, &lim, &set).unwrap();
    check(&tr, &lim, &set, &grid, "short");
    assert_eq!(rep.drive_segments, 3);
    // -3.0 -> 3.0 is a 0.28 rad turn the short way round, not 6 rad.
    assert!(tr.duration() < 30.0 && tr.duration().is_finite());
    assert!(tr
        .samples()
        .iter()
        .all(|s| s.v_ref.is_finite() && s.w_ref.is_finite()));
}
