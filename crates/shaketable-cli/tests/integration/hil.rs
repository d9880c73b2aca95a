//! Hardware in the loop on 127.0.0.1: the real plant behind the UDP link, the real controller
//! (base loops, ASMC sync) under the interlock.
//!
//! 1. `shaketable control` against `shaketable plant-server` gives the metrics of the offline
//!    `shaketable run` of the same scenario and seed (independent source: the offline run; the
//!    requirement is 1 %, bit-identical is expected because the server steps once per
//!    command frame).
//! 2. Each fault of the real-time requirements (docs/realtime.md) over the link (plant faults
//!    via `FaultyPlant` behind `PlantServer`, link faults via the server's `FaultPlan`): the
//!    interlock trips within 10 ms of the fault being observable, the recording holds every
//!    sample up to the trip, and (where the tables
//!    stay controllable) the true sync error during the ramp-down stays below the 2 mm / 2 mrad
//!    specimen limit. (Late frames are tested over the link with the fixture plant in
//!    `crates/shaketable-rt/tests/faults.rs`: their observability is a count, not a sample.)
//!    "Observable" is recomputed here from the logged raw measurements with the
//!    limits written out, not through the interlock.

// Fault plans are lists of sequence ranges; one range in a list is what is meant.
#![allow(clippy::single_range_in_vec_init)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;
use shaketable::Plant;
use shaketable::control::closed_loop::ClosedLoop;
use shaketable::control::interlock::{InterlockParams, LinkFlags, TimingFlags, TripCause};
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::reference::{assemble, signal_trajectory};
use shaketable::experiment::scenario::ScenarioSpec;
use shaketable::experiment::supervised::{Supervised, SupervisedSetup, TickStatus, TripReport};
use shaketable::experiment::variant::setup_for;
use shaketable::io::{GroundTruth, LinkHealth, TableCommand, TableMeasurement, TrueState};
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::N_DOF;
use shaketable_rt::{
    FaultPlan, FaultyPlant, Freshness, NetworkPlant, NetworkPlantConfig, PlantFault, PlantServer, RtError,
    ServerConfig,
};

