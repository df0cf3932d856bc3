use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 2, horizon = 0, solver = fista)]
struct Qp;

fn main() {}
