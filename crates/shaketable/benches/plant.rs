//! Simulated seconds per wall-clock second of the default dual-table plant with specimen.
//! `cargo bench -p shaketable --bench plant`; one iteration = 1 simulated second (1000 periods).

use criterion::{Criterion, criterion_group, criterion_main};
use shaketable::Plant;
use shaketable::plant::{MultiTablePlant, PlantParams, TableCommand, TableMeasurement};

fn one_second(plant: &mut MultiTablePlant, cmds: &mut [TableCommand], meas: &mut [TableMeasurement]) {
    for k in 0..1000 {
        let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
        for (c, m) in cmds.iter_mut().zip(meas.iter()) {
            for i in 0..8 {
                c.valve[i] = 20.0 * (r - m.lvdt[i]);
            }
        }
        plant.step(cmds, meas).expect("plant step");
    }
}

fn bench(c: &mut Criterion) {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).expect("default params");
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    // The machine may be shared: report wall time and this thread's CPU time
    // (/proc/thread-self/schedstat, first field in ns) over 5 simulated seconds.
    let cpu = || {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
            .map(|ns| ns * 1e-9)
    };
    let (start, cpu0) = (std::time::Instant::now(), cpu());
    for _ in 0..5 {
        one_second(&mut plant, &mut cmds, &mut meas);
    }
    let wall = start.elapsed().as_secs_f64();
    match (cpu0, cpu()) {
        (Some(a), Some(b)) => eprintln!(
            "dual table + specimen: {:.0}x real time (wall), {:.0}x real time (CPU time of one core)",
            5.0 / wall,
            5.0 / (b - a)
        ),
        _ => eprintln!("dual table + specimen: {:.0}x real time (wall)", 5.0 / wall),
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
