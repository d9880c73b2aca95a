//! Gravity-balance system of one table (paper section 2.4, Fig. 6): a balance chamber of
//! diameter d = 100 mm (implied by eqs 5-6, docs/paper-errata.md) in series with each vertical cylinder, all
//! four fed by the table's two-stage accumulator group through a line resistance, and each by a
//! 3-way balance servo valve (the GBC force loop drives it).
//!
//! `ṗ_bi = β/V_bi (Q_line,i + Q_valve,i - A_b ż_i - C_e p_bi)`, `V_bi = V_b0 + A_b (S + z_i)`,
//! `Q_line,i = (p_acc - p_bi)/R`, `ṗ_acc = -Σ_i Q_line,i / C_acc(p_acc)` (see
//! [`crate::hydraulics::accumulator`]). The balance force `p_bi A_b` pushes along the actuator.

use crate::hydraulics::error::{non_negative, positive};
use crate::hydraulics::{AccumulatorGroupParams, ParamError};

/// Parameters of one table's balance system.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BalanceParams {
    /// Balance-chamber area A_b = π d²/4 with d = 100 mm (eqs 5-6, docs/paper-errata.md): 78.54 cm^2.
    pub area: f64,
    /// Dead volume of each balance chamber, m^3. Default 1 L (our estimate).
    pub dead_volume: f64,
    /// Laminar resistance of the line from the accumulator group to each chamber, Pa·s/m^3.
    /// Default 2e8 (0.33 MPa at 100 L/min: a short DN25 hose; our estimate).
    pub line_resistance: f64,
    /// Rated flow of each balance servo valve at 7 MPa, m^3/s. Default 60 L/min (our estimate).
    pub valve_rated_flow: f64,
    /// Time constant of the balance-valve spool, s. Default 5 ms (a two-stage valve, ~30 Hz).
    pub valve_time_constant: f64,
    /// External leakage of each chamber, m^3/(s·Pa). Default 1e-13.
    pub external_leakage: f64,
    /// The accumulator group.
    pub accumulators: AccumulatorGroupParams,
    /// Balance state at start and on reset. Default [`InitialBalanceCharge::Precharge`] (physical:
    /// the balance valves, i.e. GBC, have not charged the group yet).
    pub initial_charge: InitialBalanceCharge,
}

/// Pressure of the balance chambers and the accumulator group at t = 0 (and after `reset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialBalanceCharge {
    /// The first stage's gas pre-charge `p_10 = 0.85 P_1min` (eq 8, 1.167 MPa by default): the
    /// group holds no oil yet, the chambers carry `p_10 A_b` (9.2 kN each, under half the weight)
    /// and the vertical cylinders the rest, until the GBC force loop charges the group through the
    /// balance valves (a start-up transient of a few seconds; scenarios leave it out with
    /// `settle_s`). Without GBC the chambers stay there.
    #[default]
    Precharge,
    /// Charged to the static load (table + specimen share) over the four chambers, as if GBC had
    /// already run: the vertical cylinders carry only the uneven share.
    StaticLoad,
}

impl Default for BalanceParams {
    fn default() -> Self {
        Self {
            area: std::f64::consts::PI / 4.0 * 0.1f64.powi(2),
            dead_volume: 1e-3,
            line_resistance: 2e8,
            valve_rated_flow: crate::units::lpm_to_m3s(60.0),
            valve_time_constant: 5e-3,
            external_leakage: 1e-13,
            accumulators: AccumulatorGroupParams::default(),
            initial_charge: InitialBalanceCharge::default(),
        }
    }
}

impl BalanceParams {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("area", self.area)?;
        positive("dead_volume", self.dead_volume)?;
        positive("line_resistance", self.line_resistance)?;
        non_negative("valve_rated_flow", self.valve_rated_flow)?;
        positive("valve_time_constant", self.valve_time_constant)?;
        non_negative("external_leakage", self.external_leakage)?;
        self.accumulators.validate().map_err(|e| e.within("accumulators"))
    }

    /// Initial chamber and accumulator pressure, Pa, given the pressure `static_load_pressure`
    /// at which the four chambers would carry the table's static load.
    pub fn initial_pressure(&self, static_load_pressure: f64) -> f64 {
        match self.initial_charge {
            InitialBalanceCharge::Precharge => self.accumulators.first.precharge,
            InitialBalanceCharge::StaticLoad => static_load_pressure,
        }
    }
}
