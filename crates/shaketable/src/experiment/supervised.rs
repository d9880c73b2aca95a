//! Supervised runs: the closed loop of [`ClosedLoop`] with the safety interlock in the loop, for
//! any plant (the simulated one offline, the network plant in real time). One implementation for
//! both: [`Supervised::tick`] is one controller period, and [`super::play::play`] the one loop
//! around it (offline, over the link in lockstep, in real time for `shaketable control`).
//!
//! ```text
//!  tick k (t = k T):
//!    tripped?  ── yes ─► ramp state p(t) (one for every table; a follower of a table that has
//!                         lost authority gets that table's measured state)
//!                         ─► ClosedLoop::override_state (sync on while every table has authority)
//!    ClosedLoop::tick(k, y[k], u[k])            (tracking chain, sync control, base loops)
//!    plant.step(u[k]) -> y[k+1]
//!    record sample k (pose: ground truth when the plant has it, else H_h * LVDT)
//!    SafetySupervisor::check(y[k+1], u[k], DOF estimates, link flags, timing flags, t)
//!      first trip ─► log cause and time, start the ramp from the tables' mean measured state
//!  stop: after the reference (no trip), or when the ramp has reached rest (trip)
//! ```
//!
//! Without a trip the samples are exactly those of the unsupervised run
//! ([`Supervised::unsupervised`]: same order of plant steps and controller ticks), so a supervised run that never trips reproduces an unsupervised
//! one bit for bit. After a trip every base loop gets the same shutdown trajectory, started from
//! the tables' mean measured position and velocity (zero reference sync error from the first
//! ramp tick), with the feed-forward inverse and the observer out of the loop and the sync law
//! on ([`crate::control::interlock::RampDown`], [`SafetySupervisor`]); a table whose
//! measurement is not finite is reported as having lost authority (its base loop sends zero
//! commands) and the others follow it. Tracking and force metrics cover the samples before
//! the trip (the scenario reference no longer applies after it); the sync error during the
//! ramp-down is reported in [`TripReport`] ([`super::trip_report`]). [`Supervised::tick`] does not allocate: the recording
//! is reserved for the reference plus the ramp.

use std::borrow::BorrowMut;

use serde::Serialize;

use crate::control::interlock::{
    InterlockError, InterlockInput, InterlockParams, SafetySupervisor, SupervisorMode, TimingFlags, Trip,
    TripCause,
};
use crate::io::{GroundTruth, SupervisedPlant, TableCommand, TableMeasurement, TrueState};
use crate::kinematics::DofMatrices;
use crate::types::{ActVec, DofVec};

use super::metrics::{DofValues, ForceMaxima};
use super::recording::Recording;
use super::scoring::{RunMetrics, RunScorer};
pub use super::trip_report::TripReport;
use super::trip_report::{RampSyncTracker, sync_error_of};
use crate::control::closed_loop::ClosedLoop;

/// Where the recorded (and scored) pose came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseSource {
    /// The plant's true state (simulation).
    Truth,
    /// H_h times the LVDTs (hardware: no truth exists); forces are then not known (0).
    Measured,
}

/// Errors of a supervised run.
#[derive(Debug, thiserror::Error)]
pub enum SupervisedError<E: std::error::Error + 'static> {
    /// The plant failed a step.
    #[error("plant at t = {time_s:.3} s: {source}")]
    Plant {
        time_s: f64,
        #[source]
        source: E,
    },
    /// Controller and plant disagree on the number of tables.
    #[error("the controller has {controller} tables but the plant has {plant}")]
    TableMismatch { controller: usize, plant: usize },
    /// Bad interlock parameters or inputs.
    #[error("interlock: {0}")]
    Interlock(#[from] InterlockError),
}

