//! `shaketable identify`: ARX identification (eqs 20-23) of recorded input/output data by RLS
//! and by batch least squares, with fit, poles, zeros and the model's frequency response against
//! the data's.
//!
//! `--dc-gain G` holds both fits to the DC gain `B(1)/A(1) = G` (with `A(1) = 1 + sum a_i`,
//! `B(1) = sum b_j` a linear constraint, `sum b_j - G sum a_i = G`, met exactly: batch least
//! squares on the constraint plane, the RLS estimate projected onto it); `free` (the default)
//! fits without it.
//!
//! The data's frequency response is a segment-averaged H1 estimate
//! `sum_seg Y conj(U) / sum_seg |U|^2` (Hann window, 50 % overlap), evaluated by direct DFT at the
//! requested frequencies only. (The project's Welch H1 with coherence lives in the `analysis`
//! module; this small estimator keeps `identify` self-contained.)

use std::path::PathBuf;

use anyhow::{Context, bail};
use nalgebra::Complex;
use serde::Serialize;
use shaketable::analysis::frf::welch_h1_at;
use shaketable::ident::{
    ArxModel, ArxOrders, CovarianceReset, Rls, RlsParams, batch_least_squares, batch_least_squares_dc,
    fit_percent, rms,
};

use crate::csv::Table;
use crate::output::{Format, print_json};

/// Arguments of `shaketable identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV file with a header row (one column per signal).
    data: PathBuf,
    /// Name of the input column (u, e.g. the reference fed to the closed loop).
    #[arg(long)]
    input: String,
    /// Name of the output column (y, e.g. the measured displacement).
    #[arg(long)]
    output: String,
    /// Number of a coefficients (poles), n of eq 20, 0 to 100.
    #[arg(long, value_parser = crate::limits::int_in(0, shaketable::ident::arx::MAX_ORDER))]
    na: usize,
    /// Number of b coefficients, m + 1 of eq 20, 1 to 100.
    #[arg(long, value_parser = crate::limits::int_in(1, shaketable::ident::arx::MAX_ORDER))]
    nb: usize,
    /// Input delay d in samples (eq 20), 0 to 10000.
    #[arg(long, default_value_t = 0, value_parser = crate::limits::int_in(0, shaketable::ident::arx::MAX_DELAY))]
    delay: usize,
    /// DC gain B(1)/A(1) both fits are held to (exact equality-constrained least squares), or
    /// `free`; a closed position loop that settles where it is told has 1.
    #[arg(long, value_name = "G|free", default_value = "free", value_parser = crate::limits::dc_gain)]
    dc_gain: crate::limits::DcGainArg,
    /// RLS forgetting factor lambda in (0, 1]; 1 is eq 23 as printed.
    #[arg(long, default_value_t = 1.0, value_parser = crate::limits::positive_up_to(1.0, ""))]
    forgetting: f64,
    /// RLS initial covariance P(0) = alpha I (above 0, at most 1e12).
    #[arg(long, default_value_t = 1e4, value_parser = crate::limits::positive_up_to(1e12, ""))]
    p0: f64,
    /// Reset the RLS covariance every N updates (N >= 1).
    #[arg(long, conflicts_with = "reset_trace", value_parser = crate::limits::int_in(1, usize::MAX))]
    reset_every: Option<usize>,
    /// Reset the RLS covariance whenever its trace exceeds this value (above 0).
    #[arg(long, value_parser = crate::limits::positive_up_to(f64::MAX, ""))]
    reset_trace: Option<f64>,
    /// Sample period in seconds, 1e-6 to 10 (alternative to --time).
    #[arg(long, conflicts_with = "time", value_parser = crate::limits::float_in(1e-6, 10.0, "s"))]
    dt: Option<f64>,
    /// Name of a uniformly sampled time column (s) giving the sample period.
    #[arg(long)]
    time: Option<String>,
    /// Frequencies (Hz) for the model-vs-data frequency response, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,20,50,100")]
    freqs: Vec<f64>,
    /// Segment length (samples) of the H1 estimate of the data's response, 8 to 10000000; a
    /// segment longer than the data is cut to the data's length (with a warning).
    #[arg(long, default_value_t = 1024, value_parser = crate::limits::int_in(8, 10_000_000))]
    segment: usize,
    /// Output format: text, json or md.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

