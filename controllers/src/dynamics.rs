//! Placeholder: dynamics work (PID baseline, RESO-vs-PID experiment).
