//! The closed loop being commissioned and how one of its tests is played.

use crate::control::base::BaseLoopParams;
use crate::control::sync::SyncParams;

use super::error::CommissionError;
use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::reference_samples::ReferenceSamples;
use crate::experiment::recording::Recording;
use crate::experiment::rig::{RigTest, TestRig};
use crate::experiment::runner::{RunError, RunMetrics};

/// The closed loop being commissioned: rig, base loops and sync law.
#[derive(Clone)]
pub struct CommissionTarget<'a> {
    /// Where the tests are played (the simulated plant, or a real rig over the link).
    pub rig: &'a dyn TestRig,
    /// Base-loop parameters, one per table.
    pub base: &'a [BaseLoopParams],
    /// Sync law (step 1); None identifies and runs without sync control.
    pub sync: Option<SyncParams>,
    /// Where the sync gains came from (for the report).
    pub sync_source: String,
}

/// Play one controller setup over the whole reference on `rig`; a test the interlock stopped
/// is an error (its result would be the ramp-down's).
pub fn play(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    reference: impl Into<ReferenceSamples>,
    skip: usize,
) -> Result<(Recording, RunMetrics), CommissionError> {
    let reference = reference.into();
    let run = rig.play(RigTest::new(setup, &reference, skip))?;
    match run.trip {
        Some(trip) => Err(CommissionError::Run(RunError::Tripped(Box::new(trip)))),
        None => Ok((run.recording, run.metrics)),
    }
}
