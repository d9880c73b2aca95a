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
use crate::dsp::filter::Sos;
use crate::paper::table4::{PAPER_ASMC, PAPER_SMC};
use crate::types::{DofVec, N_DOF};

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
/// Default corner of the surface filter, Hz (see [`SurfaceFilter`]).
pub const DEFAULT_FILTER_CORNER_HZ: f64 = 10.0;
/// Default damping of the surface filter (Butterworth).
pub const DEFAULT_FILTER_DAMPING: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Default controller period, s (paper section 4: 1 ms).
pub const DEFAULT_PERIOD: f64 = 1e-3;

/// The four constants of one reaching law (Table 4's row).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReachingGains {
    /// k_s: exponential-reaching gain.
    pub k: f64,
    /// beta_s: switching gain.
    pub beta: f64,
    /// eps (eq 19) = c (eq 18, Table 4); 0 selects the classical law.
    pub eps: f64,
    /// tau (eq 19) = gamma (eq 18, Table 4), 0 < tau < 1 when eps > 0.
    pub tau: f64,
}

/// Switching function of the reaching law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Switching {
    /// `sign(σ)` as printed (sign(0) = 0).
    Sign,
    /// `sat(σ / width)`, width in units of σ.
    BoundaryLayer { width: f64 },
}

impl Switching {
    fn apply(self, sigma: f64) -> f64 {
        match self {
            Switching::Sign => {
                if sigma > 0.0 {
                    1.0
                } else if sigma < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Switching::BoundaryLayer { width } => (sigma / width).clamp(-1.0, 1.0),
        }
    }
}

/// How each table's synchronization error is formed for N tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// q_i minus the mean of all other tables.
    MeanOfOthers,
    /// q_i minus the mean of its chain neighbours (i-1, i+1).
    Neighbours,
}

/// The two parts of the reaching law's value for one σ (before the `-output_unit` factor).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReachingTerms {
    /// k (1 + eps |σ|^(1/tau)) σ  (or k σ).
    pub exponential: f64,
    /// beta (1 + |σ|^tau / eps) sw(σ)  (or beta sw(σ)).
    pub switching: f64,
}

/// Eq 19 (eps > 0) or eq 17's form (eps = 0) at σ, returning the terms; the control is
/// `-(exponential + switching)`.
pub fn reaching_terms(gains: &ReachingGains, switching: Switching, sigma: f64) -> ReachingTerms {
    let a = sigma.abs();
    let sw = switching.apply(sigma);
    if gains.eps > 0.0 {
        ReachingTerms {
            exponential: gains.k * (1.0 + gains.eps * a.powf(1.0 / gains.tau)) * sigma,
            switching: gains.beta * (1.0 + a.powf(gains.tau) / gains.eps) * sw,
        }
    } else {
        ReachingTerms {
            exponential: gains.k * sigma,
            switching: gains.beta * sw,
        }
    }
}

/// Normalised sliding surface of eq 16, `s / lambda^2 = q_se + (2/lambda) q'_se + q''_se/lambda^2`.
pub fn normalised_surface(sync_error: &DofState, lambda: &DofVec) -> DofVec {
    DofVec::from_fn(|j, _| {
        let l = lambda[j];
        sync_error.pos[j] + 2.0 * sync_error.vel[j] / l + sync_error.acc[j] / (l * l)
    })
}

impl Default for SurfaceFilter {
    /// [`DEFAULT_FILTER_CORNER_HZ`], Butterworth damping.
    fn default() -> Self {
        Self::new(DEFAULT_FILTER_CORNER_HZ, DEFAULT_FILTER_DAMPING)
    }
}

