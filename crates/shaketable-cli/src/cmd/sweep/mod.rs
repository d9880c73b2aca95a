//! `shaketable sweep`: a scenario over a grid or a random sample of plant and controller
//! parameters, every (sample, variant) run in parallel under the interlocks, keeping only the
//! metrics; writes `sweep.csv`, `sweep.json`, `sweep.md` and the sync-ratio plot.
//!
//! The controller of every variant is designed once, on the scenario's own plant (as a lab
//! designs from the drawing and the nominal specimen), and then meets every sample's plant:
//! the sweep shows how robust that tuning is. `--redesign` designs the base loop on each
//! sample's plant instead (as if every specimen were re-commissioned).

mod doc;
mod space;
mod write;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use rayon::prelude::*;
use shaketable::control::closed_loop::ClosedLoopSetup;
use shaketable::control::dof_state::DofState;
use shaketable::experiment::procedure::scenario_test;
use shaketable::experiment::rig::{RigSupervision, RigTest, SimulatedRig, TestRig};
use shaketable::experiment::runner::RunMetrics;
use shaketable::experiment::scenario::{ScenarioSpec, SyncLaw};
use shaketable::experiment::supervised::TripReport;
use shaketable::experiment::variant::setup_for;
use shaketable::plant::{PlantParams, describe_tables};
use shaketable::types::{ActVec, DofVec};

use crate::cmd::run::Supervision;
use crate::output::{Format, ensure_dir, print_json, read_text};
use crate::progress;
use crate::scenario_io::{LoadedScenario, Overrides, load};

use doc::{Ordered, RowDoc, SweepDoc, TripDoc, VariantDoc, VariantSummary};
use space::{GridParam, Param, RandomParam, Row, Space};

/// Random draws when `--samples` is not given (1 for a sweep of `--grid` alone).
pub const DEFAULT_SAMPLES: usize = 20;
/// Largest estimated memory of a sweep, bytes.
pub const MAX_MEMORY_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;

/// Arguments of `shaketable sweep`.
#[derive(Debug, clap::Args)]
#[command(after_help = space::params_help())]
pub struct Args {
    /// Scenario file (TOML), as for `run`: every variant runs on every sample.
    pub scenario: PathBuf,
    /// Output directory for `sweep.csv`, `sweep.json`, `sweep.md` and `sweep-sync-ratio.svg/.png`.
    #[arg(long)]
    pub out: PathBuf,
    /// Random draws (per grid point with --grid), at most 100000 rows in all. Default 20, or 1
    /// for a sweep of --grid alone.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the random draws (ChaCha8; draw i uses stream i) and base of the plant seeds:
    /// draw i runs with plant seed S + i, so spreads and noise vary too. Default: the
    /// scenario's plant seed (draw 0 is the scenario's plant). The reference keeps the
    /// scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// A parameter drawn uniformly in [LO, HI] (log-uniform with `:log`) for each random
    /// sample; repeatable. Names and units below.
    #[arg(long = "param", value_name = "NAME=LO:HI[:log]", value_parser = space::parse_random)]
    pub params: Vec<RandomParam>,
    /// A parameter taking each listed value; repeatable, the grids are crossed (full
    /// factorial) and each point gets every random draw.
    #[arg(long = "grid", value_name = "NAME=V1,V2,...", value_parser = space::parse_grid)]
    pub grid: Vec<GridParam>,
    /// Override the scenario's duration, s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Worker threads (default: every core). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Design the base loop on each sample's plant instead of once on the scenario's.
    #[arg(long)]
    pub redesign: bool,
    /// Run without the safety interlocks (by default every run is supervised, as `run` does:
    /// a trip ends it, the sample counts as tripped and its metrics stay out of the summary).
    #[arg(long)]
    pub no_interlocks: bool,
    /// Output format on stdout (json: the `sweep.json` document; csv: `sweep.csv`; md:
    /// `sweep.md`).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What one (sample, variant) run keeps: z metrics only, the recording is dropped.
#[derive(Debug, Clone, PartialEq)]
struct Kept {
    sync_rms_m: f64,
    sync_max_m: f64,
    tracking_rms_m: Vec<f64>,
    trip: Option<TripDoc>,
}

impl Kept {
    fn of(m: &RunMetrics, trip: Option<&TripReport>) -> Self {
        Self {
            sync_rms_m: m.sync.rms.z,
            sync_max_m: m.sync.max.z,
            tracking_rms_m: m.tracking.iter().map(|t| t.rms.z).collect(),
            trip: trip.map(|t| TripDoc {
                time_s: t.trip.time_s,
                cause: serde_json::to_value(t.trip.cause)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default(),
                channel: t.trip.channel_name(),
                table: t.trip.table.map(|i| i + 1),
            }),
        }
    }
}

/// Everything a run needs, shared by the workers.
struct Shared<'a> {
    scn: &'a LoadedScenario,
    space: &'a Space,
    params: Vec<Param>,
    redesign: bool,
    supervision: Supervision,
}

