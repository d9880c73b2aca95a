//! `shaketable tune-valves`: the servo-valve tuning of paper section 4.1, with each valve's
//! -3 dB bandwidth before and after, on a valve bench: the simulated plant's realised valves
//! (spreads and null biases included), or with `--plant HOST:PORT` the valve amplifiers of the
//! plant behind the I/O link (a `plant-server` answers with its plant's valves). The same
//! procedure (`experiment::valve_tuning`) runs on both.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use rayon::prelude::*;
use serde::Serialize;
use shaketable::experiment::valve_tuning::{
    ValveMeasurement, ValveTuningReport, ValveTuningSettings, recorded_step_response_on,
    target_step_response, tune_valve_on,
};
use shaketable::hydraulics::{SimulatedValveBench, ValveTuning};
use shaketable::io::valve_bench::{ValveBench, ValveId};
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::ACT_NAMES;
use shaketable_rt::{NetworkPlant, NetworkPlantConfig};

use crate::jobs::JobsArg;
use crate::link_args::LinkArgs;
use crate::output::{Format, ensure_dir, print_json, write_text};
use crate::plot::{self, Panel, Series};
use crate::progress;

/// Arguments of `shaketable tune-valves`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plant parameters: a TOML file with a `[plant]` table, or a scenario file (checked as a
    /// scenario; its `[plant]` table is used). Anything else (another kind of file, a misspelled
    /// key) is refused. Default: the paper's dual table with its default spreads. With --plant
    /// only its table count is used.
    pub plant: Option<PathBuf>,
    /// Tune the valves of the plant at HOST:PORT over the I/O link, through its valve
    /// amplifiers' test function (`shaketable plant-server` answers with its plant's valves),
    /// one test after the other, between control runs.
    #[arg(long = "plant", id = "plant_addr", value_name = "HOST:PORT")]
    pub plant_addr: Option<String>,
    /// With --plant: a simulated plant-server (tests, CI): each bench reply is awaited up to 1 s
    /// instead of 100 ms (beyond the test's own duration).
    #[arg(long, requires = "plant_addr")]
    pub lockstep: bool,
    #[command(flatten)]
    pub link: LinkArgs,
    /// Output format of the report on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Directory for `valve-tuning.toml` (the tuned settings per valve) and the step-response
    /// plots `valve-steps-table<N>.svg/.png`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Start from the valves' tuning in the plant file instead of the factory setting
    /// (`ValveTuning::untuned`, about 60 Hz).
    #[arg(long)]
    pub from_current: bool,
    /// Natural frequency of the common target step response, Hz (above 0, at most 1000).
    #[arg(long, default_value_t = 125.0, value_parser = crate::limits::positive_up_to(1000.0, "Hz"))]
    pub target_hz: f64,
    /// Damping ratio of the common target step response (above 0, at most 10).
    #[arg(long, default_value_t = 0.7, value_parser = crate::limits::positive_up_to(10.0, ""))]
    pub target_damping: f64,
    /// Tune only this table (0-based); default: every table.
    #[arg(long)]
    pub table: Option<usize>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub jobs: JobsArg,
}

#[derive(Debug, Serialize)]
pub(crate) struct ValveRow {
    pub(crate) table: usize,
    pub(crate) actuator: &'static str,
    pub(crate) before: ValveMeasurement,
    pub(crate) after: ValveMeasurement,
    pub(crate) initial: ValveTuning,
    pub(crate) tuned: ValveTuning,
    pub(crate) evaluations: usize,
}

#[derive(Debug, Serialize)]
pub(crate) struct Range {
    pub(crate) min: f64,
    pub(crate) max: f64,
}

#[derive(Debug, Serialize)]
pub(crate) struct TableSummary {
    pub(crate) table: usize,
    pub(crate) bandwidth_before_hz: Range,
    pub(crate) bandwidth_after_hz: Range,
}

#[derive(Debug, Serialize)]
pub(crate) struct Report {
    /// Where the valves were tested: "simulation", or the plant's HOST:PORT.
    pub(crate) plant: String,
    pub(crate) target_natural_frequency_hz: f64,
    pub(crate) target_damping: f64,
    pub(crate) tables: Vec<TableSummary>,
    pub(crate) valves: Vec<ValveRow>,
    /// True when SIGINT/SIGTERM came during the tuning: the valves tested by then are reported
    /// and written, the rest are listed in `not_tuned`, and no step plot is drawn.
    pub(crate) stopped_by_operator: bool,
    /// The valves an operator's stop kept from being tuned ("table T valve NAME").
    pub(crate) not_tuned: Vec<String>,
}

