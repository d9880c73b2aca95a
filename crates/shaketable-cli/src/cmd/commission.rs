//! `shaketable commission SCENARIO.toml --out DIR`: the five-step procedure of section 3 on the
//! simulated plant of the scenario (see `shaketable::experiment::commission`).
//!
//! Writes `DIR/params.toml` (the scenario's parameter file with the identified models installed,
//! read by `run`), `DIR/commission.md` (the report) and `DIR/frf-table<N>-<dof>.{svg,png}`
//! (identified model vs the Welch H1 of the identification record). The scenario's reference is
//! played as the verification run with the six tracking variants
//! (`shaketable::experiment::commission::tracking_variants`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use shaketable::analysis::phase::unwrap_deg;
use shaketable::experiment::commission::{
    CommissionParams, CommissionReport, CommissionTarget, IdentifiedModel, commission,
};
use shaketable::experiment::params_file::ControllerParamsFile;
use shaketable::experiment::scenario::{ScenarioSpec, SyncGains, SyncLaw};
use shaketable::experiment::variant;
use shaketable::types::Dof;

use crate::jobs::JobsArg;
use crate::output::{Format, ensure_dir, print_json, read_text, write_text};
use crate::plot::{Panel, Series, save};
use crate::scenario_io::{Overrides, load, save_params};

/// Arguments of `shaketable commission`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML: its plant, its parameter file (sync gains), the DOFs with a reference
    /// (identified) and the reference (played as the verification run).
    pub(crate) scenario: PathBuf,
    /// Output directory for params.toml, commission.md and the FRF plots.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Synchronization law during identification (step 1): Table 4's ASMC (gains from the
    /// parameter file when present), SMC, or none.
    #[arg(long, value_enum, default_value_t = SyncChoice::Asmc)]
    pub(crate) sync: SyncChoice,
    /// Number of a coefficients (poles) of the ARX models (eq 20), 0 to 100; the paper's eq 43
    /// has 6.
    #[arg(long, default_value_t = 6, value_parser = crate::limits::int_in(0, shaketable::ident::arx::MAX_ORDER))]
    pub(crate) na: usize,
    /// Number of b coefficients (eq 20), 1 to 100; 7 gives eq 43's 6 zeros.
    #[arg(long, default_value_t = 7, value_parser = crate::limits::int_in(1, shaketable::ident::arx::MAX_ORDER))]
    pub(crate) nb: usize,
    /// Input delay of the ARX models, samples (0 to 10000).
    #[arg(long, default_value_t = 0, value_parser = crate::limits::int_in(0, shaketable::ident::arx::MAX_DELAY))]
    pub(crate) delay: usize,
    /// Length of the identification run (random +-1 mm, 0.1-100 Hz), s (above 0, at most 600).
    #[arg(long, default_value_t = 8.0, value_parser = crate::limits::positive_up_to(600.0, "s"))]
    pub(crate) ident_duration: f64,
    /// Upper band edge of the identification signal, Hz (above 0, below the Nyquist frequency).
    #[arg(long, default_value_t = 100.0, value_parser = crate::limits::positive_up_to(1e5, "Hz"))]
    pub(crate) ident_f2: f64,
    /// Seed of the identification signal's random phases (default: the scenario's seed + 1000;
    /// the observer check and tuning runs use seed + 1 and + 2): a second identification with
    /// another seed shows how much the installed model, and so the inverse, depends on the
    /// particular record.
    #[arg(long)]
    pub(crate) ident_seed: Option<u64>,
    /// DC gain the ARX fits are held to, `B(1)/A(1) = G` (an exact equality-constrained least
    /// squares), or `free`: the position loop settles where it is told, so 1 by default.
    #[arg(long, value_name = "G|free", default_value = "1", value_parser = crate::limits::dc_gain)]
    pub(crate) dc_gain: crate::limits::DcGainArg,
    /// Install the batch least-squares model instead of the RLS one.
    #[arg(long)]
    pub(crate) batch: bool,
    /// Q-filter frequency of the disturbance observer (eq 37), Hz (above 0, below the Nyquist
    /// frequency).
    #[arg(long, default_value_t = 48.0, value_parser = crate::limits::positive_up_to(1e5, "Hz"))]
    pub(crate) f_q: f64,
    /// Skip the verification run (identification and inverse design only).
    #[arg(long)]
    pub(crate) no_verify: bool,
    /// Output format on stdout (text or json).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub(crate) format: Format,
    #[command(flatten)]
    pub(crate) jobs: JobsArg,
    #[command(flatten)]
    pub(crate) rig: crate::rig_args::RigArgs,
}

