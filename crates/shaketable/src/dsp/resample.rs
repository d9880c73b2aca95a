//! Band-limited resampling of a uniformly sampled signal to another step (a record at 5-20 ms
//! to the controller's 1 ms, or a fine drive to a coarser period).
//!
//! # Derivation
//!
//! A signal band-limited below the Nyquist frequency `1 / (2 T_in)` is recovered from its samples
//! by the Whittaker-Shannon interpolation
//!
//! ```text
//! x(t) = sum_k x[k] sinc((t - k T_in) / T_in),      sinc(u) = sin(pi u) / (pi u).
//! ```
//!
//! Resampling at `t_m = m T_out` evaluates a low-pass interpolation kernel `h` on the input grid:
//!
//! ```text
//! y[m] = sum_k x[k] h(t_m - k T_in),
//! h(tau) = 2 f_c T_in sinc(2 f_c tau) w(tau / L),      |tau| <= L,
//! ```
//!
//! with the cutoff `f_c = RHO f_ny`, `f_ny = 1 / (2 max(T_in, T_out))` the lower of the two
//! Nyquist frequencies (when going to a coarser step, the kernel is the anti-aliasing filter:
//! content between the new and the old Nyquist frequency is removed, not folded). The factor
//! `2 f_c T_in` makes the DC gain one (`T_in sum_k h(t - k T_in) ~ int h = 1`). The ideal kernel is
//! infinitely long; it is cut at `|tau| <= L = HALF_WIDTH / (2 f_ny)` (HALF_WIDTH periods of the
//! coarser step each side) and shaped by a Kaiser window
//! `w(u) = I0(beta sqrt(1 - u^2)) / I0(beta)`. Kaiser's design rule for a stop-band attenuation of
//! `A` dB, `beta = 0.1102 (A - 8.7)` and a transition width `df` with `2 L df = (A - 7.95) / 14.36`,
//! gives with `A = 80` dB (`beta = 7.857`) and `HALF_WIDTH = 32`: `df = 0.157 f_ny`. The pass band
//! therefore ends at `(RHO - 0.078) f_ny = 0.82 f_ny` with a ripple of `10^(-A/20) = 1e-4`, and the
//! stop band starts at `0.98 f_ny`. The kernel is even, so the resampler has zero phase.
//!
//! Stated accuracy (tested on a sine, away from the ends): below `0.8 f_ny` the amplitude is kept
//! within `1e-3` (relative) and the phase within `1e-3` rad. Samples before the first and after the
//! last are taken as zero (a record starts and ends at rest): within `L` of the ends the output
//! rings on a jump from zero as any band-limited interpolation does.
//!
//! Cost: `2 HALF_WIDTH max(1, T_out / T_in)` kernel taps per output sample. When `T_out / T_in` is
//! a ratio `p / q` of small integers (0.02 s -> 1 ms is 1/20) the output falls on `q` distinct
//! phases of the input grid and the kernel is evaluated once per phase.

/// Kernel cutoff as a fraction of the lower Nyquist frequency.
pub const RHO: f64 = 0.9;
/// Kernel half-width in periods of the coarser step.
pub const HALF_WIDTH: usize = 32;
/// Kaiser window shape for 80 dB stop-band attenuation.
pub const KAISER_BETA: f64 = 7.857;
/// Pass-band edge as a fraction of the lower Nyquist frequency, within which the amplitude and
/// phase tolerances of the module doc hold.
pub const PASS_BAND: f64 = 0.8;

/// Largest phase-table length tried when looking for a rational step ratio.
const MAX_PHASES: u64 = 1000;

/// Modified Bessel function of the first kind, order 0: `I0(x) = sum_k ((x/2)^k / k!)^2`.
pub fn bessel_i0(x: f64) -> f64 {
    let half = 0.5 * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..200 {
        term *= half / k as f64;
        let t2 = term * term;
        sum += t2;
        if t2 < 1e-17 * sum {
            break;
        }
    }
    sum
}

/// Number of output samples covering `len` input samples at `from_dt`: the last output time is
/// the last one not after the last input time (a relative 1e-9 slack absorbs rounding: 31.16 s at
/// 1 ms is 31161 samples).
pub fn output_len(len: usize, from_dt: f64, to_dt: f64) -> usize {
    if len == 0 {
        return 0;
    }
    let duration = (len - 1) as f64 * from_dt;
    (duration / to_dt * (1.0 + 1e-9) + 1e-9).floor() as usize + 1
}

