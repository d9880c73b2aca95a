//! `shaketable frf`: Welch H1 frequency response with coherence from two CSV columns.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, bail};
use shaketable::analysis::frf::{FrfEstimate, welch_h1};

use crate::csv::Table;
use crate::output::{self, Format};
use crate::plot::{self, Panel, Series};

/// Arguments of `shaketable frf`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV file with a header row (e.g. a DAQ export or a `shaketable run` log).
    pub data: PathBuf,
    /// Column holding the input (excitation) signal.
    #[arg(long)]
    pub input: String,
    /// Column holding the output (response) signal.
    #[arg(long)]
    pub output: String,
    /// Sample rate in Hz, above 0 and at most 1e7 (required unless --time is given).
    #[arg(long, value_parser = crate::limits::positive_up_to(1e7, "Hz"))]
    pub fs: Option<f64>,
    /// Time column in s: checked for uniform sampling (and against --fs when both are given).
    #[arg(long)]
    pub time: Option<String>,
    /// Welch segment length in samples (Hann window, 50 % overlap), 8 to 16777216 and at most
    /// the number of data rows.
    #[arg(long, default_value_t = 1024, value_parser = crate::limits::int_in(8, 1 << 24))]
    pub nperseg: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Directory for the Bode plot with coherence (frf.svg/png) and the full table (frf.csv).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(serde::Serialize)]
struct PointJson {
    freq_hz: f64,
    re: f64,
    im: f64,
    magnitude: f64,
    magnitude_db: f64,
    phase_deg: f64,
    coherence: f64,
}

#[derive(serde::Serialize)]
struct FrfJson<'a> {
    data: &'a str,
    input: &'a str,
    output: &'a str,
    fs_hz: f64,
    nperseg: usize,
    segments: usize,
    points: &'a [PointJson],
}

fn points(est: &FrfEstimate) -> Vec<PointJson> {
    (1..est.freq_hz.len())
        .map(|k| PointJson {
            freq_hz: est.freq_hz[k],
            re: est.h[k].re,
            im: est.h[k].im,
            magnitude: est.h[k].norm(),
            magnitude_db: est.magnitude_db(k),
            phase_deg: est.phase_deg(k),
            coherence: est.coherence[k],
        })
        .collect()
}

fn csv_table(points: &[PointJson]) -> String {
    let mut s = String::from("freq_hz,magnitude,magnitude_db,phase_deg,coherence\n");
    for p in points {
        let _ = writeln!(
            s,
            "{:.6},{:.6e},{:.4},{:.3},{:.6}",
            p.freq_hz, p.magnitude, p.magnitude_db, p.phase_deg, p.coherence
        );
    }
    s
}

/// Refuse a column with the same value on every row: H1 divides by the input's power, which is
/// zero once the mean is removed, and a constant output has no response to show.
fn check_varies(source: &str, name: &str, role: &str, x: &[f64]) -> anyhow::Result<()> {
    if let Some((&first, rest)) = x.split_first()
        && rest.iter().all(|&v| v == first)
    {
        bail!(
            "{source}: column '{name}' (the {role}) is constant ({first} on every row): it has no frequency content to estimate a response from"
        );
    }
    Ok(())
}

