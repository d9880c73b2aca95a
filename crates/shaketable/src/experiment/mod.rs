//! Scenario to closed loop to recorded run: the diagram of Fig. 9 wired from blocks.

pub mod commission;
pub mod drive_check;
pub mod iteration;
pub mod metrics;
pub mod params_file;
pub mod play;
pub mod procedure;
pub mod recording;
pub mod reference;
pub mod rig;
pub mod runner;
pub mod scenario;
pub mod scoring;
pub mod supervised;
pub mod sync_tuning;
pub mod trip_report;
pub mod valve_tuning;

/// The variant resolution lives with the scenario's resolution ([`scenario::variant`]).
pub use scenario::variant;
