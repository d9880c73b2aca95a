//! `shaketable tune-sync`: tune the SMC / ASMC synchronization gains (paper section 4.2,
//! Table 4) on the simulated plant with the scenario's reference, and save them to the
//! controller parameter file that `shaketable run` reads (`[sync.smc]`, `[sync.asmc]`).

use std::path::PathBuf;

use anyhow::Context;
use indicatif::ProgressBar;
use serde::Serialize;

use shaketable::experiment::params_file::{ControllerParamsFile, SyncGains};
use shaketable::experiment::scenario::SyncLaw;
use shaketable::experiment::sync_tuning::{
    SyncEvaluation, SyncExperiment, SyncTuningResult, TuningSettings, asmc_fair_start, store, tune_manual,
    tune_optimize,
};

use crate::jobs::JobsArg;
use crate::output::{Format, print_json, read_text};
use crate::progress;
use crate::scenario_io::{Overrides, load};

/// Which tuning routine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// The paper's procedure: every gain from zero, raised in turn while the error falls.
    Manual,
    /// The manual procedure, then Nelder-Mead in log-gain space from its result.
    Optimize,
}

/// Which law(s) to tune.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LawChoice {
    /// Classical SMC (eq 17).
    Smc,
    /// Adaptive reaching law (eqs 18-19).
    Asmc,
    /// Both, by the same procedure (a fair comparison).
    Both,
}

/// Arguments of `shaketable tune-sync`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML (its `[plant]`, reference and first variant's base loop are used).
    pub scenario: PathBuf,
    /// Tuning routine.
    #[arg(long, value_enum, default_value_t = Method::Optimize)]
    pub method: Method,
    /// Law(s) to tune.
    #[arg(long, value_enum, default_value_t = LawChoice::Both)]
    pub law: LawChoice,
    /// Parameter file to write the gains to (created, or updated: only its `[sync.smc]` /
    /// `[sync.asmc]` tables are replaced, its comments and other entries are kept).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Length of each tuning run, s, above 0 and at most 3600. Default: the scenario's
    /// `duration_s`. The scenario's settle_s is left out of the cost; the override is applied
    /// before the scenario is resolved, as `run --duration` does.
    #[arg(long, value_parser = crate::limits::positive_up_to(3600.0, "s"))]
    pub duration: Option<f64>,
    /// Closed-loop runs the optimizer may use per law, 1 to 100000.
    #[arg(long, default_value_t = 60, value_parser = crate::limits::int_in(1, 100_000))]
    pub max_evaluations: usize,
    /// Output format (text or json).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub rig: crate::rig_args::RigArgs,
}

#[derive(Debug, Serialize)]
struct LawReport {
    law: SyncLaw,
    method: &'static str,
    /// The result written to the file.
    result: SyncTuningResult,
    /// The manual procedure's result (the optimizer's start).
    manual: SyncTuningResult,
    /// Sync RMS with / without sync control.
    rms_ratio_to_none: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    scenario: String,
    duration_s: f64,
    baseline: SyncEvaluation,
    laws: Vec<LawReport>,
    out: Option<String>,
    /// Where the tests were played.
    rig: String,
}

/// Run `shaketable tune-sync`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: tune-sync prints text or json");
    }
    let pool = args.jobs.pool()?;
    // The gains are tuned with the models of the file they are written to (an empty one when
    // it does not exist yet), not the scenario's own parameter file.
    let mut file = match &args.out {
        Some(p) if p.exists() => crate::scenario_io::parse_toml::<ControllerParamsFile>(&read_text(p)?)
            .with_context(|| format!("invalid parameter file {}", p.display()))?,
        _ => ControllerParamsFile::default(),
    };
    let overrides = Overrides {
        duration_s: args.duration,
        params_file: Some(file.clone()),
        tables: args.rig.rig_file_tables()?,
        ..Overrides::default()
    };
    let scn = load(&args.scenario, &overrides)?;
    crate::scenario_io::refuse_table_drives(&scn, "tune-sync")?;
    let duration_s = scn.spec.duration_s;
    crate::scenario_io::check_run_memory(
        &format!("{}: a tuning run of {duration_s} s", scn.source),
        duration_s,
        &scn.plant,
        1,
        "use a shorter --duration",
    )?;
    let rig = args.rig.open(&scn.plant, scn.interlock, false, true)?;
    let exp = SyncExperiment::from_resolved(rig, &scn)
        .with_context(|| format!("scenario {}", args.scenario.display()))?;
    let settings = TuningSettings {
        max_evaluations: args.max_evaluations,
        ..TuningSettings::default()
    };
    let laws: &[SyncLaw] = match args.law {
        LawChoice::Smc => &[SyncLaw::Smc],
        LawChoice::Asmc => &[SyncLaw::Asmc],
        LawChoice::Both => &[SyncLaw::Smc, SyncLaw::Asmc],
    };
    let per_law = 30
        + if args.method == Method::Optimize {
            args.max_evaluations as u64 + 8
        } else {
            0
        };
    let bar = progress::bar(1 + per_law * laws.len() as u64, "tuning sync", args.quiet);
    let (baseline, reports) = pool.install(|| tune_laws(&args, &exp, &settings, laws, &mut file, &bar))?;
    bar.finish_and_clear();
    if let Some(p) = &args.out {
        crate::scenario_io::update_sync_gains(p, &file)?;
    }
    let report = Report {
        scenario: scn.spec.name.clone(),
        duration_s,
        baseline,
        laws: reports,
        out: args.out.as_ref().map(|p| p.display().to_string()),
        rig: args.rig.describe(true),
    };
    match args.format {
        Format::Json => print_json(&report),
        _ => {
            print_text(&report);
            Ok(())
        }
    }
}

