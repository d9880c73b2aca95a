//! The same closed loop offline and over the loopback link gives bit-identical samples (f64
//! payload), and the link runs inside the 1 kHz fixed-rate loop.

use std::net::UdpSocket;
use std::ops::ControlFlow;
use std::time::Duration;

use crate::common::LagPlant;
use shaketable::Plant;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::ActVec;
use shaketable_rt::protocol::{self, FrameHeader, FrameKind};
use shaketable_rt::{
    FixedRateLoop, Freshness, LoopConfig, NetworkPlant, NetworkPlantConfig, PlantServer, RtError,
    ServerConfig, StopReason,
};

pub(crate) const STEPS: usize = 1_000;

/// Run the fixture controller for `STEPS` steps on any plant and record every measurement.
pub(crate) fn closed_loop<P>(plant: &mut P) -> Vec<[TableMeasurement; 2]>
where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement>,
    P::Error: std::fmt::Debug,
{
    let mut reference = [ActVec::zeros(); 2];
    let mut commands = [TableCommand::default(); 2];
    let mut measurements = [TableMeasurement::default(); 2];
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        crate::common::reference(k as f64 * crate::common::T, 5e-3, &mut reference);
        crate::common::control(&reference, &measurements, &mut commands);
        plant.step(&commands, &mut measurements).unwrap();
        out.push(measurements);
    }
    out
}

fn start_server(
    plant: LagPlant,
) -> (
    std::net::SocketAddr,
    std::thread::JoinHandle<shaketable_rt::ServeSummary>,
) {
    let config = ServerConfig {
        idle_timeout: Duration::from_secs(5),
        ..Default::default()
    };
    let mut server = PlantServer::new(plant, "127.0.0.1:0", config).unwrap();
    let addr = server.local_addr().unwrap();
    (addr, std::thread::spawn(move || server.serve().unwrap()))
}

fn generous_client(addr: std::net::SocketAddr) -> NetworkPlant {
    NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            // Identity needs every answer: wait up to 1 s for each (the VM is shared).
            reply_timeout: Duration::from_secs(1),
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn the_loop_over_the_link_matches_the_offline_loop_bit_for_bit() {
    let offline = closed_loop(&mut LagPlant::dual());

    let (addr, server) = start_server(LagPlant::dual());
    let mut net = generous_client(addr);
    assert_eq!(net.period(), crate::common::T, "period learned from the HelloAck");
    assert_eq!(net.num_tables(), 2);
    let remote = closed_loop(&mut net);
    net.shutdown().unwrap();
    let summary = server.join().unwrap();

    assert_eq!(net.stats().stale_steps, 0);
    assert_eq!(summary.steps, STEPS as u64);
    assert_eq!(summary.stop_reason, StopReason::Shutdown);
    for (k, (a, b)) in offline.iter().zip(&remote).enumerate() {
        for j in 0..2 {
            let (mut ca, mut cb) = ([0.0; 36], [0.0; 36]);
            a[j].to_channels(&mut ca);
            b[j].to_channels(&mut cb);
            for (i, (x, y)) in ca.iter().zip(&cb).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "step {k} table {j} channel {i}");
            }
        }
    }
    // The run did move the tables (not a trivially equal all-zero record).
    assert!(offline.iter().any(|m| m[0].lvdt[0].abs() > 4e-3));
}

