//! Welch-averaged H1 frequency-response estimate with magnitude-squared coherence.
//!
//! The input `x` and output `y` are cut into segments of `nperseg` samples overlapping by 50 %;
//! each segment has its mean removed and is multiplied by a periodic Hann window
//! `w_n = 0.5 - 0.5 cos(2 pi n / N)`, then transformed with a real FFT (planned once).
//! With `X_k, Y_k` the segment spectra, averaged over segments:
//!
//! ```text
//!   Pxx = <|X|^2>,  Pyy = <|Y|^2>,  Pxy = <conj(X) Y>
//!   H1  = Pxy / Pxx,          gamma^2 = |Pxy|^2 / (Pxx Pyy)
//! ```
//!
//! H1 is unbiased by noise on the output; coherence near 1 marks the bins where the estimate can
//! be trusted (as `scipy.signal.csd / welch / coherence` with `window='hann'`, `detrend='constant'`).

use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};

use super::{AnalysisError, check_same_len, check_signal, invalid};

/// An FRF estimate at the one-sided FFT bins `k fs / nperseg`, k = 0..=nperseg/2.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfEstimate {
    /// Bin frequencies in Hz.
    pub freq_hz: Vec<f64>,
    /// H1 = Pxy / Pxx per bin (output units per input unit).
    pub h: Vec<Complex64>,
    /// Magnitude-squared coherence per bin, in [0, 1].
    pub coherence: Vec<f64>,
    /// Number of averaged segments.
    pub segments: usize,
}

impl FrfEstimate {
    /// |H| in dB at bin `k`.
    pub fn magnitude_db(&self, k: usize) -> f64 {
        20.0 * self.h[k].norm().log10()
    }
    /// Phase of H in degrees at bin `k`, in (-180, 180].
    pub fn phase_deg(&self, k: usize) -> f64 {
        self.h[k].arg().to_degrees()
    }
}

/// A Welch H1 estimator with its FFT plan, window and buffers allocated once.
pub struct WelchFrf {
    nperseg: usize,
    fs: f64,
    window: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
    seg: Vec<f64>,
    spec_x: Vec<Complex64>,
    spec_y: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for WelchFrf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchFrf")
            .field("nperseg", &self.nperseg)
            .field("fs", &self.fs)
            .finish()
    }
}

impl WelchFrf {
    /// An estimator for segments of `nperseg` samples (at least 8) at sample rate `fs` Hz.
    pub fn new(nperseg: usize, fs: f64) -> Result<Self, AnalysisError> {
        if nperseg < 8 {
            return Err(invalid("nperseg", format!("{nperseg} is below 8")));
        }
        if !(fs.is_finite() && fs > 0.0) {
            return Err(invalid("fs", format!("{fs} Hz is not a positive sample rate")));
        }
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nperseg);
        let window = hann(nperseg);
        Ok(Self {
            nperseg,
            fs,
            window,
            seg: fft.make_input_vec(),
            spec_x: fft.make_output_vec(),
            spec_y: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
        })
    }

    /// Segment length.
    pub fn nperseg(&self) -> usize {
        self.nperseg
    }

    fn transform(&mut self, x: &[f64], into_y: bool) {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        for ((s, v), w) in self.seg.iter_mut().zip(x).zip(&self.window) {
            *s = (v - m) * w;
        }
        let out = if into_y {
            &mut self.spec_y
        } else {
            &mut self.spec_x
        };
        // Lengths come from the plan itself, so the transform cannot fail.
        let _ = self
            .fft
            .process_with_scratch(&mut self.seg, out, &mut self.scratch);
    }

    /// Estimate H1 and coherence from `input` to `output` (same length, at least `nperseg`).
    pub fn estimate(&mut self, input: &[f64], output: &[f64]) -> Result<FrfEstimate, AnalysisError> {
        check_same_len("input", input, "output", output)?;
        check_signal("input", input, self.nperseg)?;
        check_signal("output", output, self.nperseg)?;
        let n = self.nperseg;
        let bins = n / 2 + 1;
        let step = n / 2;
        let segments = (input.len() - n) / step + 1;
        let mut pxx = vec![0.0; bins];
        let mut pyy = vec![0.0; bins];
        let mut pxy = vec![Complex64::new(0.0, 0.0); bins];
        for s in 0..segments {
            let r = s * step..s * step + n;
            self.transform(&input[r.clone()], false);
            self.transform(&output[r], true);
            for k in 0..bins {
                let (x, y) = (self.spec_x[k], self.spec_y[k]);
                pxx[k] += x.norm_sqr();
                pyy[k] += y.norm_sqr();
                pxy[k] += x.conj() * y;
            }
        }
        let mut h = Vec::with_capacity(bins);
        let mut coherence = Vec::with_capacity(bins);
        for k in 0..bins {
            if pxx[k] > 0.0 {
                h.push(pxy[k] / pxx[k]);
            } else {
                h.push(Complex64::new(f64::NAN, f64::NAN));
            }
            let d = pxx[k] * pyy[k];
            coherence.push(if d > 0.0 {
                (pxy[k].norm_sqr() / d).min(1.0)
            } else {
                0.0
            });
        }
        Ok(FrfEstimate {
            freq_hz: (0..bins).map(|k| k as f64 * self.fs / n as f64).collect(),
            h,
            coherence,
            segments,
        })
    }
}