#[derive(Debug, Serialize)]
struct ModelReport {
    a: Vec<f64>,
    b: Vec<f64>,
    num: Vec<f64>,
    den: Vec<f64>,
    poles: Vec<[f64; 2]>,
    zeros: Vec<[f64; 2]>,
    dc_gain: f64,
    /// DC gain of the free (unconstrained) fit (= dc_gain without --dc-gain).
    free_dc_gain: f64,
    /// Simulation fit, 100 (1 - |y - y_sim| / |y - mean y|), percent.
    fit_percent: f64,
    /// RMS of the one-step-ahead prediction residual.
    residual_rms: f64,
}

#[derive(Debug, Serialize)]
struct FreqRow {
    f_hz: f64,
    data_mag: f64,
    data_phase_deg: f64,
    rls_mag: f64,
    rls_phase_deg: f64,
    batch_mag: f64,
    batch_phase_deg: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    file: String,
    samples: usize,
    dt: f64,
    na: usize,
    nb: usize,
    delay: usize,
    forgetting: f64,
    /// The DC gain the fits were held to (null: free).
    dc_gain_fixed: Option<f64>,
    rls: ModelReport,
    batch: ModelReport,
    rls_covariance_resets: usize,
    freq_response: Vec<FreqRow>,
}

fn model_report(m: &ArxModel, free: &ArxModel, u: &[f64], y: &[f64], dt: f64) -> anyhow::Result<ModelReport> {
    let tf = m.to_tf(dt)?;
    let sim = m.simulate(u);
    let pred = m.predict(u, y);
    let start = m.orders().start();
    let resid: Vec<f64> = y[start..]
        .iter()
        .zip(&pred[start..])
        .map(|(a, b)| a - b)
        .collect();
    let pairs = |z: Vec<Complex<f64>>| z.iter().map(|z| [z.re, z.im]).collect();
    Ok(ModelReport {
        a: m.a.clone(),
        b: m.b.clone(),
        num: tf.num.coeffs().to_vec(),
        den: tf.den.coeffs().to_vec(),
        poles: pairs(tf.poles()),
        zeros: pairs(tf.zeros()),
        dc_gain: tf.dc_gain(),
        free_dc_gain: free.to_tf(dt)?.dc_gain(),
        fit_percent: fit_percent(y, &sim),
        residual_rms: rms(&resid),
    })
}

/// Segment-averaged H1 estimate of y/u at `f_hz` ([`welch_h1_at`]: Hann window, 50 % overlap,
/// single-bin DFT); a segment longer than the data is cut to it.
pub fn h1_at(u: &[f64], y: &[f64], dt: f64, f_hz: f64, segment: usize) -> anyhow::Result<Complex<f64>> {
    let seg = segment.min(u.len()).max(2);
    Ok(welch_h1_at(u, y, 1.0 / dt, f_hz, seg)?)
}

