//! Where a procedure plays its tests: a rig.
//!
//! Every procedure (`run`, commissioning, sync tuning, drive iteration) is a sequence of
//! closed-loop tests: a controller set-up and the reference it plays. A [`TestRig`] plays them
//! and answers with the recording, the metrics and the interlock's trip, if any. The procedures
//! are written once against this trait; what differs is the rig:
//!
//! * [`SimulatedRig`]: identical simulated rigs, one per test, each built from the same plant
//!   parameters and seed and at rest when the test starts. Tests are independent, so a
//!   procedure may play them at once (`concurrent`), and the results do not depend on the
//!   number of threads.
//! * [`SequentialRig`]: one plant, in-process ([`crate::plant::MultiTablePlant`]) or behind the
//!   I/O link (`shaketable_rt::NetworkPlant`), treated as a real rig: the tests run one after
//!   the other in the procedure's order, never reset. Between two tests the rig is brought to
//!   rest by the base loops alone (a common cosine from the tables' mean loop reference to the
//!   origin, then a hold), and the next test starts from where the table is. Every controller
//!   takes over from the one before it without a bump ([`ClosedLoop::continue_from`]: the
//!   feedback zero is taken once, at the first test, and the base loops' integrators carry on),
//!   and from the plant's last measurement (no extra step). The [`Pacer`] sets the
//!   pace: as fast as the plant answers ([`Unpaced`]: in-process, or a simulated plant server
//!   in lockstep) or the real-time loop of `shaketable-rt` (its `FixedRateLoop`).
//!
//! Either rig plays each test through the one play loop, [`super::play::play`].
//!
//! The same procedure on a `SequentialRig` over `MultiTablePlant` and over the link to a
//! simulated plant server in lockstep gives the same numbers bit for bit (the server steps the
//! same plant once per command); against the [`SimulatedRig`] the numbers differ only by the
//! sensor-noise realisation and the state left by the bring-to-rest, which a procedure must be
//! robust to anyway (measured in the README).
//!
//! Both rigs supervise every test with the interlock when given a [`RigSupervision`]: a test
//! that trips ramps down and reports the trip (a real rig cannot run without it).

use std::sync::{Arc, Mutex};

use crate::control::base_design::TableDescription;
use crate::control::closed_loop::{ClosedLoop, ClosedLoopSetup, TrackingSetup};
use crate::control::dof_state::DofState;
use crate::control::interlock::InterlockParams;
use crate::control::reference_samples::ReferenceSamples;
use crate::io::{SupervisedPlant, TableMeasurement};
use crate::kinematics::{DofMatrices, TableGeometry};
use crate::plant::{MultiTablePlant, PlantError, PlantParams};
use crate::types::DofVec;

use super::play::{PlayError, PlayObserver, Start, play};
use super::recording::Recording;
use super::runner::{RunError, RunMetrics};
use super::supervised::{Supervised, SupervisedError, SupervisedSetup, TripReport};

/// One closed-loop test: the controller set-up and the reference it plays.
#[derive(Clone, Copy)]
pub struct RigTest<'a> {
    /// The controller (base loops, sync law, tracking chain).
    pub setup: &'a ClosedLoopSetup,
    /// One state per controller period.
    pub reference: &'a ReferenceSamples,
    /// Samples left out of the metrics at the start.
    pub skip: usize,
    /// Sign of the reference per table (anti-phase runs); None: every table plays it as is.
    pub table_signs: Option<&'a [f64]>,
    /// Per-table drive added to the reference after the tracking chain
    /// ([`ClosedLoop::set_table_offsets`]); None: every table plays the reference alone.
    pub table_offsets: Option<&'a [Arc<[DofVec]>]>,
    /// Record every n-th sample (1: all; the metrics cover every sample).
    pub record_every: usize,
    /// Called with the tick count every 1000 ticks.
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

impl<'a> RigTest<'a> {
    /// `reference` played by `setup`, every sample recorded, `skip` left out of the metrics.
    pub fn new(setup: &'a ClosedLoopSetup, reference: &'a ReferenceSamples, skip: usize) -> Self {
        Self {
            setup,
            reference,
            skip,
            table_signs: None,
            table_offsets: None,
            record_every: 1,
            progress: None,
        }
    }
}

