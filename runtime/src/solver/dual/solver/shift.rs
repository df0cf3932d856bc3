//! The receding-horizon shift of the working set.

use super::*;

impl<T: Real, B: AsRef<[T]> + AsMut<[T]>, I: AsRef<[u16]> + AsMut<[u16]>> DualQp<T, B, I> {
    /// Moves every stage's working-set rows one stage earlier for the next tick of a
    /// receding horizon: stage 0's rows leave; the last stage's rows stay there too when
    /// `repeat_last` (else the last stage starts empty). Dense rows shift by
    /// `dense_rows / stages` when that divides evenly, else they leave. Multipliers move with
    /// their rows. The next [`WarmStart::Previous`](crate::solver::WarmStart) solve re-adds the shifted set.
    ///
    /// # Allocation
    /// None.
    pub fn shift_working_set(&mut self, repeat_last: bool) {
        let lay = self.layout;
        let (n, nu, mi, stages) = (lay.n, lay.nu, lay.input_rows, lay.stages);
        let ni = lay.total_input_rows();
        let per_dense = if lay.dense_rows.is_multiple_of(stages) {
            lay.dense_rows / stages
        } else {
            0
        };
        let w = Work::carve(self.reals.as_mut(), self.indices.as_mut(), &self.off);
        let k = self.st.nact;
        // Shifted entries first, then the repeated last-stage ones.
        let mut c = 0;
        for pass in 0..2 {
            for i in 0..k {
                let code = w.ws[i];
                let idx = Ctx::<T>::idx(code);
                let (stage, width) = if idx < n {
                    (idx / nu, nu)
                } else if idx < n + ni {
                    ((idx - n) / mi, mi)
                } else if let Some(stage) = (idx - n - ni).checked_div(per_dense) {
                    (stage, per_dense)
                } else {
                    continue;
                };
                let new = if pass == 0 {
                    if stage == 0 {
                        continue;
                    }
                    code - width as u16
                } else {
                    if !(repeat_last && stage == stages - 1) {
                        continue;
                    }
                    code
                };
                if c < w.pending.len() {
                    w.pending[c] = new;
                    w.lams[c] = w.lam[i];
                    c += 1;
                }
            }
        }
        for i in 0..k {
            w.state[Ctx::<T>::idx(w.ws[i])] = 0;
        }
        for i in 0..c {
            w.ws[i] = w.pending[i];
            w.lam[i] = w.lams[i];
            w.state[Ctx::<T>::idx(w.ws[i])] = 1;
        }
        self.st.nact = c;
        self.st.sing = NONE;
        self.st.factor_ok = false;
    }
}
