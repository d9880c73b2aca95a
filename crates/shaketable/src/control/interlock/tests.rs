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
fn a_sync_error_growing_towards_the_limit_trips_one_response_time_ahead() {
    let tau = InterlockParams::paper_defaults(T).sync_response_time_s;
    // 1.8 mm apart and separating at 0.04 m/s: in tau the tables are 1.8 mm + 0.04 tau apart,
    // over 2 mm once tau > 5 ms (the default is 7 ms: 2.08 mm predicted).
    let mut rig = Rig::new();
    rig.d[1].pos[2] = 1.8e-3;
    rig.d[1].vel[2] = 0.04;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SyncErrorPredicted);
    assert_eq!((trip.table, trip.channel_name()), (Some(1), "dof.z".to_string()));
    assert!((trip.value - (1.8e-3 + 0.04 * tau)).abs() < 1e-15);
    assert_eq!(trip.limit, 2e-3);
    assert_eq!(trip.sync_error_measured, Some(1.8e-3));
    assert_eq!(trip.sync_error_rate, Some(0.04));
    // The same separation closing (the tables coming together) does not trip.
    let mut rig = Rig::new();
    rig.d[1].pos[2] = 1.8e-3;
    rig.d[1].vel[2] = -0.04;
    assert_eq!(rig.tick(), None);
    // The rate is the difference of the tables' velocities: moving together at 0.4 m/s is none.
    let mut rig = Rig::new();
    rig.d[0].vel[2] = 0.4;
    rig.d[1].pos[2] = 1.8e-3;
    rig.d[1].vel[2] = 0.4;
    assert_eq!(rig.tick(), None);
    // Crossing over: 0.5 mm one way, closing at 0.4 m/s, is 0.5 - 0.4 tau = -2.3 mm the other way.
    let mut rig = Rig::new();
    rig.d[1].pos[0] = 0.5e-3;
    rig.d[1].vel[0] = -0.4;
    let trip = rig.tick().unwrap();
    assert_eq!(
        (trip.cause, trip.channel_name()),
        (TripCause::SyncErrorPredicted, "dof.x".to_string())
    );
    // A measured error over the limit is reported as such, with its rate.
    let mut rig = Rig::new();
    rig.d[1].pos[2] = 2.1e-3;
    rig.d[1].vel[2] = 0.04;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SyncError);
    assert_eq!((trip.value, trip.sync_error_rate), (2.1e-3, Some(0.04)));
    // With the prediction off (0 s) only the measured error trips.
    let mut p = InterlockParams::paper_defaults(T);
    p.sync_response_time_s = 0.0;
    let mut rig = Rig {
        interlock: Interlock::new(p, 2).unwrap(),
        ..Rig::new()
    };
    rig.d[1].pos[2] = 1.8e-3;
    rig.d[1].vel[2] = 0.04;
    assert_eq!(rig.tick(), None);
    assert!((rig.interlock.sync_predicted_peak()[2] - 1.8e-3).abs() < 1e-15);
}

#[test]
fn the_predicted_sync_peak_is_kept_until_the_trip() {
    let tau = InterlockParams::paper_defaults(T).sync_response_time_s;
    let mut rig = Rig::new();
    rig.d[1].pos[1] = -1.0e-3;
    rig.d[1].vel[1] = -0.01;
    assert_eq!(rig.tick(), None);
    rig.d[1].pos[1] = 0.5e-3;
    rig.d[1].vel[1] = 0.0;
    assert_eq!(rig.tick(), None);
    // The largest |e + de/dt tau| so far: the first tick's, 1 mm + 0.01 m/s x tau.
    assert!((rig.interlock.sync_predicted_peak()[1] - (1.0e-3 + 0.01 * tau)).abs() < 1e-15);
    rig.d[1].pos[1] = 2.5e-3;
    let trip = rig.tick().unwrap();
    assert_eq!(trip.cause, TripCause::SyncError);
    assert_eq!(rig.interlock.sync_predicted_peak()[1], 2.5e-3);
    // After the trip (the ramp-down) the peak no longer moves.
    rig.d[1].pos[1] = 5e-3;
    rig.tick();
    assert_eq!(rig.interlock.sync_predicted_peak()[1], 2.5e-3);
    rig.interlock.reset();
    assert_eq!(rig.interlock.sync_predicted_peak()[1], 0.0);
}

