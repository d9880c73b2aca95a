//! Synchronization on the simulated dual table (paper section 4.2, Table 5): short random runs of
//! the full Fig. 9 controller, built with `experiment::variant::setup_for` exactly as `run` does.
//!
//! Independent sources: the no-sync run of the same plant and reference is the reference value
//! for every ratio (direction of Table 5: SMC and ASMC below none); the tuning routine is
//! checked against the zero-gain run it starts from; the file round-trip against the gains put in.

use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::scenario::{ScenarioSpec, SyncLaw};
use shaketable::experiment::sync_tuning::{
    SyncExperiment, TuningSettings, asmc_fair_start, store, tune_manual, tune_optimize,
};
use shaketable::experiment::variant::resolve_sync;

/// The paper's random scenario (+-1 mm, 0.1-30 Hz z), cut to 2.5 s (0.5 s settling left out).
fn short_random() -> SyncExperiment {
    let text = include_str!("../../../../examples/paper-sync-random.toml");
    let mut spec = ScenarioSpec::from_toml(text).unwrap();
    spec.settle_s = 0.5;
    spec.duration_s = 2.5;
    let scn = shaketable::experiment::scenario::ResolvedScenario::resolve(spec, Default::default()).unwrap();
    SyncExperiment::on_simulated_plant(&scn).unwrap()
}

#[test]
fn tuned_smc_and_asmc_beat_none_and_asmc_does_not_lose_to_smc() {
    let exp = short_random();
    let none = exp.baseline().unwrap();
    assert!(!none.diverged && none.sync_rms > 1e-6, "{none:?}");
    let settings = TuningSettings {
        max_evaluations: 30,
        ..TuningSettings::default()
    };
    let mut rms = Vec::new();
    let mut smc_gains = None;
    for law in [SyncLaw::Smc, SyncLaw::Asmc] {
        // ASMC's search starts at SMC's optimum (eps = 0 is the classical law, eq 17), so the
        // comparison asks whether the adaptive terms buy anything on top.
        let start = match smc_gains {
            // tau is unused while eps = 0; 0.5 puts the optimizer mid-range.
            Some(g) => shaketable::experiment::params_file::SyncGains { tau: Some(0.5), ..g },
            None => {
                tune_manual(&exp, law, &none, &settings, &mut |_| {})
                    .unwrap()
                    .gains
            }
        };
        let tuned = tune_optimize(&exp, law, &start, &none, &settings, &mut |_| {}).unwrap();
        smc_gains.get_or_insert(tuned.gains);
        eprintln!(
            "{law:?}: {:?} -> rms {:.4} mm (none {:.4} mm)",
            tuned.gains,
            tuned.tuned.sync_rms * 1e3,
            none.sync_rms * 1e3
        );
        assert!(!tuned.tuned.diverged);
        // Robustness (the cost's broadband probe, 0.1-100 Hz): the synchronized pair may not
        // be worse than the unsynchronized one on it. Reference: the probe run of the same
        // plant without sync control; the optimum sits on that constraint, so 5 % covers the
        // penalty's soft edge (measured: SMC 0.0316, ASMC 0.0293 vs none 0.0328 mm).
        assert!(
            tuned.tuned.probe_sync_rms < 1.05 * none.probe_sync_rms,
            "{law:?}: probe {:.4} mm vs none {:.4} mm",
            tuned.tuned.probe_sync_rms * 1e3,
            none.probe_sync_rms * 1e3
        );
        rms.push(tuned.tuned.sync_rms);
    }
    let (smc, asmc) = (rms[0], rms[1]);
    // Table 5's direction, as far as this plant allows (docs/sync-results.md: the loop the law
    // closes has 2.2 ms of excess delay, so no robust linear feedback gets below ~0.2 of none; the
    // 8 s / 150-run tuning reaches 0.40-0.45): both laws at least 10 % below none.
    assert!(smc < 0.9 * none.sync_rms, "SMC {smc} vs none {}", none.sync_rms);
    assert!(
        asmc < 0.9 * none.sync_rms,
        "ASMC {asmc} vs none {}",
        none.sync_rms
    );
    // ASMC's law contains the classical one (eps = 0 selects it, and the manual procedure starts
    // there): tuned by the same procedure it must not lose to SMC by more than 2 %.
    assert!(asmc < 1.02 * smc, "ASMC {asmc} vs SMC {smc}");
    // The adaptive start tune-sync gives ASMC (SMC's optimum mapped into eq 19, equal to eq 17 at
    // a matching |σ|): it has eps > 0, runs without being rejected and is still well below none
    // (reference: the no-sync run of the same plant).
    let (start, at_start) = asmc_fair_start(&exp, &smc_gains.unwrap(), &none)
        .unwrap()
        .expect("at least one adaptive start runs");
    eprintln!(
        "adaptive start {start:?} -> rms {:.4} mm",
        at_start.sync_rms * 1e3
    );
    assert!(start.eps.unwrap() > 0.0 && !at_start.diverged);
    assert!(at_start.sync_rms < 0.9 * none.sync_rms, "{at_start:?}");
}

