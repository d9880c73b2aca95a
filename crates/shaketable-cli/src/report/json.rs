//! The JSON documents of `run` and `control` (`--format json`): a contract, add keys and
//! rename none.

use serde::Serialize;
use shaketable::experiment::iteration::{Acceptance, AxisMetrics, SyncMetrics, assess_against};
use shaketable::experiment::metrics::DofValues;
use shaketable::experiment::params_file::ObserverChoice;
use shaketable::experiment::procedure::{DelayCompensated, VariantRun};
use shaketable::experiment::runner::RunMetrics;
use shaketable::experiment::scenario::ResolvedScenario;
use shaketable::experiment::supervised::TripReport;

/// The JSON document printed by `run --format json` (a contract: add keys, rename none).
#[derive(Debug, Serialize)]
pub struct RunReport {
    pub scenario: String,
    /// The criteria of every variant's `acceptance` (null without a record reference).
    pub acceptance_criteria: Option<Acceptance>,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    /// Cores busy on average over the run: the variants' `wall_time_s` summed over the run's
    /// `wall_time_s` (3 variants on 2 threads: 1.5; one variant: 1).
    pub cores_busy: f64,
    /// Real-time factor of one core, set-up included: the simulated seconds of all variants (to
    /// the trip's rest for a tripped one) over the sum of their `wall_time_s`, i.e. variants x
    /// `simulated_time_s` / (`wall_time_s` x `cores_busy`) when none tripped. 0 without runs.
    pub real_time_per_core: f64,
    pub variants: Vec<VariantReport>,
    /// Variants that did not run (an operator's stop on a rig came before they started), in
    /// the scenario's order; empty when every variant ran.
    pub not_run: Vec<NotRunJson>,
}

/// A variant that did not run.
#[derive(Debug, Clone, Serialize)]
pub struct NotRunJson {
    pub name: String,
    /// Why: `stopped_by_operator`.
    pub reason: &'static str,
}

/// One variant's metrics.
#[derive(Debug, Serialize)]
pub struct VariantReport {
    pub name: String,
    #[serde(flatten)]
    pub metrics: RunMetrics,
    pub wall_time_s: f64,
    /// The interlock trip, if one ended the variant early (null otherwise).
    pub trip: Option<TripJson>,
    /// The disturbance observer of a DOB variant (null for variants without one).
    pub observer: Option<ObserverJson>,
    /// Largest predicted sync error |e + de/dt t_response| per DOF until the trip or the end,
    /// m and rad (the interlock's `sync_predicted_peak`: the margin kept to the sync limit;
    /// null without the interlocks).
    pub sync_predicted_max: Option<DofValues>,
    /// Acceptance of the record axes on every table, as `iterate` scores a drive (null without
    /// a record reference, for a tripped variant, or with a decimated recording).
    pub acceptance: Option<RunAcceptance>,
    /// Causal-inverse variants: the tracking error against the reference delayed by the
    /// inverse's lag, `z^-p r - y` (null for the other variants).
    pub tracking_delay_compensated: Option<DelayCompensated>,
}

/// How well a variant reproduced the scenario's records, per table and record axis.
#[derive(Debug, Clone, Serialize)]
pub struct RunAcceptance {
    /// Per table and axis: PSA errors, time-history errors, pass/fail.
    pub tables: Vec<AxisMetrics>,
    /// Sync error `q_2 - q_1` over the record axes (worst axis).
    pub sync: SyncMetrics,
    /// Every table and axis passed.
    pub accepted: bool,
}

/// The acceptance of `run` against the scenario's record references (None: no record, a trip,
/// or a decimated recording, whose spectra would not be those of the run).
fn acceptance_of(scn: &ResolvedScenario, run: &VariantRun, criteria: &Acceptance) -> Option<RunAcceptance> {
    if scn.records.is_empty() || run.trip.is_some() || scn.record_every != 1 {
        return None;
    }
    let dofs: Vec<usize> = scn.records.iter().map(|(j, _)| *j).collect();
    let target = |k: usize, j: usize| scn.reference.pos_column(j).map_or(0.0, |c| c[k]);
    let (m, _) = assess_against(
        &run.recording,
        scn.reference.len(),
        &target,
        &dofs,
        1.0,
        scn.skip,
        criteria,
        0,
    )
    .ok()?;
    Some(RunAcceptance {
        accepted: m.tables.iter().all(|t| t.passed),
        tables: m.tables,
        sync: m.sync,
    })
}

/// What a DOB variant's observer ran at.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ObserverJson {
    /// Q-filter frequency, Hz; null when the observer was left out.
    pub f_q_hz: Option<f64>,
    /// `scenario`, `commissioned` (the parameter file's checked f_q), `default` (48 Hz) or
    /// `left_out` (commissioning found no f_q with a stable observer loop).
    pub source: &'static str,
}

impl From<ObserverChoice> for ObserverJson {
    fn from(c: ObserverChoice) -> Self {
        Self {
            f_q_hz: c.f_q_hz(),
            source: c.source_name(),
        }
    }
}

/// A trip with its channel name.
#[derive(Debug, Clone, Serialize)]
pub struct TripJson {
    #[serde(flatten)]
    pub report: TripReport,
    /// Channel name, e.g. `lvdt.X2`.
    pub channel_name: String,
}

impl From<TripReport> for TripJson {
    fn from(report: TripReport) -> Self {
        Self {
            channel_name: report.trip.channel_name(),
            report,
        }
    }
}

/// Build the JSON report of a set of runs (`not_run`: names of the variants that did not run).
pub fn report_of(scn: &ResolvedScenario, runs: &[VariantRun], not_run: &[String], wall: f64) -> RunReport {
    let criteria = Acceptance::default();
    let simulated = scn.reference.len() as f64 * scn.period_s;
    let busy: f64 = runs.iter().map(|r| r.wall_time_s).sum();
    let simulated_all: f64 = runs
        .iter()
        .map(|r| {
            r.trip
                .as_ref()
                .map_or(simulated, |t| t.rest_time_s.unwrap_or(simulated).min(simulated))
        })
        .sum();
    RunReport {
        scenario: scn.spec.name.clone(),
        acceptance_criteria: (!scn.records.is_empty()).then(|| criteria.clone()),
        simulated_time_s: simulated,
        wall_time_s: wall,
        cores_busy: if wall > 0.0 { busy / wall } else { 0.0 },
        real_time_per_core: if busy > 0.0 { simulated_all / busy } else { 0.0 },
        variants: runs
            .iter()
            .map(|r| VariantReport {
                name: r.name.clone(),
                metrics: r.metrics.clone(),
                wall_time_s: r.wall_time_s,
                trip: r.trip.map(TripJson::from),
                observer: scn
                    .variant(&r.name)
                    .and_then(|v| v.observer)
                    .map(ObserverJson::from),
                sync_predicted_max: r.sync_predicted_max,
                acceptance: acceptance_of(scn, r, &criteria),
                tracking_delay_compensated: r.delay_compensated.clone(),
            })
            .collect(),
        not_run: not_run
            .iter()
            .map(|name| NotRunJson {
                name: name.clone(),
                reason: "stopped_by_operator",
            })
            .collect(),
    }
}
