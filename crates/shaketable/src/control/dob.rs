//! Disturbance observer with the Q filter of eq 37, in the simplified form of Fig. 12.
//!
//! # Q filter (eq 37)
//! As printed, eq 37 is `(tau s + 1) / (tau s + 1)^3` with `tau = 1/(2 pi f_q)`, i.e.
//! `Q(s) = 1/(tau s + 1)^2` ([`QFilterKind::Eq37`]): its -3 dB point is
//! `sqrt(sqrt 2 - 1) f_q = 0.6436 f_q` (30.9 Hz for f_q = 48 Hz), not f_q. The usual binomial
//! DOB filter `(3 tau s + 1)/(tau s + 1)^3` ([`QFilterKind::Binomial`]) is offered too. Both are
//! discretized by Tustin (no pre-warp) at the controller period.
//!
//! # Observer (Fig. 12, eq 38)
//! With the feed-forward inverse F and the closed-loop plant P (so `P F = 1 + Delta`, where
//! `1 + Delta = (1 + Delta_hat)(1 + Delta_G)` of eqs 32-33) and an output disturbance d,
//! the correction c is added to the reference ahead of the inverse:
//!
//! ```text
//!   u = F (r + c),   c = Q/(1 - Q) (r - y)   <=>   c_k = Q[(r - y) + c]_k
//!   y = (1 + Delta)(r + c) + d
//!   => y (1 + Q Delta) = (1 + Delta) r + (1 - Q) d            (eq 38 without n and u_d)
//!   => e = r - y = (Q - 1)(Delta r + d) / (1 + Q Delta)        (eq 39)
//! ```
//!
//! (Multiply `y = (1+Delta)(r + c) + d` by `1 - Q` and substitute `(1 - Q) c = Q (r - y)`.)
//! Because the Tustin Q has direct feed-through q0, `c_k = q0 (e_k + c_k) + s_k` is an algebraic
//! loop inside the observer; it is solved exactly, `c_k = (q0 e_k + s_k)/(1 - q0)`, so no extra
//! delay is introduced.
//!
//! # Known delay (extension)
//! The same observer written as Fig. 11 with a nominal model is `d_hat = Q (y - P_n u')`,
//! `u' = v - d_hat`; with `P_n = 1` this is exactly the Fig. 12 form above (`u' = r + c`). When
//! the caller knows `P F` contains a pure delay of L samples (the causal ZPETC lag p, a
//! measurement delay), [`DobParams::nominal_delay`] = L uses `P_n = z^-L`: then with an exact
//! model `y = z^-L v + (1 - z^-L Q) d`, so feeding `v = r` advanced by L (the preview inverse)
//! tracks r and rejects a step d. L = 0 is the paper's observer.
//!
//! # The sync correction is not a disturbance (Fig. 11 note)
//! The sync law's correction `s` is added to the loop reference after the tracking chain, so the
//! table follows `y = P (u' + s) + d`: seen by the observer, `P s` is a disturbance, and the
//! observer cancels it (it fights the sync law). The paper's Fig. 11 note keeps the correction out
//! of the observer's input: the caller feeds the observer `y - P s`, the correction through the
//! loop it enters (`control::closed_loop`: the identified model, else `P_n = z^-L`). With an
//! exact model `y - z^-L s = z^-L u' + d`: the observer sees only `d`.

use std::f64::consts::PI;

use crate::Block;
use crate::dsp::c2d::ContinuousTf;
use crate::dsp::poly::Poly;
use crate::dsp::tf::{DiscreteTf, TfError, TfFilter};

/// Errors building the observer; each names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DobError {
    /// A parameter is out of range.
    #[error("{field} = {value}: {reason}")]
    Range {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Discretization failed.
    #[error(transparent)]
    Tf(#[from] TfError),
}

/// Which low-pass Q filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QFilterKind {
    /// Eq 37 as printed, which reduces to `1/(tau s + 1)^2` (-3 dB at 0.644 f_q).
    #[default]
    Eq37,
    /// Binomial `(3 tau s + 1)/(tau s + 1)^3` (unit DC gain, relative degree 2).
    Binomial,
}

/// Validated observer parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DobParams {
    /// Q-filter frequency f_q of eq 37 in Hz (the paper uses 48 Hz); `tau = 1/(2 pi f_q)`.
    pub f_q_hz: f64,
    /// Q filter form.
    pub kind: QFilterKind,
    /// Controller period in seconds.
    pub period_s: f64,
    /// Known pure delay L (samples) of `P F` used as the nominal model; 0 = the paper's Fig. 12.
    pub nominal_delay: usize,
}

