//! Gravity-balance control (GBC, section 2.4 and Fig. 6): a proportional force loop per balance
//! chamber holding the static weight of table and payload, so the vertical actuators need not.
//!
//! ```text
//!   F_bal,j = p_bal,j A_bal            A_bal = pi d^2 / 4, d = 100 mm (eqs 5-6, docs/paper-errata.md)
//!   u_bal,j = sat( K_b (F_target,j - F_bal,j) )     F_target = (m_table + m_payload) g / 4
//! ```
//!
//! The accumulators carry the dynamic part (section 2.4: "when the shaking tables move, the
//! gravity balance system is mainly controlled by accumulators group"), so the valve loop only
//! needs to be slow and stiff at DC. Default K_b = [`DEFAULT_BALANCE_GAIN`] = 1e-5 /N: a 1 kN
//! error opens the balance valve 1 %. Defaults for the masses: table m0 = 5 t (eq 1), payload
//! 3 t (half of the paper's 6 t specimen on two tables). With these F_target = 19.6 kN per chamber
//! = 2.50 MPa, between eq 5's 1.56 MPa (table only) and eq 6's 4.68 MPa (15 t).

use crate::control::param_error::{ControlParamError, check_non_negative, check_positive};
use crate::control::tvc::saturate_valve_commands;
use crate::types::{BalanceVec, N_BALANCE};
use crate::units::G;

/// Diameter of each balance chamber implied by eqs 5-6 (docs/paper-errata.md, "Eqs 5-6"), m.
pub const BALANCE_CHAMBER_DIAMETER: f64 = 0.100;
/// Mass of one table, eq 1, kg.
pub const TABLE_MASS_KG: f64 = 5000.0;
/// Default payload per table: half the 6 t specimen of section 2.1, kg.
pub const DEFAULT_PAYLOAD_KG: f64 = 3000.0;
/// Default proportional gain, command per N.
pub const DEFAULT_BALANCE_GAIN: f64 = 1e-5;

/// Area of one balance chamber, pi d^2/4 = 78.54 cm^2.
pub fn balance_chamber_area() -> f64 {
    std::f64::consts::FRAC_PI_4 * BALANCE_CHAMBER_DIAMETER * BALANCE_CHAMBER_DIAMETER
}

/// Parameters of [`GravityBalance`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GbcParams {
    /// Proportional gain K_b, command per N.
    pub gain: f64,
    /// Area of each balance chamber, m^2.
    pub chamber_area: f64,
    /// Force each chamber must hold, N.
    pub target_force: BalanceVec,
}

impl GbcParams {
    /// Target force shared equally: `(table_mass + payload_mass) g / 4`.
    pub fn from_masses(table_mass_kg: f64, payload_mass_kg: f64) -> Self {
        Self {
            gain: DEFAULT_BALANCE_GAIN,
            chamber_area: balance_chamber_area(),
            target_force: BalanceVec::repeat((table_mass_kg + payload_mass_kg) * G / N_BALANCE as f64),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        check_non_negative("gain", self.gain)?;
        check_positive("chamber_area", self.chamber_area)?;
        for (i, f) in self.target_force.iter().enumerate() {
            check_non_negative("target_force", *f).map_err(|e| ControlParamError { index: Some(i), ..e })?;
        }
        Ok(())
    }
}

impl Default for GbcParams {
    /// Table 5 t + payload 3 t.
    fn default() -> Self {
        Self::from_masses(TABLE_MASS_KG, DEFAULT_PAYLOAD_KG)
    }
}

/// What GBC saw and did on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GbcStatus {
    /// Force held by each chamber, N.
    pub force: BalanceVec,
    /// F_target - F_bal, N.
    pub error: BalanceVec,
    /// K_b (F_target - F_bal) before saturation.
    pub unsaturated: BalanceVec,
    /// Channels clipped to [-1, 1].
    pub saturated: [bool; N_BALANCE],
    /// The balance-valve commands sent.
    pub command: BalanceVec,
}

/// Gravity-balance force loops of one table.
#[derive(Debug, Clone)]
pub struct GravityBalance {
    params: GbcParams,
    status: GbcStatus,
}

impl GravityBalance {
    /// Build from validated parameters.
    pub fn try_new(params: GbcParams) -> Result<Self, ControlParamError> {
        params.validate()?;
        Ok(Self {
            params,
            status: GbcStatus::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GbcParams {
        &self.params
    }

    /// One step from the balance-chamber pressures; returns the balance-valve commands.
    pub fn step(&mut self, balance_pressure: &BalanceVec) -> BalanceVec {
        let force = balance_pressure * self.params.chamber_area;
        let error = self.params.target_force - force;
        let unsaturated = error * self.params.gain;
        let (command, saturated) = saturate_valve_commands(&unsaturated);
        self.status = GbcStatus {
            force,
            error,
            unsaturated,
            saturated,
            command,
        };
        command
    }

    /// What the last step saw and did.
    pub fn status(&self) -> &GbcStatus {
        &self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn chamber_area_reproduces_eq_5_pressure() {
        // Eq 5: m0 g / (pi d^2) = 5000 * 9.8 / (pi 0.01) = 1.56 MPa.
        let p = TABLE_MASS_KG * G / (4.0 * balance_chamber_area());
        assert_relative_eq!(p, 1.5598e6, epsilon = 1e2);
    }

    #[test]
    fn target_is_a_quarter_of_the_weight() {
        // (5000 + 3000) kg * 9.8 / 4 = 19600 N.
        let p = GbcParams::default();
        assert_relative_eq!(p.target_force[2], 19600.0, epsilon = 1e-9);
    }

    #[test]
    fn command_is_gain_times_force_error_and_saturates() {
        let mut gbc = GravityBalance::try_new(GbcParams::default()).unwrap();
        // Chamber 0 holds exactly the target; chamber 1 is 2 kN short; chamber 2 200 kN short;
        // chamber 3 is 5 kN over.
        let a = balance_chamber_area();
        let pressures = BalanceVec::new(19600.0 / a, 17600.0 / a, -180400.0 / a, 24600.0 / a);
        let u = gbc.step(&pressures);
        assert!(u[0].abs() < 1e-12);
        assert_relative_eq!(u[1], 0.02, epsilon = 1e-12);
        assert_eq!(u[2], 1.0);
        assert_relative_eq!(u[3], -0.05, epsilon = 1e-12);
        assert_eq!(gbc.status().saturated, [false, false, true, false]);
    }

    #[test]
    fn negative_target_is_rejected() {
        let mut p = GbcParams::default();
        p.target_force[1] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.index), ("target_force", Some(1)));
    }
}
