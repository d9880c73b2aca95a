//! `shaketable design`: the hydraulic design calculator of the paper's section 2.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use shaketable::design::{DesignReport, DesignSpec, ReportLine, valve};
use shaketable::signals::record::{Record, parse_record};
use shaketable::units::{G, m3_to_l, m3s_to_lpm, pa_to_mpa};

use crate::output::{self, Format};
use crate::plot::{self, Panel, Series};

/// The default record: El Centro 1940 NS, Peknold version (public domain; see
/// crates/shaketable/tests/data/README.md).
const DEFAULT_RECORD: &str = include_str!("../../../shaketable/tests/data/elcentro.dat");
const DEFAULT_RECORD_NAME: &str = "elcentro.dat (built in)";

/// Arguments of `shaketable design`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design spec (TOML, units in the field names, e.g. `supply_pressure_mpa`). Every field is
    /// optional; without a file the paper's Table 1 system is used (examples/design-paper.toml).
    pub spec: Option<PathBuf>,
    /// Earthquake record for the power-supply sizing (eqs 9-13): PEER `.AT2`, or one/two-column
    /// text, acceleration in g. Default: El Centro 1940 NS (`elcentro.dat`, built in).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Sample interval [s] of the record (1e-6 to 10), for files that do not state one (or to
    /// override it).
    #[arg(long, value_parser = crate::limits::float_in(1e-6, 10.0, "s"))]
    pub dt: Option<f64>,
    /// Output format on stdout: text table, JSON (SI units), Markdown, or CSV rows.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Directory to write `design.md` and the plots (SVG + PNG) into.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `shaketable design`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = match &args.spec {
        Some(path) => {
            let text = output::read_text(path)?;
            DesignSpec::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
        }
        None => DesignSpec::paper(),
    };
    let record = load_record(args.record.as_deref(), args.dt)?;
    // The power supply holds one flow series per cylinder and about a dozen more.
    let series = 2 * spec.horizontal_cylinders_per_direction + spec.vertical_cylinders + 12;
    crate::limits::check_memory(
        &format!("the power supply from {} samples", record.len()),
        (series * record.len()) as f64 * 8.0,
        "use a shorter record",
    )?;
    let report = DesignReport::compute(&spec, &record).map_err(|e| match (&e, &args.spec, &args.record) {
        (shaketable::design::DesignError::Record { .. }, _, Some(path)) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        (_, Some(path), _) => anyhow::anyhow!("{}: {e}", path.display()),
        _ => anyhow::anyhow!("{e}"),
    })?;
    let lines = report.lines();
    match args.format {
        Format::Json => output::print_json(&report)?,
        Format::Text => print!("{}", text_table(&lines)),
        Format::Md => print!("{}", markdown(&report, &lines)),
        Format::Csv => print!("{}", csv_rows(&lines)?),
    }
    if let Some(dir) = &args.out {
        write_out(dir, &report, &lines)?;
    }
    Ok(())
}

pub(crate) fn load_record(path: Option<&Path>, dt: Option<f64>) -> anyhow::Result<Record> {
    match path {
        Some(path) => {
            let text = output::read_text(path)?;
            Ok(parse_record(&text, &path.display().to_string(), dt)?)
        }
        None => Ok(parse_record(DEFAULT_RECORD, DEFAULT_RECORD_NAME, dt)?),
    }
}

fn number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a >= 1000.0 {
        format!("{v:.1}")
    } else if a >= 10.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.4}")
    }
}

fn diff(line: &ReportLine) -> String {
    line.relative_difference()
        .map_or_else(String::new, |d| format!("{:+.2} %", 100.0 * d))
}

fn text_table(lines: &[ReportLine]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<14} {:<42} {:>12} {:>10} {:<6} {:>9}",
        "equation", "quantity", "ours", "paper", "unit", "diff"
    );
    let _ = writeln!(out, "{}", "-".repeat(98));
    let mut section = "";
    for l in lines {
        if l.section != section {
            section = l.section;
            let _ = writeln!(out, "[section {section}]");
        }
        let _ = writeln!(
            out,
            "{:<14} {:<42} {:>12} {:>10} {:<6} {:>9}",
            l.equation,
            l.quantity,
            number(l.ours),
            l.paper.map_or_else(String::new, number),
            l.unit,
            diff(l)
        );
    }
    out
}

