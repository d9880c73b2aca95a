//! `shaketable run`: a scenario on the simulated plant, every controller variant on the same
//! reference, with metrics (text or JSON), all channels as CSV, plots and a Markdown report.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use shaketable::experiment::iteration::{Acceptance, AxisMetrics, SyncMetrics, assess_against};
use shaketable::experiment::metrics::{DofErrorAccumulator, DofValues, TableTracking};
use shaketable::experiment::params_file::ObserverChoice;
use shaketable::experiment::recording::Recording;
use shaketable::experiment::rig::{RigTest, TestRig, map_tests};
use shaketable::experiment::runner::{RunError, RunMetrics};
use shaketable::experiment::supervised::TripReport;
use shaketable::experiment::variant::{observer_choice, setup_for};
use shaketable::types::DofVec;

use crate::jobs::JobsArg;
use crate::output::{Format, VariantsTripped, ensure_writable_dir, print_json};
use crate::progress;
use crate::report;
use crate::rig_args::RigArgs;
use crate::scenario_io::{LoadedScenario, OverrideFlags, load};

/// Arguments of `shaketable run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML): plant, reference, controller variants. See `examples/`.
    pub scenario: PathBuf,
    /// Output directory for the CSV of every channel, plots and `report.md`
    /// (default: `out/<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Output format of the metrics on stdout: text or json (md and csv are refused).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub overrides: OverrideFlags,
    /// Do not write the CSV files (metrics, plots and report only).
    #[arg(long)]
    pub no_csv: bool,
    /// Run without the safety interlocks (by default every variant runs supervised, as on the
    /// real table: a trip ramps the tables to rest and the metrics cover the samples before it).
    #[arg(long)]
    pub no_interlocks: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub jobs: JobsArg,
    #[command(flatten)]
    pub rig: RigArgs,
}

/// The JSON document printed by `run --format json` (a contract: add keys, rename none).
#[derive(Debug, Serialize)]
pub struct RunReport {
    pub scenario: String,
    /// The criteria of every variant's `acceptance` (null without a record reference).
    pub acceptance_criteria: Option<Acceptance>,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    /// Cores busy on average over the run: the variants' `wall_time_s` summed over the run's
    /// `wall_time_s` (3 variants on 2 threads: 1.5; one variant: 1).
    pub cores_busy: f64,
    /// Real-time factor of one core, set-up included: the simulated seconds of all variants (to
    /// the trip's rest for a tripped one) over the sum of their `wall_time_s`, i.e. variants x
    /// `simulated_time_s` / (`wall_time_s` x `cores_busy`) when none tripped. 0 without runs.
    pub real_time_per_core: f64,
    pub variants: Vec<VariantReport>,
    /// Variants that did not run (an operator's stop on a rig came before they started), in
    /// the scenario's order; empty when every variant ran.
    pub not_run: Vec<NotRunJson>,
}

/// A variant that did not run.
#[derive(Debug, Clone, Serialize)]
pub struct NotRunJson {
    pub name: String,
    /// Why: `stopped_by_operator`.
    pub reason: &'static str,
}

/// The variants of a scenario's run: those that ran (in the scenario's order) and those an
/// operator's stop on a rig kept from starting.
pub struct ScenarioRuns {
    pub runs: Vec<VariantRun>,
    /// Names of the variants not run, in the scenario's order.
    pub not_run: Vec<String>,
}

/// One variant's metrics.
#[derive(Debug, Serialize)]
pub struct VariantReport {
    pub name: String,
    #[serde(flatten)]
    pub metrics: RunMetrics,
    pub wall_time_s: f64,
    /// The interlock trip, if one ended the variant early (null otherwise).
    pub trip: Option<TripJson>,
    /// The disturbance observer of a DOB variant (null for variants without one).
    pub observer: Option<ObserverJson>,
    /// Largest predicted sync error |e + de/dt t_response| per DOF until the trip or the end,
    /// m and rad (the interlock's `sync_predicted_peak`: the margin kept to the sync limit;
    /// null without the interlocks).
    pub sync_predicted_max: Option<DofValues>,
    /// Acceptance of the record axes on every table, as `iterate` scores a drive (null without
    /// a record reference, for a tripped variant, or with a decimated recording).
    pub acceptance: Option<RunAcceptance>,
    /// Causal-inverse variants: the tracking error against the reference delayed by the
    /// inverse's lag, `z^-p r - y` (null for the other variants).
    pub tracking_delay_compensated: Option<DelayCompensated>,
}

