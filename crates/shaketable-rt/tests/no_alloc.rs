//! The per-tick paths allocate nothing: a counting global allocator, armed on the test thread only,
//! watches the interlock check, frame encode/decode into reused buffers, the timing record, and a
//! steady-state `NetworkPlant::step` (the server runs on another thread and is not watched).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Duration;

use shaketable::Plant;
use shaketable::control::interlock::{DofState, Interlock, InterlockInput, LinkFlags, TimingFlags};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::{ActVec, BalanceVec};
use shaketable_rt::protocol::{self, FrameHeader, FrameKind};
use shaketable_rt::{NetworkPlant, NetworkPlantConfig, PlantServer, ServerConfig, TimingStats};

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    // Per thread: the tests run in parallel, and a shared counter would count the other test's
    // allocations while both are armed.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.with(|n| n.set(n.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count_allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(|n| n.get());
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    ALLOCATIONS.with(|n| n.get()) - before
}

#[test]
fn the_per_tick_paths_do_not_allocate() {
    // Sanity: the counter does see an allocation.
    assert_eq!(count_allocations(|| drop(vec![1u8; 10])), 1);

    let mut interlock = Interlock::new(common::params(), 2).unwrap();
    let m = [TableMeasurement {
        pressure_a: ActVec::repeat(10e6),
        pressure_b: ActVec::repeat(10e6),
        balance_pressure: BalanceVec::repeat(1.56e6),
        ..Default::default()
    }; 2];
    let c = [TableCommand::default(); 2];
    let d = [DofState::default(); 2];
    let mut timing = TimingStats::new();
    let mut bytes = Vec::with_capacity(1024);
    let payload = vec![0.25; 72];
    let mut decoded = vec![0.0; 72];
    let key = shaketable_rt::LinkKey::new(b"a test key of more than 16 bytes").unwrap();
    let header = FrameHeader {
        kind: FrameKind::Measurement,
        num_tables: 2,
        session: 0,
        sequence: 1,
        timestamp_ns: 0,
        status: 0,
    };
    let n = count_allocations(|| {
        for k in 0..1_000 {
            let input = InterlockInput {
                time_s: k as f64 * common::T,
                measurements: &m,
                commands: &c,
                dof: &d,
                link: LinkFlags::default(),
                timing: TimingFlags::default(),
            };
            interlock.check(&input).unwrap();
            protocol::encode(&header, &payload, &mut bytes).unwrap();
            protocol::decode_into(&bytes, 2, &mut decoded).unwrap();
            protocol::encode_keyed(&header, &payload, Some(&key), &mut bytes).unwrap();
            protocol::decode_into_keyed(&bytes, Some(&key), 2, &mut decoded).unwrap();
            timing.record(k * 1_000, 500, false);
        }
    });
    assert_eq!(n, 0, "interlock / frames / timing allocated {n} times");

    let mut server = PlantServer::new(
        common::LagPlant::dual(),
        "127.0.0.1:0",
        ServerConfig {
            idle_timeout: Duration::from_secs(5),
            // Keyed: the HMAC of every frame is inside the measured step too.
            key: Some(key.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    let addr = server.local_addr().unwrap();
    let handle = std::thread::spawn(move || server.serve().unwrap());
    let mut net = NetworkPlant::connect(
        addr,
        NetworkPlantConfig {
            reply_timeout: Duration::from_secs(1),
            key: Some(key),
            ..Default::default()
        },
    )
    .unwrap();
    let commands = [TableCommand::default(); 2];
    let mut measurements = [TableMeasurement::default(); 2];
    net.step(&commands, &mut measurements).unwrap(); // warm-up
    let n = count_allocations(|| {
        for _ in 0..200 {
            net.step(&commands, &mut measurements).unwrap();
        }
    });
    net.shutdown().unwrap();
    handle.join().unwrap();
    assert_eq!(n, 0, "NetworkPlant::step allocated {n} times");
}

#[test]
fn the_full_controller_tick_and_the_plant_step_do_not_allocate() {
    use shaketable::control::base::BaseLoopParams;
    use shaketable::control::closed_loop::FeedForward;
    use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
    use shaketable::control::dob::{DobParams, QFilterKind};
    use shaketable::control::dof_state::DofState as RefState;
    use shaketable::control::sync::SyncParams;
    use shaketable::paper::models as paper;
    use shaketable::plant::{MultiTablePlant, PlantParams};
    use shaketable::types::DofVec;

    // The whole Fig. 9 stack: two base loops (TVC, IFS, GBC), ASMC, preview ZPETC of eq 43's
    // models and the observer, driving the simulated plant.
    let ts = 1e-3;
    let mut models: Vec<[Option<shaketable::dsp::tf::DiscreteTf>; 6]> =
        vec![Default::default(), Default::default()];
    models[0][2] = Some(paper::g_d());
    models[1][2] = Some(paper::g_d2());
    let mut tracked = [false; 6];
    tracked[2] = true;
    let setup = ClosedLoopSetup {
        base: vec![BaseLoopParams::paper_defaults(ts); 2],
        sync: Some(SyncParams::paper_asmc()),
        tracking: TrackingSetup {
            feedforward: FeedForward::Preview,
            observer: Some(DobParams::try_new(48.0, QFilterKind::Eq37, ts, 0).unwrap()),
            models,
            tracked,
            ..Default::default()
        },
        period_s: ts,
    };
    let reference: Vec<RefState> = (0..2000)
        .map(|k| {
            let mut p = DofVec::zeros();
            p[2] = 1e-4 * (std::f64::consts::TAU * 5.0 * k as f64 * ts).sin();
            RefState::at_rest(p)
        })
        .collect();
    let mut ctl = ClosedLoop::try_new(&setup, reference).unwrap();
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    for k in 0..100 {
        ctl.tick(k, &meas, &mut cmds);
        plant.step(&cmds, &mut meas).unwrap();
    }
    let n = count_allocations(|| {
        for k in 100..600 {
            ctl.tick(k, &meas, &mut cmds);
            plant.step(&cmds, &mut meas).unwrap();
        }
    });
    assert_eq!(
        n, 0,
        "the controller tick or the plant step allocated {n} times in 500 periods"
    );
}

#[test]
fn the_play_loop_paced_by_the_fixed_rate_loop_does_not_allocate_per_tick() {
    use shaketable::control::base::BaseLoopParams;
    use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
    use shaketable::control::dof_state::DofState as RefState;
    use shaketable::experiment::play::{PlayObserver, Start, Ticked, play};
    use shaketable::experiment::supervised::{Supervised, SupervisedSetup};
    use shaketable::plant::{MultiTablePlant, PlantParams, SpreadParams};
    use shaketable::types::DofVec;
    use shaketable_rt::{FixedRateLoop, LoopConfig};

    /// Arms the counter after tick 100 and disarms it after tick 600: the ticks in between, the
    /// loop around them and its pacer are watched.
    struct Watch {
        allocations: u64,
    }
    impl<P> PlayObserver<P> for Watch {
        fn ticked(&mut self, _plant: &mut P, tick: &Ticked) {
            match tick.ticks {
                100 => {
                    self.allocations = ALLOCATIONS.with(|n| n.get());
                    ARMED.with(|a| a.set(true));
                }
                600 => {
                    ARMED.with(|a| a.set(false));
                    self.allocations = ALLOCATIONS.with(|n| n.get()) - self.allocations;
                }
                _ => {}
            }
        }
    }

    let ts = 1e-3;
    let setup = ClosedLoopSetup {
        base: vec![BaseLoopParams::paper_defaults(ts); 2],
        sync: None,
        tracking: TrackingSetup::default(),
        period_s: ts,
    };
    let reference: Vec<RefState> = (0..800)
        .map(|k| {
            let mut p = DofVec::zeros();
            p[2] = 1e-4 * (std::f64::consts::TAU * 5.0 * k as f64 * ts).sin();
            RefState::at_rest(p)
        })
        .collect();
    let params = PlantParams {
        spreads: SpreadParams::none(),
        ..PlantParams::default()
    };
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    let supervised = SupervisedSetup::paper_defaults(ts, plant.dof_matrices().clone());
    let controller = ClosedLoop::try_new(&setup, reference).unwrap();
    let mut run = Supervised::new(controller, supervised, ts).unwrap();
    let mut pacer = FixedRateLoop::new(LoopConfig {
        lockstep: true,
        ..LoopConfig::default()
    })
    .unwrap();
    let mut watch = Watch { allocations: 0 };
    play(&mut run, &mut plant, &mut pacer, Start::AtRest, &mut watch).unwrap();
    assert_eq!(run.ticks(), 800);
    assert!(run.trip().is_none(), "{:?}", run.trip());
    assert_eq!(
        watch.allocations, 0,
        "the play loop allocated {} times in 500 ticks",
        watch.allocations
    );
}