fn markdown(report: &DesignReport, lines: &[ReportLine]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Hydraulic design (paper section 2)\n");
    let _ = writeln!(
        out,
        "Record: {} (dt = {} s, T = {:.2} s), scaled to {} m/s peak velocity.\n",
        report.power_supply.record_name,
        report.power_supply.record_dt_s,
        report.power_supply.record_duration_s,
        report.spec.horizontal_record_peak_velocity_m_s
    );
    let _ = writeln!(
        out,
        "| section | quantity | equation | formula | inputs | ours | paper | unit | diff | note |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---:|---:|---|---:|---|");
    for l in lines {
        let _ = writeln!(
            out,
            "| {} | {} | {} | `{}` | {} | {} | {} | {} | {} | {} |",
            l.section,
            l.quantity,
            l.equation,
            l.formula,
            l.inputs,
            number(l.ours),
            l.paper.map_or_else(String::new, number),
            l.unit,
            diff(l),
            l.note
        );
    }
    let _ = writeln!(out, "\n## Load matching (Fig. 5)\n");
    let _ = writeln!(
        out,
        "| turning point | f [Hz] | force [kN] | max load pressure [MPa] | max load flow [L/min] | flow margin | pressure margin [MPa] | corner ratio | passes |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---|");
    for (name, d) in [("X/Y", &report.horizontal), ("Z", &report.vertical)] {
        for (k, m) in d.valve.load_matching.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {name} {} | {:.3} | {:.1} | {:.2} | {:.1} | {:.3} | {:.2} | {:.3} | {} |",
                k + 1,
                m.frequency_hz,
                m.force_amplitude_n * 1e-3,
                pa_to_mpa(m.max_load_pressure_pa),
                m3s_to_lpm(m.max_load_flow_m3_s),
                m.flow_margin,
                pa_to_mpa(m.pressure_margin_pa),
                m.corner_flow_ratio,
                if m.passes { "yes" } else { "NO" }
            );
        }
    }
    out
}

fn csv_rows(lines: &[ReportLine]) -> anyhow::Result<String> {
    let rows = lines.iter().map(|l| {
        [
            l.section.to_string(),
            l.quantity.to_string(),
            l.equation.to_string(),
            format!("{}", l.ours),
            l.paper.map_or_else(String::new, |p| format!("{p}")),
            l.unit.to_string(),
        ]
    });
    crate::csv::text_table(
        &["section", "quantity", "equation", "ours", "paper", "unit"],
        rows,
    )
}

pub(crate) fn write_out(dir: &Path, report: &DesignReport, lines: &[ReportLine]) -> anyhow::Result<()> {
    output::ensure_dir(dir)?;
    let mut md = markdown(report, lines);
    md.push_str(
        "\n## Plots\n\n![capability](capability.png)\n\n![load matching](load_matching.png)\n\n\
         ![record](record.png)\n\n![accumulator](accumulator.png)\n",
    );
    output::write_text(&dir.join("design.md"), &md)?;
    plot::save(&capability_panels(report), &dir.join("capability")).context("capability curve")?;
    plot::save(&load_matching_panels(report), &dir.join("load_matching")).context("load matching")?;
    plot::save(&record_panels(report), &dir.join("record")).context("record plot")?;
    plot::save(&accumulator_panels(report), &dir.join("accumulator")).context("accumulator plot")?;
    Ok(())
}

fn capability_panels(report: &DesignReport) -> Vec<Panel> {
    let (f_lo, f_hi) = report.spec.frequency_band_hz;
    let xy = report.horizontal.capability.sample(f_lo, f_hi, 400);
    let z = report.vertical.capability.sample(f_lo, f_hi, 400);
    let f: Vec<f64> = xy.iter().map(|p| p.frequency_hz).collect();
    let pick = |pts: &[shaketable::design::CapabilityPoint], k: usize| -> Vec<f64> {
        pts.iter()
            .map(|p| match k {
                0 => p.displacement_m * 1e3,
                1 => p.velocity_m_s,
                _ => p.acceleration_m_s2 / G,
            })
            .collect()
    };
    let titles = [
        (
            "Maximum capability (Fig. 4): displacement",
            "displacement amplitude [mm]",
        ),
        ("velocity", "velocity amplitude [m/s]"),
        ("acceleration", "acceleration amplitude [g]"),
    ];
    titles
        .iter()
        .enumerate()
        .map(|(k, (title, y))| {
            Panel::new(title, "frequency [Hz]", y)
                .log_x()
                .log_y()
                .with(Series::new("X/Y", &f, &pick(&xy, k)))
                .with(Series::new("Z", &f, &pick(&z, k)))
        })
        .collect()
}

