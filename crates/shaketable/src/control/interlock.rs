//! Safety interlocks: limits, sensor faults, link faults; gradual synchronized shutdown.
//!
//! The paper's reason for synchronization control (section 1, section 3.2) is that a table losing
//! control can destroy a costly specimen carried by both tables. Commercial controllers answer with
//! limit detectors and a gradual shutdown; this module is that layer, usable offline (inside a
//! simulated run) and in real time (inside the 1 ms loop of `shaketable-rt`).
//!
//! ```text
//!  measurements ─┐
//!  commands     ─┤   ┌───────────── Interlock::check (every tick, no allocation) ──────────────┐
//!  DOF estimates ─┼──►│ sensor faults: NaN, out of range, stuck (no change for N samples while  │
//!  link flags   ─┤   │   the actuator is commanded) ─► chamber/balance pressure ─► limits:      │──► Option<Trip>
//!  timing flags ─┘   │   actuator stroke/velocity/accel, DOF position/velocity/accel, sync ─►   │   (latched)
//!                    │   link loss, late frames, controller overruns                           │
//!                    └──────────────────────────────────────────────────────────────────────────┘
//!  on a trip:  RampDown  r_j(t) = q_j(t0) * (1 + cos(pi (t - t0) / T_r)) / 2   for every table j
//! ```
//!
//! Inputs are plain values: [`TableMeasurement`]/[`TableCommand`] from the I/O contract, DOF
//! estimates as [`DofState`] per table, and [`LinkFlags`]/[`TimingFlags`]. The interlock therefore
//! does not depend on any controller type.
//!
//! The first trip latches: later calls to [`Interlock::check`] return the same [`Trip`] until
//! [`Interlock::reset`]. Checks run in a fixed order (sensor faults first, because a faulty
//! sensor makes every limit computed from it meaningless; then pressures, because a lost supply
//! is the cause of the motion that follows; then motion limits, sync, link and timing); within one tick the first violated check is the one reported.

use serde::{Deserialize, Serialize};

use crate::io::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS, TableCommand, TableMeasurement};
pub use crate::io::{LinkFlags, TimingFlags};
use crate::types::{ACT_NAMES, ActVec, DOF_NAMES, DofVec, N_ACT, N_DOF};

/// Error in [`InterlockParams`] or in the inputs of a check; names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InterlockError {
    /// A parameter is out of its valid range.
    #[error("interlock parameter `{field}` is invalid: {reason}")]
    InvalidParam {
        field: &'static str,
        reason: &'static str,
    },
    /// A slice given to a check has the wrong number of tables.
    #[error("interlock `{field}` has {got} tables, expected {expected}")]
    TableCount {
        field: &'static str,
        got: usize,
        expected: usize,
    },
}

/// Rigid-body motion estimate of one table in DOF space (position, velocity, acceleration), as the
/// controller computes it from the LVDTs through H_h, eq. (40), and from the accelerometers: the
/// same type the base loop estimates (`BaseLoop::dof_state`).
pub use crate::control::dof_state::DofState;

/// Everything the interlock looks at in one tick. One element per table in each slice.
#[derive(Debug, Clone, Copy)]
pub struct InterlockInput<'a> {
    /// Time of this tick since the start of the run, s.
    pub time_s: f64,
    /// Sensor readings.
    pub measurements: &'a [TableMeasurement],
    /// Commands sent this tick (used by the stuck-sensor check: a sensor is only "stuck" when its
    /// actuator is being driven).
    pub commands: &'a [TableCommand],
    /// DOF estimates.
    pub dof: &'a [DofState],
    /// Link health.
    pub link: LinkFlags,
    /// Loop health.
    pub timing: TimingFlags,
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

/// What tripped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TripCause {
    /// A sensor channel read NaN or infinity (`channel` = wire channel index, 0..36).
    SensorNotFinite,
    /// A sensor channel read outside its transducer's full scale (`channel` = wire index).
    SensorOutOfRange,
    /// A sensor channel did not change while its actuator was commanded (`channel` = wire index).
    SensorStuck,
    /// |LVDT| above the actuator stroke limit (`channel` = actuator index).
    ActuatorStroke,
    /// |LVDT velocity| above the limit (`channel` = actuator index).
    ActuatorVelocity,
    /// |accelerometer| above the limit (`channel` = actuator index).
    ActuatorAcceleration,
    /// |DOF position| above the limit (`channel` = DOF index).
    DofPosition,
    /// |DOF velocity| above the limit (`channel` = DOF index).
    DofVelocity,
    /// |DOF acceleration| above the limit (`channel` = DOF index).
    DofAcceleration,
    /// |q_table - q_0| above the sync limit (`channel` = DOF index).
    SyncError,
    /// A chamber pressure below its minimum (`channel` = actuator index, +8 for chamber B).
    ChamberPressureLow,
    /// A chamber pressure above its maximum (`channel` as for `ChamberPressureLow`).
    ChamberPressureHigh,
    /// A balance pressure below its minimum (`channel` = balance chamber index).
    BalancePressureLow,
    /// A balance pressure above its maximum.
    BalancePressureHigh,
    /// Too many consecutive stale measurements: the link is lost.
    LinkLoss,
    /// Too many late frames.
    LateFrames,
    /// Too many consecutive loop overruns.
    ControllerOverrun,
    /// A command was NaN or infinite (`channel` = command wire index, 0..12).
    CommandNotFinite,
}