/// Run `shaketable tune-valves`. SIGINT/SIGTERM is an operator's stop: the valve tests under
/// way finish, no other starts, the report and `valve-tuning.toml` hold the valves tuned by
/// then, and the command exits with [`crate::output::EXIT_TRIPPED`].
pub fn run(args: Args) -> anyhow::Result<()> {
    crate::stop_signal::install()?;
    let pool = args.jobs.pool()?;
    let report = pool.install(|| tune_and_write(&args))?;
    print_report(&report, args.format)?;
    crate::output::StoppedByOperator::check(report.stopped_by_operator, "tuned", &report.not_tuned)
}

/// Tune every valve asked for and write the `--out` files; the report is returned, not printed.
/// The valves are tuned independently, all at once on the current rayon pool (results in
/// table and actuator order, the same for any thread count).
pub(crate) fn tune_and_write(args: &Args) -> anyhow::Result<Report> {
    let params = crate::scenario_io::plant_source(args.plant.as_deref(), None)?;
    let settings = ValveTuningSettings {
        target_natural_frequency_hz: args.target_hz,
        target_damping: args.target_damping,
        ..ValveTuningSettings::default()
    };
    settings
        .validate()
        .context("invalid target (--target-hz / --target-damping)")?;
    let mut bench = Bench::open(args, &params, settings.substep)?;
    let num_tables = bench.as_dyn().num_tables();
    let tables: Vec<usize> = match args.table {
        Some(t) if t >= num_tables => {
            anyhow::bail!(
                "--table {t}: the plant has {num_tables} tables (0..{})",
                num_tables - 1
            )
        }
        Some(t) => vec![t],
        None => (0..num_tables).collect(),
    };

    let per_table = bench.as_dyn().valves_per_table();
    let mut start: Vec<(ValveId, ValveTuning)> = Vec::new();
    for &table in &tables {
        for actuator in 0..per_table {
            let valve = ValveId { table, actuator };
            let tuning = if args.from_current {
                bench
                    .as_dyn()
                    .installed_tuning(valve)
                    .with_context(|| format!("the tuning of table {table} valve {}", valve_name(actuator)))?
            } else {
                ValveTuning::untuned()
            };
            start.push((valve, tuning));
        }
    }
    let bar = progress::bar(start.len() as u64, "tuning valves", args.quiet);
    // An operator's stop lets the tests under way finish and starts no other (`None`).
    let tuned = bench.map(&start, |b, &(valve, initial)| {
        if crate::stop_signal::requested() {
            return None;
        }
        let r = tune_valve_on(b, valve, initial, &settings);
        bar.inc(1);
        Some(r)
    });
    bar.finish_and_clear();
    let mut valves = Vec::new();
    let mut not_tuned = Vec::new();
    for (&(valve, _), r) in start.iter().zip(tuned) {
        let name = valve_name(valve.actuator);
        let Some(r) = r else {
            not_tuned.push(format!("table {} valve {name}", valve.table));
            continue;
        };
        let r: ValveTuningReport = r.with_context(|| format!("tuning table {} valve {name}", valve.table))?;
        valves.push(ValveRow {
            table: valve.table,
            actuator: name,
            before: r.before,
            after: r.after,
            initial: r.initial,
            tuned: r.tuned,
            evaluations: r.evaluations,
        });
    }

    let range = |t: usize, f: &dyn Fn(&ValveRow) -> f64| {
        let v: Vec<f64> = valves.iter().filter(|r| r.table == t).map(f).collect();
        Range {
            min: v.iter().cloned().fold(f64::INFINITY, f64::min),
            max: v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        }
    };
    let summaries = tables
        .iter()
        .filter(|&&t| valves.iter().any(|r| r.table == t))
        .map(|&t| TableSummary {
            table: t,
            bandwidth_before_hz: range(t, &|r| r.before.bandwidth_hz),
            bandwidth_after_hz: range(t, &|r| r.after.bandwidth_hz),
        })
        .collect();
    let report = Report {
        plant: args.plant_addr.clone().unwrap_or_else(|| "simulation".into()),
        target_natural_frequency_hz: settings.target_natural_frequency_hz,
        target_damping: settings.target_damping,
        tables: summaries,
        valves,
        // Also when the signal came during the last valves' tests: no plot replays tests then.
        stopped_by_operator: crate::stop_signal::requested(),
        not_tuned,
    };

    if let Some(dir) = &args.out {
        ensure_dir(dir)?;
        write_text(&dir.join("valve-tuning.toml"), &tuning_toml(&report))?;
        if report.stopped_by_operator {
            // The plots replay step tests on the bench: none starts after a stop.
            return Ok(report);
        }
        // One plot per table, independent: all at once offline, the first error in table order.
        let written: Vec<anyhow::Result<()>> = bench.map(&tables, |b, &t| {
            let panels = step_panels(b, t, &report, &settings)?;
            plot::save(&panels, &dir.join(format!("valve-steps-table{t}"))).map(|_| ())
        });
        written.into_iter().collect::<anyhow::Result<()>>()?;
    }
    Ok(report)
}