#[test]
fn the_link_runs_inside_the_1_khz_fixed_rate_loop() {
    let (addr, server) = start_server(LagPlant::dual());
    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            fail_after_consecutive_stale: None,
            ..Default::default()
        },
    )
    .unwrap();
    let mut lp = FixedRateLoop::new(LoopConfig {
        max_ticks: Some(300),
        ..Default::default()
    })
    .unwrap();
    let mut reference = [ActVec::zeros(); 2];
    let mut commands = [TableCommand::default(); 2];
    let mut measurements = [TableMeasurement::default(); 2];
    let mut fresh = 0u64;
    let report = lp.run(|tick| {
        crate::common::reference(tick.time_s(), 5e-3, &mut reference);
        crate::common::control(&reference, &measurements, &mut commands);
        net.step(&commands, &mut measurements).unwrap();
        fresh += u64::from(net.freshness() == Freshness::Fresh);
        ControlFlow::Continue(())
    });
    net.shutdown().unwrap();
    let summary = server.join().unwrap();
    let stats = net.stats();
    let timing = report.timing.with_link(&stats);
    // Counts are exact; timing is reported, never asserted (shared 2-core VM).
    assert_eq!(timing.ticks, 300);
    assert_eq!(stats.frames_sent, 302, "Hello, one command per tick, Shutdown");
    assert_eq!(fresh + stats.stale_steps, 300);
    assert_eq!(stats.fresh_steps, fresh);
    assert_eq!(summary.steps, 300);
    assert_eq!(timing.frames_lost, stats.stale_steps - stats.frames_late);
    eprintln!(
        "1 kHz loopback, 300 ticks: {timing:?}, rtt mean {:.1} us",
        stats.rtt_mean_us()
    );
}

#[test]
fn garbage_datagrams_are_counted_and_never_stop_the_server() {
    let (addr, server) = start_server(LagPlant::dual());
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut bytes = Vec::new();
    protocol::encode(
        &FrameHeader {
            kind: FrameKind::Command,
            num_tables: 1, // wrong table count for a dual-table server
            session: 0,
            sequence: 1,
            timestamp_ns: 0,
            status: 0,
        },
        &[0.0; 12],
        &mut bytes,
    )
    .unwrap();
    let garbage: [&[u8]; 5] = [b"", b"STBL", &[0xFF; 700], &bytes, &bytes[..bytes.len() - 3]];
    for g in garbage {
        raw.send_to(g, addr).unwrap();
    }
    // A proper session afterwards works.
    let mut net = generous_client(addr);
    let mut m = [TableMeasurement::default(); 2];
    net.step(&[TableCommand::default(); 2], &mut m).unwrap();
    assert_eq!(net.freshness(), Freshness::Fresh);
    net.shutdown().unwrap();
    let summary = server.join().unwrap();
    assert_eq!(summary.link.frames_malformed, 5);
    assert_eq!(summary.steps, 1);
}

#[test]
fn a_table_count_mismatch_is_refused_at_the_handshake() {
    let mut server = PlantServer::new(
        LagPlant::new(&[0.01]),
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_millis(300),
            ..Default::default()
        },
    )
    .unwrap();
    let addr = server.local_addr().unwrap();
    let server = std::thread::spawn(move || server.serve().unwrap());
    let err = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            ..Default::default()
        },
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            RtError::TableCount {
                got: 1,
                expected: 2,
                ..
            }
        ),
        "{err}"
    );
    // A Shutdown from another socket (outside the session) does not stop the server: it stops
    // on its idle timeout, having counted the frame as foreign.
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut bytes = Vec::new();
    let shutdown = FrameHeader {
        kind: FrameKind::Shutdown,
        num_tables: 1,
        session: 0,
        sequence: 0,
        timestamp_ns: 0,
        status: 0,
    };
    protocol::encode(&shutdown, &[], &mut bytes).unwrap();
    raw.send_to(&bytes, addr).unwrap();
    let summary = server.join().unwrap();
    assert_eq!(summary.stop_reason, StopReason::IdleTimeout);
    assert_eq!(summary.link.frames_foreign, 1);
    assert_eq!(summary.link.frames_rejected, 1);
}