/// A latched interlock trip: what, where, how much, when.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trip {
    /// What tripped.
    pub cause: TripCause,
    /// Table index (None for system-wide causes: link, timing).
    pub table: Option<usize>,
    /// Channel index; its meaning depends on `cause` (see [`TripCause`]).
    pub channel: Option<usize>,
    /// Offending value (SI; counts for link/timing causes; NaN for a non-finite reading).
    pub value: f64,
    /// The limit it crossed.
    pub limit: f64,
    /// Time of the tick that tripped, s.
    pub time_s: f64,
}

impl Trip {
    /// Human-readable channel name, e.g. `lvdt.X1`, `dof.z`, `pressure_b.Z3`, or `-`.
    pub fn channel_name(&self) -> String {
        let Some(ch) = self.channel else {
            return "-".to_string();
        };
        use TripCause::*;
        match self.cause {
            SensorNotFinite | SensorOutOfRange | SensorStuck => measurement_channel_name(ch),
            ActuatorStroke | ActuatorVelocity | ActuatorAcceleration => {
                ACT_NAMES.get(ch).unwrap_or(&"?").to_string()
            }
            DofPosition | DofVelocity | DofAcceleration | SyncError => {
                format!("dof.{}", DOF_NAMES.get(ch).unwrap_or(&"?"))
            }
            ChamberPressureLow | ChamberPressureHigh => {
                let side = if ch < N_ACT { "a" } else { "b" };
                format!("pressure_{side}.{}", ACT_NAMES.get(ch % N_ACT).unwrap_or(&"?"))
            }
            BalancePressureLow | BalancePressureHigh => format!("balance.{ch}"),
            CommandNotFinite => command_channel_name(ch),
            LinkLoss | LateFrames | ControllerOverrun => "-".to_string(),
        }
    }
}

impl std::fmt::Display for Trip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?} at t = {:.4} s", self.cause, self.time_s)?;
        if let Some(t) = self.table {
            write!(f, ", table {}", t + 1)?;
        }
        write!(
            f,
            ", channel {}: value {:.6e}, limit {:.6e}",
            self.channel_name(),
            self.value,
            self.limit
        )
    }
}

/// Name of a measurement wire channel (order of `TableMeasurement::to_channels`).
pub fn measurement_channel_name(ch: usize) -> String {
    match ch {
        0..8 => format!("lvdt.{}", ACT_NAMES[ch]),
        8..16 => format!("accel.{}", ACT_NAMES[ch - 8]),
        16..24 => format!("pressure_a.{}", ACT_NAMES[ch - 16]),
        24..32 => format!("pressure_b.{}", ACT_NAMES[ch - 24]),
        32..36 => format!("balance.{}", ch - 32),
        _ => "?".to_string(),
    }
}

/// Name of a command wire channel (order of `TableCommand::to_channels`).
pub fn command_channel_name(ch: usize) -> String {
    match ch {
        0..8 => format!("valve.{}", ACT_NAMES[ch]),
        8..12 => format!("balance_valve.{}", ch - 8),
        _ => "?".to_string(),
    }
}

/// Per-table memory of the previous tick, pre-allocated at construction.
#[derive(Debug, Clone, Copy)]
struct TableMemory {
    previous: [f64; MEASUREMENT_CHANNELS],
    unchanged: [u32; MEASUREMENT_CHANNELS],
    has_previous: bool,
    /// Ticks between `previous` and the current tick (> 1 after stale ticks).
    elapsed_ticks: u32,
}

impl Default for TableMemory {
    fn default() -> Self {
        Self {
            previous: [0.0; MEASUREMENT_CHANNELS],
            unchanged: [0; MEASUREMENT_CHANNELS],
            has_previous: false,
            elapsed_ticks: 1,
        }
    }
}

/// The interlock: validated limits, per-table memory, the latched trip.
#[derive(Debug, Clone)]
pub struct Interlock {
    params: InterlockParams,
    memory: Vec<TableMemory>,
    trip: Option<Trip>,
}