impl DobParams {
    /// Validated parameters (f_q positive and below Nyquist, dt positive, L at most 1000).
    pub fn try_new(f_q_hz: f64, kind: QFilterKind, dt: f64, nominal_delay: usize) -> Result<Self, DobError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DobError::Range {
                field: "dt",
                value: dt,
                reason: "must be positive and finite",
            });
        }
        if !(f_q_hz.is_finite() && f_q_hz > 0.0 && f_q_hz < 0.5 / dt) {
            return Err(DobError::Range {
                field: "f_q_hz",
                value: f_q_hz,
                reason: "must be positive and below the Nyquist frequency",
            });
        }
        if nominal_delay > 1000 {
            return Err(DobError::Range {
                field: "nominal_delay",
                value: nominal_delay as f64,
                reason: "must be at most 1000 samples",
            });
        }
        Ok(Self {
            f_q_hz,
            kind,
            period_s: dt,
            nominal_delay,
        })
    }

    /// The continuous Q filter (eq 37 reduced, or the binomial form).
    pub fn q_continuous(&self) -> ContinuousTf {
        let tau = 1.0 / (2.0 * PI * self.f_q_hz);
        let lag = Poly::new(vec![tau, 1.0]);
        let (num, den) = match self.kind {
            QFilterKind::Eq37 => (Poly::constant(1.0), lag.mul(&lag)),
            QFilterKind::Binomial => (Poly::new(vec![3.0 * tau, 1.0]), lag.mul(&lag).mul(&lag)),
        };
        ContinuousTf::try_new(num, den).expect("finite coefficients from a validated f_q")
    }

    /// Q discretized by Tustin at `dt`.
    pub fn q_discrete(&self) -> Result<DiscreteTf, DobError> {
        Ok(self.q_continuous().tustin(self.period_s, None)?)
    }
}

/// What the observer did on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DobStatus {
    /// Correction added to the reference, `c = u' - v`.
    pub correction: f64,
    /// Disturbance estimate `d_hat = -c` (in the units of the output).
    pub disturbance_estimate: f64,
    /// Tracking error seen, `v - y` (L = 0) or `y - z^-L u'` residual (L > 0).
    pub error: f64,
}

/// The simplified disturbance observer of Fig. 12 (see the module docs), with an optional
/// nominal model of the inverse-compensated loop.
///
/// Input `(v, y)`: the reference fed to the observer this tick (r, or r advanced when the
/// nominal model has a delay) and the measured output. Output: the corrected reference
/// `u' = v + c`, to feed the inverse. The nominal model is a causal FIR `P_n = sum_j h_j z^-j`:
/// `[1]` is the paper's Fig. 12 (L = 0), `z^-L` the known delay of [`DobParams::nominal_delay`],
/// and [`DisturbanceObserver::with_nominal_model`] takes any FIR, e.g. the nominal `G G^-1` of
/// the ZPETC inverse times the measurement delay. Then
/// `d_hat = Q (y - P_n u')`, `u' = v - d_hat`; the feed-through of Q and `h_0` make this an
/// algebraic loop, solved exactly:
/// `d_hat = (q0 (y - h_0 v - sum_{j>=1} h_j u'_{k-j}) + s_k) / (1 - q0 h_0)`.
/// With an exact model `y = P_n v + (1 - P_n Q) d`. State preallocated; `step` does not allocate.
#[derive(Debug, Clone)]
pub struct DisturbanceObserver {
    params: DobParams,
    q: TfFilter,
    /// Nominal FIR taps `h_0 ..= h_n`.
    nominal: Vec<f64>,
    /// Past corrected references `u'_{k-1} .. u'_{k-n}`, newest at `head`.
    history: Vec<f64>,
    head: usize,
    status: DobStatus,
}

impl DisturbanceObserver {
    /// Observer for validated parameters; nominal model `z^-L`, `L = nominal_delay`.
    pub fn new(params: DobParams) -> Result<Self, DobError> {
        let mut taps = vec![0.0; params.nominal_delay + 1];
        taps[params.nominal_delay] = 1.0;
        Self::with_nominal_model(params, &taps)
    }

