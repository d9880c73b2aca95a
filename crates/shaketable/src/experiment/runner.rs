//! Offline runs: the closed loop of [`ClosedLoop`] against the simulated plant, recorded, and
//! the errors of a run on any rig ([`RunError`]).

use crate::Plant;
use crate::io::Unpaced;
use crate::plant::{MultiTablePlant, PlantError};

use super::play::{PlayError, Progress, Start, play};
use super::recording::Recording;
pub use super::scoring::{RunMetrics, RunScorer, metrics_of};
use super::supervised::{Supervised, SupervisedError, SupervisedSetup};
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

/// Run `controller` on `plant` for `samples` controller periods (the reference length when
/// `None`), calling `progress(k)` every 1000 samples. Metrics leave out the first `skip` samples.
/// No interlock: the [`play`] loop with [`Supervised::unsupervised`], nothing that stops it.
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
    let mut sup = Supervised::unsupervised(controller, setup, dt)?;
    play(
        &mut sup,
        plant,
        &mut Unpaced,
        Start::AtRest,
        &mut Progress(progress),
    )
    .map_err(|e| match e {
        PlayError::Run(SupervisedError::Plant { source, .. }) => RunError::Plant(source),
        PlayError::Run(SupervisedError::Interlock(e)) => RunError::Setup(e),
        other => RunError::Loop(other.to_string()),
    })?;
    let (recording, metrics, _) = sup.finish();
    Ok((recording, metrics))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::base::BaseLoopParams;
    use crate::control::closed_loop::{ClosedLoopSetup, TrackingSetup};
    use crate::control::dof_state::DofState;
    use crate::plant::PlantParams;
    use crate::types::DofVec;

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
            period_s: dt,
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