/// What a played test gives back.
#[derive(Debug, Clone)]
pub struct RigRun {
    /// Every channel, decimated by the test's `record_every`.
    pub recording: Recording,
    /// Metrics of the samples before any trip, from `skip` on.
    pub metrics: RunMetrics,
    /// The interlock trip (the test then ended with the synchronized ramp-down).
    pub trip: Option<TripReport>,
    /// Largest predicted sync error per DOF until the trip or the end
    /// ([`Supervised::sync_predicted_max`]): the margin to the sync limit. None unsupervised.
    pub sync_predicted_max: Option<super::metrics::DofValues>,
}

/// The interlock every test of a rig runs under.
#[derive(Debug, Clone, Copy)]
pub struct RigSupervision {
    /// Limits.
    pub interlock: InterlockParams,
    /// Ramp-down duration after a trip, s.
    pub ramp_s: f64,
}

/// A rig the procedures play their tests on (module doc).
pub trait TestRig: Sync {
    /// What the lab knows of each table (the gain design reads it).
    fn tables(&self) -> &[TableDescription];
    /// DOF matrices of the table geometry (for the recorded pose and inner forces).
    fn dof_matrices(&self) -> &DofMatrices;
    /// True when tests may be played at once (independent simulated rigs).
    fn concurrent(&self) -> bool;
    /// Play one test.
    fn play(&self, test: RigTest<'_>) -> Result<RigRun, RunError>;
    /// Controller period, s.
    fn period(&self) -> f64 {
        self.tables().first().map_or(f64::NAN, |t| t.period_s)
    }
    /// Number of tables.
    fn num_tables(&self) -> usize {
        self.tables().len()
    }
}

/// `f` over `items`, at once on the current rayon pool when the rig plays tests concurrently,
/// in order otherwise; the results in the order of `items` either way.
pub fn map_tests<T, R, F>(rig: &dyn TestRig, items: &[T], f: F) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync + Send,
{
    use rayon::prelude::*;
    if rig.concurrent() {
        items.par_iter().map(f).collect()
    } else {
        items.iter().map(f).collect()
    }
}

/// `a` and `b`, at once when the rig plays tests concurrently, `a` then `b` otherwise.
pub fn join_tests<A, B, RA, RB>(rig: &dyn TestRig, a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    if rig.concurrent() {
        rayon::join(a, b)
    } else {
        let ra = a();
        (ra, b())
    }
}

pub use crate::io::{Pacer, Unpaced};

/// The DOF matrices of a rig's tables (their common layout: table 1's).
pub fn dof_matrices_of(tables: &[TableDescription]) -> DofMatrices {
    tables.first().map_or_else(DofMatrices::default, |t| {
        DofMatrices::from_geometry(&TableGeometry::from_layout(&t.layout))
    })
}

fn run_error<E: std::error::Error + Send + Sync + 'static>(e: SupervisedError<E>) -> RunError {
    match e {
        SupervisedError::Plant { time_s, source } => {
            let boxed: Box<dyn std::any::Any> = Box::new(source);
            match boxed.downcast::<PlantError>() {
                Ok(plant) => RunError::Plant(*plant),
                Err(other) => RunError::Loop(format!(
                    "the plant failed at {time_s:.3} s: {}",
                    other
                        .downcast_ref::<E>()
                        .map_or_else(|| "unknown error".to_string(), ToString::to_string)
                )),
            }
        }
        SupervisedError::Interlock(e) => RunError::Setup(e),
        other => RunError::Loop(other.to_string()),
    }
}

/// The controller of `test` (its set-up over its reference, with its table signs and offsets).
pub fn controller_of(test: &RigTest<'_>) -> Result<ClosedLoop, RunError> {
    let mut controller = ClosedLoop::try_new(test.setup, test.reference)
        .map_err(|e| RunError::Loop(format!("controller: {e}")))?;
    if let Some(signs) = test.table_signs {
        controller
            .set_table_signs(signs)
            .map_err(|e| RunError::Loop(format!("controller: {e}")))?;
    }
    if let Some(offsets) = test.table_offsets {
        controller
            .set_table_offsets(offsets.to_vec())
            .map_err(|e| RunError::Loop(format!("controller: {e}")))?;
    }
    Ok(controller)
}