/// How to supervise a run.
#[derive(Debug, Clone)]
pub struct SupervisedSetup {
    /// Interlock limits.
    pub interlock: InterlockParams,
    /// Ramp-down duration T_r, s.
    pub ramp_s: f64,
    /// Controller periods to run without a trip (None: the reference length).
    pub samples: Option<usize>,
    /// Samples left out of the metrics at the start.
    pub skip: usize,
    /// DOF matrices of the table geometry (H_h for the measured pose, H_if for inner forces).
    pub dof: DofMatrices,
    /// Record every n-th sample (1: all). The metrics always cover every sample: they are
    /// folded in while the run runs, so a decimated recording only thins the CSV and the plots
    /// and bounds the memory of a long run.
    pub record_every: usize,
}

impl SupervisedSetup {
    /// The paper's limits (`InterlockParams::paper_defaults`) with a 2 s ramp-down.
    pub fn paper_defaults(period_s: f64, dof: DofMatrices) -> Self {
        Self {
            interlock: InterlockParams::paper_defaults(period_s),
            ramp_s: 2.0,
            samples: None,
            skip: 0,
            dof,
            record_every: 1,
        }
    }
}

/// A finished supervised run: the recording, its metrics (before any trip) and the trip.
pub type SupervisedOutcome = (Recording, RunMetrics, Option<TripReport>);

/// What a tick did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickStatus {
    /// Keep going.
    Continue,
    /// The run is over (reference played without a trip, or ramp at rest after one).
    Done,
}

/// The closed loop under the safety supervisor, stepwise. Build with [`Supervised::new`], call
/// [`Supervised::start`] once (the first measurement), then [`Supervised::tick`] every period
/// until it returns [`TickStatus::Done`] (the loop of [`super::play::play`] does that), then
/// [`Supervised::finish`].
///
/// This is the one tick of the project: an offline run without the interlock is the same tick
/// built with [`Supervised::unsupervised`] (nothing stops a diverging controller), so every run
/// records its channels with the same code. `C` is the controller, owned or borrowed.
pub struct Supervised<C: BorrowMut<ClosedLoop> = ClosedLoop> {
    controller: C,
    supervisor: Option<SafetySupervisor>,
    setup: SupervisedSetup,
    dt: f64,
    samples: usize,
    recording: Recording,
    commands: Vec<TableCommand>,
    measurements: Vec<TableMeasurement>,
    dof_states: Vec<crate::control::dof_state::DofState>,
    ramp: Vec<crate::control::dof_state::DofState>,
    forces: ForceMaxima,
    scorer: RunScorer,
    /// The last sample's reference and poses, folded into `scorer` when the next sample comes
    /// (a trip at sample k leaves sample k out of the metrics).
    pending: Option<DofVec>,
    pending_poses: Vec<DofVec>,
    poses: Vec<DofVec>,
    /// The sync error of the ramp-down after a trip.
    ramp_sync: RampSyncTracker,
    max_ticks: usize,
    trip: Option<TripReport>,
    pose_source: PoseSource,
    k: usize,
    /// Controller periods of the zero hold before the first sample.
    zero_hold_ticks: usize,
    /// The operator asked to stop: the next tick trips `OperatorStop` (unless tripped already).
    stop_requested: bool,
}

impl<C: BorrowMut<ClosedLoop>> Supervised<C> {
    /// Supervise `controller` at period `dt`. Allocates the recording (reference + ramp).
    pub fn new(controller: C, setup: SupervisedSetup, dt: f64) -> Result<Self, InterlockError> {
        let n_tables = controller.borrow().num_tables();
        let supervisor = SafetySupervisor::new(setup.interlock, setup.ramp_s, n_tables)?;
        Self::build(controller, Some(supervisor), setup, dt)
    }

    /// The same loop without the interlock (`setup.interlock` and `setup.ramp_s` unused): it
    /// runs `setup.samples` periods (the reference length when None) whatever happens.
    pub fn unsupervised(controller: C, setup: SupervisedSetup, dt: f64) -> Result<Self, InterlockError> {
        let setup = SupervisedSetup { ramp_s: 0.0, ..setup };
        Self::build(controller, None, setup, dt)
    }

