use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 0, horizon = 20, solver = fista)]
struct Qp;

fn main() {}
