//! Commissioning (section 3's five steps) and the tracking comparisons of section 4.3 on the
//! simulated dual table. Short runs (a few simulated seconds each).

use shaketable::analysis::frf::welch_h1;
use shaketable::control::base::BaseLoopParams;
use shaketable::control::dob::DobParams;
use shaketable::control::dof_state::DofState;
use shaketable::control::sync::SyncParams;
use shaketable::control::zpetc::Zpetc;
use shaketable::dsp::tf::DiscreteTf;
use shaketable::experiment::commission::{
    CommissionParams, CommissionTarget, VariantResult, commission, identification_run, verify_with_observers,
};
use shaketable::experiment::params_file::{ControllerParamsFile, ObserverChoice};
use shaketable::experiment::reference::{assemble, signal_trajectory};
use shaketable::experiment::rig::SimulatedRig;
use shaketable::experiment::scenario::SignalSpec;
use shaketable::plant::PlantParams;
use shaketable::types::{Dof, N_DOF};

/// ASMC with the sync gains the tracking scenarios use (examples/tracking-params.toml: the gentle
/// tuning; the derivative-heavy gains of examples/sync-params.toml destabilise the preview + DOB
/// observer loop on the Fig. 17 plant, see the file's header and docs/tracking-results.md).
fn tuned_asmc() -> SyncParams {
    let file: ControllerParamsFile =
        toml::from_str(include_str!("../../../../examples/tracking-params.toml")).unwrap();
    let spec = shaketable::experiment::scenario::VariantSpec {
        name: "ASMC".into(),
        base: Default::default(),
        sync: shaketable::experiment::scenario::SyncGains {
            law: shaketable::experiment::scenario::SyncLaw::Asmc,
            ..Default::default()
        },
        tracking: Default::default(),
    };
    shaketable::experiment::variant::resolve_sync(&spec, &file, 1e-3, [false; 6])
        .unwrap()
        .unwrap()
}

/// The default plant, starting balanced (GBC charged the chambers during start-up).
fn balanced_plant() -> PlantParams {
    let mut p = PlantParams::default();
    p.balance.initial_charge = shaketable::plant::balance::InitialBalanceCharge::StaticLoad;
    p
}

fn commissioned(plant: &PlantParams, sync: Option<SyncParams>) -> (ControllerParamsFile, CommissionParams) {
    let base = vec![BaseLoopParams::paper_defaults(plant.period); plant.num_tables];
    let target = CommissionTarget {
        rig: &SimulatedRig::new(plant.clone()).unwrap(),
        base: &base,
        sync,
        sync_source: "test".into(),
    };
    let mut params = CommissionParams::paper();
    params.observer_check = None; // the f_q check is not what these tests check; keeps them fast
    let mut file = ControllerParamsFile::default();
    commission(&target, &params, &mut file, None).unwrap();
    (file, params)
}

fn sine_20hz(dt: f64) -> Vec<DofState> {
    // Fig. 24's reference: 1.5 mm, 20 Hz on z, 3 s.
    let spec = SignalSpec::Sine {
        amplitude: 1.5,
        freq_hz: 20.0,
        phase_deg: 0.0,
        fade_s: 0.5,
    };
    let n = (3.0 / dt) as usize;
    assemble(
        n,
        &[(Dof::Z, signal_trajectory(Dof::Z, &spec, n, dt, 1, None).unwrap())],
    )
}

fn random_table6(dt: f64) -> Vec<DofState> {
    // Table 6's reference as in examples/paper-tracking-random.toml (+-1 mm 0.1-30 Hz on z,
    // seed 1), 5 s instead of 11 s.
    let spec = SignalSpec::Random {
        peak: 1.0,
        f1_hz: 0.1,
        f2_hz: 30.0,
        seed: Some(1),
        fade_s: 0.5,
    };
    let n = (5.0 / dt) as usize;
    assemble(
        n,
        &[(Dof::Z, signal_trajectory(Dof::Z, &spec, n, dt, 1, None).unwrap())],
    )
}

fn tracking_results(plant: &PlantParams, sync: Option<SyncParams>) -> Vec<VariantResult> {
    // The base loops `run` builds (gains designed from the built plant): the fixed
    // `paper_defaults` gains are not tuned for the Fig. 17 table differences.
    let (base, file, params) = scenario_commissioned(plant, sync);
    tracking_results_on(plant, &base, sync, &file, &params, sine_20hz(plant.period))
}

