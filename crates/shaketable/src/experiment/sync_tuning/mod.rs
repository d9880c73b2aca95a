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

use std::sync::Arc;

use crate::control::closed_loop::ClosedLoopError;
use crate::control::dof_state::DofState;
use crate::control::reference_samples::ReferenceSamples;
use crate::types::{Dof, N_DOF};

use super::metrics::DofErrorStats;
use super::params_file::{ControllerParamsFile, SyncGains};
use super::recording::Recording;
use super::reference::{ReferenceError, assemble, signal_trajectory};
use super::rig::{RigTest, SimulatedRig, TestRig, join_tests};
use super::runner::{RunError, RunMetrics};
use super::scenario::{BaseSpec, ResolvedScenario, SignalSpec, SyncLaw, TrackingSpec, VariantSpec};
use super::variant::{VariantError, setup_for};

mod cost;
mod knobs;
mod manual;
mod optimize;

pub use cost::{
    CHATTER_LIMIT, DIVERGENCE_FACTOR, PROBE_WEIGHT, REJECTED_COST, SATURATION_ALLOWANCE, TRACKING_ALLOWANCE,
};
pub use knobs::{MAX_FILTER_HZ, TuningSettings, resolved_gains};
pub use manual::tune_manual;
pub use optimize::{ASMC_START_SIGMAS, ASMC_START_TAU, asmc_fair_start, asmc_start_from_smc, tune_optimize};

/// Length of the broadband robustness probe, s (its first second is left out).
pub const PROBE_DURATION_S: f64 = 3.0;
/// Band of the probe, Hz.
pub const PROBE_BAND_HZ: (f64, f64) = (0.1, 100.0);
/// Peak of the probe on each scored DOF, mm (mrad for rotations).
pub const PROBE_PEAK: f64 = 1.0;
/// Seed of the probe's random phases (fixed: every candidate sees the same probe).
pub const PROBE_SEED: u64 = 2016;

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
    #[error("the scenario has no variant")]
    NoVariant,
    #[error("{0}")]
    Reference(#[from] ReferenceError),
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

    /// The experiment of a resolved scenario on its simulated plant (identical rigs,
    /// [`SimulatedRig`]): see [`SyncExperiment::from_resolved`].
    pub fn on_simulated_plant(scn: &ResolvedScenario) -> Result<Self, SyncTuningError> {
        let rig = SimulatedRig::new(scn.plant.clone()).map_err(RunError::from)?;
        Self::from_resolved(Arc::new(rig), scn)
    }

    /// The experiment of a resolved scenario on `rig`: its reference (over its `duration_s`,
    /// checked against its plant's limits when it was resolved), the base and tracking settings
    /// of its first variant, its parameter file, its settle samples skipped.
    pub fn from_resolved(
        rig: Arc<dyn TestRig + Send>,
        scn: &ResolvedScenario,
    ) -> Result<Self, SyncTuningError> {
        let first = scn.spec.variants.first().ok_or(SyncTuningError::NoVariant)?;
        Self::new(
            rig,
            scn.reference.clone(),
            first.base.clone(),
            first.tracking.clone(),
            scn.params.clone(),
            scn.skip,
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
    pub fn variant(&self, name: &str, sync: SyncGains) -> VariantSpec {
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
        let spec = SyncGains { law, ..*gains };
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
        eval.cost = cost::cost(&eval, baseline);
        Ok(eval)
    }

    /// The no-sync run (the baseline of the checks).
    pub fn baseline(&self) -> Result<SyncEvaluation, SyncTuningError> {
        self.evaluate(SyncLaw::None, &SyncGains::default(), None)
    }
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
mod tests;
