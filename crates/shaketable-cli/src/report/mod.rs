//! Reports of runs: every channel as CSV, comparison plots (SVG + PNG) and a Markdown report.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::bail;

use shaketable::analysis::frf::welch_h1;
use shaketable::analysis::psd::welch_psd;
use shaketable::analysis::spectrum::{log_spaced, response_spectrum};
use shaketable::experiment::procedure::VariantRun;
use shaketable::experiment::recording::Recording;
use shaketable::types::{ACT_NAMES, DOF_NAMES, Dof, N_DOF};

use crate::csv;
use crate::output::write_text;
use crate::plot::{Panel, Series, save};
use crate::scenario_io::LoadedScenario;

pub use crate::scenario_io::slug;

pub mod json;

use json::{ObserverJson, RunReport};

/// Unit label and scale to display a DOF (mm for translations, mrad for rotations).
fn display_unit(dof: usize) -> (&'static str, f64) {
    if Dof::ALL[dof].is_rotation() {
        ("mrad", 1e3)
    } else {
        ("mm", 1e3)
    }
}

/// Column names of [`write_recording_csv`], in order: `t_s`, `ref_<dof>`, then per table `n`
/// `t<n>_pose_<dof>`, `t<n>_meas_<dof>`, `t<n>_sync_<dof>`, `t<n>_force_n_<act>`,
/// `t<n>_inner_n_<act>` and `t<n>_valve_<act>`. These names are a contract with users' scripts.
pub fn recording_headers(tables: usize) -> Vec<String> {
    let mut headers: Vec<String> = vec!["t_s".into()];
    headers.extend(DOF_NAMES.iter().map(|name| format!("ref_{name}")));
    for n in 1..=tables {
        for label in ["pose", "meas", "sync"] {
            headers.extend(DOF_NAMES.iter().map(|name| format!("t{n}_{label}_{name}")));
        }
        for label in ["force_n", "inner_n", "valve"] {
            headers.extend(ACT_NAMES.iter().map(|name| format!("t{n}_{label}_{name}")));
        }
    }
    headers
}

/// The values of sample `r` in the order of [`recording_headers`].
fn recording_row(rec: &Recording, r: usize) -> impl Iterator<Item = f64> + '_ {
    let tables = rec.tables.iter().flat_map(move |table| {
        let dofs = [&table.pose, &table.measured, &table.sync_correction];
        let acts = [&table.actuator_force, &table.inner_force, &table.valve_command];
        dofs.into_iter()
            .flat_map(move |d| d[r].iter().copied())
            .chain(acts.into_iter().flat_map(move |a| a[r].iter().copied()))
    });
    std::iter::once(rec.time[r])
        .chain(rec.reference[r].iter().copied())
        .chain(tables)
}

/// Write every channel of a recording as CSV (SI units): time, reference, then per table the
/// true pose, the measured pose, the sync correction, actuator and inner forces, valve commands
/// (columns named by [`recording_headers`]). Values are written in their shortest form that
/// reads back to the same `f64`, a row at a time, without copying the channels.
pub fn write_recording_csv(path: &Path, rec: &Recording) -> anyhow::Result<()> {
    let rows = rec.time.len();
    let lengths = std::iter::once(rec.reference.len()).chain(rec.tables.iter().flat_map(|t| {
        [
            t.pose.len(),
            t.measured.len(),
            t.sync_correction.len(),
            t.actuator_force.len(),
            t.inner_force.len(),
            t.valve_command.len(),
        ]
    }));
    if let Some(len) = lengths.into_iter().find(|&len| len != rows) {
        bail!("internal: a recorded channel has {len} samples, the time axis {rows}");
    }
    let headers = recording_headers(rec.tables.len());
    let names: Vec<&str> = headers.iter().map(String::as_str).collect();
    csv::write_rows(path, &names, (0..rows).map(|r| recording_row(rec, r)))
}

