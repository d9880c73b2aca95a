//! `shaketable tune-valves`: the servo-valve tuning of paper section 4.1 on the simulated plant's
//! realised valves (spreads and null biases included), with each valve's -3 dB bandwidth before
//! and after.

use std::path::PathBuf;

use anyhow::Context;
use rayon::prelude::*;
use serde::Serialize;
use shaketable::experiment::valve_tuning::{
    ValveMeasurement, ValveTuningReport, ValveTuningSettings, recorded_step_response, target_step_response,
    tune_valve,
};
use shaketable::hydraulics::{ValveParams, ValveTuning};
use shaketable::plant::{MultiTablePlant, PlantParams};
use shaketable::types::{ACT_NAMES, N_ACT};

use crate::jobs::JobsArg;
use crate::output::{Format, ensure_dir, print_json, read_text, write_text};
use crate::plot::{self, Panel, Series};
use crate::progress;

/// Arguments of `shaketable tune-valves`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Plant parameters: a TOML file with a `[plant]` table, or a scenario file (checked as a
    /// scenario; its `[plant]` table is used). Anything else (another kind of file, a misspelled
    /// key) is refused. Default: the paper's dual table with its default spreads.
    pub plant: Option<PathBuf>,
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

#[derive(Debug, Default, serde::Deserialize)]
struct PlantFile {
    #[serde(default)]
    plant: PlantParams,
}

/// The plant of a plant file (`[plant]` only) or of a scenario file (every key checked as a
/// scenario's, the plant resolved by `ScenarioSpec::plant_params`: its `[plant]` table and its
/// seed); any other top-level key is refused, naming it.
fn read_plant_file(text: &str, source: &str) -> anyhow::Result<PlantParams> {
    let table: toml::Table =
        crate::scenario_io::parse_toml(text).with_context(|| format!("invalid plant file {source}"))?;
    let scenario_keys = [
        "name",
        "description",
        "duration_s",
        "seed",
        "settle_s",
        "plot_window_s",
        "reference",
        "params",
        "interlock",
        "variant",
    ];
    let is_scenario = table.keys().any(|k| scenario_keys.contains(&k.as_str()));
    if is_scenario {
        let spec: shaketable::experiment::scenario::ScenarioSpec =
            crate::scenario_io::parse_toml(text).with_context(|| format!("{source}: invalid scenario"))?;
        spec.validate()
            .with_context(|| format!("{source}: invalid scenario"))?;
        // As every command resolves a scenario's plant: its [plant] table and its seed.
        return spec
            .plant_params(false)
            .with_context(|| format!("{source}: invalid scenario"));
    } else if let Some(key) = table.keys().find(|k| k.as_str() != "plant") {
        anyhow::bail!(
            "{source}: unknown key `{}`: a plant file holds a [plant] table (the plant parameters) or is a scenario (design specs go to `shaketable design`)",
            shaketable::limits::clip(key)
        );
    }
    let plant = crate::scenario_io::parse_toml::<PlantFile>(text)
        .with_context(|| format!("invalid plant file {source}"))?
        .plant;
    plant
        .validate()
        .map_err(|e| anyhow::anyhow!("{source}: [plant]: {e}"))?;
    Ok(plant)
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
    pub(crate) target_natural_frequency_hz: f64,
    pub(crate) target_damping: f64,
    pub(crate) tables: Vec<TableSummary>,
    pub(crate) valves: Vec<ValveRow>,
}

/// Run `shaketable tune-valves`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let pool = args.jobs.pool()?;
    let report = pool.install(|| tune_and_write(&args))?;
    print_report(&report, args.format)
}

/// Tune every valve asked for and write the `--out` files; the report is returned, not printed.
/// The valves are tuned independently, all at once on the current rayon pool (results in
/// table and actuator order, the same for any thread count).
pub(crate) fn tune_and_write(args: &Args) -> anyhow::Result<Report> {
    let params = match &args.plant {
        Some(path) => {
            let text = read_text(path)?;
            read_plant_file(&text, &path.display().to_string())?
        }
        None => PlantFile::default().plant,
    };
    let plant = MultiTablePlant::try_new(params).context("invalid plant parameters")?;
    let num_tables = plant.params().num_tables;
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
    let settings = ValveTuningSettings {
        target_natural_frequency_hz: args.target_hz,
        target_damping: args.target_damping,
        ..ValveTuningSettings::default()
    };
    settings
        .validate()
        .context("invalid target (--target-hz / --target-damping)")?;

    let mut realised: Vec<(usize, usize, ValveParams)> = Vec::new();
    for &t in &tables {
        for i in 0..N_ACT {
            let mut valve = plant
                .actuator(t, i)
                .with_context(|| format!("table {t} has no actuator {i}"))?
                .valve;
            if !args.from_current {
                valve.tuning = ValveTuning::untuned();
            }
            realised.push((t, i, valve));
        }
    }
    let bar = progress::bar(realised.len() as u64, "tuning valves", args.quiet);
    let tuned: Vec<_> = realised
        .par_iter()
        .map(|(_, _, valve)| {
            let r = tune_valve(valve, &settings);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut valves = Vec::new();
    for (&(t, i, _), r) in realised.iter().zip(tuned) {
        let name = ACT_NAMES[i];
        let r: ValveTuningReport = r.with_context(|| format!("tuning table {t} valve {name}"))?;
        valves.push(ValveRow {
            table: t,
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
        .map(|&t| TableSummary {
            table: t,
            bandwidth_before_hz: range(t, &|r| r.before.bandwidth_hz),
            bandwidth_after_hz: range(t, &|r| r.after.bandwidth_hz),
        })
        .collect();
    let report = Report {
        target_natural_frequency_hz: settings.target_natural_frequency_hz,
        target_damping: settings.target_damping,
        tables: summaries,
        valves,
    };

    if let Some(dir) = &args.out {
        ensure_dir(dir)?;
        write_text(&dir.join("valve-tuning.toml"), &tuning_toml(&report))?;
        // One plot per table, independent: all at once, the first error in table order.
        let written: Vec<anyhow::Result<()>> = tables
            .par_iter()
            .map(|&t| {
                let panels = step_panels(t, &realised, &report, &settings)?;
                plot::save(&panels, &dir.join(format!("valve-steps-table{t}"))).map(|_| ())
            })
            .collect();
        written.into_iter().collect::<anyhow::Result<()>>()?;
    }
    Ok(report)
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
    table: usize,
    realised: &[(usize, usize, ValveParams)],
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
    for (row, (_, i, params)) in report
        .valves
        .iter()
        .zip(realised)
        .filter(|(r, _)| r.table == table)
    {
        for (panel, tuning) in [(&mut before, row.initial), (&mut after, row.tuned)] {
            let y: Vec<f64> = recorded_step_response(params, tuning, settings)?
                .iter()
                .map(|v| v / settings.step_amplitude)
                .collect();
            *panel = std::mem::take(panel).with(Series::new(ACT_NAMES[*i], &t_ms, &y));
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
            println!(
                "Valve tuning (paper 4.1), target step: {} Hz, zeta {}",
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
