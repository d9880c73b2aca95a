//! `shaketable spectrum`: response spectra (SD, PSA, SA) of an acceleration record, and the TRS
//! vs RRS comparison against a second record.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use shaketable::analysis::AnalysisError;
use shaketable::analysis::spectrum::{ResponseSpectrum, parse_periods, spectrum_point};
use shaketable::analysis::trs::{ToleranceBand, TrsComparison, compare_spectra};
use shaketable::signals::record::{Record, parse_record};
use shaketable::units::G;

use crate::output::{self, Format};
use crate::plot::{self, Panel, Series};

/// Arguments of `shaketable spectrum`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Acceleration record in g: PEER .AT2, elcentro.dat style, or plain one/two-column text.
    pub record: PathBuf,
    /// Damping ratio (0.05 = 5 %), 0 to 0.99.
    #[arg(long, default_value_t = 0.05, value_parser = crate::limits::float_in(0.0, 0.99, ""))]
    pub damping: f64,
    /// Periods in s: a list `0.1,0.2,0.5` or log-spaced `start:stop:count`; periods from
    /// 0.001 to 1000 s, at most 10000 of them.
    #[arg(long, default_value = "0.03:3:100")]
    pub periods: String,
    /// Sample step in s (1e-6 to 10), overriding (or supplying) the record's own.
    #[arg(long, value_parser = crate::limits::float_in(1e-6, 10.0, "s"))]
    pub dt: Option<f64>,
    /// Required-spectrum record (RRS): compare this record's PSA (TRS) against it.
    #[arg(long)]
    pub compare: Option<PathBuf>,
    /// Tolerance band on TRS/RRS in percent, LOWER,UPPER: LOWER in (-100, 0], UPPER in
    /// [0, 1000].
    #[arg(long, default_value = "-10,30", allow_hyphen_values = true)]
    pub band: String,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Directory for the plot (spectrum.svg/png) and the CSV table.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Read an acceleration record (units g) from a file, with the file name in errors.
pub fn read_record(path: &Path, dt_override: Option<f64>) -> anyhow::Result<Record> {
    let text = output::read_text(path)?;
    let rec = parse_record(&text, &path.display().to_string(), dt_override)?;
    Ok(rec)
}

#[derive(serde::Serialize)]
struct PointJson {
    period_s: f64,
    psa_g: f64,
    sa_g: f64,
    sd_m: f64,
}

#[derive(serde::Serialize)]
struct SpectrumJson<'a> {
    record: &'a str,
    dt_s: f64,
    damping: f64,
    points: &'a [PointJson],
    #[serde(skip_serializing_if = "Option::is_none")]
    comparison: Option<ComparisonJson<'a>>,
}

#[derive(serde::Serialize)]
struct ComparisonJson<'a> {
    required_record: &'a str,
    band_lower: f64,
    band_upper: f64,
    fraction_outside: f64,
    max_deviation: f64,
    points: &'a [shaketable::analysis::trs::TrsPoint],
}

