//! The five-step commissioning procedure of section 3, on a rig ([`super::rig`]: the simulated
//! plant, or a real one over the link).
//!
//! 1. **Synchronization gains**: taken from the controller parameter file (written by
//!    `tune-sync`) or the library defaults (Table 4's ASMC, [`SyncParams::paper_asmc`]); the
//!    caller passes the resulting [`SyncParams`].
//! 2. **Identify each table's closed loop** with the sync control on: the reference `r` of one DOF
//!    (others held at zero) is a band-limited random signal (+-1 mm, 0.1-100 Hz by default), and an
//!    ARX model (eq 20) from `r` to the *measured* DOF pose (what the controller sees, `H_h` times
//!    the LVDTs) is fitted by recursive least squares (eq 23) with batch least squares beside it.
//!    Default orders as the paper's eq 43: `na = 6`, `nb = 7`, delay 0 (6 zeros, 6 poles). Both
//!    fits are held to the DC gain `B(1)/A(1) = 1` by default ([`CommissionParams::dc_gain`]):
//!    the position loop settles where it is told.
//! 3. **Design the ZPETC inverses** (eqs 24-28) of the installed models.
//! 4. **Install them** into the parameter file ([`ControllerParamsFile::set_model`]).
//! 5. **Add the disturbance observer** (eq 37 with f_q = 48 Hz by default, Fig. 12).
//!
//! Identification works in mm on both sides (the model is dimensionless), after removing each
//! record's mean over the identification window (the ARX model of eq 20 has no constant term, and
//! the measured pose carries sensor offsets). The procedure identifies whatever loop it is given,
//! so it adapts to retuned base or sync loops.
//!
//! Beside the ARX fit, the report compares each model's frequency response with an independent
//! Welch H1 estimate ([`crate::analysis::frf`]) of the same record, and a verification run plays a
//! reference with the variants of [`tracking_variants`].
//!
//! On a rig that plays tests concurrently (identical simulated rigs), independent runs go at
//! once on the current rayon pool (the caller sizes it with `ThreadPool::install`): the
//! identification runs of the DOFs, the observer check's in-phase and anti-phase runs, the f_q
//! tuning runs and the verification variants. Every run is on its own rig and its signal from
//! its own seed, and the results are taken in the sequential order, so the report is the same
//! for any number of threads. On one rig (a real table) the same runs are played one after the
//! other in that order.
//!
//! Files: `identification` (steps 2-3), `observer_check` (step 5's check and choice of f_q),
//! `verification` (the tracking variants); the parameters, the report and the procedure here.

use nalgebra::Complex;
use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::frf::{FrfEstimate, welch_h1};
use crate::analysis::phase::wrap_deg;
use crate::control::base::BaseLoopParams;
use crate::control::dob::{DobParams, QFilterKind};
use crate::control::dof_state::DofState;
use crate::control::sync::SyncParams;
use crate::control::zpetc::{GainCompensationParams, Zpetc};
use crate::dsp::filter::{BandType, Butterworth, sosfilt};
use crate::dsp::tf::DiscreteTf;
use crate::ident::{
    ArxModel, ArxOrders, CovarianceReset, Rls, RlsParams, batch_least_squares, batch_least_squares_dc,
    fit_percent, rms,
};
use crate::signals::random::BandLimitedRandom;
use crate::types::{Dof, DofVec, N_DOF};

use super::params_file::ControllerParamsFile;
use super::recording::Recording;
use super::rig::{RigTest, TestRig, join_tests, map_tests};
use super::runner::{RunError, RunMetrics};
use super::scenario::FeedForward;
use crate::control::closed_loop::{
    ClosedLoopError, ClosedLoopSetup, OBSERVER_MEASUREMENT_LAG, ObserverModel, TrackingSetup,
};
use crate::control::reference_samples::ReferenceSamples;

/// Errors of the commissioning procedure, naming the field or the step.
mod identification;
mod observer_check;
mod verification;

pub use identification::*;
pub use observer_check::*;
pub use verification::*;