/// The operator's stop: a function that turns true once the operator asked to stop (e.g. on
/// SIGINT). A running test then trips `OperatorStop` and ramps down (as any trip). On a
/// [`SequentialRig`] a test asked for afterwards is refused with [`RunError::Stopped`] before
/// anything moves; a [`SimulatedRig`] plays it and it trips at its first tick (a simulated rig
/// at rest holds still through the ramp), so every variant of a run is reported.
pub type StopRequest = fn() -> bool;

/// The rig's hooks in the play loop: the operator's stop and the test's progress.
struct RigObserver<'a> {
    stop: Option<StopRequest>,
    progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

impl<P> PlayObserver<P> for RigObserver<'_> {
    fn stop_requested(&mut self) -> bool {
        self.stop.is_some_and(|requested| requested())
    }

    fn progress(&mut self, ticks: usize) {
        if let Some(progress) = self.progress {
            progress(ticks);
        }
    }
}

/// Play `test` with `controller` through the [`play`] loop; `resume` is the plant's last measurement when it is already
/// running (no start step). Returns the run and the plant's last measurement.
#[allow(clippy::too_many_arguments)]
fn play_controller<P>(
    plant: &mut P,
    pacer: &mut dyn Pacer,
    dof: &DofMatrices,
    supervision: Option<&RigSupervision>,
    stop: Option<StopRequest>,
    controller: &mut ClosedLoop,
    test: &RigTest<'_>,
    resume: Option<&[TableMeasurement]>,
) -> Result<(RigRun, Vec<TableMeasurement>), RunError>
where
    P: SupervisedPlant,
    P::Error: std::error::Error + Send + Sync + 'static,
{
    let n_tables = plant.num_tables();
    if controller.num_tables() != n_tables {
        return Err(RunError::TableMismatch {
            controller: controller.num_tables(),
            plant: n_tables,
        });
    }
    let dt = plant.period();
    let mut setup = SupervisedSetup {
        skip: test.skip,
        record_every: test.record_every,
        ..SupervisedSetup::paper_defaults(dt, dof.clone())
    };
    let mut sup = match supervision {
        Some(s) => {
            setup.interlock = s.interlock;
            setup.ramp_s = s.ramp_s;
            Supervised::new(controller, setup, dt)?
        }
        None => Supervised::unsupervised(controller, setup, dt)?,
    };
    let start = resume.map_or(Start::AtRest, Start::Resume);
    let mut observer = RigObserver {
        stop,
        progress: test.progress,
    };
    play(&mut sup, plant, pacer, start, &mut observer).map_err(|e| match e {
        PlayError::Run(e) => run_error(e),
        PlayError::Pacer(e) => RunError::Loop(e),
    })?;
    let last = sup.measurements().to_vec();
    let sync_predicted_max = sup.sync_predicted_max();
    let (recording, metrics, trip) = sup.finish();
    Ok((
        RigRun {
            recording,
            metrics,
            trip,
            sync_predicted_max,
        },
        last,
    ))
}

/// Identical simulated rigs: every test on its own plant built from the same parameters (and
/// seed), at rest when the test starts; tests may run at once.
#[derive(Debug, Clone)]
pub struct SimulatedRig {
    params: PlantParams,
    tables: Vec<TableDescription>,
    dof: DofMatrices,
    supervision: Option<RigSupervision>,
    stop: Option<StopRequest>,
}

impl SimulatedRig {
    /// Rigs of the plant `params`, tests unsupervised (nothing stops a diverging controller).
    pub fn new(params: PlantParams) -> Result<Self, PlantError> {
        let plant = MultiTablePlant::try_new(params.clone())?;
        let tables = (0..params.num_tables)
            .map(|t| plant.describe_table(t))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            dof: plant.dof_matrices().clone(),
            params,
            tables,
            supervision: None,
            stop: None,
        })
    }

    /// Stop the tests when `stop` turns true ([`StopRequest`]; supervised tests only).
    pub fn with_stop(mut self, stop: StopRequest) -> Self {
        self.stop = Some(stop);
        self
    }

    /// Every test under the interlock `supervision`.
    pub fn supervised(mut self, supervision: RigSupervision) -> Self {
        self.supervision = Some(supervision);
        self
    }

    /// The plant parameters every rig is built from.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }
}

