//! The five-step commissioning procedure of section 3, on the simulated plant.
//!
//! 1. **Synchronization gains**: taken from the controller parameter file (written by
//!    `tune-sync`) or the library defaults (Table 4's ASMC, [`SyncParams::paper_asmc`]); the
//!    caller passes the resulting [`SyncParams`].
//! 2. **Identify each table's closed loop** with the sync control on: the reference `r` of one DOF
//!    (others held at zero) is a band-limited random signal (+-1 mm, 0.1-100 Hz by default), and an
//!    ARX model (eq 20) from `r` to the *measured* DOF pose (what the controller sees, `H_h` times
//!    the LVDTs) is fitted by recursive least squares (eq 23) with batch least squares beside it.
//!    Default orders as the paper's eq 43: `na = 6`, `nb = 7`, delay 0 (6 zeros, 6 poles).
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
//! Independent runs go at once on the current rayon pool (the caller sizes it with
//! `ThreadPool::install`): the identification runs of the DOFs, the observer check's in-phase and
//! anti-phase runs, the f_q tuning runs and the verification variants. Every run builds its
//! plant from the same parameters and its signal from its own seed, and the results are taken
//! in the sequential order, so the report is the same for any number of threads.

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
    ArxModel, ArxOrders, CovarianceReset, Rls, RlsParams, batch_least_squares, fit_percent, rms,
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
    /// delay 0, RLS with lambda = 1 and `P(0) = 1e6 I`, a 150 Hz prefilter, DOB with f_q = 48 Hz, model check below
    /// 30 Hz.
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
    pub dc_gain: f64,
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

/// A recorded identification run of one DOF: reference and measured pose per table, mm,
/// mean removed, the settle time left out.
#[derive(Debug, Clone)]
pub struct IdentificationRecord {
    pub dof: Dof,
    pub dt: f64,
    /// Reference, mm (or mrad).
    pub input: Vec<f64>,
    /// Measured pose per table, mm (or mrad).
    pub outputs: Vec<Vec<f64>>,
}

/// Step 2's experiment: play the excitation on `dof` with the sync loop on, no feed-forward.
pub fn identification_run(
    target: &CommissionTarget,
    params: &CommissionParams,
    dof: Dof,
) -> Result<IdentificationRecord, CommissionError> {
    let dt = target.rig.period();
    params.validate(dt)?;
    let e = &params.excitation;
    let n = (e.duration_s / dt).round() as usize;
    let skip = (e.settle_s / dt).round() as usize;
    let traj = e
        .signal(e.f2_hz, 0)
        .trajectory(n, dt)
        .map_err(|err| step_err(2, err))?;
    let j = dof.index();
    let reference: Vec<DofState> = (0..n)
        .map(|k| {
            let mut s = DofState::at_rest(DofVec::zeros());
            s.pos[j] = traj.pos[k];
            s.vel[j] = traj.vel[k];
            s.acc[j] = traj.acc[k];
            s
        })
        .collect();
    let setup = ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup::default(),
        ts: dt,
    };
    let (rec, _) = play(target.rig, &setup, reference, 0)?;
    let scale = 1e3; // m -> mm, rad -> mrad
    let centred = |v: Vec<f64>| {
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.into_iter().map(|x| (x - mean) * scale).collect::<Vec<f64>>()
    };
    let input = centred(rec.reference[skip..].iter().map(|r| r[j]).collect());
    let outputs = rec
        .tables
        .iter()
        .map(|t| centred(t.measured[skip..].iter().map(|q| q[j]).collect()))
        .collect();
    Ok(IdentificationRecord {
        dof,
        dt,
        input,
        outputs,
    })
}

/// Relative distance `||z| - 1|` below which a model zero counts as on the unit circle.
pub const NEAR_CIRCLE_TOLERANCE: f64 = 0.01;

/// The zeros with `||z| - 1| < NEAR_CIRCLE_TOLERANCE`, as `[re, im, f_hz]` (f = arg z / (2 pi dt)).
fn near_circle_zeros<'a>(zeros: impl Iterator<Item = &'a Complex<f64>>, dt: f64) -> Vec<[f64; 3]> {
    zeros
        .filter(|z| (z.norm() - 1.0).abs() < NEAR_CIRCLE_TOLERANCE)
        .map(|z| [z.re, z.im, z.arg().abs() / (2.0 * std::f64::consts::PI * dt)])
        .collect()
}

fn roots(v: &[Complex<f64>]) -> Vec<[f64; 2]> {
    v.iter().map(|z| [z.re, z.im]).collect()
}

