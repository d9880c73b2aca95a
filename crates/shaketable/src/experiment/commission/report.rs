//! The commissioning report: the identified models, their frequency responses, the sync law
//! used, the observer check and the verification variants played.

use serde::Serialize;

use crate::types::Dof;

use super::observer_check::ObserverCheckReport;
use super::params::{Excitation, ModelSource};
use super::verification::VariantResult;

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