fn load_matching_panels(report: &DesignReport) -> Vec<Panel> {
    let mut panels = Vec::new();
    for (name, d, letter) in [
        ("X/Y", &report.horizontal, ["a", "b"]),
        ("Z", &report.vertical, ["c", "d"]),
    ] {
        let curve = valve::valve_curve(&report.spec, &d.cylinder, d.rated_valve_flow_m3_s, 200);
        let (cp, cq): (Vec<f64>, Vec<f64>) =
            curve.iter().map(|(p, q)| (pa_to_mpa(*p), m3s_to_lpm(*q))).unzip();
        for (k, m) in d.valve.load_matching.iter().enumerate() {
            let (lp, lq): (Vec<f64>, Vec<f64>) = m
                .locus
                .iter()
                .chain(m.locus.first())
                .map(|(p, q)| (pa_to_mpa(*p), m3s_to_lpm(*q)))
                .unzip();
            // The rectangle of max force and max velocity at once, push side above, pull below.
            let (pp, pq) = (
                pa_to_mpa(m.force_amplitude_n / d.cylinder.push_area_m2()),
                m3s_to_lpm(d.cylinder.push_area_m2() * m.velocity_amplitude_m_s),
            );
            let (rp, rq) = (
                pa_to_mpa(m.force_amplitude_n / d.cylinder.pull_area_m2()),
                m3s_to_lpm(d.cylinder.pull_area_m2() * m.velocity_amplitude_m_s),
            );
            let rect_p = [-pp, pp, rp, -rp, -pp];
            let rect_q = [pq, pq, -rq, -rq, pq];
            let title = format!(
                "({}) {name} turning point {} ({:.3} Hz): {:.0} L/min valve, margin {:.2}",
                letter[k],
                k + 1,
                m.frequency_hz,
                m3s_to_lpm(d.rated_valve_flow_m3_s),
                m.flow_margin
            );
            panels.push(
                Panel::new(&title, "load pressure [MPa]", "load flow [L/min]")
                    .with(Series::new("valve at rated opening", &cp, &cq))
                    .with(Series::new("load locus (sine)", &lp, &lq))
                    .with(Series::new("max force and velocity", &rect_p, &rect_q)),
            );
        }
    }
    panels
}

fn record_panels(report: &DesignReport) -> Vec<Panel> {
    let s = &report.power_supply.series;
    let name = &report.power_supply.record_name;
    vec![
        Panel::new(
            &format!("{name}: acceleration, scaled (Fig. 7a)"),
            "time [s]",
            "acceleration [m/s^2]",
        )
        .with(Series::new("", &s.time_s, &s.horizontal_accel_m_s2)),
        Panel::new("velocity, scaled (Fig. 7b)", "time [s]", "velocity [m/s]").with(Series::new(
            "",
            &s.time_s,
            &s.horizontal_velocity_m_s,
        )),
    ]
}

fn accumulator_panels(report: &DesignReport) -> Vec<Panel> {
    let p = &report.power_supply;
    let s = &p.series;
    let volume: Vec<f64> = s.working_volume_m3.iter().map(|v| m3_to_l(*v)).collect();
    let flow: Vec<f64> = s.total_flow_m3_s.iter().map(|q| m3s_to_lpm(*q)).collect();
    let pump = vec![m3s_to_lpm(p.pump_flow_m3_s); s.time_s.len()];
    vec![
        Panel::new(
            &format!(
                "Accumulator working volume V_w(t), eq. 11 (V_wc = {:.1} L)",
                m3_to_l(p.accumulator_working_volume_m3)
            ),
            "time [s]",
            "V_w [L]",
        )
        .with(Series::new("", &s.time_s, &volume)),
        Panel::new(
            "Total cylinder + pilot flow and pump flow",
            "time [s]",
            "flow [L/min]",
        )
        .with(Series::new("demand", &s.time_s, &flow))
        .with(Series::new("pump Q_B", &s.time_s, &pump)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(spec: Option<PathBuf>, out: Option<PathBuf>) -> Args {
        Args {
            spec,
            record: None,
            dt: None,
            format: Format::Json,
            out,
        }
    }

    #[test]
    fn default_run_writes_the_report_and_all_plots() {
        let dir = std::env::temp_dir().join(format!("shaketable-design-{}", std::process::id()));
        run(args(None, Some(dir.clone()))).unwrap();
        for name in [
            "design.md",
            "capability.png",
            "load_matching.svg",
            "record.png",
            "accumulator.svg",
        ] {
            assert!(dir.join(name).exists(), "{name}");
        }
        let md = std::fs::read_to_string(dir.join("design.md")).unwrap();
        assert!(md.contains("| 2.2 | horizontal max dynamic force | eq. 1 |"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_spec_file_error_names_the_file_and_field() {
        let path = std::env::temp_dir().join(format!("shaketable-bad-{}.toml", std::process::id()));
        std::fs::write(&path, "[gravity_balance]\nvertical_stroke_mm = 0\n").unwrap();
        let err = run(args(Some(path.clone()), None)).unwrap_err().to_string();
        assert!(
            err.contains("gravity_balance.vertical_stroke_mm") && err.contains(".toml"),
            "{err}"
        );
        let _ = std::fs::remove_file(&path);
    }
}
