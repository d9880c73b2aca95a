use super::*;
use crate::control::base::BaseLoopParams;
use crate::control::closed_loop::{ClosedLoopSetup, TrackingSetup};
use crate::control::dof_state::DofState;
use crate::control::interlock::TripCause;
use crate::experiment::play::{PlayObserver, Start, Ticked, play};
use crate::experiment::runner::run;
use crate::io::{Plant, Unpaced};
use crate::plant::{MultiTablePlant, PlantParams};
use crate::types::DofVec;

/// The supervised run of `controller` on `plant` through the play loop, offline.
fn run_supervised(
    plant: &mut MultiTablePlant,
    controller: ClosedLoop,
    setup: SupervisedSetup,
) -> SupervisedOutcome {
    let mut sup = Supervised::new(controller, setup, plant.period()).unwrap();
    play(&mut sup, plant, &mut Unpaced, Start::AtRest, &mut ()).unwrap();
    sup.finish()
}

/// The operator's stop before tick `at` (the ticks seen so far counted from the play loop).
struct StopAt {
    at: usize,
    ticks: usize,
}

impl<P> PlayObserver<P> for StopAt {
    fn stop_requested(&mut self) -> bool {
        self.ticks == self.at
    }

    fn ticked(&mut self, _plant: &mut P, tick: &Ticked) {
        self.ticks = tick.ticks;
    }
}

/// z step through a 200 ms cosine from t = 0.1 s (gentle: the 50 ms one of the runner test
/// rings the horizontal accelerometers past the 2.2 g limit).
fn step_reference(n: usize, dt: f64, amplitude: f64) -> Vec<DofState> {
    (0..n)
        .map(|k| {
            let s = ((k as f64 * dt - 0.1) / 0.2).clamp(0.0, 1.0);
            let mut pos = DofVec::zeros();
            pos[2] = amplitude * 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
            DofState::at_rest(pos)
        })
        .collect()
}

/// The default plant without component spreads. With the default spreads (seed 0), table 2's
/// horizontal actuators go into a 4 g limit cycle under the paper-default base loop after any
/// Z move (the interlock rightly trips `ActuatorAcceleration`), which these tests do not need.
fn plant_params() -> PlantParams {
    PlantParams {
        spreads: crate::plant::SpreadParams::none(),
        ..PlantParams::default()
    }
}

fn controller(n: usize, dt: f64) -> ClosedLoop {
    let setup = ClosedLoopSetup {
        base: vec![BaseLoopParams::paper_defaults(dt); 2],
        // No sync law: Table 4's SMC/ASMC gains saturate (2 mm correction) within 10 ms on
        // the full plant even at rest; the supervision does not depend on it.
        sync: None,
        tracking: TrackingSetup::default(),
        period_s: dt,
    };
    ClosedLoop::try_new(&setup, step_reference(n, dt, 2e-3)).unwrap()
}

#[test]
fn without_a_trip_it_is_the_unsupervised_run_bit_for_bit() {
    // Independent reference: `runner::run`, the unsupervised loop, on an identical plant.
    let params = plant_params();
    let dt = params.period;
    let n = 400;
    let mut plant_a = MultiTablePlant::try_new(params.clone()).unwrap();
    let mut plant_b = MultiTablePlant::try_new(params).unwrap();
    let (rec_a, metrics_a) = run(&mut plant_a, &mut controller(n, dt), None, 50, &mut |_| {}).unwrap();
    let mut setup = SupervisedSetup::paper_defaults(dt, plant_b.dof_matrices().clone());
    setup.skip = 50;
    let (rec_b, metrics_b, trip) = run_supervised(&mut plant_b, controller(n, dt), setup);
    assert!(trip.is_none(), "{trip:?}");
    assert_eq!(rec_a.len(), rec_b.len());
    for t in 0..2 {
        assert_eq!(rec_a.tables[t].pose, rec_b.tables[t].pose);
        assert_eq!(rec_a.tables[t].valve_command, rec_b.tables[t].valve_command);
    }
    assert_eq!(metrics_a, metrics_b);
}

#[test]
fn an_operator_stop_trips_at_the_next_tick_and_ramps_both_tables_to_rest() {
    // Reference: the same run without the stop (same plant, same controller) up to the stop
    // sample, which the stop must not change; after it, the ramp of T_r = 0.2 s to rest.
    let params = plant_params();
    let dt = params.period;
    let n = 1000;
    let stop_at = 300;
    let mut setup = SupervisedSetup::paper_defaults(
        dt,
        MultiTablePlant::try_new(params.clone())
            .unwrap()
            .dof_matrices()
            .clone(),
    );
    setup.ramp_s = 0.2;
    let mut free_plant = MultiTablePlant::try_new(params.clone()).unwrap();
    let (free, _, free_trip) = run_supervised(&mut free_plant, controller(n, dt), setup.clone());
    assert!(free_trip.is_none());
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    let mut sup = Supervised::new(controller(n, dt), setup, dt).unwrap();
    let mut stop = StopAt {
        at: stop_at,
        ticks: 0,
    };
    play(&mut sup, &mut plant, &mut Unpaced, Start::AtRest, &mut stop).unwrap();
    let trip = *sup.trip().expect("the stop latches a trip");
    assert_eq!(trip.trip.cause, TripCause::OperatorStop);
    assert_eq!(trip.sample, stop_at);
    assert_eq!(trip.trip.channel_name(), "-");
    let rec = sup.recording();
    for t in 0..2 {
        assert_eq!(rec.tables[t].pose[..stop_at], free.tables[t].pose[..stop_at]);
    }
    let rest = trip.rest_time_s.expect("the ramp reaches rest");
    assert!(
        (rest - stop_at as f64 * dt - 0.2).abs() < 1.5 * dt,
        "rest at {rest}"
    );
    assert!(trip.ramp_sync_error_max.z < 2e-3);
}

#[test]
fn a_position_limit_trips_and_both_tables_ramp_down_together() {
    // A 1 mm z limit against a 2 mm step: the trip must come on the first sample whose DOF
    // estimate exceeds 1 mm (recomputed here from the recorded estimates, not through the
    // interlock), then both tables ramp to rest in T_r with the sync error under 2 mm.
    let params = plant_params();
    let dt = params.period;
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    let mut setup = SupervisedSetup::paper_defaults(dt, plant.dof_matrices().clone());
    setup.interlock.dof_position[2] = 1e-3;
    setup.ramp_s = 0.3;
    let (rec, _metrics, trip) = run_supervised(&mut plant, controller(1000, dt), setup);
    let trip = trip.expect("must trip");
    assert_eq!(trip.trip.cause, TripCause::DofPosition);
    assert_eq!(trip.trip.channel, Some(2));
    // The estimate checked at sample k is the base loop's after tick k (recorded `measured`).
    let first = (0..rec.len())
        .find(|&k| rec.tables.iter().any(|t| t.measured[k][2].abs() > 1e-3))
        .unwrap();
    assert_eq!(trip.sample, first);
    assert!((trip.trip.time_s - first as f64 * dt).abs() < 1e-12);
    // Contiguous recording from 0 through the ramp.
    assert!(rec.time.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() < 1e-12));
    let rest = trip.rest_time_s.expect("ramp completes");
    assert!((rest - trip.trip.time_s - 0.3).abs() < 1.5 * dt);
    assert!(trip.ramp_sync_error_max.z < 2e-3);
    for t in &rec.tables {
        // At rest near zero: within 0.3 mm of 0 at the end of a 0.3 s ramp from ~1 mm.
        assert!(t.pose.last().unwrap()[2].abs() < 0.3e-3, "{:?}", t.pose.last());
    }
}
