use mpc_codegen::condensed_mpc;

#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = osqp)]
struct Qp;

fn main() {}