/// The plant of a row: the scenario's resolved plant, the row's seed and values applied.
fn plant_of(scn: &LoadedScenario, params: &[Param], row: &Row) -> PlantParams {
    let mut plant = scn.plant.clone();
    plant.seed = row.seed;
    for (p, v) in params.iter().zip(&row.values) {
        p.apply_plant(&mut plant, *v);
    }
    plant
}

/// The set-up of variant `v` on row `i`: the resolved one (designed on the scenario's plant),
/// unless the row changes what the variant resolves to: its sync gain (`sync_k_scale` writes
/// the scaled `k` into the variant's spec, which is then resolved) or, with `--redesign`, its
/// plant (the base loops designed for the row's tables).
fn setup_of(cx: &Shared, v: usize, row: &Row, plant: &PlantParams) -> Result<ClosedLoopSetup, String> {
    let scn = cx.scn;
    let variant = &scn.variants[v];
    let resolved = variant.setup().map_err(|e| e.to_string())?;
    let mut spec = variant.spec.clone();
    let mut changed = false;
    if let Some(sync) = &resolved.sync {
        for (p, value) in cx.params.iter().zip(&row.values) {
            changed |= p.apply_variant(&mut spec, sync.k[0], *value);
        }
    }
    if !(changed || cx.redesign) {
        return Ok(resolved.clone());
    }
    let tables = if cx.redesign {
        describe_tables(plant).map_err(|e| format!("plant: {e}"))?
    } else {
        scn.tables.clone()
    };
    setup_for(&spec, &scn.params, &tables, scn.tracked).map_err(|e| e.to_string())
}

/// Run variant `v` on row `i`.
fn run_one(cx: &Shared, i: usize, v: usize) -> Result<Kept, String> {
    let scn = cx.scn;
    let row = cx.space.row(i);
    let plant_params = plant_of(scn, &cx.params, &row);
    let setup = setup_of(cx, v, &row, &plant_params)?;
    let rig = SimulatedRig::new(plant_params).map_err(|e| format!("plant: {e}"))?;
    let rig = match cx.supervision {
        Supervision::Interlocks => rig.supervised(RigSupervision {
            interlock: scn.interlock,
            ramp_s: SWEEP_RAMP_S,
        }),
        Supervision::None => rig,
    };
    let test = RigTest {
        // Only the metrics are kept (folded in as the run goes): record one sample.
        record_every: usize::MAX,
        ..scenario_test(scn, &setup)
    };
    let run = rig.play(test).map_err(|e| e.to_string())?;
    Ok(Kept::of(&run.metrics, run.trip.as_ref()))
}

/// Ramp-down after an interlock trip, s (`SupervisedSetup::paper_defaults`).
const SWEEP_RAMP_S: f64 = 2.0;

/// What the memory of a sweep depends on.
#[derive(Debug, Clone, Copy)]
struct Load {
    /// Controller periods per run.
    samples: f64,
    /// Controller period, s.
    period_s: f64,
    tables: usize,
    /// (sample, variant) runs.
    tasks: usize,
    /// Worker threads.
    jobs: usize,
}

impl Load {
    /// Bytes of the sweep: each running variant holds its recording (twice, for the copy the
    /// metrics of a tripped run take) and its reference; every run keeps its metrics.
    fn bytes(&self) -> f64 {
        let tables = self.tables as f64;
        let dof = std::mem::size_of::<DofVec>() as f64;
        let act = std::mem::size_of::<ActVec>() as f64;
        let per_sample = 8.0 + dof + tables * (4.0 * dof + 3.0 * act);
        // Two seconds of ramp-down after a trip (`SupervisedSetup::paper_defaults`).
        let recorded = self.samples + 2.0 / self.period_s + 2.0;
        let per_job = 2.0 * recorded * per_sample + self.samples * std::mem::size_of::<DofState>() as f64;
        let results = self.tasks as f64 * (256.0 + 8.0 * tables);
        self.jobs.min(self.tasks).max(1) as f64 * per_job + results
    }

