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
use crate::control::reference_samples::ReferenceSamples;
use crate::control::sync::{SyncController, SyncParams};
use crate::control::zpetc::{CausalInverse, GainCompensationParams, PreviewInverse, Zpetc, ZpetcError};
use crate::dsp::filter::{BandType, Butterworth, sosfiltfilt};
use crate::dsp::tf::{DiscreteTf, TfError, TfFilter};
use crate::io::{TableCommand, TableMeasurement};
use crate::types::{DofVec, N_DOF};

use serde::{Deserialize, Serialize};

/// Feed-forward form of a variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FeedForward {
    /// No feed-forward ("traditional" control).
    #[default]
    None,
    /// ZPETC of eq 25 as printed: causal, leaves a p-sample lag.
    Causal,
    /// Tomizuka's zero-phase ZPETC: the same filter fed the reference p samples ahead.
    Preview,
}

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
    #[error("table signs: {0}")]
    TableSigns(&'static str),
    #[error("band limit of the drive: {0}")]
    BandLimit(String),
}

/// Ticks by which the DOF state the tracking chain reads lags the reference sample it
/// processes: 0, since [`ClosedLoop::tick`] has every base loop observe this period's
/// measurement before the sync law and the tracking chain run (a controller that read the
/// previous tick's estimate would have 1 here).
pub const OBSERVER_MEASUREMENT_LAG: usize = 0;

/// The response of the table to its sync correction, as the controller predicts it: the
/// correction is added to the loop reference after the tracking chain, so the table follows it
/// through the closed loop `G` (the identified model when the chain has one, eq 20), read one
/// sample later: `G` maps the loop reference of sample k to the measurement recorded after the
/// plant's step of sample k (as commissioning records them), which the controller reads on
/// sample k + 1. Without a model, the observer's nominal `z^-L`, read on the same sample.
#[derive(Debug, Clone)]
struct CorrectionResponse {
    filter: TfFilter,
    /// `Some(output of the previous sample)` when the answer is read one sample later.
    read_later: Option<f64>,
}

impl CorrectionResponse {
    fn new(model: Option<&DiscreteTf>, nominal_delay: usize, ts: f64) -> Result<Self, TfError> {
        Ok(match model {
            Some(g) => Self {
                filter: TfFilter::new(g)?,
                read_later: Some(0.0),
            },
            None => Self {
                filter: TfFilter::new(&DiscreteTf::delay(nominal_delay, ts)?)?,
                read_later: None,
            },
        })
    }

    /// This sample's correction in; the table's answer to the corrections so far, as read with
    /// this sample's measurement, out.
    fn step(&mut self, correction: f64) -> f64 {
        let out = self.filter.step(correction);
        match &mut self.read_later {
            Some(previous) => std::mem::replace(previous, out),
            None => out,
        }
    }
}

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
    /// The sync correction of this DOF through the loop it enters, subtracted from the
    /// measurement the observer sees (Fig. 11 note: a table following its sync correction is not
    /// a disturbance). Present with the observer.
    correction_response: Option<CorrectionResponse>,
    /// The reference of this DOF as the chain uses it (band-limited and gain-compensated when
    /// asked for), prepared at construction; the last value is held past its end.
    drive: Vec<f64>,
}

/// Nominal model of the disturbance observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObserverModel {
    /// The loop behind the inverse as a pure delay `z^-(P + L_m)`: P the lag of the causal
    /// inverse (p + r, plus M with the gain compensation), plus the ticks by which the DOF
    /// state the chain reads is older than the reference it feeds
    /// ([`OBSERVER_MEASUREMENT_LAG`] = 0); `z^-L_m` without an inverse. Eqs 32-36 define `Delta` as
    /// the departure of the real loop from the designed `G G^-1`, whose phase is this delay
    /// (eq 29 read right; docs/paper-errata.md, "Fig. 12"), so the observer estimates model
    /// error and disturbance, not the inverse's own lag. (The full nominal `z^-1 G G^-1`,
    /// [`Zpetc::nominal_loop_fir`], is not used: its eq 30 magnitude grows to 1e5 near Nyquist
    /// for models with zeros near the unit circle, far above the real loop, and destabilises
    /// the observer loop `1 + Q (P - P_n)`.)
    #[default]
    DelayMatched,
    /// Fig. 12 as printed: nominal model 1 (`G G^-1` taken as exactly 1, L = 0). With the
    /// causal inverse it treats the inverse's lag as a disturbance (docs/paper-errata.md,
    /// "Fig. 12"; docs/tracking.md).
    AsPrinted,
}

