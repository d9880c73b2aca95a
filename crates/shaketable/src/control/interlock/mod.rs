//! Safety interlocks: limits, sensor faults, link faults; gradual synchronized shutdown.
//!
//! The paper's reason for synchronization control (section 1, section 3.2) is that a table losing
//! control can destroy a costly specimen carried by both tables. Commercial controllers answer with
//! limit detectors and a gradual shutdown; this module is that layer, usable offline (inside a
//! simulated run) and in real time (inside the 1 ms loop of `shaketable-rt`).
//!
//! ```text
//!  measurements ─┐
//!  commands     ─┤   ┌───────────── Interlock::check (every tick, no allocation) ──────────────┐
//!  DOF estimates ─┼──►│ sensor faults: NaN, out of range, stuck (no change for N samples while  │
//!  link flags   ─┤   │   the actuator is commanded) ─► chamber/balance pressure ─► limits:      │──► Option<Trip>
//!  timing flags ─┘   │   actuator stroke/velocity/accel, DOF position/velocity/accel, sync ─►   │   (latched)
//!                    │   link loss, late frames, controller overruns                           │
//!                    └──────────────────────────────────────────────────────────────────────────┘
//!  on a trip:  RampDown  one trajectory p(t) for every table, from the tables' mean measured
//!               state (p0, v0): brake to a stop within the acceleration and position limits,
//!               then p_b (1 + cos(pi sigma)) / 2 to rest; a table that has lost authority
//!               leads and the others follow its measured motion (SafetySupervisor)
//! ```
//!
//! Inputs are plain values: [`TableMeasurement`]/[`TableCommand`] from the I/O contract, DOF
//! estimates as [`DofState`] per table, and [`LinkFlags`]/[`TimingFlags`]. The interlock therefore
//! does not depend on any controller type.
//!
//! The first trip latches: later calls to [`Interlock::check`] return the same [`Trip`] until
//! [`Interlock::reset`]. Checks run in a fixed order (sensor faults first, because a faulty
//! sensor makes every limit computed from it meaningless; then pressures, because a lost supply
//! is the cause of the motion that follows; then motion limits, sync, link and timing); within one tick the first violated check is the one reported.

mod check;
mod params;
mod ramp;
mod supervisor;
mod trip;

pub use crate::io::{LinkFlags, TimingFlags};
use crate::io::{TableCommand, TableMeasurement};

pub use check::Interlock;
pub use params::{DEFAULT_SYNC_RESPONSE_TIME_S, InterlockParams, MAX_SYNC_RESPONSE_TIME_S, SensorRanges};
pub use ramp::RampDown;
pub use supervisor::{AUTHORITY_SATURATION_TICKS, SafetySupervisor, SupervisorMode};
pub use trip::{Trip, TripCause, command_channel_name, measurement_channel_name};

/// Error in [`InterlockParams`] or in the inputs of a check; names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InterlockError {
    /// A parameter is out of its valid range.
    #[error("interlock parameter `{field}` is invalid: {reason}")]
    InvalidParam {
        field: &'static str,
        reason: &'static str,
    },
    /// A slice given to a check has the wrong number of tables.
    #[error("interlock `{field}` has {got} tables, expected {expected}")]
    TableCount {
        field: &'static str,
        got: usize,
        expected: usize,
    },
}

/// Rigid-body motion estimate of one table in DOF space (position, velocity, acceleration), as the
/// controller computes it from the LVDTs through H_h, eq. (40), and from the accelerometers: the
/// same type the base loop estimates (`BaseLoop::dof_state`).
pub use crate::control::dof_state::DofState;

/// Everything the interlock looks at in one tick. One element per table in each slice.
#[derive(Debug, Clone, Copy)]
pub struct InterlockInput<'a> {
    /// Time of this tick since the start of the run, s.
    pub time_s: f64,
    /// Sensor readings.
    pub measurements: &'a [TableMeasurement],
    /// Commands sent this tick (used by the stuck-sensor check: a sensor is only "stuck" when its
    /// actuator is being driven).
    pub commands: &'a [TableCommand],
    /// DOF estimates.
    pub dof: &'a [DofState],
    /// Link health.
    pub link: LinkFlags,
    /// Loop health.
    pub timing: TimingFlags,
}

#[cfg(test)]
mod tests;