/// The name of actuator `i` (its index past the named ones).
fn valve_name(i: usize) -> &'static str {
    ACT_NAMES.get(i).copied().unwrap_or("?")
}

/// Reply wait of the bench over the link beyond a test's duration: real time, lockstep.
const BENCH_TIMEOUT: [Duration; 2] = [Duration::from_millis(100), Duration::from_secs(1)];

/// Where the valves are tested.
enum Bench {
    /// The simulated plant's realised valves: every valve on its own copy, all at once.
    Simulated(SimulatedValveBench),
    /// The plant behind the link: one test after the other.
    Linked(Box<NetworkPlant>),
}

impl Bench {
    /// The bench of `args`: the plant at `--plant`, else the simulated plant of `params`
    /// (RK4 step `substep`).
    fn open(args: &Args, params: &PlantParams, substep: f64) -> anyhow::Result<Self> {
        let Some(addr) = &args.plant_addr else {
            if args.link.link_key_file.is_some() || args.link.link_key_env.is_some() {
                anyhow::bail!("--link-key-file / --link-key-env: the link key is for --plant HOST:PORT");
            }
            let plant = MultiTablePlant::try_new(params.clone()).context("invalid plant parameters")?;
            return Ok(Self::Simulated(
                plant.valve_bench(substep).context("invalid plant parameters")?,
            ));
        };
        let net = args.link.open(
            addr,
            NetworkPlantConfig {
                num_tables: params.num_tables,
                bench_timeout: BENCH_TIMEOUT[usize::from(args.lockstep)],
                ..NetworkPlantConfig::default()
            },
        )?;
        Ok(Self::Linked(Box::new(net)))
    }

    fn as_dyn(&mut self) -> &mut dyn ValveBench {
        match self {
            Self::Simulated(b) => b,
            Self::Linked(n) => n.as_mut(),
        }
    }

    /// `f` over `items` with the bench: offline at once on the current rayon pool (each item on
    /// its own copy of the simulated valves), over the link in order; the results in the order
    /// of `items` either way.
    fn map<T, R, F>(&mut self, items: &[T], f: F) -> Vec<R>
    where
        T: Sync,
        R: Send,
        F: Fn(&mut dyn ValveBench, &T) -> R + Sync + Send,
    {
        match self {
            Self::Simulated(b) => {
                let b = &*b;
                items.par_iter().map(|item| f(&mut b.clone(), item)).collect()
            }
            Self::Linked(n) => items.iter().map(|item| f(n.as_mut(), item)).collect(),
        }
    }
}

fn tuning_toml(report: &Report) -> String {
    let mut s =
        String::from("# Valve-controller settings from `shaketable tune-valves` (paper section 4.1).\n");
    for v in &report.valves {
        let t = &v.tuned;
        s.push_str(&format!(
            "\n[[valve]]\ntable = {}\nactuator = \"{}\"\npilot_offset = {:e}\nmain_offset = {:e}\n\
             displacement_gain = {:e}\nvelocity_gain = {:e}\nfeedforward_gain = {:e}\n",
            v.table,
            v.actuator,
            t.pilot_offset,
            t.main_offset,
            t.displacement_gain,
            t.velocity_gain,
            t.feedforward_gain
        ));
    }
    s
}