fn summarize(
    model: &ArxModel,
    u: &[f64],
    y: &[f64],
    dt: f64,
) -> Result<(ModelSummary, DiscreteTf), CommissionError> {
    let tf = model.to_tf(dt).map_err(|e| step_err(2, e))?;
    let sim = model.simulate(u);
    let pred = model.predict(u, y);
    let start = model.orders().start();
    let resid: Vec<f64> = y[start..]
        .iter()
        .zip(&pred[start..])
        .map(|(a, b)| a - b)
        .collect();
    let poles = tf.poles();
    let summary = ModelSummary {
        a: model.a.clone(),
        b: model.b.clone(),
        num: tf.num.coeffs().to_vec(),
        den: tf.den.coeffs().to_vec(),
        stable: poles.iter().all(|p| p.norm() < 1.0),
        poles: roots(&poles),
        zeros: roots(&tf.zeros()),
        dc_gain: tf.dc_gain(),
        fit_percent: fit_percent(y, &sim),
        residual_rms: rms(&resid),
    };
    Ok((summary, tf))
}

/// Compare a model with a Welch H1 estimate: the points up to `max_hz` and the largest relative
/// magnitude error and phase error (deg) over `0 < f <= check_hz`.
pub fn compare_frf(
    model: &DiscreteTf,
    est: &FrfEstimate,
    max_hz: f64,
    check_hz: f64,
) -> (Vec<FrfPoint>, f64, f64) {
    let mut points = Vec::new();
    let (mut rel, mut phase) = (0.0_f64, 0.0_f64);
    for (k, &f) in est.freq_hz.iter().enumerate() {
        if f <= 0.0 || f > max_hz {
            continue;
        }
        let g = model.freq_response(f);
        let h = Complex::new(est.h[k].re, est.h[k].im);
        if f <= check_hz {
            rel = rel.max((g - h).norm() / h.norm());
            phase = phase.max(wrap_deg((g / h).arg().to_degrees()).abs());
        }
        points.push(FrfPoint {
            f_hz: f,
            measured_mag: h.norm(),
            measured_phase_deg: h.arg().to_degrees(),
            coherence: est.coherence[k],
            model_mag: g.norm(),
            model_phase_deg: g.arg().to_degrees(),
        });
    }
    (points, rel, phase)
}

/// Steps 2-3 for one table's record: RLS and batch fits, inverse design, FRF check.
pub fn identify(
    record: &IdentificationRecord,
    table: usize,
    params: &CommissionParams,
) -> Result<(IdentifiedModel, DiscreteTf), CommissionError> {
    let raw_y = record
        .outputs
        .get(table)
        .ok_or_else(|| step_err(2, format!("no record of table {}", table + 1)))?;
    let (u, y) = match params.prefilter_hz {
        None => (record.input.clone(), raw_y.clone()),
        Some(f) => {
            let lp = Butterworth::design(4, BandType::LowPass { cutoff_hz: f }, 1.0 / record.dt)
                .map_err(|e| param("prefilter_hz", e))?;
            (sosfilt(&lp.sections, &record.input), sosfilt(&lp.sections, raw_y))
        }
    };
    let (u, y) = (&u[..], &y[..]);
    let rls_params = RlsParams::try_new(
        params.orders,
        params.forgetting,
        params.p0,
        CovarianceReset::Never,
    )
    .map_err(|e| param("rls", e))?;
    let rls_model = Rls::fit(rls_params, u, y).map_err(|e| step_err(2, e))?;
    let batch_model = batch_least_squares(params.orders, u, y).map_err(|e| step_err(2, e))?;
    let (rls, rls_tf) = summarize(&rls_model, u, y, record.dt)?;
    let (batch, batch_tf) = summarize(&batch_model, u, y, record.dt)?;
    let tf = match params.install {
        ModelSource::Rls => rls_tf,
        ModelSource::Batch => batch_tf,
    };
    let z = Zpetc::design(&tf)
        .map_err(|e| step_err(3, format!("table {} {}: {e}", table + 1, record.dof.name())))?;
    // The check uses the raw record: Welch H1 needs no prefilter (noise on y averages out).
    let est =
        welch_h1(&record.input, raw_y, 1.0 / record.dt, params.frf_segment).map_err(|e| step_err(2, e))?;
    let (frf, rel, phase) = compare_frf(&tf, &est, params.frf_max_hz, params.frf_check_hz);
    let model = IdentifiedModel {
        table: table + 1,
        dof: record.dof,
        samples: u.len(),
        rls,
        batch,
        installed: params.install,
        unstable_zeros: roots(z.unstable_zeros()),
        near_circle_zeros: near_circle_zeros(z.stable_zeros().iter().chain(z.unstable_zeros()), tf.dt),
        unstable_count: z.unstable_count(),
        preview_samples: z.preview_samples(),
        frf,
        frf_max_relative_error: rel,
        frf_max_phase_error_deg: phase,
        frf_check_hz: params.frf_check_hz,
    };
    Ok((model, tf))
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

/// One tracking variant of the comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingVariant {
    pub name: &'static str,
    pub feedforward: FeedForward,
    pub dob: bool,
    /// Nominal model of the observer (when `dob`).
    pub observer_model: ObserverModel,
    /// Extended-bandwidth gain compensation of the preview form.
    pub gain_compensation: bool,
}

