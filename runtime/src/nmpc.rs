//! Unicycle NMPC.
