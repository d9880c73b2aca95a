//! The errors of the simulated plant.

use crate::hydraulics::ParamError;

/// Errors of the simulated plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Parameters rejected.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// `commands` / `measurements` slices do not have one entry per table.
    #[error("expected {expected} per-table entries, got {got}")]
    WrongTableCount {
        /// Number of tables.
        expected: usize,
        /// Length passed in.
        got: usize,
    },
    /// A command contained NaN or infinity.
    #[error("non-finite command for table {table}")]
    NonFiniteCommand {
        /// Table index.
        table: usize,
    },
    /// The state became non-finite (should not happen with valid parameters).
    #[error("simulation diverged on table {table} at t = {time} s")]
    Diverged {
        /// Table index.
        table: usize,
        /// Simulated time.
        time: f64,
    },
    /// A table index past the plant's tables.
    #[error("table {table} does not exist (the plant has {tables})")]
    NoSuchTable {
        /// Table index asked for.
        table: usize,
        /// Number of tables.
        tables: usize,
    },
    /// Index out of range in a fault/tuning call.
    #[error("no table {table} / actuator {actuator}")]
    BadIndex {
        /// Table index.
        table: usize,
        /// Actuator index.
        actuator: usize,
    },
}
