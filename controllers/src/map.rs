//! Placeholder: planning work (maps, A*, velocity planner, built-in warehouse map).
