//! The outputs of `shaketable sweep`: `sweep.csv` (one row per sample), `sweep.json`,
//! `sweep.md`, the sync-ratio plot, and the text summary on stdout.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;

use super::doc::{Stats, SweepDoc, VariantSummary};
use super::space::Space;
use crate::csv::text_table;
use crate::output::write_text;
use crate::plot::{Panel, Series, save};
use crate::report::slug;

/// Write `sweep.csv`, `sweep.json`, `sweep.md` and `sweep-sync-ratio.svg` / `.png` to `dir`.
pub fn write_all(dir: &Path, doc: &SweepDoc, space: &Space, jobs: usize) -> anyhow::Result<()> {
    write_text(&dir.join("sweep.csv"), &csv_text(doc)?)?;
    let json = serde_json::to_string_pretty(doc).context("cannot serialize the sweep")?;
    write_text(&dir.join("sweep.json"), &(json + "\n"))?;
    plot(doc, space, &dir.join("sweep-sync-ratio"))?;
    write_text(&dir.join("sweep.md"), &markdown(doc, jobs))
}

/// Column-name prefixes of the variants (slugs, made unique).
fn prefixes(doc: &SweepDoc) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (v, name) in doc.summary.0.iter().map(|(n, _)| n).enumerate() {
        let mut p = slug(name);
        if p.is_empty() || out.contains(&p) {
            p = format!("v{}-{p}", v + 1);
        }
        out.push(p);
    }
    out
}

fn cell(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or(String::new(), |x| format!("{x:.9e}"))
}

/// The CSV: `sample`, `seed`, the swept parameters, then per variant `<v>_sync_rms_m`,
/// `<v>_sync_max_m`, `<v>_sync_ratio`, `<v>_tracking_rms_m_t<n>`, `<v>_tripped` (0/1); a failed
/// run leaves its cells empty.
pub fn csv_text(doc: &SweepDoc) -> anyhow::Result<String> {
    let tables = doc.summary.0.first().map_or(0, |(_, s)| s.tracking_rms_m.len());
    let mut headers: Vec<String> = vec!["sample".into(), "seed".into()];
    headers.extend(doc.parameters.iter().map(|p| p.name.to_string()));
    for p in prefixes(doc) {
        headers.push(format!("{p}_sync_rms_m"));
        headers.push(format!("{p}_sync_max_m"));
        headers.push(format!("{p}_sync_ratio"));
        for t in 1..=tables {
            headers.push(format!("{p}_tracking_rms_m_t{t}"));
        }
        headers.push(format!("{p}_tripped"));
    }
    let names: Vec<&str> = headers.iter().map(String::as_str).collect();
    let rows = doc.rows.iter().map(|row| {
        let mut rec = vec![row.sample.to_string(), row.seed.to_string()];
        rec.extend(row.values.0.iter().map(|(_, v)| format!("{v}")));
        for v in &row.variants {
            rec.push(cell(v.sync_rms_m));
            rec.push(cell(v.sync_max_m));
            rec.push(cell(v.sync_ratio));
            for t in 0..tables {
                rec.push(cell(v.tracking_rms_m.get(t).copied()));
            }
            rec.push(if v.error.is_some() {
                String::new()
            } else {
                u8::from(v.tripped).to_string()
            });
        }
        rec
    });
    text_table(&names, rows)
}

/// Metric rows of a variant's summary: label, stats, display scale.
fn metric_rows(s: &VariantSummary) -> Vec<(String, Option<Stats>, f64)> {
    let mut out = vec![
        ("sync RMS z [mm]".to_string(), s.sync_rms_m, 1e3),
        ("sync max z [mm]".to_string(), s.sync_max_m, 1e3),
        ("sync ratio [-]".to_string(), s.sync_ratio, 1.0),
    ];
    for (t, st) in s.tracking_rms_m.iter().enumerate() {
        out.push((format!("tracking RMS t{} z [mm]", t + 1), *st, 1e3));
    }
    out
}

