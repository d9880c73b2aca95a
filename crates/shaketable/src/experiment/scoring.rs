//! The score of a run: its tracking and synchronization metrics ([`RunMetrics`]), folded in
//! sample by sample while the run runs ([`RunScorer`]) or from a recording ([`metrics_of`]).

use crate::types::DofVec;

use super::metrics::{DofErrorAccumulator, DofErrorStats, ForceMaxima, TableTracking};
use super::recording::Recording;

/// Metrics of one run (the JSON contract of `shaketable run`, per variant).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunMetrics {
    /// Tracking error per table (reference minus true pose).
    pub tracking: Vec<TableTracking>,
    /// Synchronization error `q2 - q1` between tables 1 and 2 (for N > 2: the largest over
    /// neighbouring pairs, per DOF).
    pub sync: DofErrorStats,
    /// Maximum actuator output and inner forces over all tables.
    pub forces: ForceMaxima,
}

/// Tracking and synchronization metrics of a recording: its samples from `skip` on, folded
/// through a [`RunScorer`] as a run folds them while it runs.
pub fn metrics_of(rec: &Recording, skip: usize, forces: ForceMaxima) -> RunMetrics {
    let mut scorer = RunScorer::new(rec.tables.len());
    let mut poses = vec![DofVec::zeros(); rec.tables.len()];
    for k in skip..rec.len() {
        for (p, table) in poses.iter_mut().zip(&rec.tables) {
            *p = table.pose[k];
        }
        scorer.push(&rec.reference[k], &poses);
    }
    scorer.metrics(forces)
}

/// The tracking and synchronization metrics of a run, folded in sample by sample (no recording
/// needed): tracking error `r - q_t` per table, sync error `q_{t+1} - q_t` per neighbouring pair
/// (for two tables exactly `q2 - q1`; for N > 2 the worst pair per DOF). Allocation-free after
/// [`RunScorer::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunScorer {
    tracking: Vec<DofErrorAccumulator>,
    sync_pairs: Vec<DofErrorAccumulator>,
}

impl RunScorer {
    /// A scorer for `tables` tables.
    pub fn new(tables: usize) -> Self {
        Self {
            tracking: vec![DofErrorAccumulator::default(); tables],
            sync_pairs: vec![DofErrorAccumulator::default(); tables.saturating_sub(1)],
        }
    }

    /// Fold in one sample: the reference and every table's pose.
    #[inline]
    pub fn push(&mut self, reference: &DofVec, poses: &[DofVec]) {
        for (acc, q) in self.tracking.iter_mut().zip(poses) {
            acc.push(&(reference - q));
        }
        for (a, acc) in self.sync_pairs.iter_mut().enumerate() {
            acc.push(&(poses[a + 1] - poses[a]));
        }
    }

    /// The metrics so far, with the force maxima `forces`.
    pub fn metrics(&self, forces: ForceMaxima) -> RunMetrics {
        let tracking = self
            .tracking
            .iter()
            .enumerate()
            .map(|(t, acc)| {
                let stats = acc.stats();
                TableTracking {
                    table: t + 1,
                    rms: stats.rms,
                    max: stats.max,
                }
            })
            .collect();
        let mut pairs = self.sync_pairs.iter().map(DofErrorAccumulator::stats);
        let sync = match pairs.next() {
            None => DofErrorStats::default(),
            Some(first) => pairs.fold(first, |worst, s| worst.worst(&s)),
        };
        RunMetrics {
            tracking,
            sync,
            forces,
        }
    }
}
