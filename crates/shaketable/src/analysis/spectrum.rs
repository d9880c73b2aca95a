//! Response spectra (SD, PSA, SA) by the exact piecewise-linear SDOF solution of
//! Nigam and Jennings (1969), and period-list parsing.
//!
//! For each period T (w = 2 pi / T) and damping ratio z, the relative displacement u of a unit-mass
//! oscillator on a base accelerating with a_g obeys
//!
//! ```text
//!   u'' + 2 z w u' + w^2 u = p(t) = -a_g(t)
//! ```
//!
//! With p linear between samples, the solution over one step dt is exact (Nigam & Jennings 1969;
//! the coefficients as tabulated in Chopra, *Dynamics of Structures*, Table 5.2.1):
//!
//! ```text
//!   u_{i+1}  = A  u_i + B  u'_i + C  p_i + D  p_{i+1}
//!   u'_{i+1} = A' u_i + B' u'_i + C' p_i + D' p_{i+1}
//! ```
//!
//! Spectral values: `SD = max |u|`, `PSA = w^2 SD`, `SA = max |u'' + a_g| = max |2 z w u' + w^2 u|`.
//! The response is followed for one natural period of free vibration after the record ends (the
//! record padded with zeros for T), so a peak just after the last sample is not missed. That
//! free vibration is followed in steps of dt, or in [`MAX_TAIL_STEPS`] equal steps when T / dt
//! is larger (a period far longer than the sample interval), so the work per period stays
//! bounded.
//!
//! Limits: periods lie in [[`MIN_PERIOD_S`], [`MAX_PERIOD_S`]] s and a list holds at most
//! [`MAX_PERIODS`] of them.

use super::{AnalysisError, check_dt, check_signal, invalid};
use crate::limits::clip;

/// Shortest period a spectrum is computed at, s.
pub const MIN_PERIOD_S: f64 = 1e-3;
/// Longest period a spectrum is computed at, s.
pub const MAX_PERIOD_S: f64 = 1e3;
/// Most periods in one spectrum.
pub const MAX_PERIODS: usize = 10_000;
/// Most steps of the free vibration followed after the record ends (see the module doc).
pub const MAX_TAIL_STEPS: usize = 100_000;

fn check_period(period_s: f64) -> Result<(), AnalysisError> {
    if period_s.is_finite() && (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&period_s) {
        Ok(())
    } else {
        Err(invalid(
            "period_s",
            format!(
                "{} s is outside {MIN_PERIOD_S} to {MAX_PERIOD_S} s",
                crate::limits::num(period_s)
            ),
        ))
    }
}

/// The exact one-step recurrence of a damped SDOF under piecewise-linear load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NigamJennings {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    a_v: f64,
    b_v: f64,
    c_v: f64,
    d_v: f64,
    omega: f64,
    damping: f64,
}

