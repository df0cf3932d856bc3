//! Control: the RESO channel and controller (Theorem 1, the sampled-time boundary, bad input),
//! the PID baseline's bad input, and the `no_std` build of the observer core.

mod bad_input;
mod derived;
mod no_std;
mod reso;
