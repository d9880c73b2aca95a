//! The second-order low-pass on the normalised sliding surface (ours, not in the paper).

use crate::control::param_error::{ControlParamError, check_positive};
use crate::dsp::filter::Sos;

/// Default corner of the surface filter, Hz (see [`SurfaceFilter`]).
pub const DEFAULT_FILTER_CORNER_HZ: f64 = 10.0;
/// Default damping of the surface filter (Butterworth).
pub const DEFAULT_FILTER_DAMPING: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl Default for SurfaceFilter {
    /// [`DEFAULT_FILTER_CORNER_HZ`], Butterworth damping.
    fn default() -> Self {
        Self::new(DEFAULT_FILTER_CORNER_HZ, DEFAULT_FILTER_DAMPING)
    }
}

/// Second-order low-pass on the normalised surface, `F(s) = w_c^2 / (s^2 + 2 zeta w_c s + w_c^2)`,
/// discretised with the bilinear transform pre-warped at `w_c = 2 pi corner_hz` (so the corner
/// and its -3 dB point for zeta = 1/sqrt 2 sit exactly at `corner_hz`; unit gain at DC).
///
/// Not in the paper: the surface `(1 + s/lambda)^2 e` rises as `w^2` above lambda, and the
/// acceleration it reads is noisy and lags, so without it any useful reaching gain destabilises
/// the differential mode above the oil column (docs/sync-results.md). Above `corner_hz` the
/// filtered surface stays flat instead of rising as `w^2`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceFilter {
    /// Corner frequency, Hz.
    pub corner_hz: f64,
    /// Damping ratio zeta (1/sqrt 2: Butterworth).
    pub damping: f64,
}

impl SurfaceFilter {
    /// A filter with the given corner and damping.
    pub fn new(corner_hz: f64, damping: f64) -> Self {
        Self { corner_hz, damping }
    }

    /// Check the fields for sample period `ts` (the corner must lie below Nyquist).
    pub fn validate(&self, ts: f64) -> Result<(), ControlParamError> {
        check_positive("filter.corner_hz", self.corner_hz)?;
        check_positive("filter.damping", self.damping)?;
        if self.corner_hz >= 0.5 / ts {
            return Err(ControlParamError::scalar(
                "filter.corner_hz",
                self.corner_hz,
                "must lie below the Nyquist frequency",
            ));
        }
        Ok(())
    }

    /// The discrete section at sample period `ts` (bilinear, pre-warped at the corner).
    pub fn section(&self, ts: f64) -> Sos {
        let w = std::f64::consts::TAU * self.corner_hz;
        let k = w / (w * ts / 2.0).tan();
        let z = self.damping;
        let d0 = k * k + 2.0 * z * w * k + w * w;
        let g = w * w / d0;
        Sos {
            b: [g, 2.0 * g, g],
            a: [2.0 * (w * w - k * k) / d0, (k * k - 2.0 * z * w * k + w * w) / d0],
        }
    }

    /// Frequency response of the discrete filter at `w` rad/s, sample period `ts`.
    pub fn response(&self, w: f64, ts: f64) -> realfft::num_complex::Complex64 {
        let (re, im) = self.section(ts).response(w * ts);
        realfft::num_complex::Complex64::new(re, im)
    }
}
