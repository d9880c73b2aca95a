//! Limits of the interlock (Table 1 ratings + 10 % by default) and the transducers' ranges.

use serde::{Deserialize, Serialize};

use crate::types::{ActVec, DofVec};

use super::*;

/// Default [`InterlockParams::sync_response_time_s`], s: 1.5 x the 4.7 ms measured on the Loma
/// Prieta z case (`crates/shaketable-cli/tests/data/loma-prieta-z.toml`, preview + DOB): the
/// separation the tables built up after a trip, (peak true sync error in the ramp - measured
/// sync error at the trip) / sync error rate at the trip = (1.9797 - 1.8084) mm / 0.0364 m/s.
/// That is the 4 ms from the trip to the peak separation plus the 1 ms by which the
/// LVDT-derived pose lags the true one (docs/realtime.md, "Predictive sync trip").
pub const DEFAULT_SYNC_RESPONSE_TIME_S: f64 = 7e-3;

/// Largest admissible [`InterlockParams::sync_response_time_s`], s (a response slower than a
/// second is not a servo-hydraulic table's).
pub const MAX_SYNC_RESPONSE_TIME_S: f64 = 1.0;

fn default_sync_response_time_s() -> f64 {
    DEFAULT_SYNC_RESPONSE_TIME_S
}

/// Full-scale ranges of the transducers: a reading outside them is a sensor fault, not motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorRanges {
    /// LVDT full scale, |x| <= this, m.
    pub lvdt_m: f64,
    /// Accelerometer full scale, |a| <= this, m/s^2.
    pub accel_ms2: f64,
    /// Pressure transducers read within [min, max], Pa.
    pub pressure_min_pa: f64,
    /// See `pressure_min_pa`.
    pub pressure_max_pa: f64,
}

/// Interlock limits. Every limit is a magnitude (|value| > limit trips) unless it says min/max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InterlockParams {
    /// Controller period, s (used for the LVDT velocity `(x_k - x_{k-1}) / T`).
    pub period_s: f64,
    /// Piston stroke from mid-position per actuator, m.
    pub actuator_stroke_m: ActVec,
    /// Piston velocity per actuator, m/s (finite difference of the LVDT over the ticks since the
    /// last fresh sample: held measurements during link staleness are skipped).
    pub actuator_velocity_ms: ActVec,
    /// Platform acceleration along each actuator (accelerometer channel), m/s^2.
    pub actuator_acceleration_ms2: ActVec,
    /// DOF position, m and rad.
    pub dof_position: DofVec,
    /// DOF velocity, m/s and rad/s.
    pub dof_velocity: DofVec,
    /// DOF acceleration, m/s^2 and rad/s^2.
    pub dof_acceleration: DofVec,
    /// Synchronization error |q_j - q_0| between every table j and table 0, per DOF (specimen
    /// protection; the attitude sync error of eq. (15), q_ise = (-1)^i (q_2 - q_1), for two tables),
    /// m and rad.
    pub sync_error: DofVec,
    /// Response time of the tables to a trip, s: the time over which the sync error can keep
    /// growing at its present rate before the shutdown turns it (valve and loop response plus
    /// the measurement's lag). The sync check trips on the predicted error
    /// `|e + de/dt * t_response|` as well as on the measured `|e|` (`TripCause::SyncErrorPredicted`),
    /// so that the separation built up after the trip stays within `sync_error`. 0 disables the
    /// prediction (the plain threshold only). Default [`DEFAULT_SYNC_RESPONSE_TIME_S`].
    #[serde(default = "default_sync_response_time_s")]
    pub sync_response_time_s: f64,
    /// Lowest admissible chamber pressure (A and B), Pa: below it the supply is lost or the
    /// chamber cavitates.
    pub chamber_pressure_min_pa: f64,
    /// Highest admissible chamber pressure, Pa.
    pub chamber_pressure_max_pa: f64,
    /// Lowest admissible gravity-balance pressure, Pa.
    pub balance_pressure_min_pa: f64,
    /// Highest admissible gravity-balance pressure, Pa.
    pub balance_pressure_max_pa: f64,
    /// Transducer full scales.
    pub sensor_ranges: SensorRanges,
    /// A sensor channel whose reading is bit-for-bit unchanged for this many consecutive samples,
    /// all while its actuator is commanded, is stuck (0 disables the check).
    pub stuck_samples: u32,
    /// |valve command| above which an actuator counts as commanded for the stuck check.
    pub stuck_command_min: f64,
    /// Trip when this many consecutive measurements are stale (link loss; 0 disables).
    pub max_consecutive_stale: u32,
    /// Trip when more than this many late frames have been seen in total.
    pub max_late_frames: u64,
    /// Trip when this many consecutive ticks overrun their deadline (0 disables).
    pub max_consecutive_overruns: u32,
}