    /// Observer with the nominal loop model `P_n = sum_j taps[j] z^-j` (params.nominal_delay is
    /// ignored). The taps must be finite, at most 1001, and not all zero.
    pub fn with_nominal_model(params: DobParams, taps: &[f64]) -> Result<Self, DobError> {
        let q = TfFilter::new(&params.q_discrete()?)?;
        if taps.is_empty()
            || taps.len() > 1001
            || taps.iter().any(|h| !h.is_finite())
            || taps.iter().all(|h| *h == 0.0)
        {
            return Err(DobError::Range {
                field: "nominal_model",
                value: taps.len() as f64,
                reason: "needs 1 to 1001 finite taps, not all zero",
            });
        }
        if (1.0 - q.feedthrough() * taps[0]).abs() < 1e-9 {
            return Err(DobError::Range {
                field: "f_q_hz",
                value: params.f_q_hz,
                reason: "Q has unit feed-through: the observer loop cannot be solved",
            });
        }
        Ok(Self {
            params,
            q,
            nominal: taps.to_vec(),
            history: vec![0.0; (taps.len() - 1).max(1)],
            head: 0,
            status: DobStatus::default(),
        })
    }

    /// Parameters.
    pub fn params(&self) -> &DobParams {
        &self.params
    }

    /// Nominal model taps `h_0 ..= h_n` of `P_n`.
    pub fn nominal_model(&self) -> &[f64] {
        &self.nominal
    }

    /// Contributions of the last step.
    pub fn status(&self) -> DobStatus {
        self.status
    }
}

impl Block for DisturbanceObserver {
    type Input = (f64, f64);
    type Output = f64;

    fn step(&mut self, (v, y): (f64, f64)) -> f64 {
        if !(v.is_finite() && y.is_finite()) {
            // Hold the last correction on bad samples; never propagate NaN into the drive.
            return v + self.status.correction;
        }
        let len = self.history.len();
        // sum_{j>=1} h_j u'_{k-j}; u'_{k-j} sits j-1 places behind head.
        let past: f64 = self.nominal[1..]
            .iter()
            .enumerate()
            .map(|(i, h)| h * self.history[(self.head + len - i) % len])
            .sum();
        let h0 = self.nominal[0];
        let q0 = self.q.feedthrough();
        let d_hat = (q0 * (y - h0 * v - past) + self.q.pending_output()) / (1.0 - q0 * h0);
        let u = v - d_hat;
        let residual = y - h0 * u - past;
        self.q.step(residual);
        if self.nominal.len() > 1 {
            self.head = (self.head + 1) % len;
            self.history[self.head] = u;
        }
        self.status.error = if self.nominal.len() == 1 { v - y } else { residual };
        self.status.correction = -d_hat;
        self.status.disturbance_estimate = d_hat;
        u
    }