/// Second-order low-pass on the normalised surface, `F(s) = w_c^2 / (s^2 + 2 zeta w_c s + w_c^2)`,
/// discretised with the bilinear transform pre-warped at `w_c = 2 pi corner_hz` (so the corner
/// and its -3 dB point for zeta = 1/sqrt 2 sit exactly at `corner_hz`; unit gain at DC).
///
/// Not in the paper: the surface `(1 + s/lambda)^2 e` rises as `w^2` above lambda, and the
/// acceleration it reads is noisy and lags, so without it any useful reaching gain destabilises
/// the differential mode above the oil column (docs/sync-results.md). Above `corner_hz` the
/// filtered surface stays flat instead of rising as `w^2`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceFilter {
    /// Corner frequency, Hz.
    pub corner_hz: f64,
    /// Damping ratio zeta (1/sqrt 2: Butterworth).
    pub damping: f64,
}

impl SurfaceFilter {
    /// A filter with the given corner and damping.
    pub fn new(corner_hz: f64, damping: f64) -> Self {
        Self { corner_hz, damping }
    }

    /// Check the fields for sample period `ts` (the corner must lie below Nyquist).
    pub fn validate(&self, ts: f64) -> Result<(), ControlParamError> {
        check_positive("filter.corner_hz", self.corner_hz)?;
        check_positive("filter.damping", self.damping)?;
        if self.corner_hz >= 0.5 / ts {
            return Err(ControlParamError::scalar(
                "filter.corner_hz",
                self.corner_hz,
                "must lie below the Nyquist frequency",
            ));
        }
        Ok(())
    }

    /// The discrete section at sample period `ts` (bilinear, pre-warped at the corner).
    pub fn section(&self, ts: f64) -> Sos {
        let w = std::f64::consts::TAU * self.corner_hz;
        let k = w / (w * ts / 2.0).tan();
        let z = self.damping;
        let d0 = k * k + 2.0 * z * w * k + w * w;
        let g = w * w / d0;
        Sos {
            b: [g, 2.0 * g, g],
            a: [2.0 * (w * w - k * k) / d0, (k * k - 2.0 * z * w * k + w * w) / d0],
        }
    }

    /// Frequency response of the discrete filter at `w` rad/s, sample period `ts`.
    pub fn response(&self, w: f64, ts: f64) -> realfft::num_complex::Complex64 {
        let (re, im) = self.section(ts).response(w * ts);
        realfft::num_complex::Complex64::new(re, im)
    }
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
    /// Controller period, s (for the filter).
    pub period: f64,
    /// Crossover of the integral action on the sync position error per DOF, Hz (0: none; module
    /// doc, "Integral action").
    pub integral_hz: DofVec,
}

impl SyncParams {
    /// Same reaching gains on every DOF, our defaults for the rest.
    pub fn from_gains(gains: ReachingGains) -> Self {
        Self {
            lambda: DofVec::repeat(DEFAULT_LAMBDA),
            k: DofVec::repeat(gains.k),
            beta: DofVec::repeat(gains.beta),
            eps: DofVec::repeat(gains.eps),
            tau: DofVec::repeat(gains.tau),
            surface_unit: DofVec::repeat(DEFAULT_SURFACE_UNIT),
            output_unit: DofVec::repeat(DEFAULT_OUTPUT_UNIT),
            switching: Switching::BoundaryLayer {
                width: DEFAULT_BOUNDARY_LAYER,
            },
            output_limit: DofVec::repeat(DEFAULT_OUTPUT_LIMIT),
            coupling: Coupling::MeanOfOthers,
            filter: Some(SurfaceFilter::default()),
            active: [true, true, true, false, false, false],
            period: DEFAULT_PERIOD,
            integral_hz: DofVec::zeros(),
        }
    }

    /// Table 4's traditional SMC.
    pub fn paper_smc() -> Self {
        Self::from_gains(PAPER_SMC)
    }

    /// Table 4's ASMC.
    pub fn paper_asmc() -> Self {
        Self::from_gains(PAPER_ASMC)
    }