#[derive(Debug, thiserror::Error)]
pub enum CommissionError {
    #[error("commissioning parameter `{field}`: {reason}")]
    Param { field: &'static str, reason: String },
    #[error("step {step}: {reason}")]
    Step { step: usize, reason: String },
    #[error("closed loop: {0}")]
    ClosedLoop(#[from] ClosedLoopError),
    #[error("run: {0}")]
    Run(#[from] RunError),
}

fn param(field: &'static str, reason: impl ToString) -> CommissionError {
    CommissionError::Param {
        field,
        reason: reason.to_string(),
    }
}

fn step_err(step: usize, reason: impl ToString) -> CommissionError {
    CommissionError::Step {
        step,
        reason: reason.to_string(),
    }
}

/// Longest identification run, s.
pub const MAX_RUN_S: f64 = 3600.0;

/// The identification excitation (step 2): a band-limited random multisine on one DOF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Excitation {
    /// Peak |r|, m (rad for rotations).
    pub peak: f64,
    /// Lower band edge, Hz.
    pub f1_hz: f64,
    /// Upper band edge, Hz.
    pub f2_hz: f64,
    /// Length of the run, s.
    pub duration_s: f64,
    /// Start-up left out of the identification (and the fade-in of the signal), s.
    pub settle_s: f64,
    /// Seed of the random phases.
    pub seed: u64,
}

impl Excitation {
    /// The random signal of this excitation up to `f2_hz`, with seed `seed + seed_offset`
    /// (identification 0, observer check 1, observer tuning 2: independent records).
    fn signal(&self, f2_hz: f64, seed_offset: u64) -> BandLimitedRandom {
        BandLimitedRandom {
            f1: self.f1_hz,
            f2: f2_hz,
            peak: self.peak,
            seed: self.seed + seed_offset,
            fade_s: self.settle_s.min(0.5),
        }
    }
}

/// Which estimate is installed as the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelSource {
    /// Recursive least squares (eq 23), as the paper.
    #[default]
    Rls,
    /// Batch least squares.
    Batch,
}

/// Parameters of the procedure.
#[derive(Debug, Clone, PartialEq)]
pub struct CommissionParams {
    /// ARX orders and delay (eq 20).
    pub orders: ArxOrders,
    /// Identification excitation.
    pub excitation: Excitation,
    /// DOFs identified (those with a reference in the scenario; default z).
    pub dofs: Vec<Dof>,
    /// RLS forgetting factor lambda in (0, 1].
    pub forgetting: f64,
    /// RLS initial covariance `P(0) = alpha I` (data in mm).
    pub p0: f64,
    /// Which estimate is installed.
    pub install: ModelSource,
    /// Cut-off of a 4th-order Butterworth low-pass applied to both the reference and the
    /// measured pose before the ARX fits (None: no prefilter). Filtering both sides with the same
    /// filter leaves the relation `A y = B u` unchanged while removing the sensor noise above the
    /// band, which otherwise biases the equation-error (ARX) estimate.
    pub prefilter_hz: Option<f64>,
    /// DC gain `B(1) / A(1)` the ARX fits are held to (both RLS and batch; None: free fits).
    /// A position loop with integral action (or a feedback zero at DC) settles where it is told,
    /// so its true DC gain is 1; the free equation-error fit puts the gain where the record's
    /// low-frequency content and the noise leave it. With `A(1) = 1 + sum a_i`,
    /// `B(1) = sum b_j` the constraint is linear, `sum b_j - g sum a_i = g`, and is met exactly
    /// ([`batch_least_squares_dc`], [`Rls::model_with_dc_gain`]).
    pub dc_gain: Option<f64>,
    /// Q-filter frequency of the observer (eq 37), Hz.
    pub f_q_hz: f64,
    /// Segment length of the Welch H1 check of the models.
    pub frf_segment: usize,
    /// Highest frequency in the report's FRF table, Hz.
    pub frf_max_hz: f64,
    /// The report's FRF error summary covers 0 < f <= this, Hz.
    pub frf_check_hz: f64,
    /// Automatic choice of f_q from the measured observer loop ([`ObserverCheckParams`]);
    /// None: `f_q_hz` for every observer, unchecked.
    pub observer_check: Option<ObserverCheckParams>,
}

/// The observer-loop stability check of step 5 (ours, not in the paper).
///
/// The observer of table i sees the loop `u'_i -> y_i` behind its inverse; with the tables
/// coupled by the sync law that loop is a matrix `P(w)` (table j's tracked reference to table
/// i's measured DOF), measured here by two extra runs with the sync law on: the check
/// excitation on both tables in phase (`H_c = P_i1 + P_i2`) and in anti-phase
/// (`H_a = P_i1 - P_i2`), each a Welch H1. The return difference of the observer loops is
/// `I + L(w)`, `L = Q(w) (e^{-jw L_m T} P(w) F(w) - diag(e^{-jw(P_i+L_m)T}))` (F = diag of the
/// installed inverses, `P_i` their lags: the delay-matched nominal model of `closed_loop`;
/// `L_m` = [`OBSERVER_MEASUREMENT_LAG`] = 0, the observer reads the period's own measurement). As f_q -> 0,
/// `L -> 0`; raising f_q, the loop can only go unstable where `det(I + L)` crosses zero, so the
/// check keeps `min_w sigma_min(I + L) >= min_return_difference` for every candidate f_q up to
/// the chosen one (candidates scanned from the lowest up; the first failure stops the scan).
/// `sigma_min(I + L) >= m` bounds the SISO gain margin to `[1/(1+m), 1/(1-m)]` and the phase
/// margin to `2 asin(m/2)` (0.5: 0.67-2, 29 deg).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverCheckParams {
    /// Required `min sigma_min(I + L)` over the checked band.
    pub min_return_difference: f64,
    /// Candidate f_q, Hz, any order (the paper's 48 Hz is the highest by default).
    pub candidates_hz: Vec<f64>,
    /// Upper band edge of the check excitation (random, same peak as the identification), Hz;
    /// the check covers the FFT bins `0 < f <= band_hz`.
    pub band_hz: f64,
    /// Length of each check run, s.
    pub duration_s: f64,
    /// Among the candidates that meet the margin, choose by the tracking error of a tuning
    /// run: the highest f_q whose error is within `tuning_tolerance` of the smallest (the
    /// widest observer band that tracks as well; it rejects most of what the tuning run does
    /// not contain). False: the highest that meets the margin.
    pub choose_by_tracking: bool,
    /// Relative slack of that choice (0.03: within 3 % of the best).
    pub tuning_tolerance: f64,
    /// Upper band edge of the tuning run (random, the identification's peak and lower edge,
    /// its own seed), Hz: the band the tests track.
    pub tuning_band_hz: f64,
    /// Length of the tuning run, s (the identification's settle time left out).
    pub tuning_duration_s: f64,
}

