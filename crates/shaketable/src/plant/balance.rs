//! Gravity-balance system of one table (paper section 2.4, Fig. 6): a balance chamber of
//! diameter d = 100 mm (implied by eqs 5-6, docs/paper-errata.md) in series with each vertical cylinder, all
//! four fed by the table's two-stage accumulator group through a line resistance, and each by a
//! 3-way balance servo valve (the GBC force loop drives it).
//!
//! `ṗ_bi = β/V_bi (Q_line,i + Q_valve,i - A_b ż_i - C_e p_bi)`, `V_bi = V_b0 + A_b (S + z_i)`,
//! `Q_line,i = (p_acc - p_bi)/R`, `ṗ_acc = -Σ_i Q_line,i / C_acc(p_acc)` (see
//! [`crate::hydraulics::accumulator`]). The balance force `p_bi A_b` pushes along the actuator.

use crate::hydraulics::{AccumulatorGroupParams, ParamError};
use crate::validate::param::{non_negative, positive};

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
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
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
    /// Charged to this pressure, MPa (TOML `initial_charge = { pressure_mpa = 1.2 }`): above the
    /// first stage's pre-charge the group holds oil, `V_0 (1 - (p_10/p)^{1/n})` (0.2 L at 1.2 MPa
    /// by default), which a passive balance (GBC off) draws on when the table rises. At the
    /// pre-charge itself it holds none, and the chambers lose about 4.8 MPa per mm of rise
    /// (their oil's compressibility alone, `β A_b/(V_b + V_line/4)` at mid stroke).
    PressureMpa(f64),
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
        if let InitialBalanceCharge::PressureMpa(p) = self.initial_charge {
            positive("initial_charge.pressure_mpa", p)?;
        }
        self.accumulators.validate().map_err(|e| e.within("accumulators"))
    }

    /// Initial chamber and accumulator pressure, Pa, given the pressure `static_load_pressure`
    /// at which the four chambers would carry the table's static load.
    pub fn initial_pressure(&self, static_load_pressure: f64) -> f64 {
        match self.initial_charge {
            InitialBalanceCharge::Precharge => self.accumulators.first.precharge,
            InitialBalanceCharge::StaticLoad => static_load_pressure,
            InitialBalanceCharge::PressureMpa(p) => crate::units::mpa_to_pa(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_charge_reads_a_name_or_a_pressure_and_checks_it() {
        // The three TOML forms; a pressure is MPa at the edge, Pa inside.
        let read = |text: &str| toml::from_str::<BalanceParams>(text);
        let p = read("initial_charge = { pressure_mpa = 1.2 }").unwrap();
        assert_eq!(p.initial_charge, InitialBalanceCharge::PressureMpa(1.2));
        assert_eq!(p.initial_pressure(2.6e6), 1.2e6);
        let p = read("initial_charge = \"static_load\"").unwrap();
        assert_eq!(p.initial_pressure(2.6e6), 2.6e6);
        let p = read("initial_charge = \"precharge\"").unwrap();
        assert_eq!(p.initial_pressure(2.6e6), p.accumulators.first.precharge);
        let bad = read("initial_charge = { pressure_mpa = -1.0 }").unwrap();
        let err = bad.validate().unwrap_err();
        assert_eq!(err.field, "initial_charge.pressure_mpa");
    }
}