/// Sync law used while commissioning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SyncChoice {
    Asmc,
    Smc,
    None,
}

/// Run `shaketable commission`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !matches!(args.format, Format::Text | Format::Json) {
        bail!("--format: commission prints text or json");
    }
    let pool = args.jobs.pool()?;
    // The scenario's parameter file when it exists already (tuned sync gains, earlier models),
    // an empty one otherwise: commissioning writes it.
    let text = read_text(&args.scenario)?;
    let spec: ScenarioSpec = crate::scenario_io::parse_toml(&text)
        .with_context(|| format!("{}: invalid scenario", args.scenario.display()))?;
    let dir = args.scenario.parent().unwrap_or(Path::new(".")).to_path_buf();
    let existing = spec.params.as_ref().map(|p| dir.join(p)).filter(|p| p.exists());
    let overrides = Overrides {
        params_file: existing.is_none().then(ControllerParamsFile::default),
        params: existing,
        tables: args.rig.rig_file_tables()?,
        ..Overrides::default()
    };
    let scn = load(&args.scenario, &overrides)?;
    crate::scenario_io::check_run_memory(
        &format!(
            "{}: an identification run of {} s",
            scn.source, args.ident_duration
        ),
        args.ident_duration,
        &scn.plant,
        1,
        "use a shorter --ident-duration",
    )?;
    let rig = args.rig.open(&scn.plant, scn.interlock, false, true)?;
    let (report, file) = pool.install(|| commission_loaded(&scn, &*rig, &args))?;
    write_outputs(&args.out, &report, &file, &scn.spec.name)?;
    match args.format {
        Format::Json => print_json(&report)?,
        _ => print!("{}", markdown(&report, &scn.spec.name)),
    }
    Ok(())
}

fn frf_panels(m: &IdentifiedModel) -> Vec<Panel> {
    let f: Vec<f64> = m.frf.iter().map(|p| p.f_hz).collect();
    let col = |g: fn(&shaketable::experiment::commission::FrfPoint) -> f64| {
        m.frf.iter().map(g).collect::<Vec<f64>>()
    };
    let title = format!(
        "table {} {}: identified closed loop vs Welch H1 and the paper's eq 43",
        m.table,
        m.dof.name()
    );
    // The paper's identified model of the same table (eq 43: G_d for table 1, G_d2 for table 2,
    // its printed gain sign corrected, see docs/paper-errata.md, "Eq 43"), to compare the shape
    // of the measured loop with the paper's.
    let paper = if m.table == 1 {
        shaketable::paper::models::g_d()
    } else {
        shaketable::paper::models::g_d2()
    };
    let paper_label = if m.table == 1 {
        "paper G_d (eq 43)"
    } else {
        "paper G_d2 (eq 43)"
    };
    let paper_mag: Vec<f64> = f.iter().map(|&x| paper.freq_response(x).norm()).collect();
    let paper_phase: Vec<f64> = unwrap_deg(f.iter().map(|&x| paper.freq_response(x).arg().to_degrees()));
    vec![
        Panel::new(&title, "frequency (Hz)", "|G|")
            .log_x()
            .log_y()
            .with(Series::new("measured (H1)", &f, &col(|p| p.measured_mag)))
            .with(Series::new("model (ARX)", &f, &col(|p| p.model_mag)))
            .with(Series::new(paper_label, &f, &paper_mag)),
        Panel::new("phase", "frequency (Hz)", "phase (deg)")
            .log_x()
            .with(Series::new(
                "measured (H1)",
                &f,
                &unwrap_deg(col(|p| p.measured_phase_deg)),
            ))
            .with(Series::new(
                "model (ARX)",
                &f,
                &unwrap_deg(col(|p| p.model_phase_deg)),
            ))
            .with(Series::new(paper_label, &f, &paper_phase)),
        Panel::new("coherence", "frequency (Hz)", "gamma^2")
            .log_x()
            .with(Series::new("coherence", &f, &col(|p| p.coherence))),
    ]
}

