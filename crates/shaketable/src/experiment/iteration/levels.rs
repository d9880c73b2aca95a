//! The iteration over levels: FRF, the sync floor at rest, then update and play until accepted.

use serde::Serialize;

use crate::analysis::metrics::rms;
use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::dof_state::DofState;
use crate::experiment::drive_check::DriveLimits;
use crate::experiment::recording::Recording;
use crate::experiment::rig::TestRig;
use crate::types::{DofVec, N_DOF};

use super::acceptance::{
    Acceptance, AxisSpectra, IterationMetrics, SyncMetrics, assess, sync_axes_of, sync_error, worst_sync,
};
use super::drive::{TableDrives, play_drives};
use super::frf::{AxisFrf, measure_frf};
use super::multisine::MultisineParams;
use super::update::{UpdateParams, drive_update};
use super::{IterationError, invalid};

/// Everything the iteration is set up with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterateParams {
    /// Levels, fractions of the full-level target, in increasing order (e.g. 0.5, 1.0).
    pub levels: Vec<f64>,
    /// Drive updates at most per level.
    pub iterations: usize,
    /// The update.
    pub update: UpdateParams,
    /// The FRF measurement.
    pub frf: MultisineParams,
    /// The acceptance.
    pub acceptance: Acceptance,
    /// Samples left out of the metrics at the start.
    pub skip: usize,
}

/// One played drive: its metrics, spectra, drive and recording.
#[derive(Debug, Clone)]
pub struct PlayedDrive {
    /// Metrics.
    pub metrics: IterationMetrics,
    /// TRS vs RRS per table and axis.
    pub spectra: Vec<AxisSpectra>,
    /// The drive played.
    pub drives: TableDrives,
    /// What the tables did.
    pub recording: Recording,
}

/// What the iteration gives back.
#[derive(Debug, Clone)]
pub struct IterationOutcome {
    /// The measured FRF per axis.
    pub frf: Vec<AxisFrf>,
    /// Metrics of every played drive, in order.
    pub iterations: Vec<IterationMetrics>,
    /// Iteration 0.
    pub first: PlayedDrive,
    /// The last played drive (at the last level reached).
    pub last: PlayedDrive,
    /// The last played drive passed at the last level.
    pub accepted: bool,
    /// Why the iteration ended before the last level's budget or acceptance (a drive that
    /// would exceed the table's limits is not played: the iteration ends with the last one
    /// that fitted).
    pub stopped: Option<String>,
    /// The sync error with the tables held at rest by the same controller for the test's
    /// duration (two or more tables): the part of the sync error that no drive removes
    /// (sensor noise through the controllers, installation offsets). See [`SyncFloor`].
    pub sync_floor: Option<SyncFloor>,
}

/// The sync error at rest, against iteration 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncFloor {
    /// Sync RMS and maximum at rest, worst iterated axis, m (rad).
    pub at_rest: SyncMetrics,
    /// RMS about the mean at rest, worst iterated axis, m (rad): the part that does not repeat
    /// from test to test (sensor noise through the controllers). A drive can take out the mean
    /// (an offset repeats), not this.
    pub random_rms_m: f64,
    /// `random_rms_m / (iteration 0's sync RMS / its level)`: the smallest sync ratio a drive
    /// can reach at level 1 (the floor does not scale with the level; a smaller
    /// `sync_reduction` target cannot be met at full level).
    pub ratio_at_full_level: f64,
}

/// RMS about the mean of the sync error `q_2 - q_1`, worst of `dofs`, samples `skip..n`.
fn sync_random_rms(rec: &Recording, dofs: &[usize], skip: usize, n: usize) -> f64 {
    dofs.iter()
        .map(|&j| {
            let e = sync_error(rec, j, skip, n);
            let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
            let centred: Vec<f64> = e.iter().map(|v| v - mean).collect();
            rms(&centred)
        })
        .fold(0.0, f64::max)
}

