//! Welch power spectral density (Hann window, 50 % overlap, one-sided), for error spectra.
//!
//! `P(f_k) = c / (fs Σ w²) · mean over segments of |FFT(w · (x - mean))_k|²`, with `c = 2`
//! except at DC and Nyquist (`c = 1`), so that `Σ_k P(f_k) Δf` equals the signal's variance
//! (Parseval), the same normalisation as `scipy.signal.welch(..., scaling="density")`.

use realfft::RealFftPlanner;

use super::{AnalysisError, invalid};

/// A one-sided PSD estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies, Hz.
    pub freq_hz: Vec<f64>,
    /// Power spectral density, units² / Hz.
    pub density: Vec<f64>,
}

impl Psd {
    /// Amplitude spectral density, units / √Hz.
    pub fn amplitude(&self) -> Vec<f64> {
        self.density.iter().map(|p| p.sqrt()).collect()
    }
}

/// Welch PSD of `x` sampled at `fs` with segments of `nperseg` samples (shortened to the
/// signal's length when the signal is shorter).
pub fn welch_psd(x: &[f64], fs: f64, nperseg: usize) -> Result<Psd, AnalysisError> {
    if !(fs.is_finite() && fs > 0.0) {
        return Err(invalid("fs", format!("{fs} Hz is not a positive sample rate")));
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(invalid("x", "contains NaN or infinite samples"));
    }
    let n = nperseg.min(x.len());
    if n < 8 {
        return Err(invalid("nperseg", format!("{n} samples are too few (need 8)")));
    }
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let window: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut seg = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    let mut scratch = fft.make_scratch_vec();
    let bins = n / 2 + 1;
    let mut acc = vec![0.0; bins];
    let step = (n / 2).max(1);
    let segments = (x.len() - n) / step + 1;
    for s in 0..segments {
        let part = &x[s * step..s * step + n];
        let m = part.iter().sum::<f64>() / n as f64;
        for ((o, v), w) in seg.iter_mut().zip(part).zip(&window) {
            *o = (v - m) * w;
        }
        // Buffer lengths come from the plan itself, so the transform cannot fail.
        let _ = fft.process_with_scratch(&mut seg, &mut spec, &mut scratch);
        for (a, c) in acc.iter_mut().zip(&spec) {
            *a += c.norm_sqr();
        }
    }
    let scale = 1.0 / (fs * w2 * segments as f64);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == bins - 1) {
                1.0
            } else {
                2.0
            };
            a * scale * one_sided
        })
        .collect();
    let freq_hz = (0..bins).map(|k| k as f64 * fs / n as f64).collect();
    Ok(Psd { freq_hz, density })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn white_noise_density_is_two_sigma_squared_over_fs() {
        // One-sided PSD of white noise of variance s^2 at rate fs is 2 s^2 / fs (closed form).
        let fs = 1000.0;
        let sigma = 0.3;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let x: Vec<f64> = (0..200_000)
            .map(|_| sigma * Distribution::<f64>::sample(&StandardNormal, &mut rng))
            .collect();
        let p = welch_psd(&x, fs, 1024).unwrap();
        let inner = &p.density[10..500];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        assert!((mean / (2.0 * sigma * sigma / fs) - 1.0).abs() < 0.02, "{mean}");
    }

    #[test]
    fn the_density_integrates_to_the_variance_of_a_sine() {
        // Parseval: a sine of amplitude A has variance A^2/2.
        let fs = 1000.0;
        let a = 2.0;
        let x: Vec<f64> = (0..20_000)
            .map(|k| a * (2.0 * std::f64::consts::PI * 50.0 * k as f64 / fs).sin())
            .collect();
        let p = welch_psd(&x, fs, 1000).unwrap();
        let df = fs / 1000.0;
        let total: f64 = p.density.iter().sum::<f64>() * df;
        assert!((total / (a * a / 2.0) - 1.0).abs() < 0.01, "{total}");
        let peak = p.density.iter().cloned().fold(0.0, f64::max);
        let k = p.density.iter().position(|v| *v == peak).unwrap();
        assert!((p.freq_hz[k] - 50.0).abs() < 1e-9);
    }

    #[test]
    fn bad_input_is_refused() {
        assert!(welch_psd(&[1.0; 4], 1000.0, 256).is_err());
        assert!(welch_psd(&[f64::NAN; 64], 1000.0, 32).is_err());
    }
}
