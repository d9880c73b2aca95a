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

/// Bytes one recorded sample takes for `tables` tables: time and reference, and per table four
/// DOF channels (pose, measured, loop reference, sync correction) and three actuator channels
/// (output force, inner force, valve command).
pub const fn bytes_per_sample(tables: usize) -> usize {
    let dof = std::mem::size_of::<DofVec>();
    let act = std::mem::size_of::<ActVec>();
    std::mem::size_of::<f64>() + dof + tables * (4 * dof + 3 * act)
}

/// Memory the recordings of a command may take together by default, bytes (256 MiB): above it
/// the recording is decimated ([`decimation_for`]); the metrics never are.
pub const RECORDING_BUDGET_BYTES: usize = 256 << 20;

/// The smallest `n` such that recording every n-th of `samples` samples of `runs` runs of
/// `tables` tables stays within [`RECORDING_BUDGET_BYTES`] (1: everything fits).
pub fn decimation_for(samples: usize, tables: usize, runs: usize) -> usize {
    let total = (samples as f64) * (bytes_per_sample(tables) as f64) * (runs.max(1) as f64);
    ((total / RECORDING_BUDGET_BYTES as f64).ceil() as usize).max(1)
}

/// A recorded run of one controller variant.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Sample period of the recording, s (the controller period times the decimation).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_recordings_within_the_budget() {
        // Two tables: 8 + 48 + 2 x (4 x 48 + 3 x 64) = 824 bytes a sample (sizes written out).
        assert_eq!(bytes_per_sample(2), 824);
        // 3 variants x 8 s at 1 kHz = 19.8 MB: everything kept.
        assert_eq!(decimation_for(8_000, 2, 3), 1);
        // 3 variants x 3600 s = 8.9 GB: every 34th sample (8.9e9 / 268.4e6 = 33.2, rounded up).
        let n = decimation_for(3_600_000, 2, 3);
        assert_eq!(n, 34);
        assert!(3_600_000 / n * 824 * 3 <= RECORDING_BUDGET_BYTES);
    }
}
