//! The rig description: one table as a lab knows or measures it, the input of the controller's
//! base-loop gain design (`control::base_design`). The simulated plant describes itself
//! (`MultiTablePlant::describe_table`); a real rig's description is read from a rig file
//! (`[[table]]` entries, the keys of [`TableDescription`]).
//!
//! SI units throughout (s, m, kg, kg m², N, N/m, m², m/s per unit command).

use serde::{Deserialize, Serialize};

use crate::kinematics::LayoutParams;
use crate::types::{N_ACT, N_DOF};
use crate::validate::param::{ParamError, positive};

/// A plain physical description of one table: everything the base-loop gain design needs, in
/// quantities a lab knows or measures of its rig (SI). The simulated plant describes itself
/// (`MultiTablePlant::describe_table`); for a real rig it is read from a rig file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableDescription {
    /// Controller period, s.
    pub period_s: f64,
    /// Hinge layout of the eight actuators (Table 1 geometry), m.
    pub layout: LayoutParams,
    /// Mass per DOF about the DOF origin: the diagonal of the 6x6 mass matrix of the table plus
    /// its share of the specimen, kg (x, y, z) and kg m² (rx, ry, rz).
    pub dof_mass: [f64; N_DOF],
    /// Static vertical load the table carries (table plus specimen share), N: what the gravity
    /// balance must hold.
    pub static_vertical_load_n: f64,
    /// Velocity gain of each actuator's valve at null, m/s per unit command (order X1, Y1, X2,
    /// Y2, Z1..Z4): rated flow over piston area, scaled by the root of the land drop at the null
    /// pressures over the rated drop per land.
    pub velocity_gain_at_null: [f64; N_ACT],
    /// Oil-column stiffness of each actuator at mid stroke, `β (A_a²/V_a + A_b²/V_b)`, N/m.
    pub oil_column_stiffness: [f64; N_ACT],
    /// Piston area of chamber A of each actuator, m².
    pub area_a: [f64; N_ACT],
    /// Annulus area of chamber B of each actuator, m².
    pub area_b: [f64; N_ACT],
    /// Piston area of one gravity-balance chamber, m².
    pub balance_chamber_area: f64,
}

impl TableDescription {
    /// Check every field is finite and > 0, naming the first that is not (an array entry as
    /// `field[i]`, 0-based).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("period_s", self.period_s)?;
        for (field, values) in [
            ("dof_mass", &self.dof_mass[..]),
            ("velocity_gain_at_null", &self.velocity_gain_at_null[..]),
            ("oil_column_stiffness", &self.oil_column_stiffness[..]),
            ("area_a", &self.area_a[..]),
            ("area_b", &self.area_b[..]),
        ] {
            for (i, &v) in values.iter().enumerate() {
                positive(&format!("{field}[{i}]"), v)?;
            }
        }
        positive("static_vertical_load_n", self.static_vertical_load_n)?;
        positive("balance_chamber_area", self.balance_chamber_area)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn described() -> TableDescription {
        TableDescription {
            period_s: 1e-3,
            layout: LayoutParams::default(),
            dof_mass: [1.0; N_DOF],
            static_vertical_load_n: 1.0,
            velocity_gain_at_null: [1.0; N_ACT],
            oil_column_stiffness: [1.0; N_ACT],
            area_a: [1.0; N_ACT],
            area_b: [1.0; N_ACT],
            balance_chamber_area: 1.0,
        }
    }

    #[test]
    fn validation_names_the_first_bad_field_and_entry() {
        assert_eq!(described().validate(), Ok(()));
        let mut d = described();
        d.dof_mass[2] = -5.0;
        d.area_b[0] = f64::NAN;
        let e = d.validate().unwrap_err();
        assert_eq!(e.field, "dof_mass[2]");
        assert_eq!(e.value, -5.0);
        let mut d = described();
        d.balance_chamber_area = 0.0;
        assert_eq!(d.validate().unwrap_err().field, "balance_chamber_area");
    }
}
