use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, r = [0.0, 1.0])]
struct Zero;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual, cost = full, r = [[1.0, 1.0], [1.0, 1.0]])]
struct Semidefinite;

fn main() {}
