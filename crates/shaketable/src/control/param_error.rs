//! The error returned when a controller's parameters fail validation.
//!
//! Every `XParams::validate` in `control` returns this error, naming the offending field so a
//! configuration file or CLI flag can be traced back.

use crate::validate::{self, InvalidValue, Rule};

/// A controller parameter is out of its valid range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid control parameter `{field}` = {value}: {reason}")]
pub struct ControlParamError {
    /// Name of the field (for per-DOF vectors: `field[index]`-style names are given by `index`).
    pub field: &'static str,
    /// Index inside a vector field, if the field is a vector.
    pub index: Option<usize>,
    /// The offending value.
    pub value: f64,
    /// What the value must satisfy.
    pub reason: &'static str,
}

impl ControlParamError {
    pub(crate) fn scalar(field: &'static str, value: f64, reason: &'static str) -> Self {
        Self {
            field,
            index: None,
            value,
            reason,
        }
    }
}

impl From<InvalidValue<'static>> for ControlParamError {
    /// The field, its index, the value and the rule's reason ([`InvalidValue::reason`]).
    fn from(e: InvalidValue<'static>) -> Self {
        Self {
            field: e.field,
            index: e.index,
            value: e.value,
            reason: e.reason(),
        }
    }
}

/// `value` must be finite and strictly positive ([`validate::positive`]).
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), ControlParamError> {
    Ok(validate::positive(field, value)?)
}

/// `value` must be finite and non-negative ([`validate::non_negative`]).
pub(crate) fn check_non_negative(field: &'static str, value: f64) -> Result<(), ControlParamError> {
    Ok(validate::non_negative(field, value)?)
}

/// Every element of `values` must be finite and non-negative (diagonal gain matrices).
pub(crate) fn check_non_negative_all(field: &'static str, values: &[f64]) -> Result<(), ControlParamError> {
    Ok(validate::check_each(field, values, Rule::NonNegative)?)
}

/// A corner frequency must be positive and below the Nyquist frequency of period `ts`.
pub(crate) fn check_corner_frequency(field: &'static str, hz: f64, ts: f64) -> Result<(), ControlParamError> {
    check_positive(field, hz)?;
    if hz < 0.5 / ts {
        Ok(())
    } else {
        Err(ControlParamError::scalar(
            field,
            hz,
            "must be below the Nyquist frequency 1/(2 ts)",
        ))
    }
}