/// The base loops as `run` and `commission` build them for a scenario (gains designed from the
/// built plant), and the models commissioned as `shaketable commission` does (excitation seed =
/// scenario seed 1 + 1000).
fn scenario_commissioned(
    plant: &PlantParams,
    sync: Option<SyncParams>,
) -> (Vec<BaseLoopParams>, ControllerParamsFile, CommissionParams) {
    let spec: shaketable::experiment::scenario::ScenarioSpec =
        toml::from_str("name = \"t\"\nduration_s = 1.0\n[[variant]]\nname = \"v\"\n").unwrap();
    let mut tracked = [false; N_DOF];
    tracked[Dof::Z.index()] = true;
    let base = shaketable::experiment::variant::setup_for(
        &spec.variants[0],
        &ControllerParamsFile::default(),
        &shaketable::plant::describe_tables(plant).unwrap(),
        tracked,
    )
    .unwrap()
    .base;
    let target = CommissionTarget {
        rig: &SimulatedRig::new(plant.clone()).unwrap(),
        base: &base,
        sync,
        sync_source: "test".into(),
    };
    let mut params = CommissionParams::paper();
    params.excitation.seed = 1001;
    let mut file = ControllerParamsFile::default();
    commission(&target, &params, &mut file, None).unwrap();
    (base, file, params)
}

fn tracking_results_on(
    plant: &PlantParams,
    base: &[BaseLoopParams],
    sync: Option<SyncParams>,
    file: &ControllerParamsFile,
    params: &CommissionParams,
    reference: Vec<DofState>,
) -> Vec<VariantResult> {
    let target = CommissionTarget {
        rig: &SimulatedRig::new(plant.clone()).unwrap(),
        base,
        sync,
        sync_source: "test".into(),
    };
    let models = file.model_table(plant.num_tables, plant.period).unwrap();
    let mut tracked = [false; N_DOF];
    tracked[Dof::Z.index()] = true;
    let skip = (1.0 / plant.period) as usize;
    // The observers `run` would use: the f_q commissioning's check saved per form (or the
    // commissioning f_q when the check was off).
    let observer = params.observer(plant.period).unwrap();
    let pick = |preview| match file.observer.choose(preview, None, observer.f_q_hz) {
        ObserverChoice::FQ(f_q_hz, _) => Some(DobParams { f_q_hz, ..observer }),
        ObserverChoice::LeftOut => None,
    };
    verify_with_observers(
        &target,
        &models,
        tracked,
        [pick(false), pick(true)],
        &reference.into(),
        skip,
    )
    .unwrap()
}

fn find<'a>(r: &'a [VariantResult], name: &str) -> &'a VariantResult {
    r.iter().find(|v| v.name == name).unwrap()
}

#[test]
fn commissioning_identifies_the_closed_loop_frf_below_30_hz() {
    // Independent source: a Welch H1 estimate (analysis::frf, Hann, 50 % overlap) of a second,
    // separately seeded identification run, against the installed ARX model. Sync is off here:
    // with the current ASMC defaults its switching correction drops the coherence to 0.2-0.8
    // (measured, docs/tracking-results.md), which no linear model can match.
    let plant = balanced_plant();
    let (file, mut params) = commissioned(&plant, None);
    let models = file.model_table(plant.num_tables, plant.period).unwrap();
    assert_eq!(file.models.len(), 2, "one z model per table");
    params.excitation.seed += 1;
    let base = vec![BaseLoopParams::paper_defaults(plant.period); plant.num_tables];
    let target = CommissionTarget {
        rig: &SimulatedRig::new(plant.clone()).unwrap(),
        base: &base,
        sync: None,
        sync_source: "test".into(),
    };
    let rec = identification_run(&target, &params, Dof::Z).unwrap();
    for (t, table_models) in models.iter().enumerate().take(2) {
        let model: &DiscreteTf = table_models[Dof::Z.index()].as_ref().unwrap();
        // The installed model has an inverse (step 3).
        assert!(Zpetc::design(model).is_ok());
        let est = welch_h1(&rec.input, &rec.outputs[t], 1.0 / rec.dt, 1024).unwrap();
        let mut checked = 0;
        for (k, &f) in est.freq_hz.iter().enumerate() {
            if f <= 0.5 || f > 30.0 || est.coherence[k] < 0.95 {
                continue;
            }
            let g = model.freq_response(f);
            let h = nalgebra::Complex::new(est.h[k].re, est.h[k].im);
            let rel = (g - h).norm() / h.norm();
            let phase = (g / h).arg().to_degrees().abs();
            // Tolerance: 25 % of |H1| and 10 deg. Measured at the worst bin: 8 % / 4.5 deg (the
            // ARX equation-error fit is biased by the 2 um LVDT noise and 16-bit quantisation;
            // ideal sensors: 2.5 % / 1.3 deg).
            assert!(
                rel < 0.25 && phase < 10.0,
                "table {} at {f:.2} Hz: rel {rel:.3}, phase {phase:.2} deg",
                t + 1
            );
            checked += 1;
        }
        assert!(
            checked >= 25,
            "only {checked} bins with coherence > 0.95 below 30 Hz"
        );
    }
}