impl Interlock {
    /// Build for `num_tables` tables (>= 1). All memory is allocated here.
    pub fn new(params: InterlockParams, num_tables: usize) -> Result<Self, InterlockError> {
        params.validate()?;
        if num_tables == 0 {
            return Err(InterlockError::InvalidParam {
                field: "num_tables",
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            params,
            memory: vec![TableMemory::default(); num_tables],
            trip: None,
        })
    }

    /// The limits.
    pub fn params(&self) -> &InterlockParams {
        &self.params
    }

    /// Number of tables watched.
    pub fn num_tables(&self) -> usize {
        self.memory.len()
    }

    /// The latched trip, if any.
    pub fn trip(&self) -> Option<&Trip> {
        self.trip.as_ref()
    }

    /// True once tripped (until [`Interlock::reset`]).
    pub fn is_tripped(&self) -> bool {
        self.trip.is_some()
    }

    /// Clear the latch and the per-table memory (operator acknowledgement).
    pub fn reset(&mut self) {
        self.trip = None;
        self.memory.fill(TableMemory::default());
    }

    /// Run every check on this tick's values. Returns the latched trip (the first one ever seen),
    /// or `None` while all is well. Allocation-free.
    pub fn check(&mut self, input: &InterlockInput<'_>) -> Result<Option<Trip>, InterlockError> {
        let n = self.memory.len();
        for (field, got) in [
            ("measurements", input.measurements.len()),
            ("commands", input.commands.len()),
            ("dof", input.dof.len()),
        ] {
            if got != n {
                return Err(InterlockError::TableCount {
                    field,
                    got,
                    expected: n,
                });
            }
        }
        // Memory is updated on every tick, even after a trip, so the stuck counters stay honest.
        let fresh = self.evaluate(input);
        self.update_memory(input);
        if self.trip.is_none() {
            self.trip = fresh;
        }
        Ok(self.trip)
    }

    fn evaluate(&self, input: &InterlockInput<'_>) -> Option<Trip> {
        let p = &self.params;
        let t = input.time_s;
        let trip = |cause, table: Option<usize>, channel: Option<usize>, value, limit| {
            Some(Trip {
                cause,
                table,
                channel,
                value,
                limit,
                time_s: t,
            })
        };
        for (j, (m, c)) in input.measurements.iter().zip(input.commands).enumerate() {
            let mut ch = [0.0; MEASUREMENT_CHANNELS];
            m.to_channels(&mut ch);
            let mut cmd = [0.0; COMMAND_CHANNELS];
            c.to_channels(&mut cmd);
            if let Some(k) = cmd.iter().position(|v| !v.is_finite()) {
                return trip(TripCause::CommandNotFinite, Some(j), Some(k), cmd[k], 1.0);
            }
            if let Some(k) = ch.iter().position(|v| !v.is_finite()) {
                return trip(TripCause::SensorNotFinite, Some(j), Some(k), ch[k], f64::NAN);
            }
            for (k, &v) in ch.iter().enumerate() {
                let (lo, hi) = self.sensor_range(k);
                if v < lo || v > hi {
                    let limit = if v < lo { lo } else { hi };
                    return trip(TripCause::SensorOutOfRange, Some(j), Some(k), v, limit);
                }
            }
            // A held (stale) measurement is not a new sample: no stuck or velocity check on it.
            let stale = input.link.consecutive_stale > 0;
            if p.stuck_samples > 0 && !stale {
                let memory = &self.memory[j];
                for (k, &v) in ch.iter().enumerate() {
                    let Some(act) = actuator_of_channel(k) else {
                        continue;
                    };
                    let unchanged = memory.has_previous && v.to_bits() == memory.previous[k].to_bits();
                    let commanded = c.valve[act].abs() > p.stuck_command_min;
                    if unchanged && commanded && memory.unchanged[k] + 1 >= p.stuck_samples {
                        return trip(
                            TripCause::SensorStuck,
                            Some(j),
                            Some(k),
                            f64::from(memory.unchanged[k] + 1),
                            f64::from(p.stuck_samples),
                        );
                    }
                }
            }
            for i in 0..N_ACT {
                for (side, pressure) in [(0, m.pressure_a[i]), (N_ACT, m.pressure_b[i])] {
                    if pressure < p.chamber_pressure_min_pa {
                        return trip(
                            TripCause::ChamberPressureLow,
                            Some(j),
                            Some(i + side),
                            pressure,
                            p.chamber_pressure_min_pa,
                        );
                    }
                    if pressure > p.chamber_pressure_max_pa {
                        return trip(
                            TripCause::ChamberPressureHigh,
                            Some(j),
                            Some(i + side),
                            pressure,
                            p.chamber_pressure_max_pa,
                        );
                    }
                }
            }
            for (i, &pressure) in m.balance_pressure.iter().enumerate() {
                if pressure < p.balance_pressure_min_pa {
                    return trip(
                        TripCause::BalancePressureLow,
                        Some(j),
                        Some(i),
                        pressure,
                        p.balance_pressure_min_pa,
                    );
                }
                if pressure > p.balance_pressure_max_pa {
                    return trip(
                        TripCause::BalancePressureHigh,
                        Some(j),
                        Some(i),
                        pressure,
                        p.balance_pressure_max_pa,
                    );
                }
            }
            for i in 0..N_ACT {
                let x = m.lvdt[i];
                if x.abs() > p.actuator_stroke_m[i] {
                    return trip(
                        TripCause::ActuatorStroke,
                        Some(j),
                        Some(i),
                        x,
                        p.actuator_stroke_m[i],
                    );
                }
                let memory = &self.memory[j];
                if memory.has_previous && !stale {
                    // Over the ticks since the last fresh sample (1 unless the link was stale).
                    let elapsed = p.period_s * f64::from(memory.elapsed_ticks);
                    let v = (x - memory.previous[i]) / elapsed;
                    if v.abs() > p.actuator_velocity_ms[i] {
                        return trip(
                            TripCause::ActuatorVelocity,
                            Some(j),
                            Some(i),
                            v,
                            p.actuator_velocity_ms[i],
                        );
                    }
                }
                let a = m.accel[i];
                if a.abs() > p.actuator_acceleration_ms2[i] {
                    return trip(
                        TripCause::ActuatorAcceleration,
                        Some(j),
                        Some(i),
                        a,
                        p.actuator_acceleration_ms2[i],
                    );
                }
            }
            let d = &input.dof[j];
            let dof_checks = [
                (TripCause::DofPosition, &d.pos, &p.dof_position),
                (TripCause::DofVelocity, &d.vel, &p.dof_velocity),
                (TripCause::DofAcceleration, &d.acc, &p.dof_acceleration),
            ];
            for (cause, values, limits) in dof_checks {
                for k in 0..N_DOF {
                    if exceeds(values[k], limits[k]) {
                        return trip(cause, Some(j), Some(k), values[k], limits[k]);
                    }
                }
            }
            if j > 0 {
                let reference = &input.dof[0].pos;
                for k in 0..N_DOF {
                    let e = d.pos[k] - reference[k];
                    if exceeds(e, p.sync_error[k]) {
                        return trip(TripCause::SyncError, Some(j), Some(k), e, p.sync_error[k]);
                    }
                }
            }
        }
        let link = input.link;
        if p.max_consecutive_stale > 0 && link.consecutive_stale >= p.max_consecutive_stale {
            return trip(
                TripCause::LinkLoss,
                None,
                None,
                f64::from(link.consecutive_stale),
                f64::from(p.max_consecutive_stale),
            );
        }
        if link.late_frames > p.max_late_frames {
            return trip(
                TripCause::LateFrames,
                None,
                None,
                link.late_frames as f64,
                p.max_late_frames as f64,
            );
        }
        let overruns = input.timing.consecutive_overruns;
        if p.max_consecutive_overruns > 0 && overruns >= p.max_consecutive_overruns {
            return trip(
                TripCause::ControllerOverrun,
                None,
                None,
                f64::from(overruns),
                f64::from(p.max_consecutive_overruns),
            );
        }
        None
    }

    fn update_memory(&mut self, input: &InterlockInput<'_>) {
        let threshold = self.params.stuck_command_min;
        if input.link.consecutive_stale > 0 {
            for memory in &mut self.memory {
                memory.elapsed_ticks = memory.elapsed_ticks.saturating_add(1);
            }
            return;
        }
        for ((memory, m), c) in self.memory.iter_mut().zip(input.measurements).zip(input.commands) {
            let mut ch = [0.0; MEASUREMENT_CHANNELS];
            m.to_channels(&mut ch);
            let has_previous = memory.has_previous;
            let channels = ch.iter().zip(&memory.previous).zip(memory.unchanged.iter_mut());
            for (k, ((value, previous), count)) in channels.enumerate() {
                let unchanged = has_previous && value.to_bits() == previous.to_bits();
                let commanded = actuator_of_channel(k).is_some_and(|a| c.valve[a].abs() > threshold);
                *count = if unchanged && commanded {
                    count.saturating_add(1)
                } else {
                    0
                };
            }
            memory.previous = ch;
            memory.has_previous = true;
            memory.elapsed_ticks = 1;
        }
    }

    /// Transducer range of a measurement wire channel.
    fn sensor_range(&self, k: usize) -> (f64, f64) {
        let r = &self.params.sensor_ranges;
        match k {
            0..8 => (-r.lvdt_m, r.lvdt_m),
            8..16 => (-r.accel_ms2, r.accel_ms2),
            _ => (r.pressure_min_pa, r.pressure_max_pa),
        }
    }
}

/// |value| > limit, or value is NaN (a NaN estimate must trip, not pass silently).
fn exceeds(value: f64, limit: f64) -> bool {
    value.is_nan() || value.abs() > limit
}

/// Actuator whose valve drives a measurement wire channel (None for balance pressures, which
/// follow their own valves and are checked only for range).
fn actuator_of_channel(k: usize) -> Option<usize> {
    (k < 32).then_some(k % N_ACT)
}

/// Gradual, synchronized shutdown: every table's reference goes from where it was at the trip to
/// rest along the same cosine shape over `duration_s`,
///
/// ```text
///   r_j(t) = q_j(t0) * s(t),   s(t) = (1 + cos(pi (t - t0) / T_r)) / 2  for t0 <= t < t0 + T_r,
///   s = 0 afterwards.
/// ```
///
/// Because the shape `s(t)` is common to all tables, the reference sync error
/// `r_j - r_0 = (q_j(t0) - q_0(t0)) s(t)` only shrinks during the ramp (the ramp never adds a
/// sync error of its own), and the sync controller is left on. The peak ramp velocity is
/// `|q_j(t0)| pi / (2 T_r)` and the peak acceleration `|q_j(t0)| pi^2 / (2 T_r^2)`: choose T_r so
/// these stay within the limits (e.g. 0.125 m over 2 s gives 0.098 m/s and 0.15 m/s^2).
#[derive(Debug, Clone)]
pub struct RampDown {
    duration_s: f64,
    start: Vec<DofVec>,
    start_time_s: Option<f64>,
}

impl RampDown {
    /// A ramp of `duration_s` (> 0) for `num_tables` tables; allocates here only.
    pub fn new(duration_s: f64, num_tables: usize) -> Result<Self, InterlockError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(InterlockError::InvalidParam {
                field: "ramp_duration_s",
                reason: "must be finite and > 0",
            });
        }
        if num_tables == 0 {
            return Err(InterlockError::InvalidParam {
                field: "num_tables",
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            duration_s,
            start: vec![DofVec::zeros(); num_tables],
            start_time_s: None,
        })
    }