fn roots(v: &[[f64; 2]]) -> String {
    v.iter()
        .map(|z| format!("{:.4}{:+.4}j", z[0], z[1]))
        .collect::<Vec<_>>()
        .join(", ")
}

fn coeffs(v: &[f64]) -> String {
    v.iter().map(|c| format!("{c:.6e}")).collect::<Vec<_>>().join(" ")
}

/// The report as Markdown (also the text output).
pub fn markdown(r: &CommissionReport, name: &str) -> String {
    let mut s = String::new();
    let e = &r.excitation;
    let _ = writeln!(s, "# Commissioning of `{name}` (section 3, five steps)\n");
    let _ = writeln!(
        s,
        "1. sync: {} (on: {}; z gains k {:.4}, beta {:.4}, eps {:.4}, tau {:.4})",
        r.sync.source, r.sync.on, r.sync.k, r.sync.beta, r.sync.eps, r.sync.tau
    );
    let _ = writeln!(
        s,
        "2. identification: random +-{:.3} mm, {}-{} Hz, {} s ({} s left out), ARX na = {}, nb = {}, delay {}, RLS lambda {} P(0) = {:.0e} I",
        e.peak * 1e3,
        e.f1_hz,
        e.f2_hz,
        e.duration_s,
        e.settle_s,
        r.na,
        r.nb,
        r.delay,
        r.forgetting,
        r.p0
    );
    let _ = writeln!(
        s,
        "   DC gain B(1)/A(1) of the fits: {}",
        r.dc_gain.map_or("free".to_string(), |g| format!(
            "fixed at {g} (sum b_j - g sum a_i = g)"
        ))
    );
    let _ = writeln!(s, "3-4. ZPETC inverses designed and installed (params.toml)");
    match &r.observer_check {
        None => {
            let _ = writeln!(
                s,
                "5. disturbance observer: Q of eq 37, f_q = {} Hz (unchecked)\n",
                r.f_q_hz
            );
        }
        Some(c) => {
            let _ = writeln!(
                s,
                "5. disturbance observer: Q of eq 37, f_q checked on the measured observer loop (at most {} Hz; among the candidates with the margin, the best on a 0.1-30 Hz tuning run when chosen by tracking; saved as `[observer]` in params.toml, used by `run` when the scenario sets no f_q_hz)\n",
                r.f_q_hz
            );
            let _ = writeln!(
                s,
                "| DOF | inverse | chosen f_q (Hz) | min sigma(I + L) at chosen | worst candidate (f_q: min at Hz) | tuning run RMS with / without observer (mm) |\n|---|---|---:|---:|---|---|"
            );
            for f in &c.forms {
                let chosen = f
                    .chosen_f_q_hz
                    .and_then(|fq| f.candidates.iter().find(|k| k.f_q_hz == fq));
                let worst = f
                    .candidates
                    .iter()
                    .min_by(|a, b| a.min_return_difference.total_cmp(&b.min_return_difference));
                let tuning = match (chosen.and_then(|k| k.tuning_rms), f.tuning_rms_without_observer) {
                    (Some(w), Some(wo)) => format!("{:.4} / {:.4}", w * 1e3, wo * 1e3),
                    _ => "-".to_string(),
                };
                let _ = writeln!(
                    s,
                    "| {} | {:?} | {} | {} | {} | {tuning} |",
                    f.dof.name(),
                    f.feedforward,
                    f.chosen_f_q_hz
                        .map_or("none: observer left out".to_string(), |v| format!("{v:.0}")),
                    chosen.map_or("-".to_string(), |k| format!("{:.3}", k.min_return_difference)),
                    worst.map_or("-".to_string(), |k| format!(
                        "{:.0} Hz: {:.3} at {:.0} Hz",
                        k.f_q_hz, k.min_return_difference, k.at_hz
                    )),
                );
            }
            let _ = writeln!(s);
        }
    }
    for m in &r.models {
        let _ = writeln!(s, "## Table {} {}\n", m.table, m.dof.name());
        let _ = writeln!(s, "| | RLS | batch LS |\n|---|---|---|");
        let _ = writeln!(
            s,
            "| fit (%) | {:.2} | {:.2} |",
            m.rls.fit_percent, m.batch.fit_percent
        );
        let _ = writeln!(s, "| DC gain | {:.4} | {:.4} |", m.rls.dc_gain, m.batch.dc_gain);
        if m.dc_gain_fixed.is_some() {
            let _ = writeln!(
                s,
                "| DC gain of the free fit | {:.4} | {:.4} |",
                m.rls.free_dc_gain, m.batch.free_dc_gain
            );
        }
        let _ = writeln!(
            s,
            "| residual RMS (mm) | {:.3e} | {:.3e} |",
            m.rls.residual_rms, m.batch.residual_rms
        );
        let _ = writeln!(s, "| stable | {} | {} |\n", m.rls.stable, m.batch.stable);
        let inst = if m.installed == shaketable::experiment::commission::ModelSource::Rls {
            &m.rls
        } else {
            &m.batch
        };
        let _ = writeln!(s, "installed: {:?}", m.installed);
        let _ = writeln!(s, "- num: {}", coeffs(&inst.num));
        let _ = writeln!(s, "- den: {}", coeffs(&inst.den));
        let _ = writeln!(s, "- poles: {}", roots(&inst.poles));
        let _ = writeln!(s, "- zeros: {}", roots(&inst.zeros));
        let _ = writeln!(
            s,
            "- unstable zeros (p = {}): {}; preview {} samples",
            m.unstable_count,
            roots(&m.unstable_zeros),
            m.preview_samples
        );
        for z in m.near_circle_zeros.iter().filter(|z| z[1] >= 0.0) {
            let _ = writeln!(
                s,
                "- **warning**: zero {:.4}{:+.4}j (|z| = {:.4}){} lies within 1 % of the unit circle, at {:.0} Hz: the inverse is sensitive there (a notch of eq 30's gain for |z| >= 1, a lightly damped inverse pole for |z| < 1); check the FRF plot, try other --na/--nb or --batch",
                z[0],
                z[1],
                (z[0] * z[0] + z[1] * z[1]).sqrt(),
                if z[1] > 0.0 { " with its conjugate" } else { "" },
                z[2]
            );
        }
        let _ = writeln!(
            s,
            "- model vs Welch H1 up to {} Hz: max relative error {:.3}, max phase error {:.2} deg\n",
            m.frf_check_hz, m.frf_max_relative_error, m.frf_max_phase_error_deg
        );
        let _ = writeln!(
            s,
            "| f (Hz) | H1 mag | H1 deg | coherence | model mag | model deg |\n|---:|---:|---:|---:|---:|---:|"
        );
        for p in m.frf.iter().filter(|p| {
            [1.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0]
                .iter()
                .any(|f| (p.f_hz - f).abs() < 0.5)
        }) {
            let _ = writeln!(
                s,
                "| {:.2} | {:.4} | {:.2} | {:.3} | {:.4} | {:.2} |",
                p.f_hz, p.measured_mag, p.measured_phase_deg, p.coherence, p.model_mag, p.model_phase_deg
            );
        }
        let _ = writeln!(s);
    }
    if !r.verification.is_empty() {
        let dof = r.models.first().map_or(Dof::Z, |m| m.dof);
        let j = dof.index();
        let _ = writeln!(
            s,
            "## Verification on the scenario's reference ({}, mm or mrad)\n",
            dof.name()
        );
        let _ = writeln!(
            s,
            "| variant | RMS t1 | RMS t2 | max t1 | max t2 | sync RMS |\n|---|---:|---:|---:|---:|---:|"
        );
        for v in &r.verification {
            let t = &v.metrics.tracking;
            let get = |i: usize, rms: bool| {
                t.get(i)
                    .map_or(f64::NAN, |x| if rms { x.rms.get(j) } else { x.max.get(j) })
                    * 1e3
            };
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                v.name,
                get(0, true),
                get(1, true),
                get(0, false),
                get(1, false),
                v.metrics.sync.rms.get(j) * 1e3
            );
        }
    }
    s
}

