//! Offline runs: the closed loop of [`ClosedLoop`] against the simulated plant, recorded.

use crate::Plant;
use crate::plant::{MultiTablePlant, PlantError};
use crate::types::DofVec;

use super::metrics::{DofErrorAccumulator, DofErrorStats, ForceMaxima, TableTracking};
use super::recording::Recording;
use super::supervised::{SupervisedError, SupervisedSetup, run_unsupervised};
use crate::control::closed_loop::ClosedLoop;

/// Errors of an offline run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("plant: {0}")]
    Plant(#[from] PlantError),
    #[error("the controller has {controller} tables but the plant has {plant}")]
    TableMismatch { controller: usize, plant: usize },
    #[error("run set-up: {0}")]
    Setup(#[from] crate::control::interlock::InterlockError),
    #[error("{0}")]
    Loop(String),
    /// The interlock stopped the test (it then ramped down): the run has no result.
    #[error("the interlock tripped: {}", .0.trip)]
    Tripped(Box<super::supervised::TripReport>),
    /// The operator asked to stop before the test started: nothing moved.
    #[error("stopped by the operator")]
    Stopped,
}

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

/// Run `controller` on `plant` for `samples` controller periods (the reference length when
/// `None`), calling `progress(k)` every 1000 samples. Metrics leave out the first `skip` samples.
/// No interlock: this is [`run_unsupervised`], the supervised run's own loop and recorder with
/// nothing that stops it.
pub fn run(
    plant: &mut MultiTablePlant,
    controller: &mut ClosedLoop,
    samples: Option<usize>,
    skip: usize,
    progress: &mut dyn FnMut(usize),
) -> Result<(Recording, RunMetrics), RunError> {
    let n_tables = plant.num_tables();
    if controller.num_tables() != n_tables {
        return Err(RunError::TableMismatch {
            controller: controller.num_tables(),
            plant: n_tables,
        });
    }
    let dt = plant.period();
    let setup = SupervisedSetup {
        samples,
        skip,
        ..SupervisedSetup::paper_defaults(dt, plant.dof_matrices().clone())
    };
    run_unsupervised(plant, controller, setup, progress).map_err(|e| match e {
        SupervisedError::Plant { source, .. } => RunError::Plant(source),
        SupervisedError::Interlock(e) => RunError::Setup(e),
        other => RunError::Loop(other.to_string()),
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::base::BaseLoopParams;
    use crate::control::closed_loop::{ClosedLoopSetup, TrackingSetup};
    use crate::control::dof_state::DofState;
    use crate::plant::PlantParams;

    fn step_reference(n: usize, dt: f64, amplitude: f64) -> Vec<DofState> {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                let mut pos = DofVec::zeros();
                // 50 ms cosine ramp to the step, from t = 0.1 s.
                let s = ((t - 0.1) / 0.05).clamp(0.0, 1.0);
                pos[2] = amplitude * 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
                DofState::at_rest(pos)
            })
            .collect()
    }

    #[test]
    fn the_base_loop_holds_a_2_mm_z_step_on_both_tables() {
        let params = PlantParams::default();
        let dt = params.period;
        let mut plant = MultiTablePlant::try_new(params).unwrap();
        let setup = ClosedLoopSetup {
            base: vec![BaseLoopParams::paper_defaults(dt); 2],
            sync: None,
            tracking: TrackingSetup::default(),
            ts: dt,
        };
        let n = 1500;
        let mut ctl = ClosedLoop::try_new(&setup, step_reference(n, dt, 2e-3)).unwrap();
        let (rec, metrics) = run(&mut plant, &mut ctl, None, 0, &mut |_| {}).unwrap();
        for t in 0..2 {
            let z_end = rec.tables[t].pose[n - 1][2];
            eprintln!("table {t}: z end {z_end}, metrics {:?}", metrics.tracking[t]);
            // Settled within 5 % of the 2 mm step after 1.35 s (the loop's crossover is ~15 Hz).
            assert!((z_end - 2e-3).abs() < 0.1e-3, "table {t}: z = {z_end}");
        }
        eprintln!("forces {:?}", metrics.forces);
    }
}