impl ObserverCheckParams {
    /// Margin 0.5, f_q from 2 to 48 Hz, check band 0.1-400 Hz, 8 s runs; among the stable
    /// candidates the highest tracking a 0.1-30 Hz random over 4 s within 3 % of the best.
    pub fn defaults() -> Self {
        Self {
            min_return_difference: 0.5,
            candidates_hz: vec![
                2.0, 4.0, 6.0, 8.0, 12.0, 16.0, 20.0, 24.0, 28.0, 32.0, 36.0, 40.0, 44.0, 48.0,
            ],
            band_hz: 400.0,
            duration_s: 8.0,
            choose_by_tracking: true,
            tuning_tolerance: 0.03,
            tuning_band_hz: 30.0,
            tuning_duration_s: 4.0,
        }
    }
}

impl CommissionParams {
    /// The paper's procedure: +-1 mm 0.1-100 Hz random for 8 s (1 s left out), na = 6, nb = 7,
    /// delay 0, RLS with lambda = 1 and `P(0) = 1e6 I`, a 150 Hz prefilter, the DC gain fixed
    /// at 1 (ours: the position loop's), DOB with f_q = 48 Hz, model check below 30 Hz.
    pub fn paper() -> Self {
        Self {
            orders: ArxOrders {
                na: 6,
                nb: 7,
                delay: 0,
            },
            excitation: Excitation {
                peak: 1e-3,
                f1_hz: 0.1,
                f2_hz: 100.0,
                duration_s: 8.0,
                settle_s: 1.0,
                seed: 43,
            },
            dofs: vec![Dof::Z],
            forgetting: 1.0,
            p0: 1e6,
            install: ModelSource::Rls,
            prefilter_hz: Some(150.0),
            dc_gain: Some(1.0),
            f_q_hz: 48.0,
            frf_segment: 1024,
            frf_max_hz: 100.0,
            frf_check_hz: 30.0,
            observer_check: Some(ObserverCheckParams::defaults()),
        }
    }

