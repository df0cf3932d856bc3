//! Condensed MPC solvers.
