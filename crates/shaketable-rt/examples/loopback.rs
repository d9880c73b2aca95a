//! Hardware-in-the-loop run on loopback: a plant server thread and the 1 kHz controller loop,
//! talking the UDP link protocol, with the interlock checked every tick. Prints the timing
//! summary as JSON (the contract keys of `TimingSummary`) plus link counters.
//!
//! ```text
//! cargo run --release -p shaketable-rt --features examples --example loopback -- [SECONDS] [RATE_HZ] [--rt PRIO] [--cpu N]
//! ```
//!
//! The plant is the lag fixture of the tests (`tests/common/mod.rs`): this measures the loop and
//! the link, not the physics.

#[path = "../tests/common/mod.rs"]
mod common;

use std::ops::ControlFlow;
use std::time::Duration;

use shaketable::Plant;
use shaketable::control::interlock::{Interlock, InterlockInput, TimingFlags};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::kinematics::DofMatrices;
use shaketable::types::ActVec;
use shaketable_rt::{FixedRateLoop, LoopConfig, NetworkPlant, NetworkPlantConfig, PlantServer, ServerConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut positional = Vec::new();
    let mut priority = None;
    let mut cpu = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rt" => priority = Some(args.next().ok_or("--rt needs a priority")?.parse()?),
            "--cpu" => cpu = Some(args.next().ok_or("--cpu needs a CPU number")?.parse()?),
            _ => positional.push(a),
        }
    }
    let seconds: f64 = positional.first().map_or(Ok(60.0), |s| s.parse())?;
    let rate_hz: f64 = positional.get(1).map_or(Ok(1_000.0), |s| s.parse())?;

    let mut server = PlantServer::new(
        common::LagPlant::dual(),
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_secs(5),
            ..Default::default()
        },
    )?;
    let addr = server.local_addr()?;
    // The server thread gets the same real-time treatment, on the other CPU when pinned.
    let server_cpu = cpu.map(|c: usize| c ^ 1);
    let server_thread = std::thread::spawn(move || {
        let warnings = shaketable_rt::apply_realtime_settings(priority, server_cpu, false);
        server.serve().map(|summary| (summary, warnings))
    });

    let period = 1.0 / rate_hz;
    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            reply_timeout: Duration::from_secs_f64(0.8 * period),
            fail_after_consecutive_stale: None,
            ..Default::default()
        },
    )?;
    let mut lp = FixedRateLoop::new(LoopConfig {
        rate_hz,
        realtime_priority: priority,
        cpu,
        lock_memory: priority.is_some(),
        max_ticks: Some((seconds * rate_hz).round() as u64),
        lockstep: false,
    })?;
    let h = DofMatrices::default();
    let mut params = common::params();
    params.period_s = net.period();
    // Timing faults are what this run measures: count them, do not stop on them.
    params.max_consecutive_stale = 0;
    params.max_late_frames = u64::MAX;
    params.max_consecutive_overruns = 0;
    let mut interlock = Interlock::new(params, 2)?;
    let mut reference = [ActVec::zeros(); 2];
    let mut commands = [TableCommand::default(); 2];
    let mut measurements = [TableMeasurement::default(); 2];
    let mut before = measurements;
    let report = lp.run(|tick| {
        common::reference(tick.time_s(), 5e-3, &mut reference);
        common::control(&reference, &measurements, &mut commands);
        if net.step(&commands, &mut measurements).is_err() {
            return ControlFlow::Break(());
        }
        let dof = [
            common::dof_estimate(&h, &measurements[0], &before[0]),
            common::dof_estimate(&h, &measurements[1], &before[1]),
        ];
        before = measurements;
        let input = InterlockInput {
            time_s: tick.time_s(),
            measurements: &measurements,
            commands: &commands,
            dof: &dof,
            link: net.link_flags(),
            timing: TimingFlags {
                consecutive_overruns: tick.consecutive_overruns,
            },
        };
        // The first trip is latched and reported; the run goes on (it measures timing).
        let _ = interlock.check(&input);
        ControlFlow::Continue(())
    });
    net.shutdown()?;
    let (served, server_warnings) = server_thread.join().map_err(|_| "server thread panicked")??;
    let link = net.stats();
    let summary = serde_json::json!({
        "seconds": seconds,
        "rate_hz": rate_hz,
        "timing": report.timing.with_link(&link),
        "warnings": report.warnings,
        "server_warnings": server_warnings,
        "link": link,
        "rtt_mean_us": link.rtt_mean_us(),
        "server": served,
        "trip": interlock.trip(),
    });
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