    /// Refuse a sweep above [`MAX_MEMORY_BYTES`].
    fn check(&self) -> anyhow::Result<()> {
        let bytes = self.bytes();
        if bytes > MAX_MEMORY_BYTES {
            bail!(
                "this sweep would need about {:.3e} GiB ({} jobs each holding one {:.3e} s recording; the limit is {:.0} GiB); use fewer --jobs, a shorter --duration or fewer samples",
                bytes / 1024f64.powi(3),
                self.jobs.min(self.tasks),
                self.samples * self.period_s,
                MAX_MEMORY_BYTES / 1024f64.powi(3)
            );
        }
        Ok(())
    }
}

/// The size of a sweep from the scenario file alone, before its reference is built (None when
/// the file does not parse: loading it then says why).
fn load_from_file(path: &std::path::Path, duration: Option<f64>, rows: usize, jobs: usize) -> Option<Load> {
    let spec = ScenarioSpec::from_toml(&read_text(path).ok()?).ok()?;
    let plant = spec.plant.as_ref();
    let get = |key: &str| plant.and_then(|t| t.get(key));
    let period = get("period")
        .and_then(|v| v.as_float())
        .unwrap_or(PlantParams::default().period);
    let samples = duration.unwrap_or(spec.duration_s) / period;
    // Anything else is refused, with its reason, when the scenario loads.
    let periods = shaketable::plant::params::MIN_PERIOD_S..=shaketable::plant::params::MAX_PERIOD_S;
    if !(samples.is_finite() && samples > 0.0 && periods.contains(&period)) {
        return None;
    }
    let tables = get("num_tables")
        .and_then(|v| v.as_integer())
        .map_or(PlantParams::default().num_tables, |n| {
            n.clamp(1, 1 << 20) as usize
        });
    Some(Load {
        samples,
        period_s: period,
        tables,
        tasks: rows.saturating_mul(spec.variants.len()),
        jobs,
    })
}

/// Refuse parameters that have nothing to act on in this scenario.
fn check_applicable(scn: &LoadedScenario, space: &Space) -> anyhow::Result<()> {
    if space.sweeps(Param::SpecimenMassScale) && scn.plant.specimens.is_empty() {
        bail!("specimen_mass_scale: the scenario's plant has no specimen");
    }
    if space.sweeps(Param::SyncKScale) && scn.spec.variants.iter().all(|v| v.sync.law == SyncLaw::None) {
        bail!("sync_k_scale: no variant of the scenario has sync control");
    }
    Ok(())
}

