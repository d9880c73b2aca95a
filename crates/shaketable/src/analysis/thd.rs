//! Harmonic least-squares fit at a known fundamental, and total harmonic distortion.
//!
//! Model: `x(t) = c + sum_{k=1..K} (a_k sin(2 pi k f t) + b_k cos(2 pi k f t))`, solved by linear
//! least squares (normal equations, Cholesky), so it needs no whole number of periods and no
//! window. Harmonic k has amplitude `A_k = sqrt(a_k^2 + b_k^2)` and phase `phi_k = atan2(b_k, a_k)`
//! in `A_k sin(2 pi k f t + phi_k)`. THD = `sqrt(sum_{k>=2} A_k^2) / A_1`.

use nalgebra::{DMatrix, DVector};

use super::{AnalysisError, check_dt, check_signal, invalid};

/// Result of a harmonic fit.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicFit {
    /// Constant term `c`.
    pub offset: f64,
    /// `A_k` for k = 1..=K (index 0 is the fundamental).
    pub amplitudes: Vec<f64>,
    /// `phi_k` in radians for k = 1..=K.
    pub phases: Vec<f64>,
    /// RMS of the residual after the fit.
    pub residual_rms: f64,
}

impl HarmonicFit {
    /// Total harmonic distortion `sqrt(sum_{k>=2} A_k^2) / A_1` (0 with one harmonic).
    pub fn thd(&self) -> f64 {
        let a1 = self.amplitudes[0];
        let h: f64 = self.amplitudes[1..].iter().map(|a| a * a).sum();
        if a1 > 0.0 { h.sqrt() / a1 } else { f64::INFINITY }
    }
}

/// Fit `n_harmonics` harmonics of `freq_hz` (and an offset) to `x` sampled at `dt`; t = i dt.
///
/// The highest harmonic must stay below the Nyquist frequency and the record must hold at least
/// one period of the fundamental.
pub fn fit_harmonics(
    x: &[f64],
    dt: f64,
    freq_hz: f64,
    n_harmonics: usize,
) -> Result<HarmonicFit, AnalysisError> {
    check_dt(dt)?;
    if n_harmonics == 0 {
        return Err(invalid("n_harmonics", "need at least the fundamental"));
    }
    if !(freq_hz.is_finite() && freq_hz > 0.0) {
        return Err(invalid("freq_hz", format!("{freq_hz} Hz is not positive")));
    }
    let nyquist = 0.5 / dt;
    if freq_hz * n_harmonics as f64 >= nyquist {
        return Err(invalid(
            "n_harmonics",
            format!("harmonic {n_harmonics} of {freq_hz} Hz is above the Nyquist frequency {nyquist} Hz"),
        ));
    }
    let per_period = (1.0 / (freq_hz * dt)).ceil() as usize;
    check_signal("x", x, per_period.max(2 * n_harmonics + 2))?;
    let m = 2 * n_harmonics + 1;
    // Accumulate the normal equations without building the n x m design matrix.
    let mut ata = DMatrix::<f64>::zeros(m, m);
    let mut atb = DVector::<f64>::zeros(m);
    let mut row = vec![0.0; m];
    let w = 2.0 * std::f64::consts::PI * freq_hz * dt;
    for (i, &xi) in x.iter().enumerate() {
        fill_row(&mut row, w * i as f64, n_harmonics);
        for r in 0..m {
            atb[r] += row[r] * xi;
            for c in 0..=r {
                ata[(r, c)] += row[r] * row[c];
            }
        }
    }
    for r in 0..m {
        for c in r + 1..m {
            ata[(r, c)] = ata[(c, r)];
        }
    }
    let coef = ata
        .cholesky()
        .ok_or_else(|| invalid("x", "the harmonic fit is singular (record too short?)"))?
        .solve(&atb);
    let mut sse = 0.0;
    for (i, &xi) in x.iter().enumerate() {
        fill_row(&mut row, w * i as f64, n_harmonics);
        let fit: f64 = row.iter().zip(coef.iter()).map(|(a, b)| a * b).sum();
        sse += (xi - fit).powi(2);
    }
    let (mut amplitudes, mut phases) = (Vec::new(), Vec::new());
    for k in 0..n_harmonics {
        let (a, b) = (coef[1 + 2 * k], coef[2 + 2 * k]);
        amplitudes.push(a.hypot(b));
        phases.push(b.atan2(a));
    }
    Ok(HarmonicFit {
        offset: coef[0],
        amplitudes,
        phases,
        residual_rms: (sse / x.len() as f64).sqrt(),
    })
}

fn fill_row(row: &mut [f64], theta: f64, n_harmonics: usize) {
    row[0] = 1.0;
    for k in 0..n_harmonics {
        let (s, c) = ((k + 1) as f64 * theta).sin_cos();
        row[1 + 2 * k] = s;
        row[2 + 2 * k] = c;
    }
}

/// Total harmonic distortion of `x` at fundamental `freq_hz`, from harmonics 2..=`n_harmonics`.
pub fn thd(x: &[f64], dt: f64, freq_hz: f64, n_harmonics: usize) -> Result<f64, AnalysisError> {
    Ok(fit_harmonics(x, dt, freq_hz, n_harmonics)?.thd())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn recovers_known_harmonics_and_thd() {
        // Closed form: a synthetic signal with A1 = 2, A2 = 0.2, A3 = 0.1 has
        // THD = sqrt(0.04 + 0.01) / 2 = 0.1118.
        let (dt, f) = (1e-3, 7.3);
        let x: Vec<f64> = (0..3000)
            .map(|i| {
                let t = i as f64 * dt;
                0.5 + 2.0 * (2.0 * PI * f * t + 0.3).sin()
                    + 0.2 * (2.0 * PI * 2.0 * f * t - 1.0).sin()
                    + 0.1 * (2.0 * PI * 3.0 * f * t + 2.0).sin()
            })
            .collect();
        let fit = fit_harmonics(&x, dt, f, 5).unwrap();
        assert!((fit.offset - 0.5).abs() < 1e-10);
        assert!((fit.amplitudes[0] - 2.0).abs() < 1e-10);
        assert!((fit.phases[0] - 0.3).abs() < 1e-10);
        assert!((fit.amplitudes[1] - 0.2).abs() < 1e-10);
        assert!((fit.phases[1] + 1.0).abs() < 1e-10);
        assert!(fit.amplitudes[3] < 1e-10);
        assert!((fit.thd() - (0.05_f64).sqrt() / 2.0).abs() < 1e-10);
        assert!(fit.residual_rms < 1e-10);
    }

    #[test]
    fn rejects_harmonics_above_nyquist() {
        let x = vec![0.0; 1000];
        let e = fit_harmonics(&x, 1e-3, 200.0, 3).unwrap_err();
        assert!(e.to_string().contains("n_harmonics"), "{e}");
    }
}
