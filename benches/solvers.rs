//! Engine benchmarks on the anchors' tracking QP (`../shared/anchors/common.py`, condensed at
//! H = 10, 20, 40, 80 by `agv_experiments::testing::tracking_qp`; at H = 20 it is
//! `qp_data.json`'s QP), without and with 4 corridor rows per predicted state (`_corridor`):
//!
//! * `qp/dual_cold/H*`: the dual active set from an empty working set, the factor of P cached
//!   (DAQP's own timer: `update(sense=0)` + `solve()`);
//! * `qp/dual_hot/H*`: the same QP again from its previous working set (DAQP's hot solve);
//! * `qp/dual_newp/H*`: a new P (its factor, and the corridor rows) + a cold solve: what every
//!   real-time tick pays (DAQP's `daqp.solve`, set-up + solve);
//! * `qp/dual_warm/H20`: factor + solve along the 400 RTI QPs of the tracking MPC on the
//!   paper's scenario (`testing::tracking_sequence`), each from the previous working set;
//! * `qp/active_set/H*`, `qp/fista/H*`, `qp/admm/H*`: the other solvers on the same QPs
//!   (P's set-up cached), `setup/{fista,admm}/H*` their set-ups;
//! * `clarabel/H*`, `osqp/H*` (feature `osqp`): the same QPs in process, solve only and
//!   `*_setup/H*` set-up + solve;
//! * `nmpc/rti/H20`: one real-time-iteration tick (linearise + condense + factor + solve) on
//!   the generated dual solver along a closed loop, and its parts `tick/{linearise,condense,
//!   factor,solve}/H20`; `nmpc/tracking/H*`: the NMPC by SQP to IPOPT's optimum;
//!   `condense/H*`: condensing alone.
//!
//! Every timed configuration prints its accuracy once (objective against Clarabel at 1e-9,
//! `max |U - U_dual|`, iterations); the tick and the sequence print p99, maximum and the most
//! iterations from a separate timed pass.

#[path = "../tests/common/clarabel_dense.rs"]
mod clarabel_dense;

use agv_controllers::solvers::{
    paper_input_set, realtime_admm_settings, realtime_dual_settings, realtime_fista_settings,
};
use agv_experiments::testing::{tracking_qp, tracking_sequence, TrackingFixture};
use agv_runtime::nmpc::{unicycle_step, Nmpc, NmpcMode, NmpcSettings};
use agv_runtime::solver::dual::{DualLayout, DualQp, DualSettings, Status};
use agv_runtime::solver::{
    ActiveSetQp, ActiveSetSettings, AdmmQp, Condenser, DenseQp, FistaQp, InputSet, LtvQp,
    WarmStart, Weights,
};
use criterion::{criterion_group, criterion_main, Criterion};
use mpc_codegen::condensed_mpc;
use std::hint::black_box;
use std::time::{Duration, Instant};

#[condensed_mpc(states = 3, inputs = 2, horizon = 10, solver = dual, input_rows = 2, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
struct Dual10;
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual, input_rows = 2, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
struct Dual20;
#[condensed_mpc(states = 3, inputs = 2, horizon = 40, solver = dual, input_rows = 2, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
struct Dual40;
#[condensed_mpc(states = 3, inputs = 2, horizon = 80, solver = dual, input_rows = 2, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
struct Dual80;

type Solver = DualQp<f64, Vec<f64>, Vec<u16>>;

