//! Validation of the assembled plant against closed forms (run with `cargo test -p shaketable --lib plant::`).

use super::*;
use crate::Plant;
use crate::types::{ActVec, N_ACT};

/// A plain per-actuator proportional displacement loop: `u_i = k (r_i - lvdt_i)`.
fn p_loop(
    plant: &mut MultiTablePlant,
    reference: &ActVec,
    gain: f64,
    periods: usize,
) -> Vec<TableMeasurement> {
    let n = plant.num_tables();
    let mut meas = vec![TableMeasurement::default(); n];
    let mut cmds = vec![TableCommand::default(); n];
    for _ in 0..periods {
        for t in 0..n {
            for i in 0..N_ACT {
                cmds[t].valve[i] = gain * (reference[i] - meas[t].lvdt[i]);
            }
        }
        plant.step(&cmds, &mut meas).unwrap();
    }
    meas
}

#[test]
fn smoke_dual_table_holds_still_under_a_position_loop() {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    let m = p_loop(&mut plant, &ActVec::zeros(), 20.0, 2000);
    for (t, mt) in m.iter().enumerate() {
        let tr = plant.truth(t);
        eprintln!(
            "table {t}: pose {:?}\n force {:?}\n bal {:?} acc {}",
            tr.pose, tr.piston_force, tr.balance_force, tr.accumulator_pressure
        );
        assert!(tr.pose.norm() < 1e-3);
        assert!(mt.is_finite());
    }
}
