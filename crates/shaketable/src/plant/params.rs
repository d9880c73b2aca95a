//! All plant parameters in one place, each default with its source.

use super::balance::BalanceParams;
use super::sensors::SensorParams;
use super::specimen::SpecimenParams;
use super::spreads::SpreadParams;
use super::table::TableParams;
use crate::hydraulics::{ActuatorParams, OilParams, ParamError, SupplyParams};
use crate::validate::param::positive;

/// Parameters of the simulated multi-table plant. Deserialises from a TOML `[plant]` table; any
/// field may be omitted (defaults below) and unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// Number of tables, 1 to [`MAX_TABLES`]. Default 2 (the paper's dual table).
    pub num_tables: usize,
    /// Controller period, s, [`MIN_PERIOD_S`] to [`MAX_PERIOD_S`]. Default 1 ms (paper section
    /// 4: "The sample time ... is 1 ms").
    pub period: f64,
    /// RK4 sub-steps per period. Default 2 (h = 500 µs; a stiffness guard splits a sub-step
    /// further while a pole would leave RK4's stability region; justification in docs/plant.md).
    pub substeps: usize,
    /// Seed of the spreads, sensor offsets and noise.
    pub seed: u64,
    /// Distance between neighbouring table centres along x, m. Default 5 m (the 7.5 m specimen
    /// spans both 2.5 m tables edge to edge).
    pub table_spacing: f64,
    /// Hydraulic oil.
    pub oil: OilParams,
    /// Supply pressures (same for every table; faults can change one table's supply).
    pub supply: SupplyParams,
    /// Mechanical parameters of each table (spreads are applied on top).
    pub table: TableParams,
    /// Horizontal actuators X1, Y1, X2, Y2.
    pub horizontal: ActuatorParams,
    /// Vertical actuators Z1..Z4.
    pub vertical: ActuatorParams,
    /// Gravity-balance system of each table.
    pub balance: BalanceParams,
    /// Specimens, each linking two tables. Default: one, between tables 0 and 1.
    pub specimens: Vec<SpecimenParams>,
    /// Sensors and D/A.
    pub sensors: SensorParams,
    /// Spreads between tables and valves.
    pub spreads: SpreadParams,
}

/// Most tables one plant may have.
pub const MAX_TABLES: usize = 64;
/// Shortest controller period, s (100 kHz).
pub const MIN_PERIOD_S: f64 = 1e-5;
/// Longest controller period, s (10 Hz).
pub const MAX_PERIOD_S: f64 = 0.1;

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            num_tables: 2,
            period: 1e-3,
            substeps: 2,
            seed: 2016,
            table_spacing: 5.0,
            oil: OilParams::default(),
            supply: SupplyParams::default(),
            table: TableParams::default(),
            horizontal: ActuatorParams::horizontal(),
            vertical: ActuatorParams::vertical(),
            balance: BalanceParams::default(),
            specimens: vec![SpecimenParams::default()],
            sensors: SensorParams::default(),
            spreads: SpreadParams::default(),
        }
    }
}

impl PlantParams {
    /// `n` tables in a row along x, a default specimen between each neighbouring pair.
    pub fn with_tables(n: usize) -> Self {
        let specimens = (1..n)
            .map(|k| SpecimenParams {
                table_a: k - 1,
                table_b: k,
                ..SpecimenParams::default()
            })
            .collect();
        Self {
            num_tables: n,
            specimens,
            ..Self::default()
        }
    }

    /// One bare table, no specimen.
    pub fn single_table() -> Self {
        Self::with_tables(1)
    }

    /// Ideal variant for validation: no spreads, ideal sensors.
    pub fn ideal(mut self) -> Self {
        self.spreads = SpreadParams::none();
        self.sensors = SensorParams::ideal();
        self
    }

    /// RK4 step, s.
    pub fn substep(&self) -> f64 {
        self.period / self.substeps.max(1) as f64
    }

    /// Check every field; the error names the offending one.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.num_tables == 0 {
            return Err(ParamError {
                field: "num_tables".into(),
                value: 0.0,
                reason: "at least one table",
            });
        }
        if self.num_tables > MAX_TABLES {
            return Err(ParamError {
                field: "num_tables".into(),
                value: self.num_tables as f64,
                reason: "at most 64 tables",
            });
        }
        if !(self.period.is_finite() && (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&self.period)) {
            return Err(ParamError {
                field: "period".into(),
                value: self.period,
                reason: "the controller period must be from 1e-5 to 0.1 s",
            });
        }
        if self.substeps == 0 || self.substeps > 1000 {
            return Err(ParamError {
                field: "substeps".into(),
                value: self.substeps as f64,
                reason: "between 1 and 1000",
            });
        }
        positive("table_spacing", self.table_spacing)?;
        self.oil.validate().map_err(|e| e.within("oil"))?;
        self.supply.validate().map_err(|e| e.within("supply"))?;
        self.table.validate().map_err(|e| e.within("table"))?;
        self.horizontal.validate().map_err(|e| e.within("horizontal"))?;
        self.vertical.validate().map_err(|e| e.within("vertical"))?;
        self.balance.validate().map_err(|e| e.within("balance"))?;
        for (k, s) in self.specimens.iter().enumerate() {
            s.validate(self.num_tables)
                .map_err(|e| e.within(&format!("specimens[{k}]")))?;
        }
        self.sensors.validate().map_err(|e| e.within("sensors"))?;
        self.spreads.validate().map_err(|e| e.within("spreads"))
    }
}
