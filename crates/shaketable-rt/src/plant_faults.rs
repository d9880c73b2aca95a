//! Plant faults for tests and drills: a plant with a fault switched on at a given step (valve
//! stuck open, supply pressure lost, LVDT dropout), over any plant that takes the faults of a
//! drill ([`FaultInjection`]: the simulated plant). The wrapped plant keeps its ground truth and
//! link health, so it runs offline under `Supervised` or behind [`crate::PlantServer`] exactly
//! like the healthy plant.

use shaketable::Plant;
use shaketable::io::{FaultInjection, GroundTruth, LinkFlags, LinkHealth, TrueState};
use shaketable::io::{TableCommand, TableMeasurement};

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

/// A plant with one fault from step `at_step` on (steps counted from 0, the first `step` call
/// being the at-rest measurement).
pub struct FaultyPlant<P> {
    plant: P,
    fault: PlantFault,
    at_step: u64,
    steps: u64,
}

impl<P> FaultyPlant<P> {
    /// Wrap `plant`; the fault acts from step `at_step`.
    pub fn new(plant: P, fault: PlantFault, at_step: u64) -> Self {
        Self {
            plant,
            fault,
            at_step,
            steps: 0,
        }
    }

    /// The wrapped plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }
}

impl<P> Plant for FaultyPlant<P>
where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement> + FaultInjection,
{
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = P::Error;

    fn num_tables(&self) -> usize {
        self.plant.num_tables()
    }

    fn period(&self) -> f64 {
        self.plant.period()
    }

    fn step(&mut self, commands: &[TableCommand], out: &mut [TableMeasurement]) -> Result<(), P::Error> {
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

impl<P: GroundTruth> GroundTruth for FaultyPlant<P> {
    fn ground_truth(&self, table: usize) -> Option<TrueState> {
        self.plant.ground_truth(table)
    }
}

impl<P: LinkHealth> LinkHealth for FaultyPlant<P> {
    fn link_flags(&self) -> LinkFlags {
        self.plant.link_flags()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant of one table that records the faults it is put into and reads back each valve
    /// command on its LVDTs.
    #[derive(Default)]
    struct RecordingPlant {
        stuck: Vec<(u64, usize, Option<f64>)>,
        supply: Vec<(u64, f64)>,
        steps: u64,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("no such table {0}")]
    struct NoTable(usize);

    impl Plant for RecordingPlant {
        type Command = TableCommand;
        type Measurement = TableMeasurement;
        type Error = NoTable;

        fn num_tables(&self) -> usize {
            1
        }

        fn period(&self) -> f64 {
            1e-3
        }

        fn step(&mut self, commands: &[TableCommand], out: &mut [TableMeasurement]) -> Result<(), NoTable> {
            out[0].lvdt = commands[0].valve;
            self.steps += 1;
            Ok(())
        }
    }

    impl FaultInjection for RecordingPlant {
        fn set_valve_stuck(
            &mut self,
            table: usize,
            actuator: usize,
            opening: Option<f64>,
        ) -> Result<(), NoTable> {
            if table > 0 {
                return Err(NoTable(table));
            }
            self.stuck.push((self.steps, actuator, opening));
            Ok(())
        }

        fn set_supply_pressure(&mut self, table: usize, pressure_pa: f64) -> Result<(), NoTable> {
            if table > 0 {
                return Err(NoTable(table));
            }
            self.supply.push((self.steps, pressure_pa));
            Ok(())
        }
    }

    impl GroundTruth for RecordingPlant {}
    impl LinkHealth for RecordingPlant {
        fn link_flags(&self) -> LinkFlags {
            LinkFlags {
                consecutive_stale: 0,
                late_frames: self.steps,
            }
        }
    }

    fn play(
        plant: &mut impl Plant<Command = TableCommand, Measurement = TableMeasurement>,
        steps: usize,
    ) -> Vec<f64> {
        let mut commands = [TableCommand::default()];
        commands[0].valve.fill(0.25);
        let mut out = [TableMeasurement::default()];
        (0..steps)
            .map(|_| {
                plant.step(&commands, &mut out).unwrap();
                out[0].lvdt[3]
            })
            .collect()
    }

    #[test]
    fn a_plant_fault_is_switched_on_once_at_its_step() {
        let fault = PlantFault::ValveStuck {
            table: 0,
            actuator: 2,
            opening: 1.0,
        };
        let mut p = FaultyPlant::new(RecordingPlant::default(), fault, 3);
        play(&mut p, 6);
        // Before the plant's fourth step (it had stepped three times), and never again.
        assert_eq!(p.plant().stuck, vec![(3, 2, Some(1.0))]);
        assert!(p.plant().supply.is_empty());
        let mut p = FaultyPlant::new(
            RecordingPlant::default(),
            PlantFault::SupplyLoss {
                table: 0,
                pressure_pa: 2e6,
            },
            0,
        );
        play(&mut p, 2);
        assert_eq!(p.plant().supply, vec![(0, 2e6)]);
    }

    #[test]
    fn an_lvdt_dropout_reads_nan_from_its_step_on() {
        let fault = PlantFault::LvdtDropout {
            table: 0,
            actuator: 3,
        };
        let read = play(&mut FaultyPlant::new(RecordingPlant::default(), fault, 2), 5);
        assert_eq!(read[..2], [0.25, 0.25]);
        assert!(read[2..].iter().all(|v| v.is_nan()), "{read:?}");
        // A dropout on a table or channel the plant does not have changes nothing.
        let fault = PlantFault::LvdtDropout {
            table: 4,
            actuator: 3,
        };
        assert_eq!(
            play(&mut FaultyPlant::new(RecordingPlant::default(), fault, 0), 2),
            [0.25; 2]
        );
    }

    #[test]
    fn a_fault_the_plant_refuses_is_the_step_error() {
        let fault = PlantFault::ValveStuck {
            table: 1,
            actuator: 0,
            opening: 1.0,
        };
        let mut p = FaultyPlant::new(RecordingPlant::default(), fault, 0);
        let mut out = [TableMeasurement::default()];
        let e = p.step(&[TableCommand::default()], &mut out).unwrap_err();
        assert_eq!(e.to_string(), "no such table 1");
    }

    #[test]
    fn the_wrapped_plant_keeps_its_link_health_and_truth() {
        let mut p = FaultyPlant::new(
            RecordingPlant::default(),
            PlantFault::LvdtDropout {
                table: 0,
                actuator: 0,
            },
            0,
        );
        play(&mut p, 4);
        assert_eq!(p.link_flags().late_frames, 4);
        assert_eq!(p.ground_truth(0), None);
    }
}
