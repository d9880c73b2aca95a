//! Speed-ups of the plant must not change its results.
//!
//! Independent source: trajectories recorded from the scalar, per-actuator implementation of the
//! plant (without the structure-of-arrays layout and SIMD lanes; re-recorded with the stiffness
//! guard's accumulator-node term, which refines the steps where the balance group sits at its gas
//! pre-charge: against a 64-sub-step run of this drive every channel is within 8 % of its range,
//! where the unguarded steps were 107 % off on table 2's accumulator), stored in
//! `tests/data/plant_reference/`: `params.toml` (the `PlantParams` of that recording, pinned so
//! that a recalibration of the defaults does not invalidate the reference) and `trajectory.csv`
//! (every 10 ms of a 0.5 s run, all 17 significant digits). The drive exercises both valve
//! directions of every actuator, the balance valves, the specimen coupling, the sensors (noise,
//! offsets, quantisation in the feedback) and the stuck-valve fault.
//!
//! Regenerate (only from code whose results are trusted, e.g. before a speed optimisation):
//! `cargo test -p shaketable --test plant_regression -- --ignored record_reference`.

use shaketable::Plant;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::{MultiTablePlant, PlantParams};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/plant_reference");
const DURATION_PERIODS: usize = 500;
const RECORD_EVERY: usize = 10;

/// Drive: per-actuator P loop on the LVDTs around 5/7 Hz sines with per-actuator phases and
/// amplitudes up to 4 mm (both valve directions), balance valves driven by a 3 Hz sine, and the
/// valve of table 1, actuator 2 stuck at 5 % opening from 0.3 s on.
fn run(params: PlantParams) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut plant = MultiTablePlant::try_new(params).expect("reference params are valid");
    let n = plant.num_tables();
    let mut cmds = vec![TableCommand::default(); n];
    let mut meas = vec![TableMeasurement::default(); n];
    let mut header = vec!["time".to_string()];
    for t in 0..n {
        for name in [
            "pose",
            "velocity",
            "acceleration",
            "extension",
            "piston_force",
            "spool",
            "pressure_a",
            "pressure_b",
            "balance_force",
            "balance_pressure",
        ] {
            let len = if name.starts_with("balance") {
                4
            } else if ["pose", "velocity", "acceleration"].contains(&name) {
                6
            } else {
                8
            };
            for i in 0..len {
                header.push(format!("t{t}_{name}_{i}"));
            }
        }
        header.push(format!("t{t}_accumulator_pressure"));
        for i in 0..8 {
            header.push(format!("t{t}_lvdt_{i}"));
        }
    }
    for i in 0..6 {
        header.push(format!("specimen_pose_{i}"));
    }
    header.push("refinements".into());
    let mut rows = Vec::new();
    for k in 0..DURATION_PERIODS {
        let time = k as f64 * 1e-3;
        if k == 300 {
            plant.set_valve_stuck(1, 2, Some(0.05)).expect("valid index");
        }
        for (t, (c, m)) in cmds.iter_mut().zip(meas.iter()).enumerate() {
            for i in 0..8 {
                let phase = 0.7 * i as f64 + 1.3 * t as f64;
                let f = if i % 2 == 0 { 5.0 } else { 7.0 };
                let amp = 1e-3 * (1.0 + (i % 4) as f64);
                let r = amp * (2.0 * std::f64::consts::PI * f * time + phase).sin();
                c.valve[i] = 20.0 * (r - m.lvdt[i]);
            }
            for j in 0..4 {
                c.balance_valve[j] = 0.02 * (2.0 * std::f64::consts::PI * 3.0 * time + j as f64).sin();
            }
        }
        plant.step(&cmds, &mut meas).expect("plant step");
        if (k + 1) % RECORD_EVERY == 0 {
            let mut row = vec![plant.time()];
            for (t, m) in meas.iter().enumerate() {
                let tr = plant.truth(t);
                row.extend(tr.pose.iter());
                row.extend(tr.velocity.iter());
                row.extend(tr.acceleration.iter());
                row.extend(tr.extension.iter());
                row.extend(tr.piston_force.iter());
                row.extend(tr.spool.iter());
                row.extend(tr.pressure_a.iter());
                row.extend(tr.pressure_b.iter());
                row.extend(tr.balance_force.iter());
                row.extend(tr.balance_pressure.iter());
                row.push(tr.accumulator_pressure);
                row.extend(m.lvdt.iter());
            }
            row.extend(
                plant
                    .specimen_pose(0)
                    .expect("default plant has a specimen")
                    .iter(),
            );
            row.push(plant.refinements() as f64);
            assert_eq!(row.len(), header.len());
            rows.push(row);
        }
    }
    (header, rows)
}

fn reference_params() -> PlantParams {
    let text = std::fs::read_to_string(format!("{DIR}/params.toml")).expect("reference params.toml");
    toml::from_str(&text).expect("reference params parse")
}

#[test]
#[ignore = "writes the reference files; run only on trusted (pre-speed-up) code"]
fn record_reference() {
    std::fs::create_dir_all(DIR).expect("create reference dir");
    let params = PlantParams::default();
    std::fs::write(
        format!("{DIR}/params.toml"),
        toml::to_string(&params).expect("serialise params"),
    )
    .expect("write params.toml");
    // Round-trip through the file so the recorded run uses exactly what the test will read.
    let (header, rows) = run(reference_params());
    let mut csv = header.join(",") + "\n";
    for row in rows {
        // `{:?}` prints the shortest string that parses back to the same f64.
        csv += &row.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",");
        csv += "\n";
    }
    std::fs::write(format!("{DIR}/trajectory.csv"), csv).expect("write trajectory.csv");
}

#[test]
fn half_second_of_the_dual_plant_matches_the_recorded_trajectories() {
    let text = std::fs::read_to_string(format!("{DIR}/trajectory.csv")).expect("reference trajectory.csv");
    let mut lines = text.lines();
    let ref_header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let reference: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    let (header, rows) = run(reference_params());
    assert_eq!(header, ref_header);
    assert_eq!(rows.len(), reference.len());
    // 1e-12 relative to each channel's largest magnitude over the run (channels that pass
    // through zero have no meaningful pointwise relative error).
    for c in 0..header.len() {
        let scale = reference.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        for (k, (got, want)) in rows.iter().zip(&reference).enumerate() {
            let err = (got[c] - want[c]).abs();
            assert!(
                err <= 1e-12 * scale,
                "{} at row {k}: {} vs reference {} (error {:.3e} of scale {:.3e})",
                header[c],
                got[c],
                want[c],
                err / scale.max(f64::MIN_POSITIVE),
                scale
            );
        }
    }
}
