//! The valve bench over the link: a server given a simulated bench answers the session's bench
//! tests with exactly what the same bench gives in-process (the tuning procedure over the link
//! gives the offline tuning bit for bit), through lost datagrams, without ever stepping the
//! plant; and it refuses bench tests while commands are coming, or when it has no bench.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::common::LagPlant;
use shaketable::Plant;
use shaketable::experiment::valve_tuning::{ValveTuningSettings, tune_valve_on};
use shaketable::hydraulics::{BENCH_SUBSTEP_S, SimulatedValveBench, ValveParams, ValveTuning};
use shaketable::io::valve_bench::{BenchError, BenchTest, BenchWaveform, ValveBench, ValveId};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::N_ACT;
use shaketable_rt::{NetworkPlant, NetworkPlantConfig, PlantServer, ServeSummary, ServerConfig};

/// Two tables of valves, each a little different (lags, spool rates, null biases), as
/// installed: the factory tuning.
fn bench() -> SimulatedValveBench {
    let valves = (0..2)
        .map(|t| {
            (0..N_ACT)
                .map(|i| {
                    let mut v = if i < 4 {
                        ValveParams::horizontal()
                    } else {
                        ValveParams::vertical()
                    };
                    let k = (t * N_ACT + i) as f64;
                    v.pilot_time_constant *= 1.0 + 0.02 * (k - 7.5) / 7.5;
                    v.main_spool_rate *= 1.0 - 0.015 * (k - 7.5) / 7.5;
                    v.pilot_null_bias = 0.003 * (k * 0.7).sin();
                    v.main_null_bias = 0.001 * (k * 1.3).cos();
                    v.tuning = ValveTuning::untuned();
                    v
                })
                .collect()
        })
        .collect();
    SimulatedValveBench::try_new(valves, BENCH_SUBSTEP_S).unwrap()
}

fn serve(config: ServerConfig, with_bench: bool) -> (SocketAddr, std::thread::JoinHandle<ServeSummary>) {
    let mut server = PlantServer::new(LagPlant::dual(), "127.0.0.1:0", config).unwrap();
    if with_bench {
        server = server.with_valve_bench(Box::new(bench()));
    }
    let addr = server.local_addr().unwrap();
    (addr, std::thread::spawn(move || server.serve().unwrap()))
}

fn quick_server() -> ServerConfig {
    ServerConfig {
        idle_timeout: Duration::from_secs(5),
        ..ServerConfig::default()
    }
}

fn connect(addr: SocketAddr) -> NetworkPlant {
    NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            reply_timeout: Duration::from_secs(1),
            bench_timeout: Duration::from_millis(20),
            ..NetworkPlantConfig::default()
        },
    )
    .unwrap()
}

fn sine_test(valve: ValveId) -> BenchTest {
    BenchTest {
        valve,
        tuning: ValveTuning::tuned(),
        sample_period: 1e-4,
        settle_s: 0.0,
        waveform: BenchWaveform::Sine {
            amplitude: 0.05,
            frequency_hz: 10.0,
        },
        samples: 7000,
    }
}

#[test]
fn valve_tuning_over_the_link_equals_the_tuning_on_the_same_bench_in_process() {
    let (addr, handle) = serve(quick_server(), true);
    let mut net = connect(addr);
    let settings = ValveTuningSettings {
        max_evaluations: 60,
        ..ValveTuningSettings::default()
    };
    let valve = ValveId {
        table: 1,
        actuator: 5,
    };
    let installed = net.installed_tuning(valve).unwrap();
    assert_eq!(installed, ValveTuning::untuned());
    let linked = tune_valve_on(&mut net, valve, installed, &settings).unwrap();
    let offline = tune_valve_on(&mut bench(), valve, installed, &settings).unwrap();
    assert_eq!(linked, offline);
    assert!(linked.after.bandwidth_hz > linked.before.bandwidth_hz);
    net.shutdown().unwrap();
    let summary = handle.join().unwrap();
    assert_eq!(summary.steps, 0, "a bench test never steps the plant");
    assert_eq!(summary.bench_refused, 0);
    assert!(summary.bench_tests > 60, "{summary:?}");
}

