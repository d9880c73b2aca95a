//! Fig. 17 of Zhang et al. 2016 on the simulated dual table: the two tables' Z frequency
//! responses without synchronization control, and the synchronization errors they cause.
//!
//! ```text
//! cargo run --release -p shaketable-cli --features examples --example fig17 -- [--out DIR] [--seed N] [--extra FILE.toml]
//! ```
//! 1. Random ±1 mm 0.1-100 Hz on z, both tables, base loop only (TVC + IFS + GBC, gains from
//!    `BaseLoopParams::designed` on `MultiTablePlant::describe_table`): Welch H1 (1024-sample Hann segments) of reference ->
//!    true z pose per table, against the paper's G_d and G_d2 (eq 43), written to
//!    `DIR/fig17-frf.{png,svg}` (default `docs/img`). Prints the worst deviation from G_d over
//!    1-30 Hz (the requirement: within ±3 dB, ±20°) and the response at 12 Hz.
//! 2. The "none" variants of `examples/paper-sync-sine-12hz.toml` (paper: max 1.301 mm) and
//!    `examples/paper-sync-random.toml` (Table 5: max 0.2888 mm, RMS 0.0854 mm); the 12 Hz
//!    responses of both tables from least-squares sine fits of the sine run.
//!
//! 3. Fig. 21: the FRF test of 1. again with the ASMC of
//!    `examples/sync-params.toml` (`--params FILE` for another file), both tables' FRFs with and
//!    without sync control in `DIR/fig21-frf.{png,svg}`, and |T1 - T2| at 12 Hz (FRF and the
//!    2 mm 12 Hz sine) with and without sync. `--law smc|asmc` picks the law (default asmc).
//!
//! `--extra FILE.toml` appends plant overrides (e.g. a `[plant.spreads]` table) to every
//! scenario, for exploring other spreads. The scenarios are loaded by the CLI's own loader
//! (`scenario_io`) and run with the CLI's building blocks, so the numbers are those of
//! `shaketable run`.

#[allow(dead_code, unused_imports)]
#[path = "../src/limits.rs"]
mod limits;
#[allow(dead_code)]
#[path = "../src/output.rs"]
mod output;
#[allow(dead_code)]
#[path = "../src/plot.rs"]
mod plot;
#[allow(dead_code)]
#[path = "../src/scenario_io.rs"]
mod scenario_io;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use shaketable::analysis::frf::{FrfEstimate, welch_h1};
use shaketable::analysis::metrics::compare_sines;
use shaketable::analysis::phase::{unwrap_deg, wrap_deg};
use shaketable::control::base::BaseLoopParams;
use shaketable::control::base_design::BaseDesign;
use shaketable::control::closed_loop::ClosedLoop;
use shaketable::experiment::recording::Recording;
use shaketable::experiment::runner::{RunMetrics, run as run_loop};
use shaketable::paper::models::{g_d, g_d2};
use shaketable::plant::MultiTablePlant;

use plot::{Panel, Series};
use scenario_io::{LoadedScenario, Overrides, from_text};

/// The random FRF test of Fig. 17 (paper section 5.2: "random excitation with a peak-peak value
/// of ±1 mm and a frequency range of 0.1-100 Hz"), base loop only, the plant already balanced
/// like the sync scenarios. 500 lead-in samples + 8 Welch segments' worth of data.
const FRF_SCENARIO: &str = r#"
name = "fig17-frf"
description = "+-1 mm 0.1-100 Hz random z, both tables, no sync control (Fig. 17)"
duration_s = 8.692
seed = 1

[reference.z]
signal = "random"
peak = 1.0
f1_hz = 0.1
f2_hz = 100.0
seed = 4
fade_s = 0.2

[[variant]]
name = "none"
base = { ifs = true, gbc = true }

[[variant]]
name = "SMC"
base = { ifs = true, gbc = true }
sync = { law = "smc" }

[[variant]]
name = "ASMC"
base = { ifs = true, gbc = true }
sync = { law = "asmc" }

