use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, q = [1.0, 1.0], r = [0.5, 0.023])]
struct Qp;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, cost = full, r = [[0.5, 0.0], [0.0]])]
struct Full;

fn main() {}
