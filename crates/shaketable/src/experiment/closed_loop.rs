//! The full controller of the paper's Fig. 9 for N tables, one `tick` per controller period.
//!
//! ```text
//!  r[k] (known in advance) ─┬─► [DOB (Fig. 12)] ─► [ZPETC inverse, causal or preview] ─┐  per table,
//!                           │        ▲ y (measured DOF)                                  │  per tracked DOF
//!                           └───────────────────────────── (untracked DOFs: r) ─────────┤
//!                                                                                        ▼
//!   DOF states of all tables ─► [SMC/ASMC cross-coupled sync] ─► u_sync,i ─► (+) ─► [reference generator]
//!                                                                                        ▼
//!                                                      [base loop of Fig. 8: TVC, H_f, IFS, GBC] ─► valves
//! ```
//!
//! The same object drives the simulated plant offline and the network plant in real time, so
//! both see the identical control law. `tick` does not allocate.

use crate::Block;
use crate::control::base::{BaseLoop, BaseLoopParams};
use crate::control::dob::{DisturbanceObserver, DobParams};
use crate::control::dof_state::{DofState, ReferenceGenerator, ReferenceGeneratorParams};
use crate::control::param_error::ControlParamError;
use crate::control::sync::{SyncController, SyncParams};
use crate::control::zpetc::{CausalInverse, PreviewInverse, Zpetc, ZpetcError};
use crate::dsp::tf::DiscreteTf;
use crate::plant::{TableCommand, TableMeasurement};
use crate::types::{DofVec, N_DOF};

use super::scenario::FeedForward;

/// Errors building the controller.
#[derive(Debug, thiserror::Error)]
pub enum ClosedLoopError {
    #[error("controller parameter: {0}")]
    Param(#[from] ControlParamError),
    #[error("inverse design for table {table} DOF {dof}: {source}")]
    Inverse {
        table: usize,
        dof: usize,
        #[source]
        source: ZpetcError,
    },
    #[error("disturbance observer: {0}")]
    Observer(String),
    #[error(
        "feed-forward requested for table {table} DOF {dof} but no identified model is available (run `shaketable commission` first)"
    )]
    MissingModel { table: usize, dof: usize },
    #[error("{what}: expected {expected} tables, got {got}")]
    TableCount {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the reference is empty")]
    EmptyReference,
}

/// Ticks by which the DOF state the tracking chain reads (the base loop's estimate from the
/// previous tick) lags the reference sample it processes.
pub const OBSERVER_MEASUREMENT_LAG: usize = 1;

/// The tracking chain of one DOF of one table.
#[derive(Debug, Clone)]
enum Inverse {
    Causal(CausalInverse),
    Preview(PreviewInverse, usize),
}

#[derive(Debug, Clone)]
struct TrackingChannel {
    inverse: Option<Inverse>,
    observer: Option<DisturbanceObserver>,
}

/// How to build the tracking controller of each table.
#[derive(Debug, Clone, Default)]
pub struct TrackingSetup {
    /// Feed-forward form.
    pub feedforward: FeedForward,
    /// Disturbance-observer parameters (None: no observer). For the preview form the observer's
    /// nominal delay is set to the inverse's preview automatically.
    pub observer: Option<DobParams>,
    /// Identified closed-loop models per table per DOF (None where not tracked).
    pub models: Vec<[Option<DiscreteTf>; N_DOF]>,
    /// DOFs that get the tracking chain (the ones with a reference).
    pub tracked: [bool; N_DOF],
}

/// Everything the controller is built from.
#[derive(Debug, Clone)]
pub struct ClosedLoopSetup {
    /// Base-loop parameters, one per table.
    pub base: Vec<BaseLoopParams>,
    /// Synchronization law (None: no sync control).
    pub sync: Option<SyncParams>,
    /// Tracking control.
    pub tracking: TrackingSetup,
    /// Controller period, s.
    pub ts: f64,
}

/// The controller of all tables (Fig. 9).
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    reference: Vec<DofState>,
    base: Vec<BaseLoop>,
    generators: Vec<ReferenceGenerator>,
    sync: Option<SyncController>,
    tracking: Vec<[Option<TrackingChannel>; N_DOF]>,
    states: Vec<DofState>,
    corrections: Vec<DofVec>,
    tracked_reference: Vec<DofVec>,
    /// Reference that replaces the tracking chain's output while `overridden` (the interlock's
    /// ramp-down), one per table; allocated at construction.
    override_reference: Vec<DofVec>,
    overridden: bool,
    initial: Box<ClosedLoopInitial>,
}

