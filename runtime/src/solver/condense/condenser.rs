//! [`Condenser`]: condensing alone, on its own storage.

use super::*;

/// Builds the condensed `P` (column-major, `n x n`, `n = NU H`), `q` and `c0` on its own
/// storage; the solvers embed the same parts in theirs.
///
/// # Allocation
/// Only in [`Condenser::new`] (one `Vec`); with another buffer `B`, none.
#[derive(Clone, Debug)]
pub struct Condenser<const NX: usize, const NU: usize, T = f64, B = DefaultBuffer<T>> {
    state: CondState<NX, NU, T>,
    dims: Dims,
    buf: B,
}

#[cfg(feature = "std")]
impl<const NX: usize, const NU: usize, T: Real> Condenser<NX, NU, T, Vec<T>> {
    /// A condenser for `horizon` stages.
    ///
    /// # Errors
    /// [`SetupError`] when the weights are invalid or `horizon == 0`.
    ///
    /// # Allocation
    /// Allocates all storage (about `(NU H)^2 + NX NU H^2` scalars).
    pub fn new(horizon: usize, weights: Weights<NX, NU, T>) -> Result<Self, SetupError> {
        let dims = Dims::new(NX, NU, horizon, 0, 0);
        let len = Self::storage_len(&dims);
        Self::with_buffer(horizon, weights, vec![T::ZERO; len])
    }
}

impl<const NX: usize, const NU: usize, T: Real, B: AsRef<[T]> + AsMut<[T]>>
    Condenser<NX, NU, T, B>
{
    /// Scalars of the storage for `dims`.
    pub const fn storage_len(dims: &Dims) -> usize {
        // The condenser's parts: those before the QP's gradient.
        dims.core_parts().start(Part::Q)
    }

    /// A condenser on the given storage (at least [`Condenser::storage_len`] scalars).
    ///
    /// # Errors
    /// [`SetupError`] when the weights are invalid, `horizon == 0` or the buffer is short.
    pub fn with_buffer(
        horizon: usize,
        weights: Weights<NX, NU, T>,
        mut buf: B,
    ) -> Result<Self, SetupError> {
        let state = CondState::new(horizon, weights)?;
        let dims = Dims::new(NX, NU, horizon, 0, 0);
        let len = Self::storage_len(&dims);
        if buf.as_ref().len() < len {
            return Err(SetupError::WrongSize {
                what: "condenser buffer",
                expected: len,
                found: buf.as_ref().len(),
            });
        }
        let mut c = Carver::new(buf.as_mut());
        let mut v = CondView::carve(&dims, &mut c);
        state.init(&mut v);
        Ok(Self { state, dims, buf })
    }

    fn view(&mut self) -> (&mut CondState<NX, NU, T>, CondView<'_, NX, NU, T>) {
        let mut c = Carver::new(self.buf.as_mut());
        (&mut self.state, CondView::carve(&self.dims, &mut c))
    }

    fn part(&self, p: Part) -> &[T] {
        &self.buf.as_ref()[self.dims.core_parts().range(p)]
    }

    /// Horizon `H`.
    pub fn horizon(&self) -> usize {
        self.state.horizon
    }

    /// The weights.
    pub fn weights(&self) -> &Weights<NX, NU, T> {
        &self.state.weights
    }

    /// Loads the model and condenses the Hessian. `a`: H blocks `NX x NX` row-major, stage after
    /// stage; `b`: H blocks `NX x NU`; `c`: H vectors.
    ///
    /// # Errors
    /// [`SetupError::WrongSize`] or [`SetupError::NonFinite`].
    ///
    /// # Allocation
    /// None.
    pub fn update_model(&mut self, a: &[T], b: &[T], c: &[T]) -> Result<(), SetupError> {
        let (st, mut v) = self.view();
        st.update_model(&mut v, a, b, c)
    }

    /// The condensed Hessian `P` (column-major, `n x n`).
    pub fn hessian(&self) -> &[T] {
        self.part(Part::P)
    }

    /// The right-hand side: writes `q` (length `n`) and returns `c0`, for the initial state
    /// `x0`, state references `refs` (`r_1..r_H`, `NX H`), input references `u_ref` (`NU H`)
    /// and, when the weights anchor the first increment, the input applied last.
    ///
    /// # Allocation
    /// None.
    ///
    /// # Panics
    /// When a slice has the wrong length.
    pub fn gradient(
        &mut self,
        x0: &[T],
        refs: &[T],
        u_ref: &[T],
        u_prev: Option<&[T]>,
        q: &mut [T],
    ) -> T {
        let (st, mut v) = self.view();
        st.gradient(&mut v, x0, refs, u_ref, u_prev, q)
    }
}