/// How well a variant reproduced the scenario's records, per table and record axis.
#[derive(Debug, Clone, Serialize)]
pub struct RunAcceptance {
    /// Per table and axis: PSA errors, time-history errors, pass/fail.
    pub tables: Vec<AxisMetrics>,
    /// Sync error `q_2 - q_1` over the record axes (worst axis).
    pub sync: SyncMetrics,
    /// Every table and axis passed.
    pub accepted: bool,
}

/// The acceptance of `run` against the scenario's record references (None: no record, a trip,
/// or a decimated recording, whose spectra would not be those of the run).
fn acceptance_of(scn: &LoadedScenario, run: &VariantRun, criteria: &Acceptance) -> Option<RunAcceptance> {
    if scn.records.is_empty() || run.trip.is_some() || scn.record_every != 1 {
        return None;
    }
    let dofs: Vec<usize> = scn.records.iter().map(|(j, _)| *j).collect();
    let skip = (scn.spec.settle_s / scn.plant.period).round() as usize;
    let target = |k: usize, j: usize| scn.reference.pos_column(j).map_or(0.0, |c| c[k]);
    let (m, _) = assess_against(
        &run.recording,
        scn.reference.len(),
        &target,
        &dofs,
        1.0,
        skip,
        criteria,
        0,
    )
    .ok()?;
    Some(RunAcceptance {
        accepted: m.tables.iter().all(|t| t.passed),
        tables: m.tables,
        sync: m.sync,
    })
}

/// What a DOB variant's observer ran at.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ObserverJson {
    /// Q-filter frequency, Hz; null when the observer was left out.
    pub f_q_hz: Option<f64>,
    /// `scenario`, `commissioned` (the parameter file's checked f_q), `default` (48 Hz) or
    /// `left_out` (commissioning found no f_q with a stable observer loop).
    pub source: &'static str,
}

impl From<ObserverChoice> for ObserverJson {
    fn from(c: ObserverChoice) -> Self {
        Self {
            f_q_hz: c.f_q_hz(),
            source: c.source_name(),
        }
    }
}

/// A trip with its channel name.
#[derive(Debug, Clone, Serialize)]
pub struct TripJson {
    #[serde(flatten)]
    pub report: TripReport,
    /// Channel name, e.g. `lvdt.X2`.
    pub channel_name: String,
}

impl From<TripReport> for TripJson {
    fn from(report: TripReport) -> Self {
        Self {
            channel_name: report.trip.channel_name(),
            report,
        }
    }
}

/// Whether the offline run is supervised by the interlocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Supervision {
    /// Interlocks with the scenario's limits (`[interlock]`, the paper's by default), 2 s
    /// ramp-down.
    Interlocks,
    /// The bare loop: nothing stops a diverging variant (simulation only).
    None,
}

/// One variant's run: its recording and metrics.
pub struct VariantRun {
    pub name: String,
    pub recording: Recording,
    pub metrics: RunMetrics,
    pub wall_time_s: f64,
    /// The interlock trip, if any.
    pub trip: Option<TripReport>,
    /// Largest predicted sync error per DOF (None without the interlocks).
    pub sync_predicted_max: Option<DofValues>,
    /// A causal-inverse variant's tracking error against the reference delayed by the
    /// inverse's lag (None for the other variants).
    pub delay_compensated: Option<DelayCompensated>,
}

/// The tracking error `z^-p r - y` of a variant with the causal inverse (eq 25 leaves a lag of
/// p samples that no feedback removes and that response spectra do not see): per table, DOFs
/// with an inverse, samples from `max(skip, p)` to the trip or the end.
#[derive(Debug, Clone, Serialize)]
pub struct DelayCompensated {
    /// The lag p per table and DOF, samples (null where the DOF has no inverse).
    pub lag_samples: Vec<[Option<usize>; 6]>,
    /// RMS and maximum per table (m, rad; DOFs without an inverse 0).
    pub tracking: Vec<TableTracking>,
}

