//! Offline runs: the closed loop of [`ClosedLoop`] against the simulated plant, recorded.

use crate::Plant;
use crate::io::TimingFlags;
use crate::plant::{MultiTablePlant, PlantError};
use crate::types::DofVec;

use super::metrics::{DofErrorStats, ForceMaxima, TableTracking};
use super::recording::Recording;
use super::supervised::{Supervised, SupervisedError, SupervisedSetup, TickStatus};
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
/// No interlock: this is [`Supervised::unsupervised`], the supervised run's own loop and
/// recorder with nothing that stops it.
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
    let mut sup = Supervised::unsupervised(controller, setup, dt).map_err(RunError::Setup)?;
    let plant_error = |e: SupervisedError<PlantError>| match e {
        SupervisedError::Plant { source, .. } => RunError::Plant(source),
        other => RunError::Loop(other.to_string()),
    };
    sup.start(plant).map_err(plant_error)?;
    while let TickStatus::Continue = sup.tick(plant, TimingFlags::default()).map_err(plant_error)? {
        if sup.ticks() % 1000 == 0 {
            progress(sup.ticks());
        }
    }
    let (recording, metrics, _) = sup.finish();
    Ok((recording, metrics))
}

/// Tracking and synchronization metrics of a recording.
pub fn metrics_of(rec: &Recording, skip: usize, forces: ForceMaxima) -> RunMetrics {
    let tracking = rec
        .tables
        .iter()
        .enumerate()
        .map(|(t, table)| {
            let stats = DofErrorStats::of(&table.tracking_error(&rec.reference), skip);
            TableTracking {
                table: t + 1,
                rms: stats.rms,
                max: stats.max,
            }
        })
        .collect();
    let sync = if rec.tables.len() >= 2 {
        // Pairs of neighbours; for two tables this is exactly q2 - q1.
        let mut worst = DofErrorStats::default();
        for a in 0..rec.tables.len() - 1 {
            let s = DofErrorStats::of(&rec.sync_error(a, a + 1), skip);
            worst = if a == 0 { s } else { max_stats(&worst, &s) };
        }
        worst
    } else {
        DofErrorStats::default()
    };
    RunMetrics {
        tracking,
        sync,
        forces,
    }
}

fn max_stats(a: &DofErrorStats, b: &DofErrorStats) -> DofErrorStats {
    let pick = |x: DofVec, y: DofVec| x.zip_map(&y, f64::max);
    DofErrorStats {
        rms: pick(a.rms.into(), b.rms.into()).into(),
        max: pick(a.max.into(), b.max.into()).into(),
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