impl TestRig for SimulatedRig {
    fn tables(&self) -> &[TableDescription] {
        &self.tables
    }

    fn dof_matrices(&self) -> &DofMatrices {
        &self.dof
    }

    fn concurrent(&self) -> bool {
        true
    }

    fn play(&self, test: RigTest<'_>) -> Result<RigRun, RunError> {
        let mut plant = MultiTablePlant::try_new(self.params.clone())?;
        let mut controller = controller_of(&test)?;
        let stop = self.supervision.and(self.stop);
        play_controller(
            &mut plant,
            &mut Unpaced,
            &self.dof,
            self.supervision.as_ref(),
            stop,
            &mut controller,
            &test,
            None,
        )
        .map(|(run, _)| run)
    }
}

/// Rest runs a [`SequentialRig`] tries before a test when the interlock trips while the
/// tables come to rest.
pub const REST_ATTEMPTS: usize = 3;

/// How a [`SequentialRig`] brings its tables to rest between tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestSettings {
    /// Cosine from the tables' mean measured pose to the origin, s.
    pub ramp_s: f64,
    /// Hold at the origin after the ramp, s.
    pub hold_s: f64,
}

impl Default for RestSettings {
    /// 0.5 s ramp, 0.5 s hold: the base loops settle within 0.15 s (crossover ~15 Hz).
    fn default() -> Self {
        Self {
            ramp_s: 0.5,
            hold_s: 0.5,
        }
    }
}

/// What holds the tables between two tests: the last controller and the plant's last
/// measurement; the next controller continues from them (bumpless transfer).
struct Holding {
    controller: ClosedLoop,
    measurements: Vec<TableMeasurement>,
    /// Mean loop reference of the tables at the end of the last run (where the rest ramp
    /// starts).
    pose: DofVec,
}

struct SequentialState<P, L> {
    plant: P,
    pacer: L,
    /// None until the first test: the rig is at rest as found.
    holding: Option<Holding>,
    tests: usize,
}

/// One plant treated as a real rig (module doc): tests in order, never reset, brought to rest
/// between them.
pub struct SequentialRig<P, L> {
    state: Mutex<SequentialState<P, L>>,
    tables: Vec<TableDescription>,
    dof: DofMatrices,
    supervision: RigSupervision,
    rest: RestSettings,
    stop: Option<StopRequest>,
}

impl<P, L> SequentialRig<P, L>
where
    P: SupervisedPlant + Send,
    P::Error: std::error::Error + Send + Sync + 'static,
    L: Pacer,
{
    /// The rig `plant`, described by `tables`, paced by `pacer`, every test supervised.
    pub fn new(
        plant: P,
        pacer: L,
        tables: Vec<TableDescription>,
        supervision: RigSupervision,
    ) -> Result<Self, RunError> {
        if tables.len() != plant.num_tables() {
            return Err(RunError::TableMismatch {
                controller: tables.len(),
                plant: plant.num_tables(),
            });
        }
        if let Some(t) = tables
            .iter()
            .find(|t| (t.period_s - plant.period()).abs() > 1e-12 * plant.period())
        {
            return Err(RunError::Loop(format!(
                "the plant steps {} s per period but its description says {} s",
                plant.period(),
                t.period_s
            )));
        }
        Ok(Self {
            dof: dof_matrices_of(&tables),
            state: Mutex::new(SequentialState {
                plant,
                pacer,
                holding: None,
                tests: 0,
            }),
            tables,
            supervision,
            rest: RestSettings::default(),
            stop: None,
        })
    }

    /// Stop the tests when `stop` turns true ([`StopRequest`]).
    pub fn with_stop(mut self, stop: StopRequest) -> Self {
        self.stop = Some(stop);
        self
    }

    /// The rest reference from `from`: `r(t) = from (1 + cos(pi t / T_r)) / 2` for `t < T_r`,
    /// then 0 for the hold; one common reference, so the tables' reference difference is zero.
    fn rest_reference(&self, from: &DofVec, dt: f64) -> ReferenceSamples {
        let ramp = (self.rest.ramp_s / dt).round().max(1.0) as usize;
        let hold = (self.rest.hold_s / dt).round().max(1.0) as usize;
        (0..ramp + hold)
            .map(|k| {
                let s = if k < ramp {
                    0.5 * (1.0 + (std::f64::consts::PI * k as f64 / ramp as f64).cos())
                } else {
                    0.0
                };
                DofState::at_rest(from * s)
            })
            .collect::<Vec<_>>()
            .into()
    }
}

