//! Zero-phase-error tracking controller (ZPETC) inverse, eqs 24-31: causal (eq 25) and preview forms.
//!
//! The identified model is factored as (eq 24, with the leading gain made explicit)
//!
//! ```text
//! G(z) = K N+(z) N-(z) / M(z)       N+, N-, M monic; N- holds the p zeros with |z| >= 1
//! ```
//!
//! and its approximate inverse is eq 25, which with `N-(z^-1) z^p = rev(N-)(z)` (the reversed
//! polynomial) is, in descending powers of z,
//!
//! ```text
//!                M(z) rev(N-)(z)
//! G^-1(z) = ---------------------------------      r = deg M - deg(N+ N-) (relative degree of G)
//!           K N-(1)^2 z^(2p + r) N+(z)
//! ```
//!
//! For the paper's models r = 0 and this is eq 25 exactly. Then (eqs 26-30)
//! `G G^-1 = z^-(p+r) N-(z) N-(z^-1) / N-(1)^2`: on the unit circle its phase is `-(p+r) w T`
//! (eq 29, a pure lag of p + r samples, not zero phase) and its magnitude is eq 30,
//! `prod_i |e^{jwT} - z_i|^2 / |1 - z_i|^2` over the unstable zeros `z_i`.
//!
//! Tomizuka's zero-phase form feeds the same filter the reference `p + r` samples ahead
//! ([`PreviewInverse`], [`Zpetc::apply_preview`]): `G G^-1_preview` is then real and positive
//! (phase 0). Waveform replication knows the whole reference, so it can do that; a live
//! reference uses [`CausalInverse`] and accepts the lag.
//!
//! Zeros with `|z| >= 1 - 1e-9` count as unstable (on-circle included, tolerance for rounding in
//! the root finder). A zero at z = 1 makes `N-(1) = 0`: no DC-normalised inverse exists (error).

use std::f64::consts::PI;

use nalgebra::Complex;

use crate::Block;
use crate::analysis::phase::wrap_deg;
use crate::dsp::poly::Poly;
use crate::dsp::tf::{DiscreteTf, TfError, TfFilter};

/// Zeros with modulus at least `1 - UNIT_CIRCLE_TOL` are treated as unstable.
pub const UNIT_CIRCLE_TOL: f64 = 1e-9;

/// Errors designing a ZPETC inverse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZpetcError {
    /// The model has more zeros than poles.
    #[error("the model is not causal (num degree {num} > den degree {den})")]
    Improper {
        /// Degree of num.
        num: usize,
        /// Degree of den.
        den: usize,
    },
    /// The numerator is zero.
    #[error("the model's numerator is zero")]
    ZeroGain,
    /// A zero at z = 1 (the model blocks DC), so N-(1) = 0.
    #[error("the model has a zero at z = 1 (it blocks DC): N-(1) = 0, no normalised inverse")]
    ZeroAtOne,
    /// Root finding or filter construction failed.
    #[error(transparent)]
    Tf(#[from] TfError),
    /// A gain-compensation parameter is out of range.
    #[error("gain compensation `{field}`: {reason}")]
    Compensation {
        /// Field name.
        field: &'static str,
        /// Why it is rejected.
        reason: &'static str,
    },
}

/// A designed ZPETC inverse of a discrete model.
#[derive(Debug, Clone)]
pub struct Zpetc {
    model: DiscreteTf,
    gain: f64,
    stable_zeros: Vec<Complex<f64>>,
    unstable_zeros: Vec<Complex<f64>>,
    relative_degree: usize,
    inverse: DiscreteTf,
}

