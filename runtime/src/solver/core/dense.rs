//! The loaded QP as dense data: the format other QP solvers take (and
//! `../shared/anchors/qp_bench.py --input`). `std` only.

use super::*;

/// A QP as dense data (see [`QpSolver::dense_qp`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DenseQp<T = f64> {
    /// Variables.
    pub n: usize,
    /// `P`, column-major `n x n`.
    pub p: Vec<T>,
    /// `q`.
    pub q: Vec<T>,
    /// `c0`.
    pub c0: T,
    /// Lower bounds (may be `-inf`).
    pub lb: Vec<T>,
    /// Upper bounds (may be `+inf`).
    pub ub: Vec<T>,
    /// Rows of `G`, each of `n`.
    pub g: Vec<Vec<T>>,
    /// Right-hand sides `h`.
    pub h: Vec<T>,
}

impl<
        A: Algorithm<NX, NU, T>,
        const NX: usize,
        const NU: usize,
        T: Real,
        B: AsRef<[T]> + AsMut<[T]>,
        I: AsRef<[u16]> + AsMut<[u16]>,
    > QpSolver<A, NX, NU, T, B, I>
{
    /// The QP of the last solve (or of `load_qp`) as a dense problem in the stacked inputs:
    /// `min 0.5 U'PU + q'U + c0, lb <= U <= ub, G U <= h`, every input row and (with a model)
    /// every condensed state row `F_i G_{i,.} U <= f_i - F_i xbar_i` a row of `G`; rows with an
    /// infinite right-hand side are left out. The format other QP solvers take (and
    /// `../shared/anchors/qp_bench.py --input`).
    ///
    /// # Allocation
    /// The returned vectors.
    pub fn dense_qp(&self) -> DenseQp<T> {
        let d = self.dims;
        let (n, h, m, mx) = (d.n(), d.horizon, d.input_rows, d.state_rows);
        let mut g = Vec::new();
        let mut rhs = Vec::new();
        let (gin, hin) = (self.part(Part::G), self.part(Part::H));
        for i in 0..h {
            for r in 0..m {
                let b = hin[i * m + r];
                if !b.is_finite() {
                    continue;
                }
                let mut row = vec![T::ZERO; n];
                row[i * NU..(i + 1) * NU]
                    .copy_from_slice(&gin[(i * m + r) * NU..(i * m + r + 1) * NU]);
                g.push(row);
                rhs.push(b);
            }
        }
        if !self.raw_mode {
            let (st_f, st_b, st_rhs) = (
                self.part(Part::F),
                self.part(Part::FRhs),
                self.part(Part::StRhs),
            );
            for i in 1..=h {
                for k in 0..mx {
                    let r = (i - 1) * mx + k;
                    if !st_b[r].is_finite() {
                        continue;
                    }
                    let mut row = vec![T::ZERO; n];
                    let f: [T; NX] = core::array::from_fn(|x| st_f[r * NX + x]);
                    condensed_state_row::<NX, NU, T>(self.part(Part::Gamma), h, i, &f, &mut row);
                    g.push(row);
                    rhs.push(st_rhs[r]);
                }
            }
        }
        DenseQp {
            n,
            p: self.hessian().to_vec(),
            q: self.linear_term().to_vec(),
            c0: self.c0,
            lb: self.part(Part::Lb).to_vec(),
            ub: self.part(Part::Ub).to_vec(),
            g,
            h: rhs,
        }
    }
}
