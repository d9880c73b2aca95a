//! `shaketable iterate SCENARIO.toml --out DIR`: offline drive iteration
//! (`shaketable::experiment::iteration`): measure the closed-loop FRF of the tables with a
//! periodic multisine in common and differential coordinates, then iterate the drive at
//! reduced level, scale up and iterate again until every table reproduces the scenario's
//! reference on every axis (TRS vs RRS, time-history errors) or the iterations are spent.
//!
//! Writes `DIR/drive-table<N>-<axis>.csv` (each table's iterated drive, the `drive` CSV
//! format), `DIR/drive-common-<axis>.csv` (their mean), `DIR/frf-<axis>.csv` (the measured
//! FRF and coherence), `DIR/params.toml` and `DIR/iterated.toml` (the parameter set and a
//! scenario that `run` plays: `signal = "drive"` with the per-table files), `DIR/iterate.md`
//! (the report) and its figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use shaketable::analysis::trs::ToleranceBand;
use shaketable::experiment::iteration::{
    Acceptance, AxisFrf, IterateParams, IterationMetrics, IterationOutcome, MultisineParams, SyncFloor,
    TargetKind, UpdateParams, iterate,
};
use shaketable::experiment::scenario::{Resample, SignalSpec};
use shaketable::types::Dof;

use crate::csv::write_columns;
use crate::output::{Format, ensure_writable_dir, print_json, write_text};
use crate::plot::{Panel, Series, save};
use crate::scenario_io::{Overrides, load, save_params};

/// Arguments of `shaketable iterate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML: its plant, its reference (the target) and its variants.
    pub(crate) scenario: PathBuf,
    /// Output directory for the drives, the parameter set, the scenario and the report.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// The variant whose controller plays the drive (default: the scenario's first).
    #[arg(long)]
    pub(crate) variant: Option<String>,
    /// Drive updates at most per level (0 to 50).
    #[arg(long, default_value_t = 3, value_parser = crate::limits::int_in(0, 50))]
    pub(crate) iterations: usize,
    /// Levels, fractions of the full-level reference, increasing, comma-separated.
    #[arg(long, default_value = "0.5,1.0", value_delimiter = ',')]
    pub(crate) levels: Vec<f64>,
    /// Relaxation of the update, in (0, 1].
    #[arg(long, default_value_t = UpdateParams::default().relaxation)]
    pub(crate) relaxation: f64,
    /// Largest gain of the regularised FRF inverse (bounds the update where |H| is small).
    #[arg(long, default_value_t = UpdateParams::default().max_gain)]
    pub(crate) max_gain: f64,
    /// Level of the FRF excitation: its peak displacement and acceleration as a fraction of the
    /// reference's, in (0, 1].
    #[arg(long, default_value_t = MultisineParams::default().level)]
    pub(crate) frf_level: f64,
    /// Highest line of the FRF multisine, Hz.
    #[arg(long, default_value_t = MultisineParams::default().f_max_hz)]
    pub(crate) frf_max_hz: f64,
    /// Damping of the response spectra (0.05 = 5 %).
    #[arg(long, default_value_t = 0.05)]
    pub(crate) damping: f64,
    /// Period band of the spectra, s: FIRST,LAST.
    #[arg(long, default_value = "0.05,2.0", value_delimiter = ',')]
    pub(crate) period_band: Vec<f64>,
    /// TRS / RRS tolerance band, percent: LOWER,UPPER.
    #[arg(long, default_value = "-10,30", allow_hyphen_values = true)]
    pub(crate) tolerance: String,
    /// Largest PSA error accepted, %.
    #[arg(long, default_value_t = 10.0)]
    pub(crate) psa_max_error: f64,
    /// Largest RMS of the PSA error over the periods accepted, %.
    #[arg(long, default_value_t = 5.0)]
    pub(crate) psa_rms_error: f64,
    /// Largest time-history RMS error accepted, % of the reference's RMS (acceleration for a
    /// record or a drive, displacement for other references).
    #[arg(long, default_value_t = 15.0)]
    pub(crate) rms_error: f64,
    /// Largest sync RMS per unit level accepted, as a fraction of iteration 0's (0 to 1; 1
    /// accepts any sync error no worse than the un-iterated drive's).
    #[arg(long, default_value_t = 0.2)]
    pub(crate) sync_reduction: f64,
    /// Output format on stdout (text or json).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub(crate) format: Format,
    #[command(flatten)]
    pub(crate) rig: crate::rig_args::RigArgs,
}

