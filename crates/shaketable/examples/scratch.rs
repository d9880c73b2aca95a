use shaketable::control::base::BaseLoopParams;
use shaketable::control::dof_state::DofState;
use shaketable::experiment::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use shaketable::experiment::runner::run;
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::DofVec;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("both");
    let mut params = PlantParams::default();
    if case == "nospec" {
        params.specimens.clear();
    }
    if case == "one" {
        params.specimens.clear();
        params.num_tables = 1;
    }
    if args.iter().any(|a| a == "ideal") {
        params = params.ideal();
    }
    let dt = params.period;
    let nt = params.num_tables;
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    let mut bp = BaseLoopParams::paper_defaults(dt);
    if args.iter().any(|a| a == "noifs") {
        bp.ifs_enabled = false;
    }
    if args.iter().any(|a| a == "nogbc") {
        bp.gbc_enabled = false;
    }
    if args.iter().any(|a| a == "noka") {
        bp.tvc.ka = DofVec::zeros();
    }
    let setup = ClosedLoopSetup {
        base: vec![bp; nt],
        sync: None,
        tracking: TrackingSetup::default(),
        ts: dt,
    };
    let n = 3000;
    let reference: Vec<DofState> = (0..n).map(|_| DofState::at_rest(DofVec::zeros())).collect();
    let mut ctl = ClosedLoop::try_new(&setup, reference).unwrap();
    let t0 = std::time::Instant::now();
    let (rec, m) = run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
    eprintln!("wall {:?}", t0.elapsed());
    for k in (0..n).step_by(250) {
        let q = rec.tables[0].pose[k];
        eprintln!(
            "k {k} x {:.3e} y {:.3e} z {:.3e} rx {:.3e} ry {:.3e} rz {:.3e}",
            q[0], q[1], q[2], q[3], q[4], q[5]
        );
    }
    eprintln!("{:?}", m.forces);
}
