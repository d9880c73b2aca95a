//! Benchmark: reading a 60 000-row, 3-column CSV (`t,u,y` at 1 kHz, every value in full
//! round-trip precision, like the file `tools/golden/frf_speed.py` writes for `frf`).
//! Run: `cargo bench -p shaketable-cli --features bench --bench csv_parse`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

#[allow(dead_code, unused_imports)] // the bench uses the reader only (and builds without its tests)
#[path = "../src/csv/mod.rs"]
mod csv;
// The reader checks a file's size against the memory limit.
#[allow(dead_code, unused_imports)]
#[path = "../src/limits.rs"]
mod limits;

use csv::Table;

/// Seeded white noise `u` through the 2nd-order IIR of frf_speed.py (pole radius 0.97 at 50 Hz).
fn table_text(rows: usize) -> String {
    let (r, th) = (0.97_f64, 2.0 * std::f64::consts::PI * 50.0 / 1000.0);
    let (a1, a2) = (-2.0 * r * th.cos(), r * r);
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let (mut u1, mut u2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
    let mut text = String::from("t,u,y\n");
    for i in 0..rows {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let u = (s >> 11) as f64 / (1u64 << 53) as f64 * 3.4 - 1.7;
        let y = 0.2 * u + 0.1 * u1 - 0.05 * u2 - a1 * y1 - a2 * y2;
        (u2, u1, y2, y1) = (u1, u, y1, y);
        text.push_str(&format!("{},{u},{y}\n", i as f64 / 1000.0));
    }
    text
}

fn parse(c: &mut Criterion) {
    let text = table_text(60_000);
    let path = std::env::temp_dir().join(format!("shaketable-bench-{}.csv", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let mut group = c.benchmark_group("csv");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.bench_function("parse_60000_rows_3_columns", |b| {
        b.iter(|| Table::parse(black_box(&text), "bench.csv").unwrap())
    });
    group.bench_function("read_file_60000_rows_3_columns", |b| {
        b.iter(|| Table::read(black_box(&path)).unwrap())
    });
    group.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, parse);
criterion_main!(benches);
