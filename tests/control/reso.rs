//! The RESO channel on generic first-order plants: Theorem 1 (continuous-time limit), its
//! sampled-time counterpart at 100 Hz, the stability boundary in `b / b0`, the deadbeat
//! Euler observer, and `sat_eps`.

use agv_experiments::stability::{
    euler_stability_boundary, sampled_loop_is_stable, sampled_stability_boundary,
};
use agv_runtime::observer::{
    sat, sat_eps, sat_eps_slope, ChannelSettings, Discretisation, ResoChannel,
};
use agv_sim::plant::rk4_step;
use proptest::prelude::*;

/// A random first-order plant `eta' = f(eta, w) + b u` with a bounded smooth `f`, a smooth
/// bounded disturbance `w` and a smooth bounded reference `r` (Assumptions A1-A3).
#[derive(Clone, Copy, Debug)]
struct Problem {
    /// True gain `b` as a multiple of `b0`.
    beta: f64,
    /// `f = c0 sin(eta + c1) + c2 w + c3 tanh(eta)`.
    c: [f64; 4],
    /// `w = sin(w_freq t + w_phase)`.
    w_freq: f64,
    w_phase: f64,
    /// `r = r_amp sin(r_freq t) + r_off`.
    r_amp: f64,
    r_freq: f64,
    r_off: f64,
    eta0: f64,
}

impl Problem {
    fn f(&self, t: f64, eta: f64) -> f64 {
        let w = (self.w_freq * t + self.w_phase).sin();
        let c = self.c;
        c[0] * (eta + c[1]).sin() + c[2] * w + c[3] * eta.tanh()
    }

    fn r(&self, t: f64) -> (f64, f64) {
        let (a, om) = (self.r_amp, self.r_freq);
        (a * (om * t).sin() + self.r_off, a * om * (om * t).cos())
    }
}

fn problem(beta_range: (f64, f64)) -> impl Strategy<Value = Problem> {
    (
        (beta_range.0.ln()..beta_range.1.ln()).prop_map(f64::exp),
        [-0.5..0.5f64, -3.0..3.0f64, -0.5..0.5f64, -0.5..0.5f64],
        (0.5..2.0f64, 0.0..6.3f64),
        (0.1..0.5f64, 0.3..1.5f64, -0.3..0.3f64),
        -0.5..0.5f64,
    )
        .prop_map(
            |(beta, c, (w_freq, w_phase), (r_amp, r_freq, r_off), eta0)| Problem {
                beta,
                c,
                w_freq,
                w_phase,
                r_amp,
                r_freq,
                r_off,
                eta0,
            },
        )
}

/// Closed loop of one RESO channel (sampled every `h`) and the plant (RK4, `sub` steps per
/// sample, input held). Returns the largest `|eta - r|` after `t_transient`.
fn tracking_error(
    p: &Problem,
    settings: ChannelSettings,
    sub: usize,
    t_end: f64,
    t_transient: f64,
) -> f64 {
    let mut ch = ResoChannel::new(settings).unwrap();
    let h = settings.dt_s;
    let b = p.beta * settings.b0;
    let mut eta = [p.eta0];
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        let (r, r_dot) = p.r(t);
        if t >= t_transient {
            worst = worst.max((eta[0] - r).abs());
        }
        let u = ch.step(eta[0], r, r_dot).u;
        let hs = h / sub as f64;
        for _ in 0..sub {
            eta = rk4_step(t, &eta, hs, |t, x| [p.f(t, x[0]) + b * u]);
            t += hs;
        }
        if !eta[0].is_finite() {
            return f64::INFINITY;
        }
    }
    worst
}

/// `M_u` above the bound of `eq7` for these plants (|f| <= 1.5, |r'| <= 0.75,
/// `b >= 0.05 b0`): `(|K e| + |f| + |r'|) / b` stays below 60 after the transient.
const M_U_THEOREM: f64 = 60.0;

fn continuous_like(eps: f64) -> ChannelSettings {
    // A step of eps / 100 makes `h L / eps = 0.01`: the sampled loop approximates the
    // continuous one even at b = 20 b0 (h L b / (eps b0) = 0.2).
    ChannelSettings {
        eps,
        m_u: M_U_THEOREM,
        dt_s: eps / 100.0,
        ..ChannelSettings::default()
    }
}

