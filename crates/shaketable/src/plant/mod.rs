//! The simulated plant: actuators, 6-DOF tables, gravity balance, specimen, sensors, assembly.
//!
//! Entry point: [`MultiTablePlant`] built from [`PlantParams`], implementing
//! [`crate::io::Plant`]`<Command = TableCommand, Measurement = TableMeasurement>` (the I/O contract of [`crate::io`]).

pub mod assembly;
pub mod balance;
pub mod body;
mod capabilities;
mod description;
pub mod params;
pub mod sensors;
pub mod specimen;
pub mod spreads;
pub mod table;

pub use assembly::{MultiTablePlant, PlantError, TABLE_STATES, TableTruth};
pub use balance::{BalanceParams, InitialBalanceCharge};
pub use body::RigidMass;
pub use description::{describe_tables, null_velocity_gain};
pub use params::PlantParams;
pub use sensors::{ChannelParams, SensorParams};
pub use specimen::SpecimenParams;
pub use spreads::SpreadParams;
pub use table::TableParams;

#[cfg(test)]
mod validation;
