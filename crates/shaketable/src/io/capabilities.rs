//! What a plant may offer besides [`Plant`]: ground truth (only a simulation has it) and link
//! health (only a plant behind a link has it), which the supervised run and the interlock read;
//! and fault injection (a simulation's, for drills and tests of the interlock).

use crate::io::{LinkFlags, Plant, TableCommand, TableMeasurement};
use crate::types::{ActVec, DofVec};

/// Ground truth of one table after a plant step (only a simulated plant knows it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrueState {
    /// True DOF pose, m / rad.
    pub pose: DofVec,
    /// Piston (output) force of each actuator, N.
    pub piston_force: ActVec,
}

/// A plant that may know its true state (the simulated plant; a plant behind the link when the
/// server sends truth frames). Real hardware returns `None` and the run records the measured pose.
pub trait GroundTruth {
    /// True state of table `table` after the last step, if known.
    fn ground_truth(&self, table: usize) -> Option<TrueState> {
        let _ = table;
        None
    }
}

/// Health of the plant's I/O link, read by the interlock right after each step (all zero for a
/// plant in the same process).
pub trait LinkHealth {
    /// Link flags after the last step.
    fn link_flags(&self) -> LinkFlags {
        LinkFlags::default()
    }
}

/// A plant that can be put into a fault on purpose, for drills and tests of the interlock: a
/// servo valve stuck at an opening, a table's supply pressure lost. The simulated plant has it;
/// a real rig does not implement it (the other faults, of sensors and of the link, are played
/// on the measurements and frames, outside the plant).
pub trait FaultInjection: Plant {
    /// Stick the servo valve of `actuator` on `table` at `opening` (normalised, in [-1, 1]), or
    /// free it with `None`.
    fn set_valve_stuck(
        &mut self,
        table: usize,
        actuator: usize,
        opening: Option<f64>,
    ) -> Result<(), Self::Error>;
    /// Set the supply pressure of `table`, Pa.
    fn set_supply_pressure(&mut self, table: usize, pressure_pa: f64) -> Result<(), Self::Error>;
}

/// What a supervised plant provides besides [`Plant`]: optional ground truth and link health.
pub trait SupervisedPlant:
    Plant<Command = TableCommand, Measurement = TableMeasurement> + GroundTruth + LinkHealth
{
}

impl<P> SupervisedPlant for P where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement> + GroundTruth + LinkHealth
{
}