    /// The gains of one DOF.
    pub fn gains(&self, dof: usize) -> ReachingGains {
        ReachingGains {
            k: self.k[dof],
            beta: self.beta[dof],
            eps: self.eps[dof],
            tau: self.tau[dof],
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
            if self.integral_hz[j] >= 0.5 / self.period {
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
        check_positive("period", self.period)?;
        if let Some(f) = &self.filter {
            f.validate(self.period)?;
        }
        Ok(())
    }
}

/// Errors of [`SyncController::step`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SyncError {
    /// The slices passed do not match the number of tables the controller was built for.
    #[error("sync controller built for {expected} tables, got {states} states and {outputs} outputs")]
    TableCount {
        expected: usize,
        states: usize,
        outputs: usize,
    },
}

/// What the sync law did for one table on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SyncTableStatus {
    /// q_ise, q'_ise, q''_ise (eq 15 and its generalisation).
    pub sync_error: DofState,
    /// Normalised surface s / lambda^2, m (rad).
    pub surface: DofVec,
    /// The surface after the filter (what the reaching law sees), m (rad).
    pub filtered: DofVec,
    /// -output_unit * exponential term, m (rad).
    pub exponential: DofVec,
    /// -output_unit * switching term, m (rad).
    pub switching: DofVec,
    /// -k_I times the integral of the sync position error, m (rad).
    pub integral: DofVec,
    /// Correction after the output limit, m (rad).
    pub correction: DofVec,
    /// DOFs whose correction hit the limit.
    pub limited: [bool; N_DOF],
}

/// Cross-coupled SMC/ASMC for N >= 2 tables. `step` is allocation-free; its state is the surface
/// filter's and the integral action's.
#[derive(Debug, Clone)]
pub struct SyncController {
    params: SyncParams,
    status: Vec<SyncTableStatus>,
    /// The filter's discrete section (None: unfiltered).
    section: Option<Sos>,
    /// Transposed-direct-form-II state of the filter, per table and DOF.
    filter_state: Vec<[[f64; 2]; N_DOF]>,
    /// k_I per DOF, 1/s (from `integral_hz` and the number of tables).
    integral_gain: DofVec,
    /// Integral of the sync position error, per table and DOF, m s (rad s).
    integral_state: Vec<DofVec>,
}