proptest! {
    // A fixed seed: the bounds were measured on random cases; CI runs the same ones every time.
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: proptest::test_runner::RngSeed::Fixed(20261213), ..ProptestConfig::default() })]

    /// Theorem 1: only the sign of `b` is known (b in [0.05 b0, 20 b0]); after the transient
    /// the tracking error is small and shrinks with eps.
    #[test]
    fn theorem1_error_small_and_shrinks_with_eps(p in problem((0.05, 20.0))) {
        let errs: Vec<f64> = [0.05, 0.02, 0.01]
            .iter()
            .map(|&eps| tracking_error(&p, continuous_like(eps), 1, 6.0, 3.0))
            .collect();
        prop_assert!(errs[2] <= THEOREM1_BOUND, "eps = 0.01: error {} (beta {})", errs[2], p.beta);
        prop_assert!(
            errs[1] <= SHRINK_STEP_BOUND * errs[0] && errs[2] <= SHRINK_STEP_BOUND * errs[1],
            "not shrinking: {errs:?}"
        );
        prop_assert!(errs[2] <= SHRINK_RATIO_BOUND * errs[0], "eps 0.05 -> 0.01: {errs:?}");
    }

    /// The sampled-time counterpart at 100 Hz with the paper's parameters: stable and
    /// accurate for b in [0.05 b0, 1.5 b0]. The plant runs RK4 at 1 kHz under the hold.
    #[test]
    fn sampled_100hz_stable_and_accurate(p in problem((0.05, 1.5))) {
        let s = ChannelSettings { m_u: M_U_THEOREM, ..ChannelSettings::default() };
        let e = tracking_error(&p, s, 10, 12.0, 6.0);
        prop_assert!(e <= SAMPLED_BOUND, "error {} at beta {}", e, p.beta);
    }

    /// `sat_eps`: odd, within eps/2 of `sat`, slope in [0, 1].
    #[test]
    fn sat_eps_properties(l in -5.0..5.0f64, eps in 1e-3..0.5f64) {
        prop_assert_eq!(sat_eps(-l, eps), -sat_eps(l, eps));
        prop_assert!((sat_eps(l, eps) - sat(l)).abs() <= eps / 2.0 + 1e-15);
        let slope = sat_eps_slope(l, eps);
        prop_assert!((0.0..=1.0).contains(&slope));
        let d = 1e-7;
        let fd = (sat_eps(l + d, eps) - sat_eps(l - d, eps)) / (2.0 * d);
        prop_assert!((-1e-6..=1.0 + 1e-6).contains(&fd), "finite difference {}", fd);
        prop_assert!((fd - slope).abs() < 1e-4 || (l.abs() - 1.0).abs() < 1e-6
            || (l.abs() - 1.0 - eps).abs() < 1e-6);
    }
}

// Bounds from `measure_bounds` (256 deterministic cases), each at most 1.5x the measurement.
/// Largest error after the transient at eps = 0.01: measured worst 0.0341.
const THEOREM1_BOUND: f64 = 0.045;
/// err(0.01) / err(0.05): measured worst 0.214 (0.2 for an error of order eps).
const SHRINK_RATIO_BOUND: f64 = 0.3;
/// err(eps_next) / err(eps) for 0.05 -> 0.02 -> 0.01: measured worst 0.508.
const SHRINK_STEP_BOUND: f64 = 0.7;
/// Largest error after the transient at 100 Hz, b in [0.05 b0, 1.5 b0]: measured worst 0.0510.
const SAMPLED_BOUND: f64 = 0.07;

#[test]
fn sat_eps_is_c1_at_the_knots() {
    for eps in [0.5f64, 0.1, 0.01, 0.001] {
        for knot in [1.0, 1.0 + eps] {
            for sign in [1.0, -1.0] {
                let x = sign * knot;
                let d = 1e-9 * eps;
                // Continuity of the value and of the slope from both sides.
                assert!((sat_eps(x + d, eps) - sat_eps(x - d, eps)).abs() < 1e-8);
                let left = sat_eps_slope(x - d, eps);
                let right = sat_eps_slope(x + d, eps);
                assert!(
                    (left - right).abs() < 1e-6,
                    "slope jump at {x}: {left} vs {right}"
                );
            }
        }
        assert!((sat_eps(1.0 + eps, eps) - (1.0 + eps / 2.0)).abs() < 1e-12);
    }
}

#[test]
fn euler_observer_is_deadbeat_at_the_papers_parameters() {
    // h L / eps = 1: xi_hat_k = (eta_k - eta_{k-1}) / h - b0 u_{k-1}.
    let s = ChannelSettings::default();
    let mut ch = ResoChannel::new(s).unwrap();
    let (mut eta_prev, mut u_prev) = (0.0, 0.0);
    for k in 0..50 {
        let eta = (0.3 * k as f64).sin() + 0.01 * k as f64;
        let out = ch.step(eta, 0.5, 0.0);
        if k > 0 {
            let expected = (eta - eta_prev) / s.dt_s - s.b0 * u_prev;
            assert!(
                (out.xi_hat - expected).abs() < 1e-9,
                "k {k}: {} vs {expected}",
                out.xi_hat
            );
        }
        eta_prev = eta;
        u_prev = out.u;
    }
}