/// Zero-phase band limit of the drive before the inverse: 4th-order Butterworth low-pass run
/// forward and backward (8th-order magnitude, -6 dB at the cut-off, no phase). The reference is
/// known in advance (waveform replication), so this is drive preparation, not a live filter.
pub const BAND_LIMIT_ORDER: usize = 4;

/// How to build the tracking controller of each table.
#[derive(Debug, Clone)]
pub struct TrackingSetup {
    /// Feed-forward form.
    pub feedforward: FeedForward,
    /// Disturbance-observer parameters (None: no observer); its nominal model is
    /// [`TrackingSetup::observer_model`] (`nominal_delay` is not used here).
    pub observer: Option<DobParams>,
    /// Identified closed-loop models per table per DOF (None where not tracked).
    pub models: Vec<[Option<DiscreteTf>; N_DOF]>,
    /// DOFs that get the tracking chain (the ones with a reference).
    pub tracked: [bool; N_DOF],
    /// Nominal model of the observer.
    pub observer_model: ObserverModel,
    /// Extended-bandwidth gain compensation of the preview form (None: plain ZPETC). Ignored
    /// by the causal form (the paper's eq 25 as printed).
    pub gain_compensation: Option<GainCompensationParams>,
    /// Zero-phase low-pass of the drive before the inverse and observer, Hz (None: none); see
    /// [`BAND_LIMIT_ORDER`].
    pub band_limit_hz: Option<f64>,
}

impl TrackingSetup {
    /// The lag of the causal inverse (eq 25, `G G^-1 = z^-p`, p = [`Zpetc::preview_samples`])
    /// of each table's tracked DOFs, samples; None for the other forms, for untracked DOFs and
    /// where the model gives no inverse. The delay-compensated tracking error of a causal
    /// variant is `r(k - p) - y(k)`.
    pub fn causal_lags(&self) -> Vec<[Option<usize>; N_DOF]> {
        self.models
            .iter()
            .map(|models| {
                std::array::from_fn(|j| match (self.feedforward, &models[j]) {
                    (FeedForward::Causal, Some(model)) if self.tracked[j] => {
                        Zpetc::design(model).ok().map(|z| z.preview_samples())
                    }
                    _ => None,
                })
            })
            .collect()
    }
}

impl Default for TrackingSetup {
    /// No feed-forward, no observer; when feed-forward is asked for: the observer on the
    /// inverse's nominal loop, the preview form with the default gain compensation
    /// ([`GainCompensationParams::tracking_defaults`]), no band limit.
    fn default() -> Self {
        Self {
            feedforward: FeedForward::None,
            observer: None,
            models: Vec::new(),
            tracked: [false; N_DOF],
            observer_model: ObserverModel::DelayMatched,
            gain_compensation: Some(GainCompensationParams::tracking_defaults()),
            band_limit_hz: None,
        }
    }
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
    pub period_s: f64,
}

/// The controller of all tables (Fig. 9).
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    reference: ReferenceSamples,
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
    /// Sign of the reference per table (+1 in phase, -1 anti-phase): the loop-matrix runs of
    /// commissioning drive the tables apart. +1 unless [`ClosedLoop::set_table_signs`].
    table_sign: Vec<f64>,
    /// Per-table additive drive (one DOF position per controller period per table), added to
    /// the tracked reference: `r_i(k) = s_i chain(r)(k) + o_i(k)` (drive iteration's differential
    /// part). None unless [`ClosedLoop::set_table_offsets`].
    table_offset: Option<Vec<std::sync::Arc<[DofVec]>>>,
    /// Bumpless transfer from the controller that held the tables before this one
    /// ([`ClosedLoop::continue_from`]); None on a fresh start.
    handover: Option<Handover>,
    /// Controller period, s.
    period_s: f64,
    /// Ramp-down states that replace the whole chain (tracking chain and reference generator)
    /// while `state_overridden`; allocated at construction.
    override_state: Vec<DofState>,
    state_overridden: bool,
    /// Sync correction applied while `state_overridden`.
    override_sync: bool,
    initial: Box<ClosedLoopInitial>,
}

