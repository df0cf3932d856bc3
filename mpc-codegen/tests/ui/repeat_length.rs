use mpc_codegen::condensed_mpc;

// `[x; n]` is taken, and its length is checked like any array's.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, q = [1.0; 2], r = [0.5; 2])]
struct Short;

fn main() {}