/// The JSON of `iterate --format json`.
#[derive(Debug, serde::Serialize)]
struct IterateJson<'a> {
    scenario: String,
    variant: String,
    levels: Vec<f64>,
    target: TargetKind,
    acceptance: &'a Acceptance,
    iterations: &'a [IterationMetrics],
    accepted: bool,
    stopped: Option<String>,
    #[serde(rename = "final")]
    last: &'a IterationMetrics,
    drive_files: Vec<String>,
    frf: Vec<FrfSummary>,
    scenario_file: String,
    rig: String,
    /// The sync error with the tables at rest (null with one table).
    sync_floor: Option<&'a SyncFloor>,
}

#[derive(Debug, serde::Serialize)]
struct FrfSummary {
    axis: String,
    file: String,
    lines: usize,
    band_hz: [f64; 2],
    excitation_peak_m: [f64; 2],
    min_coherence: [f64; 2],
}

fn acceptance_of(args: &Args, target: TargetKind) -> anyhow::Result<Acceptance> {
    let band = ToleranceBand::parse_percent(&args.tolerance).context("--tolerance")?;
    let [t0, t1] = args.period_band[..] else {
        bail!("--period-band: give FIRST,LAST in s (e.g. 0.05,2.0)");
    };
    if !(t0 > 0.0 && t1 > t0 && t1.is_finite()) {
        bail!("--period-band: {t0},{t1} is not 0 < FIRST < LAST");
    }
    if !(0.0..=1.0).contains(&args.sync_reduction) {
        bail!("--sync-reduction: {} is not in [0, 1]", args.sync_reduction);
    }
    if !(args.damping > 0.0 && args.damping < 1.0) {
        bail!("--damping: {} is not in (0, 1)", args.damping);
    }
    for (name, v) in [
        ("--psa-max-error", args.psa_max_error),
        ("--psa-rms-error", args.psa_rms_error),
        ("--rms-error", args.rms_error),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{name}: {v} is not a percentage >= 0");
        }
    }
    Ok(Acceptance {
        damping: args.damping,
        period_band_s: [t0, t1],
        band,
        psa_error_max_pct: args.psa_max_error,
        psa_error_rms_pct: args.psa_rms_error,
        rms_error_pct: args.rms_error,
        target,
        sync_reduction: Some(args.sync_reduction),
        ..Acceptance::default()
    })
}

