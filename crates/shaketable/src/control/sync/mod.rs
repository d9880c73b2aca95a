//! Cross-coupled synchronization control (paper section 3.1, eqs 14-19, Fig. 9): classical SMC
//! (exponential reaching law, eq 17) and the adaptive-reaching-law ASMC (eqs 18-19).
//!
//! ## The law implemented
//! For table i of two (eq 15), per DOF:
//!
//! ```text
//!   q_ise = (-1)^i (q_2 - q_1)        (same for velocity and acceleration)       eq (15)
//!   s_i   = q''_ise + 2 lambda q'_ise + lambda^2 q_ise = (d/dt + lambda)^2 q_ise  eq (16)
//!   s~_i  = s_i / lambda^2            (our normalisation: s~ is in reference units, m or rad;
//!                                      for a pure position error s~ = q_ise)
//!   σ     = F(z) s~_i / surface_unit  (dimensionless; default surface_unit = 1 mm / 1 mrad;
//!                                      F: optional 2nd-order low-pass, [`SurfaceFilter`], ours)
//!   u_i   = -output_unit [ k (1 + eps |σ|^(1/tau)) σ + beta (1 + |σ|^tau / eps) sw(σ) ]  eq (19)
//!   u_i   = -output_unit [ k σ + beta sw(σ) ]   when eps = 0 (classical, eq 17 form)
//!                                     (default output_unit = 0.1 mm / 0.1 mrad)
//! ```
//!
//! Mapping of symbols: eq 19's (k_s, beta_s, epsilon, tau) = eq 18's (k_s, beta_s, c, gamma) =
//! Table 4's columns (k_s, beta_s, c, gamma) = our fields (`k`, `beta`, `eps`, `tau`). Gains are
//! 6-vectors (the diagonals of eq 17's 6x6 matrices) and |σ| is taken per DOF. Classical SMC
//! (Table 4: c = gamma = 0) is eq 17's form, not eq 19 with zeros (which divides by eps = 0):
//! `eps = 0` selects it (docs/paper-errata.md, "Eqs 17-19").
//!
//! `sw` is `sign` (eq 17 as printed) or, to suppress chattering, the boundary layer
//! `sat(σ / phi)`; **the defaults use the boundary layer** with phi = 0.1 (0.1 mm).
//! The output is limited per DOF (default 2 mm / 2 mrad) and added to the reference position of
//! table i's base loop (Fig. 9).
//!
//! ## Integral action (ours)
//! The reaching law is static in σ, and a tuned surface whose double zero lambda sits below
//! 1 Hz weights the sync error's derivatives: its proportional action on a slow sync error is
//! small, so a slow differential drift of the two base loops (different valve gains make their
//! velocity lags differ) survives it. [`SyncParams::integral_hz`] adds
//!
//! ```text
//!   u_i += -k_I ∫ q_ise dt,   k_I = 2 pi f_I (N - 1) / N
//! ```
//!
//! on the measured sync position error. With the base loops following their references at low
//! frequency, the differential mode of N tables coupled to the mean of the others obeys
//! `e' = -k_I N/(N - 1) e`: the integral loop crosses over at f_I (two tables: k_I = pi f_I,
//! both tables move). The integral is clamped so that `k_I |∫ q_ise|` never exceeds the output
//! limit (anti-windup), and it is not integrated further while the correction is at the limit. Because the law is odd in σ and q_2se = -q_1se, two tables get
//! exactly `u_2 = -u_1`.
//!
//! ## Units of Table 4
//! The paper never states the units of s or u. We read σ in millimetres (every error in the
//! paper is in mm) and scale the output by 0.1 mm, so Table 4's k = 6.4 means 0.64 mm of
//! correction per mm of normalised surface and beta = 0.95 a 0.095 mm switching amplitude.
//! The factor 0.1 is ours: with the output in mm too (`output_unit` = 1 mm) the sync loop's
//! gain `2 k` (both tables move) is far above what a base loop of ~15 Hz bandwidth with an
//! oil column tolerates and the sync loop goes unstable (measured in
//! `tests/sync_on_oil_column_actuators.rs`, run with `-- --ignored --nocapture`: with
//! output_unit 1 mm the max sync error of a 12 Hz sine grows from 1.95 mm to 24 mm; with the
//! defaults it falls to 0.057 mm (SMC) and 0.045 mm (ASMC)). Other readings are a change of
//! `surface_unit` / `output_unit`.
//! lambda, phi and the limits are never given: ours (defaults [`DEFAULT_LAMBDA`],
//! [`DEFAULT_BOUNDARY_LAYER`], [`DEFAULT_OUTPUT_LIMIT`]). The second-order surface matters:
//! the lead of its double zero at lambda = 2 pi 20 Hz offsets the oil column's lag (relative
//! degree 3 plant); with lambda = 2 pi 50 or 100 Hz the same gains go unstable on that bench.
//!
//! ## N > 2 tables
//! Eq 15 generalises as `q_ise = q_i - q_ref,i`, with `q_ref,i` the mean of all other tables
//! ([`Coupling::MeanOfOthers`]) or of the chain neighbours i-1, i+1 ([`Coupling::Neighbours`]).
//! For two tables both are `q_1 - q_2` and `q_2 - q_1`: exactly eq 15.

