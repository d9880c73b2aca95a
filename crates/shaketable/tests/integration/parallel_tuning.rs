//! The sync tuning routines give the same result on any number of threads: the optimizer's
//! batches (initial simplex, shrink steps), the scenario run and probe of each candidate and the
//! ASMC starts run in parallel, and their results are taken in the sequential order. Reference:
//! the same call on a one-thread pool, where every batch runs one point after the other.

use shaketable::experiment::params_file::SyncGains;
use shaketable::experiment::scenario::{ScenarioSpec, SyncLaw};
use shaketable::experiment::sync_tuning::{SyncExperiment, TuningSettings, asmc_fair_start, tune_optimize};

/// The paper's random scenario cut to 1.5 s (0.5 s settling left out).
fn short_random() -> SyncExperiment {
    let text = include_str!("../../../../examples/paper-sync-random.toml");
    let mut spec = ScenarioSpec::from_toml(text).unwrap();
    spec.settle_s = 0.5;
    spec.duration_s = 1.5;
    let scn = shaketable::experiment::scenario::ResolvedScenario::resolve(spec, Default::default()).unwrap();
    SyncExperiment::on_simulated_plant(&scn).unwrap()
}

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn the_optimizer_and_the_asmc_starts_do_not_depend_on_the_thread_count() {
    let exp = short_random();
    let baseline = exp.baseline().unwrap();
    let settings = TuningSettings {
        max_evaluations: 12,
        ..TuningSettings::default()
    };
    // A start in the tuned region (examples/sync-params.toml's order of magnitude).
    let start = SyncGains {
        k: Some(0.01),
        beta: Some(0.01),
        lambda: Some(3.0),
        filter_hz: Some(15.0),
        ..SyncGains::default()
    };
    let tune = |threads| {
        on_threads(threads, || {
            let mut counts = Vec::new();
            let smc = tune_optimize(&exp, SyncLaw::Smc, &start, &baseline, &settings, &mut |n| {
                counts.push(n)
            })
            .unwrap();
            let asmc = asmc_fair_start(&exp, &smc.gains, &baseline).unwrap();
            // Debug prints every f64 in its shortest round-trip form: equal strings, equal bits
            // (NaN included, which `==` would not accept).
            (format!("{smc:?}"), format!("{asmc:?}"), counts)
        })
    };
    let (smc_1, asmc_1, counts_1) = tune(1);
    let (smc_2, asmc_2, counts_2) = tune(2);
    assert_eq!(smc_1, smc_2);
    assert_eq!(asmc_1, asmc_2);
    // The progress callback sees the evaluations in order, the start not counted twice.
    assert_eq!(counts_1, counts_2);
    assert_eq!(counts_1.first(), Some(&2));
    assert!(counts_1.windows(2).all(|w| w[1] == w[0] + 1), "{counts_1:?}");
    assert!(smc_1.contains("evaluations: "), "{smc_1}");
}