const BIN: &str = env!("CARGO_BIN_EXE_shaketable");
/// Requirement: trip within 10 ms = 10 ticks at 1 kHz of the fault being observable.
const MAX_LATENCY: usize = 10;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaketable-hil-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json_of(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// Every number under `v`, with its path.
fn leaves(v: &Value, path: String, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Number(n) => out.push((path, n.as_f64().unwrap())),
        Value::Object(m) => m.iter().for_each(|(k, x)| leaves(x, format!("{path}.{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| leaves(x, format!("{path}[{i}]"), out)),
        _ => {}
    }
}

/// `control` over the loopback link with `pacing` flags against the offline `run` of the same
/// scenario; returns the largest relative difference of the 42+ metrics and the timing block.
fn control_against_offline(pacing: &[&str], name: &str) -> (f64, Value) {
    control_against_offline_on(&data("hil-sine.toml"), 2000, pacing, name)
}

/// `control` of `scenario`'s ASMC variant over a plant server (with `pacing`) against `run` of
/// the same scenario offline; `samples` is the run's length. Returns the largest relative
/// difference of the variant's metrics and control's timing.
fn control_against_offline_on(scenario: &Path, samples: usize, pacing: &[&str], name: &str) -> (f64, Value) {
    let scenario = scenario.to_path_buf();
    let offline = json_of(
        &Command::new(BIN)
            .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
            .arg(tmp(&format!("offline-{name}")))
            .arg(&scenario)
            .output()
            .unwrap(),
    );
    let mut server = Command::new(BIN)
        .args(["plant-server", "--bind", "127.0.0.1:0", "--idle-timeout", "20"])
        .arg(&scenario)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    // Kept open until the server exits (it prints a summary at the end).
    let mut server_out = BufReader::new(server.stdout.take().unwrap());
    server_out.read_line(&mut line).unwrap();
    let addr = line
        .trim()
        .strip_prefix("listening on ")
        .expect("address line")
        .to_string();
    let out_dir = tmp(name);
    let hil = Command::new(BIN)
        .args(["control", "--plant", &addr, "--format", "json"])
        .args(pacing)
        .arg("--out")
        .arg(&out_dir)
        .arg(&scenario)
        .output()
        .unwrap();
    let mut summary = String::new();
    server_out.read_line(&mut summary).unwrap();
    let status = server.wait().unwrap();
    let steps = samples + BEFORE_FIRST_SAMPLE;
    assert!(summary.contains(&format!("{steps} steps")), "{summary}");
    let hil = json_of(&hil);
    assert!(status.success(), "plant server exit {status:?}");
    assert_eq!(hil["trip"], Value::Null, "{}", hil["trip"]);
    assert_eq!(hil["pose_source"], "truth");
    for key in [
        "jitter_p50_us",
        "jitter_p99_us",
        "jitter_max_us",
        "overruns",
        "tick_compute_median_us",
        "tick_compute_p99_us",
        "frames_lost",
    ] {
        assert!(hil["timing"][key].is_number(), "timing.{key} missing");
    }
    assert_eq!(hil["timing"]["frames_lost"], 0);
    let variant = |doc: &Value| {
        doc["variants"]
            .as_array()
            .unwrap()
            .iter()
            .find(|v| v["name"] == "ASMC")
            .cloned()
            .unwrap()
    };
    let (a, b) = (variant(&offline), variant(&hil));
    let mut la = Vec::new();
    let mut lb = Vec::new();
    for key in ["tracking", "sync", "forces"] {
        leaves(&a[key], key.into(), &mut la);
        leaves(&b[key], key.into(), &mut lb);
    }
    assert_eq!(la.len(), lb.len());
    assert!(la.len() >= 42); // 2 x (1 + 12) tracking, 12 sync, 4 forces
    let mut worst = 0.0f64;
    for ((path, x), (_, y)) in la.iter().zip(&lb) {
        let rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
        worst = worst.max(if x == y { 0.0 } else { rel });
        assert!(rel <= 0.01 || x == y, "{path}: offline {x}, HIL {y}");
    }
    eprintln!(
        "{} metrics compared, largest relative difference {worst:e}",
        la.len()
    );
    // Every sample recorded: header + one row per sample.
    let csv = std::fs::read_to_string(out_dir.join("asmc.csv")).unwrap();
    assert_eq!(csv.lines().count(), samples + 1);
    (worst, hil["timing"].clone())
}

#[test]
fn control_over_loopback_matches_the_offline_run() {
    // A long reply timeout: on this shared machine a late answer must not turn into a held
    // (stale) measurement, which would change the numbers; timing is not what is tested here.
    let (worst, _) = control_against_offline(
        &["--reply-timeout-us", "200000", "--no-timing-trips"],
        "hil-realtime",
    );
    assert!(worst <= 0.01, "largest relative difference {worst:e}");
}

#[test]
fn control_in_lockstep_equals_the_offline_run_exactly() {
    // Lockstep: no deadlines, no timing trips needed; every metric bit for bit as offline.
    let (worst, timing) = control_against_offline(&["--lockstep"], "hil-lockstep");
    assert_eq!(
        worst, 0.0,
        "lockstep over the link must reproduce the offline run exactly"
    );
    assert_eq!(timing["overruns"], 0);
    assert_eq!(timing["jitter_max_us"], 0.0);
}

/// A drive CSV (`t,pos,vel,acc`, SI) of `amplitude_m (1 - cos 2 pi f t) / 2` over `seconds` at
/// 1 kHz: at rest at both ends when `f seconds` is whole; velocity and acceleration its exact
/// derivatives.
fn raised_cosine_drive(path: &Path, amplitude_m: f64, f_hz: f64, seconds: f64) {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let mut text = String::from("t,pos,vel,acc\n");
    for k in 0..=(seconds * 1000.0).round() as usize {
        let t = k as f64 * 1e-3;
        let (pos, vel, acc) = (
            0.5 * amplitude_m * (1.0 - (w * t).cos()),
            0.5 * amplitude_m * w * (w * t).sin(),
            0.5 * amplitude_m * w * w * (w * t).cos(),
        );
        text.push_str(&format!("{t},{pos},{vel},{acc}\n"));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn control_in_lockstep_plays_each_tables_own_drive_as_run_does() {
    // Two per-table drives 0.6 mm apart at their peak (table 1: 1.0 mm, table 2: 1.6 mm) and
    // their mean as the common part, as `iterate` writes them: `control` must play each table
    // its own drive, so its metrics equal `run`'s bit for bit and the tables' commanded
    // difference shows in the sync error (more than 0.1 mm, less where the sync law pulls the
    // tables together; a controller that played the mean on both tables would hold them
    // together within microns).
    let dir = tmp("per-table-drives");
    std::fs::create_dir_all(&dir).unwrap();
    raised_cosine_drive(&dir.join("table1.csv"), 1.0e-3, 2.0, 1.5);
    raised_cosine_drive(&dir.join("table2.csv"), 1.6e-3, 2.0, 1.5);
    raised_cosine_drive(&dir.join("mean.csv"), 1.3e-3, 2.0, 1.5);
    let base = std::fs::read_to_string(data("hil-sine.toml")).unwrap();
    let text = base.replace("duration_s = 2.0", "duration_s = 1.5").replace(
        "signal = \"sine\"\namplitude = 2.0   # mm\nfreq_hz = 2.0\nfade_s = 0.25",
        "signal = \"drive\"\nfile = \"mean.csv\"\ntables = [\"table1.csv\", \"table2.csv\"]",
    );
    assert!(
        text.contains("tables = ["),
        "the z reference became the per-table drive"
    );
    let scenario = dir.join("per-table.toml");
    std::fs::write(&scenario, text).unwrap();
    let (worst, _) = control_against_offline_on(&scenario, 1500, &["--lockstep"], "hil-per-table");
    assert_eq!(
        worst, 0.0,
        "control must play the per-table drives exactly as run does"
    );
    let offline = json_of(
        &Command::new(BIN)
            .args(["run", "--format", "json", "--no-csv", "-q", "--out"])
            .arg(tmp("per-table-offline"))
            .arg(&scenario)
            .output()
            .unwrap(),
    );
    let asmc = offline["variants"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "ASMC")
        .unwrap();
    let sync_max_z = asmc["sync"]["max"]["z"].as_f64().unwrap();
    assert!(
        sync_max_z > 1e-4,
        "the tables' commanded difference is played: {sync_max_z} m"
    );
}

#[test]
fn tune_sync_and_iterate_refuse_per_table_drives_naming_the_field() {
    // Both play one reference on every table: given a scenario whose tables each have their own
    // drive, they refuse it (exit 1, naming the field) instead of playing the common part alone.
    let dir = tmp("per-table-refused");
    raised_cosine_drive(&dir.join("table1.csv"), 1.0e-3, 2.0, 1.0);
    raised_cosine_drive(&dir.join("table2.csv"), 1.6e-3, 2.0, 1.0);
    raised_cosine_drive(&dir.join("mean.csv"), 1.3e-3, 2.0, 1.0);
    let scenario = dir.join("per-table.toml");
    std::fs::write(
        &scenario,
        "name = \"per-table\"\nduration_s = 1.0\n[reference.z]\nsignal = \"drive\"\nfile = \"mean.csv\"\n\
         tables = [\"table1.csv\", \"table2.csv\"]\n[[variant]]\nname = \"base\"\n",
    )
    .unwrap();
    for command in ["tune-sync", "iterate"] {
        let out = Command::new(BIN)
            .arg(command)
            .arg(&scenario)
            .arg("--out")
            .arg(dir.join(format!("out-{command}")))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{command}: {err}");
        assert!(
            err.contains("reference.z.tables") && err.contains(command),
            "{command}: {err}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Faults over the link.

/// The network plant with every measurement logged (test instrument; allocation is fine here).
struct Logged {
    net: NetworkPlant,
    log: Vec<(Vec<TableMeasurement>, bool)>,
}

impl Plant for Logged {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = RtError;
    fn num_tables(&self) -> usize {
        self.net.num_tables()
    }
    fn period(&self) -> f64 {
        self.net.period()
    }
    fn step(&mut self, c: &[TableCommand], m: &mut [TableMeasurement]) -> Result<(), RtError> {
        let r = self.net.step(c, m);
        self.log
            .push((m.to_vec(), self.net.freshness() == Freshness::Stale));
        r
    }
}
impl GroundTruth for Logged {
    fn ground_truth(&self, t: usize) -> Option<TrueState> {
        self.net.ground_truth(t)
    }
}
impl LinkHealth for Logged {
    fn link_flags(&self) -> LinkFlags {
        self.net.link_flags()
    }
}

struct Outcome {
    trip: TripReport,
    samples: usize,
    /// Raw measurement of each recorded sample k (log entry k + 1: entry 0 is the at-rest step).
    log: Vec<(Vec<TableMeasurement>, bool)>,
    times: Vec<f64>,
}

const SCENARIO: &str = r#"
name = "fault"
duration_s = 1.5
seed = 1
[reference.z]
signal = "sine"
amplitude = 2.0
freq_hz = 2.0
fade_s = 0.1
[[variant]]
name = "ASMC"
base = { ifs = true, gbc = true }
sync = { law = "asmc", k = 0.004998146467597248, beta = 0.0011085248943111586, eps = 0.005440797450907098, tau = 0.4847687071727001, lambda = 200.30363881550875, boundary_layer = 0.1 }
"#;

/// Run the scenario (z amplitude scaled by `gain`) over the link against the plant with `fault`
/// from plant step `at_step`, the server applying `link_faults` to its measurement frames.
fn run_fault(
    fault: Option<PlantFault>,
    at_step: u64,
    link_faults: FaultPlan,
    gain: f64,
    reply: Duration,
) -> Outcome {
    let spec = ScenarioSpec::from_toml(SCENARIO).unwrap();
    let mut params = PlantParams {
        seed: spec.seed,
        ..PlantParams::default()
    };
    // As the scenario's [plant] table: the run starts balanced (GBC charged during start-up).
    params.balance.initial_charge = shaketable::plant::balance::InitialBalanceCharge::StaticLoad;
    let dt = params.period;
    let n = (spec.duration_s / dt).round() as usize;
    let mut tracked = [false; N_DOF];
    let mut trajectories = Vec::new();
    for (dof, signal) in spec.references() {
        let mut t = signal_trajectory(dof, &signal, n, dt, spec.seed, None).unwrap();
        t.pos
            .iter_mut()
            .chain(t.vel.iter_mut())
            .chain(t.acc.iter_mut())
            .for_each(|v| *v *= gain);
        tracked[dof.index()] = true;
        trajectories.push((dof, t));
    }
    let setup = setup_for(
        &spec.variants[0],
        &ControllerParamsFile::default(),
        &shaketable::plant::describe_tables(&params).unwrap(),
        tracked,
    )
    .unwrap();
    let controller = ClosedLoop::try_new(&setup, assemble(n, &trajectories)).unwrap();
    let plant = MultiTablePlant::try_new(params).unwrap();
    let dof = plant.dof_matrices().clone();
    let plant = FaultyPlant::new(
        plant,
        fault.unwrap_or(PlantFault::LvdtDropout {
            table: 0,
            actuator: 0,
        }),
        if fault.is_some() { at_step } else { u64::MAX },
    );
    let mut server = PlantServer::new(
        plant,
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_secs(5),
            faults: link_faults,
            ..ServerConfig::default()
        },
    )
    .unwrap();
    let addr = server.local_addr().unwrap();
    let handle = std::thread::spawn(move || server.serve().unwrap());
    let net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            reply_timeout: reply,
            want_truth: true,
            fail_after_consecutive_stale: None,
            ..NetworkPlantConfig::default()
        },
    )
    .unwrap();
    let mut plant = Logged {
        net,
        log: Vec::with_capacity(4 * n),
    };
    let setup = SupervisedSetup {
        ramp_s: 0.5,
        ..SupervisedSetup::paper_defaults(dt, dof)
    };
    let mut sup = Supervised::new(controller, setup, dt).unwrap();
    sup.start(&mut plant).unwrap();
    while sup.tick(&mut plant, TimingFlags::default()).unwrap() == TickStatus::Continue {}
    plant.net.shutdown().unwrap();
    handle.join().unwrap();
    let trip = *sup.trip().expect("the fault must trip the interlock");
    let samples = sup.recording().len();
    let times = sup.recording().time.clone();
    Outcome {
        trip,
        samples,
        log: plant.log,
        times,
    }
}

/// First recorded sample at which the fault is visible in the raw measurements, with the limits
/// written out again (paper_defaults: Table 1 + 10 %, 0.2 MPa minimum chamber pressure).
fn first_observable(out: &Outcome, p: &InterlockParams) -> usize {
    let t = p.period_s;
    for k in 0..out.samples {
        let (m, stale) = &out.log[k + BEFORE_FIRST_SAMPLE];
        if *stale {
            return k;
        }
        let (prev, _) = &out.log[k + BEFORE_FIRST_SAMPLE - 1];
        for (j, table) in m.iter().enumerate() {
            for a in 0..8 {
                let x = table.lvdt[a];
                if !x.is_finite()
                    || x.abs() > p.actuator_stroke_m[a]
                    || ((x - prev[j].lvdt[a]) / t).abs() > p.actuator_velocity_ms[a]
                    || table.accel[a].abs() > p.actuator_acceleration_ms2[a]
                    || table.pressure_a[a] < p.chamber_pressure_min_pa
                    || table.pressure_b[a] < p.chamber_pressure_min_pa
                {
                    return k;
                }
            }
        }
    }
    panic!("the fault never became observable");
}

fn check(out: &Outcome, causes: &[TripCause], fault_sample: usize) -> usize {
    let p = InterlockParams::paper_defaults(1e-3);
    let observable = first_observable(out, &p);
    let k = out.trip.sample;
    eprintln!(
        "trip {} at sample {k}; fault at {fault_sample}, observable at {observable}; ramp sync max {:?}, at the trip {:?}, leader {:?}",
        out.trip.trip, out.trip.ramp_sync_error_max, out.trip.trip_sync_error, out.trip.leader
    );
    assert!(
        causes.contains(&out.trip.trip.cause),
        "tripped on {}",
        out.trip.trip
    );
    assert!(k >= fault_sample, "tripped before the fault");
    assert!(
        observable >= fault_sample,
        "observable before the fault: the healthy run is not clean"
    );
    assert!(
        k <= observable + MAX_LATENCY,
        "trip {} ms after observable",
        k - observable
    );
    // Every sample from 0 through the trip, contiguous, then the ramp to rest.
    assert!(out.samples > k);
    assert!(
        out.times
            .iter()
            .enumerate()
            .all(|(i, &t)| (t - i as f64 * 1e-3).abs() < 1e-9)
    );
    assert!(out.trip.rest_time_s.is_some(), "ramp-down must complete");
    observable
}

fn assert_ramp_in_sync(out: &Outcome) {
    assert_ramp_in_sync_within(out, 2e-3);
}

/// The largest sync error from the trip to rest stays below `limit` (m, rad) on every DOF.
fn assert_ramp_in_sync_within(out: &Outcome, limit: f64) {
    let s = out.trip.ramp_sync_error_max;
    for (name, v) in [
        ("x", s.x),
        ("y", s.y),
        ("z", s.z),
        ("rx", s.rx),
        ("ry", s.ry),
        ("rz", s.rz),
    ] {
        assert!(v < limit, "sync error {name} = {v} during the ramp-down");
    }
}

const LONG: Duration = Duration::from_millis(200);
/// Plant steps before the test's first sample: the at-rest start step, then the hold in which
/// the base loops take their feedback zero (`ClosedLoop::hold`).
const BEFORE_FIRST_SAMPLE: usize = 1 + shaketable::control::base::DEFAULT_FEEDBACK_ZERO_SAMPLES;
/// Recorded sample 500 (0.5 s, mid-sine) and the plant step that answers it.
const AT_SAMPLE: usize = 500;
const AT: u64 = (BEFORE_FIRST_SAMPLE + AT_SAMPLE) as u64;

#[test]
fn lvdt_dropout_trips_at_once_and_the_ramp_stays_in_sync() {
    let out = run_fault(
        Some(PlantFault::LvdtDropout {
            table: 0,
            actuator: 2,
        }),
        AT,
        FaultPlan::default(),
        1.0,
        LONG,
    );
    assert_eq!(out.trip.trip.cause, TripCause::SensorNotFinite);
    assert_eq!(out.trip.trip.channel_name(), "lvdt.X2");
    let obs = check(&out, &[TripCause::SensorNotFinite], AT_SAMPLE);
    assert_eq!(out.trip.sample, obs);
    assert_ramp_in_sync(&out);
}

#[test]
fn valve_stuck_open_trips_within_10_ms() {
    let out = run_fault(
        Some(PlantFault::ValveStuck {
            table: 1,
            actuator: 4,
            opening: 1.0,
        }),
        AT,
        FaultPlan::default(),
        1.0,
        LONG,
    );
    // A table whose valve is stuck wide open has lost control: its motion is what trips.
    check(
        &out,
        &[
            TripCause::ActuatorVelocity,
            TripCause::ActuatorAcceleration,
            TripCause::ActuatorStroke,
            TripCause::ChamberPressureLow,
            TripCause::DofVelocity,
            TripCause::DofAcceleration,
            TripCause::SyncError,
            TripCause::SyncErrorPredicted,
        ],
        AT_SAMPLE,
    );
    // The other table follows the one that lost control: together within the specimen limit.
    assert_ramp_in_sync(&out);
}

#[test]
fn supply_loss_trips_on_chamber_pressure() {
    let out = run_fault(
        Some(PlantFault::SupplyLoss {
            table: 1,
            pressure_pa: 0.5e6,
        }),
        AT,
        FaultPlan::default(),
        1.0,
        LONG,
    );
    check(
        &out,
        &[TripCause::ChamberPressureLow, TripCause::BalancePressureLow],
        AT_SAMPLE,
    );
    // The table without supply leads; the other follows its measured motion.
    assert_ramp_in_sync(&out);
}

#[test]
fn packet_loss_burst_trips_link_loss_on_the_fifth_stale_tick() {
    // 40 measurement frames from the one of recorded sample 500 dropped by the server (sequence
    // n answers plant step n; the at-rest step is sequence 1, the zero hold follows it).
    let first = (BEFORE_FIRST_SAMPLE + AT_SAMPLE + 1) as u64;
    let plan = FaultPlan {
        drop: vec![first..first + 40],
        ..FaultPlan::default()
    };
    let out = run_fault(None, 0, plan, 1.0, Duration::from_millis(20));
    let obs = check(&out, &[TripCause::LinkLoss], AT_SAMPLE);
    assert_eq!(out.trip.sample, obs + 4, "5 stale ticks in a row");
    assert_ramp_in_sync(&out);
}

#[test]
fn over_limit_drive_trips_on_a_motion_limit() {
    // 30 x the 2 mm, 2 Hz sine: 60 mm, 0.75 m/s peak, beyond the 0.55 m/s limit.
    let out = run_fault(None, 0, FaultPlan::default(), 30.0, LONG);
    check(
        &out,
        &[
            TripCause::ActuatorVelocity,
            TripCause::ActuatorAcceleration,
            TripCause::DofVelocity,
            TripCause::DofAcceleration,
        ],
        0,
    );
    // One shutdown trajectory from the tables' mean measured state: within the 2 mm specimen
    // limit although the Fig. 17 table differences (plant::spreads) hold the tables apart
    // under the drive.
    assert_ramp_in_sync(&out);
}