/// The interpolation kernel of the module doc at offset `tau` (s).
struct Kernel {
    /// `2 f_c T_in`.
    gain: f64,
    /// `2 f_c`, 1/s.
    two_fc: f64,
    /// `L`, s.
    half_width_s: f64,
    i0_beta: f64,
}

impl Kernel {
    fn new(from_dt: f64, to_dt: f64) -> Self {
        let coarse = from_dt.max(to_dt);
        let f_ny = 0.5 / coarse;
        let two_fc = 2.0 * RHO * f_ny;
        Self {
            gain: two_fc * from_dt,
            two_fc,
            half_width_s: HALF_WIDTH as f64 * coarse,
            i0_beta: bessel_i0(KAISER_BETA),
        }
    }

    fn at(&self, tau: f64) -> f64 {
        let u = tau / self.half_width_s;
        if u.abs() >= 1.0 {
            return 0.0;
        }
        let arg = std::f64::consts::PI * self.two_fc * tau;
        let sinc = if arg.abs() < 1e-12 { 1.0 } else { arg.sin() / arg };
        self.gain * sinc * bessel_i0(KAISER_BETA * (1.0 - u * u).sqrt()) / self.i0_beta
    }
}

/// `to_dt / from_dt` as `p / q` with `q <= 1000`, when it is one to 1e-12.
fn rational_ratio(from_dt: f64, to_dt: f64) -> Option<(u64, u64)> {
    let r = to_dt / from_dt;
    (1..=MAX_PHASES).find_map(|q| {
        let p = (r * q as f64).round();
        (p >= 1.0 && ((p / q as f64) - r).abs() <= 1e-12 * r).then_some((p as u64, q))
    })
}

