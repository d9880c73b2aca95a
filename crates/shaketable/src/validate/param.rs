//! The parameter error that names the rejected field, and the range checks that give it,
//! shared by the hydraulic and plant models and the valve tuning of the I/O contract.

use super::InvalidValue;
use crate::validate;

/// A parameter failed validation; `field` names it (dotted path, e.g. `horizontal.valve.rated_flow`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{field}` = {}: {reason}", crate::limits::num(*value))]
pub struct ParamError {
    /// Dotted path of the offending field.
    pub field: String,
    /// The offending value.
    pub value: f64,
    /// Why it is rejected.
    pub reason: &'static str,
}

impl ParamError {
    /// Prefix the field path with `parent.` (used when a nested struct is validated).
    pub fn within(mut self, parent: &str) -> Self {
        self.field = format!("{parent}.{}", self.field);
        self
    }
}

impl From<InvalidValue<'_>> for ParamError {
    /// The field, the value and the rule's reason ([`crate::validate::Rule::reason`]).
    fn from(e: InvalidValue<'_>) -> Self {
        Self {
            field: e.field.to_string(),
            value: e.value,
            reason: e.reason(),
        }
    }
}

/// Require `value > 0` and finite ([`validate::positive`]).
pub fn positive(field: &str, value: f64) -> Result<(), ParamError> {
    Ok(validate::positive(field, value)?)
}

/// Require `value >= 0` and finite ([`validate::non_negative`]).
pub fn non_negative(field: &str, value: f64) -> Result<(), ParamError> {
    Ok(validate::non_negative(field, value)?)
}

/// Require a finite value ([`validate::finite`]).
pub fn finite(field: &str, value: f64) -> Result<(), ParamError> {
    Ok(validate::finite(field, value)?)
}

/// Require `lo <= value <= hi` ([`validate::in_range`]).
pub fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    Ok(validate::in_range(field, value, lo, hi)?)
}
