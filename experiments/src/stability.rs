//! The sampled-time stability of the RESO loop: Theorem 1 holds as `eps -> 0`; at a fixed
//! step the loop is stable only for `b / b0` below a boundary, found here by simulation
//! ([`sampled_stability_boundary`]) and, for the deadbeat Euler observer, in closed form
//! ([`euler_stability_boundary`]).

use agv_runtime::observer::{ChannelSettings, ResoChannel};

/// Whether one [`ResoChannel`] with `settings` stabilises the sampled plant
/// `eta+ = eta + h b u` (the exact ZOH discretisation of `eta' = b u`) with
/// `b = beta b0`: from a step of the reference, the error must fall below 1 % of the step
/// within 30 s and stay there.
pub fn sampled_loop_is_stable(settings: ChannelSettings, beta: f64) -> bool {
    let Ok(mut ch) = ResoChannel::new(settings) else {
        return false;
    };
    let b = beta * settings.b0;
    let h = settings.dt_s;
    let n = (30.0 / h).round() as usize;
    let mut eta = 0.0;
    let mut worst_tail: f64 = 0.0;
    ch.reset(0.0);
    for k in 0..n {
        let out = ch.step(eta, 1.0, 0.0);
        eta += h * b * out.u;
        if !eta.is_finite() {
            return false;
        }
        if k >= n - (1.0 / h) as usize {
            worst_tail = worst_tail.max((eta - 1.0).abs());
        }
    }
    worst_tail < 0.01
}

/// The largest `beta = b / b0` for which [`sampled_loop_is_stable`] holds, by bisection in
/// `[1, beta_max]` to `1e-3` (`beta_max` if stable there, 1 if not even at 1).
pub fn sampled_stability_boundary(settings: ChannelSettings, beta_max: f64) -> f64 {
    if sampled_loop_is_stable(settings, beta_max) {
        return beta_max;
    }
    if !sampled_loop_is_stable(settings, 1.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (1.0, beta_max);
    while hi - lo > 1e-3 {
        let mid = 0.5 * (lo + hi);
        if sampled_loop_is_stable(settings, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The boundary of the Euler (deadbeat) loop in closed form: with `h L / eps = 1` the loop
/// polynomial is `z^2 - (2 - beta + h K beta) z + (1 - beta)`, which Jury's test makes
/// stable for `0 < beta < 4 / (2 - h K)`.
pub fn euler_stability_boundary(k: f64, dt_s: f64) -> f64 {
    4.0 / (2.0 - dt_s * k)
}
