//! Sine references with optional cosine fade-in/fade-out.
//!
//! `x(t) = offset + A w(t) sin(2 pi f t + phase)`, with w the [`cosine_fade`] envelope over
//! `fade_s` at both ends (so the velocity starts and ends at zero, no step). Velocity and
//! acceleration are analytic (product rule on w and the sine).

use super::trajectory::{SignalError, Trajectory, check_grid, check_value, cosine_fade, invalid};

/// A faded sine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sine {
    /// Amplitude (m for a displacement reference).
    pub amplitude: f64,
    /// Frequency in Hz.
    pub freq_hz: f64,
    /// Phase in rad.
    pub phase: f64,
    /// Constant offset.
    pub offset: f64,
    /// Fade-in and fade-out duration in s (0: none).
    pub fade_s: f64,
}

impl Sine {
    /// Check every field (error names it).
    pub fn validate(&self) -> Result<(), SignalError> {
        check_value("amplitude", self.amplitude, false)?;
        check_value("freq_hz", self.freq_hz, true)?;
        check_value("fade_s", self.fade_s, false)?;
        if !self.phase.is_finite() {
            return Err(invalid("phase", "not finite"));
        }
        if !self.offset.is_finite() {
            return Err(invalid("offset", "not finite"));
        }
        Ok(())
    }

    /// `n` samples of position, velocity and acceleration at step `dt` (t = i dt).
    pub fn trajectory(&self, n: usize, dt: f64) -> Result<Trajectory, SignalError> {
        self.validate()?;
        check_grid(n, dt)?;
        let duration = (n - 1) as f64 * dt;
        if 2.0 * self.fade_s > duration {
            return Err(invalid(
                "fade_s",
                format!("2 x {} s is longer than the signal ({duration} s)", self.fade_s),
            ));
        }
        let w = 2.0 * std::f64::consts::PI * self.freq_hz;
        let (mut pos, mut vel, mut acc) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for i in 0..n {
            let t = i as f64 * dt;
            let (e, de, dde) = cosine_fade(t, duration, self.fade_s);
            let (s, c) = (w * t + self.phase).sin_cos();
            let a = self.amplitude;
            pos.push(self.offset + a * e * s);
            vel.push(a * (de * s + e * w * c));
            acc.push(a * (dde * s + 2.0 * de * w * c - e * w * w * s));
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
    fn analytic_derivatives_agree_with_central_differences() {
        // Independent check: numerical differentiation of the position.
        let s = Sine {
            amplitude: 1e-3,
            freq_hz: 5.0,
            phase: 0.3,
            offset: 0.0,
            fade_s: 0.4,
        };
        let dt = 1e-4;
        let tr = s.trajectory(20001, dt).unwrap();
        let num = Trajectory::from_position(tr.pos.clone(), dt);
        let peak_a = 1e-3 * (2.0 * std::f64::consts::PI * 5.0_f64).powi(2);
        for i in 1..20000 {
            assert!((num.vel[i] - tr.vel[i]).abs() < 1e-6, "vel {i}");
            // w'' jumps where the fade ends (t = 0.4 s, 1.6 s): skip those two samples.
            if i != 4000 && i != 16000 {
                assert!((num.acc[i] - tr.acc[i]).abs() < 1e-3 * peak_a, "acc {i}");
            }
        }
        assert_eq!(tr.pos[0], 0.0);
        assert!(tr.vel[0].abs() < 1e-12 && tr.vel[20000].abs() < 1e-9);
    }

    #[test]
    fn rejects_bad_fields_by_name() {
        let s = Sine {
            amplitude: 1.0,
            freq_hz: -1.0,
            phase: 0.0,
            offset: 0.0,
            fade_s: 0.0,
        };
        assert!(s.samples(10, 0.01).unwrap_err().to_string().contains("freq_hz"));
        let s = Sine {
            freq_hz: 1.0,
            fade_s: 1.0,
            ..s
        };
        assert!(s.samples(10, 0.01).unwrap_err().to_string().contains("fade_s"));
    }
}
