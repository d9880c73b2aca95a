//! Table-to-table and valve-to-valve differences, drawn from a seed (paper section 2.3: "the
//! commercially available servo valve ... often has poor consistency, which is the main reason
//! causing the differing performances"; section 4.2: "inevitable offset of the servo valves,
//! electronic system and mechanical assembly").
//!
//! Two kinds of difference:
//! - **Deterministic per-table differences** ([`TableDifference`], one per table in table order,
//!   [`SpreadParams::tables`]): how a real table differs from its sister built to the same
//!   drawing (a different valve batch, entrained air, worn seals). They are what makes the
//!   paper's two tables differ "largely in magnitude and phase" (Fig. 17) whatever the seed.
//! - **Seeded random spreads**: each factor is `1 + σ_table n_table + σ_valve n_valve`
//!   (n standard normal, clipped to ±3σ), offsets are `σ n`.
//!
//! The controller's gains are designed from the nominal parameters (`control::base_design` on the plant's `describe_table`), as a lab
//! designs both tables' TVC from one drawing: every difference here is seen by the loop.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::hydraulics::{ActuatorParams, ParamError};
use crate::validate::param::non_negative;

/// Most tables that can carry a deterministic [`TableDifference`]; tables beyond are nominal.
pub const MAX_TABLE_DIFFERENCES: usize = 4;

/// Deterministic difference of one table's vertical (Z1..Z4) hydraulics from the nominal design
/// (factors, 1 = nominal). Vertical only: Fig. 17 is the Z axis, and the horizontal valves keep
/// the base loop's design margins of the other DOFs (docs/base-results.md).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableDifference {
    /// Flow gain of every valve of the table (rated flow), factor. A different valve batch or
    /// model: catalogue flow tolerances are ±10 % per valve, and a table fitted later with a
    /// different model (or re-spooled valves) differs by more.
    pub valve_flow_gain: f64,
    /// Pilot time constant of every valve of the table (1/bandwidth of the valve), factor.
    pub pilot_time_constant: f64,
    /// Effective bulk modulus of the table's oil over the nominal, factor <= 1. Entrained air
    /// (a few tenths of a percent of undissolved air at ~10 MPa) lowers it, e.g. by 20-50 %
    /// (Merritt, *Hydraulic Control Systems*, sec. 2.5; the 1.4 GPa default is de-aerated oil).
    /// Realised as the extra chamber compliance: the dead volumes are raised so that the
    /// mid-stroke chamber compliance `V/β` is `V/(factor β)` (the bulk modulus itself is one
    /// plant-wide constant).
    pub bulk_modulus: f64,
    /// Internal (cross-piston) leakage of every cylinder, factor (worn clearance seals of older
    /// cylinders leak more).
    pub internal_leakage: f64,
}

impl Default for TableDifference {
    fn default() -> Self {
        Self::NOMINAL
    }
}

impl TableDifference {
    /// No difference.
    pub const NOMINAL: Self = Self {
        valve_flow_gain: 1.0,
        pilot_time_constant: 1.0,
        bulk_modulus: 1.0,
        internal_leakage: 1.0,
    };

    /// Check every field (all positive; the bulk-modulus factor at most 1).
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::validate::param::positive("valve_flow_gain", self.valve_flow_gain)?;
        crate::validate::param::positive("pilot_time_constant", self.pilot_time_constant)?;
        crate::validate::param::positive("bulk_modulus", self.bulk_modulus)?;
        crate::validate::param::positive("internal_leakage", self.internal_leakage)?;
        if self.bulk_modulus > 1.0 {
            return Err(ParamError {
                field: "bulk_modulus".into(),
                value: self.bulk_modulus,
                reason: "air can only lower the effective bulk modulus (factor <= 1)",
            });
        }
        for (name, v) in [
            ("valve_flow_gain", self.valve_flow_gain),
            ("pilot_time_constant", self.pilot_time_constant),
            ("internal_leakage", self.internal_leakage),
        ] {
            if !(0.25..=4.0).contains(&v) {
                return Err(ParamError {
                    field: name.into(),
                    value: v,
                    reason: "factor outside 0.25..4 (not the same table design any more)",
                });
            }
        }
        if self.bulk_modulus < 0.1 {
            return Err(ParamError {
                field: "bulk_modulus".into(),
                value: self.bulk_modulus,
                reason: "below 0.1 of the nominal the oil is foam",
            });
        }
        Ok(())
    }

    /// Apply to one actuator's parameters.
    pub fn apply(&self, a: &mut ActuatorParams) {
        a.valve.rated_flow *= self.valve_flow_gain;
        a.valve.pilot_time_constant *= self.pilot_time_constant;
        a.cylinder.internal_leakage *= self.internal_leakage;
        // Mid-stroke chamber volume V = V_dead + A S; compliance V/(e β) = V'/β with V' = V/e.
        let c = &mut a.cylinder;
        let extra = 1.0 / self.bulk_modulus - 1.0;
        c.dead_volume_a += extra * (c.dead_volume_a + c.area_a * c.half_stroke);
        c.dead_volume_b += extra * (c.dead_volume_b + c.area_b * c.half_stroke);
    }
}

