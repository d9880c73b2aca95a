//! The interlock and the ramp-down wired together for any loop.

use serde::Serialize;

use crate::types::DofVec;

use super::*;

/// What the supervised loop should do this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SupervisorMode {
    /// No trip: follow the test reference.
    Running,
    /// Tripped: follow the ramp-down reference (sync control stays on).
    RampingDown,
    /// The ramp has reached rest: hold zero; the run may end.
    AtRest,
}

/// The interlock and the ramp-down wired together, for any loop (offline or real time):
///
/// ```text
///   every tick:  mode = supervisor.reference(t, &mut reference)   // ramp overrides after a trip
///                controller(reference) -> commands -> plant -> measurements
///                supervisor.check(&input, &reference)             // a first trip starts the ramp
/// ```
///
/// The ramp starts from the DOF reference in force at the tripping tick, for every table at once.
#[derive(Debug, Clone)]
pub struct SafetySupervisor {
    interlock: Interlock,
    ramp: RampDown,
}

impl SafetySupervisor {
    /// Validate `params`, build the ramp of `ramp_duration_s` for `num_tables` tables.
    pub fn new(
        params: InterlockParams,
        ramp_duration_s: f64,
        num_tables: usize,
    ) -> Result<Self, InterlockError> {
        Ok(Self {
            interlock: Interlock::new(params, num_tables)?,
            ramp: RampDown::new(ramp_duration_s, num_tables)?,
        })
    }

    /// The mode at `time_s`; when ramping (or at rest) `reference` is overwritten with the ramp.
    pub fn reference(&self, time_s: f64, reference: &mut [DofVec]) -> Result<SupervisorMode, InterlockError> {
        if !self.ramp.is_active() {
            return Ok(SupervisorMode::Running);
        }
        self.ramp.reference(time_s, reference)?;
        Ok(if self.ramp.is_done(time_s) {
            SupervisorMode::AtRest
        } else {
            SupervisorMode::RampingDown
        })
    }

    /// Check this tick; on the first trip start the ramp from `reference_in_force` (one DOF
    /// reference per table). Returns the latched trip.
    pub fn check(
        &mut self,
        input: &InterlockInput<'_>,
        reference_in_force: &[DofVec],
    ) -> Result<Option<Trip>, InterlockError> {
        let trip = self.interlock.check(input)?;
        if let Some(t) = trip
            && !self.ramp.is_active()
        {
            self.ramp.start(t.time_s, reference_in_force)?;
        }
        Ok(trip)
    }

    /// Trip from outside the checks (the operator's stop): latch `trip` unless one is latched and
    /// start the ramp from `reference_in_force`, exactly as a checked trip does.
    pub fn trip_external(
        &mut self,
        trip: Trip,
        reference_in_force: &[DofVec],
    ) -> Result<Trip, InterlockError> {
        let latched = self.interlock.latch(trip);
        if !self.ramp.is_active() {
            self.ramp.start(latched.time_s, reference_in_force)?;
        }
        Ok(latched)
    }

    /// The latched trip.
    pub fn trip(&self) -> Option<&Trip> {
        self.interlock.trip()
    }

    /// The interlock.
    pub fn interlock(&self) -> &Interlock {
        &self.interlock
    }

    /// The ramp.
    pub fn ramp(&self) -> &RampDown {
        &self.ramp
    }
}
