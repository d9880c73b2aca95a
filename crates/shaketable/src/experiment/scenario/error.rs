//! The error of a scenario spec: the field it names and why it is refused.

/// Errors in a scenario, naming the field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The field (dotted path, e.g. `variant.sync.k`) and why its value is refused.
    #[error("field `{field}`: {reason}")]
    Invalid { field: String, reason: String },
}

/// A [`ScenarioError::Invalid`] naming `field`.
pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}
