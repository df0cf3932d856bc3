//! RESO observer and controller (no_std). Filled in by the dynamics work.