/// The deterministic differences of tables 1.. in order (TOML: an array of up to
/// [`MAX_TABLE_DIFFERENCES`] `[[plant.spreads.tables]]` entries; missing ones are nominal).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Vec<TableDifference>", into = "Vec<TableDifference>")]
pub struct TableDifferences(pub [TableDifference; MAX_TABLE_DIFFERENCES]);

impl TableDifferences {
    /// Every table nominal.
    pub const NONE: Self = Self([TableDifference::NOMINAL; MAX_TABLE_DIFFERENCES]);

    /// Difference of table `t` (nominal beyond the stored ones).
    pub fn of(&self, t: usize) -> TableDifference {
        self.0.get(t).copied().unwrap_or(TableDifference::NOMINAL)
    }
}

impl TryFrom<Vec<TableDifference>> for TableDifferences {
    type Error = String;
    fn try_from(v: Vec<TableDifference>) -> Result<Self, String> {
        if v.len() > MAX_TABLE_DIFFERENCES {
            return Err(format!(
                "at most {MAX_TABLE_DIFFERENCES} table differences (got {})",
                v.len()
            ));
        }
        let mut out = Self::NONE;
        out.0[..v.len()].copy_from_slice(&v);
        Ok(out)
    }
}

impl From<TableDifferences> for Vec<TableDifference> {
    fn from(d: TableDifferences) -> Self {
        let last =
            d.0.iter()
                .rposition(|t| *t != TableDifference::NOMINAL)
                .map_or(0, |k| k + 1);
        d.0[..last].to_vec()
    }
}

/// Default deterministic differences (docs/plant.md, "Fig. 17"), chosen so that without sync
/// control the two tables' Z responses straddle the paper's G_d (eq 43) and differ at 12 Hz as
/// the paper's 1.301 mm sync error on a 2 mm sine implies (|T1 - T2| ≈ 0.65; these reach 0.41):
/// - table 1: a higher-flow valve batch, flow gain x1.42 (e.g. the next catalogue size, 355
///   instead of 250 L/min class, or over-ground metering edges);
/// - table 2: older valves, flow gain x0.9 (worn metering edges) and pilot stage slower by
///   x1.45 (bandwidth ~70 % of table 1's, the paper's "poor consistency" of commercial valves,
///   section 2.3), and entrained air lowering the effective bulk modulus to 0.82 x (1.15 GPa).
///
/// The paper's two statements are only just compatible on this loop: |T1 - T2| at 12 Hz grows
/// only by pushing one table past the required band around G_d (each table's Z closed loop
/// within ±3 dB / ±20° of eq 43's G_d over 1-30 Hz). These values keep both tables inside it
/// at seeds 1, 7 and 2016 (`--example fig17`: worst 2.93 dB, 19.2°) with a 12 Hz no-sync sync
/// error of 0.850 mm (paper 1.301 mm) and a random (±1 mm, 0.1-30 Hz) one of 0.0492 mm RMS,
/// 0.1782 mm max (Table 5: 0.0854, 0.2888; the "none" column of `cargo run --release -- demo`).
/// Larger differences (x1.45; x0.85, x1.6, x0.75) reach 0.942 mm at 12 Hz but put table 2 at
/// 3.16-3.30 dB.
///
/// Tables 3 and 4 (arrays) are nominal.
pub const DEFAULT_TABLE_DIFFERENCES: TableDifferences = TableDifferences([
    TableDifference {
        valve_flow_gain: 1.42,
        ..TableDifference::NOMINAL
    },
    TableDifference {
        valve_flow_gain: 0.9,
        pilot_time_constant: 1.45,
        bulk_modulus: 0.82,
        internal_leakage: 1.0,
    },
    TableDifference::NOMINAL,
    TableDifference::NOMINAL,
]);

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
    /// Deterministic differences per table ([`DEFAULT_TABLE_DIFFERENCES`]).
    pub tables: TableDifferences,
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
            tables: DEFAULT_TABLE_DIFFERENCES,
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
            tables: TableDifferences::NONE,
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
        for (k, t) in self.tables.0.iter().enumerate() {
            t.validate().map_err(|e| e.within(&format!("tables[{k}]")))?;
        }
        Ok(())
    }
}

