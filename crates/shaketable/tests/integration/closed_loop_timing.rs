//! `ClosedLoop::tick` has every base loop observe the period's measurement before the sync law
//! and the tracking chain run: a difference between the tables that appears in the measurement
//! of tick k moves the sync correction applied on tick k itself (the sync law adds no tick of
//! delay of its own; a law reading the previous tick's estimate would answer on k + 1, and this
//! test fails for that read order).

use shaketable::control::base::BaseLoopParams;
use shaketable::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::control::dof_state::DofState;
use shaketable::control::sync::SyncParams;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::DofVec;

/// The paper's base loop of a table and its ASMC sync law at controller period `ts`.
fn paper_loops(ts: f64) -> (BaseLoopParams, SyncParams) {
    let mut sync = SyncParams::paper_asmc();
    sync.period_s = ts;
    (BaseLoopParams::paper_defaults(ts), sync)
}

#[test]
fn the_sync_correction_answers_a_measured_difference_on_the_same_tick() {
    let ts = 1e-3;
    let (base, sync) = paper_loops(ts);
    let matrices = base.matrices.clone();
    let setup = ClosedLoopSetup {
        base: vec![base.clone(), base],
        sync: Some(sync),
        tracking: TrackingSetup::default(),
        period_s: ts,
    };
    let n = 10;
    let mut ctl = ClosedLoop::try_new(&setup, vec![DofState::default(); n]).unwrap();
    let mut commands = vec![TableCommand::default(); 2];
    let rest = TableMeasurement::default();
    let mut raised = TableMeasurement::default();
    let mut z = DofVec::zeros();
    z[2] = 1e-3; // table 1 measured 1 mm up from tick 5 on, table 2 at rest
    raised.lvdt = matrices.to_actuators(&z);
    for k in 0..n {
        let first = if k >= 5 { raised } else { rest };
        ctl.tick(k, &[first, rest], &mut commands);
        let c = ctl.sync_correction(0)[2];
        if k < 5 {
            assert_eq!(c, 0.0, "tick {k}: no difference, no correction");
        } else {
            // Table 1 is above table 2, so its correction pulls it down (sign convention of
            // eq 15 / Fig. 9, control/sync.rs), from the tick the difference is measured on.
            assert!(c < 0.0, "tick {k}: correction {c} for table 1 above table 2");
            assert_eq!(ctl.sync_correction(1)[2], -c, "tick {k}: opposite signs");
        }
    }
}