impl Zpetc {
    /// Factor `model` (eq 24) and build the causal inverse (eq 25).
    pub fn design(model: &DiscreteTf) -> Result<Self, ZpetcError> {
        if model.num.is_zero() {
            return Err(ZpetcError::ZeroGain);
        }
        let (m, n) = (model.num.degree(), model.den.degree());
        if m > n {
            return Err(ZpetcError::Improper { num: m, den: n });
        }
        let zeros = model.zeros();
        if zeros.len() != m {
            return Err(TfError::Roots("num").into());
        }
        let (unstable, stable): (Vec<_>, Vec<_>) =
            zeros.into_iter().partition(|z| z.norm() >= 1.0 - UNIT_CIRCLE_TOL);
        let gain = model.num.leading() / model.den.leading();
        let n_minus = Poly::from_roots(&unstable);
        let n_plus = Poly::from_roots(&stable);
        let n_minus_at_1 = n_minus.eval(1.0);
        if n_minus_at_1.abs() <= 1e-12 * n_minus.coeffs().iter().map(|c| c.abs()).sum::<f64>() {
            return Err(ZpetcError::ZeroAtOne);
        }
        let p = unstable.len();
        let r = n - m;
        let m_monic = model.den.scale(1.0 / model.den.leading());
        let num = m_monic
            .mul(&n_minus.reversed())
            .scale(1.0 / (gain * n_minus_at_1 * n_minus_at_1));
        let den = Poly::monomial(2 * p + r).mul(&n_plus);
        let inverse = DiscreteTf::try_new(num, den, model.dt)?;
        Ok(Self {
            model: model.clone(),
            gain,
            stable_zeros: stable,
            unstable_zeros: unstable,
            relative_degree: r,
            inverse,
        })
    }

    /// The model that was inverted.
    pub fn model(&self) -> &DiscreteTf {
        &self.model
    }

    /// Leading gain K of eq 24 (num/den leading coefficients).
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Zeros with |z| < 1 (the factor N+, cancelled by the inverse).
    pub fn stable_zeros(&self) -> &[Complex<f64>] {
        &self.stable_zeros
    }

    /// Zeros with |z| >= 1 (the factor N-, not cancelled).
    pub fn unstable_zeros(&self) -> &[Complex<f64>] {
        &self.unstable_zeros
    }

    /// p of eq 25: the number of unstable zeros.
    pub fn unstable_count(&self) -> usize {
        self.unstable_zeros.len()
    }

    /// Relative degree r of the model (0 for the paper's eq 43).
    pub fn relative_degree(&self) -> usize {
        self.relative_degree
    }

    /// Samples of lag of the causal form, and of preview of the zero-phase form: `p + r`.
    pub fn preview_samples(&self) -> usize {
        self.unstable_count() + self.relative_degree
    }

    /// The causal inverse of eq 25 as a transfer function (den monic).
    pub fn inverse_tf(&self) -> &DiscreteTf {
        &self.inverse
    }

    /// Magnitude and phase (degrees, wrapped to (-180, 180]) of `G G^-1` at `f_hz`, causal form.
    /// Evaluated numerically from the two transfer functions.
    pub fn check(&self, f_hz: f64) -> (f64, f64) {
        let v = self.model.freq_response(f_hz) * self.inverse.freq_response(f_hz);
        (v.norm(), wrap_deg(v.arg().to_degrees()))
    }

    /// As [`Zpetc::check`] for the preview (zero-phase) form: `G G^-1 z^(p+r)`.
    pub fn check_preview(&self, f_hz: f64) -> (f64, f64) {
        let w = 2.0 * PI * f_hz * self.model.dt;
        let lead = Complex::from_polar(1.0, w * self.preview_samples() as f64);
        let v = self.model.freq_response(f_hz) * self.inverse.freq_response(f_hz) * lead;
        (v.norm(), wrap_deg(v.arg().to_degrees()))
    }

    /// Eq 30 in closed form from the unstable zeros alone:
    /// `prod_i |e^{jwT} - z_i|^2 / |1 - z_i|^2` (the paper writes `z_i = -a_i`).
    pub fn eq30_magnitude(&self, f_hz: f64) -> f64 {
        let e = Complex::from_polar(1.0, 2.0 * PI * f_hz * self.model.dt);
        self.unstable_zeros
            .iter()
            .map(|z| (e - z).norm_sqr() / (Complex::new(1.0, 0.0) - z).norm_sqr())
            .product()
    }