/// A dense QP split as the dual takes it: the first `2 h` rows of G are the input rows
/// (`dense_qp` writes them first, stage after stage), the rest dense rows.
struct Split {
    name: String,
    h: usize,
    d: DenseQp,
    g: Vec<f64>,
    hin: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Split {
    fn new(name: String, h: usize, d: DenseQp) -> Self {
        let ni = 2 * h;
        let g = (0..ni)
            .flat_map(|r| [d.g[r][2 * (r / 2)], d.g[r][2 * (r / 2) + 1]])
            .collect();
        let a = d.g[ni..].iter().flatten().copied().collect();
        Self {
            name,
            h,
            hin: d.h[..ni].to_vec(),
            b: d.h[ni..].to_vec(),
            g,
            a,
            d,
        }
    }

    fn solver(&self) -> Solver {
        let lay = DualLayout::new(2, self.h, 2, self.b.len());
        let mut s = DualQp::new(
            lay,
            DualSettings::default(),
            vec![0.0; lay.real_len()],
            vec![0; lay.index_len()],
        )
        .unwrap();
        s.set_input_rows(&self.g).unwrap();
        s.set_dense_rows(&self.a).unwrap();
        s.set_hessian(&self.d.p).unwrap();
        s
    }

    fn solve(
        &self,
        s: &mut Solver,
        start: WarmStart<'_, f64>,
    ) -> agv_runtime::solver::dual::Info<f64> {
        s.solve(&self.d.q, &self.d.lb, &self.d.ub, &self.hin, &self.b, start)
    }
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Clarabel (tolerances 1e-9, its default iteration cap) on a dense QP, set up once.
fn clarabel_for(d: &DenseQp) -> clarabel::solver::DefaultSolver<f64> {
    clarabel_dense::clarabel_solver(
        d,
        clarabel::solver::DefaultSettings::<f64>::default().max_iter,
    )
}

fn bench_dual(c: &mut Criterion, sp: &Split) {
    use clarabel::solver::IPSolver;
    let mut s = sp.solver();
    let info = sp.solve(&mut s, WarmStart::Cold);
    assert_eq!(info.status, Status::Solved, "{}", sp.name);
    let u = s.solution().to_vec();
    let kkt = s
        .kkt_residual(&sp.d.q, &sp.d.lb, &sp.d.ub, &sp.hin, &sp.b)
        .max_scaled();
    let mut cl = clarabel_for(&sp.d);
    cl.solve();
    let j = info.objective + sp.d.c0;
    let jc = cl.solution.obj_val + sp.d.c0;
    let hot = sp.solve(&mut s, WarmStart::Previous);
    eprintln!(
        "accuracy qp/dual/{}: {} iterations cold, {} hot, J = {j:.12} (Clarabel {jc:.12}, difference {:.1e}), KKT certificate {kkt:.1e}, max|U - U_Clarabel| {:.1e}",
        sp.name,
        info.iterations,
        hot.iterations,
        j - jc,
        max_err(&u, &cl.solution.x)
    );
    c.bench_function(&format!("qp/dual_cold/{}", sp.name), |b| {
        b.iter(|| black_box(sp.solve(&mut s, WarmStart::Cold)))
    });
    c.bench_function(&format!("qp/dual_hot/{}", sp.name), |b| {
        b.iter(|| black_box(sp.solve(&mut s, WarmStart::Previous)))
    });
    c.bench_function(&format!("qp/dual_newp/{}", sp.name), |b| {
        b.iter(|| {
            s.set_hessian(black_box(&sp.d.p)).unwrap();
            if !sp.a.is_empty() {
                s.set_dense_rows(black_box(&sp.a)).unwrap();
            }
            black_box(sp.solve(&mut s, WarmStart::Cold))
        })
    });
    // Clarabel, like with like: solve only (its set-up cached) and set-up + solve.
    c.bench_function(&format!("clarabel/{}", sp.name), |b| b.iter(|| cl.solve()));
    c.bench_function(&format!("clarabel_setup/{}", sp.name), |b| {
        b.iter(|| {
            let mut cl = clarabel_for(black_box(&sp.d));
            cl.solve();
            black_box(cl.solution.obj_val)
        })
    });
    #[cfg(feature = "osqp")]
    bench_osqp(c, sp, &u);
}

#[cfg(feature = "osqp")]
fn bench_osqp(c: &mut Criterion, sp: &Split, u_dual: &[f64]) {
    use osqp::{CscMatrix, Problem, Settings};
    let d = &sp.d;
    let n = d.n;
    let pd: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| d.p[j * n + i]).collect())
        .collect();
    let mut ad = vec![vec![0.0; n]; n + d.g.len()];
    let (mut l, mut u) = (vec![], vec![]);
    for j in 0..n {
        ad[j][j] = 1.0;
        l.push(d.lb[j]);
        u.push(d.ub[j]);
    }
    for (r, (g, &h)) in d.g.iter().zip(&d.h).enumerate() {
        ad[n + r].copy_from_slice(g);
        l.push(f64::NEG_INFINITY);
        u.push(h);
    }
    let settings = Settings::default()
        .eps_abs(1e-6)
        .eps_rel(1e-6)
        .polish(true)
        .verbose(false);
    let make = || {
        Problem::new(
            CscMatrix::from(&pd).into_upper_tri(),
            &d.q,
            CscMatrix::from(&ad),
            &l,
            &u,
            &settings,
        )
        .expect("osqp setup")
    };
    let mut prob = make();
    let x = prob.solve().x().map(|x| x.to_vec()).unwrap_or_default();
    eprintln!(
        "accuracy osqp/{}: max|U - U_dual| = {:.2e}",
        sp.name,
        max_err(&x, u_dual)
    );
    c.bench_function(&format!("osqp/{}", sp.name), |b| {
        b.iter(|| black_box(prob.solve().iter()))
    });
    c.bench_function(&format!("osqp_setup/{}", sp.name), |b| {
        b.iter(|| {
            let mut p = make();
            black_box(p.solve().iter())
        })
    });
}

