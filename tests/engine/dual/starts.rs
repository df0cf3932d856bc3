//! Hot and warm starts, the receding-horizon shift and SQP-style Hessian updates give the
//! cold solve's answer.
use super::fixtures::{gen, Qp, Solver};
use agv_runtime::solver::dual::Status;
use agv_runtime::solver::WarmStart;
use rand::Rng;

fn same(a: &Solver, b: &Solver, qp: &Qp, what: &str) {
    let du = a
        .solution()
        .iter()
        .zip(b.solution())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(du <= 1e-9, "{what}: max |dU| = {du:e}");
    let (oa, ob) = (qp.objective(a.solution()), qp.objective(b.solution()));
    assert!(
        (oa - ob).abs() <= 1e-10 * oa.abs().max(1.0),
        "{what}: {oa} vs {ob}"
    );
}

/// Perturbs q and the bounds (keeping `u0 = 0`-centred feasibility of the generated QPs).
fn perturb(qp: &mut Qp, r: &mut rand_chacha::ChaCha8Rng, size: f64) {
    for x in qp.q.iter_mut() {
        *x += size * gen::normal(r) * x.abs().max(1.0);
    }
    for j in 0..qp.n() {
        if qp.lb[j] < qp.ub[j] && r.random::<f64>() < 0.3 {
            let d = size * r.random::<f64>();
            if qp.lb[j].is_finite() {
                qp.lb[j] -= d;
            }
            if qp.ub[j].is_finite() {
                qp.ub[j] += d;
            }
        }
    }
}

#[test]
fn hot_starts_along_perturbed_sequences_equal_cold_solves() {
    for seed in 0..40 {
        let mut qp = gen::ltv(2000 + seed);
        let r = &mut gen::rng(seed);
        let mut hot = qp.solver();
        assert_eq!(qp.solve(&mut hot, WarmStart::Cold).status, Status::Solved);
        let (mut it_hot, mut it_cold) = (0, 0);
        for step in 0..10 {
            perturb(&mut qp, r, 0.05);
            let ih = qp.solve(&mut hot, WarmStart::Previous);
            let mut cold = qp.solver();
            let ic = qp.solve(&mut cold, WarmStart::Cold);
            assert_eq!(ih.status, Status::Solved, "seed {seed} step {step}");
            assert_eq!(ic.status, Status::Solved);
            same(&hot, &cold, &qp, &format!("seed {seed} step {step}"));
            assert!(qp.kkt(&mut hot).max_scaled() <= 1e-10);
            it_hot += ih.iterations;
            it_cold += ic.iterations;
        }
        assert!(
            it_hot <= it_cold,
            "seed {seed}: hot {it_hot} iterations, cold {it_cold}"
        );
    }
}

#[test]
fn warm_starts_from_any_set_equal_cold_solves() {
    for seed in 0..40 {
        let qp = gen::ltv(3000 + seed);
        let mut cold = qp.solver();
        assert_eq!(qp.solve(&mut cold, WarmStart::Cold).status, Status::Solved);
        let r = &mut gen::rng(seed);
        // The optimal set, a random superset of it with junk codes, and a random set.
        let opt = cold.working_set().to_vec();
        let total = qp.layout().constraints() as u16;
        let mut noisy = opt.clone();
        for _ in 0..8 {
            let c: u16 = r.random_range(0..total + 5);
            noisy.push(if r.random::<bool>() && (c as usize) < qp.n() {
                c | agv_runtime::solver::dual::LOWER
            } else {
                c
            });
        }
        noisy.push(u16::MAX);
        let random: Vec<u16> = (0..6).map(|_| r.random_range(0..total)).collect();
        for (what, set) in [("optimal", &opt), ("noisy", &noisy), ("random", &random)] {
            let mut warm = qp.solver();
            let info = qp.solve(&mut warm, WarmStart::WorkingSet(set));
            assert_eq!(info.status, Status::Solved, "seed {seed} {what}");
            if what == "optimal" {
                assert_eq!(info.iterations, 1, "seed {seed}");
            }
            same(&warm, &cold, &qp, &format!("seed {seed} warm {what}"));
        }
    }
}

