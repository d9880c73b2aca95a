//! `shaketable demo`: the project's main job on its built-in default — the paper's system end
//! to end on the reference plant: the section-2 design, valve tuning, the IFS/GBC phases,
//! commissioning, the synchronization and tracking experiments and the El Centro compound run,
//! printing the paper's Tables 2-6 with ours beside them and writing the full report.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use shaketable::design::DesignReport;
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::paper::results;

use crate::cmd::run::{Supervision, run_scenario};
use crate::jobs::JobsArg;
use crate::output::{Format, ensure_dir, print_json, write_text};
use crate::report;
use crate::report::json::{RunReport, report_of};
use crate::scenario_io::{Overrides, from_text};

/// Arguments of `shaketable demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory of the report (`demo.md`, one sub-directory per experiment).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Short runs (a few seconds each) for a quick look; the full suite takes a few minutes.
    #[arg(long)]
    pub quick: bool,
    /// Output format of the summary on stdout (text or md; json prints every table as data;
    /// csv is refused).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// No step lines on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub jobs: JobsArg,
}

/// How a paper table is read off one experiment's variants (in the paper's column order).
#[derive(Debug, Clone, Copy)]
enum Comparison {
    /// Tables 2-3: maximum output and inner forces, N, per variant.
    Forces { paper: [[f64; 3]; 4] },
    /// Table 5 / Fig. 18: z synchronization error, mm (max, then RMS if given).
    Sync { max: [f64; 3], rms: Option<[f64; 3]> },
    /// Table 6 / Fig. 24: z tracking error per table, mm (max, then RMS if given).
    Tracking {
        max: [[f64; 2]; 3],
        rms: Option<[[f64; 2]; 3]>,
    },
    /// No paper table (smoke tests, compound run).
    None,
}

/// One experiment of the suite: an embedded scenario file of `examples/`.
struct Experiment {
    key: &'static str,
    title: &'static str,
    text: &'static str,
    comparison: Comparison,
    /// Duration used with `--quick`, s.
    quick_s: f64,
    /// Which controller parameters the experiment runs with.
    params: ParamsSource,
}

/// Controller parameters of an experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ParamsSource {
    /// None needed (base loop only).
    None,
    /// The tuned sync gains shipped in `examples/sync-params.toml` (`shaketable tune-sync`).
    TunedSync,
    /// The models identified by the demo's own commissioning run (with the tuned sync gains).
    Commissioned,
}

/// The tuned synchronization gains (output of `shaketable tune-sync`), embedded.
const SYNC_PARAMS: &str = include_str!("../../../../examples/sync-params.toml");
/// The sync gains the tracking scenarios commission with (`examples/tracking-params.toml`, its
/// header says why they are not the tuned ones of `sync-params.toml`).
const TRACKING_PARAMS: &str = include_str!("../../../../examples/tracking-params.toml");