use crate::control::dof_state::DofState;
use crate::control::param_error::{ControlParamError, check_non_negative_all, check_positive};
use crate::types::{DofVec, N_DOF};

mod controller;
mod gains;
mod reaching;
mod surface_filter;

pub use controller::{SyncController, SyncError, SyncTableStatus, tracking_error};
pub use gains::{SyncGains, SyncLaw};
pub use reaching::{ReachingTerms, Switching, reaching_terms};
pub use surface_filter::{DEFAULT_FILTER_CORNER_HZ, DEFAULT_FILTER_DAMPING, SurfaceFilter};

/// Default lambda of eq 16, rad/s: the surface's double zero at 20 Hz, near the base loop's
/// bandwidth (phase lead where G_d and the oil column lag).
pub const DEFAULT_LAMBDA: f64 = std::f64::consts::TAU * 20.0;
/// Default unit of σ: 1 mm (1 mrad for rotations).
pub const DEFAULT_SURFACE_UNIT: f64 = 1e-3;
/// Default unit of the correction: 0.1 mm (0.1 mrad).
pub const DEFAULT_OUTPUT_UNIT: f64 = 1e-4;
/// Default boundary-layer width, in units of σ (0.1 mm).
pub const DEFAULT_BOUNDARY_LAYER: f64 = 0.1;
/// Default output limit per DOF, m (rad).
pub const DEFAULT_OUTPUT_LIMIT: f64 = 2e-3;
/// Default controller period, s (paper section 4: 1 ms).
pub const DEFAULT_PERIOD: f64 = 1e-3;

/// How each table's synchronization error is formed for N tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// q_i minus the mean of all other tables.
    MeanOfOthers,
    /// q_i minus the mean of its chain neighbours (i-1, i+1).
    Neighbours,
}

/// Normalised sliding surface of eq 16, `s / lambda^2 = q_se + (2/lambda) q'_se + q''_se/lambda^2`.
pub fn normalised_surface(sync_error: &DofState, lambda: &DofVec) -> DofVec {
    DofVec::from_fn(|j, _| {
        let l = lambda[j];
        sync_error.pos[j] + 2.0 * sync_error.vel[j] / l + sync_error.acc[j] / (l * l)
    })
}

