//! The report of an interlock trip in a supervised run: what tripped, when, and how the
//! synchronized ramp-down that followed kept the tables together.

use serde::Serialize;

use crate::control::interlock::Trip;
use crate::types::{DofVec, N_DOF};

use super::metrics::DofValues;

/// A trip as logged by the supervised run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TripReport {
    /// What, where, how much, when.
    #[serde(flatten)]
    pub trip: Trip,
    /// Index of the recorded sample whose measurement tripped.
    pub sample: usize,
    /// Time at which the ramp reached rest, s (None if the run ended first).
    pub rest_time_s: Option<f64>,
    /// Largest |q_2 - q_1| per DOF (neighbouring tables; recorded pose) from the trip to the end.
    pub ramp_sync_error_max: DofValues,
    /// |q_2 - q_1| per DOF at the tripping sample (largest over neighbouring tables; recorded
    /// pose): where the shutdown starts from. A sync-error trip starts beyond the limit.
    pub trip_sync_error: DofValues,
    /// Largest |q_2 - q_1| per DOF from the first sample after the trip at which that DOF is
    /// within the sync limit to the end: the sync error the shutdown lets through once it has
    /// the tables together (0 for a DOF never back within the limit; see
    /// `sync_recovery_time_s`).
    pub ramp_sync_error_max_within_limit: DofValues,
    /// Time from the trip until every DOF's sync error is within the limit, s (0 when it is
    /// at the trip; None if it never is before the end).
    pub sync_recovery_time_s: Option<f64>,
    /// The table the others followed in the ramp-down because it had lost authority (index
    /// from 0, like `trip.table`; None: every table followed the common trajectory).
    pub leader: Option<usize>,
}

impl TripReport {
    /// The report of `trip`, latched at recorded sample `sample` with the sync error
    /// `trip_sync_error` there; the ramp-down is still to come.
    pub fn at_trip(trip: Trip, sample: usize, trip_sync_error: &DofVec) -> Self {
        Self {
            trip,
            sample,
            rest_time_s: None,
            ramp_sync_error_max: DofValues::default(),
            trip_sync_error: DofValues::from(*trip_sync_error),
            ramp_sync_error_max_within_limit: DofValues::default(),
            sync_recovery_time_s: None,
            leader: None,
        }
    }
}

/// Largest |q_{i+1} - q_i| per DOF over neighbouring tables' poses `poses`.
pub fn sync_error_of(poses: &[DofVec]) -> DofVec {
    let mut now = DofVec::zeros();
    for pair in poses.windows(2) {
        for j in 0..N_DOF {
            now[j] = now[j].max((pair[1][j] - pair[0][j]).abs());
        }
    }
    now
}

/// Follows the sync error of the ramp-down, sample by sample, into a [`TripReport`].
#[derive(Debug, Clone, Copy, Default)]
pub struct RampSyncTracker {
    /// Per DOF: the sync error has been within the limit at some sample since the trip.
    recovered: [bool; N_DOF],
}

impl RampSyncTracker {
    /// Fold the sample at `t` (s), of sync error `now` against the limit `limit`, into
    /// `report`; `leader` is the table the others follow, if any. Allocation-free.
    pub fn update(
        &mut self,
        report: &mut TripReport,
        now: &DofVec,
        limit: &DofVec,
        t: f64,
        leader: Option<usize>,
    ) {
        let mut worst = DofVec::from(report.ramp_sync_error_max);
        let mut within = DofVec::from(report.ramp_sync_error_max_within_limit);
        for j in 0..N_DOF {
            worst[j] = worst[j].max(now[j]);
            self.recovered[j] |= now[j] <= limit[j];
            if self.recovered[j] {
                within[j] = within[j].max(now[j]);
            }
        }
        report.ramp_sync_error_max = worst.into();
        report.ramp_sync_error_max_within_limit = within.into();
        if report.sync_recovery_time_s.is_none() && self.recovered.iter().all(|r| *r) {
            report.sync_recovery_time_s = Some((t - report.trip.time_s).max(0.0));
        }
        report.leader = leader;
    }
}
