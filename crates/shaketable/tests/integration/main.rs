//! Integration tests of the core library, in one test binary (one link instead of one per file).

mod architecture;
mod base_design_on_plant;
mod base_loop_on_plant;
mod base_paper_tables;
mod closed_loop_timing;
mod parallel_tuning;
mod plant_regression;
mod sync_on_oil_column_actuators;
mod sync_paper;
mod tracking_paper;
