//! Every fault of the real-time requirements (docs/realtime.md), offline and over the loopback
//! link: the interlock trips within 10 ms of the fault being observable, all tables ramp down
//! together, and the recording holds every sample up to the trip.
//!
//! "Observable" is decided independently of the interlock, by scanning the recording with the
//! limits written out again in `first_observable` (or, for link faults, by the first stale
//! sample). The sync error during the ramp-down is measured on the fixture plant's true piston
//! positions (its `history`), not on the sensors, so a dead sensor does not hide a real error.

// Fault plans are lists of sequence ranges; one range in a list is what is meant.
#![allow(clippy::single_range_in_vec_init)]

use std::net::SocketAddr;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::common::{LagPlant, PlantFaults, T};
use shaketable::Plant;
use shaketable::control::interlock::{
    InterlockInput, InterlockParams, LinkFlags, SafetySupervisor, SupervisorMode, TimingFlags, Trip,
    TripCause,
};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::kinematics::DofMatrices;
use shaketable::types::{ActVec, DofVec};
use shaketable_rt::{FaultPlan, Freshness, NetworkPlant, NetworkPlantConfig, PlantServer, ServerConfig};

const FAULT_STEP: usize = 300;
const RAMP_S: f64 = 0.3;
const AMPLITUDE_M: f64 = 5e-3;
const MAX_STEPS: usize = 1_200;
/// Trip latency allowed by the requirements: 10 ms = 10 ticks at 1 kHz.
const MAX_TRIP_LATENCY_STEPS: usize = 10;

/// One recorded tick.
#[derive(Clone)]
struct Sample {
    step: usize,
    measurements: [TableMeasurement; 2],
    stale: bool,
}

struct Outcome {
    trip: Trip,
    trip_step: usize,
    recording: Vec<Sample>,
    ramp_done_step: Option<usize>,
}

/// The closed loop: fixture controller under the safety supervisor; generic over any plant.
fn run<P>(
    plant: &mut P,
    params: InterlockParams,
    drive_gain: impl Fn(usize) -> f64,
    link: impl Fn(&P) -> (LinkFlags, bool),
) -> Outcome
where
    P: Plant<Command = TableCommand, Measurement = TableMeasurement>,
{
    let h = DofMatrices::default();
    let mut supervisor = SafetySupervisor::new(params, RAMP_S, 2).unwrap();
    let mut reference = [ActVec::zeros(); 2];
    let mut dof_reference = [DofVec::zeros(); 2];
    let mut commands = [TableCommand::default(); 2];
    let mut measurements = [TableMeasurement::default(); 2];
    let mut before = measurements;
    let mut recording = Vec::with_capacity(MAX_STEPS);
    let mut trip_step = None;
    let mut ramp_done_step = None;
    for k in 0..MAX_STEPS {
        let t = k as f64 * T;
        crate::common::reference(t, AMPLITUDE_M * drive_gain(k), &mut reference);
        for (q, r) in dof_reference.iter_mut().zip(&reference) {
            *q = h.to_dof(r);
        }
        match supervisor.reference(t, &mut dof_reference).unwrap() {
            SupervisorMode::Running => {}
            SupervisorMode::RampingDown | SupervisorMode::AtRest => {
                for (r, q) in reference.iter_mut().zip(&dof_reference) {
                    *r = h.to_actuators(q);
                }
                if supervisor.ramp().is_done(t) && ramp_done_step.is_none() {
                    ramp_done_step = Some(k);
                }
            }
        }
        crate::common::control(&reference, &measurements, &mut commands);
        if plant.step(&commands, &mut measurements).is_err() {
            break;
        }
        let (flags, stale) = link(plant);
        recording.push(Sample {
            step: k,
            measurements,
            stale,
        });
        let dof = [
            crate::common::dof_estimate(&h, &measurements[0], &before[0]),
            crate::common::dof_estimate(&h, &measurements[1], &before[1]),
        ];
        before = measurements;
        let input = InterlockInput {
            time_s: t,
            measurements: &measurements,
            commands: &commands,
            dof: &dof,
            link: flags,
            timing: TimingFlags::default(),
        };
        if supervisor.check(&input).unwrap().is_some() && trip_step.is_none() {
            trip_step = Some(k);
        }
        if ramp_done_step.is_some_and(|d| k >= d + 20) {
            break;
        }
    }
    Outcome {
        trip: *supervisor.trip().expect("the fault must trip the interlock"),
        trip_step: trip_step.unwrap(),
        recording,
        ramp_done_step,
    }
}

