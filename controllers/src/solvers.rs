//! The generated solvers used by both MPC problems.