/// Steps 1-5 on a loaded scenario with the options of `args` (its `scenario` and `out` are not
/// used): the report and the parameter file with the installed models.
pub(crate) fn commission_loaded(
    scn: &crate::scenario_io::LoadedScenario,
    rig: &dyn shaketable::experiment::rig::TestRig,
    args: &Args,
) -> anyhow::Result<(
    shaketable::experiment::commission::CommissionReport,
    ControllerParamsFile,
)> {
    let dt = rig.period();
    let mut file = scn.params.clone();
    let law = match args.sync {
        SyncChoice::Asmc => SyncLaw::Asmc,
        SyncChoice::Smc => SyncLaw::Smc,
        SyncChoice::None => SyncLaw::None,
    };
    // Step 1: the tuned gains of the parameter file (`tune-sync`); the law acts on the
    // translations, as the paper's procedure synchronizes X/Y/Z.
    let sync_variant = shaketable::experiment::scenario::VariantSpec {
        name: "commissioning".into(),
        base: Default::default(),
        sync: SyncGains {
            law,
            ..SyncGains::default()
        },
        tracking: Default::default(),
    };
    let sync = variant::resolve_sync(&sync_variant, &file, dt, [false; shaketable::types::N_DOF])?;
    let sync_source = match law {
        SyncLaw::None => "none",
        SyncLaw::Smc => "SMC, tuned gains from the parameter file",
        SyncLaw::Asmc => "ASMC, tuned gains from the parameter file",
    }
    .to_string();
    // The base loops exactly as `run` builds them for the scenario's first variant (gains designed
    // for this plant, IFS/GBC switches), so the identified loop is the loop that will be run.
    let first = scn.variants.first().context("the scenario has no variant")?;
    let base = first.setup()?.base.clone();
    let mut params = CommissionParams::paper();
    params.orders.na = args.na;
    params.orders.nb = args.nb;
    params.orders.delay = args.delay;
    params.excitation.duration_s = args.ident_duration;
    params.excitation.f2_hz = args.ident_f2;
    params.excitation.seed = args.ident_seed.unwrap_or(scn.spec.seed.wrapping_add(1000));
    params.f_q_hz = args.f_q;
    params.dc_gain = args.dc_gain.0;
    if args.batch {
        params.install = shaketable::experiment::commission::ModelSource::Batch;
    }
    let dofs: Vec<Dof> = scn.spec.references().into_iter().map(|(d, _)| d).collect();
    if !dofs.is_empty() {
        params.dofs = dofs;
    }
    let reference = scn.reference.clone();
    let skip = scn.skip;
    let target = CommissionTarget {
        rig,
        base: &base,
        sync,
        sync_source,
    };
    let verification = (!args.no_verify).then_some((&reference, skip));
    let (report, _) = commission(&target, &params, &mut file, verification).context("commissioning")?;

    Ok((report, file))
}

/// Write `params.toml`, `commission.md` and the FRF plots of a commissioning run into `out`.
pub(crate) fn write_outputs(
    out: &Path,
    report: &shaketable::experiment::commission::CommissionReport,
    file: &ControllerParamsFile,
    name: &str,
) -> anyhow::Result<()> {
    ensure_dir(out)?;
    save_params(&out.join("params.toml"), file)?;
    let md = markdown(report, name);
    write_text(&out.join("commission.md"), &md)?;
    for m in &report.models {
        save(
            &frf_panels(m),
            &out.join(format!("frf-table{}-{}", m.table, m.dof.name())),
        )?;
    }
    Ok(())
}
