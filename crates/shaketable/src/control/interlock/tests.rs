//! Tests of the interlock: every limit, the latch, the ramp-down and the supervisor.

use super::*;
use crate::types::*;

const T: f64 = 1e-3;

/// A healthy table at rest: pressures mid-range, balance at its working pressure.
fn healthy() -> TableMeasurement {
    TableMeasurement {
        pressure_a: ActVec::repeat(12.5e6),
        pressure_b: ActVec::repeat(12.5e6),
        balance_pressure: crate::types::BalanceVec::repeat(1.56e6),
        ..Default::default()
    }
}

struct Rig {
    interlock: Interlock,
    m: [TableMeasurement; 2],
    c: [TableCommand; 2],
    d: [DofState; 2],
    link: LinkFlags,
    timing: TimingFlags,
    k: usize,
}

impl Rig {
    fn new() -> Self {
        Self {
            interlock: Interlock::new(InterlockParams::paper_defaults(T), 2).unwrap(),
            m: [healthy(); 2],
            c: [TableCommand::default(); 2],
            d: [DofState::default(); 2],
            link: LinkFlags::default(),
            timing: TimingFlags::default(),
            k: 0,
        }
    }
    fn tick(&mut self) -> Option<Trip> {
        let input = InterlockInput {
            time_s: self.k as f64 * T,
            measurements: &self.m,
            commands: &self.c,
            dof: &self.d,
            link: self.link,
            timing: self.timing,
        };
        self.k += 1;
        self.interlock.check(&input).unwrap()
    }
    /// Move the LVDTs a little each tick so no channel looks stuck.
    fn wiggle(&mut self) {
        let v = 1e-5 * (self.k % 7) as f64;
        for m in &mut self.m {
            m.lvdt = ActVec::repeat(v);
            m.accel = ActVec::repeat(v);
            m.pressure_a = ActVec::repeat(12.5e6 + v);
            m.pressure_b = ActVec::repeat(12.5e6 - v);
        }
    }
}

#[test]
fn paper_defaults_are_valid_and_a_healthy_rig_does_not_trip() {
    let mut rig = Rig::new();
    for _ in 0..200 {
        rig.wiggle();
        assert_eq!(rig.tick(), None);
    }
}

#[test]
fn validation_names_the_bad_field() {
    let mut p = InterlockParams::paper_defaults(T);
    p.sync_error[2] = 0.0;
    assert_eq!(
        p.validate(),
        Err(InterlockError::InvalidParam {
            field: "sync_error",
            reason: "every element must be > 0 (use inf to disable)"
        })
    );
    let mut p = InterlockParams::paper_defaults(T);
    p.period_s = f64::NAN;
    assert!(matches!(
        p.validate(),
        Err(InterlockError::InvalidParam {
            field: "period_s",
            ..
        })
    ));
    let mut p = InterlockParams::paper_defaults(T);
    p.chamber_pressure_min_pa = 30e6;
    assert!(matches!(
        p.validate(),
        Err(InterlockError::InvalidParam {
            field: "chamber_pressure_min_pa",
            ..
        })
    ));
}

#[test]
fn wrong_table_count_is_an_error_not_a_panic() {
    let mut il = Interlock::new(InterlockParams::paper_defaults(T), 2).unwrap();
    let m = [healthy()];
    let c = [TableCommand::default(); 2];
    let d = [DofState::default(); 2];
    let input = InterlockInput {
        time_s: 0.0,
        measurements: &m,
        commands: &c,
        dof: &d,
        link: LinkFlags::default(),
        timing: TimingFlags::default(),
    };
    assert_eq!(
        il.check(&input),
        Err(InterlockError::TableCount {
            field: "measurements",
            got: 1,
            expected: 2
        })
    );
}

#[test]
fn stroke_limit_trips_on_the_first_sample_beyond_it_and_latches() {
    let mut rig = Rig::new();
    rig.tick();
    // Table 1 limit for Z1 = 0.1 m * 1.1 (Table 1 of the paper plus the 10 % margin).
    rig.m[1].lvdt[4] = 0.111;
    rig.m[1].lvdt[4] -= 0.0; // stays beyond the limit
    // velocity (0.111 m in 1 ms) would also trip, but stroke is checked first.
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::ActuatorStroke);
    assert_eq!(trip.table, Some(1));
    assert_eq!(trip.channel, Some(4));
    assert_eq!(trip.channel_name(), "Z1");
    assert!((trip.limit - 0.11).abs() < 1e-12);
    assert!((trip.time_s - 1e-3).abs() < 1e-12);
    // Back within limits: the trip stays latched, with its original time.
    rig.m[1].lvdt[4] = 0.0;
    assert_eq!(rig.tick(), Some(trip));
    rig.interlock.reset();
    assert!(!rig.interlock.is_tripped());
}