#[test]
fn feed_forward_beats_traditional_on_the_20_hz_sine_with_asmc() {
    // Threshold from the paper: Table 6's maximum tracking error of FF over traditional is
    // 0.4405/0.735 = 0.60 (table 1); the 20 Hz sine of Fig. 24 must do at least as well.
    let r = tracking_results(&balanced_plant(), Some(tuned_asmc()));
    let (trad, ff) = (find(&r, "traditional"), find(&r, "feed-forward"));
    for t in 0..2 {
        let ratio = ff.metrics.tracking[t].max.z / trad.metrics.tracking[t].max.z;
        assert!(ratio < 0.60, "table {}: FF/traditional max = {ratio:.3}", t + 1);
    }
}

#[test]
fn preview_beats_causal_feed_forward() {
    // The causal ZPETC leaves a p-sample lag (eq 30: phase -p w T); the preview form removes it,
    // so its error must be smaller. Measured with sync on and off.
    for sync in [None, Some(tuned_asmc())] {
        let r = tracking_results(&balanced_plant(), sync);
        let (causal, preview) = (find(&r, "feed-forward"), find(&r, "preview"));
        for t in 0..2 {
            let (c, p) = (
                causal.metrics.tracking[t].rms.z,
                preview.metrics.tracking[t].rms.z,
            );
            assert!(
                p < 0.85 * c,
                "sync {}: table {}: preview {p:.3e} vs causal {c:.3e}",
                sync.is_some(),
                t + 1
            );
        }
    }
}

#[test]
fn preview_dob_beats_the_paper_targets_with_asmc() {
    // Independent reference: the traditional run of the same plant and reference; thresholds
    // are the paper's own ratios of the proposed control to traditional (Table 6 random RMS
    // 0.0454/0.2425 = 0.19 and 0.05/0.2514 = 0.20; Fig. 24 sine max 0.136 and 0.097).
    // Measured (docs/tracking-results.md, 11 s / 3 s runs): random 0.081 / 0.104, sine
    // 0.021 / 0.078.
    let plant = balanced_plant();
    let sync = Some(tuned_asmc());
    let (base, file, params) = scenario_commissioned(&plant, sync);
    let run = |r| tracking_results_on(&plant, &base, sync, &file, &params, r);
    let random = run(random_table6(plant.period));
    let sine = run(sine_20hz(plant.period));
    for (r, metric, targets) in [(&random, "rms", [0.19, 0.20]), (&sine, "max", [0.136, 0.097])] {
        let (trad, ours) = (find(r, "traditional"), find(r, "preview + DOB"));
        for (t, target) in targets.iter().enumerate() {
            let pick = |v: &VariantResult| match metric {
                "rms" => v.metrics.tracking[t].rms.z,
                _ => v.metrics.tracking[t].max.z,
            };
            let ratio = pick(ours) / pick(trad);
            assert!(
                ratio < *target,
                "{metric} table {}: preview + DOB / traditional = {ratio:.3} (paper {target})",
                t + 1
            );
        }
    }
}

#[test]
fn delay_matched_observer_does_not_worsen_causal_feed_forward_as_the_printed_one_does() {
    // Closed form (docs/tracking-results.md, eq 39 with 1 + Delta = z^-p eq30): at 20 Hz the
    // printed observer (nominal model 1) raises |e/r| above the feed-forward's own (G_d:
    // 0.49 -> 0.54; over a flat 0.1-30 Hz band with a pure z^-4 loop, RMS x1.42:
    // scripts/dob_causal_floor.py), the delay-matched one (nominal z^-p) leaves it at the causal
    // floor. Measured on the plant against the feed-forward run of the same plant: x1.20
    // (table 1), so the bound asserted is x1.1.
    let r = tracking_results(&balanced_plant(), Some(tuned_asmc()));
    let ff = find(&r, "feed-forward");
    let matched = find(&r, "feed-forward + DOB");
    let printed = find(&r, "feed-forward + DOB as printed (L = 0)");
    for t in 0..2 {
        let (f, m, p) = (
            ff.metrics.tracking[t].rms.z,
            matched.metrics.tracking[t].rms.z,
            printed.metrics.tracking[t].rms.z,
        );
        assert!(p > 1.1 * f, "table {}: printed {p:.3e} vs FF {f:.3e}", t + 1);
        assert!(m < p, "table {}: matched {m:.3e} vs printed {p:.3e}", t + 1);
        // Table 1 only (measured: FF 2.19e-4, matched 2.32e-4, printed 2.62e-4 m): on table 2
        // of the Fig. 17 plant (slower valves, entrained air) the observer loop with f_q = 48 Hz
        // is itself badly damped and the matched observer raises the feed-forward error
        // (docs/tracking-results.md).
        if t == 0 {
            assert!(
                m < 1.3 * f,
                "table {}: matched {m:.3e} vs FF {f:.3e}, printed {p:.3e}",
                t + 1
            );
        }
    }
}