fn spectrum_of(rec: &Record, periods: &[f64], damping: f64, quiet: bool) -> anyhow::Result<ResponseSpectrum> {
    let acc: Vec<f64> = rec.accel_g.iter().map(|a| a * G).collect();
    let pb = crate::progress::bar(periods.len() as u64, "response spectrum", quiet);
    let mut points = Vec::with_capacity(periods.len());
    for &t in periods {
        points.push(
            spectrum_point(&acc, rec.dt, t, damping)
                .with_context(|| format!("response spectrum of {}", rec.name))?,
        );
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(ResponseSpectrum { damping, points })
}

/// Run `shaketable spectrum`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let flag = |flag: &str, e: AnalysisError| match e {
        AnalysisError::InvalidArgument {
            field: "periods",
            reason,
        } => {
            anyhow::anyhow!("{flag}: {reason}")
        }
        AnalysisError::InvalidArgument { field, reason } => anyhow::anyhow!("{flag} ({field}): {reason}"),
        other => anyhow::anyhow!("{flag}: {other}"),
    };
    let periods = parse_periods(&args.periods).map_err(|e| flag("--periods", e))?;
    let band = ToleranceBand::parse_percent(&args.band).map_err(|e| flag("--band", e))?;
    let rec = read_record(&args.record, args.dt)?;
    let spec = spectrum_of(&rec, &periods, args.damping, args.quiet)?;
    let required = match &args.compare {
        Some(path) => {
            let other = read_record(path, args.dt)?;
            let rrs = spectrum_of(&other, &periods, args.damping, args.quiet)?;
            let cmp = compare_spectra(&spec, &rrs, band)
                .map_err(|e| flag(&format!("--compare {}", path.display()), e))?;
            Some((path.display().to_string(), rrs, cmp))
        }
        None => None,
    };
    let points: Vec<PointJson> = spec
        .points
        .iter()
        .map(|p| PointJson {
            period_s: p.period_s,
            psa_g: p.psa / G,
            sa_g: p.sa / G,
            sd_m: p.sd,
        })
        .collect();
    let record_name = args.record.display().to_string();
    match args.format {
        Format::Json => {
            let comparison = required.as_ref().map(|(name, _, c)| ComparisonJson {
                required_record: name,
                band_lower: c.band.lower,
                band_upper: c.band.upper,
                fraction_outside: c.fraction_outside,
                max_deviation: c.max_deviation,
                points: &c.points,
            });
            output::print_json(&SpectrumJson {
                record: &record_name,
                dt_s: rec.dt,
                damping: args.damping,
                points: &points,
                comparison,
            })?;
        }
        Format::Csv => print!("{}", csv_table(&points, required.as_ref().map(|r| &r.2))),
        Format::Text | Format::Md => {
            print!(
                "{}",
                text_table(
                    &record_name,
                    &rec,
                    &spec,
                    &points,
                    required.as_ref(),
                    args.format == Format::Md
                )
            )
        }
    }
    if let Some(dir) = &args.out {
        output::ensure_dir(dir)?;
        output::write_text(
            &dir.join("spectrum.csv"),
            &csv_table(&points, required.as_ref().map(|r| &r.2)),
        )?;
        let mut psa = Panel::new(
            &format!(
                "Response spectrum, {} % damping: {}",
                args.damping * 100.0,
                rec.name
            ),
            "period [s]",
            "acceleration [g]",
        )
        .log_x()
        .with(Series::new(
            "PSA",
            &spec.periods(),
            &points.iter().map(|p| p.psa_g).collect::<Vec<_>>(),
        ))
        .with(Series::new(
            "SA",
            &spec.periods(),
            &points.iter().map(|p| p.sa_g).collect::<Vec<_>>(),
        ));
        let mut panels = Vec::new();
        if let Some((name, rrs, cmp)) = &required {
            let rrs_g: Vec<f64> = rrs.psa().iter().map(|a| a / G).collect();
            psa = psa.with(Series::new(format!("RRS PSA ({name})"), &rrs.periods(), &rrs_g));
            for (label, f) in [
                ("RRS lower band", 1.0 + cmp.band.lower),
                ("RRS upper band", 1.0 + cmp.band.upper),
            ] {
                let y: Vec<f64> = rrs_g.iter().map(|v| v * f).collect();
                psa = psa.with(Series::new(label, &rrs.periods(), &y));
            }
            panels.push(psa);
            let ratio: Vec<f64> = cmp.points.iter().map(|p| p.ratio).collect();
            panels.push(
                Panel::new("TRS / RRS", "period [s]", "ratio")
                    .log_x()
                    .with(Series::new("TRS/RRS", &rrs.periods(), &ratio)),
            );
        } else {
            panels.push(psa);
        }
        panels.push(
            Panel::new("Spectral displacement", "period [s]", "SD [m]")
                .log_x()
                .log_y()
                .with(Series::new(
                    "SD",
                    &spec.periods(),
                    &points.iter().map(|p| p.sd_m).collect::<Vec<_>>(),
                )),
        );
        let [svg, png] = plot::save(&panels, &dir.join("spectrum"))?;
        if args.format == Format::Text {
            println!(
                "wrote {}, {}, {}",
                dir.join("spectrum.csv").display(),
                svg.display(),
                png.display()
            );
        }
    }
    Ok(())
}

fn csv_table(points: &[PointJson], cmp: Option<&TrsComparison>) -> String {
    let mut s = String::from("period_s,psa_g,sa_g,sd_m");
    if cmp.is_some() {
        s.push_str(",rrs_psa_g,ratio,inside");
    }
    s.push('\n');
    for (i, p) in points.iter().enumerate() {
        let _ = write!(
            s,
            "{:.6},{:.6e},{:.6e},{:.6e}",
            p.period_s, p.psa_g, p.sa_g, p.sd_m
        );
        if let Some(c) = cmp {
            let q = &c.points[i];
            let _ = write!(s, ",{:.6e},{:.6},{}", q.rrs / G, q.ratio, q.inside);
        }
        s.push('\n');
    }
    s
}

fn text_table(
    name: &str,
    rec: &Record,
    spec: &ResponseSpectrum,
    points: &[PointJson],
    required: Option<&(String, ResponseSpectrum, TrsComparison)>,
    md: bool,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}Response spectrum of {name} ({} points at dt = {} s, PGA {:.4} g), damping {} %",
        if md { "## " } else { "" },
        rec.accel_g.len(),
        rec.dt,
        rec.pga_g(),
        spec.damping * 100.0
    );
    if md {
        s.push('\n');
    }
    let cols = if required.is_some() {
        "| period [s] | PSA [g] | SA [g] | SD [mm] | RRS PSA [g] | TRS/RRS | in band |"
    } else {
        "| period [s] | PSA [g] | SA [g] | SD [mm] |"
    };
    let _ = writeln!(s, "{cols}");
    let _ = writeln!(
        s,
        "{}",
        cols.split('|')
            .skip(1)
            .filter(|c| !c.is_empty())
            .map(|_| "|---")
            .collect::<String>()
            + "|"
    );
    for (i, p) in points.iter().enumerate() {
        let _ = write!(
            s,
            "| {:.4} | {:.4} | {:.4} | {:.3} |",
            p.period_s,
            p.psa_g,
            p.sa_g,
            p.sd_m * 1e3
        );
        if let Some((_, _, c)) = required {
            let q = &c.points[i];
            let _ = write!(
                s,
                " {:.4} | {:.3} | {} |",
                q.rrs / G,
                q.ratio,
                if q.inside { "yes" } else { "NO" }
            );
        }
        s.push('\n');
    }
    if let Some((other, _, c)) = required {
        let _ = writeln!(
            s,
            "\nTRS vs RRS ({other}): band {:+.0} % / {:+.0} %, {:.1} % of periods outside, max deviation {:.1} %",
            c.band.lower * 100.0,
            c.band.upper * 100.0,
            c.fraction_outside * 100.0,
            c.max_deviation * 100.0
        );
    }
    s
}