/// The metrics as a plain-text table.
pub fn metrics_text(doc: &RunReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {}: {:.1} s simulated per variant, {:.2} s wall ({:.0}x real time per core, {:.1} cores busy)",
        doc.scenario, doc.simulated_time_s, doc.wall_time_s, doc.real_time_per_core, doc.cores_busy
    );
    for v in &doc.variants {
        let _ = writeln!(s, "\n[{}]", v.name);
        let _ = writeln!(
            s,
            "  {:<22} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "(mm / mrad)", "x", "y", "z", "rx", "ry", "rz"
        );
        let row = |label: String, vals: [f64; N_DOF]| {
            format!(
                "  {label:<22} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}\n",
                vals[0] * 1e3,
                vals[1] * 1e3,
                vals[2] * 1e3,
                vals[3] * 1e3,
                vals[4] * 1e3,
                vals[5] * 1e3
            )
        };
        let arr = |d: &shaketable::experiment::metrics::DofValues| [d.x, d.y, d.z, d.rx, d.ry, d.rz];
        for t in &v.metrics.tracking {
            s += &row(format!("tracking t{} RMS", t.table), arr(&t.rms));
            s += &row(format!("tracking t{} max", t.table), arr(&t.max));
        }
        if let Some(d) = &v.tracking_delay_compensated {
            for t in &d.tracking {
                let lags: Vec<String> = d.lag_samples[t.table - 1]
                    .iter()
                    .flatten()
                    .map(|p| p.to_string())
                    .collect();
                let label = format!("t{} z^-p r - y, p {}", t.table, lags.join("/"));
                s += &row(format!("{label} RMS"), arr(&t.rms));
                s += &row(format!("{label} max"), arr(&t.max));
            }
        }
        s += &row("sync RMS".into(), arr(&v.metrics.sync.rms));
        s += &row("sync max".into(), arr(&v.metrics.sync.max));
        if let Some(p) = &v.sync_predicted_max {
            s += &row("sync predicted max".into(), arr(p));
        }
        match &v.observer {
            Some(ObserverJson {
                f_q_hz: Some(f),
                source,
            }) => {
                let _ = writeln!(s, "  observer: f_q {f:.0} Hz ({source})");
            }
            Some(ObserverJson { f_q_hz: None, .. }) => {
                let _ = writeln!(
                    s,
                    "  observer: LEFT OUT (commissioning's check found no f_q with a stable observer loop for this inverse form)"
                );
            }
            None => {}
        }
        if let Some(t) = &v.trip {
            let _ = writeln!(
                s,
                "  TRIPPED at {:.3} s: {:?}, table {}, channel {}, value {:.4e} over limit {:.4e} (metrics cover the samples before the trip)",
                t.report.trip.time_s,
                t.report.trip.cause,
                t.report
                    .trip
                    .table
                    .map_or("-".to_string(), |i| (i + 1).to_string()),
                t.channel_name,
                t.report.trip.value,
                t.report.trip.limit
            );
            if let (Some(e), Some(rate)) = (t.report.trip.sync_error_measured, t.report.trip.sync_error_rate)
            {
                let _ = writeln!(
                    s,
                    "  sync error at the trip: measured {e:.4e}, rate {rate:.4e} /s (predicted = measured + rate x the interlock's sync response time)"
                );
            }
            let r = &t.report;
            s += &row("ramp sync max".into(), arr(&r.ramp_sync_error_max));
            s += &row("sync at trip".into(), arr(&r.trip_sync_error));
            s += &row(
                "ramp sync max in limit".into(),
                arr(&r.ramp_sync_error_max_within_limit),
            );
            let recovery = r
                .sync_recovery_time_s
                .map_or("never".to_string(), |d| format!("{:.1} ms", d * 1e3));
            let leader = r.leader.map_or("none (common trajectory)".to_string(), |l| {
                format!("table {}", l + 1)
            });
            let _ = writeln!(
                s,
                "  ramp-down: back within the sync limit after {recovery}; followed a table that lost authority: {leader}"
            );
        }
        let f = &v.metrics.forces;
        let _ = writeln!(
            s,
            "  forces max [N]: horizontal output {:.0}, inner {:.0}; vertical output {:.0}, inner {:.0}",
            f.horizontal_output_max_n,
            f.horizontal_inner_max_n,
            f.vertical_output_max_n,
            f.vertical_inner_max_n
        );
        if let (Some(a), Some(c)) = (&v.acceptance, &doc.acceptance_criteria) {
            let _ = writeln!(
                s,
                "  acceptance ({:.0} % damping, {}-{} s; PSA max <= {} %, RMS <= {} %, acc RMS <= {} %): {}",
                c.damping * 100.0,
                c.period_band_s[0],
                c.period_band_s[1],
                c.psa_error_max_pct,
                c.psa_error_rms_pct,
                c.rms_error_pct,
                if a.accepted { "accepted" } else { "not accepted" }
            );
            for t in &a.tables {
                let _ = writeln!(
                    s,
                    "    t{} {}: PSA max {:.1} % RMS {:.1} %, acc RMS {:.1} %, acc peak {:+.1} %, disp RMS {:.4} mm: {}",
                    t.table,
                    t.axis,
                    t.psa_error_max_pct,
                    t.psa_error_rms_pct,
                    t.acc_rms_error_pct,
                    t.acc_peak_error_pct,
                    t.disp_rms_error_m * 1e3,
                    if t.passed { "pass" } else { "fail" }
                );
            }
        }
    }
    for n in &doc.not_run {
        let _ = writeln!(
            s,
            "\n[{}]\n  NOT RUN: stopped by the operator before it started",
            n.name
        );
    }
    s
}

