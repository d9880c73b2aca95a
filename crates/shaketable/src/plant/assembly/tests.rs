//! Unit tests of the assembly: the kept first-stage rates and the AVX2 build are bitwise the
//! full evaluation and the baseline build.

use super::*;
use crate::Plant;
use crate::types::BalanceVec;

/// 0.2 s of the default dual plant under a per-actuator P loop, with the AVX2 build of the
/// right-hand side on or off.
fn run(avx2: bool) -> Vec<TableTruth> {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    plant.model.avx2 = avx2;
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    for k in 0..200 {
        let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
        for (c, m) in cmds.iter_mut().zip(meas.iter()) {
            for i in 0..N_ACT {
                c.valve[i] = 20.0 * (r - m.lvdt[i]) * if i % 2 == 0 { 1.0 } else { -1.0 };
            }
            c.balance_valve[0] = 0.05 * r / 0.002;
        }
        plant.step(&cmds, &mut meas).unwrap();
    }
    (0..2).map(|t| *plant.truth(t)).collect()
}

#[test]
fn reusing_the_end_of_period_rates_is_bitwise_a_full_first_stage() {
    // Independent source: the same run with the first RK4 stage always evaluated in full
    // (`k1_current` cleared before every period). Balance valves driven, a valve stuck and
    // the supply changed mid-run (both must drop the kept rates).
    let run = |reuse: bool| {
        let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
        let mut cmds = vec![TableCommand::default(); 2];
        let mut meas = vec![TableMeasurement::default(); 2];
        let mut bits = Vec::new();
        for k in 0..300 {
            if k == 100 {
                plant.set_valve_stuck(1, 2, Some(0.05)).unwrap();
            }
            if k == 200 {
                plant.set_supply_pressure(0, 18e6).unwrap();
            }
            let r = 0.002 * (2.0 * std::f64::consts::PI * 7.0 * k as f64 * 1e-3).sin();
            for (c, m) in cmds.iter_mut().zip(meas.iter()) {
                for i in 0..N_ACT {
                    c.valve[i] = 10.0 * (r - m.lvdt[i]);
                }
                c.balance_valve = BalanceVec::from_element(0.3 * r / 0.002);
            }
            if !reuse {
                plant.k1_current = false;
            }
            plant.step(&cmds, &mut meas).unwrap();
            bits.extend(plant.state.iter().map(|v| v.to_bits()));
            for m in &meas {
                bits.extend(m.lvdt.iter().chain(m.accel.iter()).map(|v| v.to_bits()));
            }
        }
        bits
    };
    assert!(run(true) == run(false));
}

#[test]
fn avx2_and_baseline_builds_give_bitwise_equal_results() {
    // Independent source: the baseline (SSE2) build of the same right-hand side. On a CPU
    // without AVX2 both runs use the baseline build and the test is vacuous.
    let avx2 = avx2_detected();
    eprintln!("AVX2 detected: {avx2}");
    let (fast, base) = (run(avx2), run(false));
    for (a, b) in fast.iter().zip(&base) {
        let bits = |t: &TableTruth| {
            let mut v: Vec<u64> = Vec::new();
            for x in t
                .pose
                .iter()
                .chain(t.velocity.iter())
                .chain(t.acceleration.iter())
            {
                v.push(x.to_bits());
            }
            for x in t
                .pressure_a
                .iter()
                .chain(t.pressure_b.iter())
                .chain(t.spool.iter())
            {
                v.push(x.to_bits());
            }
            for x in t.balance_pressure.iter() {
                v.push(x.to_bits());
            }
            v.push(t.accumulator_pressure.to_bits());
            v
        };
        assert_eq!(bits(a), bits(b));
    }
}
