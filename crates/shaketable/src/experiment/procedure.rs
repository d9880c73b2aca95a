//! Running a scenario's variants: every controller variant of a [`ResolvedScenario`] played on
//! a [`TestRig`] with the scenario's reference, in the scenario's order (what `shaketable run`
//! does, on the simulated plant or a rig over the link).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use serde::Serialize;

use crate::control::closed_loop::ClosedLoopSetup;
use crate::types::{DofVec, N_DOF};

use super::metrics::{DofErrorAccumulator, DofValues, TableTracking};
use super::recording::Recording;
use super::rig::{RigTest, TestRig, map_tests};
use super::runner::{RunError, RunMetrics};
use super::scenario::ResolvedScenario;
use super::supervised::TripReport;
use super::variant::VariantError;

/// One variant's run: its recording and metrics.
#[derive(Debug, Clone)]
pub struct VariantRun {
    pub name: String,
    pub recording: Recording,
    pub metrics: RunMetrics,
    /// Wall-clock time of the variant, set-up included, s.
    pub wall_time_s: f64,
    /// The interlock trip, if any.
    pub trip: Option<TripReport>,
    /// Largest predicted sync error per DOF (None without the interlocks).
    pub sync_predicted_max: Option<DofValues>,
    /// A causal-inverse variant's tracking error against the reference delayed by the
    /// inverse's lag (None for the other variants).
    pub delay_compensated: Option<DelayCompensated>,
}

/// The variants of a scenario's run: those that ran (in the scenario's order) and those an
/// operator's stop on a rig kept from starting.
#[derive(Debug, Clone)]
pub struct ScenarioRuns {
    pub runs: Vec<VariantRun>,
    /// Names of the variants not run, in the scenario's order.
    pub not_run: Vec<String>,
}

/// The tracking error `z^-p r - y` of a variant with the causal inverse (eq 25 leaves a lag of
/// p samples that no feedback removes and that response spectra do not see): per table, DOFs
/// with an inverse, samples from `max(skip, p)` to the trip or the end.
#[derive(Debug, Clone, Serialize)]
pub struct DelayCompensated {
    /// The lag p per table and DOF, samples (null where the DOF has no inverse).
    pub lag_samples: Vec<[Option<usize>; N_DOF]>,
    /// RMS and maximum per table (m, rad; DOFs without an inverse 0).
    pub tracking: Vec<TableTracking>,
}

/// Errors of [`run_variants`], naming the variant.
#[derive(Debug, thiserror::Error)]
pub enum ProcedureError {
    /// The variant's controller cannot be built.
    #[error(transparent)]
    Setup(#[from] VariantError),
    /// The variant's run failed.
    #[error("variant `{name}`")]
    Run {
        name: String,
        #[source]
        source: RunError,
    },
    /// The simulation of the variant panicked.
    #[error("variant `{name}`: the simulation panicked")]
    Panicked { name: String },
    /// The rig describes other tables than those the scenario's controllers were designed for.
    #[error(
        "the rig's tables differ from those the scenario was resolved for: resolve it with the rig's description"
    )]
    OtherTables,
}

/// [`DelayCompensated`] of a played variant over its first `samples` samples (None when no DOF
/// has a causal inverse, or the recording is decimated, or tables play their own drives).
pub fn delay_compensated(
    scn: &ResolvedScenario,
    setup: &ClosedLoopSetup,
    rec: &Recording,
    samples: usize,
) -> Option<DelayCompensated> {
    let lags = setup.tracking.causal_lags();
    if lags.iter().all(|t| t.iter().all(Option::is_none))
        || scn.record_every != 1
        || scn.table_offsets.is_some()
    {
        return None;
    }
    let tracking = lags
        .iter()
        .zip(&rec.tables)
        .enumerate()
        .map(|(i, (lag, table))| {
            let mut acc = DofErrorAccumulator::default();
            let first = lag.iter().flatten().fold(scn.skip, |m, p| m.max(*p));
            for k in first..samples.min(table.pose.len()) {
                let e = DofVec::from_fn(|j, _| match lag[j] {
                    Some(p) => scn.reference.pos_column(j).map_or(0.0, |c| c[k - p]) - table.pose[k][j],
                    None => 0.0,
                });
                acc.push(&e);
            }
            let stats = acc.stats();
            TableTracking {
                table: i + 1,
                rms: stats.rms,
                max: stats.max,
            }
        })
        .collect();
    Some(DelayCompensated {
        lag_samples: lags,
        tracking,
    })
}

