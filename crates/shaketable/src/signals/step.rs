//! Step references with optional linear ramp.
//!
//! `x(t) = 0` for `t < t0`, `A (t - t0) / ramp_s` during the ramp, `A` after (`ramp_s = 0`: a
//! jump at the first sample with `t >= t0`). Velocity and acceleration by central differences.

use super::trajectory::{SignalError, Trajectory, check_grid, check_value, invalid};

/// A (ramped) step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Step {
    /// Final value.
    pub amplitude: f64,
    /// Start time in s.
    pub t0: f64,
    /// Ramp duration in s (0: ideal step).
    pub ramp_s: f64,
}

impl Step {
    /// Check every field (error names it).
    pub fn validate(&self) -> Result<(), SignalError> {
        if !self.amplitude.is_finite() {
            return Err(invalid("amplitude", "not finite"));
        }
        check_value("t0", self.t0, false)?;
        check_value("ramp_s", self.ramp_s, false)
    }

    /// Value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        if t < self.t0 {
            0.0
        } else if self.ramp_s > 0.0 && t < self.t0 + self.ramp_s {
            self.amplitude * (t - self.t0) / self.ramp_s
        } else {
            self.amplitude
        }
    }

    /// `n` samples at step `dt`.
    pub fn samples(&self, n: usize, dt: f64) -> Result<Vec<f64>, SignalError> {
        self.validate()?;
        check_grid(n, dt)?;
        Ok((0..n).map(|i| self.value(i as f64 * dt)).collect())
    }

    /// Position with numerically differentiated velocity and acceleration.
    pub fn trajectory(&self, n: usize, dt: f64) -> Result<Trajectory, SignalError> {
        Ok(Trajectory::from_position(self.samples(n, dt)?, dt))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_reaches_the_amplitude_at_t0_plus_ramp() {
        // Hand-computed: A = 2, t0 = 0.1, ramp 0.2 -> x(0.2) = 1, x(0.3) = 2.
        let s = Step {
            amplitude: 2.0,
            t0: 0.1,
            ramp_s: 0.2,
        };
        let x = s.samples(41, 0.01).unwrap();
        assert_eq!(x[5], 0.0);
        assert!((x[20] - 1.0).abs() < 1e-12);
        assert!((x[30] - 2.0).abs() < 1e-12);
        let tr = s.trajectory(41, 0.01).unwrap();
        assert!((tr.vel[20] - 10.0).abs() < 1e-9);
        assert!(
            Step { ramp_s: -1.0, ..s }
                .samples(5, 0.1)
                .unwrap_err()
                .to_string()
                .contains("ramp_s")
        );
    }
}
