//! Linear and logarithmic swept sines.
//!
//! `x = A sin(theta(t))`; for `0 <= t <= duration` the instantaneous frequency is
//! `f(t) = f0 + (f1 - f0) t / T` (linear) or `f0 (f1/f0)^(t/T)` (log), so
//! `theta = 2 pi (f0 t + (f1 - f0) t^2 / (2T))` or `2 pi f0 T (k^(t/T) - 1) / ln k` with `k = f1/f0`.
//! Velocity `A theta' cos(theta)` and acceleration `A (theta'' cos(theta) - theta'^2 sin(theta))`
//! are analytic. After `duration` the sweep holds f1 (phase continues at constant rate), so any
//! number of samples can be asked without a step.

use super::trajectory::{SignalError, Trajectory, check_grid, check_value, invalid};

/// A swept sine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Chirp {
    /// Start frequency in Hz.
    pub f0: f64,
    /// End frequency in Hz.
    pub f1: f64,
    /// Sweep duration in s.
    pub duration: f64,
    /// Amplitude.
    pub amplitude: f64,
    /// Logarithmic (true) or linear (false) sweep.
    pub log: bool,
}

impl Chirp {
    /// Check every field (error names it).
    pub fn validate(&self) -> Result<(), SignalError> {
        check_value("f0", self.f0, true)?;
        check_value("f1", self.f1, true)?;
        check_value("duration", self.duration, true)?;
        check_value("amplitude", self.amplitude, false)
    }

    /// Phase, its rate and its second derivative at time t (f1 held after `duration`).
    fn phase(&self, t: f64) -> (f64, f64, f64) {
        if t > self.duration {
            let (th, dth, _) = self.phase(self.duration);
            return (th + dth * (t - self.duration), dth, 0.0);
        }
        let two_pi = 2.0 * std::f64::consts::PI;
        let (f0, f1, tt) = (self.f0, self.f1, self.duration);
        if self.log && (f1 - f0).abs() > 1e-12 * f0 {
            let lk = (f1 / f0).ln();
            let g = (lk * t / tt).exp();
            (
                two_pi * f0 * tt * (g - 1.0) / lk,
                two_pi * f0 * g,
                two_pi * f0 * g * lk / tt,
            )
        } else {
            let r = (f1 - f0) / tt;
            (
                two_pi * (f0 * t + 0.5 * r * t * t),
                two_pi * (f0 + r * t),
                two_pi * r,
            )
        }
    }

    /// Instantaneous frequency in Hz at time t.
    pub fn frequency_at(&self, t: f64) -> f64 {
        self.phase(t).1 / (2.0 * std::f64::consts::PI)
    }

    /// Number of samples that cover the sweep exactly: floor(duration/dt) + 1.
    pub fn sweep_len(&self, dt: f64) -> usize {
        (self.duration / dt + 1e-9).floor() as usize + 1
    }

    /// `n` samples of position, velocity and acceleration at step `dt` (t = i dt).
    pub fn trajectory(&self, n: usize, dt: f64) -> Result<Trajectory, SignalError> {
        self.validate()?;
        check_grid(n, dt)?;
        let nyq = 0.5 / dt;
        if self.f0.max(self.f1) >= nyq {
            return Err(invalid(
                "f1",
                format!("sweep reaches the Nyquist frequency {nyq} Hz"),
            ));
        }
        let (mut pos, mut vel, mut acc) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for i in 0..n {
            let (th, dth, ddth) = self.phase(i as f64 * dt);
            let (s, c) = th.sin_cos();
            pos.push(self.amplitude * s);
            vel.push(self.amplitude * dth * c);
            acc.push(self.amplitude * (ddth * c - dth * dth * s));
        }
        Ok(Trajectory { dt, pos, vel, acc })
    }

    /// `n` position samples at step `dt`.
    pub fn samples(&self, n: usize, dt: f64) -> Result<Vec<f64>, SignalError> {
        Ok(self.trajectory(n, dt)?.pos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_from_f0_to_f1_with_consistent_derivatives() {
        // Closed form: f(0) = f0, f(T) = f1 for both sweep laws; analytic derivatives checked
        // against central differences of the position.
        for log in [false, true] {
            let c = Chirp {
                f0: 0.5,
                f1: 20.0,
                duration: 10.0,
                amplitude: 1e-3,
                log,
            };
            assert!((c.frequency_at(0.0) - 0.5).abs() < 1e-12);
            assert!((c.frequency_at(10.0) - 20.0).abs() < 1e-9);
            let dt = 1e-4;
            assert_eq!(c.sweep_len(dt), 100_001);
            let tr = c.trajectory(c.sweep_len(dt) + 5000, dt).unwrap();
            let num = Trajectory::from_position(tr.pos.clone(), dt);
            let peak_a = 1e-3 * (2.0 * std::f64::consts::PI * 20.0_f64).powi(2);
            // Through the end of the sweep and 0.5 s of held f1 after it.
            for i in (1..105_000).step_by(7) {
                assert!((num.acc[i] - tr.acc[i]).abs() < 2e-3 * peak_a, "log={log} i={i}");
            }
        }
        let bad = Chirp {
            f0: 1.0,
            f1: 600.0,
            duration: 1.0,
            amplitude: 1.0,
            log: false,
        };
        assert!(bad.samples(1000, 1e-3).unwrap_err().to_string().contains("f1"));
    }
}