fn fmt(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn stats_cells(st: Option<Stats>, scale: f64) -> [String; 6] {
    match st {
        Some(s) => [s.min, s.p5, s.median, s.p95, s.max, s.mean].map(|v| fmt(v * scale)),
        None => std::array::from_fn(|_| "-".to_string()),
    }
}

fn parameters_line(doc: &SweepDoc) -> String {
    let mut parts: Vec<String> = doc
        .parameters
        .iter()
        .map(|p| match (&p.values, p.lo, p.hi) {
            (Some(v), _, _) => format!(
                "{} in {{{}}}",
                p.name,
                v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")
            ),
            (None, Some(lo), Some(hi)) => format!(
                "{} {lo}..{hi}{}",
                p.name,
                if p.log == Some(true) { " (log)" } else { "" }
            ),
            _ => p.name.to_string(),
        })
        .collect();
    if !doc.parameters.iter().any(|p| p.name == "plant_seed") {
        parts.push(format!("plant seed {} + draw", doc.seed));
    }
    parts.join("; ")
}

/// Trips counted by cause and channel over every run (None without a trip).
fn trip_causes(doc: &SweepDoc) -> Option<String> {
    let mut causes: Vec<(String, usize)> = Vec::new();
    for t in doc
        .rows
        .iter()
        .flat_map(|r| &r.variants)
        .filter_map(|v| v.trip.as_ref())
    {
        let key = format!("{} on {}", t.cause, t.channel);
        match causes.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => causes.push((key, 1)),
        }
    }
    if causes.is_empty() {
        return None;
    }
    let list: Vec<String> = causes.iter().map(|(k, n)| format!("{k} ({n})")).collect();
    Some(format!("trips by cause and channel: {}", list.join(", ")))
}

/// One line on the spread of each sync variant's ratio.
fn ratio_lines(doc: &SweepDoc) -> Vec<String> {
    let Some(reference) = &doc.reference_variant else {
        return vec!["sync ratio: no variant without sync control to compare with".into()];
    };
    doc.summary
        .0
        .iter()
        .enumerate()
        .filter(|(_, (name, _))| name != reference)
        .filter_map(|(v, (name, s))| {
            let n = doc
                .rows
                .iter()
                .filter(|r| r.variants.get(v).is_some_and(|d| d.sync_ratio.is_some()))
                .count();
            s.sync_ratio.map(|r| {
                format!(
                    "sync ratio {name} / {reference} over {n} samples: median {:.3}, 5-95 % {:.3}..{:.3}, min..max {:.3}..{:.3}, mean {:.3}",
                    r.median, r.p5, r.p95, r.min, r.max, r.mean
                )
            })
        })
        .collect()
}

/// The text summary (`jobs`: the worker threads, for the header).
pub fn text(doc: &SweepDoc, jobs: usize) -> String {
    let mut s = String::new();
    let variants = doc.summary.0.len();
    let _ = writeln!(
        s,
        "sweep {}: {} samples x {variants} variants, {:.1} s simulated each, {jobs} jobs, {:.1} s wall",
        doc.scenario, doc.samples, doc.simulated_time_s, doc.wall_time_s
    );
    let _ = writeln!(s, "parameters: {}", parameters_line(doc));
    let _ = writeln!(
        s,
        "controller designed {}; {}; z metrics after the scenario's settle time, statistics over the samples that ran through without a trip",
        if doc.design == "scenario" {
            "once on the scenario's plant"
        } else {
            "on each sample's plant"
        },
        if doc.interlocks {
            "interlocks on"
        } else {
            "NO interlocks"
        }
    );
    for (name, sum) in &doc.summary.0 {
        let _ = writeln!(
            s,
            "\n[{name}]  {} of {} samples ran through, trips {}{}",
            sum.completed,
            doc.samples,
            sum.trips,
            if sum.failures > 0 {
                format!(", FAILED {}", sum.failures)
            } else {
                String::new()
            }
        );
        let _ = writeln!(
            s,
            "  {:<24} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "", "min", "p5", "median", "p95", "max", "mean"
        );
        for (label, st, scale) in metric_rows(sum) {
            let c = stats_cells(st, scale);
            let _ = writeln!(
                s,
                "  {label:<24} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
                c[0], c[1], c[2], c[3], c[4], c[5]
            );
        }
    }
    s.push('\n');
    if let Some(line) = trip_causes(doc) {
        let _ = writeln!(s, "{line}");
    }
    for line in ratio_lines(doc) {
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The Markdown report (`jobs`: the worker threads, 0 to leave them out).
pub fn markdown(doc: &SweepDoc, jobs: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Sweep: {}\n", doc.scenario);
    let _ = writeln!(
        s,
        "{} samples ({} random draws per grid point, seed {}) x {} variants, {:.1} s simulated each {}; wall time {:.1} s{}.\n",
        doc.samples,
        doc.draws,
        doc.seed,
        doc.summary.0.len(),
        doc.simulated_time_s,
        if doc.interlocks {
            "under the interlocks"
        } else {
            "without interlocks"
        },
        doc.wall_time_s,
        if jobs > 0 {
            format!(" on {jobs} jobs")
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        s,
        "The controller of every variant is designed {}. Metrics are on z after the scenario's settle time; the sync ratio is a variant's sync RMS over {}'s on the same sample. The statistics cover the samples that ran through without a trip (a tripped run's metrics cover only its start).\n",
        if doc.design == "scenario" {
            "once, on the scenario's plant, and meets every sample's plant"
        } else {
            "on each sample's plant (`--redesign`)"
        },
        doc.reference_variant
            .as_deref()
            .map_or("(no variant without sync control)".to_string(), |r| format!(
                "`{r}`"
            ))
    );
    let _ = writeln!(s, "## Parameters\n");
    let _ = writeln!(s, "| parameter | swept over | meaning |");
    let _ = writeln!(s, "|---|---|---|");
    for p in &doc.parameters {
        let over = match (&p.values, p.lo, p.hi) {
            (Some(v), _, _) => v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", "),
            (None, Some(lo), Some(hi)) => format!(
                "{lo} .. {hi}{}",
                if p.log == Some(true) {
                    " (log-uniform)"
                } else {
                    " (uniform)"
                }
            ),
            _ => String::new(),
        };
        let _ = writeln!(s, "| `{}` | {over} | {} |", p.name, p.description);
    }
    if !doc.parameters.iter().any(|p| p.name == "plant_seed") {
        let _ = writeln!(
            s,
            "| plant seed | {} + draw | spreads, sensor offsets, noise |",
            doc.seed
        );
    }
    let _ = writeln!(s, "\n## Summary\n");
    let _ = writeln!(s, "| variant | metric | min | p5 | median | p95 | max | mean |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|");
    for (name, sum) in &doc.summary.0 {
        for (label, st, scale) in metric_rows(sum) {
            let c = stats_cells(st, scale);
            let _ = writeln!(
                s,
                "| {name} | {label} | {} | {} | {} | {} | {} | {} |",
                c[0], c[1], c[2], c[3], c[4], c[5]
            );
        }
    }
    let _ = writeln!(s, "\n| variant | ran through | trips | failed runs |");
    let _ = writeln!(s, "|---|---:|---:|---:|");
    for (name, sum) in &doc.summary.0 {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} |",
            sum.completed, sum.trips, sum.failures
        );
    }
    if let Some(line) = trip_causes(doc) {
        let _ = writeln!(s, "\n{line}.");
    }
    let _ = writeln!(s);
    for line in ratio_lines(doc) {
        let _ = writeln!(s, "- {line}");
    }
    let _ = writeln!(s, "\n![sync ratio per sample](sweep-sync-ratio.png)\n");
    let _ = writeln!(
        s,
        "Per sample: `sweep.csv` (one row per sample), `sweep.json` (parameters, rows, summary)."
    );
    s
}