const fn tv(
    name: &'static str,
    feedforward: FeedForward,
    dob: bool,
    observer_model: ObserverModel,
    gain_compensation: bool,
) -> TrackingVariant {
    TrackingVariant {
        name,
        feedforward,
        dob,
        observer_model,
        gain_compensation,
    }
}

/// The tracking variants of the paper's comparison (all with the sync law on): traditional;
/// feed-forward (causal ZPETC, as the paper); feed-forward + DOB (the paper's proposed control,
/// the observer's nominal model the inverse's own lag, `z^-p`); the same with the observer of
/// Fig. 12 as printed (nominal model 1), to show what the causal lag does to it; preview
/// (Tomizuka) with the extended-bandwidth gain compensation (ours, without observer: what the
/// DOB adds is the difference to the last); preview + DOB (ours).
pub fn tracking_variants() -> [TrackingVariant; 6] {
    use FeedForward::{Causal, None as Off, Preview};
    use ObserverModel::{AsPrinted, DelayMatched};
    [
        tv("traditional", Off, false, DelayMatched, false),
        tv("feed-forward", Causal, false, DelayMatched, false),
        tv("feed-forward + DOB", Causal, true, DelayMatched, false),
        tv(
            "feed-forward + DOB as printed (L = 0)",
            Causal,
            true,
            AsPrinted,
            false,
        ),
        tv("preview", Preview, false, DelayMatched, true),
        tv("preview + DOB", Preview, true, DelayMatched, true),
    ]
}

/// The closed-loop setup of one tracking variant.
pub fn variant_setup(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    variant: &TrackingVariant,
    observer: DobParams,
) -> ClosedLoopSetup {
    ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup {
            feedforward: variant.feedforward,
            observer: variant.dob.then_some(observer),
            models: models.to_vec(),
            tracked,
            observer_model: variant.observer_model,
            gain_compensation: variant
                .gain_compensation
                .then(GainCompensationParams::tracking_defaults),
            band_limit_hz: None,
        },
        ts: target.rig.period(),
    }
}