#[test]
fn zoh_observer_lags_where_euler_does_not() {
    // A constant uncertainty xi = 1 under closed-loop control (b = b0): the Euler observer
    // reproduces it exactly from the first difference on; the ZOH observer, which takes the
    // sampled eta as held over the step while it actually moves, stays off for many samples.
    let run = |d: Discretisation| {
        let s = ChannelSettings {
            discretisation: d,
            ..ChannelSettings::default()
        };
        let mut ch = ResoChannel::new(s).unwrap();
        ch.reset(0.0);
        let mut eta = 0.0;
        let mut xi = Vec::new();
        for _ in 0..20 {
            let out = ch.step(eta, 0.0, 0.0);
            xi.push(out.xi_hat);
            eta += s.dt_s * (1.0 + s.b0 * out.u);
        }
        xi
    };
    let euler = run(Discretisation::Euler);
    let zoh = run(Discretisation::Zoh);
    assert!(
        euler[1..].iter().all(|x| (x - 1.0).abs() < 1e-9),
        "{euler:?}"
    );
    // Measured: 0.9816 at k = 2, still 0.99 at k = 19.
    assert!(zoh[2..10].iter().all(|x| (x - 1.0).abs() > 0.01), "{zoh:?}");
}

#[test]
fn stability_boundary_at_100hz() {
    let s = ChannelSettings::default();
    let closed = euler_stability_boundary(s.k, s.dt_s);
    let euler = sampled_stability_boundary(s, 20.0);
    let zoh = sampled_stability_boundary(
        ChannelSettings {
            discretisation: Discretisation::Zoh,
            ..s
        },
        20.0,
    );
    // Measured: Euler 1.9503 (closed form 1.9512), ZOH 1.9330.
    assert!(
        (euler - closed).abs() < 0.005,
        "euler {euler} vs closed form {closed}"
    );
    assert!((1.90..=1.96).contains(&zoh), "zoh {zoh}");
    for beta in [0.05, 0.5, 1.0, 1.5] {
        assert!(sampled_loop_is_stable(s, beta), "unstable at {beta}");
    }
    assert!(!sampled_loop_is_stable(s, 2.0));
    assert!(!sampled_loop_is_stable(s, 5.0));
}

/// How the bounds above were measured: `cargo test --test control reso -- --ignored
/// --nocapture measure_bounds`.
#[test]
#[ignore]
fn measure_bounds() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut worst01, mut worst_ratio, mut worst_sampled) = (0.0f64, 0.0f64, 0.0f64);
    let mut worst_mono = f64::NEG_INFINITY;
    for _ in 0..256 {
        let p = problem((0.05, 20.0))
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let e: Vec<f64> = [0.05, 0.02, 0.01]
            .iter()
            .map(|&eps| tracking_error(&p, continuous_like(eps), 1, 6.0, 3.0))
            .collect();
        worst01 = worst01.max(e[2]);
        worst_ratio = worst_ratio.max(e[2] / e[0]);
        worst_mono = worst_mono.max((e[2] / e[1]).max(e[1] / e[0]));
        let q = problem((0.05, 1.5))
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let s = ChannelSettings {
            m_u: M_U_THEOREM,
            ..ChannelSettings::default()
        };
        worst_sampled = worst_sampled.max(tracking_error(&q, s, 10, 12.0, 6.0));
    }
    println!(
        "theorem1 eps=0.01 worst {worst01:.4}, worst err(0.01)/err(0.05) {worst_ratio:.3}, \
         worst step ratio {worst_mono:.3}; sampled 100 Hz worst {worst_sampled:.4}"
    );
}

/// `CommandDerivative::Ramp`: the reference the RESO tracks moves from the old command to the
/// new one within one command period and never leaves the range of the commands, so a
/// command at a limit is not pushed past by a held slope. Checked on the controller's output:
/// with the plant replaced by a perfect integrator of the applied `u` (b = b0), the velocity
/// follows the ramp, so its largest value is the largest command (to the tracking error).
#[test]
fn ramp_reference_stays_within_the_commands() {
    use agv_runtime::observer::{CommandDerivative, ResoController, ResoSettings};
    let run = |mode: CommandDerivative| -> f64 {
        let s = ResoSettings {
            command_derivative: mode,
            wheel_output_max: 1e6,
            m_v: 1e6,
            m_omega: 1e6,
            ..ResoSettings::default()
        };
        let mut c = ResoController::new(s).unwrap();
        let (mut v, mut w, mut v_max) = (0.0f64, 0.0f64, 0.0f64);
        // A ramp to 0.4 at 0.5 m/s^2 in 20 Hz steps, then held.
        for k in 0..60 {
            let r = (0.025 * k as f64).min(0.4);
            c.set_command(r, 0.0).unwrap();
            for _ in 0..5 {
                let out = c.step(v, w);
                v += s.dt_s * s.b0_v * out.u_v;
                w += s.dt_s * s.b0_omega * out.u_omega;
                v_max = v_max.max(v);
            }
        }
        v_max
    };
    let held = run(CommandDerivative::HeldSlope);
    let ramp = run(CommandDerivative::Ramp);
    println!("largest v: held slope {held:.5}, ramp {ramp:.5} (command 0.4)");
    // Measured: held slope 0.41425 (its slope is fed forward one period past the corner),
    // ramp 0.40000.
    assert!(ramp <= 0.4 + 1e-6, "ramp {ramp}");
    assert!(held > 0.41, "held slope {held}");
}