/// The time window of the response plots, s: the scenario's `plot_window_s`; else, for record
/// references, the records' strong-motion window (from the first to the last sample above 5 % of
/// the peak acceleration, `analysis::metrics::strong_motion_window`) widened to show every trip
/// with 1 s either side; else 1 s either side of the trips when a variant tripped; else the last
/// second.
fn plot_window_s(scn: &LoadedScenario, runs: &[VariantRun]) -> [f64; 2] {
    let dt = scn.plant.period;
    let end = scn.reference.len() as f64 * dt;
    if let Some(w) = scn.spec.plot_window_s {
        return w;
    }
    let trips: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.trip.as_ref().map(|t| t.trip.time_s))
        .collect();
    let around_trips = |[a, b]: [f64; 2]| {
        trips.iter().fold([a, b], |[a, b], &t| {
            [a.min((t - 1.0).max(0.0)), b.max((t + 1.0).min(end))]
        })
    };
    let windows: Vec<(usize, usize)> = scn
        .records
        .iter()
        .filter_map(|(j, _)| scn.reference.acc_column(*j))
        .map(shaketable::analysis::metrics::strong_motion_window)
        .collect();
    if let (Some(a), Some(b)) = (
        windows.iter().map(|w| w.0).min(),
        windows.iter().map(|w| w.1).max(),
    ) {
        return around_trips([a as f64 * dt, b as f64 * dt]);
    }
    if let Some(&first) = trips.first() {
        return around_trips([first, first]);
    }
    [(end - 1.0).max(0.0), end]
}

/// The recorded samples of `rec` inside `[t0, t1]` s (at least one).
fn window(rec: &Recording, [t0, t1]: [f64; 2]) -> std::ops::Range<usize> {
    let n = rec.len();
    let a = ((t0 / rec.dt).max(0.0) as usize).min(n.saturating_sub(1));
    let b = ((t1 / rec.dt).ceil() as usize).clamp(a + 1, n);
    a..b
}

/// `panel` with a marker at each tripped variant's trip time (those in `runs`), inside `[t0, t1]`.
fn with_trips(mut panel: Panel, runs: &[VariantRun], [t0, t1]: [f64; 2]) -> Panel {
    for r in runs {
        if let Some(t) = &r.trip
            && (t0..=t1).contains(&t.trip.time_s)
        {
            panel = panel.with_marker(format!("trip {} ({:?})", r.name, t.trip.cause), t.trip.time_s);
        }
    }
    panel
}

