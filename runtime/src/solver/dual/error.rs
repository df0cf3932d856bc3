//! Set-up errors: what construction and the model updates reject. A solve never returns an
//! error; its outcome is a [`Status`](crate::solver::dual::Status).

use crate::setting::BadSetting;
use crate::solver::error::{HessianDefect, SetupError};
use core::fmt;

/// Why construction or a model update (`set_hessian`, `set_input_rows`, `set_dense_rows`)
/// was refused. Small and `Copy`, with the offending index or sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DualError {
    /// The layout is inconsistent (`reason` says how).
    BadLayout {
        /// What is wrong.
        reason: &'static str,
    },
    /// A setting is out of range.
    BadSetting(BadSetting),
    /// A caller-provided buffer is shorter than [`DualLayout::real_len`](crate::solver::dual::DualLayout::real_len)
    /// or [`DualLayout::index_len`](crate::solver::dual::DualLayout::index_len).
    BufferTooSmall {
        /// `"reals"` or `"indices"`.
        what: &'static str,
        /// Entries needed.
        needed: usize,
        /// Entries given.
        found: usize,
    },
    /// A matrix or vector has the wrong number of entries.
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// An entry is NaN or infinite.
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the first such entry (in the argument's own storage order).
        index: usize,
    },
    /// The Hessian is not (numerically) positive definite: the Cholesky pivot of `column`
    /// (the Schur complement left after the columns before it) is not above the tolerance.
    NotPositiveDefinite {
        /// The column whose pivot failed.
        column: usize,
        /// The pivot found.
        pivot: f64,
    },
    /// A Cholesky pivot passes the relative test but is below the square root of the
    /// smallest normal number (`P = 1e-300 I`, say): `P^{-1}` and the products with it
    /// overflow, so the Hessian is refused rather than solved into a meaningless status.
    TooSmall {
        /// The column whose pivot failed.
        column: usize,
        /// The pivot found.
        pivot: f64,
    },
}

impl fmt::Display for DualError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BadLayout { reason } => write!(f, "bad layout: {reason}"),
            Self::BadSetting(b) => write!(f, "{b}"),
            Self::BufferTooSmall {
                what,
                needed,
                found,
            } => {
                write!(
                    f,
                    "the {what} buffer holds {found} entries, {needed} are needed"
                )
            }
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => {
                write!(f, "`{what}` has {found} entries, {expected} expected")
            }
            Self::NonFinite { what, index } => write!(f, "`{what}` entry {index} is not finite"),
            Self::NotPositiveDefinite { column, pivot } => write!(
                f,
                "the Hessian is not positive definite: Cholesky pivot {pivot:e} at column {column}"
            ),
            Self::TooSmall { column, pivot } => write!(
                f,
                "the Hessian is too small to factor in this precision: Cholesky pivot {pivot:e} at column {column} is below sqrt(MIN_POSITIVE) (scale P and q up)"
            ),
        }
    }
}

impl core::error::Error for DualError {}

impl From<BadSetting> for DualError {
    fn from(b: BadSetting) -> Self {
        Self::BadSetting(b)
    }
}

impl From<DualError> for SetupError {
    fn from(e: DualError) -> Self {
        match e {
            DualError::BadLayout { reason } => {
                SetupError::Setting(BadSetting::new("dimensions", f64::NAN, reason))
            }
            DualError::BadSetting(b) => SetupError::Setting(b),
            DualError::BufferTooSmall {
                what,
                needed,
                found,
            } => SetupError::WrongSize {
                what,
                expected: needed,
                found,
            },
            DualError::DimensionMismatch {
                what,
                expected,
                found,
            } => SetupError::WrongSize {
                what,
                expected,
                found,
            },
            DualError::NonFinite { what, index } => SetupError::NonFinite { what, index },
            DualError::NotPositiveDefinite { column, pivot } => SetupError::NotPositiveDefinite {
                defect: HessianDefect::Pivot {
                    pivot: column,
                    value: pivot,
                },
            },
            DualError::TooSmall { column, pivot } => SetupError::NotPositiveDefinite {
                defect: HessianDefect::TooSmall {
                    pivot: column,
                    value: pivot,
                },
            },
        }
    }
}