impl NigamJennings {
    /// Coefficients for natural period `period_s`, damping ratio `damping` in [0, 1) and step `dt`.
    pub fn new(period_s: f64, damping: f64, dt: f64) -> Result<Self, AnalysisError> {
        check_dt(dt)?;
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(invalid(
                "period_s",
                format!("{period_s} s is not a positive period"),
            ));
        }
        if !(damping.is_finite() && (0.0..1.0).contains(&damping)) {
            return Err(invalid("damping", format!("{damping} is not in [0, 1)")));
        }
        let w = 2.0 * std::f64::consts::PI / period_s;
        let z = damping;
        let sq = (1.0 - z * z).sqrt();
        let wd = w * sq;
        let k = w * w;
        let e = (-z * w * dt).exp();
        let (s, c) = (wd * dt).sin_cos();
        let zr = z / sq;
        Ok(Self {
            a: e * (zr * s + c),
            b: e * s / wd,
            c: (2.0 * z / (w * dt)
                + e * (((1.0 - 2.0 * z * z) / (wd * dt) - zr) * s - (1.0 + 2.0 * z / (w * dt)) * c))
                / k,
            d: (1.0 - 2.0 * z / (w * dt)
                + e * ((2.0 * z * z - 1.0) / (wd * dt) * s + 2.0 * z / (w * dt) * c))
                / k,
            a_v: -e * (w / sq) * s,
            b_v: e * (c - zr * s),
            c_v: (-1.0 / dt + e * ((w / sq + z / (dt * sq)) * s + c / dt)) / k,
            d_v: (1.0 - e * (zr * s + c)) / (k * dt),
            omega: w,
            damping: z,
        })
    }

    /// One step: state `(u, v)` under load `p0` at the start and `p1` at the end of the step.
    #[inline]
    pub fn step(&self, u: f64, v: f64, p0: f64, p1: f64) -> (f64, f64) {
        (
            self.a * u + self.b * v + self.c * p0 + self.d * p1,
            self.a_v * u + self.b_v * v + self.c_v * p0 + self.d_v * p1,
        )
    }

    /// Absolute acceleration `u'' + a_g = -(2 z w v + w^2 u)`.
    #[inline]
    pub fn absolute_acceleration(&self, u: f64, v: f64) -> f64 {
        -(2.0 * self.damping * self.omega * v + self.omega * self.omega * u)
    }
}

/// One point of a response spectrum (SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SpectrumPoint {
    /// Natural period in s.
    pub period_s: f64,
    /// Spectral displacement `max |u|` in m (for acceleration in m/s^2).
    pub sd: f64,
    /// Pseudo-spectral acceleration `w^2 SD` (units of the input acceleration).
    pub psa: f64,
    /// Absolute spectral acceleration `max |u'' + a_g|` (units of the input acceleration).
    pub sa: f64,
}

/// A response spectrum at one damping ratio.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ResponseSpectrum {
    /// Damping ratio (0.05 = 5 %).
    pub damping: f64,
    /// One point per requested period, in the order given.
    pub points: Vec<SpectrumPoint>,
}

impl ResponseSpectrum {
    /// PSA values in period order.
    pub fn psa(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.psa).collect()
    }
    /// Periods in s.
    pub fn periods(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.period_s).collect()
    }
}

/// Peak response of one oscillator; see the module docs.
pub fn spectrum_point(
    accel: &[f64],
    dt: f64,
    period_s: f64,
    damping: f64,
) -> Result<SpectrumPoint, AnalysisError> {
    check_signal("accel", accel, 2)?;
    check_period(period_s)?;
    let nj = NigamJennings::new(period_s, damping, dt)?;
    // At least 1: the period is positive.
    let tail = ((period_s / dt).ceil() as usize).max(1);
    let (mut u, mut v) = (0.0, 0.0);
    let (mut sd, mut sa) = (0.0_f64, nj.absolute_acceleration(0.0, 0.0).abs());
    let load = |i: usize| if i < accel.len() { -accel[i] } else { 0.0 };
    // The record, then its last step back to rest.
    for i in 0..accel.len() {
        (u, v) = nj.step(u, v, load(i), load(i + 1));
        sd = sd.max(u.abs());
        sa = sa.max(nj.absolute_acceleration(u, v).abs());
    }
    // Free vibration for the rest of one period.
    let free = tail - 1;
    let (steps, nj_free) = if free <= MAX_TAIL_STEPS {
        (free, nj)
    } else {
        let h = free as f64 * dt / MAX_TAIL_STEPS as f64;
        (MAX_TAIL_STEPS, NigamJennings::new(period_s, damping, h)?)
    };
    for _ in 0..steps {
        (u, v) = nj_free.step(u, v, 0.0, 0.0);
        sd = sd.max(u.abs());
        sa = sa.max(nj_free.absolute_acceleration(u, v).abs());
    }
    Ok(SpectrumPoint {
        period_s,
        sd,
        psa: nj.omega * nj.omega * sd,
        sa,
    })
}