    fn reset(&mut self) {
        self.q.reset();
        self.history.iter_mut().for_each(|h| *h = 0.0);
        self.head = 0;
        self.status = DobStatus::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    const DT: f64 = 1e-3;

    fn params(kind: QFilterKind, l: usize) -> DobParams {
        DobParams::try_new(48.0, kind, DT, l).unwrap()
    }

    #[test]
    fn eq37_q_is_minus_3_db_at_30_9_hz() {
        // Eq 37 reduced (docs/paper-errata.md): |Q(j w)| = 1/(1 + (w tau)^2) = 1/sqrt 2 at
        // w tau = sqrt(sqrt2 - 1): 30.89 Hz.
        let f3 = (2f64.sqrt() - 1.0).sqrt() * 48.0;
        assert!((f3 - 30.9).abs() < 0.01);
        let p = params(QFilterKind::Eq37, 0);
        let qc = p.q_continuous().freq_response(f3).norm();
        assert!((20.0 * qc.log10() + 3.0103).abs() < 1e-3, "{qc}");
        // Tustin at 1 kHz warps the frequency axis by about 0.3 % here: within 0.05 dB.
        let qd = p.q_discrete().unwrap();
        let db = 20.0 * qd.freq_response(f3).norm().log10();
        assert!((db + 3.0103).abs() < 0.05, "{db} dB");
        assert!((qd.dc_gain() - 1.0).abs() < 1e-12);
        // ... and not -3 dB at f_q = 48 Hz: |Q| = 1/2 (-6.02 dB) there.
        let at48 = 20.0 * p.q_continuous().freq_response(48.0).norm().log10();
        assert!((at48 + 6.0206).abs() < 1e-3);
    }

    #[test]
    fn binomial_q_has_unit_dc_gain_and_closed_form_magnitude() {
        // |Q(jw)|^2 = (1 + 9 x^2)/(1 + x^2)^3, x = w tau (closed form).
        let p = params(QFilterKind::Binomial, 0);
        for f in [5.0f64, 48.0, 100.0] {
            let x = f / 48.0;
            let want = ((1.0 + 9.0 * x * x) / (1.0 + x * x).powi(3)).sqrt();
            assert!((p.q_continuous().freq_response(f).norm() - want).abs() < 1e-12);
        }
        assert!((p.q_discrete().unwrap().dc_gain() - 1.0).abs() < 1e-12);
    }

    /// Linear loop: inverse then plant with F = 1/P exactly (P minimum phase, biproper); the
    /// measurement of tick k is the plant output of tick k-1, so the loop seen by the observer is
    /// `1 + Delta = z^-1`.
    fn plant_and_inverse() -> (TfFilter, TfFilter) {
        let p = DiscreteTf::from_coeffs(vec![0.1, -0.05], vec![1.0, -0.9], DT).unwrap();
        let f = DiscreteTf::from_coeffs(vec![1.0, -0.9], vec![0.1, -0.05], DT).unwrap();
        (TfFilter::new(&p).unwrap(), TfFilter::new(&f).unwrap())
    }

    #[test]
    fn fig12_loop_matches_the_eq38_closed_form() {
        // Closed form (module docs) with 1 + Delta = z^-1 and Q = nq/dq:
        //   y = [dq r + z (dq - nq) d] / (z dq + nq (1 - z)).
        let p = params(QFilterKind::Eq37, 0);
        let q = p.q_discrete().unwrap();
        let (nq, dq) = (q.num.clone(), q.den.clone());
        let z = Poly::new(vec![1.0, 0.0]);
        let one_minus_z = Poly::new(vec![-1.0, 1.0]);
        let den = z.mul(&dq).add(&nq.mul(&one_minus_z));
        let y_r = DiscreteTf::try_new(dq.clone(), den.clone(), DT).unwrap();
        let y_d = DiscreteTf::try_new(z.mul(&dq.sub(&nq)), den, DT).unwrap();

        let n = 600;
        let r: Vec<f64> = (0..n).map(|k| (2.0 * PI * 5.0 * k as f64 * DT).sin()).collect();
        let d: Vec<f64> = (0..n).map(|k| if k >= 100 { 0.3 } else { 0.0 }).collect();
        let want_r = TfFilter::new(&y_r).unwrap().filter_slice(&r);
        let want_d = TfFilter::new(&y_d).unwrap().filter_slice(&d);

        let (mut plant, mut inverse) = plant_and_inverse();
        let mut dob = DisturbanceObserver::new(p).unwrap();
        let mut u_prev_out = 0.0; // plant output from last tick's drive (one-sample delay)
        for k in 0..n {
            let y = u_prev_out + d[k];
            let want = want_r[k] + want_d[k];
            assert!((y - want).abs() < 1e-9, "k={k}: {y} vs {want}");
            let corrected = dob.step((r[k], y));
            let u = inverse.step(corrected);
            u_prev_out = plant.step(u);
        }
        // Q(1) = 1: the step disturbance is rejected in steady state (error -> 0).
        assert!(want_d[n - 1].abs() < 1e-6);
    }

    #[test]
    fn with_known_delay_and_exact_model_error_is_one_minus_delayed_q_times_d() {
        // Nominal delay L = 1 equals the loop's P F = z^-1. Feeding v = r[k+1]:
        // y = r + (1 - z^-1 Q) d, so e = r - y = -(1 - s_{k-1-k0}) d for a step at k0, with s the
        // step response of Q_d, here computed by a difference equation written out in the test.
        let p = params(QFilterKind::Eq37, 1);
        let q = p.q_discrete().unwrap();
        let (b, a) = (q.num.coeffs().to_vec(), q.den.coeffs().to_vec());
        let n = 400;
        let k0 = 50;
        let mut s = vec![0.0; n];
        for k in 0..n {
            let x = |j: usize| if k >= j { 1.0 } else { 0.0 };
            let mut acc = b[0] * x(0) + b[1] * x(1) + b[2] * x(2);
            if k >= 1 {
                acc -= a[1] * s[k - 1];
            }
            if k >= 2 {
                acc -= a[2] * s[k - 2];
            }
            s[k] = acc / a[0];
        }
        let r = |k: usize| 0.5 * (2.0 * PI * 3.0 * k as f64 * DT).sin();
        let d0 = -0.2;
        let (mut plant, mut inverse) = plant_and_inverse();
        let mut dob = DisturbanceObserver::new(p).unwrap();
        let mut prev = 0.0;
        for k in 0..n {
            let d = if k >= k0 { d0 } else { 0.0 };
            let y = prev + d;
            let e = r(k) - y;
            let want = if k < k0 {
                0.0
            } else if k == k0 {
                -d0
            } else {
                -(1.0 - s[k - 1 - k0]) * d0
            };
            // r(k) - y has the tracking part exactly zero only after the inverse's start-up.
            if k > 5 {
                assert!((e - want).abs() < 1e-9, "k={k}: {e} vs {want}");
            }
            let u = inverse.step(dob.step((r(k + 1), y)));
            prev = plant.step(u);
        }
        // The continuous closed form (1 + t/tau) e^{-t/tau} of the error decay: close to it.
        let tau = 1.0 / (2.0 * PI * 48.0);
        let t = 0.02;
        let disc = 1.0 - s[(t / DT) as usize - 1];
        let cont = (1.0 + t / tau) * (-t / tau).exp();
        assert!((disc - cont).abs() < 0.01, "{disc} vs {cont}");
        assert!(dob.status().disturbance_estimate.abs() > 0.99 * d0.abs());
    }

    #[test]
    fn fir_nominal_model_with_exact_loop_leaves_one_minus_pn_q_times_d() {
        // Loop u' -> y is exactly the FIR P_n = 0.3 z^-1 + 0.7 z^-2 (a known delay spread) and
        // the observer's nominal model is the same FIR. Closed form (struct docs):
        // y = P_n v + (1 - P_n Q) d, with (1 - P_n Q) = (dq - pn nq)/dq built by polynomial
        // algebra here (pn = 0.3 z + 0.7 over z^2).
        let p = params(QFilterKind::Eq37, 0);
        let taps = [0.0, 0.3, 0.7];
        let q = p.q_discrete().unwrap();
        let z2 = Poly::new(vec![1.0, 0.0, 0.0]);
        let pn = Poly::new(vec![0.3, 0.7]);
        let num = z2.mul(&q.den).sub(&pn.mul(&q.num));
        let den = z2.mul(&q.den);
        let sens = DiscreteTf::try_new(num, den, DT).unwrap();
        let n = 500;
        let v: Vec<f64> = (0..n).map(|k| (2.0 * PI * 4.0 * k as f64 * DT).sin()).collect();
        let d: Vec<f64> = (0..n).map(|k| if k >= 80 { 0.25 } else { 0.0 }).collect();
        let want_d = TfFilter::new(&sens).unwrap().filter_slice(&d);
        let mut dob = DisturbanceObserver::with_nominal_model(p, &taps).unwrap();
        let (mut u1, mut u2) = (0.0, 0.0); // u'_{k-1}, u'_{k-2}
        let (mut v1, mut v2) = (0.0, 0.0);
        for k in 0..n {
            let y = 0.3 * u1 + 0.7 * u2 + d[k];
            let want = 0.3 * v1 + 0.7 * v2 + want_d[k];
            assert!((y - want).abs() < 1e-9, "k={k}: {y} vs {want}");
            let u = dob.step((v[k], y));
            (u2, u1) = (u1, u);
            (v2, v1) = (v1, v[k]);
        }
        // The delay-only constructor is the FIR [0, .., 0, 1].
        let a = DisturbanceObserver::new(params(QFilterKind::Eq37, 3)).unwrap();
        assert_eq!(a.nominal_model(), &[0.0, 0.0, 0.0, 1.0]);
        assert!(DisturbanceObserver::with_nominal_model(p, &[0.0, f64::NAN]).is_err());
    }

    /// Steady-state error amplitude of the observer around a pure `z^-P` loop (the causal
    /// ZPETC at its best, eq 30 = 1) on a unit sine at `f_hz`, simulated; with the observer's
    /// nominal delay `l`.
    fn sine_error_around_pure_delay(p_delay: usize, l: usize, f_hz: f64) -> f64 {
        let mut dob = DisturbanceObserver::new(params(QFilterKind::Eq37, l)).unwrap();
        let mut line = std::collections::VecDeque::from(vec![0.0; p_delay]);
        let n = 4000;
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let r = (2.0 * PI * f_hz * k as f64 * DT).sin();
            let y = line[0]; // the loop's output now: its input of P ticks ago
            let v = dob.step((r, y));
            line.pop_front();
            line.push_back(v);
            if k >= n / 2 {
                peak = peak.max((r - y).abs());
            }
        }
        peak
    }

