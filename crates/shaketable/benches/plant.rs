//! Simulated seconds per wall-clock second of the default dual-table plant with specimen.
//! `cargo bench -p shaketable --features bench --bench plant`; one iteration = 1 simulated second (1000 periods).

use criterion::{Criterion, criterion_group, criterion_main};
use shaketable::Plant;
use shaketable::experiment::variant::ACTUATOR_P_GAIN;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::plant::{MultiTablePlant, PlantParams};

/// One simulated second of a 2 mm 5 Hz sine per actuator under the smoke-test P loop (its gain
/// is the stable one of `examples/plant-step.toml`: 20 grows a 29 Hz oscillation on the
/// Fig. 17 plant, which the plant state would carry from one iteration to the next).
fn one_second(plant: &mut MultiTablePlant, cmds: &mut [TableCommand], meas: &mut [TableMeasurement]) {
    for k in 0..1000 {
        let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
        for (c, m) in cmds.iter_mut().zip(meas.iter()) {
            for i in 0..8 {
                c.valve[i] = ACTUATOR_P_GAIN * (r - m.lvdt[i]);
            }
        }
        plant.step(cmds, meas).expect("plant step");
    }
}

fn bench(c: &mut Criterion) {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).expect("default params");
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    // The machine may be shared: report the median over 11 runs of one simulated second of the
    // wall-clock speed and of this thread's CPU time (/proc/thread-self/schedstat, first field
    // in ns), then criterion's own statistics.
    let cpu = || {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
            .map(|ns| ns * 1e-9)
    };
    one_second(&mut plant, &mut cmds, &mut meas);
    let (mut wall, mut busy) = (Vec::new(), Vec::new());
    for _ in 0..11 {
        let (start, cpu0) = (std::time::Instant::now(), cpu());
        one_second(&mut plant, &mut cmds, &mut meas);
        wall.push(1.0 / start.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (cpu0, cpu()) {
            busy.push(1.0 / (b - a));
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    eprintln!(
        "dual table + specimen: median {:.0}x real time (wall), min {:.0}x, max {:.0}x over 11 simulated s",
        median(&mut wall),
        wall[0],
        wall[wall.len() - 1]
    );
    if busy.len() == 11 {
        eprintln!(
            "dual table + specimen: median {:.0}x real time (CPU time of one core)",
            median(&mut busy)
        );
    }
    let mut group = c.benchmark_group("plant");
    group.sample_size(10);
    group.bench_function("dual_table_specimen_1s", |b| {
        b.iter(|| one_second(&mut plant, &mut cmds, &mut meas))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