    /// Start the ramp at `time_s` from `from` (one DOF reference per table, normally the reference
    /// in force at the trip). A second call while active is ignored (the first trip wins).
    pub fn start(&mut self, time_s: f64, from: &[DofVec]) -> Result<(), InterlockError> {
        if from.len() != self.start.len() {
            return Err(InterlockError::TableCount {
                field: "from",
                got: from.len(),
                expected: self.start.len(),
            });
        }
        if self.start_time_s.is_none() {
            self.start.copy_from_slice(from);
            self.start_time_s = Some(time_s);
        }
        Ok(())
    }

    /// True once started.
    pub fn is_active(&self) -> bool {
        self.start_time_s.is_some()
    }

    /// True when started and the ramp has reached rest at `time_s`.
    pub fn is_done(&self, time_s: f64) -> bool {
        self.start_time_s.is_some_and(|t0| time_s - t0 >= self.duration_s)
    }

    /// Ramp duration T_r, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The common shape s(t) in [0, 1] (1 before the start).
    pub fn shape(&self, time_s: f64) -> f64 {
        match self.start_time_s {
            None => 1.0,
            Some(t0) => {
                let tau = ((time_s - t0) / self.duration_s).clamp(0.0, 1.0);
                0.5 * (1.0 + (std::f64::consts::PI * tau).cos())
            }
        }
    }

