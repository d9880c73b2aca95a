//! The simulated plant's side of the I/O capabilities: it knows its true state, has no link, and
//! takes the faults of a drill.

use crate::io::{FaultInjection, GroundTruth, LinkHealth, TrueState};

use super::{MultiTablePlant, PlantError};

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

impl FaultInjection for MultiTablePlant {
    fn set_valve_stuck(
        &mut self,
        table: usize,
        actuator: usize,
        opening: Option<f64>,
    ) -> Result<(), PlantError> {
        MultiTablePlant::set_valve_stuck(self, table, actuator, opening)
    }

    fn set_supply_pressure(&mut self, table: usize, pressure_pa: f64) -> Result<(), PlantError> {
        MultiTablePlant::set_supply_pressure(self, table, pressure_pa)
    }
}