/// [`DelayCompensated`] of a played variant (None when no DOF has a causal inverse, or the
/// recording is decimated, or tables play their own drives).
pub(crate) fn delay_compensated(
    scn: &LoadedScenario,
    setup: &shaketable::control::closed_loop::ClosedLoopSetup,
    rec: &Recording,
    skip: usize,
    samples: usize,
) -> Option<DelayCompensated> {
    let lags = setup.tracking.causal_lags();
    if lags.iter().all(|t| t.iter().all(Option::is_none))
        || scn.record_every != 1
        || scn.table_offsets.is_some()
    {
        return None;
    }
    let tracking = lags
        .iter()
        .zip(&rec.tables)
        .enumerate()
        .map(|(i, (lag, table))| {
            let mut acc = DofErrorAccumulator::default();
            let first = lag.iter().flatten().fold(skip, |m, p| m.max(*p));
            for k in first..samples.min(table.pose.len()) {
                let e = DofVec::from_fn(|j, _| match lag[j] {
                    Some(p) => scn.reference.pos_column(j).map_or(0.0, |c| c[k - p]) - table.pose[k][j],
                    None => 0.0,
                });
                acc.push(&e);
            }
            let stats = acc.stats();
            TableTracking {
                table: i + 1,
                rms: stats.rms,
                max: stats.max,
            }
        })
        .collect();
    Some(DelayCompensated {
        lag_samples: lags,
        tracking,
    })
}

/// Run every variant of a loaded scenario on the simulated plant, all at once on the current
/// rayon pool (`run` installs one of `--jobs` threads): [`run_scenario_on`] on identical
/// simulated rigs.
pub fn run_scenario(
    scn: &LoadedScenario,
    supervision: Supervision,
    quiet: bool,
) -> anyhow::Result<ScenarioRuns> {
    let rig = RigArgs::default().open(
        &scn.plant,
        scn.spec.interlock.params(scn.plant.period),
        supervision == Supervision::Interlocks,
        false,
    )?;
    run_scenario_on(scn, &*rig, quiet)
}

/// Run every variant of a loaded scenario on `rig`; the results are in the scenario's order.
/// On identical simulated rigs the variants run at once, each on its own plant built from the
/// scenario's seed, so they do not depend on the thread count; on one rig one after the other.
/// A variant that fails (or panics) fails the whole, naming the first such variant. After an
/// operator's stop on a rig the variants completed and the one stopped (ramped down, with its
/// `operator_stop` trip) are kept and those not started are listed as not run.
pub fn run_scenario_on(scn: &LoadedScenario, rig: &dyn TestRig, quiet: bool) -> anyhow::Result<ScenarioRuns> {
    let n = scn.reference.len();
    let skip = (scn.spec.settle_s / scn.plant.period).round() as usize;
    let bar = progress::bar((n * scn.spec.variants.len()) as u64, &scn.spec.name, quiet);
    let tick = |_: usize| bar.inc(1000);
    let variants: Vec<usize> = (0..scn.spec.variants.len()).collect();
    let runs: Vec<anyhow::Result<Option<VariantRun>>> = map_tests(rig, &variants, |&v| {
        catch_unwind(AssertUnwindSafe(|| run_variant(scn, rig, v, skip, &tick))).unwrap_or_else(|_| {
            Err(anyhow::anyhow!(
                "variant `{}`: the simulation panicked",
                scn.spec.variants[v].name
            ))
        })
    });
    bar.finish_and_clear();
    let mut done = ScenarioRuns {
        runs: Vec::new(),
        not_run: Vec::new(),
    };
    for (run, spec) in runs.into_iter().zip(&scn.spec.variants) {
        match run? {
            Some(r) => done.runs.push(r),
            None => done.not_run.push(spec.name.clone()),
        }
    }
    Ok(done)
}