/// Play `reference` with every variant of [`tracking_variants`]; metrics leave out `skip` samples.
pub fn verify(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    observer: DobParams,
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<Vec<VariantResult>, CommissionError> {
    verify_with_observers(target, models, tracked, [Some(observer); 2], reference, skip)
}

/// As [`verify`] with the observer of the causal (`observers[0]`) and the preview
/// (`observers[1]`) variants given apart; None runs that form's DOB variants without observer
/// (no f_q met the margin of the check).
pub fn verify_with_observers(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    observers: [Option<DobParams>; 2],
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<Vec<VariantResult>, CommissionError> {
    // The variants' runs are independent: all at once, the results (and the first error) in
    // the variants' order.
    let runs = map_tests(target.rig, &tracking_variants(), |v| {
        let observer = observers[usize::from(v.feedforward == FeedForward::Preview)];
        let mut v = *v;
        v.dob &= observer.is_some();
        let fallback = observers.iter().flatten().next().copied();
        let Some(observer) = observer.or(fallback) else {
            v.dob = false;
            return play_variant(target, models, tracked, &v, None, reference, skip);
        };
        play_variant(target, models, tracked, &v, Some(observer), reference, skip)
    });
    runs.into_iter().collect()
}

fn play_variant(
    target: &CommissionTarget,
    models: &[[Option<DiscreteTf>; N_DOF]],
    tracked: [bool; N_DOF],
    v: &TrackingVariant,
    observer: Option<DobParams>,
    reference: &ReferenceSamples,
    skip: usize,
) -> Result<VariantResult, CommissionError> {
    let mut setup = variant_setup(
        target,
        models,
        tracked,
        v,
        observer.unwrap_or(DobParams {
            f_q_hz: 48.0,
            kind: QFilterKind::Eq37,
            dt: target.rig.period(),
            nominal_delay: 0,
        }),
    );
    if observer.is_none() {
        setup.tracking.observer = None;
    }
    let (_, metrics) = play(target.rig, &setup, reference, skip)?;
    Ok(VariantResult {
        name: v.name.to_string(),
        feedforward: v.feedforward,
        dob: v.dob,
        f_q_hz: if v.dob { observer.map(|o| o.f_q_hz) } else { None },
        metrics,
    })
}

/// The measured loop matrix `P(w)` of one DOF (see [`ObserverCheckParams`]): `p[i][j][k]` is
/// table j's tracked reference to table i's measured DOF (as the observer reads it one tick
/// later) at `freq_hz[k]`, with the minimum coherence of the runs at that bin.
#[derive(Debug, Clone)]
pub struct LoopMatrix {
    pub freq_hz: Vec<f64>,
    pub p: Vec<Vec<Vec<Complex<f64>>>>,
    pub coherence: Vec<f64>,
}

/// One run of the check: the excitation times `signs[i]` on table i (sync law on, no
/// feed-forward), fed straight to each table's reference generator; returns the input and the
/// measured DOF per table (mm), the settle time left out.
fn signed_run(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    dof: Dof,
    signs: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>), CommissionError> {
    let dt = target.rig.period();
    let e = &params.excitation;
    let n = (check.duration_s / dt).round() as usize;
    let skip = (e.settle_s / dt).round() as usize;
    if n <= skip + 4 * params.frf_segment {
        return Err(param(
            "observer_check.duration_s",
            "leaves fewer than 4 FRF segments",
        ));
    }
    let traj = e
        .signal(check.band_hz, 1)
        .trajectory(n, dt)
        .map_err(|err| step_err(5, err))?;
    let j = dof.index();
    let setup = ClosedLoopSetup {
        base: target.base.to_vec(),
        sync: target.sync,
        tracking: TrackingSetup::default(),
        ts: dt,
    };
    // The common reference on DOF `dof`, played with each table's sign.
    let reference: ReferenceSamples = traj
        .pos
        .iter()
        .take(n)
        .map(|&x| {
            let mut state = DofState::default();
            state.pos[j] = x;
            state
        })
        .collect();
    let run = target.rig.play(RigTest {
        table_signs: Some(signs),
        ..RigTest::new(&setup, &reference, 0)
    })?;
    if let Some(trip) = run.trip {
        return Err(CommissionError::Run(RunError::Tripped(Box::new(trip))));
    }
    let outputs: Vec<Vec<f64>> = run
        .recording
        .tables
        .iter()
        .map(|t| t.measured.iter().map(|q| q[j]).collect())
        .collect();
    let centred = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - mean) * 1e3).collect::<Vec<f64>>()
    };
    let input = centred(&traj.pos[skip..n]);
    Ok((input, outputs.iter().map(|o| centred(&o[skip..])).collect()))
}

/// Measure the loop matrix of `dof` ([`ObserverCheckParams`]): in-phase and, for two tables,
/// anti-phase runs (more tables: the in-phase run only, each table's own loop taken as
/// `H_c`, the coupling left out).
pub fn measure_loop_matrix(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    dof: Dof,
) -> Result<LoopMatrix, CommissionError> {
    let nt = target.rig.num_tables();
    let fs = 1.0 / target.rig.period();
    let welch = |u: &[f64], y: &[f64]| welch_h1(u, y, fs, params.frf_segment).map_err(|e| step_err(5, e));
    // The in-phase and anti-phase runs are independent: both at once.
    let (in_phase, anti_phase) = join_tests(
        target.rig,
        || signed_run(target, params, check, dof, &vec![1.0; nt]),
        || (nt == 2).then(|| signed_run(target, params, check, dof, &[1.0, -1.0])),
    );
    let (u, yc) = in_phase?;
    let hc = yc.iter().map(|y| welch(&u, y)).collect::<Result<Vec<_>, _>>()?;
    let ha = match anti_phase {
        Some(run) => {
            let (u, ya) = run?;
            // y_i / r with table 2 driven by -r: H_a,i = P_i1 - P_i2.
            Some(ya.iter().map(|y| welch(&u, y)).collect::<Result<Vec<_>, _>>()?)
        }
        None => None,
    };
    let keep: Vec<usize> = (0..hc[0].freq_hz.len())
        .filter(|&k| hc[0].freq_hz[k] > 0.0 && hc[0].freq_hz[k] <= check.band_hz)
        .collect();
    let c = |e: &FrfEstimate, k: usize| Complex::new(e.h[k].re, e.h[k].im);
    let mut p = vec![vec![Vec::with_capacity(keep.len()); nt]; nt];
    let mut coherence = Vec::with_capacity(keep.len());
    for &k in &keep {
        let mut coh = f64::INFINITY;
        for i in 0..nt {
            coh = coh.min(hc[i].coherence[k]);
            match &ha {
                Some(ha) => {
                    coh = coh.min(ha[i].coherence[k]);
                    let (s, d) = (c(&hc[i], k), c(&ha[i], k));
                    p[i][0].push((s + d) * 0.5);
                    p[i][1].push((s - d) * 0.5);
                }
                None => {
                    for (j, pij) in p[i].iter_mut().enumerate() {
                        pij.push(if i == j {
                            c(&hc[i], k)
                        } else {
                            Complex::new(0.0, 0.0)
                        });
                    }
                }
            }
        }
        coherence.push(coh);
    }
    Ok(LoopMatrix {
        freq_hz: keep.iter().map(|&k| hc[0].freq_hz[k]).collect(),
        p,
        coherence,
    })
}