#[test]
fn actuator_velocity_is_the_lvdt_difference_over_the_period() {
    let mut rig = Rig::new();
    rig.tick();
    // 0.6 mm in 1 ms = 0.6 m/s > 0.55 m/s (0.5 m/s of Table 1 + 10 %).
    rig.m[0].lvdt[0] = 0.6e-3;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::ActuatorVelocity);
    assert!((trip.value - 0.6).abs() < 1e-9);
}

#[test]
fn stale_ticks_are_not_samples_for_velocity_or_stuck_checks() {
    let mut rig = Rig::new();
    let mut p = InterlockParams::paper_defaults(T);
    p.max_consecutive_stale = 0; // link loss is not what this test is about
    rig.interlock = Interlock::new(p, 2).unwrap();
    rig.c[0].valve[0] = 0.5; // commanded, so a held LVDT could look stuck
    rig.tick();
    // 60 stale ticks (more than stuck_samples = 50): the held, bit-identical measurement
    // would look stuck if stale ticks counted as samples.
    rig.link.consecutive_stale = 1;
    for _ in 0..60 {
        assert_eq!(rig.tick(), None);
        rig.link.consecutive_stale += 1;
    }
    // Fresh again: the table moved 2 mm over the 61 ticks since the last fresh sample,
    // 0.033 m/s, not 2 m/s (what 2 mm in one tick would be).
    rig.link.consecutive_stale = 0;
    rig.m[0].lvdt[0] = 2e-3;
    assert_eq!(rig.tick(), None);
    // One tick later a 1 mm jump is 1 m/s again: trips.
    rig.m[0].lvdt[0] = 3e-3;
    assert_eq!(rig.tick().unwrap().cause, TripCause::ActuatorVelocity);
}

#[test]
fn acceleration_and_dof_limits_trip() {
    let mut rig = Rig::new();
    rig.m[0].accel[2] = -25.0; // > 2 g * 1.1 = 21.56 m/s^2
    assert_eq!(rig.tick().unwrap().cause, TripCause::ActuatorAcceleration);

    let mut rig = Rig::new();
    rig.d[0].vel[1] = 0.6;
    let trip = rig.tick().unwrap();
    assert_eq!((trip.cause, trip.channel), (TripCause::DofVelocity, Some(1)));

    let mut rig = Rig::new();
    rig.d[1].acc[5] = f64::NAN;
    assert_eq!(rig.tick().unwrap().cause, TripCause::DofAcceleration);
}

#[test]
fn sync_error_between_tables_trips() {
    let mut rig = Rig::new();
    rig.d[0].pos[0] = 0.010;
    rig.d[1].pos[0] = 0.0119; // 1.9 mm apart: below the 2 mm limit
    assert_eq!(rig.tick(), None);
    rig.d[1].pos[0] = 0.0121; // 2.1 mm apart
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SyncError);
    assert_eq!(trip.table, Some(1));
    assert_eq!(trip.channel_name(), "dof.x");
    assert!((trip.value - 2.1e-3).abs() < 1e-12);
}

#[test]
fn pressure_limits_trip_low_and_high() {
    let mut rig = Rig::new();
    rig.m[1].pressure_b[6] = 0.1e6; // supply lost: below 0.2 MPa
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::ChamberPressureLow);
    assert_eq!(trip.channel_name(), "pressure_b.Z3");

    let mut rig = Rig::new();
    rig.m[0].balance_pressure[3] = 5.5e6; // > 4.68 MPa * 1.1
    assert_eq!(rig.tick().unwrap().cause, TripCause::BalancePressureHigh);
}

#[test]
fn sensor_faults_nan_and_out_of_range_are_reported_by_wire_channel() {
    let mut rig = Rig::new();
    rig.m[0].accel[3] = f64::NAN;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SensorNotFinite);
    assert_eq!(trip.channel, Some(8 + 3));
    assert_eq!(trip.channel_name(), "accel.Y2");

    let mut rig = Rig::new();
    rig.m[1].pressure_a[0] = 40e6; // above the 35 MPa transducer full scale
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SensorOutOfRange);
    assert_eq!(trip.channel_name(), "pressure_a.X1");
}

#[test]
fn a_stuck_lvdt_trips_after_n_samples_only_while_commanded() {
    let mut rig = Rig::new();
    let n = rig.interlock.params().stuck_samples as usize;
    // Not commanded: a table at rest with constant readings never trips.
    for _ in 0..3 * n {
        assert_eq!(rig.tick(), None);
    }
    // Commanded: every other channel moves, LVDT X2 of table 0 reads the same value.
    rig.c[0].valve[2] = 0.5;
    let mut tripped_at = None;
    for i in 0..3 * n {
        rig.wiggle();
        rig.m[0].lvdt[2] = 0.0;
        if let Some(trip) = rig.tick() {
            tripped_at = Some((i, trip));
            break;
        }
    }
    let (i, trip) = tripped_at.expect("stuck LVDT must trip");
    assert_eq!(trip.cause, TripCause::SensorStuck);
    assert_eq!(trip.channel_name(), "lvdt.X2");
    // LVDT X2 reads 0.0 before and during the command: the i-th commanded sample is the
    // (i+1)-th unchanged one, so the N-th arrives at i = N - 1.
    assert_eq!(i, n - 1);
}

