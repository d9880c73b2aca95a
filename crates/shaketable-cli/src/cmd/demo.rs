//! `shaketable demo`: the project's main job on its built-in default — the paper's system end
//! to end on the reference plant: the section-2 design, valve tuning, the IFS/GBC phases,
//! commissioning, the synchronization and tracking experiments and the El Centro compound run,
//! printing the paper's Tables 2-6 with ours beside them and writing the full report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use shaketable::design::DesignReport;
use shaketable::experiment::params_file::ControllerParamsFile;

use crate::cmd::run::{RunReport, Supervision, report_of, run_scenario};
use crate::output::{Format, ensure_dir, print_json, write_text};
use crate::report;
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
    /// No progress bars.
    #[arg(long, short)]
    pub quiet: bool,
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
            paper: [
                [2.8e4, 500.0, 500.0],
                [2.6e4, 200.0, 200.0],
                [4.8e4, 1.4e4, 1200.0],
                [2.7e4, 2000.0, 1000.0],
            ],
        },
        quick_s: 16.0,
        params: ParamsSource::None,
    },
    Experiment {
        key: "paper-ifs-gbc-random",
        title: "Table 3: maximum forces under random motion (none / IFS / IFS+GBC)",
        text: include_str!("../../../../examples/paper-ifs-gbc-random.toml"),
        comparison: Comparison::Forces {
            paper: [
                [2.5e4, 3000.0, 3000.0],
                [2.3e4, 600.0, 600.0],
                [4.4e4, 1.4e4, 3000.0],
                [2.2e4, 1000.0, 1000.0],
            ],
        },
        quick_s: 16.0,
        params: ParamsSource::None,
    },
    Experiment {
        key: "paper-sync-sine-12hz",
        title: "Fig. 18: max synchronization error, 2 mm 12 Hz sine (none / SMC / ASMC)",
        text: include_str!("../../../../examples/paper-sync-sine-12hz.toml"),
        comparison: Comparison::Sync {
            max: [1.301, 0.866, 0.3],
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
            max: [0.2888, 0.1994, 0.0306],
            rms: Some([0.0854, 0.056, 0.0089]),
        },
        quick_s: 3.0,
        params: ParamsSource::TunedSync,
    },
    Experiment {
        key: "paper-tracking-sine-20hz",
        title: "Fig. 24: max tracking error, 1.5 mm 20 Hz sine (traditional / FF / FF+DOB / preview+DOB)",
        text: include_str!("../../../../examples/paper-tracking-sine-20hz.toml"),
        comparison: Comparison::Tracking {
            max: [[2.328, 2.18], [0.7435, 0.5042], [0.3169, 0.2109]],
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
            max: [[0.735, 0.8015], [0.4405, 0.4848], [0.181, 0.2331]],
            rms: Some([[0.2425, 0.2514], [0.1173, 0.1227], [0.0454, 0.05]]),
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
/// sync gains;
/// writes `commission/` and returns the parameter file with the models.
fn commission_step(
    args: &Args,
    examples_dir: &Path,
    tuned_sync: &ControllerParamsFile,
    doc: &mut String,
) -> anyhow::Result<ControllerParamsFile> {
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
        batch: false,
        f_q: 48.0,
        no_verify: true,
        format: Format::Text,
    };
    let (report, file) = crate::cmd::commission::commission_loaded(&scn, &cargs)?;
    crate::cmd::commission::write_outputs(&cargs.out, &report, &file, &scn.spec.name)?;
    let _ = writeln!(
        doc,
        "\n## Commissioning (section 3)\n\nIdentified models, FRFs and inverses: [commission/commission.md](commission/commission.md).\n"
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
    Ok(file)
}

/// Run `shaketable demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.format == Format::Csv {
        anyhow::bail!("--format csv: demo prints text, md or json");
    }
    let start = Instant::now();
    ensure_dir(&args.out)?;
    let md = args.format == Format::Md;
    let examples_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut tables: Vec<TableOut> = Vec::new();
    let mut doc = String::from("# shaketable demo: the paper's system end to end\n\n");
    let steps = 3 + EXPERIMENTS.len();
    let say = |k: usize, what: &str| {
        if !args.quiet {
            eprintln!("[{k}/{steps}] {what}");
        }
    };

    say(1, "hydraulic design of section 2");
    let (note, design) = design_summary(&args.out.join("design"))?;
    let _ = writeln!(
        doc,
        "## Section 2: hydraulic design\n\n{note} Full report: [design/design.md](design/design.md).\n"
    );
    doc += &render(&design, true);
    tables.push(design);

    say(2, "valve tuning (paper 4.1)");
    let valves = crate::cmd::tune_valves::tune_and_write(&crate::cmd::tune_valves::Args {
        plant: None,
        format: Format::Text,
        out: Some(args.out.join("valves")),
        from_current: false,
        table: None,
        target_hz: 125.0,
        target_damping: 0.7,
        quiet: args.quiet,
    })?;
    let valve_table = TableOut {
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
    };
    let _ = writeln!(
        doc,
        "\n## Valve tuning (4.1)\n\nStep plots: [valves/](valves/).\n"
    );
    doc += &render(&valve_table, true);
    tables.push(valve_table);

    let tuned_sync: ControllerParamsFile =
        toml::from_str(SYNC_PARAMS).context("embedded examples/sync-params.toml")?;
    let mut commissioned: Option<ControllerParamsFile> = None;
    for (k, e) in EXPERIMENTS.iter().enumerate() {
        if e.params == ParamsSource::Commissioned && commissioned.is_none() {
            say(
                3 + k,
                "commissioning (section 3, steps 1-5): identify both tables with ASMC on, design ZPETC, add DOB",
            );
            let tracking: ControllerParamsFile =
                toml::from_str(TRACKING_PARAMS).context("examples/tracking-params.toml")?;
            let tracking_sync = ControllerParamsFile {
                sync: tracking.sync,
                ..ControllerParamsFile::default()
            };
            let file = commission_step(&args, &examples_dir, &tracking_sync, &mut doc)?;
            commissioned = Some(file);
        }
        say(3 + k + usize::from(commissioned.is_some()), e.title);
        let params = match e.params {
            ParamsSource::None => ControllerParamsFile::default(),
            ParamsSource::TunedSync => tuned_sync.clone(),
            ParamsSource::Commissioned => commissioned.clone().unwrap_or_default(),
        };
        let overrides = Overrides {
            duration_s: args.quick.then_some(e.quick_s),
            params_file: Some(params),
            ..Overrides::default()
        };
        let scn = from_text(
            e.text,
            &format!("examples/{}.toml", e.key),
            &examples_dir,
            &overrides,
        )?;
        let t0 = Instant::now();
        let runs = run_scenario(&scn, Supervision::Interlocks, args.quiet)
            .with_context(|| format!("experiment {}", e.key))?;
        let rd = report_of(&scn, &runs, t0.elapsed().as_secs_f64());
        let dir = args.out.join(e.key);
        ensure_dir(&dir)?;
        report::write_run_report(&dir, &scn, &runs, &rd)?;
        let _ = writeln!(
            doc,
            "\n## {}\n\nReport: [{}/report.md]({}/report.md).\n",
            e.title, e.key, e.key
        );
        if let Some(t) = compare(e.title, e.comparison, &rd) {
            doc += &render(&t, true);
            tables.push(t);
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
