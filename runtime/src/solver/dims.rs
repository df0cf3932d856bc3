//! Sizes, and the one buffer every solver's storage is carved from.
//!
//! A solver owns one slice of scalars (`B: AsRef<[T]> + AsMut<[T]>`: a `Vec` on the host, a
//! fixed-size array in a generated solver without `std`) and one slice of indices. Its
//! layout is a function of [`Dims`] alone, written once as a list of lengths
//! ([`Dims::core_parts`]) that both the length (`const fn`, so a generated solver sizes its
//! arrays at compile time) and the carving ([`Carver`]) walk in the same order.

/// The sizes of a condensed problem: `nx` states, `nu` inputs, `horizon` stages,
/// `input_rows` linear rows per stage on that stage's inputs, `state_rows` linear rows per
/// stage on that stage's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// States.
    pub nx: usize,
    /// Inputs.
    pub nu: usize,
    /// Stages `H`.
    pub horizon: usize,
    /// Input rows `G_i u_i <= h_i` per stage.
    pub input_rows: usize,
    /// State rows `F_i x_i <= f_i` per stage (`i = 1..H`).
    pub state_rows: usize,
}

/// The parts of the shared storage, in carving order ([`Dims::core_parts`] gives their
/// lengths): the condenser's, up to [`Part::HessShift`], then the QP's and the input set's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
pub(crate) enum Part {
    /// State-weight scale per stage.
    QScale,
    /// Input-weight scale per stage.
    RScale,
    /// Rate-weight scale per stage pair.
    SScale,
    /// `A_i`.
    A,
    /// `B_i`.
    B,
    /// `c_i`.
    C,
    /// The sensitivities `Gamma_{i,j}`.
    Gamma,
    /// The condensed Hessian `P`.
    P,
    /// The free response `xbar`.
    Xbar,
    /// Scratch of the backward recursion.
    W,
    /// `E U_k` of the second-order terms.
    HessShift,
    /// The condensed gradient `q`.
    Q,
    /// The solution.
    Sol,
    /// Lower bounds.
    Lb,
    /// Upper bounds.
    Ub,
    /// Input rows `G`.
    G,
    /// Their right-hand sides `h`.
    H,
    /// State rows `F`.
    F,
    /// Their right-hand sides `f`.
    FRhs,
    /// Polygons of the input set.
    Poly,
    /// Clipping scratch (two vertex lists).
    PolyScratch,
    /// State-row right-hand sides `f_i - F_i xbar_i`.
    StRhs,
    /// Scratch (`P U`).
    Scratch,
}

/// How many parts [`Dims::core_parts`] lists.
pub(crate) const CORE_PARTS: usize = Part::Scratch as usize + 1;

/// The lengths of the shared storage's parts, read by name.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CoreParts([usize; CORE_PARTS]);

impl CoreParts {
    /// The length of part `p`.
    pub(crate) const fn len(&self, p: Part) -> usize {
        self.0[p as usize]
    }

    /// Where part `p` starts.
    pub(crate) const fn start(&self, p: Part) -> usize {
        self.sum_before(p as usize)
    }

    /// The total length of the parts before index `k`.
    pub(crate) const fn sum_before(&self, k: usize) -> usize {
        let mut s = 0;
        let mut i = 0;
        while i < k {
            s += self.0[i];
            i += 1;
        }
        s
    }

    /// The range of part `p` in the storage.
    pub(crate) const fn range(&self, p: Part) -> core::ops::Range<usize> {
        let a = self.start(p);
        a..a + self.len(p)
    }
}

impl Dims {
    /// The sizes.
    pub const fn new(
        nx: usize,
        nu: usize,
        horizon: usize,
        input_rows: usize,
        state_rows: usize,
    ) -> Self {
        Self {
            nx,
            nu,
            horizon,
            input_rows,
            state_rows,
        }
    }

    /// Decision variables `nu H`.
    pub const fn n(&self) -> usize {
        self.nu * self.horizon
    }

    /// Vertex capacity of one stage's input polygon: the box clipped by every row adds at
    /// most one vertex per row.
    pub const fn polygon_capacity(&self) -> usize {
        4 + self.input_rows
    }

    /// Scalars of one stage's polygon (0 without rows or with `nu != 2`): the vertex count,
    /// then the vertices (2 each), edges with their inverse squared lengths (3 each) and
    /// outward normals with offsets (3 each).
    pub const fn polygon_len(&self) -> usize {
        if self.input_rows == 0 || self.nu != 2 {
            0
        } else {
            1 + 8 * self.polygon_capacity()
        }
    }

