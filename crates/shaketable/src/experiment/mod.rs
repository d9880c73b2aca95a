//! Scenario to closed loop to recorded run: the diagram of Fig. 9 wired from blocks.

pub mod closed_loop;
pub mod metrics;
pub mod recording;
pub mod runner;
pub mod scenario;