/// Run `shaketable sweep`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let overrides = Overrides {
        duration_s: args.duration,
        ..Overrides::default()
    };
    let draws = args
        .samples
        .unwrap_or(if args.params.is_empty() && !args.grid.is_empty() {
            1
        } else {
            DEFAULT_SAMPLES
        });
    let jobs = crate::jobs::resolve(args.jobs)?;
    // The seed is only known once the scenario is loaded; the row count does not depend on it.
    let rows = Space::new(args.params.clone(), args.grid.clone(), draws, 0)?.rows();
    // Refuse a huge request before the reference is built.
    if let Some(estimate) = load_from_file(&args.scenario, args.duration, rows, jobs) {
        estimate.check()?;
    }
    let scn = load(&args.scenario, &overrides)?;
    let seed = args.seed.unwrap_or(scn.plant.seed);
    let space = Space::new(args.params.clone(), args.grid.clone(), draws, seed)?;
    check_applicable(&scn, &space)?;
    let variants = scn.spec.variants.len();
    let tasks = rows * variants;
    Load {
        samples: scn.reference.len() as f64,
        period_s: scn.period_s,
        tables: scn.plant.num_tables,
        tasks,
        jobs,
    }
    .check()?;
    let params = space.params();
    // Every row's plant is checked before anything runs.
    for i in 0..rows {
        let row = space.row(i);
        plant_of(&scn, &params, &row).validate().map_err(|e| {
            let values: Vec<String> = params
                .iter()
                .zip(&row.values)
                .map(|(p, v)| format!("{} = {v}", p.name()))
                .collect();
            anyhow::anyhow!("sample {i} ({}): invalid plant: {e}", values.join(", "))
        })?;
    }
    crate::cmd::run::note_observers_left_out(&scn);
    for v in &scn.variants {
        v.setup()
            .with_context(|| format!("{}: cannot build the controller", scn.source))?;
    }
    let cx = Shared {
        scn: &scn,
        space: &space,
        params,
        redesign: args.redesign,
        supervision: if args.no_interlocks {
            Supervision::None
        } else {
            Supervision::Interlocks
        },
    };
    let pool = crate::jobs::pool(jobs)?;
    let start = Instant::now();
    let bar = progress::bar(tasks as u64, &scn.spec.name, args.quiet);
    let results: Vec<Result<Kept, String>> = pool.install(|| {
        (0..tasks)
            .into_par_iter()
            .map(|t| {
                let r = catch_unwind(AssertUnwindSafe(|| run_one(&cx, t / variants, t % variants)))
                    .unwrap_or_else(|_| Err("the simulation panicked".to_string()));
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let doc = document(&cx, &results, wall);
    let failures: usize = results.iter().filter(|r| r.is_err()).count();
    if let Some((t, Err(e))) = results.iter().enumerate().find(|(_, r)| r.is_err()) {
        eprintln!(
            "warning: {failures} of {tasks} runs failed (no metrics); first: sample {}, variant `{}`: {e}",
            t / variants,
            scn.spec.variants[t % variants].name
        );
    }
    ensure_dir(&args.out)?;
    write::write_all(&args.out, &doc, &space, jobs)?;
    match args.format {
        Format::Json => print_json(&doc)?,
        Format::Csv => print!("{}", write::csv_text(&doc)?),
        Format::Md => print!("{}", write::markdown(&doc, jobs)),
        Format::Text => {
            print!("{}", write::text(&doc, jobs));
            println!("wrote {}", args.out.display());
        }
    }
    Ok(())
}

/// The document of a finished sweep.
fn document(cx: &Shared, results: &[Result<Kept, String>], wall: f64) -> SweepDoc {
    let scn = cx.scn;
    let variants = &scn.spec.variants;
    let reference = variants.iter().position(|v| v.sync.law == SyncLaw::None);
    let rows: Vec<RowDoc> = results
        .chunks(variants.len().max(1))
        .enumerate()
        .map(|(i, runs)| {
            let row = cx.space.row(i);
            // A ratio compares whole runs: none when either side tripped.
            let reference_rms = reference
                .and_then(|r| runs.get(r))
                .and_then(|r| r.as_ref().ok())
                .filter(|k| k.trip.is_none())
                .map(|k| k.sync_rms_m)
                .filter(|v| *v > 0.0);
            RowDoc {
                sample: i,
                seed: row.seed,
                values: Ordered(
                    cx.params
                        .iter()
                        .zip(&row.values)
                        .map(|(p, v)| (p.name().to_string(), *v))
                        .collect(),
                ),
                variants: runs
                    .iter()
                    .zip(variants)
                    .map(|(r, spec)| match r {
                        Ok(k) => VariantDoc {
                            name: spec.name.clone(),
                            sync_rms_m: Some(k.sync_rms_m),
                            sync_max_m: Some(k.sync_max_m),
                            sync_ratio: reference_rms
                                .filter(|_| k.trip.is_none())
                                .map(|r| k.sync_rms_m / r),
                            tracking_rms_m: k.tracking_rms_m.clone(),
                            tripped: k.trip.is_some(),
                            trip: k.trip.clone(),
                            error: None,
                        },
                        Err(e) => VariantDoc {
                            name: spec.name.clone(),
                            sync_rms_m: None,
                            sync_max_m: None,
                            sync_ratio: None,
                            tracking_rms_m: Vec::new(),
                            tripped: false,
                            trip: None,
                            error: Some(e.clone()),
                        },
                    })
                    .collect(),
            }
        })
        .collect();
    let summary = Ordered(
        variants
            .iter()
            .enumerate()
            .map(|(v, spec)| {
                (
                    spec.name.clone(),
                    VariantSummary::of(&rows, v, scn.plant.num_tables),
                )
            })
            .collect(),
    );
    SweepDoc {
        scenario: scn.spec.name.clone(),
        samples: rows.len(),
        draws: cx.space.draws,
        seed: cx.space.seed,
        simulated_time_s: scn.reference.len() as f64 * scn.period_s,
        design: if cx.redesign { "per_sample" } else { "scenario" },
        interlocks: cx.supervision == Supervision::Interlocks,
        reference_variant: reference.map(|r| variants[r].name.clone()),
        parameters: cx.space.docs(),
        rows,
        summary,
        wall_time_s: wall,
    }
}
