//! The periodic multisine of the FRF measurement and its leakage-free periodic FRF.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use serde::Serialize;

use super::{IterationError, invalid};

/// The periodic excitation of the FRF measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MultisineParams {
    /// Samples per period `N` (the frequency resolution is `1 / (N T)`).
    pub period_samples: usize,
    /// Measured periods `P` (at least 2, for the coherence).
    pub periods: usize,
    /// Lowest line, Hz (at least the first bin).
    pub f_min_hz: f64,
    /// Highest line, Hz (below the Nyquist frequency).
    pub f_max_hz: f64,
    /// Peak displacement and acceleration of the common excitation as a fraction of the
    /// target's, in (0, 1].
    pub level: f64,
}

impl Default for MultisineParams {
    /// 4096 samples a period (0.244 Hz at 1 kHz), 4 measured periods, 0.2-40 Hz, 25 % level.
    fn default() -> Self {
        Self {
            period_samples: 4096,
            periods: 4,
            f_min_hz: 0.2,
            f_max_hz: 40.0,
            level: 0.25,
        }
    }
}

/// A multisine: `u(n) = sum_k A_k cos(2 pi l_k n / N + phi_k)`, periodic in `N` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    /// Samples per period.
    pub period_samples: usize,
    /// DFT bins `l_k` of the lines.
    pub lines: Vec<usize>,
    /// Amplitudes `A_k = l_1 / l_k` (flat velocity), before scaling.
    pub amplitude: Vec<f64>,
    /// Schroeder phases `phi_k = -pi k (k - 1) / K`, k = 1..K.
    pub phase: Vec<f64>,
}

impl Multisine {
    /// The lines of `p` at period `dt`.
    pub fn design(p: &MultisineParams, dt: f64) -> Result<Self, IterationError> {
        let n = p.period_samples;
        if n < 16 || !n.is_power_of_two() {
            return Err(invalid(format!(
                "the multisine period of {n} samples is not a power of two of at least 16"
            )));
        }
        let df = 1.0 / (n as f64 * dt);
        let first = ((p.f_min_hz / df).ceil() as usize).max(1);
        let last = ((p.f_max_hz / df).floor() as usize).min(n / 2 - 1);
        if !(p.f_min_hz.is_finite() && p.f_max_hz.is_finite()) || last < first + 1 {
            return Err(invalid(format!(
                "the FRF band {}-{} Hz holds fewer than two lines of {df:.4} Hz",
                p.f_min_hz, p.f_max_hz
            )));
        }
        if p.periods < 2 {
            return Err(invalid("the FRF needs at least 2 measured periods"));
        }
        if !(p.level > 0.0 && p.level <= 1.0) {
            return Err(invalid(format!("the FRF level {} is not in (0, 1]", p.level)));
        }
        let lines: Vec<usize> = (first..=last).collect();
        let count = lines.len() as f64;
        let amplitude = lines.iter().map(|&l| first as f64 / l as f64).collect();
        let phase = (1..=lines.len())
            .map(|k| -std::f64::consts::PI * (k * (k - 1)) as f64 / count)
            .collect();
        Ok(Self {
            period_samples: n,
            lines,
            amplitude,
            phase,
        })
    }

    /// One period, unscaled.
    pub fn period(&self) -> Vec<f64> {
        let n = self.period_samples;
        let w = std::f64::consts::TAU / n as f64;
        (0..n)
            .map(|i| {
                self.lines
                    .iter()
                    .zip(&self.amplitude)
                    .zip(&self.phase)
                    .map(|((&l, a), ph)| a * (w * (l * i % n) as f64 + ph).cos())
                    .sum()
            })
            .collect()
    }

    /// `lead` samples of rest, a raised-cosine fade-in period, `1 + periods` full periods (the
    /// first for the transient) and a fade-out period.
    pub fn signal(&self, periods: usize, lead: usize) -> Vec<f64> {
        let one = self.period();
        let n = self.period_samples;
        let total = periods + 3;
        let mut out = vec![0.0; lead];
        out.reserve(total * n);
        for p in 0..total {
            for (i, &u) in one.iter().enumerate() {
                let x = i as f64 / n as f64;
                let w = if p == 0 {
                    0.5 * (1.0 - (std::f64::consts::PI * x).cos())
                } else if p == total - 1 {
                    0.5 * (1.0 + (std::f64::consts::PI * x).cos())
                } else {
                    1.0
                };
                out.push(w * u);
            }
        }
        out
    }

    /// Index of the first measured sample in [`Multisine::signal`] (after the fade-in and the
    /// transient period).
    pub fn first_measured(&self, lead: usize) -> usize {
        lead + 2 * self.period_samples
    }
}

/// The DFT of `periods` consecutive periods of `y` from `start` at the multisine's lines, one
/// row per period (rectangular window: no leakage on a periodic signal).
fn period_spectra(y: &[f64], start: usize, ms: &Multisine, periods: usize) -> Vec<Vec<Complex64>> {
    let n = ms.period_samples;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    (0..periods)
        .map(|p| {
            let s = start + p * n;
            buf.copy_from_slice(&y[s..s + n]);
            // Lengths match the plan.
            let _ = fft.process(&mut buf, &mut spec);
            ms.lines.iter().map(|&l| spec[l]).collect()
        })
        .collect()
}

/// `H(f_k) = mean_p Y_p / U` and `gamma^2 = |sum_p Y_p|^2 / (P sum_p |Y_p|^2)` at every line.
pub fn periodic_frf(
    u_period: &[f64],
    y: &[f64],
    start: usize,
    ms: &Multisine,
    periods: usize,
) -> (Vec<Complex64>, Vec<f64>) {
    let u = period_spectra(u_period, 0, ms, 1).remove(0);
    let ys = period_spectra(y, start, ms, periods);
    let p = periods as f64;
    (0..ms.lines.len())
        .map(|k| {
            let sum: Complex64 = ys.iter().map(|row| row[k]).sum();
            let power: f64 = ys.iter().map(|row| row[k].norm_sqr()).sum();
            let h = sum / p / u[k];
            let coherence = if power > 0.0 {
                (sum.norm_sqr() / (p * power)).min(1.0)
            } else {
                0.0
            };
            (h, coherence)
        })
        .unzip()
}
