//! The commissioning parameters: the identification excitation, the ARX fit, the installed
//! model and the observer check.

use serde::Serialize;

use crate::control::dob::{DobParams, QFilterKind};
use crate::ident::{ArxOrders, CovarianceReset, RlsParams};
use crate::signals::random::BandLimitedRandom;
use crate::types::Dof;

use super::error::{CommissionError, param};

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
    pub(super) fn signal(&self, f2_hz: f64, seed_offset: u64) -> BandLimitedRandom {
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
