//! Parameter validation errors shared by the hydraulic and plant models.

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

/// Require `value > 0` and finite.
pub fn positive(field: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Require `value >= 0` and finite.
pub fn non_negative(field: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            value,
            reason: "must be finite and >= 0",
        })
    }
}

/// Require a finite value.
pub fn finite(field: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            value,
            reason: "must be finite",
        })
    }
}

/// Require `lo <= value <= hi`.
pub fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError {
            field: field.to_string(),
            value,
            reason: "out of the allowed range",
        })
    }
}