const EXPERIMENTS: &[Experiment] = &[
    Experiment {
        key: "plant-step",
        title: "Plant smoke test: 2 mm z step, P loop vs base loop",
        text: include_str!("../../../../examples/plant-step.toml"),
        comparison: Comparison::None,
        quick_s: 3.0,
        params: ParamsSource::None,
    },
    Experiment {
        key: "paper-ifs-gbc-static",
        title: "Table 2: maximum forces at rest (none / IFS / IFS+GBC)",
        text: include_str!("../../../../examples/paper-ifs-gbc-static.toml"),
        comparison: Comparison::Forces {
            paper: results::TABLE_2_FORCES_N,
        },
        quick_s: 16.0,
        params: ParamsSource::None,
    },
    Experiment {
        key: "paper-ifs-gbc-random",
        title: "Table 3: maximum forces under random motion (none / IFS / IFS+GBC)",
        text: include_str!("../../../../examples/paper-ifs-gbc-random.toml"),
        comparison: Comparison::Forces {
            paper: results::TABLE_3_FORCES_N,
        },
        quick_s: 16.0,
        params: ParamsSource::None,
    },
    Experiment {
        key: "paper-sync-sine-12hz",
        title: "Fig. 18: max synchronization error, 2 mm 12 Hz sine (none / SMC / ASMC)",
        text: include_str!("../../../../examples/paper-sync-sine-12hz.toml"),
        comparison: Comparison::Sync {
            max: results::FIG_18_SYNC_MAX_MM,
            rms: None,
        },
        quick_s: 2.0,
        params: ParamsSource::TunedSync,
    },
    Experiment {
        key: "paper-sync-random",
        title: "Table 5: synchronization error, +-1 mm 0.1-30 Hz random (none / SMC / ASMC)",
        text: include_str!("../../../../examples/paper-sync-random.toml"),
        comparison: Comparison::Sync {
            max: results::TABLE_5_SYNC_MAX_MM,
            rms: Some(results::TABLE_5_SYNC_RMS_MM),
        },
        quick_s: 3.0,
        params: ParamsSource::TunedSync,
    },
    Experiment {
        key: "paper-tracking-sine-20hz",
        title: "Fig. 24: max tracking error, 1.5 mm 20 Hz sine (traditional / FF / FF+DOB / preview+DOB)",
        text: include_str!("../../../../examples/paper-tracking-sine-20hz.toml"),
        comparison: Comparison::Tracking {
            max: results::FIG_24_TRACKING_MAX_MM,
            rms: None,
        },
        quick_s: 2.0,
        params: ParamsSource::Commissioned,
    },
    Experiment {
        key: "paper-tracking-random",
        title: "Table 6: tracking error, random (traditional / FF / FF+DOB / preview+DOB)",
        text: include_str!("../../../../examples/paper-tracking-random.toml"),
        comparison: Comparison::Tracking {
            max: results::TABLE_6_TRACKING_MAX_MM,
            rms: Some(results::TABLE_6_TRACKING_RMS_MM),
        },
        quick_s: 3.0,
        params: ParamsSource::Commissioned,
    },
    Experiment {
        key: "paper-compound-elcentro",
        title: "Figs. 26-27: compound control on El Centro (traditional / proposed / ours)",
        text: include_str!("../../../../examples/paper-compound-elcentro.toml"),
        comparison: Comparison::None,
        quick_s: 6.0,
        params: ParamsSource::Commissioned,
    },
];

/// One printed comparison table.
#[derive(Debug, serde::Serialize)]
struct TableOut {
    title: String,
    columns: Vec<String>,
    rows: Vec<RowOut>,
    /// Per column: the time the interlock tripped that variant, s (its values cover the
    /// samples before the trip).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    tripped_at_s: Vec<Option<f64>>,
}

#[derive(Debug, serde::Serialize)]
struct RowOut {
    label: String,
    paper: Vec<Option<f64>>,
    ours: Vec<f64>,
}

fn fmt(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.4}")
    }
}

fn render(t: &TableOut, md: bool) -> String {
    let mut s = String::new();
    let cols = t.columns.join(" / ");
    if md {
        let _ = writeln!(
            s,
            "**{}**\n\nColumns: {cols}.\n\n| | paper | ours |\n|---|---|---|",
            t.title
        );
    } else {
        let _ = writeln!(
            s,
            "{}\n  columns: {cols}\n  {:<34} {:<44} ours",
            t.title, "", "paper"
        );
    }
    for r in &t.rows {
        let paper = r
            .paper
            .iter()
            .map(|v| v.map_or("-".to_string(), fmt))
            .collect::<Vec<_>>()
            .join(" / ");
        let ours = r
            .ours
            .iter()
            .enumerate()
            .map(|(c, v)| match t.tripped_at_s.get(c).copied().flatten() {
                Some(at) => format!("{} (trip {at:.2} s)", fmt(*v)),
                None => fmt(*v),
            })
            .collect::<Vec<_>>()
            .join(" / ");
        if md {
            let _ = writeln!(s, "| {} | {paper} | {ours} |", r.label);
        } else {
            let _ = writeln!(s, "  {:<34} {:<44} {ours}", r.label, paper);
        }
    }
    s
}

