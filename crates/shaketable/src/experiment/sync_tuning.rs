//! Tuning the synchronization law (paper section 4.2, Table 4) on a rig (the simulated plant
//! or a real one over the link: [`super::rig`]).
//!
//! The paper tunes SMC and ASMC by hand: "the parameters are adjusted from zero, each one raised
//! until the synchronization error stops falling". Two routines here, both on short closed-loop
//! runs of the full Fig. 9 controller (built by [`setup_for`], run by [`runner::run`], exactly as
//! `shaketable run` does):
//!
//! * [`tune_manual`]: that procedure, automated. Gains start at zero; each parameter in turn (k,
//!   beta, then eps and tau for the ASMC, then lambda, then the surface filter's corner, the
//!   last two also downwards) is raised geometrically while the cost
//!   keeps falling, and left at its best value.
//! * [`tune_optimize`]: Nelder-Mead in log-gain space (tau through a logit), started from the
//!   manual result, on the same cost.
//!
//! ## Cost and stability
//! The cost of a gain set is the RMS synchronization error `q2 - q1` (true poses, the DOFs that
//! have a reference; all translations when none has) after `skip` samples, multiplied by
//! `1 + penalty`. A gain set is **rejected** (cost = [`REJECTED_COST`]) when the run diverges: a
//! plant error, a non-finite pose, or a sync error above [`DIVERGENCE_FACTOR`] times the one
//! without sync control. The penalty is the sum of:
//!
//! * valve saturation: 100 x the fraction of (sample, valve) pairs at |command| >= 0.999 above
//!   [`SATURATION_ALLOWANCE`] (persistent saturation, not a single peak);
//! * chattering of the sync correction: its high-frequency RMS, measured as the RMS of the
//!   second difference `(u[k] - 2 u[k-1] + u[k-2]) / 4` (gain `sin^2(w T/2)`: 1 at Nyquist,
//!   0.0089 at 30 Hz, so the reference band hardly counts), above [`CHATTER_LIMIT`] (m), as
//!   `max(0, hf / limit - 1)`;
//! * tracking: `10 max(0, e / e_0 - (1 + TRACKING_ALLOWANCE))` with `e` the mean tracking RMS of
//!   the tables and `e_0` the one without sync control (synchronizing must not buy itself with
//!   worse tracking).
//! * robustness (stability margin): every candidate also plays a **broadband probe**, random
//!   +-1 mm 0.1-100 Hz on the scored DOFs for [`PROBE_DURATION_S`] (the Fig. 21 test signal),
//!   and pays `PROBE_WEIGHT max(0, p / p_0 - 1)` with `p` its sync RMS and `p_0` the one
//!   without sync control. A law tuned only on the scenario's band can buy its in-band gain
//!   with a sensitivity peak just above it (measured: the optimum tuned on 0.1-30 Hz alone
//!   raised the 0.1-100 Hz sync RMS 0.040 -> 0.221 mm through a 32 Hz differential
//!   resonance, docs/sync-results.md); the probe makes the optimizer keep the synchronized
//!   pair no worse than the unsynchronized one on a broadband test.
//!
//! ## Parallel runs
//! On a rig that plays tests concurrently (identical simulated rigs), independent runs go at
//! once on the current rayon pool (the caller chooses its size with `ThreadPool::install`): the
//! scenario run and the probe of each evaluation, the optimizer's initial simplex and shrink
//! steps ([`minimize_batched`]), and the starts of [`asmc_fair_start`]. Each run is on its own
//! rig built from the experiment's parameters and seed, and the results are taken in the
//! sequential order, so gains, costs and evaluation counts are the same for any number of
//! threads. On one rig (a real table) the same runs are played one after the other in that
//! order. The manual procedure stays sequential: each raise depends on whether the one before
//! it helped.

use super::rig::{RigTest, SimulatedRig, TestRig, join_tests, map_tests};
use crate::control::dof_state::DofState;
use crate::control::reference_samples::ReferenceSamples;
use crate::control::sync::{DEFAULT_PERIOD, Switching, SyncParams};
use crate::dsp::nelder_mead::minimize_batched;
use crate::paper::table4::{PAPER_ASMC, PAPER_SMC};
use crate::plant::PlantParams;
use crate::types::{N_ACT, N_DOF};
use std::sync::Arc;

use crate::types::Dof;

