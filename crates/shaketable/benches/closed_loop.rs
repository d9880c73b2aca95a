//! The whole closed loop, set-up included: one run of `examples/paper-sync-random.toml`'s
//! variants on the simulated dual table with the tuned gains of `examples/sync-params.toml`
//! (gain design from the plant's description, plant construction, controller build, 2 s at
//! 1 kHz under the Fig. 9 controller, recording, metrics).
//! `cargo bench -p shaketable --features bench --bench closed_loop`
//!
//! Criterion's time per iteration over 2 simulated seconds gives the real-time factor of one core:
//! `x real time = 2 s / time`.

use criterion::{Criterion, criterion_group, criterion_main};
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::scenario::{ResolvedScenario, ScenarioInputs, ScenarioSpec, SyncGains, SyncLaw};
use shaketable::experiment::sync_tuning::SyncExperiment;

const SIMULATED_S: f64 = 2.0;

fn bench(c: &mut Criterion) {
    let mut spec =
        ScenarioSpec::from_toml(include_str!("../../../examples/paper-sync-random.toml")).expect("scenario");
    spec.duration_s = SIMULATED_S;
    let params: ControllerParamsFile =
        toml::from_str(include_str!("../../../examples/sync-params.toml")).expect("parameter file");
    let inputs = ScenarioInputs {
        params: params.clone(),
        ..ScenarioInputs::default()
    };
    let scn = ResolvedScenario::resolve(spec, inputs).expect("scenario");
    let exp = SyncExperiment::on_simulated_plant(&scn).expect("experiment");
    let mut group = c.benchmark_group("closed loop, 2 s simulated, set-up included");
    group.sample_size(20);
    for (name, law) in [("none", SyncLaw::None), ("ASMC", SyncLaw::Asmc)] {
        let variant = exp.variant(
            name,
            SyncGains {
                law,
                ..Default::default()
            },
        );
        group.bench_function(name, |b| {
            b.iter(|| exp.run_variant(&variant, &params).expect("run"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