/// Run `shaketable iterate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        bail!("--format: iterate prints text or json");
    }
    let overrides = Overrides {
        tables: args.rig.rig_file_tables()?,
        ..Overrides::default()
    };
    let scn = load(&args.scenario, &overrides)?;
    crate::scenario_io::refuse_table_drives(&scn, "iterate")?;
    let variant = match &args.variant {
        Some(name) => scn
            .spec
            .variants
            .iter()
            .find(|v| &v.name == name)
            .with_context(|| {
                format!(
                    "--variant {}: the scenario has the variants {}",
                    shaketable::limits::clip(name),
                    scn.spec
                        .variants
                        .iter()
                        .map(|v| format!("`{}`", v.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?,
        None => scn
            .spec
            .variants
            .first()
            .with_context(|| format!("{}: the scenario has no [[variant]]", scn.source))?,
    };
    let dofs: Vec<usize> = (0..scn.tracked.len()).filter(|&j| scn.tracked[j]).collect();
    if dofs.is_empty() {
        bail!("{}: the scenario has no reference to iterate", scn.source);
    }
    let refs = scn.spec.references();
    let target = if refs
        .iter()
        .any(|(_, s)| matches!(s, SignalSpec::Record { .. } | SignalSpec::Drive { .. }))
    {
        TargetKind::Acceleration
    } else {
        TargetKind::Displacement
    };
    let acceptance = acceptance_of(&args, target)?;
    crate::scenario_io::check_run_memory(
        &format!("{}: iteration runs of {} s", scn.source, scn.spec.duration_s),
        scn.spec.duration_s,
        &scn.plant,
        3,
        "use a shorter duration_s",
    )?;
    ensure_writable_dir(&args.out)?;
    let rig = args.rig.open(&scn.plant, scn.interlock, false, true)?;
    let setup = scn
        .variant(&variant.name)
        .context("the chosen variant is the scenario's")?
        .setup()?;
    let limits = scn.limits;
    let params = IterateParams {
        levels: args.levels.clone(),
        iterations: args.iterations,
        update: UpdateParams {
            relaxation: args.relaxation,
            max_gain: args.max_gain,
            ..UpdateParams::default()
        },
        frf: MultisineParams {
            level: args.frf_level,
            f_max_hz: args.frf_max_hz,
            ..MultisineParams::default()
        },
        acceptance: acceptance.clone(),
        skip: scn.skip,
    };
    let text = args.format == Format::Text;
    let mut show = |m: &IterationMetrics| {
        if text {
            eprintln!("{}", iteration_line(m));
        }
    };
    let target_states = scn.reference.to_states();
    let outcome = iterate(
        &*rig,
        setup,
        &target_states,
        &dofs,
        &limits,
        &scn.interlock.sync_error,
        &params,
        &mut show,
    )
    .with_context(|| format!("{}: variant `{}`", scn.source, variant.name))?;
    let files = write_outputs(&args, &scn, &variant.name, &dofs, &outcome, &acceptance)?;
    let json = IterateJson {
        scenario: scn.spec.name.clone(),
        variant: variant.name.clone(),
        levels: args.levels.clone(),
        target,
        acceptance: &acceptance,
        iterations: &outcome.iterations,
        accepted: outcome.accepted,
        stopped: outcome.stopped.clone(),
        last: &outcome.last.metrics,
        drive_files: files.drives.clone(),
        frf: files.frf,
        scenario_file: files.scenario.clone(),
        rig: args.rig.describe(true),
        sync_floor: outcome.sync_floor.as_ref(),
    };
    match args.format {
        Format::Json => print_json(&json)?,
        _ => {
            print!("{}", summary(&json));
            println!("wrote {}", args.out.display());
        }
    }
    Ok(())
}

fn iteration_line(m: &IterationMetrics) -> String {
    let mut s = format!("iteration {} (level {}):", m.iteration, m.level);
    for t in &m.tables {
        let _ = write!(
            s,
            " t{} {}: PSA max {:.1} % rms {:.1} %, acc rms {:.1} %, disp rms {:.3} mm;",
            t.table,
            t.axis,
            t.psa_error_max_pct,
            t.psa_error_rms_pct,
            t.acc_rms_error_pct,
            t.disp_rms_error_m * 1e3
        );
    }
    let _ = write!(
        s,
        " sync rms {:.4} mm max {:.4} mm ({:.3} of iteration 0's per unit level){}",
        m.sync.rms_m * 1e3,
        m.sync.max_m * 1e3,
        m.sync_ratio,
        if m.accepted { " (accepted)" } else { "" }
    );
    s
}

fn summary(j: &IterateJson<'_>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} with `{}`, levels {:?}: {}",
        j.scenario,
        j.variant,
        j.levels,
        if j.accepted { "accepted" } else { "not accepted" }
    );
    let _ = writeln!(
        s,
        "| iteration | level | table | axis | PSA max (%) | PSA RMS (%) | acc RMS (%) | acc peak (%) | disp RMS (mm) | sync RMS (mm) | sync max (mm) | sync RMS / level (mm) |\n|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for m in j.iterations {
        for t in &m.tables {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:+.2} | {:.4} | {:.4} | {:.4} | {:.4} |",
                m.iteration,
                m.level,
                t.table,
                t.axis,
                t.psa_error_max_pct,
                t.psa_error_rms_pct,
                t.acc_rms_error_pct,
                t.acc_peak_error_pct,
                t.disp_rms_error_m * 1e3,
                m.sync.rms_m * 1e3,
                m.sync.max_m * 1e3,
                m.sync.rms_m * 1e3 / m.level
            );
        }
    }
    let first = &j.iterations[0];
    let _ = writeln!(
        s,
        "\nsync RMS per unit level: iteration 0 {:.4} mm, final {:.4} mm (ratio {:.3})",
        first.sync.rms_m * 1e3 / first.level,
        j.last.sync.rms_m * 1e3 / j.last.level,
        (j.last.sync.rms_m / j.last.level) / (first.sync.rms_m / first.level)
    );
    if let Some(floor) = j.sync_floor {
        let _ = writeln!(
            s,
            "sync at rest (same controller, no motion): RMS {:.4} mm, max {:.4} mm; about its mean (what no drive removes) {:.4} mm RMS = {:.3} of iteration 0's per unit level, the smallest ratio reachable at level 1",
            floor.at_rest.rms_m * 1e3,
            floor.at_rest.max_m * 1e3,
            floor.random_rms_m * 1e3,
            floor.ratio_at_full_level
        );
        if let Some(target) = j.acceptance.sync_reduction
            && target < floor.ratio_at_full_level
        {
            let _ = writeln!(
                s,
                "note: the sync criterion ({target} of iteration 0's) is below the floor at rest: it cannot be met at level 1 with this controller"
            );
        }
    }
    if let Some(why) = &j.stopped {
        let _ = writeln!(s, "stopped: {why}");
    }
    let _ = writeln!(s, "drives: {}", j.drive_files.join(", "));
    let _ = writeln!(s, "scenario that `run` plays: {}", j.scenario_file);
    s
}

struct Written {
    drives: Vec<String>,
    frf: Vec<FrfSummary>,
    scenario: String,
}

fn write_frf(dir: &Path, frf: &AxisFrf) -> anyhow::Result<FrfSummary> {
    let axis = Dof::ALL[frf.dof].name();
    let file = format!("frf-{axis}.csv");
    let col = |o: usize, i: usize, phase: bool| -> Vec<f64> {
        frf.h
            .iter()
            .map(|h| {
                if phase {
                    h[o][i].arg().to_degrees()
                } else {
                    h[o][i].norm()
                }
            })
            .collect()
    };
    let g = |i: usize| frf.coherence.iter().map(|c| c[i]).collect::<Vec<f64>>();
    write_columns(
        &dir.join(&file),
        &[
            "f_hz",
            "cc_mag",
            "cc_phase_deg",
            "dc_mag",
            "dc_phase_deg",
            "cd_mag",
            "cd_phase_deg",
            "dd_mag",
            "dd_phase_deg",
            "coherence_common",
            "coherence_differential",
        ],
        &[
            &frf.freq_hz,
            &col(0, 0, false),
            &col(0, 0, true),
            &col(1, 0, false),
            &col(1, 0, true),
            &col(0, 1, false),
            &col(0, 1, true),
            &col(1, 1, false),
            &col(1, 1, true),
            &g(0),
            &g(1),
        ],
    )?;
    let f = &frf.freq_hz;
    let lo = |i: usize| frf.coherence.iter().map(|c| c[i]).fold(1.0_f64, f64::min);
    let mag = |o, i| col(o, i, false);
    let panels = [
        Panel::new(
            &format!("closed-loop FRF on {axis}, common (c) and differential (d) coordinates"),
            "frequency (Hz)",
            "|H|",
        )
        .log_x()
        .log_y()
        .with(Series::new("c <- c", f, &mag(0, 0)))
        .with(Series::new("d <- d", f, &mag(1, 1)))
        .with(Series::new("d <- c", f, &mag(1, 0)))
        .with(Series::new("c <- d", f, &mag(0, 1))),
        Panel::new("coherence", "frequency (Hz)", "gamma^2")
            .log_x()
            .with(Series::new("common", f, &g(0)))
            .with(Series::new("differential", f, &g(1))),
    ];
    save(&panels, &dir.join(format!("frf-{axis}")))?;
    Ok(FrfSummary {
        axis: axis.to_string(),
        file,
        lines: f.len(),
        band_hz: [f[0], f[f.len() - 1]],
        excitation_peak_m: frf.excitation_peak,
        min_coherence: [lo(0), lo(1)],
    })
}

fn write_outputs(
    args: &Args,
    scn: &crate::scenario_io::LoadedScenario,
    variant: &str,
    dofs: &[usize],
    o: &IterationOutcome,
    acceptance: &Acceptance,
) -> anyhow::Result<Written> {
    let dir = &args.out;
    let drives = &o.last.drives;
    let dt = drives.dt;
    let n = drives.len();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let mut files = Vec::new();
    let mut spec = scn.spec.clone();
    spec.reference.clear();
    // The drive at the level it was iterated at (the last played: full level unless the
    // iteration stopped below it or the levels end below 1).
    let full = drives.clone();
    for &j in dofs {
        let axis = Dof::ALL[j].name();
        let mut tables = Vec::new();
        for table in 0..full.tables.len() {
            let file = format!("drive-table{}-{axis}.csv", table + 1);
            let tr = full.trajectory(table, j);
            write_columns(
                &dir.join(&file),
                &["t", "pos", "vel", "acc"],
                &[&t, &tr.pos, &tr.vel, &tr.acc],
            )?;
            files.push(file.clone());
            tables.push(file);
        }
        let mean: Vec<f64> = (0..n)
            .map(|k| full.tables.iter().map(|d| d[k][j]).sum::<f64>() / full.tables.len() as f64)
            .collect();
        let common = shaketable::signals::trajectory::Trajectory::from_position(mean, dt);
        let file = format!("drive-common-{axis}.csv");
        write_columns(
            &dir.join(&file),
            &["t", "pos", "vel", "acc"],
            &[&t, &common.pos, &common.vel, &common.acc],
        )?;
        spec.reference.insert(
            axis.to_string(),
            SignalSpec::Drive {
                file,
                resample: Resample::default(),
                tables: if full.tables.len() > 1 { tables } else { Vec::new() },
            },
        );
    }
    let frf = o
        .frf
        .iter()
        .map(|a| write_frf(dir, a))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // The parameter set and the scenario that plays the iterated drive.
    save_params(&dir.join("params.toml"), &scn.params)?;
    spec.params = Some("params.toml".into());
    spec.name = format!("{}-iterated", scn.spec.name);
    spec.description = format!(
        "{}: the drive iterated by `shaketable iterate` with `{variant}` (FRF in frf-*.csv)",
        scn.spec.name
    );
    spec.variants.retain(|v| v.name == variant);
    let scenario_text = format!(
        "# Written by `shaketable iterate {}`: the iterated drive of every table at level {} of the\n# reference, played by `shaketable run iterated.toml`.\n{}",
        args.scenario.display(),
        o.last.metrics.level,
        toml::to_string(&spec).context("cannot serialize the iterated scenario")?
    );
    write_text(&dir.join("iterated.toml"), &scenario_text)?;
    let report = report(scn, variant, dofs, o, acceptance, &frf, dir)?;
    write_text(&dir.join("iterate.md"), &report)?;
    Ok(Written {
        drives: files,
        frf,
        scenario: "iterated.toml".into(),
    })
}

fn report(
    scn: &crate::scenario_io::LoadedScenario,
    variant: &str,
    dofs: &[usize],
    o: &IterationOutcome,
    acc: &Acceptance,
    frf: &[FrfSummary],
    dir: &Path,
) -> anyhow::Result<String> {
    let mut s = String::new();
    let _ = writeln!(s, "# Drive iteration of `{}` with `{variant}`\n", scn.spec.name);
    let _ = writeln!(
        s,
        "Acceptance per table and axis: TRS vs RRS at {} % damping over {}-{} s ({} periods) within {:+.0} % / {:+.0} %, PSA error max <= {} % and RMS <= {} %, {} RMS error <= {} % of the reference's{}. **{}** after {} played drives.\n",
        100.0 * acc.damping,
        acc.period_band_s[0],
        acc.period_band_s[1],
        acc.periods,
        100.0 * acc.band.lower,
        100.0 * acc.band.upper,
        acc.psa_error_max_pct,
        acc.psa_error_rms_pct,
        match acc.target {
            TargetKind::Acceleration => "acceleration",
            TargetKind::Displacement => "displacement",
        },
        acc.rms_error_pct,
        acc.sync_reduction.map_or_else(String::new, |r| format!(
            "; sync RMS per unit level at most {r} of iteration 0's"
        )),
        if o.accepted { "Accepted" } else { "Not accepted" },
        o.iterations.len()
    );
    let _ = writeln!(s, "## FRF (periodic multisine, common and differential)\n");
    let _ = writeln!(
        s,
        "| axis | lines | band (Hz) | excitation peak common / differential (mm) | lowest coherence common / differential | file |\n|---|---:|---|---|---|---|"
    );
    for f in frf {
        let _ = writeln!(
            s,
            "| {} | {} | {:.3}-{:.2} | {:.3} / {:.3} | {:.3} / {:.3} | [{}]({}) ![](frf-{}.svg) |",
            f.axis,
            f.lines,
            f.band_hz[0],
            f.band_hz[1],
            f.excitation_peak_m[0] * 1e3,
            f.excitation_peak_m[1] * 1e3,
            f.min_coherence[0],
            f.min_coherence[1],
            f.file,
            f.file,
            f.axis
        );
    }
    if let Some(why) = &o.stopped {
        let _ = writeln!(s, "\nThe iteration stopped: {why}.");
    }
    let _ = writeln!(s, "\n## Error per iteration\n");
    let rows = summary(&IterateJson {
        scenario: scn.spec.name.clone(),
        variant: variant.to_string(),
        levels: o.iterations.iter().map(|m| m.level).collect(),
        target: acc.target,
        acceptance: acc,
        iterations: &o.iterations,
        accepted: o.accepted,
        stopped: o.stopped.clone(),
        last: &o.last.metrics,
        drive_files: Vec::new(),
        frf: Vec::new(),
        scenario_file: "iterated.toml".into(),
        rig: String::new(),
        sync_floor: o.sync_floor.as_ref(),
    });
    let table: String = rows
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| format!("{l}\n"))
        .collect();
    let _ = writeln!(s, "{table}");
    // Error per iteration.
    let it: Vec<f64> = o.iterations.iter().map(|m| m.iteration as f64).collect();
    let mut psa = Panel::new("PSA error max per iteration", "iteration", "%");
    let mut th = Panel::new(
        "acceleration RMS error per iteration",
        "iteration",
        "% of the reference's RMS",
    );
    for (k, t) in o.last.metrics.tables.iter().enumerate() {
        let label = format!("table {} {}", t.table, t.axis);
        let col = |g: fn(&shaketable::experiment::iteration::AxisMetrics) -> f64| {
            o.iterations.iter().map(|m| g(&m.tables[k])).collect::<Vec<f64>>()
        };
        psa = psa.with(Series::points(label.clone(), &it, &col(|a| a.psa_error_max_pct)));
        th = th.with(Series::points(label, &it, &col(|a| a.acc_rms_error_pct)));
    }
    let sync = Panel::new("sync RMS per unit level", "iteration", "mm").with(Series::points(
        "sync RMS / level",
        &it,
        &o.iterations
            .iter()
            .map(|m| m.sync.rms_m * 1e3 / m.level)
            .collect::<Vec<f64>>(),
    ));
    save(&[psa, th, sync], &dir.join("iterate-errors"))?;
    let _ = writeln!(s, "![error per iteration](iterate-errors.svg)\n");
    // TRS vs RRS.
    let _ = writeln!(s, "## TRS vs RRS (final drive, level {})\n", o.last.metrics.level);
    let mut panels = Vec::new();
    for sp in &o.last.spectra {
        let periods: Vec<f64> = sp.points.iter().map(|p| p.period_s).collect();
        let rrs: Vec<f64> = sp.points.iter().map(|p| p.rrs).collect();
        let trs: Vec<f64> = sp.points.iter().map(|p| p.trs).collect();
        let first: Vec<f64> = o
            .first
            .spectra
            .iter()
            .find(|f| f.table == sp.table && f.axis == sp.axis)
            .map(|f| {
                f.points
                    .iter()
                    .map(|p| p.trs * o.last.metrics.level / o.first.metrics.level)
                    .collect()
            })
            .unwrap_or_default();
        panels.push(
            Panel::new(
                &format!(
                    "table {} {}: TRS vs RRS, {} % damping, band {:+.0} % / {:+.0} %",
                    sp.table,
                    sp.axis,
                    100.0 * acc.damping,
                    100.0 * acc.band.lower,
                    100.0 * acc.band.upper
                ),
                "period (s)",
                "PSA (m/s^2)",
            )
            .log_x()
            .log_y()
            .with(Series::new("RRS (target)", &periods, &rrs))
            .with(Series::new(
                "RRS lower",
                &periods,
                &rrs.iter().map(|r| r * (1.0 + acc.band.lower)).collect::<Vec<_>>(),
            ))
            .with(Series::new(
                "RRS upper",
                &periods,
                &rrs.iter().map(|r| r * (1.0 + acc.band.upper)).collect::<Vec<_>>(),
            ))
            .with(Series::new(
                "TRS iteration 0 (scaled to the level)",
                &periods,
                &first,
            ))
            .with(Series::new("TRS final", &periods, &trs)),
        );
    }
    save(&panels, &dir.join("iterate-trs"))?;
    let _ = writeln!(s, "![TRS vs RRS](iterate-trs.svg)\n");
    // Overlays over the strong-motion window.
    let _ = writeln!(
        s,
        "## Acceleration and displacement over the strong-motion window (final drive)\n"
    );
    let rec = &o.last.recording;
    let level = o.last.metrics.level;
    let mut overlays = Vec::new();
    for &j in dofs {
        let axis = Dof::ALL[j].name();
        let n = rec.len().min(scn.reference.len());
        let xt: Vec<f64> = (0..n).map(|k| scn.reference.pos(k)[j] * level).collect();
        let at = shaketable::experiment::iteration::acceleration_of(&xt, rec.dt);
        let (a, b) = shaketable::analysis::metrics::strong_motion_window(&at);
        let time: Vec<f64> = (a..=b).map(|k| k as f64 * rec.dt).collect();
        let mut pa = Panel::new(&format!("{axis} acceleration"), "time (s)", "m/s^2").with(Series::new(
            "target",
            &time,
            &at[a..=b],
        ));
        let mut px = Panel::new(&format!("{axis} displacement"), "time (s)", "mm").with(Series::new(
            "target",
            &time,
            &xt[a..=b].iter().map(|v| v * 1e3).collect::<Vec<_>>(),
        ));
        for (t, table) in rec.tables.iter().enumerate() {
            let x: Vec<f64> = table.pose[..n].iter().map(|p| p[j]).collect();
            let acc_t = shaketable::experiment::iteration::acceleration_of(&x, rec.dt);
            pa = pa.with(Series::new(format!("table {}", t + 1), &time, &acc_t[a..=b]));
            px = px.with(Series::new(
                format!("table {}", t + 1),
                &time,
                &x[a..=b].iter().map(|v| v * 1e3).collect::<Vec<_>>(),
            ));
        }
        overlays.push(pa);
        overlays.push(px);
    }
    save(&overlays, &dir.join("iterate-overlay"))?;
    let _ = writeln!(s, "![overlays](iterate-overlay.svg)\n");
    let _ = writeln!(
        s,
        "The iterated drives at full level are `drive-table<N>-<axis>.csv`; `shaketable run {}` plays them.",
        dir.join("iterated.toml").display()
    );
    Ok(s)
}