    /// The lengths of the shared storage, in carving order: the condenser's (stage scales,
    /// model, sensitivities, Hessian, free response, recursion scratch, second-order shift),
    /// then the problem's (linear term, solution, bounds, input rows, state rows, input
    /// polygons and their clipping scratch, the state rows' right-hand sides, a scratch
    /// vector).
    pub(crate) const fn core_parts(&self) -> CoreParts {
        let (nx, nu, h, n) = (self.nx, self.nu, self.horizon, self.n());
        let s_len = if h > 1 { h - 1 } else { 1 };
        let m = self.input_rows;
        let mx = self.state_rows;
        // In the order of `Part`.
        CoreParts([
            h,                               // q_scale
            h,                               // r_scale
            s_len,                           // s_scale
            h * nx * nx,                     // A
            h * nx * nu,                     // B
            h * nx,                          // c
            h * h * nx * nu,                 // sensitivities
            n * n,                           // P
            (h + 1) * nx,                    // free response
            h * nx * nu,                     // W (recursion scratch)
            n,                               // E U_k
            n,                               // q
            n,                               // solution
            n,                               // lb
            n,                               // ub
            h * m * nu,                      // G
            h * m,                           // h
            h * mx * nx,                     // F
            h * mx,                          // f
            h * self.polygon_len(),          // polygons
            2 * self.polygon_capacity() * 2, // clipping scratch (two vertex lists)
            h * mx,                          // state-row right-hand sides f_i - F_i xbar_i
            n,                               // scratch (P U)
        ])
    }

    /// Scalars of the shared storage.
    pub const fn core_len(&self) -> usize {
        self.core_parts().sum_before(CORE_PARTS)
    }
}

/// Hands out consecutive pieces of one buffer.
pub(crate) struct Carver<'a, T> {
    rest: &'a mut [T],
}

impl<'a, T> Carver<'a, T> {
    pub(crate) fn new(buf: &'a mut [T]) -> Self {
        Self { rest: buf }
    }

    /// The next `len` elements.
    ///
    /// # Panics
    /// When fewer remain (a layout bug, not an input error).
    #[inline]
    pub(crate) fn take(&mut self, len: usize) -> &'a mut [T] {
        let (a, b) = core::mem::take(&mut self.rest).split_at_mut(len);
        self.rest = b;
        a
    }

    /// The next `count` arrays of `K`.
    #[inline]
    pub(crate) fn arrays<const K: usize>(&mut self, count: usize) -> &'a mut [[T; K]] {
        let (a, rest) = self.take(count * K).as_chunks_mut::<K>();
        debug_assert!(rest.is_empty());
        a
    }

    /// The next `count` matrices of `R x C` (row-major: `[row][col]`).
    #[inline]
    pub(crate) fn matrices<const R: usize, const C: usize>(
        &mut self,
        count: usize,
    ) -> &'a mut [[[T; C]; R]] {
        let (a, rest) = self.arrays::<C>(count * R).as_chunks_mut::<R>();
        debug_assert!(rest.is_empty());
        a
    }

    /// What is left.
    pub(crate) fn rest(self) -> &'a mut [T] {
        self.rest
    }
}

/// A buffer of `N` scalars for a solver whose sizes are known at compile time: a heap
/// vector with `std` (so that large horizons do not land on the stack), an array without.
#[derive(Clone, Debug)]
pub struct Buffer<T, const N: usize> {
    #[cfg(feature = "std")]
    data: std::vec::Vec<T>,
    #[cfg(not(feature = "std"))]
    data: [T; N],
}

impl<T: Copy, const N: usize> Buffer<T, N> {
    /// `N` copies of `value`.
    ///
    /// # Allocation
    /// With `std`, one vector of `N`.
    pub fn filled(value: T) -> Self {
        Self {
            #[cfg(feature = "std")]
            data: std::vec![value; N],
            #[cfg(not(feature = "std"))]
            data: [value; N],
        }
    }
}

impl<T, const N: usize> AsRef<[T]> for Buffer<T, N> {
    fn as_ref(&self) -> &[T] {
        &self.data[..]
    }
}

impl<T, const N: usize> AsMut<[T]> for Buffer<T, N> {
    fn as_mut(&mut self) -> &mut [T] {
        &mut self.data[..]
    }
}

/// The default scalar storage of a solver: a vector with `std`.
#[cfg(feature = "std")]
pub type DefaultBuffer<T> = std::vec::Vec<T>;
/// The default scalar storage of a solver: without `std` there is no default; name a
/// [`Buffer`] of the length the solver needs.
#[cfg(not(feature = "std"))]
pub type DefaultBuffer<T> = Buffer<T, 0>;