#[test]
fn shifted_working_set_along_a_receding_horizon() {
    // A moving target: each tick shifts the target one stage and the working set with it.
    for seed in 0..20 {
        let base = gen::ltv(4000 + seed);
        let (n, nu) = (base.n(), base.nu);
        let r = &mut gen::rng(100 + seed);
        let mut target: Vec<f64> = (0..n).map(|_| 3.0 * gen::normal(r)).collect();
        let mut qp = base.clone();
        let mut hot = qp.solver();
        for tick in 0..8 {
            qp.q = (0..n)
                .map(|i| -(0..n).map(|j| base.p[j * n + i] * target[j]).sum::<f64>())
                .collect();
            let info = if tick == 0 {
                qp.solve(&mut hot, WarmStart::Cold)
            } else {
                qp.solve(&mut hot, WarmStart::Previous)
            };
            assert_eq!(info.status, Status::Solved, "seed {seed} tick {tick}");
            let mut cold = qp.solver();
            assert_eq!(qp.solve(&mut cold, WarmStart::Cold).status, Status::Solved);
            same(&hot, &cold, &qp, &format!("seed {seed} tick {tick}"));
            hot.shift_working_set(tick % 2 == 0);
            target.rotate_left(nu);
            for c in 0..nu {
                target[n - nu + c] = 3.0 * gen::normal(r);
            }
        }
    }
}

#[test]
fn hessian_updates_keep_the_working_set() {
    // SQP-like: P changes a little each iteration, the working set is kept.
    for seed in 0..30 {
        let mut qp = gen::ltv(5000 + seed);
        let n = qp.n();
        let mut hot = qp.solver();
        assert_eq!(qp.solve(&mut hot, WarmStart::Cold).status, Status::Solved);
        for it in 0..5 {
            for j in 0..n {
                qp.p[j * n + j] *= 1.0 + 0.02 * (it as f64 + 1.0);
            }
            hot.set_hessian(&qp.p).unwrap();
            hot.set_dense_rows(&qp.a).unwrap();
            let info = qp.solve(&mut hot, WarmStart::Previous);
            assert_eq!(info.status, Status::Solved);
            let mut cold = qp.solver();
            assert_eq!(qp.solve(&mut cold, WarmStart::Cold).status, Status::Solved);
            same(&hot, &cold, &qp, &format!("seed {seed} sqp {it}"));
        }
        assert_eq!(hot.refactorizations(), 6);
    }
}

#[test]
fn tracking_qps_hot_after_perturbation() {
    for (h, corridor) in [(10, true), (20, false), (20, true), (40, true), (80, true)] {
        let Some(mut qp) = Qp::tracking(h, corridor) else {
            continue;
        };
        let mut hot = qp.solver();
        assert_eq!(qp.solve(&mut hot, WarmStart::Cold).status, Status::Solved);
        let r = &mut gen::rng(h as u64);
        for step in 0..5 {
            for x in qp.q.iter_mut() {
                *x *= 1.0 + 0.05 * gen::normal(r);
            }
            let info = qp.solve(&mut hot, WarmStart::Previous);
            assert_eq!(info.status, Status::Solved);
            let mut cold = qp.solver();
            assert_eq!(qp.solve(&mut cold, WarmStart::Cold).status, Status::Solved);
            same(
                &hot,
                &cold,
                &qp,
                &format!("H{h} corridor {corridor} step {step}"),
            );
        }
    }
}

/// One start enum for every solver: the stand-alone dual reads a point (`Given`) as the bounds
/// active there, and `Shifted` as the shift of its working set followed by a hot start.
#[test]
fn point_and_shifted_starts_of_the_one_start_enum_give_the_cold_answer() {
    for seed in 0..20 {
        let qp = gen::ltv(3000 + seed);
        let mut cold = qp.solver();
        assert_eq!(qp.solve(&mut cold, WarmStart::Cold).status, Status::Solved);
        let u = cold.solution().to_vec();
        let mut given = qp.solver();
        let ig = qp.solve(&mut given, WarmStart::Given(&u));
        assert_eq!(ig.status, Status::Solved, "seed {seed}");
        same(&given, &cold, &qp, &format!("seed {seed}, Given"));
        // A point with a NaN gives no working set: a cold start, the same answer.
        let mut bad = qp.solver();
        let nan = vec![f64::NAN; u.len()];
        assert_eq!(
            qp.solve(&mut bad, WarmStart::Given(&nan)).status,
            Status::Solved
        );
        same(&bad, &cold, &qp, &format!("seed {seed}, Given(NaN)"));

        let (mut a, mut b) = (qp.solver(), qp.solver());
        let _ = qp.solve(&mut a, WarmStart::Cold);
        let _ = qp.solve(&mut b, WarmStart::Cold);
        a.shift_working_set(true);
        let ia = qp.solve(&mut a, WarmStart::Previous);
        let ib = qp.solve(&mut b, WarmStart::Shifted);
        assert_eq!(ia, ib, "seed {seed}");
        assert_eq!(a.solution(), b.solution());
        same(&b, &cold, &qp, &format!("seed {seed}, Shifted"));
    }
}