    /// The runtime causal inverse (eq 25): lag of [`Zpetc::preview_samples`] samples.
    pub fn causal_inverse(&self) -> CausalInverse {
        CausalInverse {
            filter: TfFilter::new(&self.inverse).expect("the inverse is biproper by construction"),
            lag: self.preview_samples(),
        }
    }

    /// The runtime preview (zero-phase) inverse.
    pub fn preview_inverse(&self) -> PreviewInverse {
        PreviewInverse {
            inner: self.causal_inverse(),
        }
    }

    /// The nominal inverse-compensated loop `G G^-1` of the causal form as a causal FIR in
    /// `z^-1`: `z^-(p+r) N-(z) N-(z^-1) / N-(1)^2` (eqs 26-30), taps `h[j]` at delay j,
    /// `j = 0 ..= 2p + r`, summing to 1 (unit DC gain). Its magnitude is eq 30 and its phase
    /// `-(p+r) w T`. This is the nominal model of the loop the disturbance observer sees behind
    /// the inverse (eqs 32-36 define `Delta` as the departure from it).
    pub fn nominal_loop_fir(&self) -> Vec<f64> {
        let n_minus = Poly::from_roots(&self.unstable_zeros);
        let at_1 = n_minus.eval(1.0);
        let sym = n_minus.mul(&n_minus.reversed()).scale(1.0 / (at_1 * at_1));
        let mut taps = vec![0.0; self.relative_degree];
        taps.extend_from_slice(sym.coeffs());
        taps
    }

    /// Design the extended-bandwidth gain compensation of the preview form (see
    /// [`GainCompensation`]) for this inverse.
    pub fn gain_compensation(&self, params: &GainCompensationParams) -> Result<GainCompensation, ZpetcError> {
        GainCompensation::design(params, self.model.dt, |f| self.eq30_magnitude(f))
    }

    /// The preview inverse with the gain compensation in series: `F(z) z^-M C(z)`, preview
    /// `p + r + M`. Fed `r[k + p + r + M]` it gives `G u = C(w) eq30(w) r` with zero phase.
    pub fn compensated_preview_inverse(&self, c: &GainCompensation) -> PreviewInverse {
        let m = c.half_length();
        // z^-M C(z) = sum_{k=0..2M} c_|k-M| z^-k = [c_M .. c_0 .. c_M] / z^(2M).
        let fir: Vec<f64> = (0..=2 * m).map(|k| c.taps()[k.abs_diff(m)]).collect();
        let num = self.inverse.num.mul(&Poly::new(fir));
        let den = self.inverse.den.mul(&Poly::monomial(2 * m));
        let tf = DiscreteTf::try_new(num, den, self.model.dt).expect("finite product of finite filters");
        PreviewInverse {
            inner: CausalInverse {
                filter: TfFilter::new(&tf).expect("biproper by construction"),
                lag: self.preview_samples() + m,
            },
        }
    }

    /// Offline zero-phase inverse of a whole reference: `u[k] = F(r)[k + P]` with F the causal
    /// filter and P = [`Zpetc::preview_samples`]; the reference is extended past its end by
    /// holding its last value for the final P samples.
    pub fn apply_preview(&self, reference: &[f64]) -> Vec<f64> {
        let lead = self.preview_samples();
        let mut f = self.causal_inverse();
        let last = reference.last().copied().unwrap_or(0.0);
        reference
            .iter()
            .copied()
            .chain(std::iter::repeat_n(last, lead))
            .map(|r| f.step(r))
            .skip(lead)
            .collect()
    }
}

/// Causal ZPETC inverse (eq 25) as a block: feed `r[k]`, get the drive `u[k]`. The plant's
/// output then follows `r` with a lag of [`CausalInverse::lag`] samples.
#[derive(Debug, Clone)]
pub struct CausalInverse {
    filter: TfFilter,
    lag: usize,
}

