//! Scenario to closed loop to recorded run: the diagram of Fig. 9 wired from blocks.

pub mod metrics;
pub mod scenario;