/// The samples a run covers: to the trip (at `time_s`), else the whole reference.
pub fn samples_until(scn: &ResolvedScenario, trip: Option<&TripReport>) -> usize {
    trip.map_or(scn.reference.len(), |t| {
        ((t.trip.time_s / scn.period_s) as usize).min(scn.reference.len())
    })
}

/// Run every variant of `scn` on `rig`; the results are in the scenario's order. On identical
/// simulated rigs the variants run at once (on the current rayon pool), each on its own plant
/// built from the scenario's seed, so they do not depend on the thread count; on one rig one
/// after the other. A variant that fails (or panics) fails the whole, naming the first such
/// variant. After an operator's stop on a rig the variants completed and the one stopped
/// (ramped down, with its `operator_stop` trip) are kept and those not started are listed as
/// not run. `progress` gets the samples played. The rig must describe the tables the scenario
/// was resolved for ([`ResolvedScenario::tables`]).
pub fn run_variants(
    scn: &ResolvedScenario,
    rig: &dyn TestRig,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<ScenarioRuns, ProcedureError> {
    if rig.tables() != scn.tables.as_slice() {
        return Err(ProcedureError::OtherTables);
    }
    let variants: Vec<usize> = (0..scn.variants.len()).collect();
    let runs: Vec<Result<Option<VariantRun>, ProcedureError>> = map_tests(rig, &variants, |&v| {
        catch_unwind(AssertUnwindSafe(|| run_variant(scn, rig, v, progress))).unwrap_or_else(|_| {
            Err(ProcedureError::Panicked {
                name: scn.variants[v].name().to_string(),
            })
        })
    });
    let mut done = ScenarioRuns {
        runs: Vec::new(),
        not_run: Vec::new(),
    };
    for (run, variant) in runs.into_iter().zip(&scn.variants) {
        match run? {
            Some(r) => done.runs.push(r),
            None => done.not_run.push(variant.name().to_string()),
        }
    }
    Ok(done)
}

/// The test that plays `setup` on `scn`'s reference as the scenario reads it: its settle
/// samples, its decimation and each table's own drive (`table_offsets`). Every command that plays
/// a scenario's variant builds its test here, so that no field of the reference is read one way
/// by one command and another way by the next.
pub fn scenario_test<'a>(scn: &'a ResolvedScenario, setup: &'a ClosedLoopSetup) -> RigTest<'a> {
    RigTest {
        record_every: scn.record_every,
        table_offsets: scn.table_offsets.as_deref(),
        ..RigTest::new(setup, &scn.reference, scn.skip)
    }
}

fn run_variant(
    scn: &ResolvedScenario,
    rig: &dyn TestRig,
    v: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Option<VariantRun>, ProcedureError> {
    let variant = &scn.variants[v];
    let start = Instant::now();
    let setup = variant.setup()?;
    let played = rig.play(RigTest {
        progress: Some(progress),
        ..scenario_test(scn, setup)
    });
    // The operator stopped the run before this variant started: nothing moved, no result.
    if matches!(played, Err(RunError::Stopped)) {
        return Ok(None);
    }
    let run = played.map_err(|source| ProcedureError::Run {
        name: variant.name().to_string(),
        source,
    })?;
    let until = samples_until(scn, run.trip.as_ref());
    let delay_compensated = delay_compensated(scn, setup, &run.recording, until);
    Ok(Some(VariantRun {
        delay_compensated,
        name: variant.name().to_string(),
        recording: run.recording,
        metrics: run.metrics,
        wall_time_s: start.elapsed().as_secs_f64(),
        trip: run.trip,
        sync_predicted_max: run.sync_predicted_max,
    }))
}