/// Resample `x` (step `from_dt`) to step `to_dt` with the band-limited kernel of the module doc;
/// [`output_len`] samples, the first at the time of `x[0]`. Equal steps (to 1e-12) return a copy.
pub fn resample_band_limited(x: &[f64], from_dt: f64, to_dt: f64) -> Vec<f64> {
    if x.is_empty() || !(from_dt > 0.0 && to_dt > 0.0) {
        return Vec::new();
    }
    if (from_dt - to_dt).abs() <= 1e-12 * to_dt {
        return x.to_vec();
    }
    let kernel = Kernel::new(from_dt, to_dt);
    let n_out = output_len(x.len(), from_dt, to_dt);
    // Taps j with |t_m - j T_in| < L: from floor(pos) - reach + 1 to floor(pos) + reach.
    let reach = (kernel.half_width_s / from_dt).ceil() as i64 + 1;
    let len = x.len() as i64;
    let sum_taps = |base: i64, weights: &dyn Fn(i64) -> f64| -> f64 {
        let lo = (base - reach + 1).max(0);
        let hi = (base + reach).min(len - 1);
        (lo..=hi).map(|j| x[j as usize] * weights(j - base)).sum()
    };
    // The phase table (q x 2 reach weights) is kept to 1e7 weights; beyond, direct evaluation.
    let ratio =
        rational_ratio(from_dt, to_dt).filter(|(_, q)| q.saturating_mul(2 * reach as u64) <= 10_000_000);
    match ratio {
        Some((p, q)) => {
            // Output m sits at input position m p / q = base + r / q.
            let taps = (2 * reach) as usize;
            let table: Vec<Vec<f64>> = (0..q)
                .map(|r| {
                    let frac = r as f64 / q as f64;
                    (0..taps)
                        .map(|i| {
                            let off = i as i64 - reach + 1;
                            kernel.at((frac - off as f64) * from_dt)
                        })
                        .collect()
                })
                .collect();
            (0..n_out as u64)
                .map(|m| {
                    let num = m * p;
                    let base = (num / q) as i64;
                    let w = &table[(num % q) as usize];
                    sum_taps(base, &|off| w[(off + reach - 1) as usize])
                })
                .collect()
        }
        None => (0..n_out)
            .map(|m| {
                let pos = m as f64 * to_dt / from_dt;
                let base = pos.floor() as i64;
                let frac = pos - base as f64;
                sum_taps(base, &|off| kernel.at((frac - off as f64) * from_dt))
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    /// Amplitude and phase of `y` against `sin(2 pi f t)` by least squares on the interior.
    fn fit_sine(y: &[f64], dt: f64, f: f64, skip: usize) -> (f64, f64) {
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (k, v) in y.iter().enumerate().skip(skip).take(y.len() - 2 * skip) {
            let w = 2.0 * PI * f * k as f64 * dt;
            let (s, c) = w.sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += v * s;
            yc += v * c;
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        (a.hypot(b), b.atan2(a))
    }

    #[test]
    fn i0_matches_tabulated_values() {
        // Abramowitz & Stegun table 9.8: I0(1) = 1.266065878, I0(5) = 27.23987182.
        assert!((bessel_i0(1.0) - 1.266_065_878).abs() < 1e-9);
        assert!((bessel_i0(5.0) - 27.239_871_82).abs() < 1e-7);
        assert_eq!(bessel_i0(0.0), 1.0);
    }

    #[test]
    fn a_sine_keeps_amplitude_and_phase_below_the_band_edge() {
        // Closed form: sin(2 pi f t + phi) sampled at each record step, resampled to 1 ms, must
        // be sin(2 pi f t + phi) at 1 ms within 1e-3 in amplitude and rad in phase for f up to
        // 0.8 of the record's Nyquist frequency (module doc).
        for from_dt in [0.005, 0.01, 0.02] {
            let f_ny = 0.5 / from_dt;
            for frac in [0.05, 0.3, 0.6, PASS_BAND] {
                let f = frac * f_ny;
                let phi = 0.7;
                let n = (20.0 / from_dt) as usize;
                let x: Vec<f64> = (0..n)
                    .map(|k| (2.0 * PI * f * k as f64 * from_dt + phi).sin())
                    .collect();
                let y = resample_band_limited(&x, from_dt, 1e-3);
                assert_eq!(y.len(), output_len(n, from_dt, 1e-3));
                let skip = (2.0 * HALF_WIDTH as f64 * from_dt / 1e-3) as usize;
                let (amp, ph) = fit_sine(&y, 1e-3, f, skip);
                assert!((amp - 1.0).abs() < 1e-3, "dt {from_dt} f {f}: amplitude {amp}");
                assert!((ph - phi).abs() < 1e-3, "dt {from_dt} f {f}: phase {ph}");
                // Pointwise too, not only in the fit.
                let worst = y
                    .iter()
                    .enumerate()
                    .skip(skip)
                    .take(y.len() - 2 * skip)
                    .map(|(m, v)| (v - (2.0 * PI * f * m as f64 * 1e-3 + phi).sin()).abs())
                    .fold(0.0, f64::max);
                assert!(worst < 2e-3, "dt {from_dt} f {f}: pointwise {worst}");
            }
        }
    }

    #[test]
    fn going_coarser_removes_what_would_alias() {
        // 1 ms -> 10 ms (Nyquist 50 Hz): a 30 Hz sine passes, a 70 Hz one (which would fold to
        // 30 Hz) is removed to the stop band's 1e-4, within the 80 dB design's margin.
        let n = 20_000;
        let pass: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * 30.0 * k as f64 * 1e-3).sin())
            .collect();
        let stop: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * 70.0 * k as f64 * 1e-3).sin())
            .collect();
        let yp = resample_band_limited(&pass, 1e-3, 0.01);
        let ys = resample_band_limited(&stop, 1e-3, 0.01);
        let skip = 2 * HALF_WIDTH;
        assert!((fit_sine(&yp, 0.01, 30.0, skip).0 - 1.0).abs() < 1e-3);
        let leak = ys[skip..ys.len() - skip]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(leak < 3e-4, "aliased {leak}");
    }

    #[test]
    fn an_irrational_ratio_takes_the_direct_path_and_agrees() {
        let x: Vec<f64> = (0..2000)
            .map(|k| (2.0 * PI * 3.0 * k as f64 * 0.01).sin())
            .collect();
        assert!(rational_ratio(0.01, 0.001).is_some());
        assert!(rational_ratio(0.01, 0.001 * std::f64::consts::SQRT_2).is_none());
        let y = resample_band_limited(&x, 0.01, 0.001 * std::f64::consts::SQRT_2);
        let (amp, ph) = fit_sine(&y, 0.001 * std::f64::consts::SQRT_2, 3.0, 500);
        assert!((amp - 1.0).abs() < 1e-3 && ph.abs() < 1e-3, "{amp} {ph}");
        // Same step: a copy.
        assert_eq!(resample_band_limited(&x, 0.01, 0.01), x);
    }
}