/// The observer must not fight the sync law (the paper's Fig. 11 note): the sync correction is
/// added to the loop reference after the tracking chain, and the table's answer to it is taken
/// out of the measurement the observer sees, through the identified closed loop `G` of the
/// chain (here eq 43's G_d). Closed form: two tables that answer the correction exactly as `G`
/// predicts (measured pose = a fixed offset of table 1 + `G s_i`) give every tracking chain the
/// same input as two tables with the same offset and no sync law at all, so the loop references
/// after the chains (`tracked_reference`) agree sample for sample.
#[test]
fn the_observer_does_not_see_the_tables_answer_to_the_sync_correction() {
    use shaketable::Block;
    use shaketable::control::closed_loop::FeedForward;
    use shaketable::control::dob::{DobParams, QFilterKind};
    use shaketable::dsp::tf::TfFilter;

    let ts = 1e-3;
    let (base, sync) = paper_loops(ts);
    let matrices = base.matrices.clone();
    let g = shaketable::paper::models::g_d();
    let mut tracked = [false; 6];
    tracked[2] = true;
    let tracking = |observer: bool| TrackingSetup {
        feedforward: FeedForward::Preview,
        observer: observer.then(|| DobParams::try_new(48.0, QFilterKind::Eq37, ts, 0).unwrap()),
        models: vec![std::array::from_fn(|j| (j == 2).then(|| g.clone())); 2],
        tracked,
        ..TrackingSetup::default()
    };
    let n = 400;
    let reference: Vec<DofState> = (0..n)
        .map(|k| {
            let mut r = DofState::default();
            r.pos[2] = 1e-3 * (std::f64::consts::TAU * 5.0 * k as f64 * ts).sin();
            r
        })
        .collect();
    let offset = 0.2e-3;
    // Run the controller with the tables answering the correction through G (`follow`), or with
    // no sync law; returns the loop references of table 1 and 2 (z) and the largest correction.
    let play = |with_sync: bool, observer: bool| {
        let setup = ClosedLoopSetup {
            base: vec![base.clone(), base.clone()],
            sync: with_sync.then_some(sync),
            tracking: tracking(observer),
            period_s: ts,
        };
        let mut ctl = ClosedLoop::try_new(&setup, reference.clone()).unwrap();
        let mut answer = [TfFilter::new(&g).unwrap(), TfFilter::new(&g).unwrap()];
        let mut response = [0.0; 2];
        let mut commands = vec![TableCommand::default(); 2];
        let mut out = Vec::with_capacity(n);
        let mut largest: f64 = 0.0;
        for k in 0..n {
            let meas: Vec<TableMeasurement> = (0..2)
                .map(|i| {
                    let mut z = DofVec::zeros();
                    z[2] = if i == 0 { offset } else { 0.0 } + response[i];
                    TableMeasurement {
                        lvdt: matrices.to_actuators(&z),
                        ..TableMeasurement::default()
                    }
                })
                .collect();
            ctl.tick(k, &meas, &mut commands);
            for (i, r) in response.iter_mut().enumerate() {
                let s = ctl.sync_correction(i)[2];
                largest = largest.max(s.abs());
                *r = answer[i].step(s);
            }
            out.push([ctl.tracked_reference(0)[2], ctl.tracked_reference(1)[2]]);
        }
        (out, largest)
    };
    let (with_sync, largest) = play(true, true);
    let (without_sync, _) = play(false, true);
    assert!(largest > 1e-5, "the sync law acted: largest correction {largest}");
    for (k, (a, b)) in with_sync.iter().zip(&without_sync).enumerate() {
        for i in 0..2 {
            assert!(
                (a[i] - b[i]).abs() < 1e-12,
                "tick {k}, table {}: {} with the sync law, {} without",
                i + 1,
                a[i],
                b[i]
            );
        }
    }
}

/// The feedback zero is taken before the test starts: `ClosedLoop::hold` averages it with the
/// sync law off and the reference not started, and the first tick of the test already works in
/// the zeroed coordinates (a fixed measured difference between the tables at switch-on is the
/// specimen's mounting pose, not a sync error).
#[test]
fn the_feedback_zero_is_taken_in_a_hold_before_the_first_sample() {
    let ts = 1e-3;
    let mut base = BaseLoopParams::paper_defaults(ts);
    base.feedback_zero_samples = 10;
    let matrices = base.matrices.clone();
    let mut sync = SyncParams::paper_asmc();
    sync.period_s = ts;
    let setup = ClosedLoopSetup {
        base: vec![base.clone(), base],
        sync: Some(sync),
        tracking: TrackingSetup::default(),
        period_s: ts,
    };
    let mut ctl = ClosedLoop::try_new(&setup, vec![DofState::default(); 20]).unwrap();
    let mut commands = vec![TableCommand::default(); 2];
    let rest = TableMeasurement::default();
    let mut raised = TableMeasurement::default();
    let mut z = DofVec::zeros();
    z[2] = 50e-6; // table 1 stands 50 µm above table 2 when the hydraulics come on
    raised.lvdt = matrices.to_actuators(&z);
    let mut holds = 0;
    while ctl.zero_pending() {
        ctl.hold(&[raised, rest], &mut commands);
        holds += 1;
        assert_eq!(ctl.sync_correction(0)[2], 0.0, "hold {holds}: sync law off");
        assert!(
            commands[0].valve.amax() < 1e-12,
            "hold {holds}: held where it stands"
        );
    }
    assert_eq!(holds, 10);
    ctl.tick(0, &[raised, rest], &mut commands);
    assert!((ctl.base(0).feedback_origin()[2] - 50e-6).abs() < 1e-15);
    assert_eq!(
        ctl.sync_correction(0)[2],
        0.0,
        "no sync error in the zeroed coordinates"
    );
}
