//! The error of the commissioning procedure, naming the field or the step.

use crate::control::closed_loop::ClosedLoopError;
use crate::experiment::runner::RunError;

/// Errors of the commissioning procedure, naming the field or the step.
#[derive(Debug, thiserror::Error)]
pub enum CommissionError {
    #[error("commissioning parameter `{field}`: {reason}")]
    Param { field: &'static str, reason: String },
    #[error("step {step}: {reason}")]
    Step { step: usize, reason: String },
    #[error("closed loop: {0}")]
    ClosedLoop(#[from] ClosedLoopError),
    #[error("run: {0}")]
    Run(#[from] RunError),
}

pub(super) fn param(field: &'static str, reason: impl ToString) -> CommissionError {
    CommissionError::Param {
        field,
        reason: reason.to_string(),
    }
}

pub(super) fn step_err(step: usize, reason: impl ToString) -> CommissionError {
    CommissionError::Step {
        step,
        reason: reason.to_string(),
    }
}