[plant.balance]
initial_charge = "static_load"
"#;

/// Lead-in left out of the FRF estimate, samples.
const FRF_SKIP: usize = 500;
/// Welch segment length, samples.
const NPERSEG: usize = 1024;

struct Options {
    out: PathBuf,
    seed: Option<u64>,
    extra: String,
    /// Base-loop design other than the default (`--pair-hz`, `--pair-damping`, `--ka-scale`
    /// change the z DOF's targets), for exploring.
    design: Option<BaseDesign>,
    /// Controller parameter file for the synchronized runs (Fig. 21), relative to the cwd.
    params: PathBuf,
    /// Variant name of the synchronized runs: "ASMC" or "SMC".
    sync_variant: String,
}

fn options() -> anyhow::Result<Options> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut o = Options {
        out: root.join("docs/img"),
        seed: None,
        extra: String::new(),
        design: None,
        params: root.join("examples/sync-params.toml"),
        sync_variant: "ASMC".into(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--out" => o.out = PathBuf::from(value()?),
            "--seed" => o.seed = Some(value()?.parse().context("--seed")?),
            "--extra" => {
                let p = value()?;
                o.extra = output::read_text(Path::new(&p))?;
            }
            "--params" => o.params = PathBuf::from(value()?),
            "--law" => {
                o.sync_variant = match value()?.to_ascii_lowercase().as_str() {
                    "asmc" => "ASMC".into(),
                    "smc" => "SMC".into(),
                    other => bail!("--law {other}: expected smc or asmc"),
                }
            }
            "--pair-hz" => o.design.get_or_insert_with(BaseDesign::default).pair_hz[2] = value()?.parse()?,
            "--pair-damping" => {
                o.design.get_or_insert_with(BaseDesign::default).pair_damping[2] = value()?.parse()?
            }
            "--ka-scale" => {
                o.design
                    .get_or_insert_with(BaseDesign::default)
                    .acceleration_scale = value()?.parse()?
            }
            "-h" | "--help" => {
                println!(
                    "fig17 [--out DIR] [--seed N] [--extra PLANT_OVERRIDES.toml] [--params SYNC_PARAMS.toml] [--law smc|asmc] [--pair-hz F] [--pair-damping Z] [--ka-scale S]"
                );
                std::process::exit(0);
            }
            other => bail!("unknown argument {other} (try --help)"),
        }
    }
    Ok(o)
}

/// Load scenario text (plus the extra overrides), keep the variant "none", run it.
fn run_none(
    text: &str,
    source: &str,
    opts: &Options,
) -> anyhow::Result<(LoadedScenario, Recording, RunMetrics)> {
    run_variant(text, source, opts, "none")
}

/// Load scenario text (plus the extra overrides and, for a synchronized variant, `params =
/// opts.params`), keep the variant `name`, run it.
fn run_variant(
    text: &str,
    source: &str,
    opts: &Options,
    name: &str,
) -> anyhow::Result<(LoadedScenario, Recording, RunMetrics)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let overrides = Overrides {
        seed: opts.seed,
        params: (name != "none").then(|| opts.params.clone()),
        ..Overrides::default()
    };
    let full = format!("{text}\n{}", opts.extra);
    let scn = from_text(&full, source, &dir, &overrides)?;
    let mut setup = scn
        .variant(name)
        .with_context(|| format!("the scenario has no variant `{name}`"))?
        .setup()?
        .clone();
    let mut plant = MultiTablePlant::try_new(scn.plant.clone())?;
    if let Some(design) = &opts.design {
        for (t, b) in setup.base.iter_mut().enumerate() {
            let mut redesigned = BaseLoopParams::designed(&plant.describe_table(t)?, design)?;
            redesigned.ifs_enabled = b.ifs_enabled;
            redesigned.gbc_enabled = b.gbc_enabled;
            *b = redesigned;
        }
    }
    let mut controller = ClosedLoop::try_new(&setup, scn.reference.clone())?;
    let (rec, metrics) = run_loop(&mut plant, &mut controller, None, scn.skip, &mut |_| {})?;
    Ok((scn, rec, metrics))
}

