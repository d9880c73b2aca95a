//! Run the plant benchmark's scenario (dual table + specimen, per-actuator P loop on a 5 Hz
//! sine, as `benches/plant.rs`) for N simulated seconds, for instruction counts:
//! `cargo build --release -p shaketable --features examples --example plant_speed &&
//!  valgrind --tool=cachegrind --cache-sim=no target/release/examples/plant_speed 15`
//! (or `perf stat -e instructions`). Prints the wall-time speed and a checksum of the final state.

use shaketable::Plant;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::{MultiTablePlant, PlantParams};

fn main() {
    let seconds: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let mut params = PlantParams::default();
    if std::env::var_os("NOMINAL_TABLES").is_some() {
        // The plant without the Fig. 17 table differences (the one the speed-ups were measured on).
        params.spreads.tables = shaketable::plant::spreads::TableDifferences::NONE;
    }
    let mut plant = MultiTablePlant::try_new(params).expect("default params");
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    let start = std::time::Instant::now();
    for k in 0..seconds * 1000 {
        let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
        for (c, m) in cmds.iter_mut().zip(meas.iter()) {
            for i in 0..8 {
                c.valve[i] = shaketable::experiment::variant::ACTUATOR_P_GAIN * (r - m.lvdt[i]);
            }
        }
        plant.step(&cmds, &mut meas).expect("plant step");
    }
    let wall = start.elapsed().as_secs_f64();
    let tr = plant.truth(1);
    println!(
        "{seconds} simulated s in {wall:.3} s wall: {:.0}x real time; z1 = {:?}, p_a = {:?}",
        seconds as f64 / wall,
        tr.pose[2],
        tr.pressure_a[5]
    );
}
