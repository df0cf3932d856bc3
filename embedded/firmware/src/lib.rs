//! What the firmware runs, without `std` and without a heap, the same code on the host and on
//! the Cortex-M4F (`src/main.rs` is the entry point of both):
//!
//! 1. the anchors' tracking QP (the unicycle on the reference arc of `../shared/anchors`,
//!    `H = 20`, linearised about the arc; its own copy here, as `../shared` is not on a
//!    fresh clone) solved cold by the generated dual active set and by generated FISTA;
//! 2. the tracking MPC's real-time iteration along that arc, [`RTI_TICKS`] ticks of a closed
//!    loop on the discrete unicycle (one linearisation, condensing, factor and QP per tick);
//! 3. one second of the RESO controller at 100 Hz (`eq18`-`eq22`, in the same scalar) on a
//!    first-order vehicle whose gains are not the RESO's `b0` and that carries a constant
//!    disturbance.
//!
//! Every result is a line `name value value ...` (numbers in full precision) that
//! `embedded/run-qemu.sh` compares between the host and the microcontroller; lines starting
//! with `measure` are counts of the region meter (`now`), left out of the comparison.
#![no_std]

use agv_runtime::limits::KinematicLimits;
use agv_runtime::nmpc::{unicycle_step, Nmpc, NmpcMode, NmpcSettings};
use agv_runtime::observer::{ResoController, ResoSettings};
use agv_runtime::real::Real;
use agv_runtime::solver::{
    limit_rows, Dual, DualSettings, Fista, FistaSettings, InputLimits, QpSolver, WarmStart,
};
use core::fmt::{self, Write};
use mpc_codegen::condensed_mpc;

/// The scalar of the solvers and the NMPC (feature `f32`).
#[cfg(feature = "f32")]
pub type R = f32;
/// The scalar of the solvers and the NMPC (feature `f32`).
#[cfg(not(feature = "f32"))]
pub type R = f64;

/// The horizon.
pub const H: usize = 20;
/// Closed-loop RTI ticks.
pub const RTI_TICKS: usize = 60;
/// RESO steps (one second at 100 Hz).
pub const RESO_STEPS: usize = 100;

/// The dual active set (the engine's default), the tracking MPC's weights.
#[cfg_attr(not(feature = "f32"), condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual,
    input_rows = 2, scalar = f64, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05]))]
#[cfg_attr(feature = "f32", condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = dual,
    input_rows = 2, scalar = f32, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05]))]
pub struct Dual20;

/// FISTA on the same problem.
#[cfg_attr(not(feature = "f32"), condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista,
    input_rows = 2, scalar = f64, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05]))]
#[cfg_attr(feature = "f32", condensed_mpc(states = 3, inputs = 2, horizon = 20, solver = fista,
    input_rows = 2, scalar = f32, q = [1.0, 1.0, 0.01], r = [0.5, 0.023], s = [0.1, 0.05]))]
pub struct Fista20;

/// The dual active set on caller storage, sized by the generated [`Dual20`]: the solver
/// object stays small and its arrays live where the caller puts them (a static in `.bss` on
/// the microcontroller), not on the stack.
pub type DualQp<'a> = QpSolver<Dual<R>, 3, 2, R, &'a mut [R], &'a mut [u16]>;
/// FISTA on caller storage, sized by the generated [`Fista20`].
pub type FistaQp<'a> = QpSolver<Fista<R>, 3, 2, R, &'a mut [R], &'a mut [u16]>;

/// Scalars of the NMPC's own storage.
pub const NMPC_LEN: usize = Nmpc::<DualQp<'static>, [R; 1]>::storage_len(H);

/// Everything the run needs, in one block for a static.
pub struct Storage {
    dual: [R; Dual20::STORAGE_LEN],
    dual_index: [u16; Dual20::INDEX_LEN],
    fista: [R; Fista20::STORAGE_LEN],
    nmpc: [R; NMPC_LEN],
}

impl Storage {
    /// Zeroed storage (a `static` initialiser: it goes to `.bss`).
    pub const fn new() -> Self {
        Self {
            dual: [0.0; Dual20::STORAGE_LEN],
            dual_index: [0; Dual20::INDEX_LEN],
            fista: [0.0; Fista20::STORAGE_LEN],
            nmpc: [0.0; NMPC_LEN],
        }
    }
}

impl Default for Storage {
    fn default() -> Self {
        Self::new()
    }
}

