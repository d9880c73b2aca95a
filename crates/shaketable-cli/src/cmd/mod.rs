//! One file per subcommand.

pub mod commission;
pub mod control;
pub mod demo;
pub mod describe;
pub mod design;
pub mod drive;
pub mod frf;
pub mod identify;
pub mod inverse;
pub mod iterate;
pub mod plant_server;
pub mod run;
pub mod spectrum;
pub mod sweep;
pub mod tune_sync;
pub mod tune_valves;
