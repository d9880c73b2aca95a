//! `shaketable run`: a scenario on the simulated plant, every controller variant on the same
//! reference, with metrics (text or JSON), all channels as CSV, plots and a Markdown report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use shaketable::experiment::params_file::ObserverChoice;
use shaketable::experiment::procedure::{ScenarioRuns, run_variants};
use shaketable::experiment::rig::TestRig;

use crate::jobs::JobsArg;
use crate::output::{Format, VariantsTripped, ensure_writable_dir, print_json};
use crate::progress;
use crate::report;
use crate::rig_args::RigArgs;
use crate::scenario_io::{LoadedScenario, OverrideFlags, Overrides, load};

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

/// Whether the offline run is supervised by the interlocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Supervision {
    /// Interlocks with the scenario's limits (`[interlock]`, the paper's by default), 2 s
    /// ramp-down.
    Interlocks,
    /// The bare loop: nothing stops a diverging variant (simulation only).
    None,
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
        scn.interlock,
        supervision == Supervision::Interlocks,
        false,
    )?;
    run_scenario_on(scn, &*rig, quiet)
}

/// Tell on stderr which DOB variants run with their observer left out.
pub fn note_observers_left_out(scn: &LoadedScenario) {
    for v in &scn.variants {
        if v.observer == Some(ObserverChoice::LeftOut) {
            eprintln!(
                "variant `{}`: observer left out (the parameter file's observer check found no f_q with a stable observer loop for this inverse form; set tracking.f_q_hz to force one)",
                v.name()
            );
        }
    }
}

/// Run every variant of a loaded scenario on `rig` ([`run_variants`]) with a progress bar.
pub fn run_scenario_on(scn: &LoadedScenario, rig: &dyn TestRig, quiet: bool) -> anyhow::Result<ScenarioRuns> {
    note_observers_left_out(scn);
    let n = scn.reference.len();
    let bar = progress::bar((n * scn.variants.len()) as u64, &scn.spec.name, quiet);
    let tick = |_: usize| bar.inc(1000);
    let runs = run_variants(scn, rig, &tick);
    bar.finish_and_clear();
    Ok(runs?)
}

/// Run `shaketable run`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        anyhow::bail!("--format: run prints text or json (the CSV files are written to --out)");
    }
    let pool = args.jobs.pool()?;
    let overrides = Overrides {
        tables: args.rig.rig_file_tables()?,
        ..args.overrides.overrides()
    };
    let mut scn = load(&args.scenario, &overrides)?;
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
    let rig = args
        .rig
        .open(&scn.plant, scn.interlock, !args.no_interlocks, false)?;
    let ScenarioRuns { runs, not_run } = pool.install(|| run_scenario_on(&scn, &*rig, args.quiet))?;
    let wall = start.elapsed().as_secs_f64();
    if !args.no_csv {
        for r in &runs {
            report::write_recording_csv(&out.join(format!("{}.csv", report::slug(&r.name))), &r.recording)?;
        }
    }
    let doc = report::json::report_of(&scn, &runs, &not_run, wall);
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