    #[test]
    fn around_the_causal_inverses_lag_the_printed_observer_cannot_beat_feed_forward() {
        // Closed form (eq 39 with 1 + Delta = z^-P, no d): the printed observer (L = 0) gives
        // e/r = (1 - Q)(1 - z^-P) / (1 - Q + z^-P Q); the delay-matched one (L = P) sees no
        // disturbance and leaves the feed-forward's own 1 - z^-P. P = 4 is G_d's (eq 43) lag;
        // tools/golden/dob_causal_floor.py tabulates both over f_q (0.540 and 0.497 at 20 Hz).
        let p_delay = 4;
        let f = 20.0;
        let q = params(QFilterKind::Eq37, 0)
            .q_discrete()
            .unwrap()
            .freq_response(f);
        let zp = Complex::from_polar(1.0, -2.0 * PI * f * DT * p_delay as f64);
        let one = Complex::new(1.0, 0.0);
        let printed = ((one - q) * (one - zp) / (one - q + zp * q)).norm();
        let floor = (one - zp).norm();
        let (sim_printed, sim_matched) = (
            sine_error_around_pure_delay(p_delay, 0, f),
            sine_error_around_pure_delay(p_delay, p_delay, f),
        );
        // Sampled peak of a 20 Hz sine at 1 kHz: within 1 - cos(pi/50) = 0.2 % of the amplitude.
        assert!(
            (sim_printed - printed).abs() < 0.003,
            "{sim_printed} vs {printed}"
        );
        assert!((sim_matched - floor).abs() < 0.003, "{sim_matched} vs {floor}");
        assert!(printed > floor, "printed {printed} vs floor {floor}");
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let err = DobParams::try_new(600.0, QFilterKind::Eq37, DT, 0).unwrap_err();
        assert!(err.to_string().starts_with("f_q_hz"));
        let err = DobParams::try_new(48.0, QFilterKind::Eq37, 0.0, 0).unwrap_err();
        assert!(err.to_string().starts_with("dt"));
    }

