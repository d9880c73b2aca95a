//! Hardware-in-the-loop run on loopback: a plant server thread serving the simulated plant and
//! the library's play loop (`shaketable::experiment::play`) paced by the fixed-rate loop, the
//! base loops under the interlock, talking the UDP link protocol. Prints the timing summary as
//! JSON (the contract keys of `TimingSummary`) plus link counters.
//!
//! ```text
//! cargo run --release -p shaketable-rt --features examples --example loopback -- [SECONDS] [RATE_HZ] [--rt PRIO] [--cpu N]
//! ```
//!
//! The test is a 0.1 mm, 5 Hz vertical sine played by the paper's base loops (no sync law) on
//! the default plant without component spreads; the timing trips are off, since timing is what
//! this run measures (a trip is still reported and ends the run with the ramp-down).

use std::time::Duration;

use shaketable::Plant;
use shaketable::control::base::BaseLoopParams;
use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::control::dof_state::DofState;
use shaketable::experiment::play::{Start, play};
use shaketable::experiment::supervised::{Supervised, SupervisedSetup};
use shaketable::plant::{MultiTablePlant, PlantParams, SpreadParams};
use shaketable::types::DofVec;
use shaketable_rt::{FixedRateLoop, LoopConfig, NetworkPlant, NetworkPlantConfig, PlantServer, ServerConfig};

/// Amplitude of the vertical sine, m.
const AMPLITUDE_M: f64 = 1e-4;
/// Frequency of the vertical sine, Hz.
const FREQUENCY_HZ: f64 = 5.0;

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
    let period = 1.0 / rate_hz;

    let params = PlantParams {
        period,
        spreads: SpreadParams::none(),
        ..PlantParams::default()
    };
    let plant = MultiTablePlant::try_new(params)?;
    let dof = plant.dof_matrices().clone();
    let mut server = PlantServer::new(
        plant,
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

    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            reply_timeout: Duration::from_secs_f64(0.8 * period),
            fail_after_consecutive_stale: None,
            ..Default::default()
        },
    )?;
    let samples = (seconds * rate_hz).round() as usize;
    let reference: Vec<DofState> = (0..samples)
        .map(|k| {
            let mut pos = DofVec::zeros();
            pos[2] = AMPLITUDE_M * (std::f64::consts::TAU * FREQUENCY_HZ * k as f64 * period).sin();
            DofState::at_rest(pos)
        })
        .collect();
    let controller = ClosedLoop::try_new(
        &ClosedLoopSetup {
            base: vec![BaseLoopParams::paper_defaults(period); 2],
            sync: None,
            tracking: TrackingSetup::default(),
            period_s: period,
        },
        reference,
    )?;
    let mut setup = SupervisedSetup::paper_defaults(net.period(), dof);
    // Timing faults are what this run measures: count them, do not stop on them.
    setup.interlock.max_consecutive_stale = 0;
    setup.interlock.max_late_frames = u64::MAX;
    setup.interlock.max_consecutive_overruns = 0;
    // Only the timing is reported: keep one sample of the recording.
    setup.record_every = usize::MAX;
    let mut run = Supervised::new(controller, setup, net.period())?;
    let mut lp = FixedRateLoop::new(LoopConfig {
        rate_hz,
        realtime_priority: priority,
        cpu,
        lock_memory: priority.is_some(),
        max_ticks: None,
        lockstep: false,
    })?;
    let played = play(&mut run, &mut net, &mut lp, Start::AtRest, &mut ());
    net.shutdown()?;
    played?;
    let (served, server_warnings) = server_thread.join().map_err(|_| "server thread panicked")??;
    let report = lp.report();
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
        "trip": run.trip(),
    });
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
