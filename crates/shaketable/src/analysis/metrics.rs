//! Error metrics, peak ground motion (PGA/PGV/PGD) and sine amplitude/phase comparison.

use super::thd::fit_harmonics;
use super::{AnalysisError, check_dt, check_same_len, check_signal};

/// Root mean square of `x` (0 for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Largest absolute value of `x` (0 for an empty slice).
pub fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The strong-motion window of an acceleration history `a`: the first and the last sample whose
/// magnitude reaches 5 % of the peak (a bracketed duration, Bolt's with a relative threshold),
/// `last > first`; `(0, 0)` for fewer than two samples.
pub fn strong_motion_window(a: &[f64]) -> (usize, usize) {
    if a.len() < 2 {
        return (0, 0);
    }
    let peak = peak_abs(a);
    let first = a.iter().position(|v| v.abs() >= 0.05 * peak).unwrap_or(0);
    let last = a
        .iter()
        .rposition(|v| v.abs() >= 0.05 * peak)
        .unwrap_or(a.len() - 1);
    let first = first.min(a.len() - 2);
    (first, last.max(first + 1))
}

/// Arithmetic mean of `x` (0 for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Maximum and RMS of `measured - reference`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ErrorMetrics {
    /// `max |e|`.
    pub max_abs: f64,
    /// `sqrt(mean(e^2))`.
    pub rms: f64,
}

/// Max and RMS tracking error of `measured` against `reference` (same length, finite).
pub fn error_metrics(reference: &[f64], measured: &[f64]) -> Result<ErrorMetrics, AnalysisError> {
    check_same_len("reference", reference, "measured", measured)?;
    check_signal("reference", reference, 1)?;
    check_signal("measured", measured, 1)?;
    let (mut max_abs, mut sse) = (0.0_f64, 0.0);
    for (r, m) in reference.iter().zip(measured) {
        let e = m - r;
        max_abs = max_abs.max(e.abs());
        sse += e * e;
    }
    Ok(ErrorMetrics {
        max_abs,
        rms: (sse / reference.len() as f64).sqrt(),
    })
}

/// Cumulative trapezoidal integral of `x` at step `dt`, starting from 0:
/// `y_0 = 0, y_{i+1} = y_i + dt (x_i + x_{i+1}) / 2`.
pub fn integrate_trapezoid(x: &[f64], dt: f64) -> Vec<f64> {
    let mut y = Vec::with_capacity(x.len());
    let mut acc = 0.0;
    if let Some(&first) = x.first() {
        y.push(0.0);
        let mut prev = first;
        for &v in &x[1..] {
            acc += 0.5 * dt * (prev + v);
            y.push(acc);
            prev = v;
        }
    }
    y
}

/// Peak ground acceleration, velocity and displacement (SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GroundMotionPeaks {
    /// Peak |a| in m/s^2.
    pub pga: f64,
    /// Peak |v| in m/s.
    pub pgv: f64,
    /// Peak |d| in m.
    pub pgd: f64,
}

/// PGA, PGV and PGD of an acceleration history (m/s^2, step `dt`): the mean is removed from the
/// acceleration, then it is integrated twice with the trapezoidal rule from rest.
/// PGA is that of the record as given (mean not removed).
pub fn ground_motion_peaks(accel: &[f64], dt: f64) -> Result<GroundMotionPeaks, AnalysisError> {
    check_dt(dt)?;
    check_signal("accel", accel, 2)?;
    let m = mean(accel);
    let centred: Vec<f64> = accel.iter().map(|a| a - m).collect();
    let vel = integrate_trapezoid(&centred, dt);
    let disp = integrate_trapezoid(&vel, dt);
    Ok(GroundMotionPeaks {
        pga: peak_abs(accel),
        pgv: peak_abs(&vel),
        pgd: peak_abs(&disp),
    })
}

/// Peaks of an already consistent motion (no mean removal, no integration).
pub fn motion_peaks(acc: &[f64], vel: &[f64], pos: &[f64]) -> GroundMotionPeaks {
    GroundMotionPeaks {
        pga: peak_abs(acc),
        pgv: peak_abs(vel),
        pgd: peak_abs(pos),
    }
}

/// A least-squares sine fit `x = offset + amplitude sin(2 pi f t + phase)` at a known frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SineFit {
    /// Amplitude (units of x).
    pub amplitude: f64,
    /// Phase in radians.
    pub phase: f64,
    /// Constant offset.
    pub offset: f64,
}

/// Fit a sine of known frequency `freq_hz` to `x` sampled at `dt` (t = i dt), by linear least
/// squares on `[1, sin, cos]`.
pub fn fit_sine(x: &[f64], dt: f64, freq_hz: f64) -> Result<SineFit, AnalysisError> {
    let fit = fit_harmonics(x, dt, freq_hz, 1)?;
    Ok(SineFit {
        amplitude: fit.amplitudes[0],
        phase: fit.phases[0],
        offset: fit.offset,
    })
}

/// Amplitude and phase of a measured sine against its reference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SineComparison {
    /// Reference fit.
    pub reference: SineFit,
    /// Measured fit.
    pub measured: SineFit,
    /// `A_measured / A_reference`.
    pub amplitude_ratio: f64,
    /// `A_measured - A_reference`.
    pub amplitude_error: f64,
    /// `phase_measured - phase_reference`, wrapped to (-pi, pi] (negative: measured lags).
    pub phase_error_rad: f64,
}

