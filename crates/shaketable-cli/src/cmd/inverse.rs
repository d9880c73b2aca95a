//! `shaketable inverse`: design the ZPETC inverse (eqs 24-31) of a z-domain model and check it.

use anyhow::{Context, bail};
use serde::Serialize;
use shaketable::control::zpetc::Zpetc;
use shaketable::dsp::{DiscreteTf, Poly};
use shaketable::paper::models as paper;

use crate::output::{Format, print_json};

/// Built-in models of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PaperModel {
    /// G_d of eq 43 (table 1), T = 1 ms.
    PaperGd,
    /// G_d2 of eq 43 (table 2), T = 1 ms, with the printed gain's sign corrected (see NOTES).
    PaperGd2,
}

/// Arguments of `shaketable inverse`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Numerator coefficients in descending powers of z, space- or comma-separated
    /// (e.g. "0.1 -0.05" or "0.1,-0.05"), 1 to 200 of them; an empty item ("1,,2") is an
    /// error.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "model")]
    num: Option<String>,
    /// Denominator coefficients in descending powers of z, space- or comma-separated.
    #[arg(long, allow_hyphen_values = true, required_unless_present = "model")]
    den: Option<String>,
    /// Sample period in seconds, 1e-6 to 10 (default 0.001, the paper's controller period;
    /// the paper's models of --model are sampled at 0.001 s and take no other).
    #[arg(long, value_parser = crate::limits::float_in(1e-6, 10.0, "s"))]
    dt: Option<f64>,
    /// Use one of the paper's identified models of eq 43 instead of --num/--den.
    #[arg(long, value_enum, conflicts_with_all = ["num", "den"])]
    model: Option<PaperModel>,
    /// Frequencies (Hz) at which to check G * G^-1, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.1,1,10,20,50,100")]
    freqs: Vec<f64>,
    /// Output format: text, json, md or csv (csv prints the check table only).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

/// One row of the check table.
#[derive(Debug, Serialize)]
struct CheckRow {
    f_hz: f64,
    /// |G G^-1| of the causal inverse (eq 25), evaluated numerically.
    mag: f64,
    /// Phase of G G^-1 (degrees), causal inverse: -(p + r) w T.
    phase_deg: f64,
    /// Eq 30 in closed form from the unstable zeros.
    eq30_mag: f64,
    /// The expected phase -(p + r) w T (degrees, wrapped).
    expected_phase_deg: f64,
    /// Phase of G G^-1 with the preview (zero-phase) form (degrees).
    preview_phase_deg: f64,
}

/// The JSON document of `shaketable inverse`.
#[derive(Debug, Serialize)]
struct Report {
    dt: f64,
    model_num: Vec<f64>,
    model_den: Vec<f64>,
    model_dc_gain: f64,
    gain: f64,
    stable_zeros: Vec<[f64; 2]>,
    unstable_zeros: Vec<[f64; 2]>,
    unstable_count: usize,
    relative_degree: usize,
    preview_samples: usize,
    inverse_num: Vec<f64>,
    inverse_den: Vec<f64>,
    check: Vec<CheckRow>,
}

/// Most coefficients of --num or --den.
pub const MAX_COEFFS: usize = 200;

/// Parse coefficients separated by commas and/or whitespace; the error names the flag and token.
/// Between two commas there must be a number (`1,,2` is refused, not read as `1 2`).
pub fn parse_coeffs(text: &str, flag: &str) -> anyhow::Result<Vec<f64>> {
    let mut out = Vec::new();
    let commas = text.contains(',');
    for (item, field) in text.split(',').enumerate() {
        let tokens: Vec<&str> = field.split_whitespace().collect();
        if commas && tokens.is_empty() {
            bail!(
                "--{flag}: item {} between commas is empty (give one number between each two commas)",
                item + 1
            );
        }
        for tok in tokens {
            let i = out.len() + 1;
            if i > MAX_COEFFS {
                bail!("--{flag}: more than {MAX_COEFFS} coefficients");
            }
            let shown = shaketable::limits::clip(tok);
            let v: f64 = tok
                .parse()
                .map_err(|_| anyhow::anyhow!("--{flag}: coefficient {i} '{shown}' is not a number"))?;
            if !v.is_finite() {
                bail!("--{flag}: coefficient {i} '{shown}' is not finite");
            }
            out.push(v);
        }
    }
    if out.is_empty() {
        bail!("--{flag}: no coefficients given");
    }
    Ok(out)
}

