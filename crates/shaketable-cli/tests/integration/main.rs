//! End-to-end tests of the `shaketable` binary, in one test binary.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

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

/// A `plant-server` of `scenario` on a free loopback port (idle timeout 5 s), with `extra`
/// arguments and `env` variables: the child and the address it printed.
pub fn serve_plant(scenario: &Path, extra: &[&str], env: &[(&str, &str)]) -> (Child, String) {
    let mut server = Command::new(env!("CARGO_BIN_EXE_shaketable"))
        .args(["plant-server", "--bind", "127.0.0.1:0", "--idle-timeout", "5"])
        .args(extra)
        .arg(scenario)
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .trim()
        .strip_prefix("listening on ")
        .expect("address line")
        .to_string();
    (server, addr)
}
