//! Analysis: error metrics, Welch H1 frequency responses, phase wrapping, response spectra
//! (Nigam-Jennings), THD.

pub mod frf;
pub mod metrics;
pub mod phase;
pub mod psd;
pub mod spectrum;
pub mod thd;
pub mod trs;

use thiserror::Error;

/// Errors from the analysis functions; each names the offending argument.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum AnalysisError {
    /// An argument is out of range.
    #[error("`{field}` is invalid: {reason}")]
    InvalidArgument {
        /// Argument name.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// A signal is too short for the analysis asked.
    #[error("`{field}` has {len} samples, at least {needed} are needed")]
    TooShort {
        /// Signal name.
        field: &'static str,
        /// Its length.
        len: usize,
        /// Minimum length.
        needed: usize,
    },
    /// Two signals that must have the same length do not.
    #[error("`{a}` has {len_a} samples but `{b}` has {len_b}")]
    LengthMismatch {
        /// First signal name.
        a: &'static str,
        /// Second signal name.
        b: &'static str,
        /// First length.
        len_a: usize,
        /// Second length.
        len_b: usize,
    },
    /// A sample is NaN or infinite.
    #[error("`{field}` sample {index} is not finite")]
    NotFinite {
        /// Signal name.
        field: &'static str,
        /// Index of the first bad sample.
        index: usize,
    },
}

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> AnalysisError {
    AnalysisError::InvalidArgument {
        field,
        reason: reason.into(),
    }
}

/// Check that a signal is at least `needed` long and finite.
pub(crate) fn check_signal(field: &'static str, x: &[f64], needed: usize) -> Result<(), AnalysisError> {
    if x.len() < needed {
        return Err(AnalysisError::TooShort {
            field,
            len: x.len(),
            needed,
        });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(AnalysisError::NotFinite { field, index });
    }
    Ok(())
}

/// Check that a sample step is positive and finite.
pub(crate) fn check_dt(dt: f64) -> Result<(), AnalysisError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(invalid("dt", format!("{dt} s is not a positive sample step")))
    }
}

pub(crate) fn check_same_len(
    a: &'static str,
    xa: &[f64],
    b: &'static str,
    xb: &[f64],
) -> Result<(), AnalysisError> {
    if xa.len() != xb.len() {
        return Err(AnalysisError::LengthMismatch {
            a,
            b,
            len_a: xa.len(),
            len_b: xb.len(),
        });
    }
    Ok(())
}
