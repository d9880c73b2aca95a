//! Benchmarks: frame encode/decode of a dual-table frame, one interlock check of two tables.
//! Run: `cargo bench -p shaketable-rt --features bench --bench rt`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use shaketable::control::interlock::{
    DofState, Interlock, InterlockInput, InterlockParams, LinkFlags, TimingFlags,
};
use shaketable::io::MEASUREMENT_CHANNELS;
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::types::{ActVec, BalanceVec};
use shaketable_rt::protocol::{self, FrameHeader, FrameKind};

fn frames(c: &mut Criterion) {
    let payload: Vec<f64> = (0..2 * MEASUREMENT_CHANNELS).map(|i| i as f64 * 0.37).collect();
    let header = FrameHeader {
        kind: FrameKind::Measurement,
        num_tables: 2,
        session: 0,
        sequence: 12345,
        timestamp_ns: 1,
        status: 0,
    };
    let mut bytes = Vec::with_capacity(1024);
    c.bench_function("encode dual-table measurement frame (620 B)", |b| {
        b.iter(|| protocol::encode(black_box(&header), black_box(&payload), &mut bytes).unwrap())
    });
    protocol::encode(&header, &payload, &mut bytes).unwrap();
    let mut out = vec![0.0; payload.len()];
    c.bench_function("decode dual-table measurement frame (620 B)", |b| {
        b.iter(|| protocol::decode_into(black_box(&bytes), 2, &mut out).unwrap())
    });
}

fn interlock(c: &mut Criterion) {
    let mut il = Interlock::new(InterlockParams::paper_defaults(1e-3), 2).unwrap();
    let mut m = [TableMeasurement {
        pressure_a: ActVec::repeat(12.5e6),
        pressure_b: ActVec::repeat(12.5e6),
        balance_pressure: BalanceVec::repeat(1.56e6),
        ..Default::default()
    }; 2];
    let cmd = [TableCommand::default(); 2];
    let dof = [DofState::default(); 2];
    let mut k = 0u64;
    c.bench_function("interlock check, two tables, all limits", |b| {
        b.iter(|| {
            k += 1;
            m[0].lvdt[0] = (k % 100) as f64 * 1e-6;
            let input = InterlockInput {
                time_s: k as f64 * 1e-3,
                measurements: &m,
                commands: &cmd,
                dof: &dof,
                link: LinkFlags::default(),
                timing: TimingFlags::default(),
            };
            black_box(il.check(black_box(&input)).unwrap())
        })
    });
}

criterion_group!(benches, frames, interlock);
criterion_main!(benches);
