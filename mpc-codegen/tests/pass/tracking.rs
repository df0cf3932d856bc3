use mpc_codegen::condensed_mpc;

/// The paper's tracking problem.
#[condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista, input_rows = 2,
                q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05])]
pub struct TrackingQp;

#[condensed_mpc(states = 2, inputs = 2, horizon = 3, solver = admm, state_rows = 1, cost = full,
                q = [[2.0, 0.5], [0.5, 1.0]], r = [[1.0, 0.0], [0.0, 1.0]], rate_from_previous = true)]
struct Corridor;

fn main() {
    assert_eq!(TrackingQp::NZ, 40);
    assert_eq!(Corridor::STATE_ROWS, 1);
    assert!(Corridor::default_weights().rate_from_previous);
}