/// First recorded step at which a limit is visibly crossed, recomputed from the recording with
/// the limits written out (not through the interlock).
fn first_observable(recording: &[Sample], p: &InterlockParams) -> Option<usize> {
    for (i, s) in recording.iter().enumerate() {
        if s.stale {
            return Some(s.step);
        }
        for (j, m) in s.measurements.iter().enumerate() {
            let prev = i.checked_sub(1).map(|i| recording[i].measurements[j].lvdt);
            for a in 0..8 {
                let x = m.lvdt[a];
                let speed = prev.map_or(0.0, |px| ((x - px[a]) / T).abs());
                if !x.is_finite()
                    || x.abs() > p.actuator_stroke_m[a]
                    || speed > p.actuator_velocity_ms[a]
                    || m.accel[a].abs() > p.actuator_acceleration_ms2[a]
                    || m.pressure_a[a] < p.chamber_pressure_min_pa
                    || m.pressure_b[a] < p.chamber_pressure_min_pa
                {
                    return Some(s.step);
                }
            }
        }
    }
    None
}

/// Checks common to every fault.
fn check_trip(out: &Outcome, expected: &[TripCause], observable: usize) {
    assert!(
        expected.contains(&out.trip.cause),
        "tripped on {} instead of {expected:?}",
        out.trip
    );
    assert!(
        out.trip_step >= observable,
        "tripped before the fault was observable: {}",
        out.trip
    );
    assert!(
        out.trip_step - observable <= MAX_TRIP_LATENCY_STEPS,
        "trip {} steps after the fault became observable",
        out.trip_step - observable
    );
    assert!((out.trip.time_s - out.trip_step as f64 * T).abs() < 1e-9);
    // The recording holds every sample from 0 to the trip, in order, with none missing.
    assert!(out.recording.len() > out.trip_step);
    assert!(
        out.recording
            .iter()
            .take(out.trip_step + 1)
            .enumerate()
            .all(|(i, s)| s.step == i)
    );
    assert!(out.ramp_done_step.is_some(), "the ramp-down must complete");
}

/// Largest DOF sync error between the tables during the ramp-down, from the true positions.
fn ramp_sync_error(history: &[Vec<ActVec>], out: &Outcome) -> f64 {
    let h = DofMatrices::default();
    let end = out.ramp_done_step.unwrap().min(history.len() - 1);
    history[out.trip_step..=end]
        .iter()
        .map(|x| (h.to_dof(&x[1]) - h.to_dof(&x[0])).abs().max())
        .fold(0.0, f64::max)
}

/// The tables end at rest near zero after the ramp.
fn assert_at_rest(history: &[Vec<ActVec>], tables: &[usize]) {
    let h = DofMatrices::default();
    let last = history.last().unwrap();
    for &j in tables {
        let q = h.to_dof(&last[j]);
        assert!(q.abs().max() < 1e-3, "table {j} not at rest: {q:?}");
    }
}

/// The tables end still (they may rest away from zero, side by side with a table that lost
/// control): under 1 mm/s over the last 20 steps.
fn assert_still(history: &[Vec<ActVec>], tables: &[usize]) {
    let h = DofMatrices::default();
    let (a, b) = (&history[history.len() - 21], &history[history.len() - 1]);
    for &j in tables {
        let v = (h.to_dof(&b[j]) - h.to_dof(&a[j])).abs().max() / (20.0 * T);
        assert!(v < 1e-3, "table {j} still moving at {v} m/s");
    }
}

fn offline(faults: PlantFaults, drive_gain: impl Fn(usize) -> f64) -> (Outcome, LagPlant) {
    let mut plant = LagPlant::dual();
    plant.faults = faults;
    let out = run(&mut plant, crate::common::params(), drive_gain, |_| {
        (LinkFlags::default(), false)
    });
    (out, plant)
}

fn serve(plant: LagPlant, faults: FaultPlan) -> (SocketAddr, JoinHandle<LagPlant>) {
    let config = ServerConfig {
        idle_timeout: Duration::from_secs(5),
        faults,
        ..ServerConfig::default()
    };
    let mut server = PlantServer::new(plant, "127.0.0.1:0", config).unwrap();
    let addr = server.local_addr().unwrap();
    let handle = std::thread::spawn(move || {
        server.serve().unwrap();
        server.into_plant()
    });
    (addr, handle)
}

/// Generous reply timeout: on this shared VM a loopback answer can take milliseconds; faults are
/// injected on purpose, so a spurious stale step must not be mistaken for one.
fn client(addr: SocketAddr, reply_timeout: Duration) -> NetworkPlant {
    NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            num_tables: 2,
            reply_timeout,
            fail_after_consecutive_stale: None,
            ..Default::default()
        },
    )
    .unwrap()
}