fn run_identification(args: &Args) -> anyhow::Result<Report> {
    let table = Table::read(&args.data)?;
    let source = args.data.display().to_string();
    let u = table
        .column(&args.input)
        .with_context(|| format!("{source}: --input"))?;
    let y = table
        .column(&args.output)
        .with_context(|| format!("{source}: --output"))?;
    let dt = match (&args.time, args.dt) {
        (Some(col), _) => table
            .uniform_step(col)
            .with_context(|| format!("{source}: --time"))?,
        (None, Some(dt)) => dt,
        (None, None) => bail!("give the sample period with --dt SECONDS or --time COLUMN"),
    };
    if !shaketable::limits::dt_in_range(dt) {
        bail!("--dt: {dt} s is not a sample period from 1e-6 to 10 s");
    }
    let orders = ArxOrders::try_new(args.na, args.nb, args.delay).context("--na / --nb / --delay")?;
    if u.len() <= orders.start() + orders.n_params() {
        bail!(
            "{source}: {} samples are too few for --na {} --nb {} --delay {} (more than {} are needed)",
            u.len(),
            args.na,
            args.nb,
            args.delay,
            orders.start() + orders.n_params()
        );
    }
    if args.segment > u.len() {
        eprintln!(
            "warning: --segment {} is longer than the data ({} samples): the H1 estimate uses one segment of {} samples",
            args.segment,
            u.len(),
            u.len()
        );
    }
    let reset = match (args.reset_every, args.reset_trace) {
        (Some(n), _) => CovarianceReset::Periodic(n),
        (None, Some(t)) => CovarianceReset::TraceAbove(t),
        (None, None) => CovarianceReset::Never,
    };
    let params = RlsParams::try_new(orders, args.forgetting, args.p0, reset)?;
    let mut rls = Rls::new(params);
    batch_least_squares(orders, u, y).with_context(|| format!("{source}: batch least squares"))?;
    for (&yk, &uk) in y.iter().zip(u) {
        rls.update(yk, uk);
    }
    let rls_free = rls.model();
    let batch_free = batch_least_squares(orders, u, y)?;
    let (rls_model, batch_model) = match args.dc_gain.0 {
        None => (rls_free.clone(), batch_free.clone()),
        Some(g) => (
            rls.model_with_dc_gain(g).context("--dc-gain")?,
            batch_least_squares_dc(orders, u, y, Some(g))
                .with_context(|| format!("{source}: batch least squares with the DC gain fixed"))?,
        ),
    };
    let rls_tf = rls_model.to_tf(dt)?;
    let batch_tf = batch_model.to_tf(dt)?;
    let nyquist = 0.5 / dt;
    let mut freq_response = Vec::new();
    for &f in &args.freqs {
        if !(f.is_finite() && f > 0.0 && f < nyquist) {
            bail!("--freqs: {f} Hz is outside (0, {nyquist}) Hz");
        }
        let h = h1_at(u, y, dt, f, args.segment)?;
        let (gr, gb) = (rls_tf.freq_response(f), batch_tf.freq_response(f));
        freq_response.push(FreqRow {
            f_hz: f,
            data_mag: h.norm(),
            data_phase_deg: h.arg().to_degrees(),
            rls_mag: gr.norm(),
            rls_phase_deg: gr.arg().to_degrees(),
            batch_mag: gb.norm(),
            batch_phase_deg: gb.arg().to_degrees(),
        });
    }
    Ok(Report {
        file: source,
        samples: u.len(),
        dt,
        na: args.na,
        nb: args.nb,
        delay: args.delay,
        forgetting: args.forgetting,
        dc_gain_fixed: args.dc_gain.0,
        rls: model_report(&rls_model, &rls_free, u, y, dt)?,
        batch: model_report(&batch_model, &batch_free, u, y, dt)?,
        rls_covariance_resets: rls.resets(),
        freq_response,
    })
}