    /// Write the ramp reference of every table at `time_s` into `out` (one per table).
    /// Before [`RampDown::start`] it leaves `out` unchanged. Allocation-free.
    pub fn reference(&self, time_s: f64, out: &mut [DofVec]) -> Result<(), InterlockError> {
        if out.len() != self.start.len() {
            return Err(InterlockError::TableCount {
                field: "out",
                got: out.len(),
                expected: self.start.len(),
            });
        }
        if self.start_time_s.is_none() {
            return Ok(());
        }
        let s = self.shape(time_s);
        for (o, q0) in out.iter_mut().zip(&self.start) {
            *o = q0 * s;
        }
        Ok(())
    }
}

/// What the supervised loop should do this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SupervisorMode {
    /// No trip: follow the test reference.
    Running,
    /// Tripped: follow the ramp-down reference (sync control stays on).
    RampingDown,
    /// The ramp has reached rest: hold zero; the run may end.
    AtRest,
}

/// The interlock and the ramp-down wired together, for any loop (offline or real time):
///
/// ```text
///   every tick:  mode = supervisor.reference(t, &mut reference)   // ramp overrides after a trip
///                controller(reference) -> commands -> plant -> measurements
///                supervisor.check(&input, &reference)             // a first trip starts the ramp
/// ```
///
/// The ramp starts from the DOF reference in force at the tripping tick, for every table at once.
#[derive(Debug, Clone)]
pub struct SafetySupervisor {
    interlock: Interlock,
    ramp: RampDown,
}

impl SafetySupervisor {
    /// Validate `params`, build the ramp of `ramp_duration_s` for `num_tables` tables.
    pub fn new(
        params: InterlockParams,
        ramp_duration_s: f64,
        num_tables: usize,
    ) -> Result<Self, InterlockError> {
        Ok(Self {
            interlock: Interlock::new(params, num_tables)?,
            ramp: RampDown::new(ramp_duration_s, num_tables)?,
        })
    }

    /// The mode at `time_s`; when ramping (or at rest) `reference` is overwritten with the ramp.
    pub fn reference(&self, time_s: f64, reference: &mut [DofVec]) -> Result<SupervisorMode, InterlockError> {
        if !self.ramp.is_active() {
            return Ok(SupervisorMode::Running);
        }
        self.ramp.reference(time_s, reference)?;
        Ok(if self.ramp.is_done(time_s) {
            SupervisorMode::AtRest
        } else {
            SupervisorMode::RampingDown
        })
    }

    /// Check this tick; on the first trip start the ramp from `reference_in_force` (one DOF
    /// reference per table). Returns the latched trip.
    pub fn check(
        &mut self,
        input: &InterlockInput<'_>,
        reference_in_force: &[DofVec],
    ) -> Result<Option<Trip>, InterlockError> {
        let trip = self.interlock.check(input)?;
        if let Some(t) = trip
            && !self.ramp.is_active()
        {
            self.ramp.start(t.time_s, reference_in_force)?;
        }
        Ok(trip)
    }

