//! The error of the hydraulic design: a spec or record the design cannot be made from.

use thiserror::Error;

/// Why a design could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// The spec text is not valid TOML for the spec (syntax, unknown field, wrong type); the
    /// message is toml's, with line, column and field name.
    #[error("spec: {0}")]
    Toml(String),
    /// A record the power supply cannot be sized from (too short, or without motion).
    #[error("record {name}: {reason}")]
    Record {
        /// The record's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A field with a value the design cannot use.
    #[error("spec field `{field}`: {reason}")]
    InvalidField {
        /// The TOML path, e.g. `table.table_mass_t`.
        field: String,
        /// What is wrong.
        reason: String,
    },
}