/// A relay between a client and `server` that drops every `nth` datagram in each direction;
/// returns its address and the switch that stops it.
fn lossy_relay(server: SocketAddr, nth: usize) -> (SocketAddr, Arc<AtomicBool>) {
    let front = UdpSocket::bind("127.0.0.1:0").unwrap();
    let back = UdpSocket::bind("127.0.0.1:0").unwrap();
    back.connect(server).unwrap();
    let addr = front.local_addr().unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let client: Arc<Mutex<Option<SocketAddr>>> = Arc::default();
    for to_server in [true, false] {
        let (front, back) = (front.try_clone().unwrap(), back.try_clone().unwrap());
        let (stop, client) = (stop.clone(), client.clone());
        std::thread::spawn(move || {
            let from = if to_server { &front } else { &back };
            from.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
            let mut buf = [0u8; 2048];
            let mut count = 0usize;
            while !stop.load(Ordering::Relaxed) {
                let Ok((len, src)) = from.recv_from(&mut buf) else {
                    continue;
                };
                count += 1;
                if count.is_multiple_of(nth) {
                    continue;
                }
                if to_server {
                    *client.lock().unwrap() = Some(src);
                    let _ = back.send(&buf[..len]);
                } else if let Some(c) = *client.lock().unwrap() {
                    let _ = front.send_to(&buf[..len], c);
                }
            }
        });
    }
    (addr, stop)
}

#[test]
fn a_bench_test_comes_back_whole_through_lost_datagrams_and_runs_once() {
    let (addr, handle) = serve(quick_server(), true);
    let (relay, stop) = lossy_relay(addr, 7);
    let mut net = connect(relay);
    let test = sine_test(ValveId {
        table: 0,
        actuator: 2,
    });
    let linked = net.run_test(&test).unwrap();
    let offline = bench().run_test(&test).unwrap();
    assert_eq!(linked, offline);
    assert!(net.stats().frames_sent > 42, "42 chunks and the resent requests");
    net.shutdown().unwrap();
    // The shutdown frame itself may be lost: the server then ends on its idle timeout.
    stop.store(true, Ordering::Relaxed);
    let summary = handle.join().unwrap();
    assert_eq!(
        summary.bench_tests, 1,
        "every lost reply came again from the kept record"
    );
}

#[test]
fn bench_tests_are_refused_while_commands_come_and_without_a_bench() {
    let (addr, handle) = serve(
        ServerConfig {
            bench_quiet: Duration::from_millis(200),
            ..quick_server()
        },
        true,
    );
    let mut net = connect(addr);
    let mut m = [TableMeasurement::default(); 2];
    net.step(&[TableCommand::default(); 2], &mut m).unwrap();
    let test = sine_test(ValveId {
        table: 0,
        actuator: 0,
    });
    match net.run_test(&test) {
        Err(BenchError::Refused(why)) => assert!(why.contains("under control"), "{why}"),
        other => panic!("{other:?}"),
    }
    std::thread::sleep(Duration::from_millis(250));
    assert_eq!(net.run_test(&test).unwrap(), bench().run_test(&test).unwrap());
    // A valve the plant does not have is refused before anything is sent.
    let sent = net.stats().frames_sent;
    assert!(matches!(
        net.run_test(&sine_test(ValveId {
            table: 2,
            actuator: 0
        })),
        Err(BenchError::NoValve {
            tables: 2,
            valves: 8,
            ..
        })
    ));
    assert_eq!(net.stats().frames_sent, sent);
    net.shutdown().unwrap();
    let summary = handle.join().unwrap();
    assert_eq!(
        (summary.steps, summary.bench_tests, summary.bench_refused),
        (1, 1, 1)
    );

    let (addr, handle) = serve(quick_server(), false);
    let mut net = connect(addr);
    match net.installed_tuning(ValveId {
        table: 0,
        actuator: 0,
    }) {
        Err(BenchError::Refused(why)) => assert!(why.contains("no valve bench"), "{why}"),
        other => panic!("{other:?}"),
    }
    net.shutdown().unwrap();
    assert_eq!(handle.join().unwrap().bench_refused, 1);
}