fn model_from_args(args: &Args) -> anyhow::Result<DiscreteTf> {
    if let Some(m) = args.model {
        if let Some(dt) = args.dt
            && (dt - 0.001).abs() > 1e-12
        {
            bail!(
                "--dt {dt}: the paper's models (--model) are sampled at 0.001 s; give --num and --den for a model at another period"
            );
        }
        return Ok(match m {
            PaperModel::PaperGd => paper::g_d(),
            PaperModel::PaperGd2 => paper::g_d2(),
        });
    }
    let (Some(num), Some(den)) = (&args.num, &args.den) else {
        bail!("give --num and --den, or --model");
    };
    let num = parse_coeffs(num, "num")?;
    let den = parse_coeffs(den, "den")?;
    DiscreteTf::try_new(Poly::new(num), Poly::new(den), args.dt.unwrap_or(0.001)).context("invalid model")
}

fn pairs(z: &[nalgebra::Complex<f64>]) -> Vec<[f64; 2]> {
    z.iter().map(|z| [z.re, z.im]).collect()
}

fn build_report(model: &DiscreteTf, freqs: &[f64]) -> anyhow::Result<Report> {
    let nyquist = 0.5 / model.dt;
    for &f in freqs {
        if !(f.is_finite() && f >= 0.0 && f <= nyquist) {
            bail!("--freqs: {f} Hz is outside 0 .. {nyquist} Hz (Nyquist)");
        }
    }
    let z = Zpetc::design(model).context("cannot design the ZPETC inverse")?;
    let lag = z.preview_samples() as f64;
    let check = freqs
        .iter()
        .map(|&f| {
            let (mag, phase_deg) = z.check(f);
            let (_, preview_phase_deg) = z.check_preview(f);
            let expected = -lag * 360.0 * f * model.dt;
            let expected_phase_deg = expected - 360.0 * ((expected - 180.0) / 360.0).ceil();
            CheckRow {
                f_hz: f,
                mag,
                phase_deg,
                eq30_mag: z.eq30_magnitude(f),
                expected_phase_deg,
                preview_phase_deg,
            }
        })
        .collect();
    Ok(Report {
        dt: model.dt,
        model_num: model.num.coeffs().to_vec(),
        model_den: model.den.coeffs().to_vec(),
        model_dc_gain: model.dc_gain(),
        gain: z.gain(),
        stable_zeros: pairs(z.stable_zeros()),
        unstable_zeros: pairs(z.unstable_zeros()),
        unstable_count: z.unstable_count(),
        relative_degree: z.relative_degree(),
        preview_samples: z.preview_samples(),
        inverse_num: z.inverse_tf().num.coeffs().to_vec(),
        inverse_den: z.inverse_tf().den.coeffs().to_vec(),
        check,
    })
}

