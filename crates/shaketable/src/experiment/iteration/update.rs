//! The drive update: the regularised inverse of the FRF applied to the error per frequency.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex64;
use serde::Serialize;

use super::frf::AxisFrf;
use super::{IterationError, invalid};

/// Relaxation and regularisation of the drive update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UpdateParams {
    /// Relaxation `alpha`, in (0, 1].
    pub relaxation: f64,
    /// Largest gain `g_max` of the regularised inverse (`mu = 1 / (4 g_max^2)`).
    pub max_gain: f64,
    /// Lines whose coherence is below this get no update.
    pub min_coherence: f64,
}

impl Default for UpdateParams {
    /// alpha 0.8, g_max 4, coherence at least 0.5.
    fn default() -> Self {
        Self {
            relaxation: 0.8,
            max_gain: 4.0,
            min_coherence: 0.5,
        }
    }
}

impl UpdateParams {
    pub(super) fn validate(&self) -> Result<(), IterationError> {
        if !(self.relaxation > 0.0 && self.relaxation <= 1.0) {
            return Err(invalid(format!(
                "relaxation {} is not in (0, 1]",
                self.relaxation
            )));
        }
        if !(self.max_gain.is_finite() && self.max_gain > 0.0) {
            return Err(invalid(format!(
                "the largest inverse gain {} is not positive",
                self.max_gain
            )));
        }
        if !(0.0..=1.0).contains(&self.min_coherence) {
            return Err(invalid(format!(
                "the coherence threshold {} is not in [0, 1]",
                self.min_coherence
            )));
        }
        Ok(())
    }
}

/// `(H^H H + mu I)^-1 H^H` of a 2 x 2 complex matrix (`coords` = 1: the scalar
/// `conj(h) / (|h|^2 + mu)` of `[0][0]`).
pub fn regularised_inverse(h: &[[Complex64; 2]; 2], mu: f64, coords: usize) -> [[Complex64; 2]; 2] {
    let zero = Complex64::new(0.0, 0.0);
    if coords == 1 {
        return [[h[0][0].conj() / (h[0][0].norm_sqr() + mu), zero], [zero, zero]];
    }
    // A = H^H H + mu I.
    let hh = |r: usize, c: usize| h[0][r].conj() * h[0][c] + h[1][r].conj() * h[1][c];
    let a = [[hh(0, 0) + mu, hh(0, 1)], [hh(1, 0), hh(1, 1) + mu]];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let inv = [[a[1][1] / det, -a[0][1] / det], [-a[1][0] / det, a[0][0] / det]];
    let mut g = [[zero; 2]; 2];
    for (r, row) in g.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            // (A^-1 H^H)[r][c] = sum_m A^-1[r][m] conj(H[c][m]).
            *v = inv[r][0] * h[c][0].conj() + inv[r][1] * h[c][1].conj();
        }
    }
    g
}

/// The drive correction of each table on one axis from its error `errors[t]` (target minus
/// achieved, one value per sample; module doc): `alpha W H_reg^-1` applied per frequency in
/// common/differential coordinates.
pub fn drive_update(
    frf: &AxisFrf,
    errors: &[Vec<f64>],
    dt: f64,
    p: &UpdateParams,
) -> Result<Vec<Vec<f64>>, IterationError> {
    p.validate()?;
    let n = errors.first().map_or(0, Vec::len);
    if n < 2 || errors.iter().any(|e| e.len() != n) || !(1..=2).contains(&errors.len()) {
        return Err(invalid(
            "the errors of one or two tables, of equal length, are needed",
        ));
    }
    let coords = frf.coordinates.min(errors.len());
    let ec: Vec<Vec<f64>> = if errors.len() == 2 {
        vec![
            errors[0]
                .iter()
                .zip(&errors[1])
                .map(|(a, b)| 0.5 * (a + b))
                .collect(),
            errors[0]
                .iter()
                .zip(&errors[1])
                .map(|(a, b)| 0.5 * (a - b))
                .collect(),
        ]
    } else {
        vec![errors[0].clone(), vec![0.0; n]]
    };
    // Zero-padded to a power of two with at least 2 s (or 25 %) of room for the wrap-around.
    let len = (n + ((2.0 / dt) as usize).max(n / 4)).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(len);
    let ifft = planner.plan_fft_inverse(len);
    let spectra: Vec<Vec<Complex64>> = ec
        .iter()
        .map(|e| {
            let mut buf = vec![0.0; len];
            buf[..n].copy_from_slice(e);
            let mut spec = fft.make_output_vec();
            let _ = fft.process(&mut buf, &mut spec);
            spec
        })
        .collect();
    let mu = 1.0 / (4.0 * p.max_gain * p.max_gain);
    let bins = len / 2 + 1;
    let zero = Complex64::new(0.0, 0.0);
    let mut out_spec = vec![vec![zero; bins]; 2];
    for m in 1..bins {
        let f = m as f64 / (len as f64 * dt);
        let Some((h, coherence)) = frf.at(f) else { continue };
        let w = coherence[..coords].iter().copied().fold(1.0_f64, f64::min);
        if w < p.min_coherence {
            continue;
        }
        let g = regularised_inverse(&h, mu, coords);
        for (r, out) in out_spec.iter_mut().enumerate().take(coords) {
            out[m] = (g[r][0] * spectra[0][m] + g[r][1] * spectra[1][m]) * (p.relaxation * w);
        }
    }
    let coordinate_corrections: Vec<Vec<f64>> = out_spec
        .into_iter()
        .map(|mut spec| {
            // The inverse of a real signal's spectrum: DC and Nyquist bins real.
            spec[0].im = 0.0;
            spec[bins - 1].im = 0.0;
            let mut buf = vec![0.0; len];
            let _ = ifft.process(&mut spec, &mut buf);
            buf.truncate(n);
            buf.iter_mut().for_each(|v| *v /= len as f64);
            buf
        })
        .collect();
    Ok(if errors.len() == 2 {
        let (c, d) = (&coordinate_corrections[0], &coordinate_corrections[1]);
        vec![
            c.iter().zip(d).map(|(a, b)| a + b).collect(),
            c.iter().zip(d).map(|(a, b)| a - b).collect(),
        ]
    } else {
        vec![coordinate_corrections[0].clone()]
    })
}