/// Compare amplitude and phase of two sine histories at `freq_hz`.
pub fn compare_sines(
    reference: &[f64],
    measured: &[f64],
    dt: f64,
    freq_hz: f64,
) -> Result<SineComparison, AnalysisError> {
    check_same_len("reference", reference, "measured", measured)?;
    let r = fit_sine(reference, dt, freq_hz)?;
    let m = fit_sine(measured, dt, freq_hz)?;
    let mut dphi = m.phase - r.phase;
    while dphi > std::f64::consts::PI {
        dphi -= 2.0 * std::f64::consts::PI;
    }
    while dphi <= -std::f64::consts::PI {
        dphi += 2.0 * std::f64::consts::PI;
    }
    Ok(SineComparison {
        reference: r,
        measured: m,
        amplitude_ratio: m.amplitude / r.amplitude,
        amplitude_error: m.amplitude - r.amplitude,
        phase_error_rad: dphi,
    })
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_strong_motion_window_brackets_the_samples_above_5_percent_of_the_peak() {
        // Hand-made record: quiet, a burst from sample 3 to 6 (peak 2, 0.1 is exactly 5 %), quiet.
        let a = [0.01, -0.02, 0.0, 0.1, -2.0, 1.0, -0.3, 0.09, 0.0];
        assert_eq!(strong_motion_window(&a), (3, 6));
        assert_eq!(strong_motion_window(&[1.0]), (0, 0));
        assert_eq!(strong_motion_window(&[0.0, 0.0, 0.0]), (0, 2));
    }
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn error_metrics_of_a_known_difference() {
        // Hand-computed: errors [1, -2, 2, 0] -> max 2, rms sqrt(9/4) = 1.5.
        let r = [0.0, 1.0, 2.0, 3.0];
        let m = [1.0, -1.0, 4.0, 3.0];
        let e = error_metrics(&r, &m).unwrap();
        assert_eq!(e.max_abs, 2.0);
        assert!((e.rms - 1.5).abs() < 1e-15);
        assert!(error_metrics(&r, &m[..3]).is_err());
    }

    #[test]
    fn trapezoid_integrates_a_ramp_exactly() {
        // Closed form: integral of t from 0 is t^2/2, exact for the trapezoid rule on a line.
        let dt = 0.1;
        let x: Vec<f64> = (0..11).map(|i| i as f64 * dt).collect();
        let y = integrate_trapezoid(&x, dt);
        assert!((y[10] - 0.5).abs() < 1e-14);
    }

    #[test]
    fn sine_comparison_recovers_gain_and_lag() {
        // Closed form: measured = 0.9 sin(w t - 0.2) against sin(w t).
        let (dt, f) = (1e-3, 20.0);
        let r: Vec<f64> = (0..1000).map(|i| (2.0 * PI * f * i as f64 * dt).sin()).collect();
        let m: Vec<f64> = (0..1000)
            .map(|i| 0.9 * (2.0 * PI * f * i as f64 * dt - 0.2).sin())
            .collect();
        let c = compare_sines(&r, &m, dt, f).unwrap();
        assert!((c.amplitude_ratio - 0.9).abs() < 1e-12);
        assert!((c.phase_error_rad + 0.2).abs() < 1e-12);
    }

    #[test]
    fn peaks_of_a_sine_motion() {
        // Closed form: a = -A w^2 sin(w t) with zero mean over whole periods integrates to
        // v = A w (cos(w t) - 1)... from rest, so PGV = 2 A w and PGD grows; only PGA and PGV
        // are checked: PGA = A w^2, PGV = 2 A w.
        let (dt, f, amp) = (1e-4, 1.0, 0.01);
        let w = 2.0 * PI * f;
        let a: Vec<f64> = (0..=20000)
            .map(|i| -amp * w * w * (w * i as f64 * dt).sin())
            .collect();
        let p = ground_motion_peaks(&a, dt).unwrap();
        assert!((p.pga - amp * w * w).abs() < 1e-6 * amp * w * w);
        assert!((p.pgv - 2.0 * amp * w).abs() < 1e-4 * amp * w, "{}", p.pgv);
    }

    #[test]
    fn elcentro_peaks_match_the_shared_data_readme() {
        // Independent source: tests/data/README.md (computed with numpy): elcentro.dat with
        // the mean removed and trapezoidal integration has PGV 0.361 m/s and PGD 0.214 m; PGA
        // 0.3188 g.
        let text = include_str!("../../tests/data/analysis_elcentro.dat");
        let rec = crate::signals::record::parse_record(text, "analysis_elcentro.dat", None).unwrap();
        let p = ground_motion_peaks(&rec.accel_ms2(), rec.dt).unwrap();
        assert!((p.pga / crate::units::G - 0.3188).abs() < 5e-5, "{}", p.pga);
        assert!((p.pgv - 0.361).abs() < 0.0015, "PGV {}", p.pgv);
        assert!((p.pgd - 0.214).abs() < 0.0015, "PGD {}", p.pgd);
    }
}