/// Frequency response of an installed inverse's causal filter and its lag, samples.
type InverseResponse = (Box<dyn Fn(f64) -> Complex<f64>>, usize);

/// The installed inverse of one table as the observer sees it: its causal filter's response and
/// its lag (samples), for the causal form or the gain-compensated preview form.
fn inverse_response(model: &DiscreteTf, form: FeedForward) -> Result<InverseResponse, CommissionError> {
    let z = Zpetc::design(model).map_err(|e| step_err(3, e))?;
    let dt = model.dt;
    let lag = z.preview_samples();
    match form {
        FeedForward::Preview => {
            let c = z
                .gain_compensation(&GainCompensationParams::tracking_defaults())
                .map_err(|e| step_err(3, e))?;
            let m = c.half_length();
            Ok((
                Box::new(move |f| {
                    let delay = Complex::from_polar(1.0, -2.0 * std::f64::consts::PI * f * dt * m as f64);
                    z.inverse_tf().freq_response(f) * delay * c.response(f)
                }),
                lag + m,
            ))
        }
        _ => Ok((Box::new(move |f| z.inverse_tf().freq_response(f)), lag)),
    }
}

/// The check of one candidate f_q for one feed-forward form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObserverCandidate {
    pub f_q_hz: f64,
    /// `min_w sigma_min(I + L(w))` over the check band.
    pub min_return_difference: f64,
    /// Where the minimum is, Hz.
    pub at_hz: f64,
    /// Meets the required margin.
    pub ok: bool,
    /// RMS tracking error of the tuning run with this f_q (mean over tables, m); None when
    /// not run (margin not met, or `choose_by_tracking` off).
    pub tuning_rms: Option<f64>,
}

/// The check of one feed-forward form (causal or preview) for one DOF.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverFormCheck {
    pub dof: Dof,
    pub feedforward: FeedForward,
    /// Candidates from the lowest up, until the first failure (included).
    pub candidates: Vec<ObserverCandidate>,
    /// The chosen f_q (None: none meets the margin; the observer is left out).
    pub chosen_f_q_hz: Option<f64>,
    /// The same measure at the chosen f_q with the identified models in place of the measured
    /// P (each table alone, no coupling): what the model alone would predict. None when no f_q
    /// is chosen.
    pub model_min_return_difference: Option<f64>,
    /// RMS tracking error of the tuning run with the inverse alone (no observer), m; None when
    /// no tuning run was made. Beside the candidates' `tuning_rms` it shows what the observer
    /// buys.
    pub tuning_rms_without_observer: Option<f64>,
}

/// The whole check (report of step 5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObserverCheckReport {
    pub params: ObserverCheckParams,
    pub forms: Vec<ObserverFormCheck>,
}

/// `min_w sigma_min(I + L(w))` and its frequency for the loop matrix `p` (or the models, when
/// `p` is None) with the inverses `inv` and the Q filter of `f_q`.
fn min_return_difference(
    lm: &LoopMatrix,
    models: &[DiscreteTf],
    use_models: bool,
    inv: &[InverseResponse],
    q: &DiscreteTf,
    dt: f64,
) -> (f64, f64) {
    let nt = inv.len();
    let (mut best, mut at) = (f64::INFINITY, 0.0);
    for (k, &f) in lm.freq_hz.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * f * dt;
        // The tick(s) by which the state the observer reads lags the reference it feeds.
        let read_lag = Complex::from_polar(1.0, -w * OBSERVER_MEASUREMENT_LAG as f64);
        let qf = q.freq_response(f);
        let m = nalgebra::DMatrix::<Complex<f64>>::from_fn(nt, nt, |i, j| {
            let pij = if use_models {
                if i == j {
                    models[i].freq_response(f) * read_lag
                } else {
                    Complex::new(0.0, 0.0)
                }
            } else {
                lm.p[i][j][k] * read_lag
            };
            let nominal = if i == j {
                Complex::from_polar(1.0, -w * (inv[i].1 + OBSERVER_MEASUREMENT_LAG) as f64)
            } else {
                Complex::new(0.0, 0.0)
            };
            let eye = if i == j { 1.0 } else { 0.0 };
            Complex::new(eye, 0.0) + qf * (pij * (inv[j].0)(f) - nominal)
        });
        let s = m.singular_values().min();
        if s < best {
            (best, at) = (s, f);
        }
    }
    (best, at)
}