#[derive(Debug, Clone)]
struct ClosedLoopInitial {
    base: Vec<BaseLoop>,
    generators: Vec<ReferenceGenerator>,
    sync: Option<SyncController>,
    tracking: Vec<[Option<TrackingChannel>; N_DOF]>,
}

impl ClosedLoop {
    /// Build the controller for a reference known in advance (waveform replication).
    pub fn try_new(setup: &ClosedLoopSetup, reference: Vec<DofState>) -> Result<Self, ClosedLoopError> {
        if reference.is_empty() {
            return Err(ClosedLoopError::EmptyReference);
        }
        let n = setup.base.len();
        let base = setup
            .base
            .iter()
            .map(|p| BaseLoop::try_new(p.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        let generators = (0..n)
            .map(|_| ReferenceGenerator::try_new(ReferenceGeneratorParams::new(setup.ts)))
            .collect::<Result<Vec<_>, _>>()?;
        let sync = match &setup.sync {
            Some(p) if n >= 2 => Some(SyncController::try_new(*p, n)?),
            _ => None,
        };
        let tracking = build_tracking(&setup.tracking, n, &reference)?;
        let initial = Box::new(ClosedLoopInitial {
            base: base.clone(),
            generators: generators.clone(),
            sync: sync.clone(),
            tracking: tracking.clone(),
        });
        Ok(Self {
            reference,
            base,
            generators,
            sync,
            tracking,
            states: vec![DofState::default(); n],
            corrections: vec![DofVec::zeros(); n],
            tracked_reference: vec![DofVec::zeros(); n],
            override_reference: vec![DofVec::zeros(); n],
            overridden: false,
            initial,
        })
    }

    /// Number of tables.
    pub fn num_tables(&self) -> usize {
        self.base.len()
    }

    /// Number of reference samples.
    pub fn len(&self) -> usize {
        self.reference.len()
    }

    /// True when the reference has no samples (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// The reference.
    pub fn reference(&self) -> &[DofState] {
        &self.reference
    }

    /// One controller period at sample `k`: measurements of every table in, commands out.
    /// Past the end of the reference the last sample is held.
    pub fn tick(&mut self, k: usize, measurements: &[TableMeasurement], commands: &mut [TableCommand]) {
        let n = self.base.len();
        let last = self.reference.len() - 1;
        let r = self.reference[k.min(last)];
        for i in 0..n {
            self.states[i] = *self.base[i].dof_state();
        }
        match &mut self.sync {
            Some(sync) => {
                // Lengths match by construction.
                let _ = sync.step(&self.states, &mut self.corrections);
            }
            None => self.corrections.iter_mut().for_each(|c| *c = DofVec::zeros()),
        }
        for i in 0..n.min(measurements.len()).min(commands.len()) {
            if self.overridden {
                // Ramp-down after an interlock trip: the override goes straight to the reference
                // generator and the base loop, with the sync correction still added.
                let pos = self.override_reference[i];
                self.tracked_reference[i] = pos;
                let loop_reference = self.generators[i].step(&pos);
                commands[i] = self.base[i].step(&loop_reference, &self.corrections[i], &measurements[i]);
                continue;
            }
            let mut pos = r.pos;
            for (j, channel) in self.tracking[i].iter_mut().enumerate() {
                let Some(ch) = channel else { continue };
                let y = self.states[i].pos[j];
                pos[j] = match &mut ch.inverse {
                    None => ch.observer.as_mut().map_or(r.pos[j], |o| o.step((r.pos[j], y))),
                    Some(Inverse::Causal(f)) => {
                        let v = ch.observer.as_mut().map_or(r.pos[j], |o| o.step((r.pos[j], y)));
                        f.step(v)
                    }
                    Some(Inverse::Preview(f, p)) => {
                        let ahead = self.reference[(k + *p).min(last)].pos[j];
                        let v = ch.observer.as_mut().map_or(ahead, |o| o.step((ahead, y)));
                        f.step(v)
                    }
                };
            }
            self.tracked_reference[i] = pos;
            let loop_reference = self.generators[i].step(&pos);
            commands[i] = self.base[i].step(&loop_reference, &self.corrections[i], &measurements[i]);
        }
    }

    /// Base loop of table `i` (its estimate and status).
    pub fn base(&self, i: usize) -> &BaseLoop {
        &self.base[i]
    }

    /// Sync correction applied to table `i` on the last tick.
    pub fn sync_correction(&self, i: usize) -> &DofVec {
        &self.corrections[i]
    }

    /// Reference after the tracking chain (before the sync correction) of table `i`.
    pub fn tracked_reference(&self, i: usize) -> &DofVec {
        &self.tracked_reference[i]
    }

    /// From the next tick on, feed `reference` (one DOF position per table; extra or missing
    /// tables are ignored) to every table's reference generator and base loop instead of the
    /// tracking chain (feed-forward and observer), sync control kept on: the interlock's
    /// synchronized ramp-down. Call it every tick with the ramp's value. Allocation-free.
    pub fn override_reference(&mut self, reference: &[DofVec]) {
        for (o, r) in self.override_reference.iter_mut().zip(reference) {
            *o = *r;
        }
        self.overridden = true;
    }

    /// True once [`ClosedLoop::override_reference`] has been called (until `reset`).
    pub fn is_overridden(&self) -> bool {
        self.overridden
    }

    /// Switch IFS on every table (phases of the paper's Figs. 15-16).
    pub fn set_ifs_enabled(&mut self, on: bool) {
        self.base.iter_mut().for_each(|b| b.set_ifs_enabled(on));
    }

    /// Switch GBC on every table.
    pub fn set_gbc_enabled(&mut self, on: bool) {
        self.base.iter_mut().for_each(|b| b.set_gbc_enabled(on));
    }

    /// Every state back to the initial one.
    pub fn reset(&mut self) {
        self.base = self.initial.base.clone();
        self.generators = self.initial.generators.clone();
        self.sync = self.initial.sync.clone();
        self.tracking = self.initial.tracking.clone();
        self.corrections.iter_mut().for_each(|c| *c = DofVec::zeros());
        self.overridden = false;
    }
}

fn build_tracking(
    setup: &TrackingSetup,
    n: usize,
    reference: &[DofState],
) -> Result<Vec<[Option<TrackingChannel>; N_DOF]>, ClosedLoopError> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut channels: [Option<TrackingChannel>; N_DOF] = Default::default();
        for j in 0..N_DOF {
            if !setup.tracked[j] || (setup.feedforward == FeedForward::None && setup.observer.is_none()) {
                continue;
            }
            let model = setup.models.get(i).and_then(|m| m[j].as_ref());
            let (inverse, preview) = match setup.feedforward {
                FeedForward::None => (None, 0),
                form => {
                    let model = model.ok_or(ClosedLoopError::MissingModel { table: i + 1, dof: j })?;
                    let z = Zpetc::design(model).map_err(|source| ClosedLoopError::Inverse {
                        table: i + 1,
                        dof: j,
                        source,
                    })?;
                    if form == FeedForward::Causal {
                        (Some(Inverse::Causal(z.causal_inverse())), 0)
                    } else {
                        let mut f = z.preview_inverse();
                        let p = f.preview();
                        let first: Vec<f64> = (0..p)
                            .map(|k| reference[k.min(reference.len() - 1)].pos[j])
                            .collect();
                        f.prime(&first);
                        (Some(Inverse::Preview(f, p)), p)
                    }
                }
            };
            let observer = match setup.observer {
                None => None,
                Some(mut p) => {
                    // Preview form: the observer's nominal model is the pure delay the loop
                    // shows it, the inverse's preview plus the one tick by which the DOF state
                    // it reads is older than the reference it feeds (see `tick`).
                    p.nominal_delay = if preview > 0 {
                        preview + OBSERVER_MEASUREMENT_LAG
                    } else {
                        0
                    };
                    Some(DisturbanceObserver::new(p).map_err(|e| ClosedLoopError::Observer(e.to_string()))?)
                }
            };
            channels[j] = Some(TrackingChannel { inverse, observer });
        }
        out.push(channels);
    }
    Ok(out)
}
