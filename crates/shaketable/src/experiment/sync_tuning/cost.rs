//! The tuning cost of a gain set: the sync error, its penalties, and when a run is rejected
//! (module doc of [`super`], "Cost and stability").

use crate::types::N_ACT;

use super::super::metrics::{DofErrorStats, DofValues};
use super::super::recording::Recording;
use super::super::runner::RunMetrics;
use super::{SyncEvaluation, SyncExperiment};

/// Cost of a rejected (diverging) gain set.
pub const REJECTED_COST: f64 = 1e6;
/// A run whose sync RMS exceeds this multiple of the no-sync one has diverged.
pub const DIVERGENCE_FACTOR: f64 = 3.0;
/// Fraction of saturated valve samples tolerated before the penalty starts.
pub const SATURATION_ALLOWANCE: f64 = 0.01;
/// High-frequency RMS of the sync correction tolerated before the penalty starts, m.
pub const CHATTER_LIMIT: f64 = 2e-6;
/// Relative worsening of the tracking RMS tolerated before the penalty starts.
pub const TRACKING_ALLOWANCE: f64 = 0.05;
/// Weight of the probe's worsening in the penalty.
pub const PROBE_WEIGHT: f64 = 10.0;

impl SyncExperiment {
    /// Measure a run (the probe and the cost are filled in by `evaluate`).
    pub(super) fn score(
        &self,
        rec: &Recording,
        metrics: &RunMetrics,
        baseline: Option<&SyncEvaluation>,
    ) -> SyncEvaluation {
        let dofs = self.scored_dofs();
        let quad = |v: &DofValues| self.quadratic_mean(v);
        let sync_rms = quad(&metrics.sync.rms);
        let sync_max = dofs.iter().map(|&j| metrics.sync.max.get(j)).fold(0.0, f64::max);
        let tracking_rms =
            metrics.tracking.iter().map(|t| quad(&t.rms)).sum::<f64>() / metrics.tracking.len().max(1) as f64;
        let mut saturated = 0usize;
        let mut total = 0usize;
        let mut hf_sq = 0.0;
        let mut hf_n = 0usize;
        let mut finite = true;
        for table in &rec.tables {
            for (k, cmd) in table.valve_command.iter().enumerate().skip(self.skip) {
                saturated += cmd.iter().filter(|u| u.abs() >= 0.999).count();
                total += N_ACT;
                finite &= table.pose[k].iter().all(|q| q.is_finite());
                if k >= 2 {
                    let u = &table.sync_correction;
                    for &j in &dofs {
                        let d = (u[k][j] - 2.0 * u[k - 1][j] + u[k - 2][j]) / 4.0;
                        hf_sq += d * d;
                        hf_n += 1;
                    }
                }
            }
        }
        let saturation_fraction = saturated as f64 / total.max(1) as f64;
        let correction_hf_rms = (hf_sq / hf_n.max(1) as f64).sqrt();
        let diverged = !finite
            || !sync_rms.is_finite()
            || baseline.is_some_and(|b| sync_rms > DIVERGENCE_FACTOR * b.sync_rms);
        // The probe and the cost are filled in by `evaluate`.
        SyncEvaluation {
            sync: metrics.sync,
            sync_rms,
            sync_max,
            tracking_rms,
            saturation_fraction,
            correction_hf_rms,
            diverged,
            probe_sync_rms: f64::NAN,
            cost: REJECTED_COST,
        }
    }
}

/// The tuning cost of an evaluation (module doc): `sync_rms (1 + penalty)`, the penalty summing
/// saturation, chattering and, against `baseline`, tracking and the broadband probe;
/// [`REJECTED_COST`] when it diverged.
pub(super) fn cost(eval: &SyncEvaluation, baseline: Option<&SyncEvaluation>) -> f64 {
    if eval.diverged {
        return REJECTED_COST;
    }
    let mut penalty = 100.0 * (eval.saturation_fraction - SATURATION_ALLOWANCE).max(0.0)
        + (eval.correction_hf_rms / CHATTER_LIMIT - 1.0).max(0.0);
    if let Some(b) = baseline {
        penalty +=
            10.0 * (eval.tracking_rms / b.tracking_rms.max(1e-12) - (1.0 + TRACKING_ALLOWANCE)).max(0.0);
        penalty += PROBE_WEIGHT * (eval.probe_sync_rms / b.probe_sync_rms.max(1e-12) - 1.0).max(0.0);
    }
    eval.sync_rms * (1.0 + penalty)
}

impl SyncEvaluation {
    pub(super) fn rejected() -> Self {
        Self {
            sync: DofErrorStats::default(),
            sync_rms: f64::INFINITY,
            sync_max: f64::INFINITY,
            tracking_rms: f64::INFINITY,
            saturation_fraction: 1.0,
            correction_hf_rms: f64::INFINITY,
            diverged: true,
            probe_sync_rms: f64::INFINITY,
            cost: REJECTED_COST,
        }
    }
}