#[test]
fn the_sync_response_time_is_validated() {
    for bad in [-1e-3, f64::NAN, f64::INFINITY, 1.5] {
        let mut p = InterlockParams::paper_defaults(T);
        p.sync_response_time_s = bad;
        assert_eq!(
            p.validate(),
            Err(InterlockError::InvalidParam {
                field: "sync_response_time_s",
                reason: "must be within 0..=1 s",
            }),
            "{bad}"
        );
    }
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
fn ramp_down_from_rest_is_the_cosine_and_the_same_for_every_table() {
    let mut ramp = RampDown::new(2.0, 2).unwrap();
    let p0 = DofVec::from_column_slice(&[0.1, 0.0, -0.05, 0.0, 0.0, 0.01]);
    let mut out = [DofVec::repeat(7.0); 2];
    ramp.reference(0.5, &mut out).unwrap();
    assert_eq!(out[0][0], 7.0, "before start: untouched");
    assert!(ramp.state(0.5).is_none());
    ramp.start(1.0, &DofState::at_rest(p0));
    assert_eq!(ramp.brake_s(), 0.0, "at rest: no braking");
    // Closed form: halfway through, (1 + cos(pi/2))/2 = 0.5; both tables get the same value.
    ramp.reference(2.0, &mut out).unwrap();
    assert!((out[0][0] - 0.05).abs() < 1e-15);
    assert!((out[1][2] + 0.025).abs() < 1e-15);
    assert_eq!(out[0], out[1]);
    // A quarter in: (1 + cos(pi/4))/2, and the velocity -p0 pi/(2 T_r) sin(pi/4).
    let s = 0.5 * (1.0 + std::f64::consts::FRAC_PI_4.cos());
    assert!((ramp.shape(1.5) - s).abs() < 1e-15);
    let v = ramp.state(1.5).unwrap().vel[0];
    let expected = -0.1 * std::f64::consts::PI / 4.0 * std::f64::consts::FRAC_PI_4.sin();
    assert!((v - expected).abs() < 1e-15, "{v} vs {expected}");
    ramp.reference(3.0, &mut out).unwrap();
    assert!(ramp.is_done(3.0));
    assert_eq!(out[0], DofVec::zeros());
    // Restarting while active is ignored.
    ramp.start(3.0, &DofState::at_rest(DofVec::repeat(1.0)));
    assert_eq!(ramp.shape(2.0), 0.5);
}

#[test]
fn a_moving_start_brakes_within_the_acceleration_then_returns_to_rest() {
    // 0.5 m/s on z at 10 mm, braking at 5 m/s^2: T_b = pi 0.5 / (2 5) = 0.157 s, stop at
    // 10 mm + 0.5 T_b / 2 = 49.3 mm (inside the 0.11 m limit), then the cosine to 0.
    let brake = DofVec::repeat(5.0);
    let mut ramp = RampDown::with_braking(2.0, 2, brake, DofVec::repeat(0.11)).unwrap();
    let mut v0 = DofVec::zeros();
    v0[2] = 0.5;
    let mut p0 = DofVec::zeros();
    p0[2] = 0.01;
    ramp.start(0.0, &DofState::new(p0, v0, DofVec::zeros()));
    let tb = std::f64::consts::PI * 0.5 / 10.0;
    assert!((ramp.brake_s() - tb).abs() < 1e-15);
    assert!((ramp.stop()[2] - (0.01 + 0.5 * tb / 2.0)).abs() < 1e-15);
    // Starts with the measured position and velocity (no velocity step at the hand-over).
    let s0 = ramp.state(0.0).unwrap();
    assert_eq!((s0.pos[2], s0.vel[2]), (0.01, 0.5));
    // Velocity continuous, |a| within the braking acceleration (numerical derivative of the
    // position, independent of the closed-form velocity and acceleration), rest at T_r.
    let dt = 1e-4;
    let mut t = 0.0;
    let mut prev = ramp.state(0.0).unwrap();
    while t < 2.1 {
        t += dt;
        let s = ramp.state(t).unwrap();
        let v_num = (s.pos[2] - prev.pos[2]) / dt;
        assert!((v_num - 0.5 * (s.vel[2] + prev.vel[2])).abs() < 1e-3, "t = {t}");
        assert!(((s.vel[2] - prev.vel[2]) / dt).abs() <= 5.0 + 1e-6, "t = {t}");
        assert!(s.pos[2].abs() <= 0.11);
        prev = s;
    }
    assert_eq!(prev, DofState::default());
}

#[test]
fn braking_is_shortened_to_stop_inside_the_position_limit() {
    // 0.5 m/s outwards at 90 mm with a 100 mm limit: T_b = 2 (0.1 - 0.09) / 0.5 = 40 ms, stop
    // exactly at the limit.
    let mut ramp = RampDown::with_braking(2.0, 1, DofVec::repeat(5.0), DofVec::repeat(0.1)).unwrap();
    let mut q = DofState::default();
    q.pos[2] = 0.09;
    q.vel[2] = 0.5;
    ramp.start(0.0, &q);
    assert!((ramp.brake_s() - 0.04).abs() < 1e-12);
    assert!((ramp.stop()[2] - 0.1).abs() < 1e-12);
}

#[test]
fn ramp_rejects_bad_duration_and_table_count() {
    assert!(RampDown::new(0.0, 2).is_err());
    assert!(RampDown::new(f64::INFINITY, 2).is_err());
    assert!(RampDown::with_braking(1.0, 2, DofVec::zeros(), DofVec::repeat(1.0)).is_err());
    let ramp = RampDown::new(1.0, 2).unwrap();
    assert!(ramp.reference(0.0, &mut [DofVec::zeros()]).is_err());
}

fn supervisor_input<'a>(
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

#[test]
fn the_supervisor_starts_one_ramp_from_the_mean_measured_state() {
    let mut sup = SafetySupervisor::new(InterlockParams::paper_defaults(T), 0.1, 2).unwrap();
    let m = [healthy(); 2];
    let c = [TableCommand::default(); 2];
    let mut d = [DofState::default(); 2];
    d[0].pos[2] = 1e-3;
    d[1].pos[2] = 3.5e-3; // 2.5 mm apart: over the 2 mm sync limit
    let mut reference = [DofVec::repeat(0.01); 2];
    assert_eq!(sup.reference(0.0, &mut reference), Ok(SupervisorMode::Running));
    assert_eq!(reference[0][0], 0.01, "running: untouched");
    let trip = sup.check(&supervisor_input(&m, &c, &d, 0.05)).unwrap().unwrap();
    assert_eq!(trip.cause, TripCause::SyncError);
    assert!(sup.sync_enabled());
    assert_eq!(sup.leader(), None);
    // At the trip both references are the mean, 2.25 mm: zero reference sync error.
    let mut r = [DofState::default(); 2];
    assert_eq!(
        sup.reference_states(0.05, &mut r),
        Ok(SupervisorMode::RampingDown)
    );
    assert_eq!(r[0], r[1]);
    assert!((r[0].pos[2] - 2.25e-3).abs() < 1e-15);
    // Half-way through the 0.1 s ramp (at rest, no braking): half of it.
    assert_eq!(sup.reference_states(0.1, &mut r), Ok(SupervisorMode::RampingDown));
    assert!((r[1].pos[2] - 1.125e-3).abs() < 1e-15);
    assert_eq!(sup.reference(0.16, &mut reference), Ok(SupervisorMode::AtRest));
    assert_eq!(reference[0], DofVec::zeros());
}

#[test]
fn a_table_without_supply_leads_and_the_other_follows_its_measured_motion() {
    let mut sup = SafetySupervisor::new(InterlockParams::paper_defaults(T), 0.1, 2).unwrap();
    let mut m = [healthy(); 2];
    let c = [TableCommand::default(); 2];
    let mut d = [DofState::default(); 2];
    d[0].pos[2] = 4e-3;
    d[1].pos[2] = 4e-3;
    m[0].pressure_a[0] = 0.0;
    let trip = sup.check(&supervisor_input(&m, &c, &d, 0.05)).unwrap().unwrap();
    assert_eq!((trip.cause, trip.table), (TripCause::ChamberPressureLow, Some(0)));
    assert_eq!(sup.leader(), Some(0));
    assert!(!sup.sync_enabled(), "a follower tracks the leader directly");
    // Table 0 sinks; table 1's reference is table 0's latest measured state.
    d[0].pos[2] = 3e-3;
    d[0].vel[2] = -0.01;
    sup.check(&supervisor_input(&m, &c, &d, 0.051)).unwrap();
    let mut r = [DofState::default(); 2];
    sup.reference_states(0.052, &mut r).unwrap();
    assert_eq!(r[1], d[0]);
    // The leader keeps the ramp started from its own state at the trip (4 mm, at rest).
    assert!((r[0].pos[2] - 4e-3 * sup.ramp().shape(0.052)).abs() < 1e-15);
}

#[test]
fn a_table_whose_valves_stay_saturated_in_the_ramp_becomes_the_leader() {
    let mut sup = SafetySupervisor::new(InterlockParams::paper_defaults(T), 1.0, 2).unwrap();
    let m = [healthy(); 2];
    let mut c = [TableCommand::default(); 2];
    let mut d = [DofState::default(); 2];
    d[1].pos[0] = 3e-3;
    sup.check(&supervisor_input(&m, &c, &d, 0.0)).unwrap().unwrap();
    assert_eq!(sup.leader(), None);
    c[1].valve[4] = -1.0;
    for k in 1..AUTHORITY_SATURATION_TICKS {
        sup.check(&supervisor_input(&m, &c, &d, k as f64 * T)).unwrap();
        assert_eq!(sup.leader(), None, "tick {k}");
    }
    sup.check(&supervisor_input(&m, &c, &d, 0.02)).unwrap();
    assert_eq!(sup.leader(), Some(1));
    // Both tables saturated: nobody to follow, the common ramp stays.
    let mut both = SafetySupervisor::new(InterlockParams::paper_defaults(T), 1.0, 2).unwrap();
    both.check(&supervisor_input(&m, &c, &d, 0.0)).unwrap().unwrap();
    c[0].valve[0] = 1.0;
    for k in 1..=AUTHORITY_SATURATION_TICKS {
        both.check(&supervisor_input(&m, &c, &d, k as f64 * T)).unwrap();
    }
    assert_eq!(both.leader(), None);
    assert!(both.sync_enabled());
}

#[test]
fn a_motion_limit_crossed_by_one_table_alone_makes_it_the_leader() {
    // Independent of the drive: the Z1 accelerometer of table 1 reads 3 g against the 2.2 g
    // limit while table 0's reads 0.1 g (under half the limit): table 1's own motion.
    let p = InterlockParams::paper_defaults(T);
    let mut m = [healthy(); 2];
    let c = [TableCommand::default(); 2];
    let d = [DofState::default(); 2];
    m[1].accel[4] = 3.0 * crate::units::G;
    m[0].accel[4] = 0.1 * crate::units::G;
    let mut sup = SafetySupervisor::new(p, 1.0, 2).unwrap();
    let trip = sup.check(&supervisor_input(&m, &c, &d, 0.0)).unwrap().unwrap();
    assert_eq!(
        (trip.cause, trip.table),
        (TripCause::ActuatorAcceleration, Some(1))
    );
    assert_eq!(sup.leader(), Some(1));
    // Both tables near the limit (the drive moves them alike): nobody leads.
    m[0].accel[4] = 2.0 * crate::units::G;
    let mut sup = SafetySupervisor::new(p, 1.0, 2).unwrap();
    sup.check(&supervisor_input(&m, &c, &d, 0.0)).unwrap().unwrap();
    assert_eq!(sup.leader(), None);
}

#[test]
fn the_all_clear_fast_path_agrees_with_the_full_evaluation() {
    // Independent source: `evaluate`, the ordered checks that build the trip. `check` skips it
    // when `all_clear` says nothing is violated, so `all_clear` must never pass a tick that
    // `evaluate` trips on. Random ticks around every limit (one to three channels pushed to
    // 0.9-1.1 of a limit, the predicted sync error included, NaN/infinity, repeated samples
    // while commanded, stale/late/overrun counts near theirs).
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut rig = Rig::new();
    let p = *rig.interlock.params();
    let (mut clear, mut tripped) = (0, 0);
    for k in 0..20_000 {
        // A fresh healthy sample, or (sometimes) the previous one again.
        if rng.random_bool(0.9) {
            rig.k = k;
            rig.m = [healthy(); 2];
            rig.wiggle();
        }
        for c in &mut rig.c {
            c.valve = ActVec::repeat(if rng.random_bool(0.5) { 0.5 } else { 0.0 });
            c.balance_valve = crate::types::BalanceVec::zeros();
        }
        rig.d = [DofState::default(); 2];
        rig.link = LinkFlags::default();
        rig.timing = TimingFlags::default();
        for _ in 0..rng.random_range(0..4) {
            let f = rng.random_range(0.9..1.1) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let (j, i, k6) = (
                rng.random_range(0..2),
                rng.random_range(0..N_ACT),
                rng.random_range(0..6),
            );
            let (m, d) = (&mut rig.m[j], &mut rig.d[j]);
            match rng.random_range(0..17) {
                0 => m.lvdt[i] = f * p.actuator_stroke_m[i],
                1 => m.lvdt[i] += f * p.actuator_velocity_ms[i] * T,
                2 => m.accel[i] = f * p.actuator_acceleration_ms2[i],
                3 => m.pressure_a[i] = f.abs() * p.chamber_pressure_min_pa,
                4 => m.pressure_b[i] = f.abs() * p.chamber_pressure_max_pa,
                5 => m.balance_pressure[i % 4] = f.abs() * p.balance_pressure_min_pa,
                6 => m.balance_pressure[i % 4] = f.abs() * p.balance_pressure_max_pa,
                7 => m.accel[i] = f * p.sensor_ranges.accel_ms2,
                8 => m.pressure_a[i] = [f64::NAN, f64::INFINITY, -1e9][i % 3],
                9 => rig.c[j].balance_valve[i % 4] = [f64::NAN, f64::INFINITY, 0.2][i % 3],
                10 => d.pos[k6] = f * p.dof_position[k6],
                11 => d.vel[k6] = if i == 0 { f64::NAN } else { f * p.dof_velocity[k6] },
                12 => d.acc[k6] = f * p.dof_acceleration[k6],
                13 => d.pos[k6] = f * p.sync_error[k6],
                // Predicted sync error 0.8 f L + 0.2 f L = f L: around the limit.
                15 => {
                    d.pos[k6] = 0.8 * f * p.sync_error[k6];
                    d.vel[k6] = 0.2 * f * p.sync_error[k6] / p.sync_response_time_s;
                }
                14 => rig.link.consecutive_stale = rng.random_range(0..=p.max_consecutive_stale + 1),
                _ => {
                    rig.link.late_frames = rng.random_range(0..=p.max_late_frames + 1);
                    rig.timing.consecutive_overruns = rng.random_range(0..=p.max_consecutive_overruns + 1);
                }
            }
        }
        let input = InterlockInput {
            time_s: k as f64 * T,
            measurements: &rig.m,
            commands: &rig.c,
            dof: &rig.d,
            link: rig.link,
            timing: rig.timing,
        };
        let full = rig.interlock.evaluate(&input);
        assert_eq!(
            rig.interlock.all_clear(&input),
            full.is_none(),
            "tick {k}: {full:?}"
        );
        assert_eq!(
            rig.interlock.all_clear_as_checked(&input),
            full.is_none(),
            "tick {k}, AVX2 build: {full:?}"
        );
        if full.is_some() {
            tripped += 1;
        } else {
            clear += 1;
        }
        rig.interlock.check(&input).unwrap();
    }
    assert!(
        clear > 2000 && tripped > 2000,
        "{clear} clear, {tripped} tripped ticks"
    );
}