impl SyncController {
    /// Build for `n_tables` (>= 2) tables.
    pub fn try_new(params: SyncParams, n_tables: usize) -> Result<Self, ControlParamError> {
        params.validate()?;
        if n_tables < 2 {
            return Err(ControlParamError::scalar(
                "n_tables",
                n_tables as f64,
                "synchronization needs at least two tables",
            ));
        }
        let share = (n_tables - 1) as f64 / n_tables as f64;
        Ok(Self {
            section: params.filter.map(|f| f.section(params.period)),
            integral_gain: params.integral_hz.map(|f| std::f64::consts::TAU * f * share),
            params,
            status: vec![SyncTableStatus::default(); n_tables],
            filter_state: vec![[[0.0; 2]; N_DOF]; n_tables],
            integral_state: vec![DofVec::zeros(); n_tables],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SyncParams {
        &self.params
    }

    /// Number of tables.
    pub fn num_tables(&self) -> usize {
        self.status.len()
    }

    /// The sync error of table `i` against the array (eq 15 for two tables).
    fn sync_error(&self, states: &[DofState], i: usize) -> DofState {
        let n = states.len();
        let (sum, count) = match self.params.coupling {
            Coupling::MeanOfOthers => {
                let mut sum = DofState::default();
                for (j, s) in states.iter().enumerate() {
                    if j != i {
                        sum = add(&sum, s);
                    }
                }
                (sum, n - 1)
            }
            Coupling::Neighbours => {
                let mut sum = DofState::default();
                let mut count = 0;
                if i > 0 {
                    sum = add(&sum, &states[i - 1]);
                    count += 1;
                }
                if i + 1 < n {
                    sum = add(&sum, &states[i + 1]);
                    count += 1;
                }
                (sum, count)
            }
        };
        let c = count as f64;
        let own = &states[i];
        DofState::new(
            own.pos - sum.pos / c,
            own.vel - sum.vel / c,
            own.acc - sum.acc / c,
        )
    }

    /// One step: table states (from each base loop's `dof_state()`) in, one reference correction
    /// per table out (added to that table's reference position).
    pub fn step(&mut self, states: &[DofState], corrections: &mut [DofVec]) -> Result<(), SyncError> {
        let n = self.status.len();
        if states.len() != n || corrections.len() != n {
            return Err(SyncError::TableCount {
                expected: n,
                states: states.len(),
                outputs: corrections.len(),
            });
        }
        let p = self.params;
        for (i, correction) in corrections.iter_mut().enumerate() {
            let sync_error = self.sync_error(states, i);
            let surface = normalised_surface(&sync_error, &p.lambda);
            let mut st = SyncTableStatus {
                sync_error,
                surface,
                ..SyncTableStatus::default()
            };
            for j in 0..N_DOF {
                if !p.active[j] {
                    continue;
                }
                let raw_sigma = surface[j] / p.surface_unit[j];
                let sigma = match &self.section {
                    Some(sos) => filter_step(sos, &mut self.filter_state[i][j], raw_sigma),
                    None => raw_sigma,
                };
                st.filtered[j] = sigma * p.surface_unit[j];
                let terms = reaching_terms(&p.gains(j), p.switching, sigma);
                st.exponential[j] = -p.output_unit[j] * terms.exponential;
                st.switching[j] = -p.output_unit[j] * terms.switching;
                let limit = p.output_limit[j];
                let k_i = self.integral_gain[j];
                if k_i > 0.0 && sync_error.pos[j].is_finite() {
                    // Integrate unless the correction already sits at the limit in the direction
                    // the integral would push it (conditional integration), then clamp.
                    let state = &mut self.integral_state[i][j];
                    let previous = self.status[i].correction[j];
                    let pushing_out = previous.abs() >= limit && previous * sync_error.pos[j] < 0.0;
                    if !pushing_out {
                        *state += sync_error.pos[j] * p.period;
                    }
                    let bound = limit / k_i;
                    *state = state.clamp(-bound, bound);
                    st.integral[j] = -k_i * *state;
                }
                let raw = st.exponential[j] + st.switching[j] + st.integral[j];
                st.limited[j] = raw.abs() > limit;
                // A NaN state gives no correction rather than a NaN reference.
                st.correction[j] = if raw.is_nan() {
                    0.0
                } else {
                    raw.clamp(-limit, limit)
                };
            }
            *correction = st.correction;
            self.status[i] = st;
        }
        Ok(())
    }

    /// What the law did for each table on the last step.
    pub fn status(&self) -> &[SyncTableStatus] {
        &self.status
    }
}

/// One sample of the surface filter ([`Sos::step`], transposed direct form II). A non-finite
/// input leaves the state untouched and returns NaN (the caller then gives no correction).
fn filter_step(sos: &Sos, state: &mut [f64; 2], x: f64) -> f64 {
    if !x.is_finite() {
        return f64::NAN;
    }
    sos.step(state, x)
}

fn add(a: &DofState, b: &DofState) -> DofState {
    DofState::new(a.pos + b.pos, a.vel + b.vel, a.acc + b.acc)
}

/// Tracking errors of eq 14: `q_ie = q_r - q_i` (and derivatives).
pub fn tracking_error(reference: &DofState, state: &DofState) -> DofState {
    DofState::new(
        reference.pos - state.pos,
        reference.vel - state.vel,
        reference.acc - state.acc,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The static map of eq 19 with sign switching (no surface filter), all DOFs active.
    fn sign_law(mut p: SyncParams) -> SyncParams {
        p.switching = Switching::Sign;
        p.filter = None;
        p.active = [true; N_DOF];
        p
    }

    fn pos_state(v: f64) -> DofState {
        DofState::at_rest(DofVec::repeat(v))
    }

    /// The integral action alone (k = beta = 0) on two tables whose x differs by `e`.
    fn integral_only(integral_hz: f64, tables: usize) -> SyncController {
        let mut p = sign_law(SyncParams::from_gains(ReachingGains {
            k: 0.0,
            beta: 0.0,
            eps: 0.0,
            tau: 0.0,
        }));
        p.integral_hz = DofVec::repeat(integral_hz);
        SyncController::try_new(p, tables).unwrap()
    }

    #[test]
    fn integral_action_is_the_running_sum_of_the_sync_error_with_the_crossover_gain() {
        // Closed form: a constant sync error e held for n periods T gives table 2 (q_2se = e)
        // u_2 = -k_I e n T with k_I = 2 pi f_I (N - 1)/N = pi f_I for two tables, u_1 = -u_2.
        let (f_i, e, n) = (2.0, 1e-5, 250);
        let mut law = integral_only(f_i, 2);
        let states = [pos_state(0.0), pos_state(e)];
        let mut out = [DofVec::zeros(); 2];
        for _ in 0..n {
            law.step(&states, &mut out).unwrap();
        }
        let expected = -std::f64::consts::PI * f_i * e * n as f64 * DEFAULT_PERIOD;
        assert_relative_eq!(out[1][0], expected, max_relative = 1e-12);
        assert_relative_eq!(out[0][0], -expected, max_relative = 1e-12);
        assert_relative_eq!(law.status()[1].integral[0], expected, max_relative = 1e-12);
        // Three tables coupled to the mean of the others: k_I = 2 pi f_I 2/3. Table 3 is e
        // above the other two, q_3se = e.
        let mut law = integral_only(f_i, 3);
        let states = [pos_state(0.0), pos_state(0.0), pos_state(e)];
        let mut out = [DofVec::zeros(); 3];
        for _ in 0..n {
            law.step(&states, &mut out).unwrap();
        }
        let expected = -std::f64::consts::TAU * f_i * 2.0 / 3.0 * e * n as f64 * DEFAULT_PERIOD;
        assert_relative_eq!(out[2][0], expected, max_relative = 1e-12);
    }

    #[test]
    fn integral_action_stops_at_the_output_limit_and_leaves_it_at_once() {
        // Anti-windup: a 1 mm sync error held for 10 s would integrate to 31 mm of correction;
        // the correction stays at the 2 mm limit and, when the error changes sign, moves off
        // the limit on the very next period instead of unwinding a 29 mm surplus.
        let mut law = integral_only(1.0, 2);
        let mut out = [DofVec::zeros(); 2];
        for _ in 0..10_000 {
            law.step(&[pos_state(0.0), pos_state(1e-3)], &mut out).unwrap();
        }
        assert_relative_eq!(out[1][0], -DEFAULT_OUTPUT_LIMIT, max_relative = 1e-12);
        law.step(&[pos_state(0.0), pos_state(-1e-3)], &mut out).unwrap();
        let step = std::f64::consts::PI * 1e-3 * DEFAULT_PERIOD;
        assert_relative_eq!(out[1][0], -DEFAULT_OUTPUT_LIMIT + step, max_relative = 1e-9);
    }

    #[test]
    fn a_negative_or_super_nyquist_integral_is_refused() {
        let mut p = SyncParams::paper_smc();
        p.integral_hz[2] = -1.0;
        assert_eq!(p.validate().unwrap_err().field, "integral_hz");
        p.integral_hz[2] = 600.0;
        assert_eq!(p.validate().unwrap_err().field, "integral_hz");
    }

    #[test]
    fn asmc_reaching_law_matches_hand_values() {
        // Eq 19 with Table 4's ASMC (k, beta, eps, tau) = (8.6, 1.2, 4, 0.6), sign switching,
        // evaluated by hand (python as a calculator):
        //   σ = 10:   -(8.6 (1 + 4 10^(1/0.6)) 10 + 1.2 (1 + 10^0.6/4)) = -16055.4599
        //   σ = 0.01: -(8.6 (1 + 4 0.01^(1/0.6)) 0.01 + 1.2 (1 + 0.01^0.6/4)) = -1.305088
        //   σ = 0.5:  -11.115587
        for (sigma, expected) in [(10.0, -16055.459909), (0.01, -1.305088391), (0.5, -11.115586701)] {
            let t = reaching_terms(&PAPER_ASMC, Switching::Sign, sigma);
            assert_relative_eq!(-(t.exponential + t.switching), expected, epsilon = 1e-6);
            let t = reaching_terms(&PAPER_ASMC, Switching::Sign, -sigma);
            assert_relative_eq!(-(t.exponential + t.switching), -expected, epsilon = 1e-6);
        }
    }

    #[test]
    fn reaching_laws_are_zero_on_the_surface() {
        for gains in [PAPER_SMC, PAPER_ASMC] {
            for sw in [Switching::Sign, Switching::BoundaryLayer { width: 0.1 }] {
                let t = reaching_terms(&gains, sw, 0.0);
                assert_eq!(t.exponential + t.switching, 0.0);
            }
        }
    }

    #[test]
    fn classical_law_is_k_sigma_plus_beta_sign() {
        // Eq 17 form with Table 4's SMC (6.4, 0.95): σ = 0.3 -> -(1.92 + 0.95) = -2.87.
        let t = reaching_terms(&PAPER_SMC, Switching::Sign, 0.3);
        assert_relative_eq!(-(t.exponential + t.switching), -2.87, epsilon = 1e-12);
        // eps = 0 with a non-zero tau is still the classical law.
        let g = ReachingGains {
            tau: 0.5,
            ..PAPER_SMC
        };
        let t = reaching_terms(&g, Switching::Sign, 0.3);
        assert_relative_eq!(-(t.exponential + t.switching), -2.87, epsilon = 1e-12);
    }

    #[test]
    fn boundary_layer_is_linear_inside_and_sign_outside() {
        // σ = 0.05 in a 0.1 layer: -(8.6 (1 + 4 0.05^(1/0.6)) 0.05 + 1.2 (1 + 0.05^0.6/4) 0.5)
        // = -1.0665304 (hand value).
        let bl = Switching::BoundaryLayer { width: 0.1 };
        let t = reaching_terms(&PAPER_ASMC, bl, 0.05);
        assert_relative_eq!(-(t.exponential + t.switching), -1.066530401, epsilon = 1e-8);
        let outside = reaching_terms(&PAPER_ASMC, bl, 0.5);
        let sign = reaching_terms(&PAPER_ASMC, Switching::Sign, 0.5);
        assert_eq!(outside, sign);
    }

    #[test]
    fn surface_normalisation_is_in_reference_units() {
        let lambda = DofVec::repeat(100.0);
        // Position error 1 mm -> 1 mm; velocity error 0.1 m/s -> 2 * 0.1 / 100 = 2 mm;
        // acceleration 10 m/s^2 -> 10 / 1e4 = 1 mm.
        let e = DofState::new(DofVec::repeat(1e-3), DofVec::zeros(), DofVec::zeros());
        assert_relative_eq!(normalised_surface(&e, &lambda)[0], 1e-3);
        let e = DofState::new(DofVec::zeros(), DofVec::repeat(0.1), DofVec::zeros());
        assert_relative_eq!(normalised_surface(&e, &lambda)[1], 2e-3);
        let e = DofState::new(DofVec::zeros(), DofVec::zeros(), DofVec::repeat(10.0));
        assert_relative_eq!(normalised_surface(&e, &lambda)[2], 1e-3);
    }

    #[test]
    fn identical_motion_gives_no_correction() {
        let mut c = SyncController::try_new(SyncParams::paper_asmc(), 2).unwrap();
        let s = DofState::new(DofVec::repeat(1.3e-3), DofVec::repeat(0.05), DofVec::repeat(4.0));
        let mut out = [DofVec::repeat(9.0); 2];
        c.step(&[s, s], &mut out).unwrap();
        assert_eq!(out, [DofVec::zeros(); 2]);
    }

    #[test]
    fn the_leading_table_is_pulled_back_and_u2_is_minus_u1() {
        // Table 1 is 0.3 mm ahead: q_1se = -(q2 - q1) = +0.3 mm, so u_1 < 0 and u_2 = -u_1.
        // SMC, sign switching, at rest so s~ = q_se, σ = 0.3 (surface unit 1 mm):
        // u_1 = -0.1 mm (6.4 * 0.3 + 0.95) = -0.287 mm (output unit 0.1 mm).
        let mut c = SyncController::try_new(sign_law(SyncParams::paper_smc()), 2).unwrap();
        let mut out = [DofVec::zeros(); 2];
        c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
        assert_relative_eq!(out[0][0], -0.287e-3, epsilon = 1e-15);
        assert_eq!(out[1], -out[0]);
        assert!(c.status()[0].sync_error.pos[0] > 0.0);
        assert!(!c.status()[0].limited[0]);

        // 5 mm ahead: -0.1 mm (6.4 * 5 + 0.95) = -3.295 mm, limited to -2 mm.
        c.step(&[pos_state(5e-3), pos_state(0.0)], &mut out).unwrap();
        assert_eq!(out[0][3], -DEFAULT_OUTPUT_LIMIT);
        assert!(c.status()[0].limited[3]);
    }

    #[test]
    fn two_tables_reduce_exactly_to_eq_15_for_both_couplings() {
        let a = DofState::new(DofVec::repeat(1e-4), DofVec::repeat(-2e-3), DofVec::repeat(0.7));
        let b = DofState::new(DofVec::repeat(-3e-4), DofVec::repeat(1e-3), DofVec::repeat(-0.2));
        let mut results = vec![];
        for coupling in [Coupling::MeanOfOthers, Coupling::Neighbours] {
            let mut p = SyncParams::paper_asmc();
            p.coupling = coupling;
            p.filter = None;
            let mut c = SyncController::try_new(p, 2).unwrap();
            let mut out = [DofVec::zeros(); 2];
            c.step(&[a, b], &mut out).unwrap();
            // Eq 15: q_1se = -(q2 - q1), q_2se = +(q2 - q1).
            assert_eq!(c.status()[0].sync_error.pos, -(b.pos - a.pos));
            assert_eq!(c.status()[1].sync_error.acc, b.acc - a.acc);
            // The direct eq 16/19 value for table 1.
            let e = DofState::new(a.pos - b.pos, a.vel - b.vel, a.acc - b.acc);
            let sigma = normalised_surface(&e, &p.lambda)[0] / p.surface_unit[0];
            let t = reaching_terms(&PAPER_ASMC, p.switching, sigma);
            let direct = (-(t.exponential + t.switching) * p.output_unit[0]).clamp(-2e-3, 2e-3);
            assert_relative_eq!(out[0][0], direct, epsilon = 1e-18);
            assert_eq!(out[1], -out[0]);
            results.push(out);
        }
        assert_eq!(results[0], results[1]);
    }

    #[test]
    fn three_tables_couple_to_the_mean_of_the_others_or_to_neighbours() {
        // q = (1, 0, -2) mm. Mean of others: table 0: 1 - (0 - 2)/2 = 2 mm; table 1: 0 - (-1/2)
        // = 0.5 mm. Neighbours: table 0: 1 - 0 = 1 mm; table 1: 0 - (1 - 2)/2 = 0.5 mm;
        // table 2: -2 - 0 = -2 mm.
        let states = [pos_state(1e-3), pos_state(0.0), pos_state(-2e-3)];
        let mut out = [DofVec::zeros(); 3];
        let mut c = SyncController::try_new(SyncParams::paper_smc(), 3).unwrap();
        c.step(&states, &mut out).unwrap();
        let e: Vec<f64> = c.status().iter().map(|s| s.sync_error.pos[0]).collect();
        assert_relative_eq!(e[0], 2e-3, epsilon = 1e-18);
        assert_relative_eq!(e[1], 0.5e-3, epsilon = 1e-18);
        assert_relative_eq!(e[2], -2.5e-3, epsilon = 1e-18);
        let mut p = SyncParams::paper_smc();
        p.coupling = Coupling::Neighbours;
        let mut c = SyncController::try_new(p, 3).unwrap();
        c.step(&states, &mut out).unwrap();
        let e: Vec<f64> = c.status().iter().map(|s| s.sync_error.pos[0]).collect();
        assert_relative_eq!(e[0], 1e-3, epsilon = 1e-18);
        assert_relative_eq!(e[1], 0.5e-3, epsilon = 1e-18);
        assert_relative_eq!(e[2], -2e-3, epsilon = 1e-18);
    }

    #[test]
    fn surface_filter_has_unit_dc_gain_and_the_designed_corner() {
        // Bilinear transform pre-warped at w_c maps s = j w_c to z = e^{j w_c T} exactly, so the
        // discrete filter's gain there is the analog one, 1 / (2 zeta) (closed form of
        // w_c^2 / (s^2 + 2 zeta w_c s + w_c^2) at s = j w_c), phase -90 deg; DC gain 1.
        for (fc, zeta) in [(10.0, std::f64::consts::FRAC_1_SQRT_2), (3.0, 0.5), (150.0, 1.0)] {
            let f = SurfaceFilter::new(fc, zeta);
            let ts = 1e-3;
            let at_corner = f.response(std::f64::consts::TAU * fc, ts);
            assert_relative_eq!(at_corner.norm(), 1.0 / (2.0 * zeta), epsilon = 1e-9);
            assert_relative_eq!(at_corner.arg(), -std::f64::consts::FRAC_PI_2, epsilon = 1e-9);
            assert_relative_eq!(f.response(0.0, ts).re, 1.0, epsilon = 1e-12);
        }
        let e = SurfaceFilter::new(600.0, 0.7).validate(1e-3).unwrap_err();
        assert_eq!(e.field, "filter.corner_hz");
    }

    #[test]
    fn filtered_law_settles_to_the_static_map_and_keeps_u2_minus_u1() {
        // A constant 0.3 mm lead of table 1: the filtered surface tends to the raw one (DC gain
        // 1), so the correction tends to eq 17's -0.287 mm (hand value above); every step
        // u_2 = -u_1 (the filter is linear and sees -σ on table 2).
        let mut p = SyncParams::paper_smc();
        p.switching = Switching::Sign;
        let mut c = SyncController::try_new(p, 2).unwrap();
        let mut out = [DofVec::zeros(); 2];
        let first = {
            c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
            out[0][2]
        };
        // First sample of a TDF-II section from rest: b0 σ (sign(b0 σ) = 1 for the switching).
        let b0 = p.filter.unwrap().section(p.period).b[0];
        assert_relative_eq!(first, -1e-4 * (6.4 * b0 * 0.3 + 0.95), epsilon = 1e-15);
        for _ in 0..2000 {
            c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
            assert_eq!(out[1], -out[0]);
        }
        assert_relative_eq!(out[0][2], -0.287e-3, epsilon = 1e-12);
        // Rotations are not synchronized by default.
        assert_eq!(out[0][3], 0.0);
        assert_eq!(c.status()[0].filtered[3], 0.0);
    }

    #[test]
    fn inactive_dofs_get_no_correction() {
        let mut p = sign_law(SyncParams::paper_smc());
        p.active = [false, false, true, false, false, false];
        let mut c = SyncController::try_new(p, 2).unwrap();
        let mut out = [DofVec::zeros(); 2];
        c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
        for (j, u) in out[0].iter().enumerate() {
            assert_eq!(*u != 0.0, j == 2, "dof {j}");
        }
    }

    #[test]
    fn wrong_table_count_is_an_error_not_a_panic() {
        let mut c = SyncController::try_new(SyncParams::paper_asmc(), 2).unwrap();
        let mut out = [DofVec::zeros(); 3];
        assert!(c.step(&[DofState::default(); 3], &mut out).is_err());
        assert!(SyncController::try_new(SyncParams::paper_asmc(), 1).is_err());
    }

    #[test]
    fn tau_outside_0_1_is_rejected_for_the_adaptive_law() {
        let mut p = SyncParams::paper_asmc();
        p.tau[2] = 1.0;
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.index), ("tau", Some(2)));
        assert!(SyncParams::paper_smc().validate().is_ok());
    }

    #[test]
    fn tracking_error_is_reference_minus_state() {
        let r = pos_state(2e-3);
        let x = pos_state(0.5e-3);
        assert_relative_eq!(tracking_error(&r, &x).pos[0], 1.5e-3);
    }
}