/// Welch H1 of reference z -> true z pose of each table, after the lead-in.
fn table_frfs(rec: &Recording, fs: f64) -> anyhow::Result<Vec<FrfEstimate>> {
    let r: Vec<f64> = rec.reference.iter().map(|q| q[2]).collect();
    rec.tables
        .iter()
        .map(|table| {
            let y: Vec<f64> = table.pose.iter().map(|q| q[2]).collect();
            Ok(welch_h1(&r[FRF_SKIP..], &y[FRF_SKIP..], fs, NPERSEG)?)
        })
        .collect()
}

/// The 12 Hz responses of both tables (least-squares sine fits of the sine run after settling,
/// `analysis::metrics::compare_sines`).
fn responses_at_12_hz(scn: &LoadedScenario, rec: &Recording) -> anyhow::Result<Vec<nalgebra::Complex<f64>>> {
    let skip = scn.skip;
    let r: Vec<f64> = rec.reference.iter().skip(skip).map(|q| q[2]).collect();
    rec.tables
        .iter()
        .map(|table| {
            let y: Vec<f64> = table.pose.iter().skip(skip).map(|q| q[2]).collect();
            let c = compare_sines(&r, &y, scn.plant.period, 12.0)?;
            Ok(nalgebra::Complex::from_polar(
                c.amplitude_ratio,
                c.phase_error_rad,
            ))
        })
        .collect()
}

/// Print each table's response at 12 Hz (dB, deg), with G_d's beside it when given.
fn print_at_12_hz(responses: &[nalgebra::Complex<f64>], label: &str, gd: Option<nalgebra::Complex<f64>>) {
    for (t, h) in responses.iter().enumerate() {
        let beside = gd.map_or(String::new(), |g| {
            format!(
                " (G_d {:+.2} dB {:+.1} deg)",
                20.0 * g.norm().log10(),
                g.arg().to_degrees()
            )
        });
        println!(
            "  table {} at 12 Hz{label}: {:+.2} dB {:+.1} deg{beside}",
            t + 1,
            20.0 * h.norm().log10(),
            h.arg().to_degrees()
        );
    }
}

/// Magnitude (dB) and unwrapped phase (deg) of an estimate at the bins `band`.
fn bode(est: &FrfEstimate, band: &[usize]) -> (Vec<f64>, Vec<f64>) {
    (
        band.iter().map(|&k| est.magnitude_db(k)).collect(),
        unwrap_deg(band.iter().map(|&k| est.phase_deg(k))),
    )
}