/// The no-sync baseline and the tuning of each law of `laws` (in order), the gains stored in
/// `file`. The manual procedures of the laws are independent and run at once; the optimizer of
/// ASMC may start from SMC's result, so the laws' optimizations run one after the other.
fn tune_laws(
    args: &Args,
    exp: &SyncExperiment,
    settings: &TuningSettings,
    laws: &[SyncLaw],
    file: &mut ControllerParamsFile,
    bar: &ProgressBar,
) -> anyhow::Result<(SyncEvaluation, Vec<LawReport>)> {
    let baseline = exp.baseline()?;
    bar.inc(1);
    let manuals = shaketable::experiment::rig::map_tests(exp.rig(), laws, |&law| {
        tune_manual(exp, law, &baseline, settings, &mut |_| bar.inc(1))
    });
    let mut reports: Vec<LawReport> = Vec::new();
    for (&law, manual) in laws.iter().zip(manuals) {
        let manual = manual?;
        let (result, method) = match args.method {
            Method::Manual => (manual.clone(), "manual"),
            Method::Optimize => {
                // ASMC's law contains the classical one (eps = 0 selects eq 17): when SMC was
                // tuned first and did better than ASMC's manual result, ASMC's search starts at
                // SMC's optimum, so the comparison asks what the adaptive terms add on top.
                let smc = reports
                    .iter()
                    .find(|r| r.law == SyncLaw::Smc)
                    .filter(|smc| law == SyncLaw::Asmc && smc.result.tuned.cost < manual.tuned.cost);
                // The optimizer works in ln(eps) and cannot leave eps = 0 by itself: it starts
                // from SMC's optimum mapped into eq 19 (equal to eq 17 at a matching |σ|, the
                // best of a few), so the adaptive terms get a fair try.
                let start = match smc {
                    Some(smc) => match asmc_fair_start(exp, &smc.result.gains, &baseline)? {
                        Some((g, _)) => g,
                        None => SyncGains {
                            tau: Some(0.5),
                            ..smc.result.gains
                        },
                    },
                    None => manual.gains,
                };
                let mut o = tune_optimize(exp, law, &start, &baseline, settings, &mut |_| bar.inc(1))?;
                // Eq 19's family contains eq 17 (eps = 0): when the adaptive search ends worse
                // than SMC's optimum, ASMC keeps SMC's gains (reported as eps = 0).
                if let Some(smc) = smc
                    && smc.result.tuned.cost < o.tuned.cost
                {
                    if !args.quiet {
                        eprintln!(
                            "ASMC: the adaptive search (from eps {:.3e}) ended at eps {:.3e} tau {:.3}, sync rms {:.5} mm (cost {:.4e}), not better than SMC's {:.5} mm (cost {:.4e}): keeping eps = 0",
                            start.eps.unwrap_or(0.0),
                            o.gains.eps.unwrap_or(0.0),
                            o.gains.tau.unwrap_or(0.0),
                            o.tuned.sync_rms * 1e3,
                            o.tuned.cost,
                            smc.result.tuned.sync_rms * 1e3,
                            smc.result.tuned.cost
                        );
                    }
                    o = SyncTuningResult {
                        law,
                        gains: SyncGains {
                            tau: Some(0.5),
                            ..smc.result.gains
                        },
                        ..smc.result.clone()
                    };
                } else if smc.is_some() && !args.quiet {
                    eprintln!("ASMC: adaptive search from eps {:.3e}", start.eps.unwrap_or(0.0));
                }
                // The optimizer's start is the manual result, so it is never worse; keep the
                // better anyway in case the manual point was not re-evaluated identically.
                if o.tuned.cost <= manual.tuned.cost {
                    (o, "optimize")
                } else {
                    (manual.clone(), "manual")
                }
            }
        };
        store(file, &result);
        reports.push(LawReport {
            law,
            method,
            rms_ratio_to_none: result.tuned.sync_rms / baseline.sync_rms,
            result,
            manual,
        });
    }
    Ok((baseline, reports))
}

fn mm(x: f64) -> f64 {
    x * 1e3
}

fn print_text(r: &Report) {
    println!("scenario {} ({} s runs)", r.scenario, r.duration_s);
    println!(
        "no sync control: sync rms {:.4} mm, max {:.4} mm, tracking rms {:.4} mm, broadband probe sync rms {:.4} mm",
        mm(r.baseline.sync_rms),
        mm(r.baseline.sync_max),
        mm(r.baseline.tracking_rms),
        mm(r.baseline.probe_sync_rms)
    );
    for l in &r.laws {
        for (label, t) in [("manual", &l.manual), (l.method, &l.result)] {
            let g = &t.gains;
            let v = |x: Option<f64>| x.unwrap_or(0.0);
            println!(
                "{:?} {label:<8}: k {:.4} beta {:.4} eps {:.4} tau {:.3} lambda {:.1} -> sync rms {:.4} mm, max {:.4} mm, tracking rms {:.4} mm, probe {:.4} mm, {} runs",
                l.law,
                v(g.k),
                v(g.beta),
                v(g.eps),
                v(g.tau),
                v(g.lambda),
                mm(t.tuned.sync_rms),
                mm(t.tuned.sync_max),
                mm(t.tuned.tracking_rms),
                mm(t.tuned.probe_sync_rms),
                t.evaluations
            );
        }
        println!("{:?}: rms ratio to no sync {:.3}", l.law, l.rms_ratio_to_none);
    }
    if let Some(o) = &r.out {
        println!("gains written to {o}");
    }
}