fn compare(title: &str, c: Comparison, doc: &RunReport) -> Option<TableOut> {
    let names: Vec<String> = doc.variants.iter().map(|v| v.name.clone()).collect();
    let mm = 1e3;
    let rows = match c {
        Comparison::None => return None,
        Comparison::Forces { paper } => {
            let labels = [
                "horizontal output [N]",
                "horizontal inner [N]",
                "vertical output [N]",
                "vertical inner [N]",
            ];
            labels
                .iter()
                .enumerate()
                .map(|(k, label)| RowOut {
                    label: label.to_string(),
                    paper: paper[k].iter().map(|v| Some(*v)).collect(),
                    ours: doc
                        .variants
                        .iter()
                        .map(|v| {
                            let f = &v.metrics.forces;
                            [
                                f.horizontal_output_max_n,
                                f.horizontal_inner_max_n,
                                f.vertical_output_max_n,
                                f.vertical_inner_max_n,
                            ][k]
                        })
                        .collect(),
                })
                .collect()
        }
        Comparison::Sync { max, rms } => {
            let mut rows = vec![RowOut {
                label: "max sync error z [mm]".into(),
                paper: max.iter().map(|v| Some(*v)).collect(),
                ours: doc.variants.iter().map(|v| v.metrics.sync.max.z * mm).collect(),
            }];
            if let Some(rms) = rms {
                rows.push(RowOut {
                    label: "RMS sync error z [mm]".into(),
                    paper: rms.iter().map(|v| Some(*v)).collect(),
                    ours: doc.variants.iter().map(|v| v.metrics.sync.rms.z * mm).collect(),
                });
            }
            rows
        }
        Comparison::Tracking { max, rms } => {
            let mut rows = Vec::new();
            for t in 0..2 {
                let pick = |p: [[f64; 2]; 3]| {
                    (0..doc.variants.len())
                        .map(|v| p.get(v).map(|c| c[t]))
                        .collect::<Vec<_>>()
                };
                rows.push(RowOut {
                    label: format!("max tracking z, table {} [mm]", t + 1),
                    paper: pick(max),
                    ours: doc
                        .variants
                        .iter()
                        .map(|v| v.metrics.tracking[t].max.z * mm)
                        .collect(),
                });
                if let Some(rms) = rms {
                    rows.push(RowOut {
                        label: format!("RMS tracking z, table {} [mm]", t + 1),
                        paper: pick(rms),
                        ours: doc
                            .variants
                            .iter()
                            .map(|v| v.metrics.tracking[t].rms.z * mm)
                            .collect(),
                    });
                }
            }
            rows
        }
    };
    Some(TableOut {
        title: title.to_string(),
        columns: names,
        rows,
        tripped_at_s: doc
            .variants
            .iter()
            .map(|v| v.trip.as_ref().map(|t| t.report.trip.time_s))
            .collect(),
    })
}

fn design_summary(dir: &Path) -> anyhow::Result<(String, TableOut)> {
    let spec = shaketable::design::DesignSpec::paper();
    let record = crate::cmd::design::load_record(None, None)?;
    let report = DesignReport::compute(&spec, &record).map_err(|e| anyhow::anyhow!("{e}"))?;
    let lines = report.lines();
    crate::cmd::design::write_out(dir, &report, &lines)?;
    let with_paper: Vec<_> = lines.iter().filter(|l| l.paper.is_some()).collect();
    let within = with_paper
        .iter()
        .filter(|l| l.relative_difference().is_some_and(|d| d.abs() <= 0.01))
        .count();
    let rows = with_paper
        .iter()
        .map(|l| RowOut {
            label: format!("{} {} [{}]", l.equation, l.quantity, l.unit),
            paper: vec![l.paper],
            ours: vec![l.ours],
        })
        .collect();
    let note = format!(
        "{within} of {} section-2 numbers with a paper value agree within 1 %; the others are documented readings (docs/design.md).",
        with_paper.len()
    );
    Ok((
        note,
        TableOut {
            title: "Section 2 design (eqs 1-13)".into(),
            columns: vec!["value".into()],
            rows,
            tripped_at_s: Vec::new(),
        },
    ))
}

