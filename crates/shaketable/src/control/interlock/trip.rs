//! What tripped: cause, table, channel, value, limit and time; channel names.

use serde::{Deserialize, Serialize};

use crate::types::{ACT_NAMES, DOF_NAMES, N_ACT};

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
    /// The sync error predicted one response time ahead, |e + de/dt t_response|
    /// (`InterlockParams::sync_response_time_s`), above the sync limit while the measured one is
    /// still within it (`channel` = DOF index; `value` = the prediction, `sync_error_measured` and
    /// `sync_error_rate` what it came from): the tables would pass the limit before the shutdown
    /// can turn them.
    SyncErrorPredicted,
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
    /// The operator asked the run to stop (SIGINT/SIGTERM to `control`): not a limit, but the
    /// same synchronized ramp-down.
    OperatorStop,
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
    /// For a sync trip (`SyncError`, `SyncErrorPredicted`): the measured sync error e of the
    /// tripping DOF, m or rad (None for other causes).
    pub sync_error_measured: Option<f64>,
    /// For a sync trip: the rate de/dt of that sync error (difference of the tables' DOF velocity
    /// estimates), m/s or rad/s (None for other causes).
    pub sync_error_rate: Option<f64>,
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
            DofPosition | DofVelocity | DofAcceleration | SyncError | SyncErrorPredicted => {
                format!("dof.{}", DOF_NAMES.get(ch).unwrap_or(&"?"))
            }
            ChamberPressureLow | ChamberPressureHigh => {
                let side = if ch < N_ACT { "a" } else { "b" };
                format!("pressure_{side}.{}", ACT_NAMES.get(ch % N_ACT).unwrap_or(&"?"))
            }
            BalancePressureLow | BalancePressureHigh => format!("balance.{ch}"),
            CommandNotFinite => command_channel_name(ch),
            LinkLoss | LateFrames | ControllerOverrun | OperatorStop => "-".to_string(),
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
        )?;
        if let (Some(e), Some(rate)) = (self.sync_error_measured, self.sync_error_rate) {
            write!(f, " (measured {e:.6e}, rate {rate:.6e} /s)")?;
        }
        Ok(())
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