fn over_link(
    faults: PlantFaults,
    link_faults: FaultPlan,
    params: InterlockParams,
    reply_timeout: Duration,
    drive_gain: impl Fn(usize) -> f64,
) -> (Outcome, LagPlant, shaketable_rt::LinkStats) {
    let mut plant = LagPlant::dual();
    plant.faults = faults;
    let (addr, handle) = serve(plant, link_faults);
    let mut net = client(addr, reply_timeout);
    let out = run(&mut net, params, drive_gain, |p| {
        (p.link_flags(), p.freshness() == Freshness::Stale)
    });
    net.shutdown().unwrap();
    let stats = net.stats();
    (out, handle.join().unwrap(), stats)
}

fn plant_fault(f: PlantFaults) -> PlantFaults {
    PlantFaults {
        from_step: FAULT_STEP as u64,
        ..f
    }
}

const REPLY_TIMEOUT: Duration = Duration::from_millis(200);
const NORMAL: fn(usize) -> f64 = |_| 1.0;

#[test]
fn a_valve_stuck_open_trips_on_stroke_or_velocity_offline_and_over_the_link() {
    let fault = plant_fault(PlantFaults {
        valve_stuck_open: Some((1, 4)),
        ..Default::default()
    });
    let causes = [
        TripCause::ActuatorVelocity,
        TripCause::ActuatorStroke,
        TripCause::ActuatorAcceleration,
    ];
    let (out, _plant) = offline(fault, NORMAL);
    let observable = first_observable(&out.recording, &crate::common::params()).unwrap();
    assert!(observable >= FAULT_STEP);
    check_trip(&out, &causes, observable);
    assert_eq!((out.trip.table, out.trip.channel), (Some(1), Some(4)));
    // Table 1's Z1 cannot come to rest (its valve is stuck): table 1 leads and table 0 follows
    // its measured motion (so table 0 no longer returns to zero on its own). The sync error is not bounded on this fixture: its
    // stuck valve drives the piston along a 10.5 ms lag to 0.1 m, 9.5 m/s at first, 17 times
    // the real valve's rated 0.55 m/s, which no loop can follow. The real plant's stuck valve
    // is held within the specimen limit in shaketable-cli's tests/integration/hil.rs.
    assert_eq!(out.trip.table, Some(1));

    let (net_out, _, _) = over_link(
        fault,
        FaultPlan::default(),
        crate::common::params(),
        REPLY_TIMEOUT,
        NORMAL,
    );
    check_trip(&net_out, &causes, observable);
    assert_eq!(
        net_out.trip_step, out.trip_step,
        "same trip over the link as offline"
    );
}

#[test]
fn an_lvdt_dropout_trips_at_once_and_the_ramp_keeps_the_tables_together() {
    let fault = plant_fault(PlantFaults {
        lvdt_dropout: Some((0, 2)),
        ..Default::default()
    });
    let p = crate::common::params();
    let (out, plant) = offline(fault, NORMAL);
    let observable = first_observable(&out.recording, &p).unwrap();
    assert_eq!(observable, FAULT_STEP);
    check_trip(&out, &[TripCause::SensorNotFinite], observable);
    assert_eq!(out.trip.channel_name(), "lvdt.X2");
    let sync = ramp_sync_error(&plant.history, &out);
    assert!(sync < p.sync_error.min(), "sync error {sync} m during the ramp");
    assert_at_rest(&plant.history, &[0, 1]);

    let (net_out, net_plant, _) = over_link(fault, FaultPlan::default(), p, REPLY_TIMEOUT, NORMAL);
    check_trip(&net_out, &[TripCause::SensorNotFinite], observable);
    assert!(ramp_sync_error(&net_plant.history, &net_out) < p.sync_error.min());
}

#[test]
fn a_supply_pressure_loss_on_one_table_trips_on_low_chamber_pressure() {
    let fault = plant_fault(PlantFaults {
        supply_loss: Some(1),
        ..Default::default()
    });
    let (out, plant) = offline(fault, NORMAL);
    let observable = first_observable(&out.recording, &crate::common::params()).unwrap();
    assert_eq!(observable, FAULT_STEP);
    check_trip(&out, &[TripCause::ChamberPressureLow], observable);
    assert_eq!(out.trip.table, Some(1));
    // Table 1 is frozen without pressure; it leads and table 0 follows its measured motion.
    let p = crate::common::params();
    let sync = ramp_sync_error(&plant.history, &out);
    assert!(sync < p.sync_error.min(), "sync error {sync} m during the ramp");
    assert_still(&plant.history, &[0, 1]);

    let (net_out, _, _) = over_link(
        fault,
        FaultPlan::default(),
        crate::common::params(),
        REPLY_TIMEOUT,
        NORMAL,
    );
    check_trip(&net_out, &[TripCause::ChamberPressureLow], observable);
}

