//! Benchmarks: response spectrum of El Centro over 300 periods, and a Welch FRF of 60 s at 1 kHz.
//! Run: `cargo bench -p shaketable --features bench --bench analysis`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use shaketable::analysis::frf::WelchFrf;
use shaketable::analysis::spectrum::{log_spaced, response_spectrum};
use shaketable::dsp::filter::{BandType, Butterworth, sosfilt};
use shaketable::signals::record::parse_record;

fn spectrum(c: &mut Criterion) {
    let text = include_str!("../tests/data/analysis_elcentro.dat");
    let rec = parse_record(text, "analysis_elcentro.dat", None).unwrap();
    let acc = rec.accel_ms2();
    let periods = log_spaced(0.03, 3.0, 300);
    c.bench_function("response_spectrum_elcentro_300_periods", |b| {
        b.iter(|| response_spectrum(black_box(&acc), rec.dt, black_box(&periods), 0.05).unwrap())
    });
}

fn frf(c: &mut Criterion) {
    let fs = 1000.0;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f64> = (0..60_000).map(|_| StandardNormal.sample(&mut rng)).collect();
    let lp = Butterworth::design(4, BandType::LowPass { cutoff_hz: 50.0 }, fs).unwrap();
    let y = sosfilt(&lp.sections, &x);
    let mut welch = WelchFrf::new(1024, fs).unwrap();
    c.bench_function("welch_h1_60s_at_1khz_nperseg_1024", |b| {
        b.iter(|| welch.estimate(black_box(&x), black_box(&y)).unwrap())
    });
}

criterion_group!(benches, spectrum, frf);
criterion_main!(benches);