fn fmt_zeros(z: &[[f64; 2]]) -> String {
    z.iter()
        .map(|[re, im]| {
            let m = (re * re + im * im).sqrt();
            if *im == 0.0 {
                format!("{re:.6} (|z| {m:.4})")
            } else {
                format!("{re:.6}{im:+.6}j (|z| {m:.4})")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_coeffs(c: &[f64]) -> String {
    c.iter().map(|v| format!("{v:.6e}")).collect::<Vec<_>>().join(" ")
}

fn print_text(r: &Report, markdown: bool) {
    let (h, b) = if markdown { ("## ", "- ") } else { ("", "  ") };
    println!("{h}ZPETC inverse (eqs 24-31), dt = {} s", r.dt);
    println!("{b}model DC gain        {:.6}", r.model_dc_gain);
    println!("{b}leading gain K       {:.6e}", r.gain);
    println!("{b}stable zeros         {}", fmt_zeros(&r.stable_zeros));
    println!(
        "{b}unstable zeros (p={}) {}",
        r.unstable_count,
        fmt_zeros(&r.unstable_zeros)
    );
    println!(
        "{b}preview samples      {} (= p + relative degree {}); causal form lags by this",
        r.preview_samples, r.relative_degree
    );
    println!("{b}inverse num          {}", fmt_coeffs(&r.inverse_num));
    println!("{b}inverse den          {}", fmt_coeffs(&r.inverse_den));
    println!();
    if markdown {
        println!("| f (Hz) | \\|G G^-1\\| | eq 30 | phase (deg) | -(p+r) w T (deg) | preview phase (deg) |");
        println!("|---:|---:|---:|---:|---:|---:|");
        for c in &r.check {
            println!(
                "| {} | {:.6} | {:.6} | {:.3} | {:.3} | {:.3} |",
                c.f_hz, c.mag, c.eq30_mag, c.phase_deg, c.expected_phase_deg, c.preview_phase_deg
            );
        }
    } else {
        println!(
            "{:>10} {:>12} {:>12} {:>12} {:>14} {:>14}",
            "f_hz", "|G G^-1|", "eq30", "phase_deg", "-(p+r)wT_deg", "preview_deg"
        );
        for c in &r.check {
            println!(
                "{:>10} {:>12.6} {:>12.6} {:>12.3} {:>14.3} {:>14.3}",
                c.f_hz, c.mag, c.eq30_mag, c.phase_deg, c.expected_phase_deg, c.preview_phase_deg
            );
        }
    }
}

/// Run `shaketable inverse`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let model = model_from_args(&args)?;
    let report = build_report(&model, &args.freqs)?;
    match args.format {
        Format::Json => print_json(&report)?,
        Format::Text => print_text(&report, false),
        Format::Md => print_text(&report, true),
        Format::Csv => {
            println!("f_hz,mag,phase_deg,eq30_mag,expected_phase_deg,preview_phase_deg");
            for c in &report.check {
                println!(
                    "{},{},{},{},{},{}",
                    c.f_hz, c.mag, c.phase_deg, c.eq30_mag, c.expected_phase_deg, c.preview_phase_deg
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_parse_with_commas_or_spaces() {
        assert_eq!(parse_coeffs("1, -0.5  2", "num").unwrap(), vec![1.0, -0.5, 2.0]);
        let err = parse_coeffs("1 x 2", "den").unwrap_err().to_string();
        assert!(err.contains("--den: coefficient 2 'x'"), "{err}");
        assert!(parse_coeffs("  ", "num").is_err());
    }

    #[test]
    fn paper_gd_report_has_p_4_and_eq30_check() {
        let r = build_report(&paper::g_d(), &[0.1, 20.0, 100.0]).unwrap();
        assert_eq!(r.unstable_count, 4);
        assert_eq!(r.preview_samples, 4);
        assert_eq!(r.unstable_zeros.len(), 4);
        // docs/paper-errata.md, "Eqs 25-31": -28.8 deg at 20 Hz for G_d (= -4 * 360 * 20 * 0.001).
        assert!((r.check[1].phase_deg + 28.8).abs() < 0.01);
        for c in &r.check {
            assert!((c.mag / c.eq30_mag - 1.0).abs() < 1e-3);
        }
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "unstable_zeros",
            "preview_samples",
            "inverse_num",
            "inverse_den",
            "check",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
        assert!(json["check"][0].get("f_hz").is_some() && json["check"][0].get("phase_deg").is_some());
    }

    #[test]
    fn frequency_above_nyquist_is_an_error() {
        let err = build_report(&paper::g_d(), &[600.0]).unwrap_err().to_string();
        assert!(err.contains("Nyquist"), "{err}");
    }
}