/// Step 2-5 of section 3 on the random tracking scenario, starting from the tracking scenarios'
/// sync gains; writes `commission/` and returns the report's section and the parameter file
/// with the models.
fn commission_step(
    args: &Args,
    examples_dir: &Path,
    tuned_sync: &ControllerParamsFile,
) -> anyhow::Result<(String, ControllerParamsFile)> {
    let text = include_str!("../../../../examples/paper-tracking-random.toml");
    let overrides = Overrides {
        params_file: Some(tuned_sync.clone()),
        ..Overrides::default()
    };
    let scn = from_text(
        text,
        "examples/paper-tracking-random.toml",
        examples_dir,
        &overrides,
    )?;
    let cargs = crate::cmd::commission::Args {
        scenario: PathBuf::from("examples/paper-tracking-random.toml"),
        out: args.out.join("commission"),
        sync: crate::cmd::commission::SyncChoice::Asmc,
        na: 6,
        nb: 7,
        delay: 0,
        ident_duration: 8.0,
        ident_f2: 100.0,
        ident_seed: None,
        dc_gain: crate::limits::DcGainArg(Some(1.0)),
        batch: false,
        f_q: 48.0,
        no_verify: true,
        format: Format::Text,
        jobs: JobsArg::default(),
        rig: crate::rig_args::RigArgs::default(),
    };
    let rig = cargs.rig.open(&scn.plant, scn.interlock, false, true)?;
    let (report, file) = crate::cmd::commission::commission_loaded(&scn, &*rig, &cargs)?;
    crate::cmd::commission::write_outputs(&cargs.out, &report, &file, &scn.spec.name)?;
    let mut doc = String::from(
        "\n## Commissioning (section 3)\n\nIdentified models, FRFs and inverses: [commission/commission.md](commission/commission.md).\n\n",
    );
    for m in &report.models {
        let _ = writeln!(
            doc,
            "- table {} {}: RLS fit {:.1} %, {} unstable zeros (paper G_d: 4)",
            m.table,
            m.dof.name(),
            m.rls.fit_percent,
            m.unstable_count
        );
    }
    Ok((doc, file))
}

/// The valve tuning step (paper 4.1): writes `valves/`, returns the bandwidth table.
fn valve_step(args: &Args) -> anyhow::Result<TableOut> {
    let valves = crate::cmd::tune_valves::tune_and_write(&crate::cmd::tune_valves::Args {
        plant: None,
        plant_addr: None,
        lockstep: false,
        link: crate::link_args::LinkArgs::default(),
        format: Format::Text,
        out: Some(args.out.join("valves")),
        from_current: false,
        table: None,
        target_hz: 125.0,
        target_damping: 0.7,
        // The demo's steps run at once: one bar each would garble the terminal.
        quiet: true,
        jobs: JobsArg::default(),
    })?;
    Ok(TableOut {
        title: "Valve bandwidth before / after tuning, Hz (paper: < 60 before, > 100 after)".into(),
        columns: vec!["min".into(), "max".into()],
        rows: valves
            .tables
            .iter()
            .flat_map(|t| {
                [
                    RowOut {
                        label: format!("table {} before", t.table + 1),
                        paper: vec![None, Some(60.0)],
                        ours: vec![t.bandwidth_before_hz.min, t.bandwidth_before_hz.max],
                    },
                    RowOut {
                        label: format!("table {} after", t.table + 1),
                        paper: vec![Some(100.0), None],
                        ours: vec![t.bandwidth_after_hz.min, t.bandwidth_after_hz.max],
                    },
                ]
            })
            .collect(),
        tripped_at_s: Vec::new(),
    })
}

/// What one experiment adds to the report: its section of `demo.md` and its paper table.
struct ExperimentOut {
    doc: String,
    table: Option<TableOut>,
}