/// The other solvers on the corridor-free QPs: the QP loaded once (set-up cached), cold
/// solves; their set-ups apart.
fn bench_others(c: &mut Criterion, sp: &Split) {
    let h = sp.h;
    let set: InputSet<2> = paper_input_set(h);
    let w = Weights::<3, 2>::diagonal([1.0; 3], [1.0; 2], [0.0; 2]);
    let mut dual = sp.solver();
    let _ = sp.solve(&mut dual, WarmStart::Cold);
    let u_star = dual.solution().to_vec();
    let u_ref: Vec<f64> = (0..h).flat_map(|_| [0.4, 0.25]).collect();
    let (p, q, c0) = (&sp.d.p, &sp.d.q, sp.d.c0);
    let mut asq = ActiveSetQp::<3, 2>::new(h, w, &set, ActiveSetSettings::default()).unwrap();
    asq.load_qp(p, q, c0).unwrap();
    let mut fq = FistaQp::<3, 2>::new(h, w, &set, realtime_fista_settings()).unwrap();
    fq.load_qp(p, q, c0).unwrap();
    let mut aq = AdmmQp::<3, 2>::new(h, w, &set, realtime_admm_settings()).unwrap();
    aq.load_qp(p, q, c0).unwrap();
    let ia = asq.solve_qp(WarmStart::Given(&u_ref));
    let ifi = fq.solve_qp(WarmStart::Given(&u_ref));
    let iad = aq.solve_qp(WarmStart::Given(&u_ref));
    eprintln!(
        "accuracy qp/{{active_set,fista,admm}}/{}: {} / {} / {} iterations, max|U - U_dual| {:.1e} / {:.1e} / {:.1e}",
        sp.name,
        ia.iterations,
        ifi.iterations,
        iad.iterations,
        max_err(asq.solution_flat(), &u_star),
        max_err(fq.solution_flat(), &u_star),
        max_err(aq.solution_flat(), &u_star)
    );
    c.bench_function(&format!("qp/active_set/{}", sp.name), |b| {
        b.iter(|| black_box(asq.solve_qp(WarmStart::Given(black_box(&u_ref)))))
    });
    c.bench_function(&format!("qp/fista/{}", sp.name), |b| {
        b.iter(|| black_box(fq.solve_qp(WarmStart::Given(black_box(&u_ref)))))
    });
    c.bench_function(&format!("qp/admm/{}", sp.name), |b| {
        b.iter(|| black_box(aq.solve_qp(WarmStart::Given(black_box(&u_ref)))))
    });
    c.bench_function(&format!("setup/fista/{}", sp.name), |b| {
        b.iter(|| fq.load_qp(black_box(p), q, c0).unwrap())
    });
    c.bench_function(&format!("setup/admm/{}", sp.name), |b| {
        b.iter(|| aq.load_qp(black_box(p), q, c0).unwrap())
    });
}

