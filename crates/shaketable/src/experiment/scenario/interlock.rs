//! A scenario's `[interlock]` table: the test's interlock limits over the paper's defaults.

use serde::{Deserialize, Serialize};

use super::error::{ScenarioError, invalid};
use crate::control::interlock::InterlockParams;
use crate::types::DofVec;

/// Per-test interlock limits (an `[interlock]` table), in the units a test engineer sets them:
/// g, m/s, mm, MPa. Every field is optional; unset fields keep
/// [`InterlockParams::paper_defaults`] (Table 1's ratings plus 10 %).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterlockSpec {
    /// Platform acceleration limit, g, along every actuator line and for the translational DOFs
    /// (rotational DOF limits scale by the same factor). Default 2.2 g.
    pub acceleration_g: Option<f64>,
    /// Piston and translational DOF velocity limit, m/s (rotations scale alike). Default 0.55.
    pub velocity_ms: Option<f64>,
    /// Largest admissible synchronization error between the tables, mm (mrad). Default 2.
    pub sync_error_mm: Option<f64>,
    /// Response time of the tables to a trip for the predictive sync check, s (0 to 1; 0: the
    /// measured sync error only). Default
    /// [`crate::control::interlock::DEFAULT_SYNC_RESPONSE_TIME_S`].
    pub sync_response_time_s: Option<f64>,
    /// Lowest admissible gravity-balance pressure, MPa. Default: the eq-8 gas pre-charge.
    pub balance_pressure_min_mpa: Option<f64>,
}

impl InterlockSpec {
    /// The interlock parameters at controller period `period_s`: the paper's defaults with this
    /// spec's limits applied, SI.
    pub fn params(&self, period_s: f64) -> InterlockParams {
        let mut p = InterlockParams::paper_defaults(period_s);
        if let Some(g) = self.acceleration_g {
            let scale = g * crate::units::G / p.actuator_acceleration_ms2[0];
            p.actuator_acceleration_ms2 *= scale;
            p.dof_acceleration *= scale;
        }
        if let Some(v) = self.velocity_ms {
            let scale = v / p.actuator_velocity_ms[0];
            p.actuator_velocity_ms *= scale;
            p.dof_velocity *= scale;
        }
        if let Some(e) = self.sync_error_mm {
            p.sync_error = DofVec::repeat(e * 1e-3);
        }
        if let Some(t) = self.sync_response_time_s {
            p.sync_response_time_s = t;
        }
        if let Some(b) = self.balance_pressure_min_mpa {
            p.balance_pressure_min_pa = b * 1e6;
        }
        p
    }

    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        let fields = [
            ("interlock.acceleration_g", self.acceleration_g),
            ("interlock.velocity_ms", self.velocity_ms),
            ("interlock.sync_error_mm", self.sync_error_mm),
            (
                "interlock.balance_pressure_min_mpa",
                self.balance_pressure_min_mpa,
            ),
        ];
        for (name, value) in fields {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return Err(invalid(name, "must be a positive number"));
            }
        }
        if let Some(t) = self.sync_response_time_s
            && !(t.is_finite() && (0.0..=crate::control::interlock::MAX_SYNC_RESPONSE_TIME_S).contains(&t))
        {
            return Err(invalid(
                "interlock.sync_response_time_s",
                "must be a number of seconds from 0 to 1",
            ));
        }
        Ok(())
    }
}
