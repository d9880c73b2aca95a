//! Band-limited random signals: seeded, flat between f1 and f2, scaled to a peak amplitude.
//!
//! Method: a random-phase multisine over the FFT bins of the record (not filtered noise). For a
//! record of n samples at step dt, every bin `k` with `f1 <= k / (n dt) <= f2` gets magnitude 1
//! and a phase drawn uniformly from [0, 2 pi) by `ChaCha8Rng::seed_from_u64(seed)`; every other bin
//! is zero. One inverse real FFT gives a periodic signal whose spectrum is exactly flat in the band
//! and exactly zero outside. The optional cosine fade then brings it smoothly to rest at both
//! ends (the fade smears the spectrum slightly near the band edges), and the result is scaled so
//! that `max |x| = peak` exactly (the paper's "+-1 mm random 0.1-30 Hz").
//! Velocity and acceleration come from central differences ([`Trajectory::from_position`]).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;

use super::trajectory::{SignalError, Trajectory, apply_cosine_taper, check_grid, check_value, invalid};

/// A seeded band-limited random multisine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandLimitedRandom {
    /// Lower band edge in Hz.
    pub f1: f64,
    /// Upper band edge in Hz.
    pub f2: f64,
    /// Peak |x| after scaling.
    pub peak: f64,
    /// RNG seed.
    pub seed: u64,
    /// Fade-in/out duration in s (0: none).
    pub fade_s: f64,
}

impl BandLimitedRandom {
    /// Check every field (error names it).
    pub fn validate(&self) -> Result<(), SignalError> {
        check_value("f1", self.f1, false)?;
        check_value("f2", self.f2, true)?;
        check_value("peak", self.peak, true)?;
        check_value("fade_s", self.fade_s, false)?;
        if self.f1 >= self.f2 {
            return Err(invalid(
                "f1",
                format!("{} Hz is not below f2 = {} Hz", self.f1, self.f2),
            ));
        }
        Ok(())
    }

    /// `n` samples at step `dt`.
    pub fn samples(&self, n: usize, dt: f64) -> Result<Vec<f64>, SignalError> {
        self.validate()?;
        check_grid(n, dt)?;
        if self.f2 >= 0.5 / dt {
            return Err(invalid(
                "f2",
                format!(
                    "{} Hz is not below the Nyquist frequency {} Hz",
                    self.f2,
                    0.5 / dt
                ),
            ));
        }
        let duration = (n - 1) as f64 * dt;
        if 2.0 * self.fade_s > duration {
            return Err(invalid(
                "fade_s",
                format!("2 x {} s is longer than the signal ({duration} s)", self.fade_s),
            ));
        }
        let df = 1.0 / (n as f64 * dt);
        let ifft = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        let mut spec = ifft.make_output_vec();
        // make_output_vec of an inverse plan is the real output; the input is the complex half.
        let mut half = ifft.make_input_vec();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut bins = 0;
        for (k, c) in half.iter_mut().enumerate() {
            let f = k as f64 * df;
            // Draw for every bin so the phase of bin k does not depend on the band.
            let phase = rng.random::<f64>() * 2.0 * std::f64::consts::PI;
            let nyquist_bin = n.is_multiple_of(2) && k == n / 2;
            if k > 0 && !nyquist_bin && f >= self.f1 && f <= self.f2 {
                *c = Complex64::from_polar(1.0, phase);
                bins += 1;
            } else {
                *c = Complex64::new(0.0, 0.0);
            }
        }
        if bins == 0 {
            return Err(invalid(
                "f2",
                format!("no FFT bin (spacing {df} Hz) lies between f1 and f2; use a longer signal"),
            ));
        }
        ifft.process(&mut half, &mut spec)
            .map_err(|e| invalid("n", format!("inverse FFT failed: {e}")))?;
        apply_cosine_taper(&mut spec, dt, self.fade_s);
        let peak = spec.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let k = self.peak / peak;
        for v in &mut spec {
            *v *= k;
        }
        Ok(spec)
    }