/// Percentiles of per-call times (us): (p50, p99, max).
fn percentiles(mut t: Vec<f64>) -> (f64, f64, f64) {
    t.sort_by(f64::total_cmp);
    let at = |f: f64| t[((t.len() - 1) as f64 * f).round() as usize];
    (at(0.5), at(0.99), t[t.len() - 1])
}

/// Factor + solve along the tracking MPC's RTI sequence, each QP from the previous working
/// set (the previous tick's, re-added under the new factor).
fn bench_sequence(c: &mut Criterion) {
    let seq: Vec<Split> = tracking_sequence(400, 100)
        .into_iter()
        .enumerate()
        .map(|(k, d)| Split::new(format!("seq{k}"), 20, d))
        .collect();
    let mut s = seq[0].solver();
    let step = |s: &mut Solver, sp: &Split| {
        s.set_hessian(&sp.d.p).unwrap();
        sp.solve(s, WarmStart::Previous)
    };
    let (mut times, mut most, mut total) = (Vec::new(), 0, 0);
    for _ in 0..5 {
        for sp in &seq {
            let t0 = Instant::now();
            let info = step(&mut s, sp);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            assert_eq!(info.status, Status::Solved);
            most = most.max(info.iterations);
            total += info.iterations;
        }
    }
    // Against cold solves of the same QPs.
    let mut worst: f64 = 0.0;
    let mut cold = seq[0].solver();
    for sp in &seq {
        let _ = step(&mut s, sp);
        cold.set_hessian(&sp.d.p).unwrap();
        let _ = sp.solve(&mut cold, WarmStart::Cold);
        worst = worst.max(max_err(s.solution(), cold.solution()));
    }
    let (p50, p99, max) = percentiles(times);
    eprintln!(
        "qp/dual_warm/H20 over {} QPs: p50 {p50:.2} us, p99 {p99:.2} us, max {max:.2} us; iterations mean {:.2}, most {most}; max|U - U_cold| {worst:.1e}",
        seq.len(),
        total as f64 / (5 * seq.len()) as f64
    );
    let mut k = 0;
    c.bench_function("qp/dual_warm/H20", |b| {
        b.iter(|| {
            let info = step(&mut s, &seq[k]);
            k = (k + 1) % seq.len();
            black_box(info)
        })
    });
}

