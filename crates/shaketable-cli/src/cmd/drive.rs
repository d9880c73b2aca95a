//! `shaketable drive`: acceleration record -> displacement drive CSV (t, pos, vel, acc) and report.

use std::path::PathBuf;

use anyhow::{Context, bail};
use shaketable::signals::drive::{
    Axis, DriveError, DriveParams, DriveReport, Scaling, TableLimits, generate_drive,
};
use shaketable::units::G;

use crate::csv::write_columns;
use crate::output::{self, Format};
use crate::plot::{self, Panel, Series};

/// Table axis the drive is meant for (sets the default stroke).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AxisArg {
    /// Horizontal X (+-125 mm).
    X,
    /// Horizontal Y (+-125 mm).
    Y,
    /// Vertical Z (+-100 mm).
    Z,
}

/// Arguments of `shaketable drive`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Acceleration record in g: PEER .AT2, elcentro.dat style, or plain one/two-column text.
    pub record: PathBuf,
    /// Multiply the record by this factor (above 0, at most 1e6).
    #[arg(long, conflicts_with = "target_pga", value_parser = crate::limits::positive_up_to(1e6, ""))]
    pub scale: Option<f64>,
    /// Scale the record so its PGA becomes this value, in g (above 0, at most 100).
    #[arg(long, value_parser = crate::limits::positive_up_to(100.0, "g"))]
    pub target_pga: Option<f64>,
    /// High-pass corner in Hz (zero-phase Butterworth on the displacement), above 0 and below
    /// the record's Nyquist frequency.
    #[arg(long, default_value_t = 0.1, value_parser = crate::limits::positive_up_to(1e5, "Hz"))]
    pub highpass: f64,
    /// Butterworth order of the high-pass, 1 to 8 (per pass; forward-backward doubles the
    /// roll-off).
    #[arg(long, default_value_t = 4, value_parser = crate::limits::int_in(1, 8))]
    pub highpass_order: usize,
    /// Order of the baseline polynomial removed from the acceleration, 0 to 6 (0 mean, 1
    /// linear, ...).
    #[arg(long, default_value_t = 1, value_parser = crate::limits::int_in(0, 6))]
    pub baseline_order: usize,
    /// Cosine taper at both ends of the displacement, in s (0 to 3600).
    #[arg(long, default_value_t = 1.0, value_parser = crate::limits::float_in(0.0, 3600.0, "s"))]
    pub taper: f64,
    /// Rest (zero acceleration) added before and after the record, in s (0 to 3600); filter
    /// transients and tapers fall there. The drive is 2 x PAD longer; the record starts at
    /// t = PAD. Its memory (about 128 bytes a sample) is limited by --max-memory-mb.
    #[arg(long, default_value_t = 5.0, value_parser = crate::limits::float_in(0.0, 3600.0, "s"))]
    pub pad: f64,
    /// Table axis (sets the stroke limit: X/Y +-0.125 m, Z +-0.1 m).
    #[arg(long, value_enum, default_value_t = AxisArg::X)]
    pub axis: AxisArg,
    /// Override the half stroke in m (above 0, at most 10).
    #[arg(long, value_parser = crate::limits::positive_up_to(10.0, "m"))]
    pub stroke: Option<f64>,
    /// Override the velocity limit in m/s (default 0.5; above 0, at most 100).
    #[arg(long, value_parser = crate::limits::positive_up_to(100.0, "m/s"))]
    pub max_vel: Option<f64>,
    /// Override the acceleration limit in g (default 2; above 0, at most 100).
    #[arg(long, value_parser = crate::limits::positive_up_to(100.0, "g"))]
    pub max_acc: Option<f64>,
    /// Scale the drive down to fit the limits instead of refusing.
    #[arg(long)]
    pub fit: bool,
    /// Sample step in s (1e-6 to 10), overriding (or supplying) the record's own.
    #[arg(long, value_parser = crate::limits::float_in(1e-6, 10.0, "s"))]
    pub dt: Option<f64>,
    /// Output CSV with columns t, pos, vel, acc (SI); a plot stem.svg/png is written beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Report format (text or json; md is text with headings; csv is refused: the drive
    /// itself is the CSV file of --out).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

#[derive(serde::Serialize)]
struct DriveJson<'a> {
    record: &'a str,
    out: &'a str,
    dt_s: f64,
    samples: usize,
    limits: TableLimits,
    #[serde(flatten)]
    report: &'a DriveReport,
}

