//! Setup errors: bad data given to `new`, `update_model` or `load_qp`.

/// Why a solver could not be set up or updated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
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
    /// The input set of a stage is empty.
    #[error("stage {stage}: the input limits conflict: {detail}")]
    EmptyInputSet {
        /// The stage.
        stage: usize,
        /// Which limits conflict.
        detail: String,
    },
    /// A weight matrix is not symmetric positive (semi)definite as required.
    #[error("weight {what} is invalid: {detail}")]
    BadWeight {
        /// The weight.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The condensed Hessian is not positive definite (or not symmetric).
    #[error("the condensed Hessian is not positive definite: {detail}")]
    NotPositiveDefinite {
        /// What failed.
        detail: String,
    },
    /// A settings field is out of range.
    #[error("setting {name} = {value} is invalid: {reason}")]
    BadSetting {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range allowed.
        reason: &'static str,
    },
}

pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SetupError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SetupError::NonFinite { what, index }),
        None => Ok(()),
    }
}

pub(crate) fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), SetupError> {
    if v.len() != expected {
        return Err(SetupError::WrongSize {
            what,
            expected,
            found: v.len(),
        });
    }
    Ok(())
}
