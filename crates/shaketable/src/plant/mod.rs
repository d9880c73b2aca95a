//! The simulated plant: actuators, 6-DOF tables, gravity balance, specimen, sensors, assembly.

pub mod signals_io;

pub use signals_io::{TableCommand, TableMeasurement};