use super::drive_check::DriveLimits;
use super::metrics::DofErrorStats;
use super::params_file::{ControllerParamsFile, SyncGains};
use super::recording::Recording;
use super::reference::{ReferenceError, SignalSource, assemble, build_reference, signal_trajectory};
use super::runner::{RunError, RunMetrics};
use super::scenario::{BaseSpec, ScenarioSpec, SignalSpec, SyncLaw, SyncSpec, TrackingSpec, VariantSpec};
use super::variant::{VariantError, resolve_sync, setup_for};
use crate::control::closed_loop::ClosedLoopError;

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
/// Length of the broadband robustness probe, s (its first second is left out).
pub const PROBE_DURATION_S: f64 = 3.0;
/// Band of the probe, Hz.
pub const PROBE_BAND_HZ: (f64, f64) = (0.1, 100.0);
/// Peak of the probe on each scored DOF, mm (mrad for rotations).
pub const PROBE_PEAK: f64 = 1.0;
/// Weight of the probe's worsening in the penalty.
pub const PROBE_WEIGHT: f64 = 10.0;
/// Seed of the probe's random phases (fixed: every candidate sees the same probe).
pub const PROBE_SEED: u64 = 2016;

/// Highest surface-filter corner the tuner tries, Hz.
pub const MAX_FILTER_HZ: f64 = 200.0;