/// Write the comparison plots and `report.md` of a run.
pub fn write_run_report(
    out: &Path,
    scn: &LoadedScenario,
    runs: &[VariantRun],
    doc: &RunReport,
) -> anyhow::Result<()> {
    let mut md = String::new();
    let _ = writeln!(md, "# Run report: {}\n", scn.spec.name);
    if !scn.spec.description.is_empty() {
        let _ = writeln!(md, "{}\n", scn.spec.description);
    }
    let _ = writeln!(
        md,
        "Scenario `{}`, {:.1} s per variant at {} ms, seed {}, {} tables; {:.2} s wall, {:.0}x real time per core.\n",
        scn.source,
        doc.simulated_time_s,
        scn.plant.period * 1e3,
        scn.spec.seed,
        scn.plant.num_tables,
        doc.wall_time_s,
        doc.real_time_per_core
    );
    let _ = writeln!(
        md,
        "## Metrics\n\nErrors in mm (translations) and mrad (rotations); tracking = reference - true pose, sync = table 2 - table 1.\n"
    );
    let _ = writeln!(md, "```text\n{}```\n", metrics_text(doc));
    let tracked: Vec<usize> = (0..N_DOF).filter(|&j| scn.tracked[j]).collect();
    let dofs = if tracked.is_empty() { vec![2] } else { tracked };
    let _ = writeln!(md, "## Plots\n");
    for &j in &dofs {
        let name = DOF_NAMES[j];
        let (unit, k) = display_unit(j);
        // References and responses over the plot window, one panel per variant.
        let span = plot_window_s(scn, runs);
        let mut panels = Vec::new();
        for r in runs {
            let rec = &r.recording;
            let w = window(rec, span);
            let t = &rec.time[w.clone()];
            let mut p = Panel::new(
                &format!("{} — {name} response", r.name),
                "t [s]",
                &format!("{name} [{unit}]"),
            )
            .with(Series::new(
                "reference",
                t,
                &rec.reference[w.clone()]
                    .iter()
                    .map(|v| v[j] * k)
                    .collect::<Vec<_>>(),
            ));
            for (ti, table) in rec.tables.iter().enumerate() {
                let y: Vec<f64> = table.pose[w.clone()].iter().map(|v| v[j] * k).collect();
                p = p.with(Series::new(format!("table {}", ti + 1), t, &y));
            }
            panels.push(with_trips(p, std::slice::from_ref(r), span));
        }
        save(&panels, &out.join(format!("response-{name}")))?;
        let _ = writeln!(md, "![response {name}](response-{name}.png)\n");
        // Tracking errors, one panel per table, one series per variant.
        let n_tables = runs.first().map_or(0, |r| r.recording.tables.len());
        let mut panels = Vec::new();
        for ti in 0..n_tables {
            let mut p = Panel::new(
                &format!("tracking error {name}, table {}", ti + 1),
                "t [s]",
                &format!("error [{unit}]"),
            );
            for r in runs {
                let rec = &r.recording;
                let e: Vec<f64> = rec
                    .reference
                    .iter()
                    .zip(&rec.tables[ti].pose)
                    .map(|(a, b)| (a[j] - b[j]) * k)
                    .collect();
                p = p.with(Series::new(r.name.clone(), &rec.time, &e));
            }
            panels.push(with_trips(p, runs, [0.0, f64::INFINITY]));
        }
        save(&panels, &out.join(format!("tracking-error-{name}")))?;
        let _ = writeln!(md, "![tracking error {name}](tracking-error-{name}.png)\n");
        if n_tables >= 2 {
            let mut p = Panel::new(
                &format!("synchronization error {name} (table 2 - table 1)"),
                "t [s]",
                &format!("error [{unit}]"),
            );
            let mut spectrum = Panel::new(
                &format!("synchronization error spectrum {name}"),
                "f [Hz]",
                &format!("ASD [{unit}/√Hz]"),
            )
            .log_x()
            .log_y();
            for r in runs {
                let rec = &r.recording;
                let e: Vec<f64> = rec.sync_error(0, 1).iter().map(|v| v[j] * k).collect();
                p = p.with(Series::new(r.name.clone(), &rec.time, &e));
                if let Ok(psd) = welch_psd(&e, 1.0 / rec.dt, 2048) {
                    spectrum = spectrum.with(Series::new(
                        r.name.clone(),
                        &psd.freq_hz[1..],
                        &psd.amplitude()[1..],
                    ));
                }
            }
            let p = with_trips(p, runs, [0.0, f64::INFINITY]);
            save(&[p, spectrum], &out.join(format!("sync-error-{name}")))?;
            let _ = writeln!(md, "![sync error {name}](sync-error-{name}.png)\n");
        }
        // Tracking error spectra of table 1 and FRF (reference -> true pose) per table.
        let mut spec = Panel::new(
            &format!("tracking error spectrum {name}, table 1"),
            "f [Hz]",
            &format!("ASD [{unit}/√Hz]"),
        )
        .log_x()
        .log_y();
        let mut mag = Panel::new(
            &format!("frequency response {name} (reference -> table)"),
            "f [Hz]",
            "|H| [dB]",
        )
        .log_x();
        let mut phase = Panel::new("phase", "f [Hz]", "phase [deg]").log_x();
        for r in runs {
            let rec = &r.recording;
            let fs = 1.0 / rec.dt;
            let e: Vec<f64> = rec
                .reference
                .iter()
                .zip(&rec.tables[0].pose)
                .map(|(a, b)| (a[j] - b[j]) * k)
                .collect();
            if let Ok(psd) = welch_psd(&e, fs, 2048) {
                spec = spec.with(Series::new(
                    r.name.clone(),
                    &psd.freq_hz[1..],
                    &psd.amplitude()[1..],
                ));
            }
            let x: Vec<f64> = rec.reference.iter().map(|v| v[j]).collect();
            for (ti, table) in rec.tables.iter().enumerate() {
                let y: Vec<f64> = table.pose.iter().map(|v| v[j]).collect();
                if let Ok(h) = welch_h1(&x, &y, fs, 2048.min(x.len())) {
                    let keep: Vec<usize> = (1..h.freq_hz.len())
                        .filter(|&b| h.coherence[b] > 0.9 && h.freq_hz[b] <= 120.0)
                        .collect();
                    if keep.is_empty() {
                        continue;
                    }
                    let f: Vec<f64> = keep.iter().map(|&b| h.freq_hz[b]).collect();
                    let m: Vec<f64> = keep.iter().map(|&b| h.magnitude_db(b)).collect();
                    let ph: Vec<f64> = keep.iter().map(|&b| h.phase_deg(b)).collect();
                    let label = format!("{} t{}", r.name, ti + 1);
                    mag = mag.with(Series::new(label.clone(), &f, &m));
                    phase = phase.with(Series::new(label, &f, &ph));
                }
            }
        }
        save(&[spec], &out.join(format!("error-spectrum-{name}")))?;
        let _ = writeln!(md, "![error spectrum {name}](error-spectrum-{name}.png)\n");
        if !mag.series.is_empty() {
            save(&[mag, phase], &out.join(format!("frf-{name}")))?;
            let _ = writeln!(md, "![frequency response {name}](frf-{name}.png)\n");
        }
    }
    // Response spectra of achieved vs reference acceleration for record references (Fig. 27:
    // 2 % damping over 0.03-0.3 s; and 5 % over 0.03-3 s as test standards use).
    for (j, _) in &scn.records {
        let j = *j;
        let name = DOF_NAMES[j];
        let _ = writeln!(
            md,
            "### Response spectra, {name} (each table achieved vs reference)\n"
        );
        let _ = writeln!(
            md,
            "| variant | table | damping | periods | max abs. PSA error | RMS PSA error |\n|---|---:|---|---|---:|---:|"
        );
        let mut panels = Vec::new();
        for (damping, t0, t1) in [(0.02, 0.03, 0.3), (0.05, 0.03, 3.0)] {
            let periods = log_spaced(t0, t1, 60);
            let mut p = Panel::new(
                &format!("response spectrum {name}, {:.0} % damping", damping * 100.0),
                "T [s]",
                "PSA [g]",
            )
            .log_x();
            let acc_ref: Vec<f64> = scn
                .reference
                .acc_column(j)
                .map_or_else(|| vec![0.0; scn.reference.len()], <[f64]>::to_vec);
            let dt = scn.plant.period;
            let Ok(reference) = response_spectrum(&acc_ref, dt, &periods, damping) else {
                continue;
            };
            p = p.with(Series::new(
                "reference",
                &reference.periods(),
                &reference.psa().iter().map(|a| a / 9.8).collect::<Vec<_>>(),
            ));
            for r in runs {
                let rec = &r.recording;
                for (t, table) in rec.tables.iter().enumerate() {
                    let pos: Vec<f64> = table.pose.iter().map(|v| v[j]).collect();
                    let acc = shaketable::signals::trajectory::Trajectory::from_position(pos, rec.dt).acc;
                    let Ok(rs) = response_spectrum(&acc, rec.dt, &periods, damping) else {
                        continue;
                    };
                    let rel: Vec<f64> = rs
                        .psa()
                        .iter()
                        .zip(reference.psa())
                        .map(|(a, b)| (a - b) / b)
                        .collect();
                    let max = rel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let rms = (rel.iter().map(|v| v * v).sum::<f64>() / rel.len() as f64).sqrt();
                    let _ = writeln!(
                        md,
                        "| {} | {} | {:.0} % | {t0}-{t1} s | {:.1} % | {:.1} % |",
                        r.name,
                        t + 1,
                        damping * 100.0,
                        max * 100.0,
                        rms * 100.0
                    );
                    p = p.with(Series::new(
                        format!("{} t{}", r.name, t + 1),
                        &rs.periods(),
                        &rs.psa().iter().map(|a| a / 9.8).collect::<Vec<_>>(),
                    ));
                }
            }
            panels.push(p);
        }
        save(&panels, &out.join(format!("response-spectrum-{name}")))?;
        let _ = writeln!(
            md,
            "\n![response spectrum {name}](response-spectrum-{name}.png)\n"
        );
    }
    if let Some(c) = &doc.acceptance_criteria {
        let _ = writeln!(
            md,
            "## Acceptance of the records\n\nEach table against the record's motion, scored as `shaketable iterate` scores a drive: TRS vs RRS at {:.0} % damping over {}-{} s (band {:+.0} % / {:+.0} %), PSA max <= {} %, PSA RMS <= {} %, acceleration RMS error <= {} % of the record's.\n",
            c.damping * 100.0,
            c.period_band_s[0],
            c.period_band_s[1],
            c.band.lower * 100.0,
            c.band.upper * 100.0,
            c.psa_error_max_pct,
            c.psa_error_rms_pct,
            c.rms_error_pct
        );
        let _ = writeln!(
            md,
            "| variant | table | axis | PSA max (%) | PSA RMS (%) | acc RMS (%) | acc peak (%) | disp RMS (mm) | result |\n|---|---:|---|---:|---:|---:|---:|---:|---|"
        );
        for v in &doc.variants {
            let Some(a) = &v.acceptance else {
                let _ = writeln!(
                    md,
                    "| {} | | | | | | | | not scored (tripped or decimated) |",
                    v.name
                );
                continue;
            };
            for t in &a.tables {
                let _ = writeln!(
                    md,
                    "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:+.1} | {:.4} | {} |",
                    v.name,
                    t.table,
                    t.axis,
                    t.psa_error_max_pct,
                    t.psa_error_rms_pct,
                    t.acc_rms_error_pct,
                    t.acc_peak_error_pct,
                    t.disp_rms_error_m * 1e3,
                    if t.passed { "pass" } else { "fail" }
                );
            }
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "## Files\n\nEvery channel of each variant is in `<variant>.csv` (SI units: m, rad, N, normalised valve commands)."
    );
    write_text(&out.join("report.md"), &md)
}

#[cfg(test)]
mod tests {
    use shaketable::experiment::recording::TableRecording;
    use shaketable::types::{ActVec, DofVec};

    use super::*;
    use crate::csv::Table;

    /// The column names as the recording CSV has always spelled them.
    fn contract_headers(tables: usize) -> Vec<String> {
        let mut headers = vec!["t_s".to_string()];
        for name in DOF_NAMES {
            headers.push(format!("ref_{name}"));
        }
        for n in 1..=tables {
            for label in ["pose", "meas", "sync"] {
                for name in DOF_NAMES {
                    headers.push(format!("t{n}_{label}_{name}"));
                }
            }
            for label in ["force_n", "inner_n", "valve"] {
                for name in ACT_NAMES {
                    headers.push(format!("t{n}_{label}_{name}"));
                }
            }
        }
        headers
    }

    #[test]
    fn recording_csv_reads_back_bit_for_bit_under_the_contract_names() {
        let mut s: u64 = 0x0DDB_1A5E_5BAD_5EED;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Mixed magnitudes: forces of 1e5 N down to sync corrections of 1e-9 m.
            let mantissa = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            mantissa * 10f64.powi((s % 15) as i32 - 9)
        };
        let n = 2_000;
        let dt = 1.0 / 1024.0;
        let mut rec = Recording::with_capacity(2, n, dt);
        for k in 0..n {
            rec.time.push(k as f64 * dt);
            rec.reference.push(DofVec::from_fn(|_, _| next()));
        }
        for table in &mut rec.tables {
            let dof =
                |next: &mut dyn FnMut() -> f64| (0..n).map(|_| DofVec::from_fn(|_, _| next())).collect();
            let act =
                |next: &mut dyn FnMut() -> f64| (0..n).map(|_| ActVec::from_fn(|_, _| next())).collect();
            *table = TableRecording {
                pose: dof(&mut next),
                measured: dof(&mut next),
                loop_reference: dof(&mut next),
                sync_correction: dof(&mut next),
                actuator_force: act(&mut next),
                inner_force: act(&mut next),
                valve_command: act(&mut next),
            };
        }
        let path = std::env::temp_dir().join(format!("shaketable-recording-{}.csv", std::process::id()));
        write_recording_csv(&path, &rec).unwrap();
        let t = Table::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(t.headers, contract_headers(2));
        assert_eq!(t.headers, recording_headers(2));
        assert_eq!(t.rows(), n);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(t.column("t_s").unwrap()), bits(&rec.time));
        for (j, name) in DOF_NAMES.iter().enumerate() {
            let want: Vec<f64> = rec.reference.iter().map(|v| v[j]).collect();
            assert_eq!(
                bits(t.column(&format!("ref_{name}")).unwrap()),
                bits(&want),
                "ref_{name}"
            );
        }
        for (i, table) in rec.tables.iter().enumerate() {
            let n = i + 1;
            for (label, data) in [
                ("pose", &table.pose),
                ("meas", &table.measured),
                ("sync", &table.sync_correction),
            ] {
                for (j, name) in DOF_NAMES.iter().enumerate() {
                    let col = format!("t{n}_{label}_{name}");
                    let want: Vec<f64> = data.iter().map(|v| v[j]).collect();
                    assert_eq!(bits(t.column(&col).unwrap()), bits(&want), "{col}");
                }
            }
            for (label, data) in [
                ("force_n", &table.actuator_force),
                ("inner_n", &table.inner_force),
                ("valve", &table.valve_command),
            ] {
                for (j, name) in ACT_NAMES.iter().enumerate() {
                    let col = format!("t{n}_{label}_{name}");
                    let want: Vec<f64> = data.iter().map(|v| v[j]).collect();
                    assert_eq!(bits(t.column(&col).unwrap()), bits(&want), "{col}");
                }
            }
        }
    }

    #[test]
    fn ragged_recording_is_refused() {
        let mut rec = Recording::with_capacity(1, 2, 0.001);
        rec.time = vec![0.0, 0.001];
        rec.reference = vec![DofVec::zeros(); 2];
        let path = std::env::temp_dir().join(format!("shaketable-ragged-{}.csv", std::process::id()));
        let err = write_recording_csv(&path, &rec).unwrap_err().to_string();
        assert!(err.contains("0 samples"), "{err}");
    }
}
