//! The drives of the tables, their split into a common reference and offsets, and playing them.

use std::sync::Arc;

use crate::control::closed_loop::ClosedLoopSetup;
use crate::control::dof_state::DofState;
use crate::control::reference_samples::ReferenceSamples;
use crate::experiment::drive_check::{self, DriveLimits};
use crate::experiment::rig::{RigRun, RigTest, TestRig};
use crate::signals::trajectory::Trajectory;
use crate::types::DofVec;

use super::IterationError;

/// Per-table drive offsets from the common reference ([`crate::control::closed_loop::ClosedLoop::set_table_offsets`]).
pub type TableOffsets = Vec<Arc<[DofVec]>>;

/// One drive position per controller period per table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableDrives {
    /// Controller period, s.
    pub dt: f64,
    /// `tables[i][k]`: table i's drive at sample k.
    pub tables: Vec<Vec<DofVec>>,
}

impl TableDrives {
    /// Every one of `n_tables` tables plays `pos` scaled by `level`.
    pub fn common(pos: &[DofVec], n_tables: usize, level: f64, dt: f64) -> Self {
        let scaled: Vec<DofVec> = pos.iter().map(|p| p * level).collect();
        Self {
            dt,
            tables: vec![scaled; n_tables],
        }
    }

    /// Samples per table.
    pub fn len(&self) -> usize {
        self.tables.first().map_or(0, Vec::len)
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every drive scaled by `s`.
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            dt: self.dt,
            tables: self
                .tables
                .iter()
                .map(|t| t.iter().map(|p| p * s).collect())
                .collect(),
        }
    }

    /// Table `t`'s drive on `dof`.
    pub fn axis(&self, t: usize, dof: usize) -> Vec<f64> {
        self.tables[t].iter().map(|p| p[dof]).collect()
    }

    /// Table `t`'s drive on `dof` with velocity and acceleration by central differences.
    pub fn trajectory(&self, t: usize, dof: usize) -> Trajectory {
        Trajectory::from_position(self.axis(t, dof), self.dt)
    }

    /// The common reference (the tables' mean, with central-difference velocity and
    /// acceleration) and, with more than one table, each table's offset from it.
    pub fn split(&self) -> (ReferenceSamples, Option<TableOffsets>) {
        let n = self.len();
        let m = self.tables.len().max(1) as f64;
        let mean: Vec<DofVec> = (0..n)
            .map(|k| self.tables.iter().fold(DofVec::zeros(), |a, t| a + t[k]) / m)
            .collect();
        let dt = self.dt;
        let states: Vec<DofState> = (0..n)
            .map(|k| {
                let prev = mean[k.saturating_sub(1)];
                let next = mean[(k + 1).min(n - 1)];
                let vel = (next - prev) / (((k + 1).min(n - 1) - k.saturating_sub(1)).max(1) as f64 * dt);
                let acc = if k > 0 && k + 1 < n {
                    (next - mean[k] * 2.0 + prev) / (dt * dt)
                } else {
                    DofVec::zeros()
                };
                DofState::new(mean[k], vel, acc)
            })
            .collect();
        let offsets = (self.tables.len() > 1).then(|| {
            self.tables
                .iter()
                .map(|t| t.iter().zip(&mean).map(|(d, c)| d - c).collect::<Vec<_>>().into())
                .collect()
        });
        (ReferenceSamples::from(states), offsets)
    }

    /// Check every table's drive on the translation axes among `dofs` against `limits`.
    pub fn check(&self, dofs: &[usize], limits: &DriveLimits, what: &str) -> Result<(), IterationError> {
        for t in 0..self.tables.len() {
            let trajectories: Vec<(usize, Trajectory)> = dofs
                .iter()
                .filter(|&&j| j < 3)
                .map(|&j| (j, self.trajectory(t, j)))
                .collect();
            let axes: Vec<(usize, &Trajectory)> = trajectories.iter().map(|(j, tr)| (*j, tr)).collect();
            drive_check::check(&axes, limits).map_err(|source| IterationError::Limits {
                what: what.to_string(),
                table: t + 1,
                source,
            })?;
        }
        Ok(())
    }
}

/// Play `drives` with `setup` on `rig`, `skip` samples out of its metrics; a trip is an error.
pub fn play_drives(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    drives: &TableDrives,
    skip: usize,
    what: &str,
) -> Result<RigRun, IterationError> {
    let (reference, offsets) = drives.split();
    let run = rig
        .play(RigTest {
            table_offsets: offsets.as_deref(),
            ..RigTest::new(setup, &reference, skip)
        })
        .map_err(|source| IterationError::Run {
            what: what.to_string(),
            source,
        })?;
    if let Some(trip) = &run.trip {
        return Err(IterationError::Tripped {
            what: what.to_string(),
            trip: trip.trip.to_string(),
        });
    }
    Ok(run)
}