impl CausalInverse {
    /// Samples by which `G G^-1` lags (p + r).
    pub fn lag(&self) -> usize {
        self.lag
    }
}

impl Block for CausalInverse {
    type Input = f64;
    type Output = f64;
    fn step(&mut self, r: f64) -> f64 {
        self.filter.step(r)
    }
    fn reset(&mut self) {
        self.filter.reset();
    }
}

/// Preview (Tomizuka zero-phase) ZPETC inverse: the same filter, fed the reference P samples
/// ahead (P = [`PreviewInverse::preview`]).
///
/// How the caller drives it: before tick 0 call [`PreviewInverse::prime`] with
/// `r[0..P]`; at tick k call `step(r[k + P])` and apply the result as `u[k]`. Then
/// `G u` has zero phase with respect to `r` (magnitude eq 30). Near the end of a finite
/// record, feed the last value (or the known continuation).
#[derive(Debug, Clone)]
pub struct PreviewInverse {
    inner: CausalInverse,
}

impl PreviewInverse {
    /// Samples of preview needed (p + r).
    pub fn preview(&self) -> usize {
        self.inner.lag
    }

    /// Feed the first P reference samples `r[0..P]` (outputs discarded).
    pub fn prime(&mut self, first: &[f64]) {
        for &r in first {
            self.inner.step(r);
        }
    }
}

impl Block for PreviewInverse {
    type Input = f64;
    type Output = f64;
    /// Input: `r[k + P]`; output: `u[k]`.
    fn step(&mut self, r_ahead: f64) -> f64 {
        self.inner.step(r_ahead)
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// Parameters of the extended-bandwidth gain compensation ([`GainCompensation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainCompensationParams {
    /// Upper edge of the band where `C(w) eq30(w) = 1` is asked for, Hz.
    pub band_hz: f64,
    /// From here up `C(w) = 1` is asked for (no amplification), Hz; above `band_hz`.
    pub stop_hz: f64,
    /// Half-length M of the symmetric FIR (2M + 1 taps).
    pub half_length: usize,
    /// Cap on the compensating gain `1/eq30` inside the band (a zero very close to the unit
    /// circle inside the band cannot be compensated).
    pub max_gain: f64,
}

impl GainCompensationParams {
    /// Defaults for the tracking chain at 1 kHz: `C eq30 = 1` to 35 Hz, `min(eq30, 1)` from
    /// 150 Hz up, M = 16 (16 ms more preview, and 16 samples more in the observer's nominal
    /// delay), C at most 10. Chosen on the default plant among M = 8..24, band 30-40 Hz, stop
    /// 70-200 Hz (docs/tracking-results.md): a longer FIR lengthens the observer's loop delay, a
    /// narrow transition rings, and some settings (M = 16, 30/200 Hz) leave the observer loop
    /// unstable on table 1: re-check after re-identifying a different plant.
    pub fn tracking_defaults() -> Self {
        Self {
            band_hz: 35.0,
            stop_hz: 150.0,
            half_length: 16,
            max_gain: 10.0,
        }
    }

