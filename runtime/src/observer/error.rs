//! Setup errors of the RESO core.
//!
//! `Display` and `core::error::Error` are written by hand rather than derived with
//! `thiserror`, because this module must build without `std` and the workspace's
//! `thiserror` is the `std` flavour.

use core::fmt;

/// A RESO setting or command is unusable. Each variant names the parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResoError {
    /// The parameter is NaN or infinite.
    NonFinite {
        /// Field name, e.g. `"eps"`.
        name: &'static str,
    },
    /// The parameter is finite but outside its range.
    OutOfRange {
        /// Field name, e.g. `"k_v"`.
        name: &'static str,
        /// The range it must be in, e.g. `"k < 0"`.
        requirement: &'static str,
    },
}

impl fmt::Display for ResoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResoError::NonFinite { name } => write!(f, "RESO parameter `{name}` is not finite"),
            ResoError::OutOfRange { name, requirement } => {
                write!(
                    f,
                    "RESO parameter `{name}` is out of range: need {requirement}"
                )
            }
        }
    }
}

impl core::error::Error for ResoError {}

impl ResoError {
    /// The parameter this error names.
    pub fn name(&self) -> &'static str {
        match self {
            ResoError::NonFinite { name } | ResoError::OutOfRange { name, .. } => name,
        }
    }
}

pub(crate) fn check_finite(name: &'static str, x: f64) -> Result<(), ResoError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ResoError::NonFinite { name })
    }
}

pub(crate) fn check_positive(name: &'static str, x: f64) -> Result<(), ResoError> {
    check_finite(name, x)?;
    if x > 0.0 {
        Ok(())
    } else {
        Err(ResoError::OutOfRange {
            name,
            requirement: "> 0",
        })
    }
}
