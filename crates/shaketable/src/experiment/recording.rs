//! What a run records, sample by sample, for every table. Buffers are reserved for the whole
//! run up front, so recording inside the loop never allocates.

use crate::types::{ActVec, DofVec};

/// Everything recorded of one table.
#[derive(Debug, Clone, Default)]
pub struct TableRecording {
    /// True pose of the table (from the plant's state), DOF space.
    pub pose: Vec<DofVec>,
    /// Pose the controller sees (H_h times the LVDTs).
    pub measured: Vec<DofVec>,
    /// Reference fed to the base loop after feed-forward, observer and sync correction.
    pub loop_reference: Vec<DofVec>,
    /// Synchronization correction added to this table's reference.
    pub sync_correction: Vec<DofVec>,
    /// Actuator output (piston) force, N.
    pub actuator_force: Vec<ActVec>,
    /// Inner part of the actuator forces, H_if F, N.
    pub inner_force: Vec<ActVec>,
    /// Servo-valve commands, normalised.
    pub valve_command: Vec<ActVec>,
}

impl TableRecording {
    /// Empty recording with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            pose: Vec::with_capacity(n),
            measured: Vec::with_capacity(n),
            loop_reference: Vec::with_capacity(n),
            sync_correction: Vec::with_capacity(n),
            actuator_force: Vec::with_capacity(n),
            inner_force: Vec::with_capacity(n),
            valve_command: Vec::with_capacity(n),
        }
    }

    /// Tracking error (reference minus true pose) of every sample.
    pub fn tracking_error(&self, reference: &[DofVec]) -> Vec<DofVec> {
        reference.iter().zip(&self.pose).map(|(r, q)| r - q).collect()
    }
}

/// A recorded run of one controller variant.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Sample period, s.
    pub dt: f64,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// The common reference of all tables, DOF space.
    pub reference: Vec<DofVec>,
    /// One recording per table.
    pub tables: Vec<TableRecording>,
}

impl Recording {
    /// Empty recording of `tables` tables with room for `n` samples.
    pub fn with_capacity(tables: usize, n: usize, dt: f64) -> Self {
        Self {
            dt,
            time: Vec::with_capacity(n),
            reference: Vec::with_capacity(n),
            tables: (0..tables).map(|_| TableRecording::with_capacity(n)).collect(),
        }
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Synchronization error `q2 - q1` (true poses) of every sample, for tables `a` and `b`.
    pub fn sync_error(&self, a: usize, b: usize) -> Vec<DofVec> {
        self.tables[b]
            .pose
            .iter()
            .zip(&self.tables[a].pose)
            .map(|(q2, q1)| q2 - q1)
            .collect()
    }
}