    /// Check every field at sample period `dt` (the error names it).
    pub fn validate(&self, dt: f64) -> Result<(), ZpetcError> {
        let nyquist = 0.5 / dt;
        let bad = |field: &'static str, reason: &'static str| Err(ZpetcError::Compensation { field, reason });
        if !(self.band_hz.is_finite() && self.band_hz > 0.0 && self.band_hz < nyquist) {
            return bad("band_hz", "must be between 0 and the Nyquist frequency");
        }
        if !(self.stop_hz.is_finite() && self.stop_hz > self.band_hz && self.stop_hz <= nyquist) {
            return bad(
                "stop_hz",
                "must be above band_hz and at most the Nyquist frequency",
            );
        }
        if !(1..=500).contains(&self.half_length) {
            return bad("half_length", "must be 1 ..= 500");
        }
        if !(self.max_gain.is_finite() && self.max_gain >= 1.0) {
            return bad("max_gain", "must be at least 1");
        }
        Ok(())
    }
}

/// Extended-bandwidth ZPETC (Torfs, De Schutter and Swevers 1992, "Extended bandwidth zero
/// phase error tracking control of nonminimal phase systems", ASME JDSMC 114): a symmetric
/// (zero-phase) FIR `C(w) = c_0 + 2 sum_{j=1..M} c_j cos(j w T)` in series with the preview
/// inverse, fitted by weighted least squares on a frequency grid so that the product
/// `C(w) eq30(w)` is 1 over `0 <= f <= band_hz` (C capped at `max_gain`) and
/// `min(eq30(w), 1)` for `f >= stop_hz` (weight 0.3; the transition band is free): above the
/// band C leaves eq 30 alone where it is below 1 and flattens it where the reflected zeros make
/// it grow (up to 1e5 near Nyquist for zeros close to z = 1 or the unit circle), so the inverse
/// no longer amplifies sensor noise and the observer's correction there. ZPETC leaves the magnitude error of eq 30; an unstable zero close
/// to the unit circle makes it large inside the band (a lightly damped anti-resonance that the
/// identification puts just outside the circle: eq 30 is 0.77 at 20 Hz for a pair at |z| = 1.01,
/// 65 Hz). `C` restores unit gain with zero phase, so it needs the reference M samples ahead:
/// offline (waveform replication) it is applied to the whole reference
/// ([`GainCompensation::apply`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GainCompensation {
    /// `c_0 ..= c_M`.
    taps: Vec<f64>,
    dt: f64,
}

impl GainCompensation {
    /// Weighted least-squares design against `eq30(f_hz)` (module docs).
    pub fn design(
        params: &GainCompensationParams,
        dt: f64,
        eq30: impl Fn(f64) -> f64,
    ) -> Result<Self, ZpetcError> {
        params.validate(dt)?;
        let m = params.half_length;
        let nyquist = 0.5 / dt;
        let grid = 2000;
        let mut normal = nalgebra::DMatrix::<f64>::zeros(m + 1, m + 1);
        let mut rhs = nalgebra::DVector::<f64>::zeros(m + 1);
        let mut basis = vec![0.0; m + 1];
        for g in 0..=grid {
            let f = nyquist * g as f64 / grid as f64;
            let h = eq30(f).max(0.0);
            // Targets for the product C(w) eq30(w).
            let (target, weight) = if f <= params.band_hz {
                ((h * params.max_gain).min(1.0), 1.0)
            } else if f >= params.stop_hz {
                (h.min(1.0), 0.3)
            } else {
                continue;
            };
            let w = 2.0 * PI * f * dt;
            basis[0] = h;
            for (j, b) in basis.iter_mut().enumerate().skip(1) {
                *b = 2.0 * h * (j as f64 * w).cos();
            }
            for i in 0..=m {
                rhs[i] += weight * basis[i] * target;
                for j in 0..=m {
                    normal[(i, j)] += weight * basis[i] * basis[j];
                }
            }
        }
        let taps = normal
            .svd(true, true)
            .solve(&rhs, 1e-12)
            .map_err(|_| ZpetcError::Compensation {
                field: "half_length",
                reason: "the least-squares problem is singular",
            })?;
        Ok(Self {
            taps: taps.iter().copied().collect(),
            dt,
        })
    }

    /// Half-length M (the preview it needs).
    pub fn half_length(&self) -> usize {
        self.taps.len() - 1
    }

    /// `c_0 ..= c_M`.
    pub fn taps(&self) -> &[f64] {
        &self.taps
    }

    /// `C(w)` at `f_hz` (real: zero phase).
    pub fn response(&self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz * self.dt;
        self.taps[0]
            + self.taps[1..]
                .iter()
                .enumerate()
                .map(|(j, c)| 2.0 * c * ((j + 1) as f64 * w).cos())
                .sum::<f64>()
    }