fn print_text(r: &Report, markdown: bool) {
    let h = if markdown { "## " } else { "" };
    println!(
        "{h}ARX identification of {} ({} samples, dt = {} s), na = {}, nb = {}, delay = {}",
        r.file, r.samples, r.dt, r.na, r.nb, r.delay
    );
    for (name, m) in [("RLS", &r.rls), ("batch LS", &r.batch)] {
        println!();
        println!("{h}{name}");
        let list = |v: &[f64]| v.iter().map(|c| format!("{c:.6}")).collect::<Vec<_>>().join(" ");
        let zl = |v: &[[f64; 2]]| {
            v.iter()
                .map(|[re, im]| format!("{re:.4}{im:+.4}j"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!("  a      {}", list(&m.a));
        println!("  b      {}", list(&m.b));
        println!("  poles  {}", zl(&m.poles));
        println!("  zeros  {}", zl(&m.zeros));
        println!(
            "  DC gain {:.6}   fit {:.2} %   residual RMS {:.4e}",
            m.dc_gain, m.fit_percent, m.residual_rms
        );
        if r.dc_gain_fixed.is_some() {
            println!("  (DC gain fixed; the free fit's is {:.6})", m.free_dc_gain);
        }
    }
    if r.forgetting < 1.0 || r.rls_covariance_resets > 0 {
        println!(
            "  (RLS forgetting {}, covariance resets {})",
            r.forgetting, r.rls_covariance_resets
        );
    }
    println!();
    println!("{h}Frequency response: data (H1) vs models");
    if markdown {
        println!("| f (Hz) | data mag | data phase | RLS mag | RLS phase | batch mag | batch phase |");
        println!("|---:|---:|---:|---:|---:|---:|---:|");
    } else {
        println!(
            "{:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "f_hz", "data_mag", "data_deg", "rls_mag", "rls_deg", "batch_mag", "batch_deg"
        );
    }
    for f in &r.freq_response {
        if markdown {
            println!(
                "| {} | {:.4} | {:.2} | {:.4} | {:.2} | {:.4} | {:.2} |",
                f.f_hz,
                f.data_mag,
                f.data_phase_deg,
                f.rls_mag,
                f.rls_phase_deg,
                f.batch_mag,
                f.batch_phase_deg
            );
        } else {
            println!(
                "{:>8} {:>10.4} {:>10.2} {:>10.4} {:>10.2} {:>10.4} {:>10.2}",
                f.f_hz,
                f.data_mag,
                f.data_phase_deg,
                f.rls_mag,
                f.rls_phase_deg,
                f.batch_mag,
                f.batch_phase_deg
            );
        }
    }
}

/// Run `shaketable identify`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let report = run_identification(&args)?;
    match args.format {
        Format::Json => print_json(&report)?,
        Format::Text => print_text(&report, false),
        Format::Md => print_text(&report, true),
        Format::Csv => bail!("--format csv is not supported by identify; use json, text or md"),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn h1_of_a_pure_gain_and_delay_is_exact() {
        // y[k] = 2 u[k-3]: H = 2 e^{-j w 3 dt} (closed form); a multi-sine input.
        let dt = 1e-3;
        let u: Vec<f64> = (0..8192)
            .map(|k| {
                let t = k as f64 * dt;
                (2.0 * PI * 10.0 * t).sin() + 0.7 * (2.0 * PI * 37.0 * t + 1.0).sin()
            })
            .collect();
        let y: Vec<f64> = (0..u.len())
            .map(|k| if k >= 3 { 2.0 * u[k - 3] } else { 0.0 })
            .collect();
        let h = h1_at(&u, &y, dt, 10.0, 1000).unwrap();
        let want = Complex::from_polar(2.0, -2.0 * PI * 10.0 * 3.0 * dt);
        assert!((h - want).norm() < 1e-3, "{h} vs {want}");
    }

    #[test]
    fn identifies_paper_gd_from_its_simulated_record() {
        // Record simulated by scipy.signal.lfilter from eq 43's G_d
        // (tools/golden/tracking_identify_data.py); the models must match G_d's response
        // (evaluated from the printed factors) within 5 % in magnitude and 5 deg in phase
        // below 50 Hz, where the 0-100 Hz input excites the loop well.
        let data =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shaketable/tests/data/tracking_gd_random.csv");
        let args = Args {
            data,
            input: "ref_mm".into(),
            output: "disp_mm".into(),
            na: 6,
            nb: 7,
            delay: 0,
            dc_gain: crate::limits::DcGainArg(None),
            forgetting: 1.0,
            p0: 1e4,
            reset_every: None,
            reset_trace: None,
            dt: None,
            time: Some("t".into()),
            freqs: vec![1.0, 10.0, 20.0, 50.0],
            segment: 1024,
            format: Format::Json,
        };
        let r = run_identification(&args).unwrap();
        assert!(r.rls.fit_percent > 95.0 && r.batch.fit_percent > 95.0);
        let truth = shaketable::paper::models::g_d();
        for f in &r.freq_response {
            let g = truth.freq_response(f.f_hz);
            for (mag, deg) in [(f.rls_mag, f.rls_phase_deg), (f.batch_mag, f.batch_phase_deg)] {
                assert!(
                    (mag / g.norm() - 1.0).abs() < 0.05,
                    "{} Hz: {mag} vs {}",
                    f.f_hz,
                    g.norm()
                );
                let dphi = (deg - g.arg().to_degrees() + 540.0) % 360.0 - 180.0;
                assert!(
                    dphi.abs() < 5.0,
                    "{} Hz: {deg} vs {}",
                    f.f_hz,
                    g.arg().to_degrees()
                );
            }
        }
    }

    #[test]
    fn missing_column_is_a_clear_error() {
        let data =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shaketable/tests/data/tracking_gd_random.csv");
        let args = Args {
            data,
            input: "nope".into(),
            output: "disp_mm".into(),
            na: 2,
            nb: 2,
            delay: 0,
            dc_gain: crate::limits::DcGainArg(None),
            forgetting: 1.0,
            p0: 1e4,
            reset_every: None,
            reset_trace: None,
            dt: Some(0.001),
            time: None,
            freqs: vec![1.0],
            segment: 256,
            format: Format::Text,
        };
        let err = format!("{:#}", run_identification(&args).unwrap_err());
        assert!(err.contains("--input") && err.contains("'nope'"), "{err}");
    }
}
