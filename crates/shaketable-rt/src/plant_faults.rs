//! Plant faults for tests and drills: the simulated plant with a fault switched on at a given
//! step (valve stuck open, supply pressure lost, LVDT dropout). It is still a
//! `Plant + GroundTruth + LinkHealth`, so it runs offline under `Supervised` or behind
//! [`crate::PlantServer`] exactly like the healthy plant.

use shaketable::Plant;
use shaketable::io::{GroundTruth, LinkHealth, TrueState};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::{MultiTablePlant, PlantError};

/// One fault of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantFault {
    /// The servo valve of `actuator` on `table` sticks at `opening` (normalised, e.g. 1.0).
    ValveStuck {
        table: usize,
        actuator: usize,
        opening: f64,
    },
    /// The supply pressure of `table` falls to `pressure_pa`.
    SupplyLoss { table: usize, pressure_pa: f64 },
    /// The LVDT of `actuator` on `table` reads NaN (signal dropout at the DAQ).
    LvdtDropout { table: usize, actuator: usize },
}

/// The simulated plant with one fault from step `at_step` on (steps counted from 0, the first
/// `step` call being the at-rest measurement).
pub struct FaultyPlant {
    plant: MultiTablePlant,
    fault: PlantFault,
    at_step: u64,
    steps: u64,
}

impl FaultyPlant {
    /// Wrap `plant`; the fault acts from step `at_step`.
    pub fn new(plant: MultiTablePlant, fault: PlantFault, at_step: u64) -> Self {
        Self {
            plant,
            fault,
            at_step,
            steps: 0,
        }
    }

    /// The wrapped plant.
    pub fn plant(&self) -> &MultiTablePlant {
        &self.plant
    }
}

impl Plant for FaultyPlant {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = PlantError;

    fn num_tables(&self) -> usize {
        self.plant.num_tables()
    }

    fn period(&self) -> f64 {
        self.plant.period()
    }

    fn step(&mut self, commands: &[TableCommand], out: &mut [TableMeasurement]) -> Result<(), PlantError> {
        if self.steps == self.at_step {
            match self.fault {
                PlantFault::ValveStuck {
                    table,
                    actuator,
                    opening,
                } => self.plant.set_valve_stuck(table, actuator, Some(opening))?,
                PlantFault::SupplyLoss { table, pressure_pa } => {
                    self.plant.set_supply_pressure(table, pressure_pa)?
                }
                PlantFault::LvdtDropout { .. } => {}
            }
        }
        self.plant.step(commands, out)?;
        if let PlantFault::LvdtDropout { table, actuator } = self.fault
            && self.steps >= self.at_step
            && let Some(m) = out.get_mut(table)
            && actuator < m.lvdt.len()
        {
            m.lvdt[actuator] = f64::NAN;
        }
        self.steps += 1;
        Ok(())
    }
}

impl GroundTruth for FaultyPlant {
    fn ground_truth(&self, table: usize) -> Option<TrueState> {
        self.plant.ground_truth(table)
    }
}

impl LinkHealth for FaultyPlant {}
