//! Table-to-table and valve-to-valve differences, drawn from a seed (paper section 2.3: "the
//! commercially available servo valve ... often has poor consistency, which is the main reason
//! causing the differing performances"; section 4.2: "inevitable offset of the servo valves,
//! electronic system and mechanical assembly").
//!
//! Each factor is `1 + σ_table n_table + σ_valve n_valve` (n standard normal, clipped to ±3σ),
//! offsets are `σ n`. Defaults give the two tables visibly different Z responses (Fig. 17).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::hydraulics::error::non_negative;
use crate::hydraulics::{ActuatorParams, ParamError};

/// Standard deviations of the spreads.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpreadParams {
    /// Relative valve flow gain, common to one table (supply line losses, valve batch). 0.06.
    pub table_valve_gain: f64,
    /// Relative valve flow gain, per valve. 0.03.
    pub valve_gain: f64,
    /// Relative pilot time constant (valve bandwidth), common to one table. 0.10.
    pub table_pilot_time_constant: f64,
    /// Relative pilot time constant, per valve. 0.10.
    pub pilot_time_constant: f64,
    /// Relative main-spool rate, per valve. 0.05.
    pub main_spool_rate: f64,
    /// Pilot null bias, normalised, per valve. 0.002 (0.2 % of full pilot command).
    pub pilot_null_bias: f64,
    /// Main-spool null bias, normalised, per valve. 0.001.
    pub main_null_bias: f64,
    /// D/A electronic null offset, normalised, per channel. 0.001 (these make the inner forces
    /// of the paper's Table 2 without IFS).
    pub da_offset: f64,
    /// Extra random offset of each table's payload centre of mass, m (x, y only). 0.02.
    pub payload_eccentricity: f64,
}

impl Default for SpreadParams {
    fn default() -> Self {
        Self {
            table_valve_gain: 0.06,
            valve_gain: 0.03,
            table_pilot_time_constant: 0.10,
            pilot_time_constant: 0.10,
            main_spool_rate: 0.05,
            pilot_null_bias: 0.002,
            main_null_bias: 0.001,
            da_offset: 0.001,
            payload_eccentricity: 0.02,
        }
    }
}

impl SpreadParams {
    /// No spread at all: identical tables and valves.
    pub fn none() -> Self {
        Self {
            table_valve_gain: 0.0,
            valve_gain: 0.0,
            table_pilot_time_constant: 0.0,
            pilot_time_constant: 0.0,
            main_spool_rate: 0.0,
            pilot_null_bias: 0.0,
            main_null_bias: 0.0,
            da_offset: 0.0,
            payload_eccentricity: 0.0,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let fields = [
            ("table_valve_gain", self.table_valve_gain),
            ("valve_gain", self.valve_gain),
            ("table_pilot_time_constant", self.table_pilot_time_constant),
            ("pilot_time_constant", self.pilot_time_constant),
            ("main_spool_rate", self.main_spool_rate),
            ("pilot_null_bias", self.pilot_null_bias),
            ("main_null_bias", self.main_null_bias),
            ("da_offset", self.da_offset),
            ("payload_eccentricity", self.payload_eccentricity),
        ];
        for (name, v) in fields {
            non_negative(name, v)?;
            if v > 0.3 {
                return Err(ParamError {
                    field: name.into(),
                    value: v,
                    reason: "spreads above 0.3 make unphysical parameters",
                });
            }
        }
        Ok(())
    }
}

/// Seeded draws of the spreads.
#[derive(Debug, Clone)]
pub struct SpreadSampler {
    rng: ChaCha8Rng,
}

impl SpreadSampler {
    /// Sampler for `seed` (ChaCha8, reproducible across platforms).
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One standard normal draw clipped to ±3.
    pub fn normal(&mut self) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        n.clamp(-3.0, 3.0)
    }

    /// Common per-table factors `(valve gain, pilot time constant)`.
    pub fn table_factors(&mut self, s: &SpreadParams) -> (f64, f64) {
        (
            1.0 + s.table_valve_gain * self.normal(),
            1.0 + s.table_pilot_time_constant * self.normal(),
        )
    }

    /// Apply per-valve spreads (on top of the table factors) to one actuator.
    pub fn perturb_actuator(&mut self, a: &mut ActuatorParams, s: &SpreadParams, table: (f64, f64)) {
        let v = &mut a.valve;
        v.rated_flow *= table.0 * (1.0 + s.valve_gain * self.normal());
        v.pilot_time_constant *= table.1 * (1.0 + s.pilot_time_constant * self.normal());
        v.main_spool_rate *= 1.0 + s.main_spool_rate * self.normal();
        v.pilot_null_bias += s.pilot_null_bias * self.normal();
        v.main_null_bias += s.main_null_bias * self.normal();
    }

    /// An offset draw of standard deviation `sigma`.
    pub fn offset(&mut self, sigma: f64) -> f64 {
        sigma * self.normal()
    }

    /// A horizontal offset of standard deviation `sigma` per axis.
    pub fn planar_offset(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(sigma * self.normal(), sigma * self.normal(), 0.0)
    }
}