    /// Check every field (the error names it).
    pub fn validate(&self, dt: f64) -> Result<(), CommissionError> {
        ArxOrders::try_new(self.orders.na, self.orders.nb, self.orders.delay)
            .map_err(|e| param("orders", e))?;
        let e = &self.excitation;
        if !(e.peak.is_finite() && e.peak > 0.0) {
            return Err(param("excitation.peak", "must be positive"));
        }
        if !(e.f1_hz.is_finite() && e.f1_hz > 0.0 && e.f2_hz > e.f1_hz && e.f2_hz < 0.5 / dt) {
            return Err(param("excitation.f2_hz", "need 0 < f1 < f2 < Nyquist"));
        }
        if !(e.settle_s.is_finite() && e.settle_s >= 0.0) {
            return Err(param("excitation.settle_s", "must be >= 0"));
        }
        if e.duration_s > MAX_RUN_S {
            return Err(param(
                "excitation.duration_s",
                format!("is longer than {MAX_RUN_S} s"),
            ));
        }
        let samples = ((e.duration_s - e.settle_s) / dt).floor();
        if !(e.duration_s.is_finite() && samples >= (4 * self.frf_segment.max(1)) as f64) {
            return Err(param(
                "excitation.duration_s",
                format!(
                    "leaves fewer than 4 FRF segments ({} samples) after settle_s",
                    4 * self.frf_segment
                ),
            ));
        }
        if self.dofs.is_empty() {
            return Err(param("dofs", "at least one DOF must be identified"));
        }
        RlsParams::try_new(self.orders, self.forgetting, self.p0, CovarianceReset::Never)
            .map_err(|e| param("rls", e))?;
        DobParams::try_new(self.f_q_hz, QFilterKind::Eq37, dt, 0).map_err(|e| param("f_q_hz", e))?;
        if let Some(f) = self.prefilter_hz
            && !(f.is_finite() && f > 0.0 && f < 0.5 / dt)
        {
            return Err(param(
                "prefilter_hz",
                "must be between 0 and the Nyquist frequency",
            ));
        }
        if let Some(g) = self.dc_gain
            && !(g.is_finite() && g.abs() <= crate::ident::MAX_DC_GAIN)
        {
            return Err(param("dc_gain", "must be finite, at most 1e6 in magnitude"));
        }
        if self.frf_segment < 16 {
            return Err(param("frf_segment", "must be at least 16 samples"));
        }
        if !(self.frf_max_hz > 0.0 && self.frf_check_hz > 0.0) {
            return Err(param("frf_max_hz", "must be positive"));
        }
        Ok(())
    }

    /// The observer of step 5 at controller period `dt` (Q of eq 37; `nominal_delay` 0 here: the
    /// closed loop sets the nominal model from the variant's `ObserverModel` and the inverse's lag).
    pub fn observer(&self, dt: f64) -> Result<DobParams, CommissionError> {
        DobParams::try_new(self.f_q_hz, QFilterKind::Eq37, dt, 0).map_err(|e| param("f_q_hz", e))
    }
}

/// One identified model in the report (coefficients in descending powers of z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// `[a_1 .. a_na]` of eq 20.
    pub a: Vec<f64>,
    /// `[b_0 .. b_(nb-1)]` of eq 20.
    pub b: Vec<f64>,
    pub num: Vec<f64>,
    pub den: Vec<f64>,
    /// Poles as `[re, im]`.
    pub poles: Vec<[f64; 2]>,
    /// Zeros as `[re, im]`.
    pub zeros: Vec<[f64; 2]>,
    /// DC gain `B(1) / A(1)` of this model (the fixed gain when the fit was constrained).
    pub dc_gain: f64,
    /// DC gain of the free (unconstrained) fit of the same record (= `dc_gain` when free).
    pub free_dc_gain: f64,
    /// Simulation fit (NRMSE, %) of the model driven by the recorded reference.
    pub fit_percent: f64,
    /// RMS one-step residual, mm.
    pub residual_rms: f64,
    /// All poles inside the unit circle.
    pub stable: bool,
}

/// One frequency of the model check: Welch H1 of the record beside the installed model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrfPoint {
    pub f_hz: f64,
    pub measured_mag: f64,
    pub measured_phase_deg: f64,
    pub coherence: f64,
    pub model_mag: f64,
    pub model_phase_deg: f64,
}