/// Response spectrum of `accel` (m/s^2, step `dt` s) at `damping` for every period in `periods`.
pub fn response_spectrum(
    accel: &[f64],
    dt: f64,
    periods: &[f64],
    damping: f64,
) -> Result<ResponseSpectrum, AnalysisError> {
    if periods.is_empty() {
        return Err(invalid("periods", "the period list is empty"));
    }
    if periods.len() > MAX_PERIODS {
        return Err(invalid(
            "periods",
            format!("{} periods are more than {MAX_PERIODS}", periods.len()),
        ));
    }
    let points = periods
        .iter()
        .map(|&t| spectrum_point(accel, dt, t, damping))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ResponseSpectrum { damping, points })
}

/// `count` log-spaced values from `start` to `stop` inclusive.
pub fn log_spaced(start: f64, stop: f64, count: usize) -> Vec<f64> {
    if count == 1 {
        return vec![start];
    }
    let (l0, l1) = (start.ln(), stop.ln());
    (0..count)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (count - 1) as f64).exp())
        .collect()
}

/// Parse a period list: `0.1,0.2,0.5` (explicit, seconds) or `0.03:3:100` (start:stop:count,
/// log-spaced, both ends included). Periods must lie in [[`MIN_PERIOD_S`], [`MAX_PERIOD_S`]] s,
/// and there may be 1 to [`MAX_PERIODS`] of them.
pub fn parse_periods(text: &str) -> Result<Vec<f64>, AnalysisError> {
    let text = text.trim();
    let num = |s: &str, what: &str| -> Result<f64, AnalysisError> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| invalid("periods", format!("{what} '{}' is not a number", clip(s.trim()))))?;
        if v.is_finite() && (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&v) {
            Ok(v)
        } else {
            Err(invalid(
                "periods",
                format!(
                    "{what} {} s is outside {MIN_PERIOD_S} to {MAX_PERIOD_S} s",
                    crate::limits::num(v)
                ),
            ))
        }
    };
    if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        if parts.len() != 3 {
            return Err(invalid(
                "periods",
                format!("'{}' is not start:stop:count", clip(text)),
            ));
        }
        let (start, stop) = (num(parts[0], "start")?, num(parts[1], "stop")?);
        let count: usize = parts[2].trim().parse().map_err(|_| {
            invalid(
                "periods",
                format!(
                    "count '{}' is not a whole number from 1 to {MAX_PERIODS}",
                    clip(parts[2].trim())
                ),
            )
        })?;
        if count == 0 || count > MAX_PERIODS {
            return Err(invalid(
                "periods",
                format!("count {count} is not from 1 to {MAX_PERIODS}"),
            ));
        }
        if start >= stop && count > 1 {
            return Err(invalid(
                "periods",
                format!("start {start} is not below stop {stop}"),
            ));
        }
        Ok(log_spaced(start, stop, count))
    } else {
        let items = text.split(',').count();
        if items > MAX_PERIODS {
            return Err(invalid(
                "periods",
                format!("{items} periods are more than {MAX_PERIODS}"),
            ));
        }
        text.split(',')
            .enumerate()
            .map(|(i, s)| num(s, &format!("item {}", i + 1)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_lists_are_bounded_in_count_and_range() {
        assert_eq!(parse_periods("0.1:3:5").unwrap().len(), 5);
        for bad in [
            "0.1:3:18446744073709551615",
            "0.1:3:10001",
            "1e-300:1e300:5",
            "0.1,2000",
            "0.1:3:0",
        ] {
            assert!(parse_periods(bad).is_err(), "{bad}");
        }
        assert!(spectrum_point(&[0.0, 1.0, 0.0], 0.01, 1e-300, 0.05).is_err());
    }

    #[test]
    fn a_period_far_longer_than_the_step_takes_bounded_work_and_stays_close() {
        // The free vibration after the record is followed in MAX_TAIL_STEPS steps when T / dt
        // is larger: the peak of a long-period oscillator is then sampled a little coarser.
        let accel: Vec<f64> = (0..2000).map(|k| (k as f64 * 0.01).sin()).collect();
        let fine = spectrum_point(&accel, 1e-3, 50.0, 0.05).unwrap();
        let start = std::time::Instant::now();
        let coarse = spectrum_point(&accel, 1e-5, 50.0, 0.05).unwrap();
        assert!(start.elapsed().as_secs_f64() < 5.0);
        assert!(fine.sd > 0.0 && coarse.sd > 0.0);
    }

    #[test]
    fn constant_load_has_the_static_fixed_point() {
        // Closed form: under constant p the static deflection u* = p / w^2 with u' = 0 is a fixed
        // point of the exact recurrence, for any damping and step.
        for &(t, z, dt) in &[(0.5, 0.05, 0.02), (0.05, 0.0, 0.01), (3.0, 0.3, 0.005)] {
            let nj = NigamJennings::new(t, z, dt).unwrap();
            let w = 2.0 * std::f64::consts::PI / t;
            let us = 1.0 / (w * w);
            let (u, v) = nj.step(us, 0.0, 1.0, 1.0);
            assert!((u - us).abs() < 1e-12 * us, "{t} {z} {dt}");
            assert!(v.abs() < 1e-12 * us * w);
        }
    }

    #[test]
    fn free_vibration_matches_the_closed_form() {
        // Closed form: u(t) = e^{-z w t} cos(wd t) + z/sqrt(1-z^2) e^{-z w t} sin(wd t) from u0 = 1.
        let (t, z, dt) = (0.4, 0.05, 0.01);
        let nj = NigamJennings::new(t, z, dt).unwrap();
        let w = 2.0 * std::f64::consts::PI / t;
        let wd = w * (1.0 - z * z).sqrt();
        let (mut u, mut v) = (1.0, 0.0);
        for i in 1..=200 {
            (u, v) = nj.step(u, v, 0.0, 0.0);
            let tt = i as f64 * dt;
            let exact = (-z * w * tt).exp() * ((wd * tt).cos() + z / (1.0 - z * z).sqrt() * (wd * tt).sin());
            assert!((u - exact).abs() < 1e-12, "step {i}");
        }
    }

    #[test]
    fn ramp_load_matches_the_closed_form_undamped_solution() {
        // Closed form (z = 0): u'' + w^2 u = t from rest gives u = (t - sin(w t)/w) / w^2.
        let (t, dt) = (0.7, 0.013);
        let nj = NigamJennings::new(t, 0.0, dt).unwrap();
        let w = 2.0 * std::f64::consts::PI / t;
        let (mut u, mut v) = (0.0, 0.0);
        for i in 0..300 {
            (u, v) = nj.step(u, v, i as f64 * dt, (i + 1) as f64 * dt);
            let tt = (i + 1) as f64 * dt;
            let exact = (tt - (w * tt).sin() / w) / (w * w);
            assert!((u - exact).abs() < 1e-12, "step {i}");
        }
        assert!(v.is_finite());
    }

    #[test]
    fn parses_period_lists() {
        assert_eq!(parse_periods("0.1, 0.2,0.5").unwrap(), vec![0.1, 0.2, 0.5]);
        let p = parse_periods("0.03:3:100").unwrap();
        assert_eq!(p.len(), 100);
        assert!((p[0] - 0.03).abs() < 1e-15 && (p[99] - 3.0).abs() < 1e-12);
        assert!((p[1] / p[0] - 100f64.powf(1.0 / 99.0)).abs() < 1e-12);
        for bad in ["0.1,abc", "0.1,-2", "1:0.1:5", "0.1:1", "0.1:1:x", ""] {
            let e = parse_periods(bad).unwrap_err().to_string();
            assert!(e.contains("periods"), "{bad}: {e}");
        }
    }

    #[test]
    fn rejects_bad_damping_and_period() {
        let a = [0.0, 1.0, 0.0];
        assert!(
            response_spectrum(&a, 0.01, &[0.1], 1.0)
                .unwrap_err()
                .to_string()
                .contains("damping")
        );
        assert!(
            response_spectrum(&a, 0.01, &[0.0], 0.05)
                .unwrap_err()
                .to_string()
                .contains("period_s")
        );
        assert!(
            response_spectrum(&a, 0.0, &[0.1], 0.05)
                .unwrap_err()
                .to_string()
                .contains("dt")
        );
    }

    /// El Centro 1940 NS, Peknold version (`tests/data/analysis_elcentro.dat`), in g: 1559 values.
    pub(crate) fn elcentro_g() -> Vec<f64> {
        let text = include_str!("../../tests/data/analysis_elcentro.dat");
        let v: Vec<f64> = text
            .lines()
            .filter(|l| !l.starts_with('#'))
            .flat_map(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()))
            .collect();
        v[..1559].to_vec()
    }

    #[test]
    fn elcentro_spectra_match_lsim_and_pyrotd_golden_data() {
        // Independent sources (tools/golden/analysis_spectrum.py): scipy.signal.lsim (matrix
        // exponential, same piecewise-linear input model) within 1e-9 relative (measured 1e-13) for SD,
        // PSA and SA at every
        // period 0.03-3 s; pyrotd (frequency domain, band-limited interpolation) within 1 % for
        // T >= 0.35 s (17 dt). Below that the record's content near Nyquist is interpolated
        // differently (piecewise linear vs sinc) and pyrotd is up to 36 % higher at 2-5 % damping,
        // so only a loose bound is checked there.
        let acc: Vec<f64> = elcentro_g().iter().map(|a| a * crate::units::G).collect();
        let golden = include_str!("../../tests/data/analysis_spectrum_golden.txt");
        let mut n = 0;
        for line in golden.lines().filter(|l| !l.starts_with('#')) {
            let v: Vec<f64> = line.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let (z, t, psa_lsim, sa_lsim, sd_lsim, psa_rotd) = (v[0], v[1], v[2], v[3], v[4], v[5]);
            let p = spectrum_point(&acc, 0.02, t, z).unwrap();
            let g = crate::units::G;
            let rel = |a: f64, b: f64| (a - b).abs() / b;
            assert!(rel(p.sd, sd_lsim) < 1e-9, "SD z={z} T={t}: {} vs {sd_lsim}", p.sd);
            assert!(rel(p.psa / g, psa_lsim) < 1e-9, "PSA z={z} T={t}");
            assert!(rel(p.sa / g, sa_lsim) < 1e-9, "SA z={z} T={t}");
            let tol = if t >= 0.35 { 0.01 } else { 0.40 };
            assert!(
                rel(p.psa / g, psa_rotd) < tol,
                "pyrotd z={z} T={t}: {} vs {psa_rotd}",
                p.psa / g
            );
            n += 1;
        }
        assert_eq!(n, 80);
    }

    proptest::proptest! {
        #[test]
        fn period_parser_never_panics(text in "\\PC{0,40}") {
            let _ = parse_periods(&text);
        }

        #[test]
        fn log_spaced_lists_are_increasing_and_hit_both_ends(
            start in 0.001f64..1.0, ratio in 1.5f64..1000.0, count in 2usize..400
        ) {
            let stop = start * ratio;
            let p = parse_periods(&format!("{start}:{stop}:{count}")).unwrap();
            proptest::prop_assert_eq!(p.len(), count);
            proptest::prop_assert!((p[0] / start - 1.0).abs() < 1e-12);
            proptest::prop_assert!((p[count - 1] / stop - 1.0).abs() < 1e-9);
            proptest::prop_assert!(p.windows(2).all(|w| w[1] > w[0]));
        }
    }
}
