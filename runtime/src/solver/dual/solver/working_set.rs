//! The working set's factor: a row transformed and added, removed, popped, rebuilt.

use super::*;

impl<'a, T: Real> Ctx<'a, T> {
    /// Writes `m = L^{-1} a` of row `code` into `slot` (entries before the returned start,
    /// zero, are neither written nor read) and its primal direction `z = L'^{-1} m = P^{-1} a`.
    #[inline(always)]
    pub(super) fn transform<const F: bool>(&mut self, code: u16, slot: usize) -> usize {
        let (n, nu) = (self.lay.n, self.lay.nu);
        let ni = self.lay.total_input_rows();
        let w = &mut self.w;
        let row = &mut w.m[slot * n..(slot + 1) * n];
        let i = Self::idx(code);
        let s;
        if i < n {
            s = i;
            row[s..].fill(T::ZERO);
            row[s] = if code & LOWER != 0 { -T::ONE } else { T::ONE };
        } else if i < n + ni {
            let r = i - n;
            s = (r / self.lay.input_rows) * nu;
            row[s..].fill(T::ZERO);
            row[s..s + nu].copy_from_slice(&w.gin[r * nu..(r + 1) * nu]);
        } else {
            let k = i - n - ni;
            let (a, b) = (w.span[2 * k] as usize, w.span[2 * k + 1] as usize);
            s = a;
            row[a..b].copy_from_slice(&w.ad[k * n + a..k * n + b]);
            row[b..].fill(T::ZERO);
        }
        kernels::forward::<T, F>(w.l, w.linv, n, row, s);
        let z = &mut w.z[slot * n..(slot + 1) * n];
        z[..s].fill(T::ZERO);
        z[s..].copy_from_slice(&row[s..]);
        kernels::backward::<T, F>(w.lr, w.linv, n, z);
        s
    }

    /// Appends `code` to the working set with multiplier `lam0`; marks it singular when it
    /// depends on the rows before it.
    #[inline(always)]
    pub(super) fn add<const F: bool>(&mut self, code: u16, lam0: T, data: &Data<T>) {
        let n = self.lay.n;
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let slot = self.w.free[kmax - k - 1] as usize;
        let s = self.transform::<F>(code, slot);
        let b = self.rhs::<F>(data, code);
        let w = &mut self.w;
        let mrow = &w.m[slot * n + s..(slot + 1) * n];
        let e = dot::<T, F>(mrow, &w.w0[s..n]);
        let gkk = dot::<T, F>(mrow, mrow);
        for i in 0..k {
            let si = w.start[i] as usize;
            let lo = s.max(si);
            let mi = &w.m[w.slot[i] as usize * n..(w.slot[i] as usize + 1) * n];
            w.gcol[i] = dot::<T, F>(&mi[lo..], &w.m[slot * n + lo..(slot + 1) * n]);
        }
        let dk = ldl::add(w.ldl, w.d, k, w.gcol, gkk);
        w.ws[k] = code;
        w.slot[k] = slot as u16;
        w.start[k] = s as u16;
        w.gdiag[k] = gkk;
        w.lam[k] = lam0;
        w.e[k] = e;
        w.dv[k] = b - e;
        w.state[Self::idx(code)] = 1;
        self.st.nact = k + 1;
        if !(dk > self.set.zero_tol * gkk) || k == n {
            w.d[k] = T::ZERO;
            self.st.sing = k;
        }
    }

    /// Removes working-set entry `r` (its multiplier is dropped).
    #[inline(always)]
    pub(super) fn remove<const F: bool>(&mut self, r: usize) {
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let w = &mut self.w;
        w.state[Self::idx(w.ws[r])] = 0;
        w.free[kmax - k] = w.slot[r];
        ldl::remove(w.ldl, w.d, k, r, w.gcol);
        for i in r..k - 1 {
            w.ws[i] = w.ws[i + 1];
            w.slot[i] = w.slot[i + 1];
            w.start[i] = w.start[i + 1];
            w.lam[i] = w.lam[i + 1];
            w.e[i] = w.e[i + 1];
            w.dv[i] = w.dv[i + 1];
            w.gdiag[i] = w.gdiag[i + 1];
        }
        self.st.nact = k - 1;
        self.st.reuse = self.st.reuse.min(r);
        if self.st.sing != NONE {
            // The dependent row was last; removing a row of its combination frees it.
            let s = k - 2;
            if w.d[s] > self.set.zero_tol * w.gdiag[s] && s < self.lay.n {
                self.st.sing = NONE;
            } else {
                w.d[s] = T::ZERO;
                self.st.sing = s;
            }
        }
    }

    /// Pops the last entry without touching the factor of the others (it is the last row).
    #[inline(always)]
    pub(super) fn pop<const F: bool>(&mut self) {
        let k = self.st.nact;
        let kmax = self.lay.max_active();
        let w = &mut self.w;
        w.state[Self::idx(w.ws[k - 1])] = 0;
        w.free[kmax - k] = w.slot[k - 1];
        self.st.nact = k - 1;
        self.st.sing = NONE;
        self.st.reuse = self.st.reuse.min(k - 1);
    }

    /// Re-adds `pending[..count]` with the multipliers `lams[..count]`, skipping unknown
    /// codes, duplicates, rows with an infinite right-hand side and dependent rows.
    #[inline(always)]
    pub(super) fn rebuild<const F: bool>(&mut self, count: usize, data: &Data<T>) {
        let n = self.lay.n;
        let total = self.lay.constraints();
        for t in 0..count {
            let code = self.w.pending[t];
            let i = Self::idx(code);
            if i >= total || (code & LOWER != 0 && i >= n) || self.w.state[i] != 0 {
                continue;
            }
            if self.st.nact >= n || !self.rhs::<F>(data, code).is_finite() {
                continue;
            }
            let lam0 = self.w.lams[t].max(T::ZERO);
            self.add::<F>(code, lam0, data);
            if self.st.sing != NONE {
                self.pop::<F>();
            }
        }
    }
}
