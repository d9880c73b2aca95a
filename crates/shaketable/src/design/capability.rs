//! The maximum capability curve of Fig. 4: sine amplitude limits versus frequency.
//!
//! For a sine of frequency f (w = 2 pi f) the displacement amplitude is limited by
//! X(f) = min(X_max, V_max / w, A_max / w^2); velocity and acceleration follow as w X and w^2 X.
//! The corners ("turning points") are f1 = V_max / (2 pi X_max) (displacement to velocity) and
//! f2 = A_max / (2 pi V_max) (velocity to acceleration): 0.637 Hz (X/Y), 0.796 Hz (Z), 6.24 Hz.

use std::f64::consts::PI;

use serde::Serialize;

/// Limits of one direction and the corner frequencies of its capability curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CapabilityCurve {
    /// Displacement amplitude limit [m].
    pub max_displacement_m: f64,
    /// Velocity amplitude limit [m/s].
    pub max_velocity_m_s: f64,
    /// Acceleration amplitude limit [m/s^2].
    pub max_acceleration_m_s2: f64,
    /// Displacement/velocity corner f1 = V / (2 pi X) [Hz].
    pub first_corner_hz: f64,
    /// Velocity/acceleration corner f2 = A / (2 pi V) [Hz].
    pub second_corner_hz: f64,
}

/// One point of the curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CapabilityPoint {
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// Displacement amplitude [m].
    pub displacement_m: f64,
    /// Velocity amplitude [m/s].
    pub velocity_m_s: f64,
    /// Acceleration amplitude [m/s^2].
    pub acceleration_m_s2: f64,
}

impl CapabilityCurve {
    /// The curve of a direction with these limits.
    pub fn new(max_displacement_m: f64, max_velocity_m_s: f64, max_acceleration_m_s2: f64) -> Self {
        Self {
            max_displacement_m,
            max_velocity_m_s,
            max_acceleration_m_s2,
            first_corner_hz: max_velocity_m_s / (2.0 * PI * max_displacement_m),
            second_corner_hz: max_acceleration_m_s2 / (2.0 * PI * max_velocity_m_s),
        }
    }

    /// Amplitudes at frequency `f` [Hz].
    pub fn at(&self, frequency_hz: f64) -> CapabilityPoint {
        let w = 2.0 * PI * frequency_hz;
        let x = self
            .max_displacement_m
            .min(self.max_velocity_m_s / w)
            .min(self.max_acceleration_m_s2 / (w * w));
        CapabilityPoint {
            frequency_hz,
            displacement_m: x,
            velocity_m_s: w * x,
            acceleration_m_s2: w * w * x,
        }
    }

    /// `n >= 2` log-spaced points from `f_lo` to `f_hi` [Hz].
    pub fn sample(&self, f_lo: f64, f_hi: f64, n: usize) -> Vec<CapabilityPoint> {
        let n = n.max(2);
        let ratio = (f_hi / f_lo).ln();
        (0..n)
            .map(|k| self.at(f_lo * (ratio * k as f64 / (n - 1) as f64).exp()))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::G;

    #[test]
    fn corners_match_notes_values() {
        // Fig. 4's corners (docs/paper-errata.md, "Capability-curve corners"): 0.637 Hz (X/Y),
        // 0.796 Hz (Z), 6.24 Hz; closed form V/(2 pi X), A/(2 pi V).
        let xy = CapabilityCurve::new(0.125, 0.5, 2.0 * G);
        let z = CapabilityCurve::new(0.1, 0.5, 2.0 * G);
        // 0.5 / (2 pi 0.125) = 2/pi * 1.0 = 0.63662 Hz.
        assert!((xy.first_corner_hz - std::f64::consts::FRAC_2_PI).abs() < 1e-5);
        assert!((z.first_corner_hz - 0.7958).abs() < 1e-4);
        assert!((xy.second_corner_hz - 6.238).abs() < 1e-3);
    }

    #[test]
    fn each_branch_holds_one_limit() {
        let c = CapabilityCurve::new(0.125, 0.5, 2.0 * G);
        let low = c.at(0.2);
        assert_eq!(low.displacement_m, 0.125);
        let mid = c.at(2.0);
        assert!((mid.velocity_m_s - 0.5).abs() < 1e-12);
        let high = c.at(30.0);
        assert!((high.acceleration_m_s2 - 19.6).abs() < 1e-9);
        // At the corners two limits meet.
        let p = c.at(c.second_corner_hz);
        assert!((p.velocity_m_s - 0.5).abs() < 1e-9 && (p.acceleration_m_s2 - 19.6).abs() < 1e-9);
        let s = c.sample(0.1, 50.0, 50);
        assert_eq!(s.len(), 50);
        assert!((s[49].frequency_hz - 50.0).abs() < 1e-9);
    }
}
