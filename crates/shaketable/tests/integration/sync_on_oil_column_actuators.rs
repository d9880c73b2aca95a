//! Fig. 9 wired from the library's blocks on a small stand-in plant: two tables whose vertical
//! actuators are valve-driven integrators behind an oil column,
//! `v'' = w_h^2 (Kq u - v) - 2 zeta w_h v'` (w_h = 2 pi 30 Hz, zeta = 0.1), table 2's valves 20 %
//! weaker than table 1's. A 2 mm 12 Hz z sine (the paper's Fig. 18 reference) is tracked with no
//! sync control, Table 4's SMC and Table 4's ASMC (our defaults for lambda, units, layer).
//!
//! This is not the paper's plant (that is the `plant` module's job); it checks that the sync law,
//! its sign and its default scaling close a stable loop that reduces the sync error, and that the
//! pieces (estimator, TVC with acceleration feedback, sync) work together.
//! Run with `--nocapture` to print the numbers quoted in docs/control.md.

use shaketable::control::base::{BaseLoop, BaseLoopParams};
use shaketable::control::dof_state::DofState;
use shaketable::control::sync::{SyncController, SyncParams};
use shaketable::io::TableMeasurement;
use shaketable::types::{ActVec, DofVec};
use std::f64::consts::TAU;

const TS: f64 = 1e-3;
const OIL_COLUMN_HZ: f64 = 30.0;
const OIL_COLUMN_DAMPING: f64 = 0.1;
const SUBSTEPS: usize = 20;
/// Vertical Kq = 250 L/min / 75.40 cm^2 (tvc.rs), table 2's valves 20 % weaker.
const KQ: [f64; 2] = [0.5526, 0.5526 * 0.8];

/// RMS and maximum z sync error (mm) after a 1 s settling time.
fn sync_error_mm(sync: Option<SyncParams>) -> (f64, f64) {
    let params = BaseLoopParams::paper_defaults(TS);
    let mut tables = [
        BaseLoop::try_new(params.clone()).unwrap(),
        BaseLoop::try_new(params.clone()).unwrap(),
    ];
    let mut sync = sync.map(|p| SyncController::try_new(p, 2).unwrap());
    let mut meas = [TableMeasurement::default(); 2];
    let mut vel = [ActVec::zeros(); 2];
    let mut acc = [ActVec::zeros(); 2];
    let mut corrections = [DofVec::zeros(); 2];
    let (mut sum2, mut max, mut n) = (0.0f64, 0.0f64, 0);
    let (wh, h) = (TAU * OIL_COLUMN_HZ, TS / SUBSTEPS as f64);
    let w = TAU * 12.0;
    for k in 0..3000 {
        let t = k as f64 * TS;
        let mut r = DofState::default();
        r.pos[2] = 2e-3 * (w * t).sin();
        r.vel[2] = 2e-3 * w * (w * t).cos();
        r.acc[2] = -2e-3 * w * w * (w * t).sin();
        if let Some(s) = sync.as_mut() {
            let states = [*tables[0].dof_state(), *tables[1].dof_state()];
            s.step(&states, &mut corrections).unwrap();
        }
        for i in 0..2 {
            let cmd = tables[i].step(&r, &corrections[i], &meas[i]);
            let mut v_cmd = cmd.valve * KQ[i];
            // Horizontal actuators held (this bench exercises z only).
            for a in 0..4 {
                v_cmd[a] = 0.0;
            }
            for _ in 0..SUBSTEPS {
                acc[i] += ((v_cmd - vel[i]) * (wh * wh) - acc[i] * (2.0 * OIL_COLUMN_DAMPING * wh)) * h;
                vel[i] += acc[i] * h;
                meas[i].lvdt += vel[i] * h;
            }
            meas[i].accel = acc[i];
        }
        let m = &params.matrices;
        let e = m.to_dof(&meas[1].lvdt)[2] - m.to_dof(&meas[0].lvdt)[2];
        if k >= 1000 {
            sum2 += e * e;
            max = max.max(e.abs());
            n += 1;
        }
    }
    ((sum2 / n as f64).sqrt() * 1e3, max * 1e3)
}

#[test]
fn smc_and_asmc_reduce_the_sync_error_of_a_12_hz_sine() {
    let none = sync_error_mm(None);
    // Table 4's gains on the unfiltered surface (the paper's static map of eq 19): on this ideal
    // bench the surface's lead is what closes the loop at 12 Hz; the physics plant needs the
    // filter (docs/sync-results.md).
    let unfiltered = |mut p: SyncParams| {
        p.filter = None;
        p
    };
    let smc = sync_error_mm(Some(unfiltered(SyncParams::paper_smc())));
    let asmc = sync_error_mm(Some(unfiltered(SyncParams::paper_asmc())));
    println!("z sync error, rms/max mm: none {none:.4?}  smc {smc:.4?}  asmc {asmc:.4?}");
    // Without sync the two loops differ by the 20 % valve mismatch: a sizeable error.
    assert!(none.1 > 0.2, "bench must produce a sync error: {none:?}");
    // Both laws must close a stable loop and cut the error (rms and max) by at least 3x.
    for (name, e) in [("smc", smc), ("asmc", asmc)] {
        assert!(
            e.0 < none.0 / 3.0 && e.1 < none.1 / 3.0,
            "{name}: {e:?} vs none {none:?}"
        );
    }
}

/// The scaling sweep quoted in `control/sync.rs` and docs/control.md (prints only).
#[test]
#[ignore = "prints a parameter sweep; run with --ignored --nocapture"]
fn sweep_of_lambda_output_unit_and_boundary_layer() {
    use shaketable::control::sync::Switching;
    let none = sync_error_mm(None);
    println!("none: rms/max {none:.4?} mm");
    for width in [0.1, 1.0] {
        for output_unit in [1e-3, 3e-4, 1e-4] {
            for lambda_hz in [20.0, 50.0, 100.0] {
                let set = |mut p: SyncParams| {
                    p.lambda = DofVec::repeat(TAU * lambda_hz);
                    p.output_unit = DofVec::repeat(output_unit);
                    p.switching = Switching::BoundaryLayer { width };
                    p
                };
                let smc = sync_error_mm(Some(set(SyncParams::paper_smc())));
                let asmc = sync_error_mm(Some(set(SyncParams::paper_asmc())));
                println!(
                    "phi {width:<4} output_unit {:.1} mm lambda {lambda_hz:>5} Hz: smc {smc:.4?} asmc {asmc:.4?}",
                    output_unit * 1e3
                );
            }
        }
    }
}
