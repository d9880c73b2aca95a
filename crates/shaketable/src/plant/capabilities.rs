//! The simulated plant's side of the I/O capabilities: it knows its true state and has no link.

use crate::io::{GroundTruth, LinkHealth, TrueState};

use super::MultiTablePlant;

impl GroundTruth for MultiTablePlant {
    fn ground_truth(&self, table: usize) -> Option<TrueState> {
        (table < crate::Plant::num_tables(self)).then(|| {
            let t = self.truth(table);
            TrueState {
                pose: t.pose,
                piston_force: t.piston_force,
            }
        })
    }
}

impl LinkHealth for MultiTablePlant {}