    fn build(
        controller: C,
        supervisor: Option<SafetySupervisor>,
        setup: SupervisedSetup,
        dt: f64,
    ) -> Result<Self, InterlockError> {
        let n_tables = controller.borrow().num_tables();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(InterlockError::InvalidParam {
                field: "dt",
                reason: "must be finite and > 0",
            });
        }
        let samples = setup.samples.unwrap_or(controller.borrow().len());
        if setup.record_every == 0 {
            return Err(InterlockError::InvalidParam {
                field: "record_every",
                reason: "must be at least 1",
            });
        }
        let max_ticks = samples + (setup.ramp_s / dt).ceil() as usize + 2;
        let capacity = max_ticks.div_ceil(setup.record_every);
        Ok(Self {
            supervisor,
            dt,
            samples,
            recording: Recording::with_capacity(n_tables, capacity, dt * setup.record_every as f64),
            commands: vec![TableCommand::default(); n_tables],
            measurements: vec![TableMeasurement::default(); n_tables],
            dof_states: vec![Default::default(); n_tables],
            ramp: vec![Default::default(); n_tables],
            forces: ForceMaxima::default(),
            scorer: RunScorer::new(n_tables),
            pending: None,
            pending_poses: vec![DofVec::zeros(); n_tables],
            poses: vec![DofVec::zeros(); n_tables],
            ramp_sync: RampSyncTracker::default(),
            max_ticks,
            trip: None,
            pose_source: PoseSource::Truth,
            k: 0,
            zero_hold_ticks: 0,
            stop_requested: false,
            controller,
            setup,
        })
    }

    /// The first measurement: one plant step with zero commands (the plant at rest).
    pub fn start<P>(&mut self, plant: &mut P) -> Result<(), SupervisedError<P::Error>>
    where
        P: SupervisedPlant,
        P::Error: std::error::Error + 'static,
    {
        if plant.num_tables() != self.controller.borrow().num_tables() {
            return Err(SupervisedError::TableMismatch {
                controller: self.controller.borrow().num_tables(),
                plant: plant.num_tables(),
            });
        }
        plant
            .step(&self.commands, &mut self.measurements)
            .map_err(|source| SupervisedError::Plant { time_s: 0.0, source })?;
        // Decided after the first step: a plant behind the link has truth only once it answered.
        self.pose_source = if plant.ground_truth(0).is_some() {
            PoseSource::Truth
        } else {
            PoseSource::Measured
        };
        Ok(())
    }

    /// Instead of [`Supervised::start`] for a plant already running: `measurements` is its last
    /// measurement (what the controller before this one read after the plant's last step), so
    /// the plant is not stepped here. For a test that follows another on a rig with no reset.
    pub fn resume<P>(
        &mut self,
        plant: &P,
        measurements: &[TableMeasurement],
    ) -> Result<(), SupervisedError<P::Error>>
    where
        P: SupervisedPlant,
        P::Error: std::error::Error + 'static,
    {
        let tables = self.controller.borrow().num_tables();
        if plant.num_tables() != tables || measurements.len() != tables {
            return Err(SupervisedError::TableMismatch {
                controller: tables,
                plant: plant.num_tables().min(measurements.len()),
            });
        }
        self.measurements.copy_from_slice(measurements);
        self.pose_source = if plant.ground_truth(0).is_some() {
            PoseSource::Truth
        } else {
            PoseSource::Measured
        };
        Ok(())
    }

    /// The measurements of the plant's last step.
    pub fn measurements(&self) -> &[TableMeasurement] {
        &self.measurements
    }

    /// One controller period: reference (or ramp), controller, plant step, record, interlock.
    /// `timing` is the health of the real-time loop (default offline); the link flags are read
    /// from the plant after its step. Allocation-free.
    pub fn tick<P>(
        &mut self,
        plant: &mut P,
        timing: TimingFlags,
    ) -> Result<TickStatus, SupervisedError<P::Error>>
    where
        P: SupervisedPlant,
        P::Error: std::error::Error + 'static,
    {
        if self.k == 0 && self.controller.borrow().zero_pending() {
            // Before the first sample: the base loops take their feedback zero with the plant
            // held at rest (`ClosedLoop::hold`), one period at a time, not recorded.
            self.controller
                .borrow_mut()
                .hold(&self.measurements, &mut self.commands);
            plant
                .step(&self.commands, &mut self.measurements)
                .map_err(|source| SupervisedError::Plant { time_s: 0.0, source })?;
            self.zero_hold_ticks += 1;
            return Ok(TickStatus::Continue);
        }
        let k = self.k;
        let t = k as f64 * self.dt;
        let (mode, sync) = match &self.supervisor {
            Some(supervisor) => (
                supervisor.reference_states(t, &mut self.ramp)?,
                supervisor.sync_enabled(),
            ),
            None => (SupervisorMode::Running, true),
        };
        if mode != SupervisorMode::Running {
            self.controller.borrow_mut().override_state(&self.ramp, sync);
        }
        self.controller
            .borrow_mut()
            .tick(k, &self.measurements, &mut self.commands);
        plant
            .step(&self.commands, &mut self.measurements)
            .map_err(|source| SupervisedError::Plant { time_s: t, source })?;
        self.record(plant, k, t);
        let Some(supervisor) = &mut self.supervisor else {
            self.k += 1;
            return Ok(if self.k >= self.samples {
                TickStatus::Done
            } else {
                TickStatus::Continue
            });
        };
        let link = plant.link_flags();
        let controller = self.controller.borrow();
        for (i, d) in self.dof_states.iter_mut().enumerate() {
            *d = *controller.base(i).dof_state();
        }
        for (i, m) in self.measurements.iter().enumerate() {
            // The base loop sends zero commands after a non-finite measurement: that table is
            // no longer driven (the others follow it in the ramp-down).
            if !m.is_finite() {
                supervisor.mark_lost_authority(i);
            }
        }
        if self.trip.is_none() {
            let input = InterlockInput {
                time_s: t,
                measurements: &self.measurements,
                commands: &self.commands,
                dof: &self.dof_states,
                link,
                timing,
            };
            let mut tripped = supervisor.check(&input)?;
            if tripped.is_none() && self.stop_requested {
                let stop = Trip {
                    cause: TripCause::OperatorStop,
                    table: None,
                    channel: None,
                    value: 0.0,
                    limit: 0.0,
                    time_s: t,
                    sync_error_measured: None,
                    sync_error_rate: None,
                };
                tripped = Some(supervisor.trip_external(stop)?);
            }
            if let Some(trip) = tripped {
                self.trip = Some(TripReport::at_trip(trip, k, &sync_error_of(&self.poses)));
                // The metrics cover the samples before the trip.
                self.pending = None;
                self.track_ramp_sync(t);
            }
        } else {
            // Keep the interlock's memory current during the ramp (its latch holds the first trip).
            let input = InterlockInput {
                time_s: t,
                measurements: &self.measurements,
                commands: &self.commands,
                dof: &self.dof_states,
                link,
                timing,
            };
            supervisor.check(&input)?;
            self.track_ramp_sync(t);
        }
        self.k += 1;
        let done = match (&mut self.trip, mode) {
            (Some(report), SupervisorMode::AtRest) => {
                report.rest_time_s.get_or_insert(t);
                true
            }
            (Some(_), _) => self.k >= self.max_ticks,
            (None, _) => self.k >= self.samples,
        };
        Ok(if done {
            TickStatus::Done
        } else {
            TickStatus::Continue
        })
    }

    fn record<P: GroundTruth>(&mut self, plant: &P, k: usize, t: f64) {
        let controller = self.controller.borrow();
        let reference = controller.reference();
        let r = reference.pos(k.min(reference.len() - 1));
        let h = &self.setup.dof;
        let scored = self.trip.is_none() && k >= self.setup.skip;
        // Keep sample k when the recording is due and has room (its capacity covers the
        // reference and the ramp, so the second never fails).
        let rec = &mut self.recording;
        let keep = k.is_multiple_of(self.setup.record_every) && rec.time.len() < rec.time.capacity();
        if keep {
            rec.time.push(t);
            rec.reference.push(r);
        }
        for i in 0..self.poses.len() {
            let base = controller.base(i);
            let truth = plant.ground_truth(i).unwrap_or_else(|| TrueState {
                pose: h.h_h * self.measurements[i].lvdt,
                piston_force: ActVec::zeros(),
            });
            let inner = h.h_if * truth.piston_force;
            self.poses[i] = truth.pose;
            if keep {
                let table = &mut rec.tables[i];
                table.pose.push(truth.pose);
                table.measured.push(base.dof_state().pos);
                table.loop_reference.push(base.status().corrected_reference);
                table.sync_correction.push(*controller.sync_correction(i));
                table.actuator_force.push(truth.piston_force);
                table.inner_force.push(inner);
                table.valve_command.push(self.commands[i].valve);
            }
            if scored {
                self.forces.update(&truth.piston_force, &inner);
            }
        }
        if let Some(previous) = self.pending.take() {
            self.scorer.push(&previous, &self.pending_poses);
        }
        if scored {
            self.pending = Some(r);
            self.pending_poses.copy_from_slice(&self.poses);
        }
    }

    fn track_ramp_sync(&mut self, t: f64) {
        let leader = self.supervisor.as_ref().and_then(|s| s.leader());
        let Some(report) = &mut self.trip else { return };
        let now = sync_error_of(&self.poses);
        self.ramp_sync
            .update(report, &now, &self.setup.interlock.sync_error, t, leader);
    }

    /// Ask the run to stop as an operator does: at the end of the next tick the interlock
    /// latches an `OperatorStop` trip (unless a trip is latched already) and the synchronized
    /// ramp-down starts, as for any trip. No effect on an unsupervised run. Allocation-free.
    pub fn request_stop(&mut self) {
        self.stop_requested = true;
    }

    /// Controller periods of the test ticked so far (the zero hold before it not counted).
    pub fn ticks(&self) -> usize {
        self.k
    }

    /// Controller periods of the hold before the test's first sample, in which the base loops
    /// took their feedback zero (`ClosedLoop::hold`).
    pub fn zero_hold_ticks(&self) -> usize {
        self.zero_hold_ticks
    }

    /// Samples to play without a trip.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The recording so far (flush it to disk even when the run fails).
    pub fn recording(&self) -> &Recording {
        &self.recording
    }

    /// Largest predicted sync error per DOF up to the trip
    /// ([`crate::control::interlock::Interlock::sync_predicted_peak`]); None without the
    /// interlock.
    pub fn sync_predicted_max(&self) -> Option<DofValues> {
        self.supervisor
            .as_ref()
            .map(|s| DofValues::from(*s.interlock().sync_predicted_peak()))
    }

    /// The trip, once latched.
    pub fn trip(&self) -> Option<&TripReport> {
        self.trip.as_ref()
    }

    /// True once tripped (the status bit `TRIPPED` of the link).
    pub fn is_tripped(&self) -> bool {
        self.trip.is_some()
    }

    /// Where the recorded pose comes from.
    pub fn pose_source(&self) -> PoseSource {
        self.pose_source
    }

    /// The controller.
    pub fn controller(&self) -> &ClosedLoop {
        self.controller.borrow()
    }

    /// Metrics of the samples before the trip (all of them without one), from `skip` on.
    pub fn metrics(&self) -> RunMetrics {
        let mut scorer = self.scorer.clone();
        if let Some(last) = &self.pending {
            scorer.push(last, &self.pending_poses);
        }
        scorer.metrics(self.forces)
    }

    /// The recording, the metrics and the trip.
    pub fn finish(self) -> SupervisedOutcome {
        let metrics = self.metrics();
        (self.recording, metrics, self.trip)
    }
}

#[cfg(test)]
mod tests;