    /// Position with numerically differentiated velocity and acceleration.
    pub fn trajectory(&self, n: usize, dt: f64) -> Result<Trajectory, SignalError> {
        Ok(Trajectory::from_position(self.samples(n, dt)?, dt))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustfft::FftPlanner;

    /// Magnitude spectrum in dB relative to the in-band mean, by a complex FFT (rustfft).
    fn spectrum_db(x: &[f64]) -> Vec<f64> {
        let mut buf: Vec<rustfft::num_complex::Complex64> = x
            .iter()
            .map(|&v| rustfft::num_complex::Complex64::new(v, 0.0))
            .collect();
        FftPlanner::new().plan_fft_forward(x.len()).process(&mut buf);
        buf[..x.len() / 2]
            .iter()
            .map(|c| 20.0 * c.norm().max(1e-300).log10())
            .collect()
    }

    /// (min, max) of the in-band level and the max out-of-band level, in dB relative to the
    /// in-band mean power; in-band levels are power averages over `smooth` adjacent bins, and
    /// bins within `guard` Hz of a band edge are left out.
    fn band_levels(x: &[f64], dt: f64, f1: f64, f2: f64, guard: f64, smooth: usize) -> (f64, f64, f64) {
        let raw = spectrum_db(x);
        let db: Vec<f64> = (0..raw.len())
            .map(|k| {
                let lo = k.saturating_sub(smooth / 2);
                let hi = (k + smooth / 2 + 1).min(raw.len());
                let p: f64 = raw[lo..hi].iter().map(|v| 10f64.powf(v / 10.0)).sum::<f64>() / (hi - lo) as f64;
                10.0 * p.log10()
            })
            .collect();
        let df = 1.0 / (x.len() as f64 * dt);
        let inband: Vec<f64> = db
            .iter()
            .enumerate()
            .filter(|(k, _)| {
                let f = *k as f64 * df;
                f >= f1 + guard && f <= f2 - guard
            })
            .map(|(_, v)| *v)
            .collect();
        let mean =
            10.0 * (inband.iter().map(|v| 10f64.powf(v / 10.0)).sum::<f64>() / inband.len() as f64).log10();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in &inband {
            lo = lo.min(v - mean);
            hi = hi.max(v - mean);
        }
        let out = db
            .iter()
            .enumerate()
            .filter(|(k, _)| {
                let f = *k as f64 * df;
                f < f1 - guard || f > f2 + guard
            })
            .map(|(_, v)| v - mean)
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi, out)
    }

    #[test]
    fn spectrum_is_flat_in_band_and_empty_outside() {
        // Without fade every in-band bin has the same magnitude and every other bin is zero.
        // Independent check: a forward complex FFT (rustfft) of the generated signal.
        let (dt, n) = (1e-3, 30_000);
        let r = BandLimitedRandom {
            f1: 0.1,
            f2: 30.0,
            peak: 1e-3,
            seed: 42,
            fade_s: 0.0,
        };
        let x = r.samples(n, dt).unwrap();
        let (lo, hi, out) = band_levels(&x, dt, 0.1, 30.0, 0.0, 1);
        assert!(lo > -1.0 && hi < 1.0, "in band {lo}..{hi} dB");
        assert!(out < -40.0, "out of band {out} dB");
        let peak = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!((peak - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn faded_signal_keeps_the_band_shape_and_the_exact_peak() {
        let (dt, n) = (1e-3, 30_000);
        let r = BandLimitedRandom {
            f1: 0.5,
            f2: 30.0,
            peak: 1e-3,
            seed: 3,
            fade_s: 1.0,
        };
        let x = r.samples(n, dt).unwrap();
        // The fade is a window: it smears each line over ~1/fade_s Hz, so levels are averaged
        // over 1 Hz (30 bins) and a 2 Hz guard is left at the band edges.
        let (lo, hi, out) = band_levels(&x, dt, 0.5, 30.0, 2.0, 30);
        assert!(lo > -1.0 && hi < 1.0, "in band {lo}..{hi} dB");
        assert!(out < -40.0, "out of band {out} dB");
        assert_eq!(x[0], 0.0);
        assert!(x[n - 1].abs() < 1e-9);
        let peak = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!((peak - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn same_seed_same_signal_other_seed_other_signal() {
        let r = BandLimitedRandom {
            f1: 1.0,
            f2: 20.0,
            peak: 1.0,
            seed: 9,
            fade_s: 0.2,
        };
        let a = r.samples(4000, 1e-3).unwrap();
        assert_eq!(a, r.samples(4000, 1e-3).unwrap());
        assert_ne!(
            a,
            BandLimitedRandom { seed: 10, ..r }.samples(4000, 1e-3).unwrap()
        );
        assert!(
            BandLimitedRandom { f2: 600.0, ..r }
                .samples(4000, 1e-3)
                .unwrap_err()
                .to_string()
                .contains("f2")
        );
    }
}