fn step_panels(
    bench: &mut dyn ValveBench,
    table: usize,
    report: &Report,
    settings: &ValveTuningSettings,
) -> anyhow::Result<Vec<Panel>> {
    let n = (settings.step_duration / settings.sample_period).round() as usize;
    let t_ms: Vec<f64> = (1..=n).map(|k| k as f64 * settings.sample_period * 1e3).collect();
    let mut before = Panel::new(
        &format!("table {table}: valve step responses before tuning"),
        "time (ms)",
        "opening / step",
    );
    let mut after = Panel::new(
        &format!("table {table}: after tuning"),
        "time (ms)",
        "opening / step",
    );
    for row in report.valves.iter().filter(|r| r.table == table) {
        let actuator = ACT_NAMES
            .iter()
            .position(|n| *n == row.actuator)
            .unwrap_or_default();
        let valve = ValveId { table, actuator };
        for (panel, tuning) in [(&mut before, row.initial), (&mut after, row.tuned)] {
            let y: Vec<f64> = recorded_step_response_on(bench, valve, tuning, settings)?
                .iter()
                .map(|v| v / settings.step_amplitude)
                .collect();
            *panel = std::mem::take(panel).with(Series::new(row.actuator, &t_ms, &y));
        }
    }
    let target: Vec<f64> = target_step_response(settings, n)
        .iter()
        .map(|v| v / settings.step_amplitude)
        .collect();
    after = after.with(Series::new("target", &t_ms, &target));
    Ok(vec![before, after])
}

fn print_report(report: &Report, format: Format) -> anyhow::Result<()> {
    match format {
        Format::Json => print_json(report),
        Format::Csv => {
            println!(
                "table,actuator,offset_before,offset_after,bandwidth_before_hz,bandwidth_after_hz,\
                 rise_time_before_s,rise_time_after_s,overshoot_before,overshoot_after,step_error_after"
            );
            for v in &report.valves {
                println!(
                    "{},{},{:e},{:e},{:.2},{:.2},{:e},{:e},{:.4},{:.4},{:.5}",
                    v.table,
                    v.actuator,
                    v.before.static_offset,
                    v.after.static_offset,
                    v.before.bandwidth_hz,
                    v.after.bandwidth_hz,
                    v.before.rise_time,
                    v.after.rise_time,
                    v.before.overshoot,
                    v.after.overshoot,
                    v.after.step_error
                );
            }
            Ok(())
        }
        Format::Text | Format::Md => {
            let md = format == Format::Md;
            let place = if report.plant == "simulation" {
                String::new()
            } else {
                format!(" on the plant at {}", report.plant)
            };
            println!(
                "Valve tuning (paper 4.1){place}, target step: {} Hz, zeta {}",
                report.target_natural_frequency_hz, report.target_damping
            );
            if md {
                println!();
                println!(
                    "| table | valve | offset before (%) | offset after (%) | bandwidth before (Hz) | bandwidth after (Hz) | rise before (ms) | rise after (ms) | overshoot after (%) |"
                );
                println!("|---|---|---|---|---|---|---|---|---|");
            } else {
                println!(
                    "{:<5} {:<5} {:>11} {:>11} {:>9} {:>9} {:>9} {:>9} {:>8}",
                    "table",
                    "valve",
                    "offset0 %",
                    "offset1 %",
                    "bw0 Hz",
                    "bw1 Hz",
                    "rise0 ms",
                    "rise1 ms",
                    "os1 %"
                );
            }
            for v in &report.valves {
                let cells = [
                    format!("{:.4}", v.before.static_offset * 100.0),
                    format!("{:.4}", v.after.static_offset * 100.0),
                    format!("{:.1}", v.before.bandwidth_hz),
                    format!("{:.1}", v.after.bandwidth_hz),
                    format!("{:.2}", v.before.rise_time * 1e3),
                    format!("{:.2}", v.after.rise_time * 1e3),
                    format!("{:.1}", v.after.overshoot * 100.0),
                ];
                if md {
                    println!("| {} | {} | {} |", v.table, v.actuator, cells.join(" | "));
                } else {
                    println!(
                        "{:<5} {:<5} {:>11} {:>11} {:>9} {:>9} {:>9} {:>9} {:>8}",
                        v.table,
                        v.actuator,
                        cells[0],
                        cells[1],
                        cells[2],
                        cells[3],
                        cells[4],
                        cells[5],
                        cells[6]
                    );
                }
            }
            if !md {
                println!();
            }
            for t in &report.tables {
                println!(
                    "{}table {}: bandwidth {:.1}-{:.1} Hz before, {:.1}-{:.1} Hz after",
                    if md { "\n" } else { "" },
                    t.table,
                    t.bandwidth_before_hz.min,
                    t.bandwidth_before_hz.max,
                    t.bandwidth_after_hz.min,
                    t.bandwidth_after_hz.max
                );
            }
            Ok(())
        }
    }
}
