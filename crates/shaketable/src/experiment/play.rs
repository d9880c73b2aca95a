//! The play loop: the one loop that calls [`Supervised::tick`], for every test of every command.
//!
//! ```text
//!  start:  plant at rest (one step with zero commands)  or  resume from its last measurement
//!  pacer.pace(|timing| {                 Unpaced (offline, lockstep) or the real-time loop
//!      observer.stop_requested()? ─► Supervised::request_stop   (operator stop)
//!      Supervised::tick(plant, timing)   (reference or ramp, controller, plant step, record,
//!                                         interlock)
//!      observer.ticked(plant, tick)      (e.g. link status bits, ramp-down counters)
//!      every 1000 ticks: observer.progress(k)
//!  })                                    until the tick says Done or fails
//! ```
//!
//! Offline runs (`runner::run`, the [`super::rig::SimulatedRig`]), a
//! [`super::rig::SequentialRig`] in-process or over the I/O link (lockstep or real time) and
//! `shaketable control` all go through [`play`]; what differs is the plant, the [`Pacer`] and the
//! [`PlayObserver`]. The caller owns the [`Supervised`] run, so the recording up to a failure
//! stays with it ([`Supervised::recording`]). Nothing here allocates per tick.

use std::borrow::BorrowMut;
use std::ops::ControlFlow;

use crate::control::closed_loop::ClosedLoop;
use crate::io::{Pacer, SupervisedPlant, TableMeasurement};

use super::supervised::{Supervised, SupervisedError, TickStatus};

/// Ticks between two calls of [`PlayObserver::progress`].
pub const PROGRESS_EVERY_TICKS: usize = 1000;

/// How a test takes over the plant.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// The plant is at rest: one step with zero commands gives the first measurement
    /// ([`Supervised::start`]).
    AtRest,
    /// The plant is already running and these are its last measurements, read after its last
    /// step ([`Supervised::resume`]: no extra step).
    Resume(&'a [TableMeasurement]),
}

/// What one tick of [`play`] did, as a [`PlayObserver`] sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ticked {
    /// Controller periods of the test ticked so far, this one included.
    pub ticks: usize,
    /// The run was ramping down after a trip before this tick.
    pub was_tripped: bool,
    /// The run is ramping down after a trip (latched in this tick or before).
    pub tripped: bool,
    /// Whether the run goes on.
    pub status: TickStatus,
}

/// What a caller adds to the play loop, tick by tick. Every method does nothing by default; `P`
/// is the plant, for observers that talk to it (e.g. the link's status bits).
pub trait PlayObserver<P> {
    /// Asked before every tick: true asks the run to stop as an operator does (the interlock
    /// trips `OperatorStop` and ramps down; [`Supervised::request_stop`]).
    fn stop_requested(&mut self) -> bool {
        false
    }

    /// After every tick that went through (not after one that failed).
    fn ticked(&mut self, _plant: &mut P, _tick: &Ticked) {}

    /// Every [`PROGRESS_EVERY_TICKS`] ticks while the run goes on, with the tick count.
    fn progress(&mut self, _ticks: usize) {}
}

/// An observer that adds nothing.
impl<P> PlayObserver<P> for () {}

/// An observer that only reports progress, to `F(ticks)`.
pub struct Progress<F>(pub F);

impl<P, F: FnMut(usize)> PlayObserver<P> for Progress<F> {
    fn progress(&mut self, ticks: usize) {
        (self.0)(ticks)
    }
}

/// Errors of [`play`].
#[derive(Debug, thiserror::Error)]
pub enum PlayError<E: std::error::Error + 'static> {
    /// The run failed (plant step, table count, interlock).
    #[error(transparent)]
    Run(#[from] SupervisedError<E>),
    /// The pacer could not run its loop.
    #[error("{0}")]
    Pacer(String),
}

/// Play the test of `sup` on `plant`: take the plant over as `start` says, then tick at the pace
/// of `pacer` until the run is done (the reference played, or the ramp at rest after a trip),
/// with `observer`'s hooks. On an error `sup` holds everything recorded up to it.
pub fn play<P, C>(
    sup: &mut Supervised<C>,
    plant: &mut P,
    pacer: &mut dyn Pacer,
    start: Start<'_>,
    observer: &mut dyn PlayObserver<P>,
) -> Result<(), PlayError<P::Error>>
where
    P: SupervisedPlant,
    P::Error: std::error::Error + 'static,
    C: BorrowMut<ClosedLoop>,
{
    match start {
        Start::AtRest => sup.start(plant)?,
        Start::Resume(measurements) => sup.resume(plant, measurements)?,
    }
    let mut failure = None;
    pacer
        .pace(&mut |timing| {
            if observer.stop_requested() {
                sup.request_stop();
            }
            let was_tripped = sup.is_tripped();
            let status = match sup.tick(plant, timing) {
                Ok(status) => status,
                Err(e) => {
                    failure = Some(e);
                    return ControlFlow::Break(());
                }
            };
            let ticks = sup.ticks();
            observer.ticked(
                plant,
                &Ticked {
                    ticks,
                    was_tripped,
                    tripped: sup.is_tripped(),
                    status,
                },
            );
            match status {
                TickStatus::Continue => {
                    if ticks.is_multiple_of(PROGRESS_EVERY_TICKS) {
                        observer.progress(ticks);
                    }
                    ControlFlow::Continue(())
                }
                TickStatus::Done => ControlFlow::Break(()),
            }
        })
        .map_err(PlayError::Pacer)?;
    match failure {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