    /// The latched trip.
    pub fn trip(&self) -> Option<&Trip> {
        self.interlock.trip()
    }

    /// The interlock.
    pub fn interlock(&self) -> &Interlock {
        &self.interlock
    }

    /// The ramp.
    pub fn ramp(&self) -> &RampDown {
        &self.ramp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 1e-3;

    /// A healthy table at rest: pressures mid-range, balance at its working pressure.
    fn healthy() -> TableMeasurement {
        TableMeasurement {
            pressure_a: ActVec::repeat(12.5e6),
            pressure_b: ActVec::repeat(12.5e6),
            balance_pressure: crate::types::BalanceVec::repeat(1.56e6),
            ..Default::default()
        }
    }

    struct Rig {
        interlock: Interlock,
        m: [TableMeasurement; 2],
        c: [TableCommand; 2],
        d: [DofState; 2],
        link: LinkFlags,
        timing: TimingFlags,
        k: usize,
    }

    impl Rig {
        fn new() -> Self {
            Self {
                interlock: Interlock::new(InterlockParams::paper_defaults(T), 2).unwrap(),
                m: [healthy(); 2],
                c: [TableCommand::default(); 2],
                d: [DofState::default(); 2],
                link: LinkFlags::default(),
                timing: TimingFlags::default(),
                k: 0,
            }
        }
        fn tick(&mut self) -> Option<Trip> {
            let input = InterlockInput {
                time_s: self.k as f64 * T,
                measurements: &self.m,
                commands: &self.c,
                dof: &self.d,
                link: self.link,
                timing: self.timing,
            };
            self.k += 1;
            self.interlock.check(&input).unwrap()
        }
        /// Move the LVDTs a little each tick so no channel looks stuck.
        fn wiggle(&mut self) {
            let v = 1e-5 * (self.k % 7) as f64;
            for m in &mut self.m {
                m.lvdt = ActVec::repeat(v);
                m.accel = ActVec::repeat(v);
                m.pressure_a = ActVec::repeat(12.5e6 + v);
                m.pressure_b = ActVec::repeat(12.5e6 - v);
            }
        }
    }

    #[test]
    fn paper_defaults_are_valid_and_a_healthy_rig_does_not_trip() {
        let mut rig = Rig::new();
        for _ in 0..200 {
            rig.wiggle();
            assert_eq!(rig.tick(), None);
        }
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut p = InterlockParams::paper_defaults(T);
        p.sync_error[2] = 0.0;
        assert_eq!(
            p.validate(),
            Err(InterlockError::InvalidParam {
                field: "sync_error",
                reason: "every element must be > 0 (use inf to disable)"
            })
        );
        let mut p = InterlockParams::paper_defaults(T);
        p.period_s = f64::NAN;
        assert!(matches!(
            p.validate(),
            Err(InterlockError::InvalidParam {
                field: "period_s",
                ..
            })
        ));
        let mut p = InterlockParams::paper_defaults(T);
        p.chamber_pressure_min_pa = 30e6;
        assert!(matches!(
            p.validate(),
            Err(InterlockError::InvalidParam {
                field: "chamber_pressure_min_pa",
                ..
            })
        ));
    }

    #[test]
    fn wrong_table_count_is_an_error_not_a_panic() {
        let mut il = Interlock::new(InterlockParams::paper_defaults(T), 2).unwrap();
        let m = [healthy()];
        let c = [TableCommand::default(); 2];
        let d = [DofState::default(); 2];
        let input = InterlockInput {
            time_s: 0.0,
            measurements: &m,
            commands: &c,
            dof: &d,
            link: LinkFlags::default(),
            timing: TimingFlags::default(),
        };
        assert_eq!(
            il.check(&input),
            Err(InterlockError::TableCount {
                field: "measurements",
                got: 1,
                expected: 2
            })
        );
    }

    #[test]
    fn stroke_limit_trips_on_the_first_sample_beyond_it_and_latches() {
        let mut rig = Rig::new();
        rig.tick();
        // Table 1 limit for Z1 = 0.1 m * 1.1 (Table 1 of the paper plus the 10 % margin).
        rig.m[1].lvdt[4] = 0.111;
        rig.m[1].lvdt[4] -= 0.0; // stays beyond the limit
        // velocity (0.111 m in 1 ms) would also trip, but stroke is checked first.
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::ActuatorStroke);
        assert_eq!(trip.table, Some(1));
        assert_eq!(trip.channel, Some(4));
        assert_eq!(trip.channel_name(), "Z1");
        assert!((trip.limit - 0.11).abs() < 1e-12);
        assert!((trip.time_s - 1e-3).abs() < 1e-12);
        // Back within limits: the trip stays latched, with its original time.
        rig.m[1].lvdt[4] = 0.0;
        assert_eq!(rig.tick(), Some(trip));
        rig.interlock.reset();
        assert!(!rig.interlock.is_tripped());
    }