/// Step 5's automatic choice of f_q: for each form, scan the candidates from the lowest up and
/// keep the highest one before the first that misses the margin on the measured loop.
///
/// The DOFs are checked at once, and for each DOF the tuning runs of both forms (every
/// candidate that meets the margin, and the inverse alone) run at once; the report and the
/// first error are those of checking one form and one candidate after the other.
pub fn check_observer(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    models: &[[Option<DiscreteTf>; N_DOF]],
    dofs: &[Dof],
) -> Result<ObserverCheckReport, CommissionError> {
    let mut candidates = check.candidates_hz.clone();
    candidates.sort_by(f64::total_cmp);
    let per_dof = map_tests(target.rig, dofs, |&dof| {
        check_observer_dof(target, params, check, models, dof, &candidates)
    });
    let mut forms = Vec::new();
    for checked in per_dof {
        forms.extend(checked?);
    }
    Ok(ObserverCheckReport {
        params: check.clone(),
        forms,
    })
}

/// The margin scan of one form: the candidates checked (up to the first failure, included) and
/// the highest that meets the margin.
struct FormScan {
    candidates: Vec<ObserverCandidate>,
    chosen: Option<f64>,
    /// The form's inverses as the observer sees them.
    inverses: Vec<InverseResponse>,
}

/// The Q filter of eq 37 at `f_q`, discretized.
fn q_filter(f_q: f64, dt: f64) -> Result<DiscreteTf, CommissionError> {
    DobParams::try_new(f_q, QFilterKind::Eq37, dt, 0)
        .map_err(|e| param("observer_check.candidates_hz", e))?
        .q_discrete()
        .map_err(|e| step_err(5, e))
}

/// [`check_observer`] for one DOF, `candidates` sorted ascending: one check per form
/// (causal, then preview).
fn check_observer_dof(
    target: &CommissionTarget,
    params: &CommissionParams,
    check: &ObserverCheckParams,
    models: &[[Option<DiscreteTf>; N_DOF]],
    dof: Dof,
    candidates: &[f64],
) -> Result<Vec<ObserverFormCheck>, CommissionError> {
    const FORMS: [FeedForward; 2] = [FeedForward::Causal, FeedForward::Preview];
    let dt = target.rig.period();
    let lm = measure_loop_matrix(target, params, check, dof)?;
    let table_models: Vec<DiscreteTf> = models
        .iter()
        .enumerate()
        .map(|(t, m)| {
            m[dof.index()]
                .clone()
                .ok_or_else(|| step_err(5, format!("no model of table {} {}", t + 1, dof.name())))
        })
        .collect::<Result<_, _>>()?;
    // The margin scans (no simulation). An error is kept in its place and raised when the
    // form's turn comes, after the earlier forms' own errors.
    let scans: Vec<Result<FormScan, CommissionError>> = FORMS
        .iter()
        .map(|&form| {
            let inverses = table_models
                .iter()
                .map(|m| inverse_response(m, form))
                .collect::<Result<Vec<_>, _>>()?;
            let mut out = Vec::new();
            let mut chosen = None;
            for &f_q in candidates {
                let q = q_filter(f_q, dt)?;
                let (s, at) = min_return_difference(&lm, &table_models, false, &inverses, &q, dt);
                let ok = s >= check.min_return_difference;
                out.push(ObserverCandidate {
                    f_q_hz: f_q,
                    min_return_difference: s,
                    at_hz: at,
                    ok,
                    tuning_rms: None,
                });
                if !ok {
                    break;
                }
                chosen = Some(f_q);
            }
            Ok(FormScan {
                candidates: out,
                chosen,
                inverses,
            })
        })
        .collect();
    // The tuning runs of every form that has a candidate: each candidate that meets the
    // margin, then the inverse alone (None), in the order a form-by-form check makes them.
    let tasks: Vec<(usize, Option<f64>)> = scans
        .iter()
        .enumerate()
        .filter_map(|(i, scan)| scan.as_ref().ok().map(|scan| (i, scan)))
        .filter(|(_, scan)| check.choose_by_tracking && scan.chosen.is_some())
        .flat_map(|(i, scan)| {
            scan.candidates
                .iter()
                .filter(|c| c.ok)
                .map(move |c| (i, Some(c.f_q_hz)))
                .chain(std::iter::once((i, None)))
        })
        .collect();
    let runs: Vec<Result<f64, CommissionError>> = map_tests(target.rig, &tasks, |&(i, f_q)| {
        ObserverTuning {
            target,
            params,
            check,
            models,
            dof,
            form: FORMS[i],
        }
        .tracking_rms(f_q)
    });
    let mut runs = tasks.iter().zip(runs);
    let mut forms = Vec::new();
    for (i, scan) in scans.into_iter().enumerate() {
        let FormScan {
            candidates: mut out,
            mut chosen,
            inverses,
        } = scan?;
        let mut without = None;
        if check.choose_by_tracking && chosen.is_some() {
            let mut best = f64::INFINITY;
            for c in out.iter_mut().filter(|c| c.ok) {
                let rms = next_run(&mut runs, i, Some(c.f_q_hz))?;
                c.tuning_rms = Some(rms);
                best = best.min(rms);
            }
            // The candidates are in ascending f_q: the last within the slack.
            chosen = out
                .iter()
                .filter(|c| {
                    c.tuning_rms
                        .is_some_and(|r| r <= best * (1.0 + check.tuning_tolerance))
                })
                .map(|c| c.f_q_hz)
                .next_back()
                .or(chosen);
            without = Some(next_run(&mut runs, i, None)?);
        }
        let model_min = match chosen {
            Some(f_q) => {
                let q = q_filter(f_q, dt)?;
                Some(min_return_difference(&lm, &table_models, true, &inverses, &q, dt).0)
            }
            None => None,
        };
        forms.push(ObserverFormCheck {
            dof,
            feedforward: FORMS[i],
            candidates: out,
            chosen_f_q_hz: chosen,
            model_min_return_difference: model_min,
            tuning_rms_without_observer: without,
        });
    }
    Ok(forms)
}

