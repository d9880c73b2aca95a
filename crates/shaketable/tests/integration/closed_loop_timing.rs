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

#[test]
fn the_sync_correction_answers_a_measured_difference_on_the_same_tick() {
    let ts = 1e-3;
    let base = BaseLoopParams::paper_defaults(ts);
    let matrices = base.matrices.clone();
    let mut sync = SyncParams::paper_asmc();
    sync.period = ts;
    let setup = ClosedLoopSetup {
        base: vec![base.clone(), base],
        sync: Some(sync),
        tracking: TrackingSetup::default(),
        ts,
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