impl InterlockParams {
    /// Limits for the paper's tables (Table 1: +-0.125 m X/Y and +-0.1 m Z displacement, 0.5 m/s,
    /// 2 g; supply 25 MPa, eq. (2); balance working range 1.373..4.68 MPa, eqs (5)-(6)), each
    /// with a 10 % margin over the rated value, at controller period `period_s`.
    ///
    /// Rotational limits come from the actuator limits through the lever arms of the DOF
    /// matrices (D2/2 = 0.775 m vertical, D1/2 = 1.2735 m horizontal; docs/paper-errata.md,
    /// "Eqs 40-42"): e.g. rx = 0.1 m / 0.775 m.
    /// The sync limit (2 mm, 2 mrad) is a specimen choice, not from the paper.
    pub fn paper_defaults(period_s: f64) -> Self {
        const MARGIN: f64 = 1.1;
        const G: f64 = crate::units::G;
        let stroke = ActVec::from_column_slice(&[0.125, 0.125, 0.125, 0.125, 0.1, 0.1, 0.1, 0.1]) * MARGIN;
        let vertical_arm = 0.775;
        let horizontal_arm = 1.2735;
        let rot = |lin: f64, arm: f64| lin / arm;
        Self {
            period_s,
            actuator_stroke_m: stroke,
            actuator_velocity_ms: ActVec::repeat(0.5 * MARGIN),
            actuator_acceleration_ms2: ActVec::repeat(2.0 * G * MARGIN),
            dof_position: DofVec::from_column_slice(&[
                0.125 * MARGIN,
                0.125 * MARGIN,
                0.1 * MARGIN,
                rot(0.1, vertical_arm) * MARGIN,
                rot(0.1, vertical_arm) * MARGIN,
                rot(0.125, horizontal_arm) * MARGIN,
            ]),
            dof_velocity: DofVec::from_column_slice(&[
                0.5 * MARGIN,
                0.5 * MARGIN,
                0.5 * MARGIN,
                rot(0.5, vertical_arm) * MARGIN,
                rot(0.5, vertical_arm) * MARGIN,
                rot(0.5, horizontal_arm) * MARGIN,
            ]),
            dof_acceleration: DofVec::from_column_slice(&[
                2.0 * G * MARGIN,
                2.0 * G * MARGIN,
                2.0 * G * MARGIN,
                rot(2.0 * G, vertical_arm) * MARGIN,
                rot(2.0 * G, vertical_arm) * MARGIN,
                rot(2.0 * G, horizontal_arm) * MARGIN,
            ]),
            sync_error: DofVec::from_column_slice(&[2e-3, 2e-3, 2e-3, 2e-3, 2e-3, 2e-3]),
            sync_response_time_s: DEFAULT_SYNC_RESPONSE_TIME_S,
            chamber_pressure_min_pa: 0.2e6,
            chamber_pressure_max_pa: 25e6 * MARGIN,
            // Below the first-stage accumulator's gas pre-charge (eq 8: P10 = 0.85 P1min with
            // P1min = 0.88 x 1.56 MPa = 1.373 MPa) the accumulator has emptied and the balance is
            // lost; the chambers legitimately sit at the pre-charge before GBC charges them.
            balance_pressure_min_pa: 0.85 * 1.373e6 / MARGIN,
            balance_pressure_max_pa: 4.68e6 * MARGIN,
            sensor_ranges: SensorRanges {
                lvdt_m: 0.15,
                accel_ms2: 5.0 * G,
                pressure_min_pa: -0.5e6,
                pressure_max_pa: 35e6,
            },
            stuck_samples: 50,
            stuck_command_min: 0.02,
            max_consecutive_stale: 5,
            max_late_frames: 10,
            max_consecutive_overruns: 5,
        }
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), InterlockError> {
        let bad = |field, reason| Err(InterlockError::InvalidParam { field, reason });
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.period_s) {
            return bad("period_s", "must be finite and > 0");
        }
        let vectors: [(&'static str, &[f64]); 7] = [
            ("actuator_stroke_m", self.actuator_stroke_m.as_slice()),
            ("actuator_velocity_ms", self.actuator_velocity_ms.as_slice()),
            (
                "actuator_acceleration_ms2",
                self.actuator_acceleration_ms2.as_slice(),
            ),
            ("dof_position", self.dof_position.as_slice()),
            ("dof_velocity", self.dof_velocity.as_slice()),
            ("dof_acceleration", self.dof_acceleration.as_slice()),
            ("sync_error", self.sync_error.as_slice()),
        ];
        for (field, values) in vectors {
            // +inf is allowed (limit disabled); NaN, zero and negative are not.
            if values.iter().any(|v| v.is_nan() || *v <= 0.0) {
                return bad(field, "every element must be > 0 (use inf to disable)");
            }
        }
        if !(self.sync_response_time_s.is_finite()
            && (0.0..=MAX_SYNC_RESPONSE_TIME_S).contains(&self.sync_response_time_s))
        {
            return bad("sync_response_time_s", "must be within 0..=1 s");
        }
        let ordered = |lo: f64, hi: f64| !lo.is_nan() && !hi.is_nan() && lo < hi;
        if !ordered(self.chamber_pressure_min_pa, self.chamber_pressure_max_pa) {
            return bad("chamber_pressure_min_pa", "must be below chamber_pressure_max_pa");
        }
        if !ordered(self.balance_pressure_min_pa, self.balance_pressure_max_pa) {
            return bad("balance_pressure_min_pa", "must be below balance_pressure_max_pa");
        }
        let r = &self.sensor_ranges;
        if !positive(r.lvdt_m) {
            return bad("sensor_ranges.lvdt_m", "must be finite and > 0");
        }
        if !positive(r.accel_ms2) {
            return bad("sensor_ranges.accel_ms2", "must be finite and > 0");
        }
        if !(r.pressure_min_pa.is_finite()
            && r.pressure_max_pa.is_finite()
            && r.pressure_min_pa < r.pressure_max_pa)
        {
            return bad(
                "sensor_ranges.pressure_min_pa",
                "must be finite and below sensor_ranges.pressure_max_pa",
            );
        }
        if self.stuck_command_min.is_nan() || self.stuck_command_min < 0.0 {
            return bad("stuck_command_min", "must be >= 0");
        }
        Ok(())
    }
}