#[test]
fn link_loss_late_frames_and_overruns_trip_at_their_counts() {
    let mut rig = Rig::new();
    rig.link.consecutive_stale = 4;
    assert_eq!(rig.tick(), None);
    rig.link.consecutive_stale = 5;
    assert_eq!(rig.tick().unwrap().cause, TripCause::LinkLoss);

    let mut rig = Rig::new();
    rig.link.late_frames = 11;
    assert_eq!(rig.tick().unwrap().cause, TripCause::LateFrames);

    let mut rig = Rig::new();
    rig.timing.consecutive_overruns = 5;
    let trip = rig.tick().unwrap();
    assert_eq!((trip.cause, trip.table), (TripCause::ControllerOverrun, None));
}

#[test]
fn non_finite_command_trips() {
    let mut rig = Rig::new();
    rig.c[1].balance_valve[1] = f64::INFINITY;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::CommandNotFinite);
    assert_eq!(trip.channel_name(), "balance_valve.1");
}

#[test]
fn ramp_down_follows_the_cosine_and_keeps_tables_together() {
    let mut ramp = RampDown::new(2.0, 2).unwrap();
    let q0 = [
        DofVec::from_column_slice(&[0.1, 0.0, -0.05, 0.0, 0.0, 0.01]),
        DofVec::from_column_slice(&[0.1015, 0.0, -0.05, 0.0, 0.0, 0.01]),
    ];
    let mut out = [DofVec::repeat(7.0); 2];
    ramp.reference(0.5, &mut out).unwrap();
    assert_eq!(out[0][0], 7.0, "before start: untouched");
    ramp.start(1.0, &q0).unwrap();
    // Closed form: halfway through, s = (1 + cos(pi/2))/2 = 0.5.
    ramp.reference(2.0, &mut out).unwrap();
    assert!((out[0][0] - 0.05).abs() < 1e-15);
    assert!((out[1][2] + 0.025).abs() < 1e-15);
    // A quarter in: s = (1 + cos(pi/4))/2.
    let s = 0.5 * (1.0 + std::f64::consts::FRAC_PI_4.cos());
    assert!((ramp.shape(1.5) - s).abs() < 1e-15);
    // Sync error of the references never exceeds the initial one, and reaches 0.
    let initial = (q0[1][0] - q0[0][0]).abs();
    let mut t = 1.0;
    while t <= 3.5 {
        ramp.reference(t, &mut out).unwrap();
        assert!((out[1][0] - out[0][0]).abs() <= initial + 1e-15);
        t += 1e-3;
    }
    assert!(ramp.is_done(3.0));
    assert_eq!(out[0], DofVec::zeros());
    // Restarting while active is ignored.
    ramp.start(3.0, &[DofVec::repeat(1.0); 2]).unwrap();
    assert_eq!(ramp.shape(2.0), 0.5);
}

#[test]
fn ramp_rejects_bad_duration_and_table_count() {
    assert!(RampDown::new(0.0, 2).is_err());
    assert!(RampDown::new(f64::INFINITY, 2).is_err());
    let mut ramp = RampDown::new(1.0, 2).unwrap();
    assert!(ramp.start(0.0, &[DofVec::zeros()]).is_err());
}
#[test]
fn the_supervisor_starts_the_ramp_from_the_reference_in_force_at_the_trip() {
    let mut sup = SafetySupervisor::new(InterlockParams::paper_defaults(T), 0.1, 2).unwrap();
    let mut m = [healthy(); 2];
    let c = [TableCommand::default(); 2];
    let d = [DofState::default(); 2];
    let mut reference = [DofVec::repeat(0.01); 2];
    fn input<'a>(
        m: &'a [TableMeasurement],
        c: &'a [TableCommand],
        d: &'a [DofState],
        time_s: f64,
    ) -> InterlockInput<'a> {
        InterlockInput {
            time_s,
            measurements: m,
            commands: c,
            dof: d,
            link: LinkFlags::default(),
            timing: TimingFlags::default(),
        }
    }
    assert_eq!(sup.reference(0.0, &mut reference), Ok(SupervisorMode::Running));
    assert_eq!(sup.check(&input(&m, &c, &d, 0.0), &reference).unwrap(), None);
    m[0].pressure_a[0] = 0.0;
    let trip = sup.check(&input(&m, &c, &d, 0.05), &reference).unwrap().unwrap();
    assert_eq!(trip.cause, TripCause::ChamberPressureLow);
    let mut r = [DofVec::zeros(); 2];
    // Half-way through the 0.1 s ramp the reference is half the one in force at the trip.
    assert_eq!(sup.reference(0.1, &mut r), Ok(SupervisorMode::RampingDown));
    assert!((r[1][3] - 0.005).abs() < 1e-15);
    assert_eq!(sup.reference(0.16, &mut r), Ok(SupervisorMode::AtRest));
    assert_eq!(r[0], DofVec::zeros());
}
