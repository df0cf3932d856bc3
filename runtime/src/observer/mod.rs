//! The reduced-order extended state observer (RESO) and the controller built on it
//! (paper Section IV). `no_std`, no allocation, `libm` for the math, so the same code can run
//! on the paper's STM32-class microcontroller. Checked by
//! `cargo build -p agv-runtime --no-default-features` (the workspace test
//! `tests/control/no_std.rs` runs it).
//!
//! For a first-order plant `eta' = f(eta, w) + b u` (`eq2`) with only the sign of `b` known,
//! the total uncertainty `xi = f + (b - b0) u` (`eq3`) is estimated by
//!
//! ```text
//! s'     = (L / eps) (eta - s) + b0 u          (eq4)
//! xi_hat = (L / eps) (eta - s)                 (eq5)
//! u      = M_u sat_eps(psi / M_u),  psi = (K (eta - r) - xi_hat + r') / b0   (eq6, eq7)
//! ```
//!
//! * [`ResoChannel`]: one such channel (used by the Theorem 1 tests on generic plants).
//! * [`ResoController`]: the AGV's two channels `v`, `omega` (`eq18`-`eq21`) and the torque
//!   split `T_r = (u_v + u_omega)/2`, `T_l = (u_v - u_omega)/2` (`eq22`).
//! * [`sat_eps`]: the smooth saturation.
//!
//! ## Sampled time
//! Theorem 1 is a continuous-time result: any `b` of the right sign works as `eps -> 0`. At a
//! fixed step `h` the deadbeat Euler observer gives the closed loop the characteristic
//! polynomial `z^2 - (2 - beta + h K beta) z + (1 - beta)` with `beta = b / b0` (plant
//! `eta' = b u`), which is stable exactly for `0 < beta < 4 / (2 - h K)` = 1.95 at the paper's
//! 100 Hz and `K = -5`. So `b0` must bound the true gain from above (up to that factor);
//! the paper's `b0 = 1` does for any payload on a vehicle of 30 kg with 0.1 m wheels
//! (`b_v = 1 / (M r_w) <= 0.33`).

pub mod adaptive;
mod controller;
mod error;
mod reso;
mod sat;

pub use adaptive::{PayloadAdaptation, PayloadEstimator};
pub use controller::{
    CommandDerivative, ResoController, ResoOutput, ResoSettings, SampleStatus, VelocityEnvelope,
};
pub use error::ResoError;
pub use reso::{ChannelSettings, ChannelStep, Discretisation, ResoChannel};
pub use sat::{sat, sat_eps, sat_eps_slope};