/// Step 2-3 result for one table and DOF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifiedModel {
    /// Table, from 1.
    pub table: usize,
    pub dof: Dof,
    /// Samples used.
    pub samples: usize,
    pub rls: ModelSummary,
    pub batch: ModelSummary,
    /// Which one was installed.
    pub installed: ModelSource,
    /// The DC gain both fits were held to (None: free fits).
    pub dc_gain_fixed: Option<f64>,
    /// Unstable zeros of the installed model (`|z| >= 1`), `[re, im]`.
    pub unstable_zeros: Vec<[f64; 2]>,
    /// p: number of unstable zeros.
    pub unstable_count: usize,
    /// Zeros of the installed model within [`NEAR_CIRCLE_TOLERANCE`] of the unit circle,
    /// `[re, im, f_hz]`: the inverse is sensitive there (for `|z| >= 1` eq 30's gain error has
    /// a notch at `f_hz`; for `|z| < 1` the inverse gets a lightly damped pole that rings); a
    /// warning in the report.
    pub near_circle_zeros: Vec<[f64; 3]>,
    /// Preview (= lag of the causal form) of the ZPETC inverse, samples.
    pub preview_samples: usize,
    /// Installed model vs Welch H1 at the FFT bins up to `frf_max_hz`.
    pub frf: Vec<FrfPoint>,
    /// Largest `|G_model - H1| / |H1|` over bins with 0 < f <= `frf_check_hz`.
    pub frf_max_relative_error: f64,
    /// Largest phase difference over the same bins, deg.
    pub frf_max_phase_error_deg: f64,
    /// Upper edge of the check band, Hz.
    pub frf_check_hz: f64,
}

/// One variant of the verification run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantResult {
    pub name: String,
    pub feedforward: FeedForward,
    pub dob: bool,
    /// Q-filter frequency of the observer, Hz (None without observer).
    pub f_q_hz: Option<f64>,
    pub metrics: RunMetrics,
}

/// The sync gains used (step 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyncUsed {
    /// Where they came from.
    pub source: String,
    /// Sync control on during identification and verification.
    pub on: bool,
    /// k_s, beta_s, eps, tau of the z DOF.
    pub k: f64,
    pub beta: f64,
    pub eps: f64,
    pub tau: f64,
}

/// What `commission` did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommissionReport {
    pub sync: SyncUsed,
    pub excitation: Excitation,
    pub na: usize,
    pub nb: usize,
    pub delay: usize,
    pub forgetting: f64,
    pub p0: f64,
    /// DC gain the fits were held to (None: free fits).
    pub dc_gain: Option<f64>,
    pub models: Vec<IdentifiedModel>,
    /// Observer Q filter (eq 37 reduced), Hz: the requested one (the check may lower it per form).
    pub f_q_hz: f64,
    /// The observer-loop stability check (None when not asked for).
    pub observer_check: Option<ObserverCheckReport>,
    /// Verification run on the given reference (empty when none was asked for).
    pub verification: Vec<VariantResult>,
}

/// The closed loop being commissioned: rig, base loops and sync law.
#[derive(Clone)]
pub struct CommissionTarget<'a> {
    /// Where the tests are played (the simulated plant, or a real rig over the link).
    pub rig: &'a dyn TestRig,
    /// Base-loop parameters, one per table.
    pub base: &'a [BaseLoopParams],
    /// Sync law (step 1); None identifies and runs without sync control.
    pub sync: Option<SyncParams>,
    /// Where the sync gains came from (for the report).
    pub sync_source: String,
}

/// Play one controller setup over the whole reference on `rig`; a test the interlock stopped
/// is an error (its result would be the ramp-down's).
pub fn play(
    rig: &dyn TestRig,
    setup: &ClosedLoopSetup,
    reference: impl Into<ReferenceSamples>,
    skip: usize,
) -> Result<(Recording, RunMetrics), CommissionError> {
    let reference = reference.into();
    let run = rig.play(RigTest::new(setup, &reference, skip))?;
    match run.trip {
        Some(trip) => Err(CommissionError::Run(RunError::Tripped(Box::new(trip)))),
        None => Ok((run.recording, run.metrics)),
    }
}