/// Per-table factors drawn by [`SpreadSampler::table_factors`]: the seeded common factors and
/// the table's deterministic difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableFactors {
    /// Seeded common valve-gain factor.
    pub valve_gain: f64,
    /// Seeded common pilot-time-constant factor.
    pub pilot_time_constant: f64,
    /// Deterministic difference of this table.
    pub difference: TableDifference,
}

/// Seeded draws of the spreads.
#[derive(Debug, Clone)]
pub struct SpreadSampler {
    rng: ChaCha8Rng,
    /// Tables drawn so far by [`SpreadSampler::table_factors`].
    tables_drawn: usize,
    /// Actuators perturbed so far in the current table (order X1, Y1, X2, Y2, Z1..Z4).
    actuators_drawn: usize,
}

impl SpreadSampler {
    /// Sampler for `seed` (ChaCha8, reproducible across platforms).
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            tables_drawn: 0,
            actuators_drawn: 0,
        }
    }

    /// One standard normal draw clipped to ±3.
    pub fn normal(&mut self) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        n.clamp(-3.0, 3.0)
    }

    /// Factors of the next table: call once per table, in table order (the k-th call returns
    /// table k's deterministic difference).
    pub fn table_factors(&mut self, s: &SpreadParams) -> TableFactors {
        let difference = s.tables.of(self.tables_drawn);
        self.tables_drawn += 1;
        self.actuators_drawn = 0;
        TableFactors {
            valve_gain: 1.0 + s.table_valve_gain * self.normal(),
            pilot_time_constant: 1.0 + s.table_pilot_time_constant * self.normal(),
            difference,
        }
    }

    /// Apply the table's deterministic difference (vertical actuators), then the per-valve
    /// spreads (on top of the seeded table factors), to one actuator. Call for the table's
    /// actuators in order X1, Y1, X2, Y2, Z1..Z4 after its [`SpreadSampler::table_factors`].
    pub fn perturb_actuator(&mut self, a: &mut ActuatorParams, s: &SpreadParams, table: TableFactors) {
        if self.actuators_drawn >= crate::types::N_ACT - crate::types::N_BALANCE {
            table.difference.apply(a);
        }
        self.actuators_drawn += 1;
        let v = &mut a.valve;
        v.rated_flow *= table.valve_gain * (1.0 + s.valve_gain * self.normal());
        v.pilot_time_constant *= table.pilot_time_constant * (1.0 + s.pilot_time_constant * self.normal());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entrained_air_factor_scales_the_mid_stroke_compliance() {
        // Closed form: chamber compliance V/β at mid stroke must become V/(e β).
        let nominal = ActuatorParams::vertical();
        let mut a = nominal;
        let d = TableDifference {
            bulk_modulus: 0.75,
            ..TableDifference::NOMINAL
        };
        d.apply(&mut a);
        let (va0, vb0) = nominal.cylinder.volumes(0.0);
        let (va, vb) = a.cylinder.volumes(0.0);
        assert!((va / va0 - 1.0 / 0.75).abs() < 1e-12);
        assert!((vb / vb0 - 1.0 / 0.75).abs() < 1e-12);
        assert_eq!(a.valve.rated_flow, nominal.valve.rated_flow);
    }

    #[test]
    fn table_differences_read_from_toml_and_reach_only_the_vertical_valves() {
        let s: SpreadParams = toml::from_str("[[tables]]\nvalve_flow_gain = 2.0\n").unwrap();
        assert_eq!(s.tables.of(0).valve_flow_gain, 2.0);
        assert_eq!(s.tables.of(1), TableDifference::NOMINAL);
        assert_eq!(s.tables.of(7), TableDifference::NOMINAL);
        let none = SpreadParams {
            tables: s.tables,
            ..SpreadParams::none()
        };
        let mut sampler = SpreadSampler::new(1);
        let f = sampler.table_factors(&none);
        let flows: Vec<f64> = (0..crate::types::N_ACT)
            .map(|i| {
                let mut a = if i < 4 {
                    ActuatorParams::horizontal()
                } else {
                    ActuatorParams::vertical()
                };
                let q0 = a.valve.rated_flow;
                sampler.perturb_actuator(&mut a, &none, f);
                a.valve.rated_flow / q0
            })
            .collect();
        assert_eq!(flows, [1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0]);
        let bad: Result<SpreadParams, _> = toml::from_str("[[tables]]\nbulk_modulus = 1.5\n");
        assert!(
            bad.unwrap()
                .validate()
                .unwrap_err()
                .to_string()
                .contains("bulk_modulus")
        );
    }
}
