//! Where the time of `smooth_free` on the anchors' path goes: per window SQP and QP
//! iterations and wall time, and the cost of one model update and one QP iteration.
//! `cargo run --release --example prof_smooth`

use agv_controllers::planning::smoothing::{
    anchor_rough_path, path_reference, smooth_free, SmoothingSettings,
};
use agv_controllers::solvers::{paper_input_set, UnicycleFista20};
use agv_runtime::nmpc::{Nmpc, NmpcSettings};
use agv_runtime::solver::WarmStart;
use agv_runtime::solver::{ActiveSetQp, ActiveSetSettings, FistaSettings, LtvQp};
use std::time::Instant;

fn main() {
    let path = anchor_rough_path();
    let sqp_cap: usize = std::env::var("SQP_CAP")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let set = SmoothingSettings {
        max_sqp_iter: sqp_cap,
        ..SmoothingSettings::default()
    };
    let reps = 20;
    if std::env::args().nth(1).as_deref() == Some("map") {
        on_map();
        return;
    }
    if std::env::args().nth(1).as_deref() == Some("loop") {
        // For `perf record`: smooth_free only.
        for _ in 0..500 {
            std::hint::black_box(smooth_free(&path, &set).unwrap());
        }
        return;
    }
    let t0 = Instant::now();
    let mut s = None;
    for _ in 0..reps {
        s = Some(smooth_free(&path, &set).unwrap());
    }
    let s = s.unwrap();
    println!(
        "smooth_free: {:.3} ms per call, sum {:.9}, SQP {:?} = {}, QP {:?} = {}",
        t0.elapsed().as_secs_f64() * 1e3 / reps as f64,
        s.objective_sum(),
        s.window_sqp_iterations,
        s.window_sqp_iterations.iter().sum::<usize>(),
        s.window_qp_iterations,
        s.window_qp_iterations.iter().sum::<usize>()
    );
    // The same windows by hand, instrumented.
    let (refs_all, dt_all) = path_reference(&path, 0.4).unwrap();
    let h = 20;
    let qp = UnicycleFista20::new(
        UnicycleFista20::default_weights(),
        &paper_input_set(h),
        FistaSettings {
            eps_abs: 1e-10,
            max_iter: 20_000,
            measure_time: false,
            ..FistaSettings::default()
        },
    )
    .unwrap();
    let mut nmpc = Nmpc::new(
        qp,
        NmpcSettings {
            max_sqp_iter: 20,
            step_tol: 1e-8,
            exact_hessian: true,
            ..NmpcSettings::default()
        },
    )
    .unwrap();
    let (tot_sqp, tot_qp, tot_t) = windows(&mut nmpc, &refs_all, &dt_all, true);
    println!(
        "FISTA total: {tot_sqp} SQP, {tot_qp} QP iterations, {:.3} ms",
        tot_t * 1e3
    );
    // Unit costs: one model update (condense + scaling + power iteration) and one QP solve.
    let (a, b, c) = {
        let mut a = vec![0.0; 9 * h];
        let mut b = vec![0.0; 6 * h];
        let c = vec![0.0; 3 * h];
        for i in 0..h {
            a[9 * i..9 * i + 9].copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.05, 0.0, 0.0, 1.0]);
            b[6 * i..6 * i + 6].copy_from_slice(&[0.125, 0.0, 0.0, 0.0, 0.0, 0.125]);
        }
        (a, b, c)
    };
    let m = 20000;
    let t_upd = Instant::now();
    for _ in 0..m {
        LtvQp::update_model_flat(nmpc.qp_mut(), &a, &b, &c).unwrap();
    }
    let qp = ActiveSetQp::<3, 2>::new(
        h,
        UnicycleFista20::default_weights(),
        &paper_input_set(h),
        ActiveSetSettings::default(),
    )
    .unwrap();
    let mut asq = Nmpc::new(
        qp,
        NmpcSettings {
            max_sqp_iter: 20,
            step_tol: 1e-8,
            exact_hessian: true,
            ..NmpcSettings::default()
        },
    )
    .unwrap();
    let (s1, q1, t1) = windows(&mut asq, &refs_all, &dt_all, true);
    let t = Instant::now();
    for _ in 0..reps {
        windows(&mut asq, &refs_all, &dt_all, false);
    }
    println!(
        "active set total: {s1} SQP, {q1} QP iterations, {:.3} ms (first), {:.3} ms (mean of {reps})",
        t1 * 1e3,
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    println!(
        "update_model (condense + FISTA prepare): {:.2} us",
        t_upd.elapsed().as_secs_f64() * 1e6 / m as f64
    );
}