/// The anchors' reference: the arc driven at `u_r = (0.4, 0.25)` with `dt = 0.05` from the
/// origin, `r_0..r_{H + RTI_TICKS}`, the input reference and the first pose.
pub struct Anchor {
    /// The arc.
    pub arc: [[R; 3]; H + RTI_TICKS + 1],
    /// Input reference.
    pub u_r: [R; 2],
    /// Step (s).
    pub dt: R,
    /// First pose.
    pub z0: [R; 3],
}

impl Anchor {
    /// The arc of `../shared/anchors/common.py`.
    pub fn new() -> Self {
        let f = R::from_f64;
        let (u_r, dt) = ([f(0.4), f(0.25)], f(0.05));
        let mut arc = [[R::ZERO; 3]; H + RTI_TICKS + 1];
        for k in 1..arc.len() {
            arc[k] = unicycle_step(&arc[k - 1], &u_r, dt);
        }
        Self {
            arc,
            u_r,
            dt,
            z0: [f(0.05), f(-0.03), f(0.05)],
        }
    }

    /// References `r_{k+1}..r_{k+H}`.
    pub fn refs(&self, k: usize) -> [[R; 3]; H] {
        core::array::from_fn(|i| self.arc[k + 1 + i])
    }

    /// The unicycle linearised about `r_k..r_{k+H-1}` at `v = u_r[0]` (`A`, `B`, `c`).
    #[allow(clippy::type_complexity)]
    pub fn linearised(&self, k: usize) -> ([[[R; 3]; 3]; H], [[[R; 2]; 3]; H], [[R; 3]; H]) {
        let (v, t, z, o) = (self.u_r[0], self.dt, R::ZERO, R::ONE);
        let (mut a, mut b, mut c) = ([[[z; 3]; 3]; H], [[[z; 2]; 3]; H], [[z; 3]; H]);
        for i in 0..H {
            let th = self.arc[k + i][2];
            let (s, co) = th.sin_cos();
            a[i] = [[o, z, -t * v * s], [z, o, t * v * co], [z, z, o]];
            b[i] = [[t * co, z], [t * s, z], [z, t]];
            c[i] = [t * v * th * s, -t * v * th * co, z];
        }
        (a, b, c)
    }
}

impl Default for Anchor {
    fn default() -> Self {
        Self::new()
    }
}

/// Writes `name` and the values in full precision (17 significant digits for `f64`, 9 for
/// `f32`: each value read back is the value written).
fn line<W: Write, T: Real + fmt::LowerExp>(w: &mut W, name: &str, values: &[T]) -> fmt::Result {
    let digits = if T::EPSILON.to_f64() < 1e-10 { 16 } else { 8 };
    write!(w, "{name}")?;
    for v in values {
        write!(w, " {v:.digits$e}")?;
    }
    writeln!(w)
}

/// `min median max` of region counts.
fn measure<W: Write, const N: usize>(w: &mut W, name: &str, mut counts: [u64; N]) -> fmt::Result {
    counts.sort_unstable();
    writeln!(
        w,
        "measure {name} min {} median {} max {} over {N}",
        counts[0],
        counts[N / 2],
        counts[N - 1]
    )
}