/// Errors of the tuning routines.
#[derive(Debug, thiserror::Error)]
pub enum SyncTuningError {
    #[error("{0}")]
    Variant(#[from] VariantError),
    #[error("controller: {0}")]
    Controller(#[from] ClosedLoopError),
    #[error("run: {0}")]
    Run(#[from] RunError),
    #[error("the plant has {0} table(s): synchronization needs at least two")]
    TooFewTables(usize),
    #[error("law `none` has no gains to tune")]
    NothingToTune,
    #[error("scenario: {0}")]
    Scenario(String),
    #[error("{0}")]
    Reference(#[from] ReferenceError),
}

/// Plant parameters of a scenario ([`ScenarioSpec::plant_params`], no seed flag): the plant
/// `shaketable run` builds, so tune-sync tunes on the plant `run` runs.
pub fn scenario_plant(spec: &ScenarioSpec) -> Result<PlantParams, SyncTuningError> {
    spec.plant_params(false)
        .map_err(|e| SyncTuningError::Scenario(e.to_string()))
}

/// The reference of a scenario, `n` samples at `dt` on `plant` (record and drive files are
/// looked up in `sources` by DOF), checked against the table as a run checks it
/// ([`super::reference::build_reference`]).
pub fn scenario_reference(
    spec: &ScenarioSpec,
    plant: &PlantParams,
    n: usize,
    dt: f64,
    sources: &[(Dof, SignalSource)],
) -> Result<ReferenceSamples, SyncTuningError> {
    let limits = DriveLimits::new(plant, &spec.interlock.params(dt));
    Ok(build_reference(spec, n, dt, sources, &limits)?.reference)
}

/// The broadband robustness probe: random +-[`PROBE_PEAK`] over [`PROBE_BAND_HZ`] on each DOF
/// marked in `tracked` (all translations when none is), [`PROBE_DURATION_S`] long, fixed seed.
fn broadband_probe(tracked: &[bool; N_DOF], dt: f64) -> Result<Vec<DofState>, SyncTuningError> {
    let n = (PROBE_DURATION_S / dt).round() as usize;
    let spec = SignalSpec::Random {
        peak: PROBE_PEAK,
        f1_hz: PROBE_BAND_HZ.0,
        f2_hz: PROBE_BAND_HZ.1,
        seed: Some(PROBE_SEED),
        fade_s: 0.5,
    };
    let mut trajectories = Vec::new();
    for j in scored(tracked) {
        let dof = Dof::ALL[j];
        trajectories.push((dof, signal_trajectory(dof, &spec, n, dt, PROBE_SEED, None)?));
    }
    Ok(assemble(n, &trajectories))
}

/// The DOFs a run is scored on: those marked in `tracked`, all translations when none is.
fn scored(tracked: &[bool; N_DOF]) -> Vec<usize> {
    let d: Vec<usize> = (0..N_DOF).filter(|&j| tracked[j]).collect();
    if d.is_empty() { vec![0, 1, 2] } else { d }
}

/// The closed-loop experiment every gain set is judged on: rig, reference, base loop.
#[derive(Clone)]
pub struct SyncExperiment {
    rig: Arc<dyn TestRig + Send>,
    reference: ReferenceSamples,
    base: BaseSpec,
    tracking: TrackingSpec,
    params: ControllerParamsFile,
    tracked: [bool; N_DOF],
    skip: usize,
    /// The broadband robustness probe (see the module doc), same DOFs as the reference.
    probe: ReferenceSamples,
    /// Samples of the probe left out of its metric.
    probe_skip: usize,
}

/// What one closed-loop run measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SyncEvaluation {
    /// Sync error `q2 - q1` per DOF (rms, max), m / rad.
    pub sync: DofErrorStats,
    /// RMS sync error over the scored DOFs, m.
    pub sync_rms: f64,
    /// Largest |sync error| over the scored DOFs, m.
    pub sync_max: f64,
    /// Mean over tables of the RMS tracking error of the scored DOFs, m.
    pub tracking_rms: f64,
    /// Fraction of (sample, valve) pairs at the command limit.
    pub saturation_fraction: f64,
    /// High-frequency RMS of the sync correction (second difference / 4), m.
    pub correction_hf_rms: f64,
    /// True when the run diverged (rejected).
    pub diverged: bool,
    /// RMS sync error of the broadband robustness probe over the scored DOFs, m.
    pub probe_sync_rms: f64,
    /// The tuning cost (see the module doc).
    pub cost: f64,
}

/// The result of one tuning routine for one law.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SyncTuningResult {
    /// `smc` or `asmc`.
    pub law: SyncLaw,
    /// The tuned gains (every field set).
    pub gains: SyncGains,
    /// The run with the tuned gains.
    pub tuned: SyncEvaluation,
    /// Closed-loop runs used.
    pub evaluations: usize,
}

impl SyncExperiment {
    /// The experiment: `reference` (one state per controller period) played by the base loop
    /// `base` on `rig`; metrics leave out the first `skip` samples. `params` supplies anything
    /// else the variant needs (identified models when `tracking` uses feed-forward).
    pub fn new(
        rig: Arc<dyn TestRig + Send>,
        reference: impl Into<ReferenceSamples>,
        base: BaseSpec,
        tracking: TrackingSpec,
        params: ControllerParamsFile,
        skip: usize,
    ) -> Result<Self, SyncTuningError> {
        if rig.num_tables() < 2 {
            return Err(SyncTuningError::TooFewTables(rig.num_tables()));
        }
        let reference: ReferenceSamples = reference.into();
        if reference.is_empty() {
            return Err(ClosedLoopError::EmptyReference.into());
        }
        let mut tracked = [false; N_DOF];
        for (j, t) in tracked.iter_mut().enumerate() {
            *t = reference
                .pos_column(j)
                .is_some_and(|c| c.iter().any(|&x| x != 0.0));
        }
        let dt = rig.period();
        let probe = broadband_probe(&tracked, dt)?.into();
        Ok(Self {
            rig,
            reference,
            base,
            tracking,
            params,
            tracked,
            skip,
            probe,
            probe_skip: (1.0 / dt).round() as usize,
        })
    }

    /// The experiment of a scenario on its simulated plant (identical rigs, [`SimulatedRig`]):
    /// see [`SyncExperiment::from_scenario_on`].
    pub fn from_scenario(
        spec: &ScenarioSpec,
        params: ControllerParamsFile,
        duration_s: Option<f64>,
        sources: &[(Dof, SignalSource)],
    ) -> Result<Self, SyncTuningError> {
        let plant = scenario_plant(spec)?;
        let rig = SimulatedRig::new(plant).map_err(RunError::from)?;
        let limits = rig.params().clone();
        Self::from_scenario_on(Arc::new(rig), &limits, spec, params, duration_s, sources)
    }

    /// The experiment of a scenario on `rig`: its reference over `duration_s` (the scenario's
    /// when None, checked against the limits of `plant`, the scenario's plant), the base and
    /// tracking settings of its first variant, `settle_s` skipped.
    pub fn from_scenario_on(
        rig: Arc<dyn TestRig + Send>,
        plant: &PlantParams,
        spec: &ScenarioSpec,
        params: ControllerParamsFile,
        duration_s: Option<f64>,
        sources: &[(Dof, SignalSource)],
    ) -> Result<Self, SyncTuningError> {
        spec.validate()
            .map_err(|e| SyncTuningError::Scenario(e.to_string()))?;
        let dt = rig.period();
        let duration = duration_s.unwrap_or(spec.duration_s);
        if duration > super::scenario::MAX_DURATION_S {
            return Err(SyncTuningError::Scenario(format!(
                "duration {duration} s is longer than {} s",
                super::scenario::MAX_DURATION_S
            )));
        }
        if !(duration.is_finite() && duration > spec.settle_s) {
            return Err(SyncTuningError::Scenario(format!(
                "duration {duration} s must exceed settle_s = {} s",
                spec.settle_s
            )));
        }
        let n = (duration / dt).round() as usize;
        let reference = scenario_reference(spec, plant, n, dt, sources)?;
        let first = &spec.variants[0];
        let skip = (spec.settle_s / dt).round() as usize;
        Self::new(
            rig,
            reference,
            first.base.clone(),
            first.tracking.clone(),
            params,
            skip,
        )
    }

    /// DOFs with a reference (the ones scored; all translations when none).
    pub fn scored_dofs(&self) -> Vec<usize> {
        scored(&self.tracked)
    }

    /// Number of samples of a run.
    pub fn len(&self) -> usize {
        self.reference.len()
    }

    /// True when the reference is empty (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// The rig the experiment plays on.
    pub fn rig(&self) -> &dyn TestRig {
        &*self.rig
    }

    /// The variant with law `law` and the given inline gains.
    pub fn variant(&self, name: &str, sync: SyncSpec) -> VariantSpec {
        VariantSpec {
            name: name.to_string(),
            base: self.base.clone(),
            sync,
            tracking: self.tracking.clone(),
        }
    }

    /// Run a variant (gains: inline, then `params`, then Table 4) and return the recording.
    pub fn run_variant(
        &self,
        variant: &VariantSpec,
        params: &ControllerParamsFile,
    ) -> Result<(Recording, RunMetrics), SyncTuningError> {
        self.play(variant, params, &self.reference, self.skip)
    }

    fn play(
        &self,
        variant: &VariantSpec,
        params: &ControllerParamsFile,
        reference: &ReferenceSamples,
        skip: usize,
    ) -> Result<(Recording, RunMetrics), SyncTuningError> {
        let mut file = self.params.clone();
        file.sync = params.sync;
        let setup = setup_for(variant, &file, self.rig.tables(), self.tracked)?;
        let run = self.rig.play(RigTest::new(&setup, reference, skip))?;
        // A test the interlock stopped has diverged, as a plant that failed.
        if let Some(trip) = run.trip {
            return Err(SyncTuningError::Run(RunError::Tripped(Box::new(trip))));
        }
        Ok((run.recording, run.metrics))
    }

    /// RMS sync error of the broadband probe over the scored DOFs with this variant (infinite
    /// when the plant fails).
    fn probe_sync_rms(&self, variant: &VariantSpec) -> Result<f64, SyncTuningError> {
        match self.play(
            variant,
            &ControllerParamsFile::default(),
            &self.probe,
            self.probe_skip,
        ) {
            Ok((_, metrics)) => Ok(self.quadratic_mean(&metrics.sync.rms)),
            Err(SyncTuningError::Run(RunError::Plant(_) | RunError::Tripped(_))) => Ok(f64::INFINITY),
            Err(e) => Err(e),
        }
    }

    /// Root mean square over the scored DOFs.
    fn quadratic_mean(&self, v: &super::metrics::DofValues) -> f64 {
        let dofs = self.scored_dofs();
        (dofs.iter().map(|&j| v.get(j).powi(2)).sum::<f64>() / dofs.len() as f64).sqrt()
    }

    /// Run law `law` with `gains` (None: no sync control) and measure it. `baseline` is the
    /// no-sync evaluation the divergence and tracking checks compare with (None: this is it).
    pub fn evaluate(
        &self,
        law: SyncLaw,
        gains: &SyncGains,
        baseline: Option<&SyncEvaluation>,
    ) -> Result<SyncEvaluation, SyncTuningError> {
        let spec = SyncSpec { law, gains: *gains };
        let variant = self.variant("candidate", spec);
        // The scenario run and the broadband probe are independent (each builds its own plant
        // from the same parameters): both run at once. The probe's outcome, error included, is
        // dropped when the scenario run diverged, as if it had not been run.
        let (run, probe) = join_tests(
            self.rig(),
            || self.run_variant(&variant, &ControllerParamsFile::default()),
            || self.probe_sync_rms(&variant),
        );
        let mut eval = match run {
            Ok((rec, metrics)) => self.score(&rec, &metrics, baseline),
            // A plant that fails (e.g. pressures leave the model's range) has diverged.
            Err(SyncTuningError::Run(RunError::Plant(_) | RunError::Tripped(_))) => {
                return Ok(SyncEvaluation::rejected());
            }
            Err(e) => return Err(e),
        };
        if !eval.diverged {
            eval.probe_sync_rms = probe?;
            eval.diverged = !eval.probe_sync_rms.is_finite();
        }
        eval.cost = cost(&eval, baseline);
        Ok(eval)
    }

    fn score(
        &self,
        rec: &Recording,
        metrics: &RunMetrics,
        baseline: Option<&SyncEvaluation>,
    ) -> SyncEvaluation {
        let dofs = self.scored_dofs();
        let quad = |v: &super::metrics::DofValues| self.quadratic_mean(v);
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

    /// The no-sync run (the baseline of the checks).
    pub fn baseline(&self) -> Result<SyncEvaluation, SyncTuningError> {
        self.evaluate(SyncLaw::None, &SyncGains::default(), None)
    }
}

/// The tuning cost of an evaluation (module doc): `sync_rms (1 + penalty)`, the penalty summing
/// saturation, chattering and, against `baseline`, tracking and the broadband probe;
/// [`REJECTED_COST`] when it diverged.
fn cost(eval: &SyncEvaluation, baseline: Option<&SyncEvaluation>) -> f64 {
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
    fn rejected() -> Self {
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

/// Every field of the gains of `law` as the controller would use them: `gains` where set, Table
/// 4's reaching gains where not (the paper's tuning starts from them), the library's lambda,
/// boundary layer and filter.
pub fn resolved_gains(law: SyncLaw, gains: &SyncGains) -> Result<SyncGains, SyncTuningError> {
    let table_4 = match law {
        SyncLaw::None => return Err(SyncTuningError::NothingToTune),
        SyncLaw::Smc => PAPER_SMC,
        SyncLaw::Asmc => PAPER_ASMC,
    };
    let spec = VariantSpec {
        name: "gains".into(),
        base: BaseSpec::default(),
        sync: SyncSpec {
            law,
            gains: gains.or(SyncGains::table_4(table_4)),
        },
        tracking: TrackingSpec::default(),
    };
    let p: SyncParams = resolve_sync(
        &spec,
        &ControllerParamsFile::default(),
        DEFAULT_PERIOD,
        [false; N_DOF],
    )?
    .ok_or(SyncTuningError::NothingToTune)?;
    Ok(SyncGains {
        k: Some(p.k[0]),
        beta: Some(p.beta[0]),
        eps: Some(p.eps[0]),
        tau: Some(p.tau[0]),
        lambda: Some(p.lambda[0]),
        boundary_layer: match p.switching {
            Switching::BoundaryLayer { width } => Some(width),
            Switching::Sign => None,
        },
        filter_hz: p.filter.map(|f| f.corner_hz),
        integral_hz: (p.integral_hz[0] > 0.0).then_some(p.integral_hz[0]),
    })
}

/// The tunable parameters of a law, in the paper's order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Knob {
    K,
    Beta,
    Eps,
    Tau,
    Lambda,
    FilterHz,
}

fn knobs(law: SyncLaw) -> &'static [Knob] {
    match law {
        SyncLaw::Smc => &[Knob::K, Knob::Beta, Knob::Lambda, Knob::FilterHz],
        SyncLaw::Asmc => &[
            Knob::K,
            Knob::Beta,
            Knob::Eps,
            Knob::Tau,
            Knob::Lambda,
            Knob::FilterHz,
        ],
        SyncLaw::None => &[],
    }
}

fn get(g: &SyncGains, knob: Knob) -> f64 {
    match knob {
        Knob::K => g.k,
        Knob::Beta => g.beta,
        Knob::Eps => g.eps,
        Knob::Tau => g.tau,
        Knob::Lambda => g.lambda,
        Knob::FilterHz => g.filter_hz,
    }
    .unwrap_or(0.0)
}

fn set(g: &mut SyncGains, knob: Knob, v: f64) {
    let slot = match knob {
        Knob::K => &mut g.k,
        Knob::Beta => &mut g.beta,
        Knob::Eps => &mut g.eps,
        Knob::Tau => &mut g.tau,
        Knob::Lambda => &mut g.lambda,
        Knob::FilterHz => &mut g.filter_hz,
    };
    *slot = Some(v);
}

/// Settings of the tuning routines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TuningSettings {
    /// Factor each raise multiplies a gain by (manual procedure).
    pub raise_factor: f64,
    /// Raises tried per parameter at most (manual procedure).
    pub max_raises: usize,
    /// Closed-loop runs the optimizer may use.
    pub max_evaluations: usize,
}

impl Default for TuningSettings {
    fn default() -> Self {
        Self {
            raise_factor: 1.6,
            max_raises: 12,
            max_evaluations: 60,
        }
    }
}

/// First nonzero value tried when a gain is raised from zero.
fn first_value(knob: Knob) -> f64 {
    match knob {
        Knob::K => 0.05,
        Knob::Beta => 0.01,
        Knob::Eps => 0.05,
        Knob::Tau => 0.5,
        Knob::Lambda => crate::control::sync::DEFAULT_LAMBDA,
        Knob::FilterHz => crate::control::sync::DEFAULT_FILTER_CORNER_HZ,
    }
}

/// The paper's manual procedure, automated: all gains from zero (tau from 0.5, the middle of its
/// range, and lambda from the default 2 pi 20 Hz, since neither can be zero), each raised in turn
/// by `raise_factor` while the cost keeps falling. Tau and lambda are also tried downwards
/// (dividing) when the first raise does not help. `progress` gets the evaluation count.
pub fn tune_manual(
    exp: &SyncExperiment,
    law: SyncLaw,
    baseline: &SyncEvaluation,
    settings: &TuningSettings,
    progress: &mut dyn FnMut(usize),
) -> Result<SyncTuningResult, SyncTuningError> {
    if law == SyncLaw::None {
        return Err(SyncTuningError::NothingToTune);
    }
    let mut gains = SyncGains {
        k: Some(0.0),
        beta: Some(0.0),
        eps: Some(0.0),
        tau: Some(first_value(Knob::Tau)),
        lambda: Some(first_value(Knob::Lambda)),
        boundary_layer: None,
        filter_hz: Some(first_value(Knob::FilterHz)),
        integral_hz: None,
    };
    let mut evaluations = 0;
    let mut eval = |g: &SyncGains, n: &mut usize| -> Result<SyncEvaluation, SyncTuningError> {
        *n += 1;
        progress(*n);
        exp.evaluate(law, g, Some(baseline))
    };
    // With all gains zero the law is off: the baseline is the starting point.
    let mut best = eval(&gains, &mut evaluations)?;
    for &knob in knobs(law) {
        let bounded = knob == Knob::Tau;
        let directions: &[f64] = match knob {
            Knob::Tau | Knob::Lambda | Knob::FilterHz => &[1.0, -1.0],
            _ => &[1.0],
        };
        for &dir in directions {
            let mut improved_any = false;
            for _ in 0..settings.max_raises {
                let current = get(&gains, knob);
                let mut next = if current == 0.0 {
                    first_value(knob)
                } else if dir > 0.0 {
                    current * settings.raise_factor
                } else {
                    current / settings.raise_factor
                };
                if bounded {
                    // tau stays inside (0, 1): raise towards 1 by halving the gap.
                    next = if dir > 0.0 {
                        current + 0.5 * (1.0 - current)
                    } else {
                        0.5 * current
                    };
                }
                let mut trial = gains;
                set(&mut trial, knob, next);
                let e = eval(&trial, &mut evaluations)?;
                if e.cost < best.cost {
                    best = e;
                    gains = trial;
                    improved_any = true;
                } else {
                    break;
                }
            }
            if improved_any {
                break;
            }
        }
    }
    Ok(SyncTuningResult {
        law,
        gains: resolved_gains(law, &gains)?,
        tuned: best,
        evaluations,
    })
}

/// Tau of the adaptive starts built by [`asmc_start_from_smc`]: near 1, so both adaptive terms
/// of eq 19 grow only slightly faster than eq 17's away from the matching point.
pub const ASMC_START_TAU: f64 = 0.9;
/// Matching points |σ| tried by [`asmc_fair_start`] (σ in surface units, 1 mm; tuned SMCs
/// ran at |σ| rms 2.1 and 46 on the random scenario, depending on lambda).
pub const ASMC_START_SIGMAS: [f64; 5] = [10.0, 30.0, 100.0, 300.0, 1000.0];

/// SMC's gains mapped into eq 19 so that the adaptive law equals eq 17 at `|σ| = sigma0`, with
/// `tau` given: `eps = sigma0^(-1/tau)`, `k' = k / 2`, `beta' = beta / (1 + sigma0^tau / eps)`,
/// so that `k' (1 + eps sigma0^(1/tau)) = k` and `beta' (1 + sigma0^tau / eps) = beta` (lambda,
/// boundary layer and filter kept). Below sigma0 eq 19 is gentler than eq 17, above it stronger
/// (the adaptive law's purpose: faster reaching far from the surface).
///
/// The optimizer works in ln(eps), so it cannot leave eps = 0 (the classical law): this gives
/// it an adaptive start that behaves like SMC's optimum where the law operates.
pub fn asmc_start_from_smc(smc: &SyncGains, sigma0: f64, tau: f64) -> Result<SyncGains, SyncTuningError> {
    let g = resolved_gains(SyncLaw::Smc, smc)?;
    let eps = sigma0.powf(-1.0 / tau);
    Ok(SyncGains {
        k: g.k.map(|k| k / 2.0),
        beta: g.beta.map(|b| b / (1.0 + sigma0.powf(tau) / eps)),
        eps: Some(eps),
        tau: Some(tau),
        ..g
    })
}

/// The best adaptive (eps > 0) start: SMC's gains mapped by [`asmc_start_from_smc`] at each of
/// [`ASMC_START_SIGMAS`] (tau [`ASMC_START_TAU`]), each run once (all at once); the lowest
/// cost wins, the first in that order on a tie (`None` when every one was rejected).
pub fn asmc_fair_start(
    exp: &SyncExperiment,
    smc: &SyncGains,
    baseline: &SyncEvaluation,
) -> Result<Option<(SyncGains, SyncEvaluation)>, SyncTuningError> {
    let starts = ASMC_START_SIGMAS
        .iter()
        .map(|&sigma0| asmc_start_from_smc(smc, sigma0, ASMC_START_TAU))
        .collect::<Result<Vec<_>, _>>()?;
    // The runs are independent: all at once, then judged in the order of the matching points.
    let runs = map_tests(exp.rig(), &starts, |g| {
        exp.evaluate(SyncLaw::Asmc, g, Some(baseline))
    });
    let mut best: Option<(SyncGains, SyncEvaluation)> = None;
    for (g, e) in starts.into_iter().zip(runs) {
        let e = e?;
        if e.cost < REJECTED_COST && best.as_ref().is_none_or(|b| e.cost < b.1.cost) {
            best = Some((g, e));
        }
    }
    Ok(best)
}

/// Map between gains and the optimizer's unconstrained coordinates: ln of k, beta, eps, lambda;
/// logit of tau.
fn to_coords(law: SyncLaw, g: &SyncGains) -> Vec<f64> {
    knobs(law)
        .iter()
        .map(|&knob| {
            let v = get(g, knob);
            match knob {
                Knob::Tau => (v / (1.0 - v)).ln(),
                // eps = 0 (the manual search left the adaptive law off) starts at 1, where eq 19
                // is close to the classical law for |σ| < 1 (a small eps would blow the switching
                // term beta |σ|^tau / eps up).
                Knob::Eps if v == 0.0 => 0.0,
                // A zero gain (switched off by the manual search) starts from a small value.
                _ => v.max(first_value(knob) * 0.1).ln(),
            }
        })
        .collect()
}

fn from_coords(law: SyncLaw, base: &SyncGains, x: &[f64]) -> SyncGains {
    let mut g = *base;
    for (&knob, &c) in knobs(law).iter().zip(x) {
        let v = match knob {
            Knob::Tau => 1.0 / (1.0 + (-c).exp()),
            // The filter corner stays well below Nyquist (the filter validates it).
            Knob::FilterHz => c.exp().min(MAX_FILTER_HZ),
            _ => c.exp(),
        };
        set(&mut g, knob, v);
    }
    g
}

/// Nelder-Mead in log-gain space from `start` (e.g. the manual result), at most
/// `settings.max_evaluations` runs. Rejected gain sets cost [`REJECTED_COST`], so the simplex
/// moves away from unstable regions. The start, the initial simplex and each shrink step are
/// evaluated in parallel (module doc, "Parallel runs"); `progress` gets the evaluation count.
pub fn tune_optimize(
    exp: &SyncExperiment,
    law: SyncLaw,
    start: &SyncGains,
    baseline: &SyncEvaluation,
    settings: &TuningSettings,
    progress: &mut dyn FnMut(usize),
) -> Result<SyncTuningResult, SyncTuningError> {
    if law == SyncLaw::None {
        return Err(SyncTuningError::NothingToTune);
    }
    let start = resolved_gains(law, start)?;
    let x0 = to_coords(law, &start);
    let mut error = None;
    let mut evaluations = 0;
    let mut best: Option<(f64, SyncEvaluation, SyncGains)> = None;
    // The start itself is a candidate (the optimizer never returns worse than it was given):
    // it is evaluated first, with the initial simplex.
    let mut with_start = true;
    // Each batch of the optimizer (initial simplex, shrink step) is a set of independent runs:
    // they run at once and are then taken in the optimizer's order, so the accepted points,
    // the best one and the first error are those of a sequential evaluation.
    let mut f = |xs: &[Vec<f64>]| -> Vec<f64> {
        let mut candidates: Vec<SyncGains> = Vec::with_capacity(xs.len() + 1);
        let start_in_batch = std::mem::take(&mut with_start);
        if start_in_batch {
            candidates.push(start);
        }
        candidates.extend(xs.iter().map(|x| from_coords(law, &start, x)));
        let runs = map_tests(exp.rig(), &candidates, |g| exp.evaluate(law, g, Some(baseline)));
        let mut costs = Vec::with_capacity(xs.len());
        for (i, (g, run)) in candidates.into_iter().zip(runs).enumerate() {
            let is_start = start_in_batch && i == 0;
            if !is_start {
                progress(evaluations + 1);
            }
            evaluations += 1;
            let c = match run {
                Ok(e) => {
                    let c = e.cost;
                    if best.as_ref().is_none_or(|b| c < b.0) {
                        best = Some((c, e, g));
                    }
                    c
                }
                Err(err) => {
                    error.get_or_insert(err);
                    REJECTED_COST
                }
            };
            if !is_start {
                costs.push(c);
            }
        }
        costs
    };
    // Initial simplex: each gain x1.5 (tau: logit + 0.5).
    let step = vec![0.4; x0.len()];
    minimize_batched(&mut f, &x0, &step, settings.max_evaluations, 1e-4);
    if let Some(e) = error {
        return Err(e);
    }
    let (_, tuned, gains) = best.ok_or(SyncTuningError::NothingToTune)?;
    Ok(SyncTuningResult {
        law,
        gains: resolved_gains(law, &gains)?,
        tuned,
        evaluations,
    })
}

/// Store tuned gains in the parameter file (`[sync.smc]` / `[sync.asmc]`).
pub fn store(file: &mut ControllerParamsFile, result: &SyncTuningResult) {
    match result.law {
        SyncLaw::Smc => file.sync.smc = Some(result.gains),
        SyncLaw::Asmc => file.sync.asmc = Some(result.gains),
        SyncLaw::None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asmc_start_equals_the_classical_law_at_the_matching_point() {
        use crate::control::sync::{ReachingGains, Switching, reaching_terms};
        let smc = SyncGains {
            k: Some(0.0056),
            beta: Some(0.0128),
            eps: Some(0.0),
            tau: Some(0.0),
            lambda: Some(0.67),
            boundary_layer: Some(0.1),
            filter_hz: Some(5.4),
            integral_hz: None,
        };
        let a = asmc_start_from_smc(&smc, 100.0, 0.9).unwrap();
        let gains = |g: &SyncGains| ReachingGains {
            k: g.k.unwrap(),
            beta: g.beta.unwrap(),
            eps: g.eps.unwrap(),
            tau: g.tau.unwrap(),
        };
        let law = Switching::BoundaryLayer { width: 0.1 };
        // Eq 17 by hand at σ = 100: k σ + beta sat(σ / 0.1) = 0.56 + 0.0128.
        let classical = 0.0056 * 100.0 + 0.0128;
        for sigma in [100.0, -100.0] {
            let t = reaching_terms(&gains(&a), law, sigma);
            assert!((t.exponential + t.switching - classical * f64::signum(sigma)).abs() < 1e-12);
        }
        // eps = 100^(-1/0.9) (closed form); below the matching point eq 19 is gentler, above stronger.
        assert!((a.eps.unwrap() - 100f64.powf(-1.0 / 0.9)).abs() < 1e-15);
        let at = |g: &SyncGains, s: f64| {
            let t = reaching_terms(&gains(g), law, s);
            t.exponential + t.switching
        };
        assert!(at(&a, 10.0) < at(&smc, 10.0));
        assert!(at(&a, 1000.0) > at(&smc, 1000.0));
        assert_eq!((a.lambda, a.filter_hz), (smc.lambda, smc.filter_hz));
    }

    #[test]
    fn coordinates_round_trip() {
        let g = SyncGains {
            k: Some(8.6),
            beta: Some(1.2),
            eps: Some(4.0),
            tau: Some(0.6),
            lambda: Some(125.0),
            boundary_layer: Some(0.1),
            filter_hz: Some(7.0),
            integral_hz: None,
        };
        let back = from_coords(SyncLaw::Asmc, &g, &to_coords(SyncLaw::Asmc, &g));
        for knob in knobs(SyncLaw::Asmc) {
            assert!((get(&back, *knob) - get(&g, *knob)).abs() < 1e-12);
        }
    }
}