/// One-shot Welch H1 estimate (plans an FFT; reuse [`WelchFrf`] for many estimates).
pub fn welch_h1(
    input: &[f64],
    output: &[f64],
    fs: f64,
    nperseg: usize,
) -> Result<FrfEstimate, AnalysisError> {
    WelchFrf::new(nperseg, fs)?.estimate(input, output)
}

/// The periodic Hann window of `n` samples, `w_k = 0.5 - 0.5 cos(2 pi k / n)`.
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect()
}

/// H1 at one frequency `f_hz` (any frequency, not only an FFT bin) by the Welch average of
/// [`welch_h1`]: segments of `nperseg` samples overlapping by 50 %, mean removed, Hann window,
/// each transformed by a single-bin DFT `X = sum_k w_k x_k e^(-j 2 pi f k / fs)`;
/// `H1 = <conj(X) Y> / <|X|^2>`. For a handful of frequencies this is cheaper than the FFT.
pub fn welch_h1_at(
    input: &[f64],
    output: &[f64],
    fs: f64,
    f_hz: f64,
    nperseg: usize,
) -> Result<Complex64, AnalysisError> {
    check_same_len("input", input, "output", output)?;
    if nperseg < 2 {
        return Err(invalid("nperseg", format!("{nperseg} is below 2")));
    }
    check_signal("input", input, nperseg)?;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(invalid("fs", format!("{fs} Hz is not a positive sample rate")));
    }
    if !(f_hz.is_finite() && f_hz >= 0.0 && f_hz <= fs / 2.0) {
        return Err(invalid("f_hz", format!("{f_hz} Hz is outside [0, fs/2]")));
    }
    let window = hann(nperseg);
    let w = 2.0 * std::f64::consts::PI * f_hz / fs;
    let step = (nperseg / 2).max(1);
    let (mut pxy, mut pxx) = (Complex64::new(0.0, 0.0), 0.0);
    let mut start = 0;
    while start + nperseg <= input.len() {
        let (x, y) = (&input[start..start + nperseg], &output[start..start + nperseg]);
        let (mx, my) = (mean(x), mean(y));
        let (mut xf, mut yf) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for (k, ((xk, yk), wk)) in x.iter().zip(y).zip(&window).enumerate() {
            let e = Complex64::from_polar(*wk, -w * k as f64);
            xf += e * (xk - mx);
            yf += e * (yk - my);
        }
        pxy += xf.conj() * yf;
        pxx += xf.norm_sqr();
        start += step;
    }
    Ok(pxy / pxx)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn h1_of_a_second_order_iir_matches_its_exact_response() {
        // Independent source: the filter's own polynomial ratio evaluated at z = e^{jw}.
        // y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2], a resonance at
        // 50 Hz (pole radius 0.97) sampled at 1 kHz, driven by seeded Gaussian white noise.
        let fs = 1000.0;
        let (r, th) = (0.97_f64, 2.0 * std::f64::consts::PI * 50.0 / fs);
        let (a1, a2) = (-2.0 * r * th.cos(), r * r);
        let (b0, b1, b2) = (0.2, 0.1, -0.05);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 60_000;
        let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mut y = vec![0.0; n];
        for i in 0..n {
            let xm1 = if i >= 1 { x[i - 1] } else { 0.0 };
            let xm2 = if i >= 2 { x[i - 2] } else { 0.0 };
            let ym1 = if i >= 1 { y[i - 1] } else { 0.0 };
            let ym2 = if i >= 2 { y[i - 2] } else { 0.0 };
            y[i] = b0 * x[i] + b1 * xm1 + b2 * xm2 - a1 * ym1 - a2 * ym2;
        }
        let est = welch_h1(&x, &y, fs, 1024).unwrap();
        let mut checked = 0;
        for k in 1..est.freq_hz.len() {
            if est.coherence[k] <= 0.99 {
                continue;
            }
            let w = 2.0 * std::f64::consts::PI * est.freq_hz[k] / fs;
            let z1 = Complex64::from_polar(1.0, -w);
            let z2 = z1 * z1;
            let exact = (b0 + b1 * z1 + b2 * z2) / (1.0 + a1 * z1 + a2 * z2);
            let err_db = (est.magnitude_db(k) - 20.0 * exact.norm().log10()).abs();
            assert!(err_db < 0.5, "{} Hz: {err_db} dB", est.freq_hz[k]);
            let err_deg = (est.h[k] / exact).arg().to_degrees().abs();
            assert!(err_deg < 3.0, "{} Hz: {err_deg} deg", est.freq_hz[k]);
            checked += 1;
        }
        assert!(checked > 400, "only {checked} bins had coherence > 0.99");
        assert_eq!(est.segments, (n - 1024) / 512 + 1);
    }

    #[test]
    fn h1_at_one_frequency_equals_the_welch_bin_there() {
        // Independent source: welch_h1's FFT bin at the same frequency (same segments, window
        // and mean removal); a delay of 3 samples and gain 2 is the closed form off the bins.
        let n = 8192;
        let x: Vec<f64> = (0..n)
            .map(|k| {
                (0.013 * k as f64).sin()
                    + 0.5 * (0.31 * k as f64 + 1.0).sin()
                    + 0.2 * ((k * 7919) % 13) as f64
            })
            .collect();
        let y: Vec<f64> = (0..n)
            .map(|k| if k >= 3 { 2.0 * x[k - 3] } else { 0.0 })
            .collect();
        let est = welch_h1(&x, &y, 1000.0, 1024).unwrap();
        let k = 51;
        let at = welch_h1_at(&x, &y, 1000.0, est.freq_hz[k], 1024).unwrap();
        assert!(
            (at - est.h[k]).norm() < 1e-9 * est.h[k].norm(),
            "{at} vs {}",
            est.h[k]
        );
        let f = 49.3;
        let want = Complex64::from_polar(2.0, -2.0 * std::f64::consts::PI * f * 3e-3);
        assert!((welch_h1_at(&x, &y, 1000.0, f, 1024).unwrap() - want).norm() < 1e-2);
    }

    #[test]
    fn rejects_bad_arguments_by_name() {
        assert!(
            WelchFrf::new(4, 1000.0)
                .unwrap_err()
                .to_string()
                .contains("nperseg")
        );
        assert!(WelchFrf::new(64, 0.0).unwrap_err().to_string().contains("fs"));
        let e = welch_h1(&[0.0; 100], &[0.0; 99], 1.0, 16).unwrap_err();
        assert!(e.to_string().contains("output"), "{e}");
        let e = welch_h1(&[0.0; 10], &[0.0; 10], 1.0, 16).unwrap_err();
        assert!(e.to_string().contains("input"), "{e}");
    }
}