    #[test]
    fn actuator_velocity_is_the_lvdt_difference_over_the_period() {
        let mut rig = Rig::new();
        rig.tick();
        // 0.6 mm in 1 ms = 0.6 m/s > 0.55 m/s (0.5 m/s of Table 1 + 10 %).
        rig.m[0].lvdt[0] = 0.6e-3;
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::ActuatorVelocity);
        assert!((trip.value - 0.6).abs() < 1e-9);
    }

    #[test]
    fn stale_ticks_are_not_samples_for_velocity_or_stuck_checks() {
        let mut rig = Rig::new();
        let mut p = InterlockParams::paper_defaults(T);
        p.max_consecutive_stale = 0; // link loss is not what this test is about
        rig.interlock = Interlock::new(p, 2).unwrap();
        rig.c[0].valve[0] = 0.5; // commanded, so a held LVDT could look stuck
        rig.tick();
        // 60 stale ticks (more than stuck_samples = 50): the held, bit-identical measurement
        // would look stuck if stale ticks counted as samples.
        rig.link.consecutive_stale = 1;
        for _ in 0..60 {
            assert_eq!(rig.tick(), None);
            rig.link.consecutive_stale += 1;
        }
        // Fresh again: the table moved 2 mm over the 61 ticks since the last fresh sample,
        // 0.033 m/s, not 2 m/s (what 2 mm in one tick would be).
        rig.link.consecutive_stale = 0;
        rig.m[0].lvdt[0] = 2e-3;
        assert_eq!(rig.tick(), None);
        // One tick later a 1 mm jump is 1 m/s again: trips.
        rig.m[0].lvdt[0] = 3e-3;
        assert_eq!(rig.tick().unwrap().cause, TripCause::ActuatorVelocity);
    }

    #[test]
    fn acceleration_and_dof_limits_trip() {
        let mut rig = Rig::new();
        rig.m[0].accel[2] = -25.0; // > 2 g * 1.1 = 21.56 m/s^2
        assert_eq!(rig.tick().unwrap().cause, TripCause::ActuatorAcceleration);

        let mut rig = Rig::new();
        rig.d[0].vel[1] = 0.6;
        let trip = rig.tick().unwrap();
        assert_eq!((trip.cause, trip.channel), (TripCause::DofVelocity, Some(1)));

        let mut rig = Rig::new();
        rig.d[1].acc[5] = f64::NAN;
        assert_eq!(rig.tick().unwrap().cause, TripCause::DofAcceleration);
    }

    #[test]
    fn sync_error_between_tables_trips() {
        let mut rig = Rig::new();
        rig.d[0].pos[0] = 0.010;
        rig.d[1].pos[0] = 0.0119; // 1.9 mm apart: below the 2 mm limit
        assert_eq!(rig.tick(), None);
        rig.d[1].pos[0] = 0.0121; // 2.1 mm apart
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::SyncError);
        assert_eq!(trip.table, Some(1));
        assert_eq!(trip.channel_name(), "dof.x");
        assert!((trip.value - 2.1e-3).abs() < 1e-12);
    }

    #[test]
    fn pressure_limits_trip_low_and_high() {
        let mut rig = Rig::new();
        rig.m[1].pressure_b[6] = 0.1e6; // supply lost: below 0.2 MPa
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::ChamberPressureLow);
        assert_eq!(trip.channel_name(), "pressure_b.Z3");

        let mut rig = Rig::new();
        rig.m[0].balance_pressure[3] = 5.5e6; // > 4.68 MPa * 1.1
        assert_eq!(rig.tick().unwrap().cause, TripCause::BalancePressureHigh);
    }

    #[test]
    fn sensor_faults_nan_and_out_of_range_are_reported_by_wire_channel() {
        let mut rig = Rig::new();
        rig.m[0].accel[3] = f64::NAN;
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::SensorNotFinite);
        assert_eq!(trip.channel, Some(8 + 3));
        assert_eq!(trip.channel_name(), "accel.Y2");

        let mut rig = Rig::new();
        rig.m[1].pressure_a[0] = 40e6; // above the 35 MPa transducer full scale
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::SensorOutOfRange);
        assert_eq!(trip.channel_name(), "pressure_a.X1");
    }

    #[test]
    fn a_stuck_lvdt_trips_after_n_samples_only_while_commanded() {
        let mut rig = Rig::new();
        let n = rig.interlock.params().stuck_samples as usize;
        // Not commanded: a table at rest with constant readings never trips.
        for _ in 0..3 * n {
            assert_eq!(rig.tick(), None);
        }
        // Commanded: every other channel moves, LVDT X2 of table 0 reads the same value.
        rig.c[0].valve[2] = 0.5;
        let mut tripped_at = None;
        for i in 0..3 * n {
            rig.wiggle();
            rig.m[0].lvdt[2] = 0.0;
            if let Some(trip) = rig.tick() {
                tripped_at = Some((i, trip));
                break;
            }
        }
        let (i, trip) = tripped_at.expect("stuck LVDT must trip");
        assert_eq!(trip.cause, TripCause::SensorStuck);
        assert_eq!(trip.channel_name(), "lvdt.X2");
        // LVDT X2 reads 0.0 before and during the command: the i-th commanded sample is the
        // (i+1)-th unchanged one, so the N-th arrives at i = N - 1.
        assert_eq!(i, n - 1);
    }

    #[test]
    fn link_loss_late_frames_and_overruns_trip_at_their_counts() {
        let mut rig = Rig::new();
        rig.link.consecutive_stale = 4;
        assert_eq!(rig.tick(), None);
        rig.link.consecutive_stale = 5;
        assert_eq!(rig.tick().unwrap().cause, TripCause::LinkLoss);

        let mut rig = Rig::new();
        rig.link.late_frames = 11;
        assert_eq!(rig.tick().unwrap().cause, TripCause::LateFrames);

        let mut rig = Rig::new();
        rig.timing.consecutive_overruns = 5;
        let trip = rig.tick().unwrap();
        assert_eq!((trip.cause, trip.table), (TripCause::ControllerOverrun, None));
    }

    #[test]
    fn non_finite_command_trips() {
        let mut rig = Rig::new();
        rig.c[1].balance_valve[1] = f64::INFINITY;
        let trip = rig.tick().unwrap();
        assert_eq!(trip.cause, TripCause::CommandNotFinite);
        assert_eq!(trip.channel_name(), "balance_valve.1");
    }

    #[test]
    fn ramp_down_follows_the_cosine_and_keeps_tables_together() {
        let mut ramp = RampDown::new(2.0, 2).unwrap();
        let q0 = [
            DofVec::from_column_slice(&[0.1, 0.0, -0.05, 0.0, 0.0, 0.01]),
            DofVec::from_column_slice(&[0.1015, 0.0, -0.05, 0.0, 0.0, 0.01]),
        ];
        let mut out = [DofVec::repeat(7.0); 2];
        ramp.reference(0.5, &mut out).unwrap();
        assert_eq!(out[0][0], 7.0, "before start: untouched");
        ramp.start(1.0, &q0).unwrap();
        // Closed form: halfway through, s = (1 + cos(pi/2))/2 = 0.5.
        ramp.reference(2.0, &mut out).unwrap();
        assert!((out[0][0] - 0.05).abs() < 1e-15);
        assert!((out[1][2] + 0.025).abs() < 1e-15);
        // A quarter in: s = (1 + cos(pi/4))/2.
        let s = 0.5 * (1.0 + std::f64::consts::FRAC_PI_4.cos());
        assert!((ramp.shape(1.5) - s).abs() < 1e-15);
        // Sync error of the references never exceeds the initial one, and reaches 0.
        let initial = (q0[1][0] - q0[0][0]).abs();
        let mut t = 1.0;
        while t <= 3.5 {
            ramp.reference(t, &mut out).unwrap();
            assert!((out[1][0] - out[0][0]).abs() <= initial + 1e-15);
            t += 1e-3;
        }
        assert!(ramp.is_done(3.0));
        assert_eq!(out[0], DofVec::zeros());
        // Restarting while active is ignored.
        ramp.start(3.0, &[DofVec::repeat(1.0); 2]).unwrap();
        assert_eq!(ramp.shape(2.0), 0.5);
    }

    #[test]
    fn ramp_rejects_bad_duration_and_table_count() {
        assert!(RampDown::new(0.0, 2).is_err());
        assert!(RampDown::new(f64::INFINITY, 2).is_err());
        let mut ramp = RampDown::new(1.0, 2).unwrap();
        assert!(ramp.start(0.0, &[DofVec::zeros()]).is_err());
    }
    #[test]
    fn the_supervisor_starts_the_ramp_from_the_reference_in_force_at_the_trip() {
        let mut sup = SafetySupervisor::new(InterlockParams::paper_defaults(T), 0.1, 2).unwrap();
        let mut m = [healthy(); 2];
        let c = [TableCommand::default(); 2];
        let d = [DofState::default(); 2];
        let mut reference = [DofVec::repeat(0.01); 2];
        fn input<'a>(
            m: &'a [TableMeasurement],
            c: &'a [TableCommand],
            d: &'a [DofState],
            time_s: f64,
        ) -> InterlockInput<'a> {
            InterlockInput {
                time_s,
                measurements: m,
                commands: c,
                dof: d,
                link: LinkFlags::default(),
                timing: TimingFlags::default(),
            }
        }
        assert_eq!(sup.reference(0.0, &mut reference), Ok(SupervisorMode::Running));
        assert_eq!(sup.check(&input(&m, &c, &d, 0.0), &reference).unwrap(), None);
        m[0].pressure_a[0] = 0.0;
        let trip = sup.check(&input(&m, &c, &d, 0.05), &reference).unwrap().unwrap();
        assert_eq!(trip.cause, TripCause::ChamberPressureLow);
        let mut r = [DofVec::zeros(); 2];
        // Half-way through the 0.1 s ramp the reference is half the one in force at the trip.
        assert_eq!(sup.reference(0.1, &mut r), Ok(SupervisorMode::RampingDown));
        assert!((r[1][3] - 0.005).abs() < 1e-15);
        assert_eq!(sup.reference(0.16, &mut r), Ok(SupervisorMode::AtRest));
        assert_eq!(r[0], DofVec::zeros());
    }
}