    /// Apply C to a whole signal, zero phase: `y[k] = c_0 x[k] + sum_j c_j (x[k-j] + x[k+j])`,
    /// the signal extended by holding its first and last values.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        if n == 0 {
            return Vec::new();
        }
        let at = |i: isize| x[i.clamp(0, n as isize - 1) as usize];
        (0..n as isize)
            .map(|k| {
                self.taps[0] * x[k as usize]
                    + self.taps[1..]
                        .iter()
                        .enumerate()
                        .map(|(j, c)| {
                            let j = j as isize + 1;
                            c * (at(k - j) + at(k + j))
                        })
                        .sum::<f64>()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::models as paper;

    /// Frequencies of the check, 0.1 to 100 Hz.
    const CHECK_HZ: [f64; 9] = [0.1, 0.5, 1.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0];

    /// Golden expansion of eq 44 by numpy.polymul of the printed factors
    /// (`tools/golden/tracking_eq44.py`).
    const GOLDEN: &str = include_str!("../../tests/data/tracking_eq44.json");

    fn golden(model: &str, key: &str) -> Vec<f64> {
        // Minimal extraction without a JSON dependency in the library: the arrays are flat.
        let start = GOLDEN.find(&format!("\"{model}\"")).unwrap();
        let rest = &GOLDEN[start..];
        let k = rest.find(&format!("\"{key}\"")).unwrap();
        let rest = &rest[k..];
        let open = rest.find('[').unwrap();
        let close = rest.find(']').unwrap();
        rest[open + 1..close]
            .split(',')
            .map(|s| s.trim().parse().unwrap())
            .collect()
    }

    fn assert_4_significant(got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        let scale = want.iter().fold(0.0f64, |m, w| m.max(w.abs()));
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() <= 5e-5 * w.abs() + 1e-12 * scale,
                "{g} vs {w} (4 significant digits)"
            );
        }
    }

    #[test]
    fn gd_inverse_reproduces_eq44_expansion() {
        let z = Zpetc::design(&paper::g_d()).unwrap();
        assert_eq!(z.unstable_count(), 4);
        assert_eq!(z.preview_samples(), 4);
        assert_4_significant(z.inverse_tf().num.coeffs(), &golden("paper-gd", "inverse_num"));
        assert_4_significant(z.inverse_tf().den.coeffs(), &golden("paper-gd", "inverse_den"));
        // |z| of the unstable pairs: 1.169 and 2.723 (sqrt of 1.366 and 7.417).
        let mut mods: Vec<f64> = z.unstable_zeros().iter().map(|z| z.norm()).collect();
        mods.sort_by(f64::total_cmp);
        assert!((mods[0] - 1.366f64.sqrt()).abs() < 1e-9 && (mods[3] - 7.417f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn gd2_inverse_reproduces_eq44_expansion_with_corrected_gain_sign() {
        let g = paper::g_d2();
        // With the gain negated the DC gain is +1.026 (docs/paper-errata.md, "Eq 43").
        assert!((g.dc_gain() - 1.026).abs() < 5e-4, "{}", g.dc_gain());
        let z = Zpetc::design(&g).unwrap();
        assert_eq!(z.unstable_count(), 3);
        assert_4_significant(z.inverse_tf().num.coeffs(), &golden("paper-gd2", "inverse_num"));
        assert_4_significant(z.inverse_tf().den.coeffs(), &golden("paper-gd2", "inverse_den"));
    }

    #[test]
    fn check_phase_is_minus_p_w_t_and_magnitude_is_eq30() {
        for (g, p) in [(paper::g_d(), 4.0), (paper::g_d2(), 3.0)] {
            let z = Zpetc::design(&g).unwrap();
            for f in CHECK_HZ {
                let (mag, phase) = z.check(f);
                let want_phase = wrap_deg(-p * 2.0 * PI * f * 1e-3 * 180.0 / PI);
                assert!(
                    (phase - want_phase).abs() < 0.5,
                    "{f} Hz: {phase} vs {want_phase}"
                );
                let want_mag = z.eq30_magnitude(f);
                assert!((mag / want_mag - 1.0).abs() < 1e-3, "{f} Hz: {mag} vs {want_mag}");
                let (pmag, pphase) = z.check_preview(f);
                assert!(pphase.abs() < 0.5 && (pmag / want_mag - 1.0).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn eq30_for_real_zero_matches_the_printed_formula() {
        // One real unstable zero z = -a: eq 30 (a^2 + 2 a cos wT + 1)/(a^2 + 2a + 1), as printed.
        let a = -2.5; // zero at z = 2.5
        let g = DiscreteTf::from_coeffs(vec![1.0, a], vec![1.0, -0.5, 0.0], 1e-3).unwrap();
        let z = Zpetc::design(&g).unwrap();
        assert_eq!(z.unstable_count(), 1);
        assert_eq!(z.relative_degree(), 1);
        for f in [1.0, 50.0, 200.0] {
            let wt = 2.0 * PI * f * 1e-3;
            let want = (a * a + 2.0 * a * wt.cos() + 1.0) / (a * a + 2.0 * a + 1.0);
            assert!((z.eq30_magnitude(f) - want).abs() < 1e-12);
            let (mag, _) = z.check(f);
            assert!((mag - want).abs() < 1e-9);
        }
    }

    /// Steady-state sine through inverse then model: y = eq30 * r delayed by `lag` samples.
    fn sine_through(z: &Zpetc, preview: bool, f: f64) -> (Vec<f64>, Vec<f64>) {
        let n = 3000;
        let r: Vec<f64> = (0..n).map(|k| (2.0 * PI * f * k as f64 * 1e-3).sin()).collect();
        let u = if preview {
            z.apply_preview(&r)
        } else {
            z.causal_inverse().filter_all(&r)
        };
        let y = TfFilter::new(z.model()).unwrap().filter_slice(&u);
        (r, y)
    }

    trait FilterAll {
        fn filter_all(self, x: &[f64]) -> Vec<f64>;
    }
    impl FilterAll for CausalInverse {
        fn filter_all(mut self, x: &[f64]) -> Vec<f64> {
            x.iter().map(|&v| self.step(v)).collect()
        }
    }

    #[test]
    fn nominal_loop_fir_is_model_times_causal_inverse() {
        // Independent: the product of the two transfer functions evaluated numerically
        // (`check`) against the FIR's DTFT summed here; taps sum to 1 (unit DC gain).
        for g in [paper::g_d(), paper::g_d2()] {
            let z = Zpetc::design(&g).unwrap();
            let h = z.nominal_loop_fir();
            assert_eq!(h.len(), 2 * z.unstable_count() + z.relative_degree() + 1);
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            for f in [1.0, 20.0, 100.0, 300.0] {
                let w = 2.0 * PI * f * 1e-3;
                let dtft: Complex<f64> = h
                    .iter()
                    .enumerate()
                    .map(|(j, c)| Complex::from_polar(*c, -w * j as f64))
                    .sum();
                let want = g.freq_response(f) * z.inverse_tf().freq_response(f);
                assert!((dtft - want).norm() < 1e-9 * want.norm().max(1.0), "{f} Hz");
            }
        }
    }

    #[test]
    fn gain_compensation_flattens_eq30_in_band_and_caps_it_above() {
        // Independent: eq 30 in closed form from the zeros (eq30_magnitude) and C's cosine sum.
        let z = Zpetc::design(&paper::g_d()).unwrap();
        let params = GainCompensationParams::tracking_defaults();
        let c = z.gain_compensation(&params).unwrap();
        assert_eq!(c.half_length(), params.half_length);
        let mut worst: f64 = 0.0;
        for i in 0..=35 {
            let f = i as f64;
            worst = worst.max((c.response(f) * z.eq30_magnitude(f) - 1.0).abs());
        }
        // Plain ZPETC: eq 30 is 0.974 at 20 Hz and 0.90 at 35 Hz for G_d.
        assert!(worst < 0.01, "in-band |C eq30 - 1| = {worst}");
        for f in [150.0, 250.0, 400.0, 500.0] {
            let prod = c.response(f) * z.eq30_magnitude(f);
            assert!(prod.abs() < 1.1, "{f} Hz: C eq30 = {prod}");
        }
        // Applied to a sine it scales it by C(f) with zero phase (interior samples).
        let n = 2000;
        let f = 20.0;
        let r: Vec<f64> = (0..n).map(|k| (2.0 * PI * f * k as f64 * 1e-3).sin()).collect();
        let y = c.apply(&r);
        for k in 100..n - 100 {
            assert!((y[k] - c.response(f) * r[k]).abs() < 1e-9, "k={k}");
        }
        // The compensated preview inverse then gives G u = C eq30 r, phase 0.
        let mut inv = z.compensated_preview_inverse(&c);
        let p = inv.preview();
        assert_eq!(p, z.preview_samples() + params.half_length);
        inv.prime(&r[..p]);
        let u: Vec<f64> = (0..n).map(|k| inv.step(r[(k + p).min(n - 1)])).collect();
        let out = TfFilter::new(z.model()).unwrap().filter_slice(&u);
        let gain = c.response(f) * z.eq30_magnitude(f);
        for k in 500..n - 100 {
            assert!(
                (out[k] - gain * r[k]).abs() < 1e-6,
                "k={k}: {} vs {}",
                out[k],
                gain * r[k]
            );
        }
    }

    #[test]
    fn gain_compensation_parameters_name_the_field() {
        let mut p = GainCompensationParams::tracking_defaults();
        p.stop_hz = 10.0;
        let e = Zpetc::design(&paper::g_d())
            .unwrap()
            .gain_compensation(&p)
            .unwrap_err();
        assert!(e.to_string().contains("stop_hz"), "{e}");
    }

    #[test]
    fn causal_inverse_tracks_with_p_sample_lag_and_preview_with_none() {
        let z = Zpetc::design(&paper::g_d()).unwrap();
        let f = 20.0;
        let mag = z.eq30_magnitude(f);
        let (r, y) = sine_through(&z, false, f);
        for k in 2000..2900 {
            assert!((y[k] - mag * r[k - 4]).abs() < 1e-6, "causal k={k}");
        }
        let (r, y) = sine_through(&z, true, f);
        for k in 2000..2900 {
            assert!((y[k] - mag * r[k]).abs() < 1e-6, "preview k={k}");
        }
    }

    #[test]
    fn live_preview_block_equals_offline_preview() {
        let z = Zpetc::design(&paper::g_d2()).unwrap();
        let r: Vec<f64> = (0..400).map(|k| ((k * 37) % 17) as f64 * 0.1).collect();
        let offline = z.apply_preview(&r);
        let mut live = z.preview_inverse();
        let p = live.preview();
        live.prime(&r[..p]);
        for k in 0..r.len() - p {
            assert!((live.step(r[k + p]) - offline[k]).abs() < 1e-9);
        }
    }

    #[test]
    fn on_circle_zero_is_unstable_and_zero_at_one_is_an_error() {
        // zero at z = -1 (on the circle) counts as unstable.
        let g = DiscreteTf::from_coeffs(vec![0.5, 0.5], vec![1.0, -0.5], 1e-3).unwrap();
        assert_eq!(Zpetc::design(&g).unwrap().unstable_count(), 1);
        let g = DiscreteTf::from_coeffs(vec![1.0, -1.0], vec![1.0, -0.5], 1e-3).unwrap();
        assert_eq!(Zpetc::design(&g).unwrap_err(), ZpetcError::ZeroAtOne);
        let g = DiscreteTf::from_coeffs(vec![1.0, 0.0, 0.0], vec![1.0, -0.5], 1e-3).unwrap();
        assert!(matches!(
            Zpetc::design(&g),
            Err(ZpetcError::Improper { num: 2, den: 1 })
        ));
    }
}