impl<P, L> TestRig for SequentialRig<P, L>
where
    P: SupervisedPlant + Send,
    P::Error: std::error::Error + Send + Sync + 'static,
    L: Pacer,
{
    fn tables(&self) -> &[TableDescription] {
        &self.tables
    }

    fn dof_matrices(&self) -> &DofMatrices {
        &self.dof
    }

    fn concurrent(&self) -> bool {
        false
    }

    fn play(&self, test: RigTest<'_>) -> Result<RigRun, RunError> {
        // After the operator's stop no test starts on a rig.
        if self.stop.is_some_and(|requested| requested()) {
            return Err(RunError::Stopped);
        }
        let mut guard = self
            .state
            .lock()
            .map_err(|_| RunError::Loop("the rig failed in an earlier test".into()))?;
        let state = &mut *guard;
        let dt = state.plant.period();
        // Bring to rest with the test's base loops alone (the test's sync law and tracking
        // chain may be the candidates a procedure is judging), taking over from the controller
        // that held the tables. A trip while coming to rest (the table still rings after a
        // test that tripped) is latched, ramped down and the rest run tried again, as an
        // operator resets the interlock; after REST_ATTEMPTS the procedure stops.
        let mut attempt = 0;
        while let Some(holding) = state.holding.take() {
            attempt += 1;
            let setup = ClosedLoopSetup {
                sync: None,
                tracking: TrackingSetup::default(),
                ..test.setup.clone()
            };
            let reference = self.rest_reference(&holding.pose, dt);
            let rest = RigTest {
                record_every: usize::MAX,
                ..RigTest::new(&setup, &reference, 0)
            };
            let mut controller = controller_of(&rest)?;
            controller.continue_from(&holding.controller);
            let (run, last) = play_controller(
                &mut state.plant,
                &mut state.pacer,
                &self.dof,
                Some(&self.supervision),
                self.stop,
                &mut controller,
                &rest,
                Some(&holding.measurements),
            )?;
            let pose = controller.mean_loop_reference();
            let holding = Holding {
                controller,
                measurements: last,
                pose,
            };
            let stopped = self.stop.is_some_and(|requested| requested());
            match run.trip {
                None => {
                    state.holding = Some(holding);
                    break;
                }
                // The operator's stop came while coming to rest (that rest ramped down): the
                // test does not start.
                Some(_) if stopped => {
                    state.holding = Some(holding);
                    return Err(RunError::Stopped);
                }
                Some(trip) if attempt >= REST_ATTEMPTS => {
                    return Err(RunError::Loop(format!(
                        "the rig tripped {attempt} times while coming to rest before test {}: {}",
                        state.tests + 1,
                        trip.trip
                    )));
                }
                Some(_) => state.holding = Some(holding),
            }
        }
        // A stop during the last rest that let it finish: the test does not start either.
        if self.stop.is_some_and(|requested| requested()) {
            return Err(RunError::Stopped);
        }
        let mut controller = controller_of(&test)?;
        let resume = state.holding.take().map(|h| {
            controller.continue_from(&h.controller);
            h.measurements
        });
        let (run, last) = play_controller(
            &mut state.plant,
            &mut state.pacer,
            &self.dof,
            Some(&self.supervision),
            self.stop,
            &mut controller,
            &test,
            resume.as_deref(),
        )?;
        state.tests += 1;
        let pose = controller.mean_loop_reference();
        state.holding = Some(Holding {
            controller,
            measurements: last,
            pose,
        });
        Ok(run)
    }
}