#[test]
fn no_server_means_a_handshake_timeout_and_an_idle_server_stops() {
    // A port nobody listens on: bind one, note it, drop it.
    let port = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap();
    let err = NetworkPlant::connect(
        port,
        NetworkPlantConfig {
            handshake_timeout: Duration::from_millis(250),
            ..Default::default()
        },
    )
    .err()
    .unwrap();
    assert!(matches!(err, RtError::HandshakeTimeout { .. }), "{err}");

    let mut server = PlantServer::new(
        LagPlant::dual(),
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_millis(50),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(server.serve().unwrap().stop_reason, StopReason::IdleTimeout);
}

/// Run `steps` steps of zero commands over a link whose client applies `faults` to its commands.
fn run_with_command_faults(
    faults: shaketable_rt::FaultPlan,
    steps: usize,
) -> (NetworkPlant, shaketable_rt::ServeSummary) {
    let (addr, server) = start_server(LagPlant::dual());
    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            reply_timeout: Duration::from_millis(100),
            fail_after_consecutive_stale: None,
            faults,
            ..Default::default()
        },
    )
    .unwrap();
    let commands = [TableCommand::default(); 2];
    let mut m = [TableMeasurement::default(); 2];
    for _ in 0..steps {
        net.step(&commands, &mut m).unwrap();
    }
    net.shutdown().unwrap();
    let summary = server.join().unwrap();
    (net, summary)
}

#[test]
#[allow(clippy::single_range_in_vec_init)] // one range of sequence numbers is what is meant
fn duplicated_commands_are_answered_again_without_stepping_the_plant() {
    let faults = shaketable_rt::FaultPlan {
        duplicate: vec![10..20],
        ..Default::default()
    };
    let (net, summary) = run_with_command_faults(faults, 50);
    assert_eq!(summary.steps, 50, "each command stepped the plant once");
    assert_eq!(summary.link.frames_duplicated, 10);
    // The replays reach the client, which counts and ignores them.
    assert_eq!(net.stats().frames_duplicated, 10, "{:?}", net.stats());
    assert_eq!(net.stats().stale_steps, 0);
}

#[test]
#[allow(clippy::single_range_in_vec_init)] // one range of sequence numbers is what is meant
fn lost_commands_show_as_a_gap_at_the_server_and_stale_steps_at_the_client() {
    let faults = shaketable_rt::FaultPlan {
        drop: vec![30..33],
        ..Default::default()
    };
    let (net, summary) = run_with_command_faults(faults, 50);
    assert_eq!(summary.steps, 47);
    assert_eq!(summary.link.frames_lost, 3);
    let stats = net.stats();
    assert_eq!(stats.stale_steps, 3);
    assert_eq!(stats.frames_lost, 3);
    assert_eq!(stats.max_consecutive_stale, 3);
}

/// A plant that fails from a given step on (as a simulated plant does when its state is NaN).
struct FailingPlant {
    steps: u64,
    fail_from: u64,
}

#[derive(Debug, thiserror::Error)]
#[error("state is not finite")]
struct Diverged;

/// No ground truth: the server sends no truth frames.
impl shaketable::io::GroundTruth for FailingPlant {}
impl shaketable::io::LinkHealth for FailingPlant {}

impl Plant for FailingPlant {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = Diverged;
    fn num_tables(&self) -> usize {
        1
    }
    fn period(&self) -> f64 {
        1e-3
    }
    fn step(&mut self, _: &[TableCommand], out: &mut [TableMeasurement]) -> Result<(), Diverged> {
        self.steps += 1;
        if self.steps > self.fail_from {
            return Err(Diverged);
        }
        out[0].lvdt[0] = self.steps as f64;
        Ok(())
    }
}

#[test]
fn a_remote_plant_error_reaches_the_client_with_the_last_good_measurement() {
    let mut server = PlantServer::new(
        FailingPlant {
            steps: 0,
            fail_from: 3,
        },
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_secs(5),
            ..Default::default()
        },
    )
    .unwrap();
    let addr = server.local_addr().unwrap();
    let handle = std::thread::spawn(move || server.serve().unwrap());
    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 1,
            reply_timeout: Duration::from_secs(1),
            ..Default::default()
        },
    )
    .unwrap();
    let mut m = [TableMeasurement::default()];
    for _ in 0..3 {
        net.step(&[TableCommand::default()], &mut m).unwrap();
    }
    let err = net.step(&[TableCommand::default()], &mut m).unwrap_err();
    assert!(matches!(err, RtError::RemotePlant { sequence: 4 }), "{err}");
    assert_eq!(m[0].lvdt[0], 3.0, "last good measurement");
    net.shutdown().unwrap();
    let summary = handle.join().unwrap();
    assert_eq!((summary.steps, summary.plant_errors), (4, 1));
}
