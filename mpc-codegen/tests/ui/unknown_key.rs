use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, horizn = 10)]
struct Qp;

fn main() {}
