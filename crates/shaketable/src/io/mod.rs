//! The I/O contract between a controller and a table: what crosses the boundary each period
//! (commands out, measurements in, their channel layout on the wire), the [`Plant`] trait every
//! procedure drives, what a plant may offer besides (ground truth, link health), and the
//! [`Pacer`] that calls the controller's periods; and the [`ValveBench`], the valve amplifiers'
//! test function the valve tuning runs on.
//!
//! `control`, `plant` and `shaketable-rt` import the contract from here: the controller knows
//! nothing of the simulator, and the simulator and the network plant implement the same trait.

pub mod capabilities;
pub mod channels;
pub mod health;
pub mod pace;
pub mod plant;
pub mod valve_bench;

pub use capabilities::{GroundTruth, LinkHealth, SupervisedPlant, TrueState};
pub use channels::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS, TableCommand, TableMeasurement};
pub use health::{LinkFlags, TimingFlags};
pub use pace::{Pacer, Unpaced};
pub use plant::Plant;
pub use valve_bench::{BenchError, BenchRecord, BenchTest, BenchWaveform, ValveBench, ValveId};