/// One experiment of [`EXPERIMENTS`] with the controller parameters `params`: runs its
/// scenario, writes its report into `<out>/<key>/`.
fn experiment_step(
    args: &Args,
    examples_dir: &Path,
    e: &Experiment,
    params: ControllerParamsFile,
) -> anyhow::Result<ExperimentOut> {
    let overrides = Overrides {
        duration_s: args.quick.then_some(e.quick_s),
        params_file: Some(params),
        ..Overrides::default()
    };
    let scn = from_text(
        e.text,
        &format!("examples/{}.toml", e.key),
        examples_dir,
        &overrides,
    )?;
    let t0 = Instant::now();
    // No bar per experiment: the experiments run at once.
    // On the demo's identical simulated rigs every variant runs (none is left out by a stop).
    let runs = run_scenario(&scn, Supervision::Interlocks, true)
        .with_context(|| format!("experiment {}", e.key))?
        .runs;
    let rd = report_of(&scn, &runs, &[], t0.elapsed().as_secs_f64());
    let dir = args.out.join(e.key);
    ensure_dir(&dir)?;
    report::write_run_report(&dir, &scn, &runs, &rd)?;
    let mut doc = format!(
        "\n## {}\n\nReport: [{}/report.md]({}/report.md).\n\n",
        e.title, e.key, e.key
    );
    let table = compare(e.title, e.comparison, &rd);
    if let Some(t) = &table {
        doc += &render(t, true);
        for v in rd
            .variants
            .iter()
            .filter(|v| v.observer.is_some_and(|o| o.f_q_hz.is_none()))
        {
            let _ = writeln!(
                doc,
                "\nNote: `{}` ran with its observer left out (commissioning's observer-loop check found no f_q with a stability margin for its inverse form), so it equals the inverse alone.",
                v.name
            );
        }
    } else {
        let _ = writeln!(doc, "```text\n{}```", report::metrics_text(&rd));
    }
    Ok(ExperimentOut { doc, table })
}

/// Prints the demo's step lines (`[k/n] what`) on stderr in step order, whatever order the
/// steps finish in: a step's line appears once it and every step before it are done.
struct StepLog {
    quiet: bool,
    steps: usize,
    /// The next line to print and the finished steps waiting for it.
    state: Mutex<(usize, BTreeMap<usize, String>)>,
}

impl StepLog {
    fn new(steps: usize, quiet: bool) -> Self {
        Self {
            quiet,
            steps,
            state: Mutex::new((1, BTreeMap::new())),
        }
    }

    /// Step `k` (from 1), `what`, is done.
    fn done(&self, k: usize, what: &str) {
        if self.quiet {
            return;
        }
        let mut guard = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let (next, waiting) = &mut *guard;
        waiting.insert(k, what.to_string());
        while let Some(line) = waiting.remove(next) {
            eprintln!("[{next}/{}] {line}", self.steps);
            *next += 1;
        }
    }
}

