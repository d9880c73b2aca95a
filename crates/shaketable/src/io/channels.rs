//! What crosses the boundary between controller and table: commands out, measurements in.
//!
//! These two structs are the contract between the controllers (`control`), the simulated plant
//! (`plant`) and the network I/O link (`shaketable-rt`). Values are SI; valve commands are
//! normalised to [-1, 1] of rated spool opening (the D/A range).

use crate::types::{ActVec, BalanceVec};

/// Number of command channels of one table on the wire: 8 actuator valves + 4 balance valves.
pub const COMMAND_CHANNELS: usize = 12;
/// Number of sensor channels of one table on the wire:
/// 8 LVDT + 8 accelerometers + 8 chamber-A + 8 chamber-B pressures + 4 balance pressures.
pub const MEASUREMENT_CHANNELS: usize = 36;

/// Commands to one table for one controller period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TableCommand {
    /// Servo-valve command per actuator, normalised to [-1, 1] (order X1, Y1, X2, Y2, Z1..Z4).
    pub valve: ActVec,
    /// Gravity-balance servo-valve command per balance chamber, normalised to [-1, 1].
    pub balance_valve: BalanceVec,
}

/// What one table's sensors report at the end of a controller period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TableMeasurement {
    /// LVDT: piston displacement of each actuator from its mid-stroke position, m.
    pub lvdt: ActVec,
    /// Accelerometer on the platform next to each actuator, along its line of action, m/s^2.
    pub accel: ActVec,
    /// Pressure of chamber A (the chamber whose oil pushes the piston out, extending), Pa.
    pub pressure_a: ActVec,
    /// Pressure of chamber B (the chamber that retracts the piston), Pa.
    pub pressure_b: ActVec,
    /// Pressure in each gravity-balance chamber, Pa.
    pub balance_pressure: BalanceVec,
}

impl TableCommand {
    /// Flatten to the wire order: 8 valve commands, then 4 balance-valve commands.
    pub fn to_channels(&self, out: &mut [f64; COMMAND_CHANNELS]) {
        out[..8].copy_from_slice(self.valve.as_slice());
        out[8..].copy_from_slice(self.balance_valve.as_slice());
    }

    /// Rebuild from the wire order written by [`TableCommand::to_channels`].
    pub fn from_channels(ch: &[f64; COMMAND_CHANNELS]) -> Self {
        Self {
            valve: ActVec::from_column_slice(&ch[..8]),
            balance_valve: BalanceVec::from_column_slice(&ch[8..]),
        }
    }

    /// True when every channel is finite.
    pub fn is_finite(&self) -> bool {
        self.valve
            .iter()
            .chain(self.balance_valve.iter())
            .all(|v| v.is_finite())
    }
}

impl TableMeasurement {
    /// Flatten to the wire order: lvdt, accel, pressure_a, pressure_b (8 each), balance (4).
    pub fn to_channels(&self, out: &mut [f64; MEASUREMENT_CHANNELS]) {
        out[0..8].copy_from_slice(self.lvdt.as_slice());
        out[8..16].copy_from_slice(self.accel.as_slice());
        out[16..24].copy_from_slice(self.pressure_a.as_slice());
        out[24..32].copy_from_slice(self.pressure_b.as_slice());
        out[32..36].copy_from_slice(self.balance_pressure.as_slice());
    }

    /// Rebuild from the wire order written by [`TableMeasurement::to_channels`].
    pub fn from_channels(ch: &[f64; MEASUREMENT_CHANNELS]) -> Self {
        Self {
            lvdt: ActVec::from_column_slice(&ch[0..8]),
            accel: ActVec::from_column_slice(&ch[8..16]),
            pressure_a: ActVec::from_column_slice(&ch[16..24]),
            pressure_b: ActVec::from_column_slice(&ch[24..32]),
            balance_pressure: BalanceVec::from_column_slice(&ch[32..36]),
        }
    }

    /// True when every channel is finite.
    pub fn is_finite(&self) -> bool {
        self.lvdt
            .iter()
            .chain(self.accel.iter())
            .chain(self.pressure_a.iter())
            .chain(self.pressure_b.iter())
            .chain(self.balance_pressure.iter())
            .all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_round_trip_in_wire_order() {
        let mut m = TableMeasurement::default();
        for i in 0..8 {
            m.lvdt[i] = i as f64;
            m.accel[i] = 10.0 + i as f64;
            m.pressure_a[i] = 20.0 + i as f64;
            m.pressure_b[i] = 30.0 + i as f64;
        }
        for i in 0..4 {
            m.balance_pressure[i] = 40.0 + i as f64;
        }
        let mut ch = [0.0; MEASUREMENT_CHANNELS];
        m.to_channels(&mut ch);
        assert_eq!(ch[9], 11.0);
        assert_eq!(ch[35], 43.0);
        assert_eq!(TableMeasurement::from_channels(&ch), m);

        let mut c = TableCommand::default();
        c.valve[7] = 0.5;
        c.balance_valve[0] = -0.25;
        let mut cc = [0.0; COMMAND_CHANNELS];
        c.to_channels(&mut cc);
        assert_eq!(cc[7], 0.5);
        assert_eq!(cc[8], -0.25);
        assert_eq!(TableCommand::from_channels(&cc), c);
    }

    #[test]
    fn non_finite_channels_are_caught() {
        let mut m = TableMeasurement::default();
        assert!(m.is_finite());
        m.pressure_b[3] = f64::NAN;
        assert!(!m.is_finite());
        let mut c = TableCommand::default();
        c.balance_valve[2] = f64::INFINITY;
        assert!(!c.is_finite());
    }
}