/// The five steps. Models are written into `file` (replacing earlier ones for the same table
/// and DOF); `verification` (reference, samples left out of the metrics) is played with the
/// tracking variants of [`tracking_variants`] when given.
pub fn commission(
    target: &CommissionTarget,
    params: &CommissionParams,
    file: &mut ControllerParamsFile,
    verification: Option<(&ReferenceSamples, usize)>,
) -> Result<(CommissionReport, Vec<IdentificationRecord>), CommissionError> {
    let dt = target.rig.period();
    params.validate(dt)?;
    if target.base.len() != target.rig.num_tables() {
        return Err(param(
            "base",
            format!(
                "{} base loops for {} tables",
                target.base.len(),
                target.rig.num_tables()
            ),
        ));
    }
    // Step 1: the sync law is the caller's (params file or Table 4).
    if let Some(s) = &target.sync {
        s.validate().map_err(|e| step_err(1, e))?;
    }
    let z = Dof::Z.index();
    let gains = target.sync.map(|s| (s.k[z], s.beta[z], s.eps[z], s.tau[z]));
    let mut models_out = Vec::new();
    let mut records = Vec::new();
    let mut table: Vec<[Option<DiscreteTf>; N_DOF]> =
        (0..target.rig.num_tables()).map(|_| Default::default()).collect();
    let mut tracked = [false; N_DOF];
    // Step 2: one identification run per DOF with sync on (independent runs, all at once).
    let runs = map_tests(target.rig, &params.dofs, |&dof| {
        identification_run(target, params, dof)
    });
    for (&dof, record) in params.dofs.iter().zip(runs) {
        let record = record?;
        // Steps 2-3: fit and inverse design of each table's record (independent, all at once);
        // step 4: install, in table order.
        let fits: Vec<_> = (0..table.len())
            .into_par_iter()
            .map(|t| identify(&record, t, params))
            .collect();
        for (t, (row, fit)) in table.iter_mut().zip(fits).enumerate() {
            let (model, tf) = fit?;
            file.set_model(t + 1, dof, &tf, Some(model_fit(&model)));
            row[dof.index()] = Some(tf);
            models_out.push(model);
        }
        tracked[dof.index()] = true;
        records.push(record);
    }
    // Step 5: the observer (its parameters go with the variant; verification uses them).
    let observer = params.observer(dt)?;
    let dofs: Vec<Dof> = params.dofs.clone();
    let observer_check = match &params.observer_check {
        Some(c) => Some(check_observer(target, params, c, &table, &dofs)?),
        None => None,
    };
    // Per form, the lowest f_q chosen over the DOFs (None if any DOF has none).
    let chosen = |form: FeedForward| -> Option<DobParams> {
        let Some(rep) = &observer_check else {
            return Some(observer);
        };
        let mut f_q = f64::INFINITY;
        for f in rep.forms.iter().filter(|f| f.feedforward == form) {
            f_q = f_q.min(f.chosen_f_q_hz?);
        }
        Some(DobParams {
            f_q_hz: f_q.min(params.f_q_hz),
            ..observer
        })
    };
    let observers = [chosen(FeedForward::Causal), chosen(FeedForward::Preview)];
    // Saved so that `run` uses the checked f_q (scenario `f_q_hz` absent).
    file.observer = crate::experiment::params_file::ObserverSection {
        checked: observer_check.is_some(),
        causal_f_q_hz: observers[0].map(|o| o.f_q_hz),
        preview_f_q_hz: observers[1].map(|o| o.f_q_hz),
    };
    let verification = match verification {
        Some((reference, skip)) => {
            verify_with_observers(target, &table, tracked, observers, reference, skip)?
        }
        None => Vec::new(),
    };
    let report = CommissionReport {
        sync: SyncUsed {
            source: target.sync_source.clone(),
            on: gains.is_some(),
            k: gains.map_or(0.0, |g| g.0),
            beta: gains.map_or(0.0, |g| g.1),
            eps: gains.map_or(0.0, |g| g.2),
            tau: gains.map_or(0.0, |g| g.3),
        },
        excitation: params.excitation,
        na: params.orders.na,
        nb: params.orders.nb,
        delay: params.orders.delay,
        forgetting: params.forgetting,
        p0: params.p0,
        dc_gain: params.dc_gain,
        models: models_out,
        f_q_hz: params.f_q_hz,
        observer_check,
        verification,
    };
    Ok((report, records))
}

fn model_fit(m: &IdentifiedModel) -> f64 {
    match m.installed {
        ModelSource::Rls => m.rls.fit_percent,
        ModelSource::Batch => m.batch.fit_percent,
    }
}