/// Runs the three parts, writing their results to `w`; `now` reads the region meter (a count
/// that grows with the work done: instructions under QEMU's `-icount`, 0 on the host).
///
/// # Errors
/// A failed write.
pub fn run<W: Write>(
    w: &mut W,
    storage: &mut Storage,
    now: &mut dyn FnMut() -> u64,
) -> fmt::Result {
    writeln!(
        w,
        "scalar {}",
        if cfg!(feature = "f32") { "f32" } else { "f64" }
    )?;
    let anchor = Anchor::new();
    let limits = KinematicLimits::default();
    let (lb, ub, g, h) = limit_rows::<R>(&limits);
    let set = || InputLimits::uniform(&lb, &ub, &g, &h);
    let u_ref = [anchor.u_r; H];
    let (a, b, c) = anchor.linearised(0);
    let (a, b, c) = (
        a.as_flattened().as_flattened(),
        b.as_flattened().as_flattened(),
        c.as_flattened(),
    );
    let refs = anchor.refs(0);
    let (refs, u_flat) = (refs.as_flattened(), u_ref.as_flattened());
    let Storage {
        dual: dual_buf,
        dual_index,
        fista: fista_buf,
        nmpc: nmpc_buf,
    } = storage;

    // 1. The anchor QP, cold, by both solvers.
    let dual_settings = DualSettings {
        measure_time: false,
        ..DualSettings::default()
    };
    let mut dual = DualQp::with_buffers(
        Dual20::DIMS,
        Dual20::default_weights(),
        dual_settings,
        &mut dual_buf[..],
        &mut dual_index[..],
    )
    .map_err(|_| fmt::Error)?;
    dual.set_inputs(set()).map_err(|_| fmt::Error)?;
    dual.update_model_flat(a, b, c).map_err(|_| fmt::Error)?;
    let t0 = now();
    let info = dual.solve_flat(&anchor.z0, refs, u_flat, None, WarmStart::Cold);
    let dual_count = now() - t0;
    writeln!(
        w,
        "anchor_dual_status {} iterations {}",
        info.status.as_str(),
        info.iterations
    )?;
    line(w, "anchor_dual_objective", &[info.objective])?;
    line(w, "anchor_dual_u", dual.solution_flat())?;
    writeln!(w, "measure anchor_dual_solve {dual_count}")?;

    // A step tolerance each scalar can reach (f32 resolves about 1e-7 relative).
    let fista_settings = FistaSettings {
        eps_abs: if cfg!(feature = "f32") { 1e-5 } else { 1e-8 },
        max_iter: 2000,
        measure_time: false,
        ..FistaSettings::default()
    };
    let mut fista = FistaQp::with_buffers(
        Fista20::DIMS,
        Fista20::default_weights(),
        fista_settings,
        &mut fista_buf[..],
        &mut [][..],
    )
    .map_err(|_| fmt::Error)?;
    fista.set_inputs(set()).map_err(|_| fmt::Error)?;
    fista.update_model_flat(a, b, c).map_err(|_| fmt::Error)?;
    let t0 = now();
    let info = fista.solve_flat(&anchor.z0, refs, u_flat, None, WarmStart::Cold);
    let fista_count = now() - t0;
    writeln!(
        w,
        "anchor_fista_status {} iterations {}",
        info.status.as_str(),
        info.iterations
    )?;
    line(w, "anchor_fista_objective", &[info.objective])?;
    line(w, "anchor_fista_u", fista.solution_flat())?;
    writeln!(w, "measure anchor_fista_solve {fista_count}")?;

    // 2. The RTI along the arc, closed loop on the discrete unicycle.
    let mut rti = Nmpc::with_buffer(
        dual,
        NmpcSettings {
            mode: NmpcMode::RealTimeIteration,
            ..NmpcSettings::default()
        },
        &mut nmpc_buf[..],
    )
    .map_err(|_| fmt::Error)?;
    let dt = [anchor.dt; H];
    let mut z = anchor.z0;
    let mut counts = [0u64; RTI_TICKS];
    let mut most = 0;
    for (k, count) in counts.iter_mut().enumerate() {
        let refs = anchor.refs(k);
        let t0 = now();
        let info = rti.solve(
            &z,
            refs.as_flattened(),
            u_flat,
            &dt,
            None,
            WarmStart::Shifted,
        );
        *count = now() - t0;
        most = most.max(info.qp_iterations);
        let u = [rti.inputs()[0], rti.inputs()[1]];
        if !info.status.is_usable() {
            writeln!(w, "rti_status {k} {}", info.status.as_str())?;
        }
        line(w, "rti_u0", &u)?;
        z = unicycle_step(&z, &u, anchor.dt);
    }
    line(w, "rti_final_pose", &z)?;
    writeln!(w, "rti_most_qp_iterations {most}")?;
    measure(w, "rti_tick", counts)?;

    // 3. One second of the RESO (in R) on a first-order vehicle: v' = b_v u_v + d_v,
    // omega' = b_w u_w + d_w, with b_v = 0.5 b0_v, b_w = 0.7 b0_omega (a payload) and constant
    // disturbances.
    let settings = ResoSettings::default();
    let mut reso = ResoController::<R>::create(settings).map_err(|_| fmt::Error)?;
    let f = R::from_f64;
    reso.set_command(f(0.3), f(0.2)).map_err(|_| fmt::Error)?;
    let (b_v, b_w) = (f(0.5 * settings.b0_v), f(0.7 * settings.b0_omega));
    let (d_v, d_w, h) = (f(-0.4), f(0.3), f(settings.dt_s));
    let (mut v, mut om) = (R::ZERO, R::ZERO);
    let mut counts = [0u64; RESO_STEPS];
    for count in counts.iter_mut() {
        let t0 = now();
        let u = reso.step(v, om);
        *count = now() - t0;
        line(w, "reso_wheels", &[u.right, u.left])?;
        v += h * (b_v * u.u_v + d_v);
        om += h * (b_w * u.u_omega + d_w);
    }
    let last = reso.step(v, om);
    let est = [last.d_v_hat, last.d_omega_hat];
    line(w, "reso_final_velocity", &[v, om])?;
    line(w, "reso_estimates", &est)?;
    measure(w, "reso_step", counts)
}