/// Run `shaketable demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.format == Format::Csv {
        anyhow::bail!("--format csv: demo prints text, md or json");
    }
    let pool = args.jobs.pool()?;
    let start = Instant::now();
    ensure_dir(&args.out)?;
    let md = args.format == Format::Md;
    let examples_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let tuned_sync: ControllerParamsFile =
        toml::from_str(SYNC_PARAMS).context("embedded examples/sync-params.toml")?;
    let tracking: ControllerParamsFile =
        toml::from_str(TRACKING_PARAMS).context("examples/tracking-params.toml")?;
    let tracking_sync = ControllerParamsFile {
        sync: tracking.sync,
        ..ControllerParamsFile::default()
    };
    // Step numbers: 1 design, 2 valves, then the experiments in order with the commissioning
    // step just before the first one that needs its models.
    let steps = 3 + EXPERIMENTS.len();
    let first_commissioned = EXPERIMENTS
        .iter()
        .position(|e| e.params == ParamsSource::Commissioned);
    let step_of = |k: usize| 3 + k + usize::from(first_commissioned.is_some_and(|c| k >= c));
    let log = StepLog::new(steps, args.quiet);
    let experiment = |k: usize, params: ControllerParamsFile| {
        let e = &EXPERIMENTS[k];
        let out = experiment_step(&args, &examples_dir, e, params);
        log.done(step_of(k), e.title);
        out
    };
    // Every step is independent of the others but for the experiments that run with the
    // commissioned models: those follow the commissioning step. All run at once on the pool;
    // the report is assembled in step order afterwards.
    let ((design, valves), (independent, commissioned)) = pool.install(|| {
        rayon::join(
            || {
                rayon::join(
                    || {
                        let out = design_summary(&args.out.join("design"));
                        log.done(1, "hydraulic design of section 2");
                        out
                    },
                    || {
                        let out = valve_step(&args);
                        log.done(2, "valve tuning (paper 4.1)");
                        out
                    },
                )
            },
            || {
                rayon::join(
                    || {
                        (0..EXPERIMENTS.len())
                            .into_par_iter()
                            .filter(|&k| EXPERIMENTS[k].params != ParamsSource::Commissioned)
                            .map(|k| {
                                let params = match EXPERIMENTS[k].params {
                                    ParamsSource::TunedSync => tuned_sync.clone(),
                                    _ => ControllerParamsFile::default(),
                                };
                                (k, experiment(k, params))
                            })
                            .collect::<Vec<_>>()
                    },
                    || {
                        let c = first_commissioned?;
                        let commissioning = commission_step(&args, &examples_dir, &tracking_sync);
                        log.done(
                            3 + c,
                            "commissioning (section 3, steps 1-5): identify both tables with ASMC on, design ZPETC, add DOB",
                        );
                        let runs = match &commissioning {
                            Ok((_, file)) => (0..EXPERIMENTS.len())
                                .into_par_iter()
                                .filter(|&k| EXPERIMENTS[k].params == ParamsSource::Commissioned)
                                .map(|k| (k, experiment(k, file.clone())))
                                .collect::<Vec<_>>(),
                            Err(_) => Vec::new(),
                        };
                        Some((commissioning.map(|(doc, _)| doc), runs))
                    },
                )
            },
        )
    });
    // The report in step order; the first failed step (in that order) is the error.
    let mut tables: Vec<TableOut> = Vec::new();
    let mut doc = String::from("# shaketable demo: the paper's system end to end\n\n");
    let (note, design) = design?;
    let _ = writeln!(
        doc,
        "## Section 2: hydraulic design\n\n{note} Full report: [design/design.md](design/design.md).\n"
    );
    doc += &render(&design, true);
    tables.push(design);
    let valve_table = valves?;
    let _ = writeln!(
        doc,
        "\n## Valve tuning (4.1)\n\nStep plots: [valves/](valves/).\n"
    );
    doc += &render(&valve_table, true);
    tables.push(valve_table);
    let mut results: Vec<Option<anyhow::Result<ExperimentOut>>> =
        (0..EXPERIMENTS.len()).map(|_| None).collect();
    for (k, out) in independent {
        results[k] = Some(out);
    }
    let (commissioning, commissioned_runs) = match commissioned {
        Some((c, runs)) => (Some(c), runs),
        None => (None, Vec::new()),
    };
    for (k, out) in commissioned_runs {
        results[k] = Some(out);
    }
    let mut commissioning = commissioning;
    for (k, out) in results.into_iter().enumerate() {
        if EXPERIMENTS[k].params == ParamsSource::Commissioned
            && let Some(c) = commissioning.take()
        {
            doc += &c?;
        }
        let out = out.context("an experiment did not run")?;
        let ExperimentOut { doc: section, table } = out?;
        doc += &section;
        tables.extend(table);
    }
    let wall = start.elapsed().as_secs_f64();
    let _ = writeln!(
        doc,
        "\nTotal wall time {wall:.1} s{}.",
        if args.quick { " (--quick)" } else { "" }
    );
    write_text(&args.out.join("demo.md"), &doc)?;
    match args.format {
        Format::Json => print_json(&tables)?,
        _ => {
            for t in &tables {
                println!("{}", render(t, md));
            }
            println!(
                "demo finished in {wall:.1} s; report: {}",
                args.out.join("demo.md").display()
            );
        }
    }
    Ok(())
}