/// The fade of a bumpless transfer: table i's loop reference (tracked reference plus sync
/// correction) starts where the previous controller left it, `from_i`, and blends into this
/// controller's own over `samples` periods: `u_i(k) = own_i(k) + d_i w(k)`, with
/// `d_i = from_i - own_i(0)` and `w(k) = (1 + cos(pi k / samples)) / 2` (1 at the first tick,
/// 0 from `samples` on, zero slope at both ends). The term goes to the base loop beside the
/// sync correction, not through the reference generator, so the generator's velocity and
/// acceleration feed-forward see no step.
#[derive(Debug, Clone)]
struct Handover {
    from: Vec<DofVec>,
    offset: Vec<DofVec>,
    samples: usize,
    tick: usize,
}

/// Length of the fade of a bumpless transfer, s.
pub const HANDOVER_S: f64 = 0.2;

#[derive(Debug, Clone)]
struct ClosedLoopInitial {
    base: Vec<BaseLoop>,
    generators: Vec<ReferenceGenerator>,
    sync: Option<SyncController>,
    tracking: Vec<[Option<TrackingChannel>; N_DOF]>,
}

impl ClosedLoop {
    /// Build the controller for a reference known in advance (waveform replication). The
    /// reference is shared, not copied, when given as [`ReferenceSamples`] (several variants
    /// of one long scenario play the same one); states are stored by driven DOF.
    pub fn try_new(
        setup: &ClosedLoopSetup,
        reference: impl Into<ReferenceSamples>,
    ) -> Result<Self, ClosedLoopError> {
        let reference: ReferenceSamples = reference.into();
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
            .map(|_| ReferenceGenerator::try_new(ReferenceGeneratorParams::new(setup.period_s)))
            .collect::<Result<Vec<_>, _>>()?;
        let sync = match &setup.sync {
            Some(p) if n >= 2 => Some(SyncController::try_new(*p, n)?),
            _ => None,
        };
        let tracking = build_tracking(&setup.tracking, n, &reference, setup.period_s)?;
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
            table_sign: vec![1.0; n],
            table_offset: None,
            handover: None,
            period_s: setup.period_s,
            override_state: vec![DofState::default(); n],
            state_overridden: false,
            override_sync: true,
            initial,
        })
    }

    /// Play the reference with sign `signs[i]` (+1 or -1) on table `i`: `r_i = s_i r`. Only for
    /// a controller without a tracking chain (the chain's inverse and observer are built for the
    /// reference as given); one sign per table.
    pub fn set_table_signs(&mut self, signs: &[f64]) -> Result<(), ClosedLoopError> {
        if signs.len() != self.table_sign.len() {
            return Err(ClosedLoopError::TableCount {
                what: "table signs",
                expected: self.table_sign.len(),
                got: signs.len(),
            });
        }
        if signs.iter().any(|s| s.abs() != 1.0) {
            return Err(ClosedLoopError::TableSigns("each must be +1 or -1"));
        }
        if self.tracking.iter().flatten().any(Option::is_some) {
            return Err(ClosedLoopError::TableSigns(
                "a controller with a tracking chain plays the reference as given",
            ));
        }
        self.table_sign.copy_from_slice(signs);
        Ok(())
    }

    /// Add the drive `offsets[i]` to table `i`'s reference after the tracking chain and the
    /// table sign: `r_i(k) = s_i chain(r)(k) + o_i(k)`, the last offset held past its end. With
    /// a common reference `c` and offsets `o_i = d_i - c` every table plays its own drive `d_i`
    /// (drive iteration in common and differential coordinates); one non-empty offset per table.
    pub fn set_table_offsets(
        &mut self,
        offsets: Vec<std::sync::Arc<[DofVec]>>,
    ) -> Result<(), ClosedLoopError> {
        if offsets.len() != self.table_sign.len() {
            return Err(ClosedLoopError::TableCount {
                what: "table offsets",
                expected: self.table_sign.len(),
                got: offsets.len(),
            });
        }
        if offsets.iter().any(|o| o.is_empty()) {
            return Err(ClosedLoopError::EmptyReference);
        }
        self.table_offset = Some(offsets);
        Ok(())
    }

    /// Take over the tables from `previous`, the controller that held them until now (bumpless
    /// transfer between two tests on a rig): every table's base loop continues from the
    /// previous one's ([`BaseLoop::continue_from`]: feedback zero, estimates, integrators), the
    /// reference generators keep their state, and the loop reference fades from where the
    /// previous controller left it into this one's ([`HANDOVER_S`], see `Handover`). The sync
    /// law and the tracking chain start afresh (their states belong to the test).
    pub fn continue_from(&mut self, previous: &ClosedLoop) {
        for (base, before) in self.base.iter_mut().zip(&previous.base) {
            base.continue_from(before);
        }
        if self.period_s == previous.period_s {
            for (generator, before) in self.generators.iter_mut().zip(&previous.generators) {
                *generator = before.clone();
            }
        }
        let n = self.base.len();
        let from = (0..n)
            .map(|i| {
                previous
                    .tracked_reference
                    .get(i)
                    .zip(previous.corrections.get(i))
                    .map_or_else(DofVec::zeros, |(r, c)| r + c)
            })
            .collect();
        self.handover = Some(Handover {
            from,
            offset: vec![DofVec::zeros(); n],
            samples: ((HANDOVER_S / self.period_s).round() as usize).max(1),
            tick: 0,
        });
    }

    /// Mean over the tables of the last loop reference (tracked reference plus sync
    /// correction): where a controller that takes over from this one should start.
    pub fn mean_loop_reference(&self) -> DofVec {
        let n = self.base.len().max(1) as f64;
        self.tracked_reference
            .iter()
            .zip(&self.corrections)
            .fold(DofVec::zeros(), |acc, (r, c)| acc + r + c)
            / n
    }

    /// The handover term of table `i` this tick (zero without a handover or once faded);
    /// `own` is this controller's loop reference for the table.
    fn handover_term(&mut self, i: usize, own: &DofVec) -> DofVec {
        let Some(h) = &mut self.handover else {
            return DofVec::zeros();
        };
        if h.tick == 0 {
            h.offset[i] = h.from[i] - own;
        }
        if h.tick >= h.samples {
            return DofVec::zeros();
        }
        let w = 0.5 * (1.0 + (std::f64::consts::PI * h.tick as f64 / h.samples as f64).cos());
        h.offset[i] * w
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
    pub fn reference(&self) -> &ReferenceSamples {
        &self.reference
    }

    /// True when a base loop has its feedback zero still to take
    /// ([`BaseLoopParams::feedback_zero_samples`]): the caller holds the plant at rest with
    /// [`ClosedLoop::hold`] until it is taken, before the first sample of the test.
    pub fn zero_pending(&self) -> bool {
        self.base.iter().any(BaseLoop::zero_pending)
    }

    /// One controller period outside the test's time line, while the feedback zero is taken:
    /// every base loop observes its measurement and holds its table at the running mean of the
    /// zero ([`BaseLoop::hold`]); the sync law, the tracking chains and the reference are not
    /// stepped.
    pub fn hold(&mut self, measurements: &[TableMeasurement], commands: &mut [TableCommand]) {
        for (i, (meas, command)) in measurements
            .iter()
            .zip(commands.iter_mut())
            .enumerate()
            .take(self.base.len())
        {
            self.base[i].observe(meas);
            self.states[i] = *self.base[i].dof_state();
            self.corrections[i] = DofVec::zeros();
            *command = self.base[i].hold(meas);
        }
    }

    /// One controller period at sample `k`: measurements of every table in, commands out.
    /// Past the end of the reference the last sample is held.
    pub fn tick(&mut self, k: usize, measurements: &[TableMeasurement], commands: &mut [TableCommand]) {
        let n = self.base.len();
        let last = self.reference.len() - 1;
        let r = self.reference.state(k.min(last));
        // This sample still goes into a base loop's feedback zero (taken at rest: no sync law).
        let zeroing = self.zero_pending();
        // Every table's state from this period's measurement first, so the sync law and the
        // tracking chain read the current sample (no tick of delay in their loops).
        for (i, meas) in measurements.iter().enumerate().take(n) {
            self.base[i].observe(meas);
            self.states[i] = *self.base[i].dof_state();
        }
        match &mut self.sync {
            // No sync law while a base loop takes its feedback zero at rest.
            Some(_) if zeroing => self.corrections.iter_mut().for_each(|c| *c = DofVec::zeros()),
            Some(sync) => {
                // Lengths match by construction.
                let _ = sync.step(&self.states, &mut self.corrections);
            }
            None => self.corrections.iter_mut().for_each(|c| *c = DofVec::zeros()),
        }
        if self.state_overridden && !self.override_sync {
            self.corrections.iter_mut().for_each(|c| *c = DofVec::zeros());
        }
        for i in 0..n.min(measurements.len()).min(commands.len()) {
            if self.state_overridden {
                // Shutdown after an interlock trip: the ramp state goes straight to the base
                // loop; no feed-forward inverse, no observer (both were built for the test
                // reference: the inverses differ between tables, and their states hold the
                // reference's past and, for the preview, its future).
                let loop_reference = self.override_state[i];
                self.tracked_reference[i] = loop_reference.pos;
                commands[i] = self.base[i].command(&loop_reference, &self.corrections[i], &measurements[i]);
                continue;
            }
            if self.overridden {
                // Ramp-down after an interlock trip: the override goes straight to the reference
                // generator and the base loop, with the sync correction still added.
                let pos = self.override_reference[i];
                self.tracked_reference[i] = pos;
                let loop_reference = self.generators[i].step(&pos);
                let correction = self.corrections[i] + self.handover_term(i, &(pos + self.corrections[i]));
                commands[i] = self.base[i].command(&loop_reference, &correction, &measurements[i]);
                continue;
            }
            let mut pos = r.pos;
            for (j, channel) in self.tracking[i].iter_mut().enumerate() {
                let Some(ch) = channel else { continue };
                let correction = self.corrections[i][j];
                let correction = if correction.is_finite() { correction } else { 0.0 };
                let y = self.states[i].pos[j]
                    - ch.correction_response
                        .as_mut()
                        .map_or(0.0, |g| g.step(correction));
                let now = ch.drive[k.min(last)];
                pos[j] = match &mut ch.inverse {
                    None => ch.observer.as_mut().map_or(now, |o| o.step((now, y))),
                    Some(Inverse::Causal(f)) => {
                        let v = ch.observer.as_mut().map_or(now, |o| o.step((now, y)));
                        f.step(v)
                    }
                    Some(Inverse::Preview(f, p)) => {
                        let ahead = ch.drive[(k + *p).min(last)];
                        let v = ch.observer.as_mut().map_or(ahead, |o| o.step((ahead, y)));
                        f.step(v)
                    }
                };
            }
            if self.table_sign[i] != 1.0 {
                pos *= self.table_sign[i];
            }
            if let Some(offsets) = &self.table_offset {
                let o = &offsets[i];
                pos += o[k.min(o.len() - 1)];
            }
            self.tracked_reference[i] = pos;
            let loop_reference = self.generators[i].step(&pos);
            if self.handover.is_none() {
                commands[i] = self.base[i].command(&loop_reference, &self.corrections[i], &measurements[i]);
            } else {
                let correction = self.corrections[i] + self.handover_term(i, &(pos + self.corrections[i]));
                commands[i] = self.base[i].command(&loop_reference, &correction, &measurements[i]);
            }
        }
        if let Some(h) = &mut self.handover {
            h.tick += 1;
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

    /// From the next tick on, drive every table's base loop with `reference` (one DOF state per
    /// table: the ramp-down's position, velocity and acceleration; extra or missing tables are
    /// ignored) instead of the tracking chain and the reference generator, with the sync
    /// correction when `sync` is true (zero otherwise): the interlock's shutdown, where every
    /// table gets the same trajectory. The position goes to the base loop as it is (no lead for
    /// the loop's lag: on the Loma Prieta shutdown of the README a lead of `1 / w_c` on the
    /// ramp velocity raised the sync error after the trip from 1.92 mm to 2.15 mm: it asks both
    /// tables for the same extra displacement, which the two loops, of different real flow
    /// gains, deliver differently). Call it every tick with the ramp's value. Allocation-free.
    pub fn override_state(&mut self, reference: &[DofState], sync: bool) {
        for (o, r) in self.override_state.iter_mut().zip(reference) {
            *o = *r;
        }
        self.override_sync = sync;
        self.state_overridden = true;
    }

    /// True once [`ClosedLoop::override_reference`] or [`ClosedLoop::override_state`] has been
    /// called (until `reset`).
    pub fn is_overridden(&self) -> bool {
        self.overridden || self.state_overridden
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
        self.handover = None;
        self.state_overridden = false;
        self.override_sync = true;
    }
}

fn build_tracking(
    setup: &TrackingSetup,
    n: usize,
    reference: &ReferenceSamples,
    period_s: f64,
) -> Result<Vec<[Option<TrackingChannel>; N_DOF]>, ClosedLoopError> {
    let band_limit = match setup.band_limit_hz {
        None => None,
        Some(f) => Some(
            Butterworth::design(
                BAND_LIMIT_ORDER,
                BandType::LowPass { cutoff_hz: f },
                1.0 / period_s,
            )
            .map_err(|e| ClosedLoopError::BandLimit(e.to_string()))?,
        ),
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut channels: [Option<TrackingChannel>; N_DOF] = Default::default();
        for j in 0..N_DOF {
            if !setup.tracked[j] || (setup.feedforward == FeedForward::None && setup.observer.is_none()) {
                continue;
            }
            let mut drive: Vec<f64> = match reference.pos_column(j) {
                Some(column) => column.to_vec(),
                None => vec![0.0; reference.len()],
            };
            if let Some(lp) = &band_limit {
                drive = sosfiltfilt(&lp.sections, &drive)
                    .map_err(|e| ClosedLoopError::BandLimit(e.to_string()))?;
            }
            let model = setup.models.get(i).and_then(|m| m[j].as_ref());
            let inverse_error = |source| ClosedLoopError::Inverse {
                table: i + 1,
                dof: j,
                source,
            };
            let (inverse, lag) = match setup.feedforward {
                FeedForward::None => (None, 0),
                form => {
                    let model = model.ok_or(ClosedLoopError::MissingModel { table: i + 1, dof: j })?;
                    let z = Zpetc::design(model).map_err(inverse_error)?;
                    if form == FeedForward::Causal {
                        let f = z.causal_inverse();
                        let lag = f.lag();
                        (Some(Inverse::Causal(f)), lag)
                    } else {
                        let mut f = match &setup.gain_compensation {
                            Some(gc) => z.compensated_preview_inverse(
                                &z.gain_compensation(gc).map_err(inverse_error)?,
                            ),
                            None => z.preview_inverse(),
                        };
                        let p = f.preview();
                        let first: Vec<f64> = (0..p).map(|k| drive[k.min(drive.len() - 1)]).collect();
                        f.prime(&first);
                        (Some(Inverse::Preview(f, p)), p)
                    }
                }
            };
            let observer = match setup.observer {
                None => None,
                Some(p) => {
                    let built = match setup.observer_model {
                        ObserverModel::AsPrinted => DisturbanceObserver::new(DobParams {
                            nominal_delay: 0,
                            ..p
                        }),
                        ObserverModel::DelayMatched => DisturbanceObserver::new(DobParams {
                            nominal_delay: lag + OBSERVER_MEASUREMENT_LAG,
                            ..p
                        }),
                    };
                    Some(built.map_err(|e| ClosedLoopError::Observer(e.to_string()))?)
                }
            };
            let correction_response = match &observer {
                None => None,
                Some(o) => Some(
                    CorrectionResponse::new(model, o.params().nominal_delay, period_s)
                        .map_err(|e| inverse_error(e.into()))?,
                ),
            };
            channels[j] = Some(TrackingChannel {
                inverse,
                observer,
                correction_response,
                drive,
            });
        }
        out.push(channels);
    }
    Ok(out)
}
