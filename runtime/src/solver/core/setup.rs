//! Setting up the condensed problem: settings, weights, stage scales, input sets, state
//! rows, model updates and raw QPs.

use super::*;

impl<
        A: Algorithm<NX, NU, T>,
        const NX: usize,
        const NU: usize,
        T: Real,
        B: AsRef<[T]> + AsMut<[T]>,
        I: AsRef<[u16]> + AsMut<[u16]>,
    > QpSolver<A, NX, NU, T, B, I>
{
    /// The sizes.
    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// The horizon `H`.
    pub fn horizon(&self) -> usize {
        self.dims.horizon
    }

    /// The algorithm's settings.
    pub fn settings(&self) -> &A::Settings {
        self.alg.settings()
    }

    /// Replaces the algorithm's settings; takes effect at the next `update_model` (or
    /// `load_qp`) for what is prepared there.
    ///
    /// # Errors
    /// [`SetupError::Setting`] naming the field out of range (the settings stay as they
    /// were).
    pub fn set_settings(&mut self, settings: A::Settings) -> Result<(), SetupError> {
        settings.validate()?;
        *self.alg.settings_mut() = settings;
        self.ready = false;
        Ok(())
    }

    /// The algorithm.
    pub fn algorithm(&self) -> &A {
        &self.alg
    }

    /// The algorithm with its own storage (scalars, indices), for its read-only queries.
    pub fn algorithm_storage(&self) -> (&A, &[T], &[u16]) {
        (
            &self.alg,
            &self.buf.as_ref()[self.dims.core_len()..],
            self.idx.as_ref(),
        )
    }

    /// Runs `f` on the algorithm and the problem's storage, for queries that need both.
    pub fn with_algorithm<R>(&mut self, f: impl FnOnce(&mut A, &mut Ctx<'_, NX, NU, T>) -> R) -> R {
        let (_, alg, mut ctx) = self.split();
        f(alg, &mut ctx)
    }

    /// Replaces the clock of the time caps and solve timings (`None`: no timing).
    pub fn set_clock(&mut self, clock: Option<ClockFn>) {
        self.clock = clock;
    }

    /// The weights.
    pub fn weights(&self) -> &Weights<NX, NU, T> {
        &self.cond.weights
    }

    /// Replaces the weights; takes effect at the next `update_model`.
    ///
    /// # Errors
    /// [`SetupError::BadWeight`] or [`SetupError::NonFinite`].
    pub fn set_weights(&mut self, weights: Weights<NX, NU, T>) -> Result<(), SetupError> {
        weights.validate()?;
        self.cond.weights = weights;
        self.ready = false;
        Ok(())
    }

    /// Per-stage multipliers of the weights (all 1 by default): `q` (H, states 1..H), `r` (H),
    /// `s` (H-1, increments). Zeros pad a shorter problem into this horizon. Takes effect at
    /// the next `update_model`.
    ///
    /// # Errors
    /// [`SetupError`] for a wrong length, a non-finite or negative multiplier, or `r <= 0`.
    pub fn set_stage_scales(&mut self, q: &[T], r: &[T], s: &[T]) -> Result<(), SetupError> {
        self.ready = false;
        let (cond, _, mut ctx) = self.split();
        cond.set_stage_scales(&mut ctx.cv, q, r, s)
    }

    /// The per-stage multipliers `(q, r, s)`.
    pub fn stage_scales(&self) -> StageScales<'_, T> {
        let h = self.dims.horizon;
        StageScales {
            q: self.part(Part::QScale),
            r: self.part(Part::RScale),
            s: &self.part(Part::SScale)[..h - 1],
        }
    }

    /// Replaces the input set: per stage `lb_i <= u_i <= ub_i` and `G_i u_i <= h_i` (`m`
    /// rows, the problem's rows per stage), given per stage or the same for all
    /// ([`InputLimits`]).
    ///
    /// # Errors
    /// [`SetupError::WrongSize`] for other lengths; [`SetupError::EmptyInputSet`] naming the
    /// stage whose limits conflict (the set stays as it was).
    ///
    /// # Allocation
    /// None.
    pub fn set_inputs(&mut self, limits: InputLimits<'_, NU, T>) -> Result<(), SetupError> {
        let d = self.dims;
        let m = d.input_rows;
        let stages = if limits.uniform { 1 } else { d.horizon };
        if limits.lb.len() != stages || limits.ub.len() != stages {
            return Err(SetupError::WrongSize {
                what: "input bounds (stages)",
                expected: stages,
                found: limits.lb.len().min(limits.ub.len()),
            });
        }
        if limits.g.len() != m * stages || limits.h.len() != m * stages {
            return Err(SetupError::WrongSize {
                what: "input rows",
                expected: m * stages,
                found: limits.g.len(),
            });
        }
        let stage = |i: usize| {
            let k = if limits.uniform { 0 } else { i };
            (
                &limits.lb[k],
                &limits.ub[k],
                &limits.g[k * m..(k + 1) * m],
                &limits.h[k * m..(k + 1) * m],
            )
        };
        for i in 0..stages {
            let (lb, ub, g, h) = stage(i);
            validate_stage(i, lb, ub, g, h)?;
        }
        self.ready = false;
        let poly_len = d.polygon_len();
        let (_, alg, mut ctx) = self.split();
        for i in 0..d.horizon {
            let (lb, ub, g, h) = stage(i);
            ctx.inputs.lb[i] = *lb;
            ctx.inputs.ub[i] = *ub;
            ctx.inputs.g[i * m..(i + 1) * m].copy_from_slice(g);
            ctx.inputs.h[i * m..(i + 1) * m].copy_from_slice(h);
            build_polygon(
                lb,
                ub,
                g,
                h,
                &mut ctx.inputs.poly[i * poly_len..(i + 1) * poly_len],
                ctx.poly_scratch,
            );
        }
        alg.inputs_changed(&mut ctx);
        Ok(())
    }

    /// [`QpSolver::set_inputs`] with limits per stage: `lb`, `ub` (`H` arrays), `g` (`H m`
    /// rows), `h` (`H m`).
    ///
    /// # Errors
    /// As [`QpSolver::set_inputs`].
    pub fn set_input_limits(
        &mut self,
        lb: &[[T; NU]],
        ub: &[[T; NU]],
        g: &[[T; NU]],
        h: &[T],
    ) -> Result<(), SetupError> {
        self.set_inputs(InputLimits::per_stage(lb, ub, g, h))
    }

    /// Stage `i`'s input set.
    pub fn input_set(&self, i: usize) -> StageSet<'_, NU, T> {
        let d = self.dims;
        let m = d.input_rows;
        let pl = d.polygon_len();
        let lb = self.part(Part::Lb);
        let ub = self.part(Part::Ub);
        StageSet {
            lo: lb[i * NU..(i + 1) * NU].try_into().expect("NU bounds"),
            hi: ub[i * NU..(i + 1) * NU].try_into().expect("NU bounds"),
            g: self.part(Part::G)[i * m * NU..(i + 1) * m * NU]
                .as_chunks::<NU>()
                .0,
            h: &self.part(Part::H)[i * m..(i + 1) * m],
            poly: &self.part(Part::Poly)[i * pl..(i + 1) * pl],
        }
    }

    /// Sets the state rows `F_i x_i <= f_i` for `i = 1..H` (`f`: `H mx` rows of `NX`, stage
    /// 1 first; `bounds`: `H mx`, `+inf` for an inactive row); takes effect at the next
    /// `update_model`.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite rows or NaN / `-inf` bounds.
    ///
    /// # Allocation
    /// None.
    pub fn set_state_rows(&mut self, f: &[T], bounds: &[T]) -> Result<(), SetupError> {
        let m = self.dims.horizon * self.dims.state_rows;
        check_len("state rows F", f, m * NX)?;
        check_len("state bounds f", bounds, m)?;
        check_finite("state rows F", f)?;
        check_bounds(bounds)?;
        self.ready = false;
        let (_, _, ctx) = self.split();
        ctx.st_f.as_flattened_mut().copy_from_slice(f);
        ctx.st_b.copy_from_slice(bounds);
        Ok(())
    }

    /// Changes only the state-row bounds `f_i` (no new set-up).
    ///
    /// # Errors
    /// [`SetupError`] for a wrong size or NaN / `-inf`.
    pub fn set_state_bounds(&mut self, bounds: &[T]) -> Result<(), SetupError> {
        check_len(
            "state bounds f",
            bounds,
            self.dims.horizon * self.dims.state_rows,
        )?;
        check_bounds(bounds)?;
        let (_, _, ctx) = self.split();
        ctx.st_b.copy_from_slice(bounds);
        Ok(())
    }

    /// Loads `A_i`, `B_i`, `c_i` (row-major blocks, stage after stage), condenses the Hessian
    /// and prepares the algorithm.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a Hessian the algorithm cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn update_model_flat(&mut self, a: &[T], b: &[T], c: &[T]) -> Result<(), SetupError> {
        self.ready = false;
        self.raw_mode = false;
        {
            let (cond, _, mut ctx) = self.split();
            cond.update_model(&mut ctx.cv, a, b, c)?;
        }
        self.prepare()
    }

    /// As [`QpSolver::update_model_flat`], then adds `extra` (column-major `n x n`,
    /// symmetric) to the Hessian: the second-order terms `E` of an exact-Hessian SQP about the
    /// linearisation point `u_lin` (`U_k`). The QP is then the GN model plus
    /// `(U - U_k)' E (U - U_k) / 2`: the gradient subtracts `E U_k` from `q` and adds
    /// `U_k' E U_k / 2` to `c0`, so that the model's gradient and value at `U_k` stay those of
    /// the nonlinear cost (adding `U' E U / 2` alone would shift the gradient by `E U_k`).
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data or a Hessian the algorithm cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn update_model_with_hessian_flat(
        &mut self,
        a: &[T],
        b: &[T],
        c: &[T],
        extra: &[T],
        u_lin: &[T],
    ) -> Result<(), SetupError> {
        self.ready = false;
        self.raw_mode = false;
        {
            let (cond, _, mut ctx) = self.split();
            cond.update_model_with_hessian(&mut ctx.cv, a, b, c, extra, u_lin)?;
        }
        self.prepare()
    }

    /// Loads a condensed QP `min 0.5 U'PU + q'U + c0` directly (`p` column-major `n x n`,
    /// symmetric positive definite), bypassing the model; the input set stays, the state
    /// rows are not used.
    ///
    /// # Errors
    /// [`SetupError`] for wrong sizes, non-finite data, asymmetry or a Hessian the algorithm
    /// cannot use.
    ///
    /// # Allocation
    /// None.
    pub fn load_qp(&mut self, p: &[T], q: &[T], c0: T) -> Result<(), SetupError> {
        self.ready = false;
        let n = self.dims.n();
        check_len("P", p, n * n)?;
        check_len("q", q, n)?;
        check_finite("P", p)?;
        check_finite("q", q)?;
        check_finite("c0", &[c0])?;
        check_symmetric(p, n)?;
        self.part_mut(Part::P).copy_from_slice(p);
        self.part_mut(Part::Q).copy_from_slice(q);
        self.c0 = c0;
        self.raw_mode = true;
        self.cond.model_set = false;
        self.prepare()
    }
}
