//! Table 5 / Fig. 18 on the simulated plant: every variant of a sync scenario, Table 4's gains
//! (or a parameter file's), sync error rms / max in mm.
//!
//! `cargo run --release -p shaketable --features examples --example sync_results -- examples/paper-sync-random.toml [params.toml]`
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::scenario::{ResolvedScenario, ScenarioInputs, ScenarioSpec};
use shaketable::experiment::sync_tuning::SyncExperiment;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let spec = ScenarioSpec::from_toml(&std::fs::read_to_string(&args[1])?)?;
    let params: ControllerParamsFile = match args.get(2).filter(|a| a.ends_with(".toml")) {
        Some(p) => toml::from_str(&std::fs::read_to_string(p)?)?,
        None => ControllerParamsFile::default(),
    };
    let resolve = |duration_s: Option<f64>| {
        let mut spec = spec.clone();
        spec.duration_s = duration_s.unwrap_or(spec.duration_s);
        let inputs = ScenarioInputs {
            params: params.clone(),
            ..ScenarioInputs::default()
        };
        ResolvedScenario::resolve(spec, inputs)
    };
    let exp = SyncExperiment::on_simulated_plant(&resolve(None)?)?;
    println!("| variant | sync rms z (mm) | sync max z (mm) | tracking rms z t1 / t2 (mm) |");
    for v in &spec.variants {
        let t0 = std::time::Instant::now();
        let (_, m) = exp.run_variant(v, &params)?;
        println!(
            "| {} | {:.4} | {:.4} | {:.4} / {:.4} |  ({:.1?})",
            v.name,
            m.sync.rms.z * 1e3,
            m.sync.max.z * 1e3,
            m.tracking[0].rms.z * 1e3,
            m.tracking[1].rms.z * 1e3,
            t0.elapsed()
        );
    }
    if args.iter().any(|a| a == "scan") {
        use shaketable::experiment::params_file::SyncGains;
        use shaketable::experiment::scenario::SyncLaw;
        let short = SyncExperiment::on_simulated_plant(&resolve(Some(3.0))?)?;
        let base = short.baseline()?;
        println!("baseline dofs {:?}", base.sync);
        println!(
            "baseline: rms {:.4} mm tracking {:.4} cost {:.3e}",
            base.sync_rms * 1e3,
            base.tracking_rms * 1e3,
            base.cost
        );
        for lambda in [60.0, 125.0, 250.0, 500.0] {
            for k in [0.5, 2.0, 6.4] {
                let g = SyncGains {
                    k: Some(k),
                    beta: Some(0.0),
                    lambda: Some(lambda),
                    ..Default::default()
                };
                let e = short.evaluate(SyncLaw::Smc, &g, Some(&base))?;
                println!("  rms per dof {:?}", e.sync.rms);
                println!(
                    "lambda {lambda} k {k}: rms {:.4} max {:.4} track {:.4} hf {:.2e} sat {:.3} div {} cost {:.3e}",
                    e.sync_rms * 1e3,
                    e.sync_max * 1e3,
                    e.tracking_rms * 1e3,
                    e.correction_hf_rms,
                    e.saturation_fraction,
                    e.diverged,
                    e.cost
                );
            }
        }
    }
    if args.iter().any(|a| a == "tune") {
        use shaketable::experiment::scenario::SyncLaw;
        use shaketable::experiment::sync_tuning::{TuningSettings, tune_manual, tune_optimize};
        let short = SyncExperiment::on_simulated_plant(&resolve(Some(3.0))?)?;
        let base = short.baseline()?;
        println!(
            "baseline: rms {:.4} mm cost {:.3e}",
            base.sync_rms * 1e3,
            base.cost
        );
        let s = TuningSettings::default();
        for law in [SyncLaw::Smc, SyncLaw::Asmc] {
            let t0 = std::time::Instant::now();
            let m = tune_manual(&short, law, &base, &s, &mut |_| {})?;
            println!(
                "{law:?} manual: {:?} -> rms {:.4} max {:.4} hf {:.2e} sat {:.3} ({} runs, {:.1?})",
                m.gains,
                m.tuned.sync_rms * 1e3,
                m.tuned.sync_max * 1e3,
                m.tuned.correction_hf_rms,
                m.tuned.saturation_fraction,
                m.evaluations,
                t0.elapsed()
            );
            let o = tune_optimize(&short, law, &m.gains, &base, &s, &mut |_| {})?;
            println!(
                "{law:?} optimized: {:?} -> rms {:.4} max {:.4} hf {:.2e} ({} runs, {:.1?})",
                o.gains,
                o.tuned.sync_rms * 1e3,
                o.tuned.sync_max * 1e3,
                o.tuned.correction_hf_rms,
                o.evaluations,
                t0.elapsed()
            );
        }
    }
    Ok(())
}
