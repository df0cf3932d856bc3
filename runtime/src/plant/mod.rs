//! The vehicle plant of `eq1`. Filled in by the dynamics work.
