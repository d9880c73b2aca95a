//! End-to-end tests of the `shaketable` binary, in one test binary.

mod analysis_cli;
mod bad_inputs;
mod dc_gain;
mod docs_numbers;
mod drive_scenarios;
mod examples_golden;
mod hil;
mod iterate;
mod link_safety;
mod offline_stop;
mod parallel_jobs;
mod procedures_linked;
mod run_interlocks;
mod run_observer_choice;
mod shutdown;
mod sweep;
mod tracking_delay;
mod tune_valves;