/// One real-time-iteration tick along a closed loop on the anchors' arc, its parts, and the
/// NMPC to convergence at every horizon.
fn bench_tick(c: &mut Criterion) {
    let h = 20;
    let steps = 100;
    let fx = TrackingFixture::new(h, steps + 1);
    let dt = vec![fx.dt; h];
    let u_ref = fx.u_ref();
    let refs: Vec<Vec<f64>> = (0..steps).map(|k| fx.refs(k)).collect();
    let mut rti = Nmpc::new(
        Dual20::new(
            Dual20::default_weights(),
            &paper_input_set(h),
            realtime_dual_settings(),
        )
        .unwrap(),
        NmpcSettings {
            mode: NmpcMode::RealTimeIteration,
            ..NmpcSettings::default()
        },
    )
    .unwrap();
    let mut z = fx.z0;
    let mut k = 0;
    let mut tick = |rti: &mut Nmpc<Dual20>| {
        let info = rti.solve(&z, &refs[k], &u_ref, &dt, None, WarmStart::Shifted);
        z = unicycle_step(&z, &[rti.inputs()[0], rti.inputs()[1]], fx.dt);
        k += 1;
        if k == steps {
            k = 0;
            z = fx.z0;
        }
        info
    };
    let (mut times, mut most) = (Vec::new(), 0);
    for _ in 0..20 * steps {
        let t0 = Instant::now();
        let info = tick(&mut rti);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        most = most.max(info.qp_iterations);
    }
    let (p50, p99, max) = percentiles(times);
    eprintln!(
        "nmpc/rti/H20 over {} ticks: p50 {p50:.2} us, p99 {p99:.2} us, max {max:.2} us, most QP iterations {most}",
        20 * steps
    );
    c.bench_function("nmpc/rti/H20", |b| b.iter(|| black_box(tick(&mut rti))));
    // The tick's parts on one tick's data.
    let (a, bm, cc) = fx.linearised(0);
    c.bench_function("tick/linearise/H20", |b| {
        b.iter(|| black_box(fx.linearised(black_box(0))))
    });
    let mut cd = Condenser::<3, 2>::new(h, Dual20::default_weights()).unwrap();
    let mut q = vec![0.0; 2 * h];
    c.bench_function("tick/condense/H20", |b| {
        b.iter(|| {
            cd.update_model(black_box(&a), black_box(&bm), black_box(&cc))
                .unwrap();
            black_box(cd.gradient(&fx.z0, &refs[0], &u_ref, None, &mut q))
        })
    });
    let sp = Split::new("H20".into(), h, tracking_qp(h, false));
    let mut s = sp.solver();
    c.bench_function("tick/factor/H20", |b| {
        b.iter(|| s.set_hessian(black_box(&sp.d.p)).unwrap())
    });
    let _ = sp.solve(&mut s, WarmStart::Cold);
    let ws: Vec<u16> = s.working_set().to_vec();
    c.bench_function("tick/solve/H20", |b| {
        b.iter(|| black_box(sp.solve(&mut s, WarmStart::WorkingSet(black_box(&ws)))))
    });
    for h in [10, 40, 80] {
        c.bench_function(&format!("condense/H{h}"), |b| {
            let fx = TrackingFixture::new(h, 0);
            let (a, bm, cc) = fx.linearised(0);
            let (refs, u_ref) = (fx.refs(0), fx.u_ref());
            let mut cd = Condenser::<3, 2>::new(h, Dual20::default_weights()).unwrap();
            let mut q = vec![0.0; 2 * h];
            b.iter(|| {
                cd.update_model(black_box(&a), black_box(&bm), black_box(&cc))
                    .unwrap();
                black_box(cd.gradient(&fx.z0, &refs, &u_ref, None, &mut q))
            })
        });
    }
}

fn bench_nmpc<S: LtvQp<3, 2, Real = f64>>(c: &mut Criterion, h: usize, qp: S) {
    let fx = TrackingFixture::new(h, 0);
    let dt = vec![fx.dt; h];
    let (refs, u_ref) = (fx.refs(0), fx.u_ref());
    let mut nmpc = Nmpc::new(
        qp,
        NmpcSettings {
            step_tol: 1e-7,
            ..NmpcSettings::default()
        },
    )
    .unwrap();
    let info = nmpc.solve(&fx.z0, &refs, &u_ref, &dt, None, WarmStart::Cold);
    eprintln!(
        "nmpc/tracking/H{h}: {:?}, {} SQP, {} QP iterations, J = {:.10}",
        info.status, info.iterations, info.qp_iterations, info.objective
    );
    c.bench_function(&format!("nmpc/tracking/H{h}"), |b| {
        b.iter(|| {
            black_box(nmpc.solve(&fx.z0, black_box(&refs), &u_ref, &dt, None, WarmStart::Cold))
        })
    });
}

fn engine(c: &mut Criterion) {
    for h in [10, 20, 40, 80] {
        for corridor in [false, true] {
            let name = format!("H{h}{}", if corridor { "_corridor" } else { "" });
            let sp = Split::new(name, h, tracking_qp(h, corridor));
            bench_dual(c, &sp);
            if !corridor {
                bench_others(c, &sp);
            }
        }
    }
    bench_sequence(c);
    bench_tick(c);
    let (set, w, s) = (
        paper_input_set,
        Dual20::default_weights(),
        realtime_dual_settings,
    );
    bench_nmpc(c, 10, Dual10::new(w, &set(10), s()).unwrap());
    bench_nmpc(c, 20, Dual20::new(w, &set(20), s()).unwrap());
    bench_nmpc(c, 40, Dual40::new(w, &set(40), s()).unwrap());
    bench_nmpc(c, 80, Dual80::new(w, &set(80), s()).unwrap());
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(1));
    targets = engine
}
criterion_main!(benches);