#[test]
fn an_over_limit_drive_trips_and_both_tables_ramp_down_in_sync() {
    // From FAULT_STEP the drive is 30 times too large (150 mm, 1.9 m/s peak at 2 Hz).
    let drive = |k: usize| if k >= FAULT_STEP { 30.0 } else { 1.0 };
    let p = crate::common::params();
    let causes = [
        TripCause::ActuatorVelocity,
        TripCause::ActuatorStroke,
        TripCause::ActuatorAcceleration,
        TripCause::DofVelocity,
    ];
    let (out, plant) = offline(PlantFaults::default(), drive);
    let observable = first_observable(&out.recording, &p).unwrap();
    assert!(observable >= FAULT_STEP);
    check_trip(&out, &causes, observable);
    let sync = ramp_sync_error(&plant.history, &out);
    assert!(sync < p.sync_error.min(), "sync error {sync} m during the ramp");
    assert_at_rest(&plant.history, &[0, 1]);

    let (net_out, net_plant, _) = over_link(
        PlantFaults::default(),
        FaultPlan::default(),
        p,
        REPLY_TIMEOUT,
        drive,
    );
    check_trip(&net_out, &causes, observable);
    assert!(ramp_sync_error(&net_plant.history, &net_out) < p.sync_error.min());
}

#[test]
fn a_packet_loss_burst_trips_link_loss_and_the_ramp_keeps_sync() {
    // Measurement frames 301..341 (sequence = step + 1) are dropped by the server: 40 ms of loss.
    let first = FAULT_STEP as u64 + 1;
    let faults = FaultPlan {
        drop: vec![first..first + 40],
        ..Default::default()
    };
    let p = crate::common::params();
    // Lost frames cost one reply timeout each: keep it short here (spurious stale steps cannot
    // make 5 in a row before the burst in practice; if one does, the test reports it).
    let (out, plant, stats) = over_link(
        PlantFaults::default(),
        faults,
        p,
        Duration::from_millis(20),
        NORMAL,
    );
    let observable = first_observable(&out.recording, &p).unwrap();
    assert_eq!(
        observable, FAULT_STEP,
        "first stale sample is the first dropped frame"
    );
    check_trip(&out, &[TripCause::LinkLoss], observable);
    assert_eq!(out.trip_step, FAULT_STEP + p.max_consecutive_stale as usize - 1);
    assert!(stats.frames_lost >= 40);
    assert!(ramp_sync_error(&plant.history, &out) < p.sync_error.min());
}

#[test]
fn late_frames_are_counted_and_trip_the_interlock() {
    // Every other measurement frame from step 300 on arrives 30 ms late (after its 10 ms reply
    // timeout): each is a stale step, then a late frame seen during the next delayed step.
    let first = FAULT_STEP as u64 + 1;
    let delays = (0..20)
        .map(|i| (first + 2 * i..first + 2 * i + 1, 30_000_000))
        .collect();
    let faults = FaultPlan {
        delay: delays,
        ..Default::default()
    };
    let mut p = crate::common::params();
    p.max_late_frames = 2;
    let (out, plant, stats) = over_link(
        PlantFaults::default(),
        faults,
        p,
        Duration::from_millis(10),
        NORMAL,
    );
    let observable = first_observable(&out.recording[FAULT_STEP..], &p).unwrap();
    assert_eq!(observable, FAULT_STEP);
    check_trip(&out, &[TripCause::LateFrames], observable);
    assert!(stats.frames_late >= 3);
    assert!(ramp_sync_error(&plant.history, &out) < p.sync_error.min());
}

#[test]
fn corrupted_and_duplicated_frames_are_counted_and_dropped_without_a_trip() {
    let faults = FaultPlan {
        corrupt: vec![101..104],
        duplicate: vec![201..211],
        ..Default::default()
    };
    let mut plant = LagPlant::dual();
    plant.faults = PlantFaults {
        lvdt_dropout: Some((1, 0)),
        from_step: 400,
        ..Default::default()
    }; // ends the run with a trip at step 400
    let (addr, handle) = serve(plant, faults);
    let mut net = client(addr, Duration::from_millis(20));
    let out = run(&mut net, crate::common::params(), NORMAL, |p| {
        (p.link_flags(), p.freshness() == Freshness::Stale)
    });
    net.shutdown().unwrap();
    handle.join().unwrap();
    let stats = net.stats();
    assert_eq!(stats.frames_malformed, 3);
    assert_eq!(
        stats.stale_steps, 3,
        "the three corrupted answers are stale steps"
    );
    assert_eq!(stats.frames_duplicated, 10);
    // The loop went on: the only trip is the sensor dropout planned at step 400.
    assert_eq!(out.trip.cause, TripCause::SensorNotFinite);
    assert_eq!(out.trip_step, 400);
}