/// The sync ratio of every sync variant per sample against each swept parameter (against the
/// plant seed when none is swept); the sync RMS when no variant runs without sync control.
fn plot(doc: &SweepDoc, space: &Space, stem: &Path) -> anyhow::Result<()> {
    let (y_label, title) = match &doc.reference_variant {
        Some(r) => (
            "sync ratio [-]".to_string(),
            format!("sync RMS z over {r}'s, per sample,"),
        ),
        None => (
            "sync RMS z [mm]".to_string(),
            "sync RMS z, per sample".to_string(),
        ),
    };
    let y_of = |row: &super::doc::RowDoc, v: usize| -> f64 {
        let d = &row.variants[v];
        match &doc.reference_variant {
            Some(_) => d.sync_ratio.unwrap_or(f64::NAN),
            None => d.sync_rms_m.map_or(f64::NAN, |x| x * 1e3),
        }
    };
    let shown: Vec<(usize, &String)> = doc
        .summary
        .0
        .iter()
        .map(|(n, _)| n)
        .enumerate()
        .filter(|(_, n)| doc.reference_variant.as_ref() != Some(*n))
        .collect();
    let mut axes: Vec<(String, Vec<f64>)> = space
        .params()
        .iter()
        .enumerate()
        .map(|(k, p)| {
            (
                p.name().to_string(),
                doc.rows
                    .iter()
                    .map(|r| r.values.0.get(k).map_or(f64::NAN, |(_, v)| *v))
                    .collect(),
            )
        })
        .collect();
    if axes.is_empty() {
        axes.push((
            "plant seed".to_string(),
            doc.rows.iter().map(|r| r.seed as f64).collect(),
        ));
    }
    let panels: Vec<Panel> = axes
        .iter()
        .map(|(name, x)| {
            let mut panel = Panel::new(&format!("{title} vs {name}"), name, &y_label);
            for (v, vname) in &shown {
                let y: Vec<f64> = doc.rows.iter().map(|r| y_of(r, *v)).collect();
                panel = panel.with(Series::points(vname.as_str(), x, &y));
            }
            panel
        })
        .collect();
    save(&panels, stem)?;
    Ok(())
}