/// Run `shaketable drive`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.format == Format::Csv {
        bail!(
            "--format csv: drive prints its report as text, md or json (the drive itself is the CSV of --out)"
        );
    }
    let rec = super::spectrum::read_record(&args.record, args.dt)?;
    let axis = match args.axis {
        AxisArg::X => Axis::X,
        AxisArg::Y => Axis::Y,
        AxisArg::Z => Axis::Z,
    };
    let mut limits = TableLimits::paper(axis);
    if let Some(s) = args.stroke {
        limits.stroke_m = s;
    }
    if let Some(v) = args.max_vel {
        limits.velocity_m_s = v;
    }
    if let Some(a) = args.max_acc {
        limits.accel_m_s2 = a * G;
    }
    let scaling = match (args.scale, args.target_pga) {
        (_, Some(g)) => Scaling::TargetPga(g * G),
        (Some(k), None) => Scaling::Factor(k),
        (None, None) => Scaling::Factor(1.0),
    };
    let params = DriveParams {
        scaling,
        baseline_order: args.baseline_order,
        highpass_hz: args.highpass,
        highpass_order: args.highpass_order,
        taper_s: args.taper,
        pad_s: args.pad,
        limits,
        fit: args.fit,
        ..DriveParams::paper_defaults(axis)
    };
    let source = args.record.display().to_string();
    // The drive, its report and plots hold about 16 vectors of the padded length.
    let Some(samples) = shaketable::signals::drive::drive_samples(rec.len(), rec.dt, args.pad) else {
        bail!(
            "--pad {} s at dt = {} s: the drive would have more than {} samples",
            args.pad,
            rec.dt,
            shaketable::limits::MAX_SAMPLES
        );
    };
    crate::limits::check_memory(
        &format!(
            "the drive from {source} ({samples} samples at {} s)",
            shaketable::limits::num(rec.dt)
        ),
        samples as f64 * 16.0 * 8.0,
        "use a shorter --pad or a longer --dt",
    )?;
    let drive = generate_drive(&rec.accel_ms2(), rec.dt, &params)
        .map_err(|e| match e {
            DriveError::LimitExceeded { .. } => {
                anyhow::anyhow!("{e} (--scale or --target-pga), or --fit scales it down")
            }
            other => other.into(),
        })
        .with_context(|| format!("drive from {source}"))?;
    let tr = &drive.trajectory;
    let t = tr.times();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        output::ensure_dir(dir)?;
    }
    write_columns(
        &args.out,
        &["t", "pos", "vel", "acc"],
        &[&t, &tr.pos, &tr.vel, &tr.acc],
    )?;
    let stem = args.out.with_extension("");
    let pad = (tr.len() - rec.accel_g.len()) / 2;
    let mut padded_record_g = vec![0.0; tr.len()];
    for (o, a) in padded_record_g[pad..].iter_mut().zip(&rec.accel_g) {
        *o = a * drive.report.scale * drive.report.fit_scale;
    }
    let panels = [
        Panel::new(
            &format!("Drive from {}", rec.name),
            "time [s]",
            "displacement [m]",
        )
        .with(Series::new("pos", &t, &tr.pos)),
        Panel::new("Velocity", "time [s]", "velocity [m/s]").with(Series::new("vel", &t, &tr.vel)),
        Panel::new("Acceleration", "time [s]", "acceleration [g]")
            .with(Series::new("record (scaled)", &t, &padded_record_g))
            .with(Series::new(
                "drive",
                &t,
                &tr.acc.iter().map(|a| a / G).collect::<Vec<_>>(),
            )),
    ];
    let [svg, _png] = plot::save(&panels, &stem)?;
    let r = &drive.report;
    match args.format {
        Format::Json => output::print_json(&DriveJson {
            record: &source,
            out: &args.out.display().to_string(),
            dt_s: rec.dt,
            samples: tr.len(),
            limits,
            report: r,
        })?,
        Format::Text | Format::Md | Format::Csv => {
            let h = if args.format == Format::Md { "## " } else { "" };
            println!("{h}Drive from {source} ({} samples at {} s)", tr.len(), rec.dt);
            println!(
                "scale {:.4} x fit {:.4}; high-pass {} Hz (order {} zero-phase), baseline order {}, pads {} s, taper {} s",
                r.scale,
                r.fit_scale,
                args.highpass,
                args.highpass_order,
                args.baseline_order,
                args.pad,
                args.taper
            );
            println!("| quantity | requested | achieved | limit | use |");
            println!("|---|---|---|---|---|");
            println!(
                "| PGA [g] | {:.4} | {:.4} | {:.3} | {:.1} % |",
                r.requested.pga / G,
                r.achieved.pga / G,
                limits.accel_m_s2 / G,
                100.0 * r.limit_use.acceleration
            );
            println!(
                "| PGV [m/s] | {:.4} | {:.4} | {:.3} | {:.1} % |",
                r.requested.pgv,
                r.achieved.pgv,
                limits.velocity_m_s,
                100.0 * r.limit_use.velocity
            );
            println!(
                "| PGD [m] | {:.4} | {:.4} | {:.3} | {:.1} % |",
                r.requested.pgd,
                r.achieved.pgd,
                limits.stroke_m,
                100.0 * r.limit_use.stroke
            );
            let e = r.spectrum_error;
            println!(
                "PSA error of the drive vs the scaled record ({} % damping, {} periods 0.03-3 s): RMS {:.2} %, max {:.2} % at {:.3} s",
                e.damping * 100.0,
                e.periods,
                100.0 * e.rms_rel,
                100.0 * e.max_abs_rel,
                e.max_at_period_s
            );
            println!("wrote {} and {}", args.out.display(), svg.display());
        }
    }
    Ok(())
}