    #[test]
    fn nan_measurement_holds_the_last_correction() {
        let mut dob = DisturbanceObserver::new(params(QFilterKind::Eq37, 0)).unwrap();
        dob.step((1.0, 0.5));
        let c = dob.status().correction;
        assert_eq!(dob.step((1.0, f64::NAN)), 1.0 + c);
    }

    /// Closed form: a plant that is exactly the nominal model, `y = z^-L (u' + s)`, with a sync
    /// correction `s` added after the observer. Fed `y - z^-L s`, the observer's disturbance
    /// estimate is 0 at every sample (to rounding) and its output is `v`; fed `y`, it sees
    /// `z^-L s` as a disturbance and cancels it.
    #[test]
    fn the_sync_correction_through_the_nominal_model_is_not_a_disturbance() {
        // L >= 1: with L = 0 the exact plant y_k = u'_k + s_k closes an algebraic loop.
        for l in [1usize, 4, 7] {
            let run = |subtract: bool| {
                let mut dob = DisturbanceObserver::new(params(QFilterKind::Eq37, l)).unwrap();
                let delay = |n| TfFilter::new(&DiscreteTf::delay(n, DT).unwrap()).unwrap();
                let mut nominal = delay(l);
                // The plant: y_k = (u' + s)_{k-L}, y_k computed at the end of sample k - 1.
                let mut plant = delay(l - 1);
                let mut y = 0.0;
                let mut worst: f64 = 0.0;
                for k in 0..2000 {
                    let t = k as f64 * DT;
                    let v = (2.0 * PI * 3.0 * t).sin();
                    let s = 0.3 * (2.0 * PI * 11.0 * t).sin() + if k >= 500 { 0.2 } else { 0.0 };
                    let s_n = nominal.step(s);
                    let u = dob.step((v, if subtract { y - s_n } else { y }));
                    worst = worst.max(dob.status().disturbance_estimate.abs());
                    if subtract {
                        assert!((u - v).abs() < 1e-12, "L {l} k {k}: {u} vs {v}");
                    }
                    y = plant.step(u + s);
                }
                worst
            };
            let (with, without) = (run(true), run(false));
            assert!(with < 1e-12, "L {l}: {with}");
            assert!(without > 0.1, "L {l}: {without}");
        }
    }
}
