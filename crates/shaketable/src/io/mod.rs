//! The I/O contract between a controller and a table: what crosses the boundary each period
//! (commands out, measurements in, their channel layout on the wire), the [`Plant`] trait every
//! procedure drives, what a plant may offer besides (ground truth, link health, fault
//! injection), and the [`Pacer`] that calls the controller's periods; the rig's
//! [`TableDescription`] the gain design reads; and the [`ValveBench`], the valve amplifiers'
//! test function the valve tuning runs on, with the [`ValveTuning`] it installs.
//!
//! `control`, `plant` and `shaketable-rt` import the contract from here: the controller knows
//! nothing of the simulator, and the simulator and the network plant implement the same trait.
//! This module is the root of the library's imports: it takes only leaves (`types`,
//! `kinematics`, `validate`, `limits`, `units`), never `control`, `plant`, `hydraulics` or
//! `experiment` (the architecture test holds it).

pub mod capabilities;
pub mod channels;
pub mod health;
pub mod pace;
pub mod plant;
pub mod table_description;
pub mod valve_bench;
pub mod valve_tuning;

pub use capabilities::{FaultInjection, GroundTruth, LinkHealth, SupervisedPlant, TrueState};
pub use channels::{COMMAND_CHANNELS, MEASUREMENT_CHANNELS, TableCommand, TableMeasurement};
pub use health::{LinkFlags, TimingFlags};
pub use pace::{Pacer, Unpaced};
pub use plant::Plant;
pub use table_description::TableDescription;
pub use valve_bench::{BenchError, BenchRecord, BenchTest, BenchWaveform, ValveBench, ValveId};
pub use valve_tuning::ValveTuning;