#[test]
fn tuning_from_zero_reduces_the_error_and_table_4_is_worse_than_none_on_this_plant() {
    let exp = short_random();
    let none = exp.baseline().unwrap();
    let settings = TuningSettings {
        max_evaluations: 40,
        ..TuningSettings::default()
    };
    // Every reaching gain stated: the law has no default for them (tau is unused at eps = 0).
    let zero = shaketable::experiment::params_file::SyncGains {
        k: Some(0.0),
        beta: Some(0.0),
        eps: Some(0.0),
        tau: Some(0.5),
        ..Default::default()
    };
    let at_zero = exp.evaluate(SyncLaw::Asmc, &zero, Some(&none)).unwrap();
    // Zero gains are no control: exactly the no-sync run.
    assert_eq!(at_zero.sync_rms, none.sync_rms);
    // The paper's procedure from zero, then the optimizer from its result.
    let manual = tune_manual(&exp, SyncLaw::Asmc, &none, &settings, &mut |_| {}).unwrap();
    let tuned = tune_optimize(&exp, SyncLaw::Asmc, &manual.gains, &none, &settings, &mut |_| {}).unwrap();
    assert!(tuned.tuned.cost <= manual.tuned.cost);
    assert!(
        tuned.tuned.cost < at_zero.cost && tuned.tuned.sync_rms < 0.97 * none.sync_rms,
        "{tuned:?}"
    );
    // Table 4's gains (k = 8.6 in 0.1 mm per mm) on the default 10 Hz filtered surface make the
    // sync error worse than no control on this plant (docs/sync-results.md), worse than tuned.
    let table4 = exp
        .evaluate(SyncLaw::Asmc, &shaketable::paper::table4::PAPER_ASMC, Some(&none))
        .unwrap();
    assert!(table4.diverged || table4.sync_rms > none.sync_rms, "{table4:?}");
    assert!(table4.cost > tuned.tuned.cost);
}

#[test]
fn tuned_gains_round_trip_through_the_parameter_file_into_the_controller() {
    let exp = short_random();
    let none = exp.baseline().unwrap();
    let settings = TuningSettings {
        max_evaluations: 6,
        ..TuningSettings::default()
    };
    let start = shaketable::experiment::params_file::SyncGains {
        k: Some(0.01),
        beta: Some(0.002),
        eps: Some(0.01),
        tau: Some(0.5),
        ..Default::default()
    };
    let tuned = tune_optimize(&exp, SyncLaw::Asmc, &start, &none, &settings, &mut |_| {}).unwrap();
    let mut file = ControllerParamsFile::default();
    store(&mut file, &tuned);
    let text = toml::to_string(&file).unwrap();
    let back: ControllerParamsFile = toml::from_str(&text).unwrap();
    assert_eq!(back, file);
    let variant = exp.variant(
        "ASMC",
        shaketable::experiment::scenario::SyncGains {
            law: SyncLaw::Asmc,
            ..Default::default()
        },
    );
    let p = resolve_sync(&variant, &back, 1e-3, [false; 6]).unwrap().unwrap();
    assert_eq!(p.k[2], tuned.gains.k.unwrap());
    assert_eq!(p.eps[4], tuned.gains.eps.unwrap());
    assert_eq!(p.lambda[0], tuned.gains.lambda.unwrap());
    // Running from the file reproduces the tuned run exactly (same plant seed, same law).
    let (_, m) = exp.run_variant(&variant, &back).unwrap();
    assert_eq!(m.sync.rms.z, tuned.tuned.sync.rms.z);
}

#[test]
fn integral_action_removes_the_mean_sync_offset_the_reaching_law_leaves() {
    // The tuned ASMC (examples/sync-params.toml) holds the tables at rest for 4 s with an x
    // reference of zero: the surface's double zero lambda = 4.1 rad/s leaves almost no
    // proportional action, so the measured sync offset of x stays where the installation and the
    // sensor noise put it (measured: 4.5 um mean over the last 2 s). The integral action at 4 Hz
    // (control::sync, "Integral action") must drive the measured offset of the last 2 s to a
    // small part of it (measured: 0.08 um). Reference value: the same run without the integral.
    use shaketable::control::dof_state::DofState;
    use shaketable::control::reference_samples::ReferenceSamples;
    use shaketable::experiment::rig::{RigTest, SimulatedRig, TestRig};
    use shaketable::experiment::scenario::{SyncGains, VariantSpec};
    use shaketable::experiment::variant::setup_for;
    use shaketable::types::DofVec;

    let file: ControllerParamsFile =
        toml::from_str(include_str!("../../../../examples/sync-params.toml")).unwrap();
    let mut plant = shaketable::plant::PlantParams {
        seed: 3,
        ..Default::default()
    };
    plant.balance.initial_charge = shaketable::plant::balance::InitialBalanceCharge::StaticLoad;
    let rig = SimulatedRig::new(plant).unwrap();
    let reference = ReferenceSamples::from(&vec![DofState::at_rest(DofVec::zeros()); 4000][..]);
    let mut tracked = [false; 6];
    tracked[0] = true;
    let mean_offset = |integral_hz: Option<f64>| {
        let spec = VariantSpec {
            name: "ASMC".into(),
            base: Default::default(),
            sync: SyncGains {
                law: SyncLaw::Asmc,
                integral_hz,
                ..Default::default()
            },
            tracking: Default::default(),
        };
        let setup = setup_for(&spec, &file, rig.tables(), tracked).unwrap();
        let run = rig.play(RigTest::new(&setup, &reference, 0)).unwrap();
        let (t1, t2) = (
            &run.recording.tables[0].measured,
            &run.recording.tables[1].measured,
        );
        let last = 2000..t1.len();
        last.clone().map(|k| t2[k][0] - t1[k][0]).sum::<f64>() / last.len() as f64
    };
    let without = mean_offset(None);
    let with = mean_offset(Some(4.0));
    eprintln!("measured x sync offset: {without:e} m without, {with:e} m with the integral");
    assert!(
        without.abs() > 3e-7,
        "the case needs an offset to remove: {without:e}"
    );
    assert!(with.abs() < 0.2 * without.abs(), "{with:e} vs {without:e}");
}