/// Run `shaketable frf`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let table = Table::read(&args.data)?;
    let source = args.data.display().to_string();
    let fs = match (&args.time, args.fs) {
        (Some(tcol), fs) => {
            let dt = table.uniform_step(tcol).with_context(|| source.clone())?;
            let fs_t = 1.0 / dt;
            if let Some(fs) = fs
                && (fs - fs_t).abs() > 1e-6 * fs
            {
                bail!("{source}: --fs {fs} Hz disagrees with column '{tcol}' (step {dt} s = {fs_t} Hz)");
            }
            fs.unwrap_or(fs_t)
        }
        (None, Some(fs)) => fs,
        (None, None) => bail!("give the sample rate with --fs HZ, or a time column with --time COL"),
    };
    let x = table.column(&args.input).with_context(|| source.clone())?;
    let y = table.column(&args.output).with_context(|| source.clone())?;
    if args.nperseg > x.len() {
        bail!(
            "--nperseg {} is longer than the data ({} rows of {source}): give at most {}",
            args.nperseg,
            x.len(),
            x.len()
        );
    }
    check_varies(&source, &args.input, "input", x)?;
    check_varies(&source, &args.output, "output", y)?;
    let est = welch_h1(x, y, fs, args.nperseg).with_context(|| format!("FRF of {source}"))?;
    // A column can vary and still have no power: when it is constant over the rows that the
    // segments cover and moves only in the tail that no segment reaches.
    let covered = (est.segments - 1) * (args.nperseg / 2) + args.nperseg;
    let dead = [
        (&args.input, "input", est.h.iter().skip(1).all(|h| !h.is_finite())),
        (
            &args.output,
            "output",
            est.h.iter().skip(1).all(|h| h.norm() == 0.0),
        ),
    ];
    if let Some((name, role, _)) = dead.iter().find(|d| d.2) {
        bail!(
            "{source}: column '{name}' (the {role}) has no power in any frequency bin: it is constant over the first {covered} rows, which the {} segments of {} samples cover",
            est.segments,
            args.nperseg
        );
    }
    let pts = points(&est);
    match args.format {
        Format::Json => output::print_json(&FrfJson {
            data: &source,
            input: &args.input,
            output: &args.output,
            fs_hz: fs,
            nperseg: args.nperseg,
            segments: est.segments,
            points: &pts,
        })?,
        Format::Csv => print!("{}", csv_table(&pts)),
        Format::Text | Format::Md => {
            // Built whole and printed with one write.
            let mut s = String::new();
            let _ = writeln!(
                s,
                "H1 FRF {} -> {} from {source} ({} rows): fs {fs} Hz, nperseg {} ({:.4} Hz bins), {} segments (Hann, 50 % overlap)",
                args.input,
                args.output,
                table.rows(),
                args.nperseg,
                fs / args.nperseg as f64,
                est.segments
            );
            s.push_str("| freq [Hz] | |H| [dB] | phase [deg] | coherence |\n|---|---|---|---|\n");
            // About 30 log-spaced rows; the full table is in --format csv or --out.
            let n = pts.len();
            let mut last = usize::MAX;
            for j in 0..30 {
                let k = ((n as f64).powf(j as f64 / 29.0) as usize).clamp(1, n) - 1;
                if k == last {
                    continue;
                }
                last = k;
                let p = &pts[k];
                let _ = writeln!(
                    s,
                    "| {:.3} | {:.2} | {:.1} | {:.4} |",
                    p.freq_hz, p.magnitude_db, p.phase_deg, p.coherence
                );
            }
            print!("{s}");
        }
    }
    if let Some(dir) = &args.out {
        output::ensure_dir(dir)?;
        output::write_text(&dir.join("frf.csv"), &csv_table(&pts))?;
        let f: Vec<f64> = pts.iter().map(|p| p.freq_hz).collect();
        let col = |g: fn(&PointJson) -> f64| pts.iter().map(g).collect::<Vec<f64>>();
        let title = format!("H1: {} -> {}", args.input, args.output);
        let panels = [
            Panel::new(&title, "frequency [Hz]", "|H| [dB]")
                .log_x()
                .with(Series::new("magnitude", &f, &col(|p| p.magnitude_db))),
            Panel::new("Phase", "frequency [Hz]", "phase [deg]")
                .log_x()
                .with(Series::new("phase", &f, &col(|p| p.phase_deg))),
            Panel::new("Coherence", "frequency [Hz]", "gamma^2")
                .log_x()
                .with(Series::new("coherence", &f, &col(|p| p.coherence))),
        ];
        let [svg, png] = plot::save(&panels, &dir.join("frf"))?;
        if args.format == Format::Text {
            println!(
                "wrote {}, {}, {}",
                dir.join("frf.csv").display(),
                svg.display(),
                png.display()
            );
        }
    }
    Ok(())
}
