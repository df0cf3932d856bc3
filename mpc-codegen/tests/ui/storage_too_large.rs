use mpc_codegen::condensed_mpc;

// 33 state rows over 1000 stages: 35 000 constraints, beyond the dual's numbering.
#[condensed_mpc(states = 3, inputs = 2, horizon = 1000, solver = dual, state_rows = 33)]
struct TooManyRows;

// FISTA at H = 1000 with 12 states: the sensitivities alone are 48 million scalars.
#[condensed_mpc(states = 12, inputs = 4, horizon = 1000, solver = fista)]
struct TooMuchStorage;

fn main() {}