/// Iterate the drive of `dofs` on `rig` with `setup` until the tables reproduce `target`
/// (module doc); `on_iteration` sees every played drive's metrics as they come.
#[allow(clippy::too_many_arguments)]
pub fn iterate(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    target: &[DofState],
    dofs: &[usize],
    limits: &DriveLimits,
    sync_limit: &DofVec,
    p: &IterateParams,
    on_iteration: &mut dyn FnMut(&IterationMetrics),
) -> Result<IterationOutcome, IterationError> {
    if p.levels.is_empty()
        || p.levels.iter().any(|l| !(l.is_finite() && *l > 0.0 && *l <= 1.0))
        || p.levels.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(invalid(format!(
            "levels {:?}: increasing fractions of the full level in (0, 1]",
            p.levels
        )));
    }
    if dofs.is_empty() || dofs.iter().any(|&j| j >= N_DOF) {
        return Err(invalid("no axis with a reference to iterate"));
    }
    p.update.validate()?;
    let frf = measure_frf(rig, setup, target, dofs, limits, sync_limit, &p.frf)?;
    let dt = rig.period();
    let n_tables = rig.num_tables();
    let pos: Vec<DofVec> = target.iter().map(|s| s.pos).collect();
    let at_rest = if n_tables >= 2 {
        let rest = TableDrives::common(&pos, n_tables, 0.0, dt);
        let run = play_drives(rig, setup, &rest, p.skip, "the tables at rest (sync floor)")?;
        let n = run.recording.len().min(target.len());
        Some((
            worst_sync(&sync_axes_of(&run.recording, dofs, p.skip, n)),
            sync_random_rms(&run.recording, dofs, p.skip, n),
        ))
    } else {
        None
    };
    let mut played: Vec<IterationMetrics> = Vec::new();
    let mut first: Option<PlayedDrive> = None;
    let mut last: Option<PlayedDrive> = None;
    let mut stopped = None;
    let mut play = |drives: TableDrives,
                    level: f64,
                    played: &mut Vec<IterationMetrics>|
     -> Result<PlayedDrive, IterationError> {
        let k = played.len();
        let what = format!("iteration {k} at level {level}");
        drives.check(dofs, limits, &what)?;
        let run = play_drives(rig, setup, &drives, p.skip, &what)?;
        let (mut metrics, spectra) = assess(&run.recording, target, dofs, level, p.skip, &p.acceptance, k)?;
        if let Some(zero) = played.first() {
            let per_level = |m: &IterationMetrics| m.sync.rms_m / m.level;
            metrics.sync_ratio = per_level(&metrics) / per_level(zero);
        }
        if let Some(limit) = p.acceptance.sync_reduction
            && rig.num_tables() > 1
        {
            metrics.sync_passed = metrics.sync_ratio <= limit;
            metrics.accepted &= metrics.sync_passed;
        }
        on_iteration(&metrics);
        played.push(metrics.clone());
        Ok(PlayedDrive {
            metrics,
            spectra,
            drives,
            recording: run.recording,
        })
    };
    let mut previous_level = p.levels[0];
    'levels: for (li, &level) in p.levels.iter().enumerate() {
        let drives = match &last {
            None => TableDrives::common(&pos, n_tables, level, dt),
            Some(l) => l.drives.scaled(level / previous_level),
        };
        let fits = |d: &TableDrives, what: &str| d.check(dofs, limits, what);
        if last.is_some()
            && let Err(e) = fits(&drives, &format!("the drive scaled to level {level}"))
        {
            stopped = Some(e.to_string());
            break 'levels;
        }
        previous_level = level;
        let mut now = play(drives, level, &mut played)?;
        if first.is_none() {
            first = Some(now.clone());
        }
        for _ in 0..p.iterations {
            if now.metrics.accepted {
                break;
            }
            let mut next = now.drives.clone();
            for &j in dofs {
                let axis = frf
                    .iter()
                    .find(|a| a.dof == j)
                    .ok_or_else(|| invalid("internal: an axis without FRF"))?;
                let errors: Vec<Vec<f64>> = (0..n_tables)
                    .map(|t| {
                        let rec = &now.recording.tables[t].pose;
                        (0..next.len())
                            .map(|k| pos[k][j] * level - rec.get(k).map_or(0.0, |q| q[j]))
                            .collect()
                    })
                    .collect();
                let corrections = drive_update(axis, &errors, dt, &p.update)?;
                for (t, c) in corrections.iter().enumerate() {
                    for (d, v) in next.tables[t].iter_mut().zip(c) {
                        d[j] += v;
                    }
                }
            }
            if let Err(e) = fits(&next, &format!("the update at level {level}")) {
                stopped = Some(e.to_string());
                last = Some(now);
                break 'levels;
            }
            now = play(next, level, &mut played)?;
        }
        let done = li + 1 == p.levels.len();
        last = Some(now);
        if done {
            break;
        }
    }
    let (Some(first), Some(last)) = (first, last) else {
        return Err(invalid("internal: no drive played"));
    };
    let sync_floor = at_rest.map(|(at_rest, random_rms_m)| SyncFloor {
        ratio_at_full_level: random_rms_m / (first.metrics.sync.rms_m / first.metrics.level),
        at_rest,
        random_rms_m,
    });
    Ok(IterationOutcome {
        sync_floor,
        frf,
        accepted: last.metrics.accepted && stopped.is_none(),
        stopped,
        iterations: played,
        first,
        last,
    })
}