fn run_variant(
    scn: &LoadedScenario,
    rig: &dyn TestRig,
    v: usize,
    skip: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> anyhow::Result<Option<VariantRun>> {
    let spec = &scn.spec.variants[v];
    let start = Instant::now();
    if observer_choice(spec, &scn.params) == Some(ObserverChoice::LeftOut) {
        eprintln!(
            "variant `{}`: observer left out (the parameter file's observer check found no f_q with a stable observer loop for this inverse form; set tracking.f_q_hz to force one)",
            spec.name
        );
    }
    let setup = setup_for(spec, &scn.params, rig.tables(), scn.tracked)?;
    let played = rig.play(RigTest {
        record_every: scn.record_every,
        progress: Some(progress),
        table_offsets: scn.table_offsets.as_deref(),
        ..RigTest::new(&setup, &scn.reference, skip)
    });
    // The operator stopped the run before this variant started: nothing moved, no result.
    if matches!(played, Err(RunError::Stopped)) {
        return Ok(None);
    }
    let run = played.with_context(|| format!("variant `{}`", spec.name))?;
    let until = run.trip.as_ref().map_or(scn.reference.len(), |t| {
        ((t.trip.time_s / scn.plant.period) as usize).min(scn.reference.len())
    });
    let delay_compensated = delay_compensated(scn, &setup, &run.recording, skip, until);
    Ok(Some(VariantRun {
        delay_compensated,
        name: spec.name.clone(),
        recording: run.recording,
        metrics: run.metrics,
        wall_time_s: start.elapsed().as_secs_f64(),
        trip: run.trip,
        sync_predicted_max: run.sync_predicted_max,
    }))
}

/// Build the JSON report of a set of runs (`not_run`: names of the variants that did not run).
pub fn report_of(scn: &LoadedScenario, runs: &[VariantRun], not_run: &[String], wall: f64) -> RunReport {
    let criteria = Acceptance::default();
    let simulated = scn.reference.len() as f64 * scn.plant.period;
    let busy: f64 = runs.iter().map(|r| r.wall_time_s).sum();
    let simulated_all: f64 = runs
        .iter()
        .map(|r| {
            r.trip
                .as_ref()
                .map_or(simulated, |t| t.rest_time_s.unwrap_or(simulated).min(simulated))
        })
        .sum();
    RunReport {
        scenario: scn.spec.name.clone(),
        acceptance_criteria: (!scn.records.is_empty()).then(|| criteria.clone()),
        simulated_time_s: simulated,
        wall_time_s: wall,
        cores_busy: if wall > 0.0 { busy / wall } else { 0.0 },
        real_time_per_core: if busy > 0.0 { simulated_all / busy } else { 0.0 },
        variants: runs
            .iter()
            .map(|r| VariantReport {
                name: r.name.clone(),
                metrics: r.metrics.clone(),
                wall_time_s: r.wall_time_s,
                trip: r.trip.map(TripJson::from),
                observer: scn
                    .spec
                    .variants
                    .iter()
                    .find(|spec| spec.name == r.name)
                    .and_then(|spec| observer_choice(spec, &scn.params))
                    .map(ObserverJson::from),
                sync_predicted_max: r.sync_predicted_max,
                acceptance: acceptance_of(scn, r, &criteria),
                tracking_delay_compensated: r.delay_compensated.clone(),
            })
            .collect(),
        not_run: not_run
            .iter()
            .map(|name| NotRunJson {
                name: name.clone(),
                reason: "stopped_by_operator",
            })
            .collect(),
    }
}

/// Run `shaketable run`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: run prints text or json (the CSV files are written to --out)");
    }
    let pool = args.jobs.pool()?;
    let mut scn = load(&args.scenario, &args.overrides.overrides())?;
    args.overrides.apply_recording(&mut scn);
    // The reference is shared by the variants; each variant's recording is held, decimated to
    // `record_every`, until the CSV files are written.
    crate::limits::check_memory(
        &format!(
            "{}: {} variants of {} s",
            scn.source,
            scn.spec.variants.len(),
            scn.spec.duration_s
        ),
        crate::limits::runs_bytes(
            scn.reference.len() as f64,
            scn.plant.period,
            scn.plant.num_tables,
            scn.record_every,
            scn.spec.variants.len(),
        ),
        "use a shorter duration_s (or --duration), fewer variants or a larger --record-every",
    )?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scn.spec.name));
    // Before the simulation: an unwritable output directory must not cost the results.
    ensure_writable_dir(&out)?;
    let start = Instant::now();
    if args.no_interlocks && args.rig.is_sequential(false) {
        anyhow::bail!("--no-interlocks: a rig (--plant, --sequential) always runs under the interlock");
    }
    let rig = args.rig.open(
        &scn.plant,
        scn.spec.interlock.params(scn.plant.period),
        !args.no_interlocks,
        false,
    )?;
    let ScenarioRuns { runs, not_run } = pool.install(|| run_scenario_on(&scn, &*rig, args.quiet))?;
    let wall = start.elapsed().as_secs_f64();
    if !args.no_csv {
        for r in &runs {
            report::write_recording_csv(&out.join(format!("{}.csv", report::slug(&r.name))), &r.recording)?;
        }
    }
    let doc = report_of(&scn, &runs, &not_run, wall);
    report::write_run_report(&out, &scn, &runs, &doc)?;
    match args.format {
        Format::Json => print_json(&doc)?,
        _ => {
            print!("{}", report::metrics_text(&doc));
            println!("played on {}", args.rig.describe(false));
            println!("wrote {}", out.display());
        }
    }
    VariantsTripped::check_with_not_run(runs.iter().map(|r| (r.name.as_str(), r.trip.is_some())), &not_run)
}