fn windows<S: LtvQp<3, 2, Real = f64>>(
    nmpc: &mut Nmpc<S>,
    refs_all: &[[f64; 3]],
    dt_all: &[f64],
    print: bool,
) -> (usize, usize, f64) {
    let h = 20;
    let n = refs_all.len();
    let u_ref: Vec<f64> = (0..h).flat_map(|_| [0.4, 0.0]).collect();
    let (mut k, mut z) = (0usize, refs_all[0]);
    let mut refs = vec![0.0; 3 * h];
    let mut dt = vec![0.0; h];
    let (mut qs, rs, mut ss) = (vec![1.0; h], vec![1.0; h], vec![1.0; h - 1]);
    let (mut tot_sqp, mut tot_qp, mut tot_t) = (0, 0, 0.0);
    while k < n - 1 {
        let hk = h.min(n - 1 - k);
        for i in 0..h {
            refs[3 * i..3 * i + 3].copy_from_slice(&refs_all[(k + 1 + i).min(k + hk)]);
            dt[i] = if i < hk { dt_all[k + i] } else { 0.0 };
            qs[i] = if i < hk { 1.0 } else { 0.0 };
            if i + 1 < h {
                ss[i] = if i + 1 < hk { 1.0 } else { 0.0 };
            }
        }
        nmpc.qp_mut().set_stage_scales(&qs, &rs, &ss).unwrap();
        let t = Instant::now();
        let info = nmpc.solve(&z, &refs, &u_ref, &dt, None, WarmStart::Cold);
        let el = t.elapsed().as_secs_f64();
        if print {
            println!(
                "window k={k:3}: {:?} SQP {:2} QP it {:6} ({:6.0}/SQP) J {:.9} {:.3} ms",
                info.status,
                info.iterations,
                info.qp_iterations,
                info.qp_iterations as f64 / info.iterations as f64,
                info.objective,
                el * 1e3
            );
        }
        tot_sqp += info.iterations;
        tot_qp += info.qp_iterations;
        tot_t += el;
        let keep = if k + hk == n - 1 { hk } else { 10 };
        let zs = nmpc.states();
        z = [zs[3 * keep], zs[3 * keep + 1], zs[3 * keep + 2]];
        k += keep;
    }
    (tot_sqp, tot_qp, tot_t)
}

/// `smooth_on_map` on the paper map's 20 seeded pairs of `tests/smoothing_maps.rs` (twice).
fn on_map() {
    use agv_controllers::planning::astar;
    use agv_controllers::planning::smoothing::{smooth_on_map, SmoothStatus};
    use agv_controllers::planning::warehouse;
    use agv_experiments::testing::random_pairs;
    let grid = warehouse::paper_map()
        .inflate(warehouse::PAPER_INFLATION_M)
        .unwrap();
    let paths: Vec<_> = random_pairs(&grid, 20, 11, 1.0)
        .into_iter()
        .map(|(s, g)| astar::plan(&grid, s, g).unwrap().points)
        .filter(|p| p.len() >= 2)
        .collect();
    let wp: usize = paths.iter().map(|p| p.len()).sum();
    for _ in 0..2 {
        let set = SmoothingSettings::default();
        let t = Instant::now();
        let (mut ok, mut sqp, mut qp) = (0, 0, 0);
        for p in &paths {
            let s = smooth_on_map(p, &grid, &set).unwrap();
            ok += usize::from(s.status != SmoothStatus::OriginalKept);
            sqp += s.window_sqp_iterations.iter().sum::<usize>();
            qp += s.window_qp_iterations.iter().sum::<usize>();
        }
        println!(
            "smooth_on_map, paper map, {} paths, {wp} waypoints: {:.1} ms, {ok} smoothed, {sqp} SQP, {qp} ADMM iterations",
            paths.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