/// Parameters of [`SyncController`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SyncParams {
    /// lambda of eq 16 per DOF, rad/s.
    pub lambda: DofVec,
    /// k_s per DOF.
    pub k: DofVec,
    /// beta_s per DOF.
    pub beta: DofVec,
    /// eps (= c) per DOF; 0 selects the classical law.
    pub eps: DofVec,
    /// tau (= gamma) per DOF.
    pub tau: DofVec,
    /// Unit of σ per DOF: σ = s~ / surface_unit, m (rad).
    pub surface_unit: DofVec,
    /// Unit of the correction per DOF: u = -output_unit * law(σ), m (rad).
    pub output_unit: DofVec,
    /// sign() or boundary layer.
    pub switching: Switching,
    /// Largest |u| per DOF, m (rad).
    pub output_limit: DofVec,
    /// How N > 2 tables are coupled.
    pub coupling: Coupling,
    /// Low-pass on σ before the reaching law (None: the static map of eq 19 on σ itself).
    pub filter: Option<SurfaceFilter>,
    /// DOFs the law acts on (the others get no correction). Default: the translations x, y, z
    /// (the paper synchronizes X/Y/Z); experiments narrow it to the DOFs with a reference.
    pub active: [bool; N_DOF],
    /// Controller period, s (for the filter and the integral).
    #[serde(rename = "period")]
    pub period_s: f64,
    /// Crossover of the integral action on the sync position error per DOF, Hz (0: none; module
    /// doc, "Integral action").
    pub integral_hz: DofVec,
}

impl SyncParams {
    /// The reaching constants (k, beta, eps, tau) of eq 19 on every DOF, our defaults for the
    /// rest.
    pub fn from_reaching(k: f64, beta: f64, eps: f64, tau: f64) -> Self {
        Self {
            lambda: DofVec::repeat(DEFAULT_LAMBDA),
            k: DofVec::repeat(k),
            beta: DofVec::repeat(beta),
            eps: DofVec::repeat(eps),
            tau: DofVec::repeat(tau),
            surface_unit: DofVec::repeat(DEFAULT_SURFACE_UNIT),
            output_unit: DofVec::repeat(DEFAULT_OUTPUT_UNIT),
            switching: Switching::BoundaryLayer {
                width: DEFAULT_BOUNDARY_LAYER,
            },
            output_limit: DofVec::repeat(DEFAULT_OUTPUT_LIMIT),
            coupling: Coupling::MeanOfOthers,
            filter: Some(SurfaceFilter::default()),
            active: [true, true, true, false, false, false],
            period_s: DEFAULT_PERIOD,
            integral_hz: DofVec::zeros(),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlParamError> {
        let positive_all = |field: &'static str, v: &DofVec| {
            for j in 0..N_DOF {
                check_positive(field, v[j]).map_err(|e| ControlParamError { index: Some(j), ..e })?;
            }
            Ok::<(), ControlParamError>(())
        };
        positive_all("lambda", &self.lambda)?;
        positive_all("surface_unit", &self.surface_unit)?;
        positive_all("output_unit", &self.output_unit)?;
        positive_all("output_limit", &self.output_limit)?;
        check_non_negative_all("k", self.k.as_slice())?;
        check_non_negative_all("beta", self.beta.as_slice())?;
        check_non_negative_all("eps", self.eps.as_slice())?;
        check_non_negative_all("integral_hz", self.integral_hz.as_slice())?;
        for j in 0..N_DOF {
            if self.integral_hz[j] >= 0.5 / self.period_s {
                return Err(ControlParamError {
                    field: "integral_hz",
                    index: Some(j),
                    value: self.integral_hz[j],
                    reason: "must lie below the Nyquist frequency",
                });
            }
        }
        for j in 0..N_DOF {
            let tau = self.tau[j];
            if self.eps[j] > 0.0 && !(tau > 0.0 && tau < 1.0) {
                return Err(ControlParamError {
                    field: "tau",
                    index: Some(j),
                    value: tau,
                    reason: "must satisfy 0 < tau < 1 when eps > 0 (eq 19)",
                });
            }
        }
        if let Switching::BoundaryLayer { width } = self.switching {
            check_positive("switching.width", width)?;
        }
        check_positive("period", self.period_s)?;
        if let Some(f) = &self.filter {
            f.validate(self.period_s)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