fn main() -> anyhow::Result<()> {
    let opts = options()?;

    // 1. FRF of each table (Fig. 17) against eq 43.
    let (scn, rec, m_frf) = run_none(FRF_SCENARIO, "<fig17 FRF scenario>", &opts)?;
    let fs = 1.0 / scn.plant.period;
    let (gd, gd2) = (g_d(), g_d2());
    let mut estimates: Vec<FrfEstimate> = Vec::new();
    println!(
        "Z FRF, random +-1 mm 0.1-100 Hz, no sync control (seed {}): reference -> true pose",
        scn.plant.seed
    );
    println!("        f (Hz) |  G_d dB  deg | table 1 dB  deg | table 2 dB  deg | |T1-T2|");
    estimates.extend(table_frfs(&rec, fs)?);
    let freq = &estimates[0].freq_hz;
    for target in [1.0, 2.0, 5.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0, 50.0] {
        let k = (target * NPERSEG as f64 / fs).round() as usize;
        let g = gd.freq_response(freq[k]);
        let (h1, h2) = (estimates[0].h[k], estimates[1].h[k]);
        println!(
            "        {:6.2} | {:6.2} {:6.1} | {:9.2} {:6.1} | {:9.2} {:6.1} | {:.3}",
            freq[k],
            20.0 * g.norm().log10(),
            g.arg().to_degrees(),
            estimates[0].magnitude_db(k),
            estimates[0].phase_deg(k),
            estimates[1].magnitude_db(k),
            estimates[1].phase_deg(k),
            (h1 - h2).norm()
        );
    }
    for (t, est) in estimates.iter().enumerate() {
        let (mut worst_db, mut worst_deg, mut f_db, mut f_deg) = (0.0f64, 0.0f64, 0.0, 0.0);
        for (k, &f) in freq.iter().enumerate().skip(1) {
            if f > 30.0 {
                break;
            }
            let g = gd.freq_response(f);
            let db = est.magnitude_db(k) - 20.0 * g.norm().log10();
            let deg = wrap_deg(est.phase_deg(k) - g.arg().to_degrees());
            if db.abs() > worst_db.abs() {
                (worst_db, f_db) = (db, f);
            }
            if deg.abs() > worst_deg.abs() {
                (worst_deg, f_deg) = (deg, f);
            }
        }
        println!(
            "table {}: worst vs G_d over 1-30 Hz {worst_db:+.2} dB (at {f_db:.1} Hz), {worst_deg:+.1} deg (at {f_deg:.1} Hz)  [required: 3 dB, 20 deg]",
            t + 1
        );
    }

    // Plot: magnitude and unwrapped phase, 1-100 Hz, tables and eq 43's two models.
    let band: Vec<usize> = (1..freq.len()).filter(|&k| freq[k] <= 100.0).collect();
    let f: Vec<f64> = band.iter().map(|&k| freq[k]).collect();
    let model = |m: &shaketable::dsp::tf::DiscreteTf| -> (Vec<f64>, Vec<f64>) {
        let h: Vec<_> = f.iter().map(|&x| m.freq_response(x)).collect();
        (
            h.iter().map(|c| 20.0 * c.norm().log10()).collect(),
            unwrap_deg(h.iter().map(|c| c.arg().to_degrees())),
        )
    };
    let (gd_db, gd_deg) = model(&gd);
    let (gd2_db, gd2_deg) = model(&gd2);
    let mut mag = Panel::new(
        "Fig. 17 (simulated): Z FRF without synchronization control, random +-1 mm 0.1-100 Hz",
        "frequency (Hz)",
        "magnitude (dB)",
    )
    .log_x();
    let mut phase = Panel::new("", "frequency (Hz)", "phase (deg)").log_x();
    for (t, est) in estimates.iter().enumerate() {
        let (db, deg) = bode(est, &band);
        mag = mag.with(Series::new(format!("table {} (ours)", t + 1), &f, &db));
        phase = phase.with(Series::new(format!("table {} (ours)", t + 1), &f, &deg));
    }
    mag = mag.with(Series::new("G_d (eq 43)", &f, &gd_db)).with(Series::new(
        "G_d2 (eq 43, gain sign read)",
        &f,
        &gd2_db,
    ));
    phase = phase
        .with(Series::new("G_d (eq 43)", &f, &gd_deg))
        .with(Series::new("G_d2 (eq 43, gain sign read)", &f, &gd2_deg));
    output::ensure_dir(&opts.out)?;
    let [svg, png] = plot::save(&[mag, phase], &opts.out.join("fig17-frf"))?;
    println!("wrote {} and {}", png.display(), svg.display());

    // 2. Sync errors without sync control (Fig. 18 and Table 5 "none").
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let sine_path = examples.join("paper-sync-sine-12hz.toml");
    let sine = output::read_text(&sine_path)?;
    let (scn, rec, m) = run_none(&sine, &sine_path.display().to_string(), &opts)?;
    let t12 = responses_at_12_hz(&scn, &rec)?;
    let g12 = gd.freq_response(12.0);
    println!(
        "2 mm 12 Hz sine, no sync (seed {}): max sync error {:.4} mm (paper 1.301 mm), rms {:.4} mm",
        scn.plant.seed,
        m.sync.max.z * 1e3,
        m.sync.rms.z * 1e3
    );
    print_at_12_hz(&t12, "", Some(g12));
    println!(
        "  |T1 - T2| at 12 Hz = {:.3} (paper: 1.301 mm / 2 mm = 0.65)",
        (t12[0] - t12[1]).norm()
    );
    let random_path = examples.join("paper-sync-random.toml");
    let random = output::read_text(&random_path)?;
    let (scn, _, m) = run_none(&random, &random_path.display().to_string(), &opts)?;
    println!(
        "+-1 mm 0.1-30 Hz random, no sync (seed {}): max {:.4} mm (paper 0.2888), rms {:.4} mm (paper 0.0854)",
        scn.plant.seed,
        m.sync.max.z * 1e3,
        m.sync.rms.z * 1e3
    );

    // 3. Fig. 21: the same FRF test with the tuned sync law.
    let law = &opts.sync_variant;
    let (_, rec_sync, m_sync) = run_variant(FRF_SCENARIO, "<fig17 FRF scenario>", &opts, law)?;
    let synced = table_frfs(&rec_sync, fs)?;
    println!(
        "Fig. 21: Z FRF with {law} ({}) vs without, random +-1 mm 0.1-100 Hz; sync rms none {:.4} -> {law} {:.4} mm, max {:.4} -> {:.4} mm",
        opts.params.display(),
        m_frf.sync.rms.z * 1e3,
        m_sync.sync.rms.z * 1e3,
        m_frf.sync.max.z * 1e3,
        m_sync.sync.max.z * 1e3
    );
    println!(
        "        f (Hz) | none T1 dB deg | none T2 dB deg | |T1-T2| | {law} T1 dB deg | {law} T2 dB deg | |T1-T2|"
    );
    for target in [1.0, 5.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0, 50.0, 100.0] {
        let k = (target * NPERSEG as f64 / fs).round() as usize;
        let cell = |e: &FrfEstimate| format!("{:6.2} {:6.1}", e.magnitude_db(k), e.phase_deg(k));
        println!(
            "        {:6.2} | {} | {} | {:.3} | {} | {} | {:.3}",
            freq[k],
            cell(&estimates[0]),
            cell(&estimates[1]),
            (estimates[0].h[k] - estimates[1].h[k]).norm(),
            cell(&synced[0]),
            cell(&synced[1]),
            (synced[0].h[k] - synced[1].h[k]).norm()
        );
    }
    let mut mag = Panel::new(
        &format!("Fig. 21 (simulated): Z FRF without and with {law}, random +-1 mm 0.1-100 Hz"),
        "frequency (Hz)",
        "magnitude (dB)",
    )
    .log_x();
    let mut phase = Panel::new("", "frequency (Hz)", "phase (deg)").log_x();
    for (label, set) in [("no sync", &estimates), (law.as_str(), &synced)] {
        for (t, est) in set.iter().enumerate() {
            let (db, deg) = bode(est, &band);
            let name = format!("table {}, {label}", t + 1);
            mag = mag.with(Series::new(name.clone(), &f, &db));
            phase = phase.with(Series::new(name, &f, &deg));
        }
    }
    mag = mag.with(Series::new("G_d (eq 43)", &f, &gd_db));
    phase = phase.with(Series::new("G_d (eq 43)", &f, &gd_deg));
    let [svg, png] = plot::save(&[mag, phase], &opts.out.join("fig21-frf"))?;
    println!("wrote {} and {}", png.display(), svg.display());
    let (scn, rec, m) = run_variant(&sine, &sine_path.display().to_string(), &opts, law)?;
    let s12 = responses_at_12_hz(&scn, &rec)?;
    println!(
        "2 mm 12 Hz sine: |T1 - T2| at 12 Hz none {:.4} -> {law} {:.4} (max sync error {:.4} mm, rms {:.4} mm)",
        (t12[0] - t12[1]).norm(),
        (s12[0] - s12[1]).norm(),
        m.sync.max.z * 1e3,
        m.sync.rms.z * 1e3
    );
    print_at_12_hz(&s12, &format!(" with {law}"), None);
    Ok(())
}