/// The next tuning run's result, which must be the one of form `form` at `f_q`.
fn next_run<'a>(
    runs: &mut impl Iterator<Item = (&'a (usize, Option<f64>), Result<f64, CommissionError>)>,
    form: usize,
    f_q: Option<f64>,
) -> Result<f64, CommissionError> {
    match runs.next() {
        Some((&(i, f), run)) if i == form && f == f_q => run,
        _ => Err(step_err(5, "the observer tuning runs are out of order")),
    }
}

/// The tuning run of step 5: one inverse form with or without its observer, on a random
/// reference of the identification's peak over `f1 .. tuning_band_hz` (its own seed) on one DOF.
struct ObserverTuning<'a> {
    target: &'a CommissionTarget<'a>,
    params: &'a CommissionParams,
    check: &'a ObserverCheckParams,
    models: &'a [[Option<DiscreteTf>; N_DOF]],
    dof: Dof,
    form: FeedForward,
}

impl ObserverTuning<'_> {
    /// Mean over tables of the RMS tracking error (this DOF, m) with the observer at `f_q`
    /// (None: the inverse alone).
    fn tracking_rms(&self, f_q: Option<f64>) -> Result<f64, CommissionError> {
        let dt = self.target.rig.period();
        let e = &self.params.excitation;
        let n = (self.check.tuning_duration_s / dt).round() as usize;
        let skip = (e.settle_s / dt).round() as usize;
        if n <= skip + 1 {
            return Err(param(
                "observer_check.tuning_duration_s",
                "must exceed the excitation's settle_s",
            ));
        }
        let traj = e
            .signal(self.check.tuning_band_hz, 2)
            .trajectory(n, dt)
            .map_err(|err| step_err(5, err))?;
        let j = self.dof.index();
        let reference: Vec<DofState> = traj
            .pos
            .iter()
            .map(|&x| {
                let mut s = DofState::default();
                s.pos[j] = x;
                s
            })
            .collect();
        let mut tracked = [false; N_DOF];
        tracked[j] = true;
        let variant = TrackingVariant {
            name: "observer tuning",
            feedforward: self.form,
            dob: f_q.is_some(),
            observer_model: ObserverModel::DelayMatched,
            gain_compensation: self.form == FeedForward::Preview,
        };
        let observer = DobParams {
            f_q_hz: f_q.unwrap_or(self.params.f_q_hz),
            ..self.params.observer(dt)?
        };
        let setup = variant_setup(self.target, self.models, tracked, &variant, observer);
        let (_, metrics) = play(self.target.rig, &setup, reference, skip)?;
        let tables = metrics.tracking.len().max(1) as f64;
        Ok(metrics.tracking.iter().map(|t| t.rms.get(j)).sum::<f64>() / tables)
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
    let gains = target.sync.map(|s| s.gains(Dof::Z.index()));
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
            k: gains.map_or(0.0, |g| g.k),
            beta: gains.map_or(0.0, |g| g.beta),
            eps: gains.map_or(0.0, |g| g.eps),
            tau: gains.map_or(0.0, |g| g.tau),
        },
        excitation: params.excitation,
        na: params.orders.na,
        nb: params.orders.nb,
        delay: params.orders.delay,
        forgetting: params.forgetting,
        p0: params.p0,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `0.2 / (z - 0.8)`: unit DC gain, no zeros, so ZPETC inverts it exactly up to its lag.
    fn first_order() -> DiscreteTf {
        DiscreteTf::from_coeffs(vec![0.2], vec![1.0, -0.8], 1e-3).unwrap()
    }

    fn freqs() -> Vec<f64> {
        (1..=400).map(|k| k as f64).collect()
    }

    /// Loop matrix `P = [[a G, c G], [c G, a G]]` at `freqs()` (`min_return_difference`
    /// applies the observer's read lag `z^-OBSERVER_MEASUREMENT_LAG` itself).
    fn loop_matrix(g: &DiscreteTf, a: f64, c: f64) -> LoopMatrix {
        let f = freqs();
        let entry = |s: f64| f.iter().map(|&fk| g.freq_response(fk) * s).collect::<Vec<_>>();
        LoopMatrix {
            freq_hz: f.clone(),
            p: vec![vec![entry(a), entry(c)], vec![entry(c), entry(a)]],
            coherence: vec![1.0; f.len()],
        }
    }

    fn q(f_q: f64) -> DiscreteTf {
        DobParams::try_new(f_q, QFilterKind::Eq37, 1e-3, 0)
            .unwrap()
            .q_discrete()
            .unwrap()
    }

    fn inverses(g: &DiscreteTf, form: FeedForward) -> Vec<InverseResponse> {
        vec![
            inverse_response(g, form).unwrap(),
            inverse_response(g, form).unwrap(),
        ]
    }

    #[test]
    fn near_circle_zeros_are_flagged_with_their_frequency() {
        // z = 1.006 e^{j 0.4 pi}: 0.6 % off the circle, at 0.4 pi / (2 pi 1 ms) = 200 Hz (closed
        // form); 0.9 (10 % inside) and 1.02 are not flagged.
        let on = Complex::from_polar(1.006, 0.4 * std::f64::consts::PI);
        let zs = [on, Complex::new(0.9, 0.0), Complex::from_polar(1.02, 1.0)];
        let flagged = near_circle_zeros(zs.iter(), 1e-3);
        assert_eq!(flagged.len(), 1);
        assert!((flagged[0][2] - 200.0).abs() < 1e-9, "{:?}", flagged);
        assert!((flagged[0][0] - on.re).abs() < 1e-15 && (flagged[0][1] - on.im).abs() < 1e-15);
    }

    #[test]
    fn an_exact_model_leaves_the_return_difference_at_one() {
        // P = G and G G^-1 = z^-lag exactly: L = Q (z^-(lag+L_m) - z^-(lag+L_m)) = 0, so
        // sigma_min(I + L) = 1 at every frequency (closed form).
        let g = first_order();
        let lm = loop_matrix(&g, 1.0, 0.0);
        let inv = inverses(&g, FeedForward::Causal);
        let (s, _) = min_return_difference(&lm, &[g.clone(), g.clone()], false, &inv, &q(48.0), 1e-3);
        assert!((s - 1.0).abs() < 1e-9, "{s}");
    }

    #[test]
    fn coupling_matches_the_eigenvalues_of_the_symmetric_loop() {
        // P = [[(1+d) G, c G], [c G, (1+d) G]]: I + L = I + Q z^-(lag+L_m) [[d, c], [c, d]], a
        // normal matrix whose singular values are |1 + Q z^-(lag+L_m) (d ± c)| (closed form,
        // evaluated here bin by bin without any matrix algebra).
        let (d, c) = (0.3, 0.5);
        let g = first_order();
        let lm = loop_matrix(&g, 1.0 + d, c);
        let inv = inverses(&g, FeedForward::Causal);
        let lag = inv[0].1;
        let qf = q(30.0);
        let (s, at) = min_return_difference(&lm, &[g.clone(), g.clone()], false, &inv, &qf, 1e-3);
        let (mut expected, mut expected_at) = (f64::INFINITY, 0.0);
        for f in freqs() {
            let w = 2.0 * std::f64::consts::PI * f * 1e-3;
            let delay = Complex::from_polar(1.0, -w * (lag + OBSERVER_MEASUREMENT_LAG) as f64);
            for e in [d + c, d - c] {
                let m = (Complex::new(1.0, 0.0) + qf.freq_response(f) * delay * e).norm();
                if m < expected {
                    (expected, expected_at) = (m, f);
                }
            }
        }
        assert!((s - expected).abs() < 1e-9, "{s} vs {expected}");
        assert_eq!(at, expected_at);
        // The identified models alone (no coupling, no gain error) predict a perfect loop.
        let (s_model, _) = min_return_difference(&lm, &[g.clone(), g.clone()], true, &inv, &qf, 1e-3);
        assert!((s_model - 1.0).abs() < 1e-9, "{s_model}");
    }
}
