//! Setup errors: bad data given to `new`, `update_model`, `load_qp` or a setter. Plain `Copy`
//! values without heap-allocated text, so that they exist without `std`.

use crate::real::Real;
use crate::setting::BadSetting;

/// Why a solver could not be set up or updated.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// A value that must be finite is not.
    #[error("{what} has a non-finite entry at index {index}")]
    NonFinite {
        /// The argument.
        what: &'static str,
        /// Flat index of the first bad entry.
        index: usize,
    },
    /// A slice has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    WrongSize {
        /// The argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// The input set of a stage is empty or cannot be used.
    #[error("stage {stage}: the input limits conflict: {conflict}")]
    EmptyInputSet {
        /// The stage.
        stage: usize,
        /// Which limits conflict.
        conflict: InputConflict,
    },
    /// A weight matrix is not symmetric positive (semi)definite as required.
    #[error("weight {what} is invalid: {defect}")]
    BadWeight {
        /// The weight.
        what: &'static str,
        /// What is wrong.
        defect: WeightDefect,
    },
    /// The (condensed or loaded) Hessian is not positive definite, or not symmetric.
    #[error("the Hessian is not symmetric positive definite: {defect}")]
    NotPositiveDefinite {
        /// What failed.
        defect: HessianDefect,
    },
    /// A settings field is out of range.
    #[error(transparent)]
    Setting(#[from] BadSetting),
}

/// Which limits of a stage's input set conflict.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum InputConflict {
    /// A lower bound above its upper bound (or a NaN bound).
    #[error("lb[{input}] = {lb} > ub[{input}] = {ub}")]
    Bounds {
        /// The input.
        input: usize,
        /// Its lower bound.
        lb: f64,
        /// Its upper bound.
        ub: f64,
    },
    /// A row with a non-finite coefficient or a NaN / `-inf` right-hand side.
    #[error("row {row} is not finite")]
    RowNotFinite {
        /// The row.
        row: usize,
    },
    /// A row of zeros with a negative right-hand side.
    #[error("row {row} reads 0 <= {rhs}")]
    ZeroRow {
        /// The row.
        row: usize,
        /// Its right-hand side.
        rhs: f64,
    },
    /// Rows on the inputs are supported for two inputs only.
    #[error("linear input rows need exactly 2 inputs, this problem has {nu}")]
    RowsNeedTwoInputs {
        /// The problem's inputs.
        nu: usize,
    },
    /// No input satisfies the box and the rows together.
    #[error("no input satisfies all of: box [{lo0}, {hi0}] x [{lo1}, {hi1}] and its {rows} rows")]
    NoFeasiblePoint {
        /// Bounds of input 0.
        lo0: f64,
        /// Upper bound of input 0.
        hi0: f64,
        /// Lower bound of input 1.
        lo1: f64,
        /// Upper bound of input 1.
        hi1: f64,
        /// Rows of the stage.
        rows: usize,
    },
}

/// What is wrong with a weight matrix.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum WeightDefect {
    /// `m[i][j] != m[j][i]`.
    #[error("not symmetric: [{i}][{j}] = {ij} but [{j}][{i}] = {ji}")]
    NotSymmetric {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// `m[i][j]`.
        ij: f64,
        /// `m[j][i]`.
        ji: f64,
    },
    /// A Cholesky pivot is not positive (with a tiny shift for semidefinite weights).
    #[error("not positive {} (pivot {pivot} = {value:e})", if *definite { "definite" } else { "semidefinite" })]
    NotDefinite {
        /// The pivot.
        pivot: usize,
        /// Its value.
        value: f64,
        /// Definiteness was required (else semidefiniteness).
        definite: bool,
    },
}

/// Why a Hessian cannot be used.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum HessianDefect {
    /// A diagonal entry is not positive.
    #[error("diagonal entry {index} is {value}")]
    Diagonal {
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `P[i][j] != P[j][i]`.
    #[error("P is not symmetric: P[{i}][{j}] = {ij} but P[{j}][{i}] = {ji}")]
    NotSymmetric {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// `P[i][j]`.
        ij: f64,
        /// `P[j][i]`.
        ji: f64,
    },
    /// The power iteration for the step size did not give a positive eigenvalue.
    #[error("power iteration gave {value}")]
    PowerIteration {
        /// The estimate.
        value: f64,
    },
    /// A Cholesky pivot is positive but below the square root of the smallest normal
    /// number: `P^{-1}` and the products with it overflow, so no answer could be trusted.
    #[error(
        "Cholesky pivot {pivot} is {value:e}, below sqrt(MIN_POSITIVE): too small to factor in this precision (scale P and q up)"
    )]
    TooSmall {
        /// The pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// A Cholesky pivot is not positive.
    #[error("Cholesky pivot {pivot} is {value:e}")]
    Pivot {
        /// The pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
}

/// `Err(NonFinite)` at the first non-finite entry.
pub(crate) fn check_finite<T: Real>(what: &'static str, v: &[T]) -> Result<(), SetupError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SetupError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// `Err(WrongSize)` unless `v.len() == expected`.
pub(crate) fn check_len<X>(what: &'static str, v: &[X], expected: usize) -> Result<(), SetupError> {
    if v.len() != expected {
        return Err(SetupError::WrongSize {
            what,
            expected,
            found: v.len(),
        });
    }
    Ok(())
}
