//! Position / velocity / acceleration histories, numerical differentiation, and cosine tapers.

use thiserror::Error;

/// Errors from signal generators; each names the offending field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SignalError {
    /// A parameter is out of range.
    #[error("signal parameter `{field}` is invalid: {reason}")]
    InvalidParameter {
        /// Field name.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
}

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> SignalError {
    SignalError::InvalidParameter {
        field,
        reason: reason.into(),
    }
}

/// Check a sample step and a sample count.
pub(crate) fn check_grid(n: usize, dt: f64) -> Result<(), SignalError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid("dt", format!("{dt} s is not a positive sample step")));
    }
    if n < 3 {
        return Err(invalid("n", format!("{n} samples; at least 3 are needed")));
    }
    Ok(())
}

/// Check that a value is finite (and, when `positive`, > 0; else >= 0).
pub(crate) fn check_value(field: &'static str, v: f64, positive: bool) -> Result<(), SignalError> {
    let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
    if ok {
        Ok(())
    } else {
        let want = if positive { "> 0" } else { ">= 0" };
        Err(invalid(field, format!("{v} is not finite and {want}")))
    }
}

/// Sampled position, velocity and acceleration at a uniform step (SI).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Trajectory {
    /// Sample step in s.
    pub dt: f64,
    /// Position.
    pub pos: Vec<f64>,
    /// Velocity.
    pub vel: Vec<f64>,
    /// Acceleration.
    pub acc: Vec<f64>,
}

impl Trajectory {
    /// Velocity and acceleration from position by central differences:
    /// `v_i = (p_{i+1} - p_{i-1}) / (2 dt)`, `a_i = (p_{i+1} - 2 p_i + p_{i-1}) / dt^2`; at the
    /// two ends one-sided differences (`v_0 = (p_1 - p_0)/dt`, `a_0 = a_1`).
    pub fn from_position(pos: Vec<f64>, dt: f64) -> Self {
        let n = pos.len();
        let mut vel = vec![0.0; n];
        let mut acc = vec![0.0; n];
        if n >= 3 {
            for i in 1..n - 1 {
                vel[i] = (pos[i + 1] - pos[i - 1]) / (2.0 * dt);
                acc[i] = (pos[i + 1] - 2.0 * pos[i] + pos[i - 1]) / (dt * dt);
            }
            vel[0] = (pos[1] - pos[0]) / dt;
            vel[n - 1] = (pos[n - 1] - pos[n - 2]) / dt;
            acc[0] = acc[1];
            acc[n - 1] = acc[n - 2];
        }
        Self { dt, pos, vel, acc }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Sample times `i dt`.
    pub fn times(&self) -> Vec<f64> {
        (0..self.len()).map(|i| i as f64 * self.dt).collect()
    }

    /// Multiply position, velocity and acceleration by `k`.
    pub fn scale(&mut self, k: f64) {
        for v in self.pos.iter_mut().chain(&mut self.vel).chain(&mut self.acc) {
            *v *= k;
        }
    }
}

/// Cosine fade envelope and its first two time derivatives at time `t` of a signal of length
/// `duration`: `w = (1 - cos(pi t / f)) / 2` over the first `fade_s`, 1 in the middle, and the
/// mirror image over the last `fade_s` (w, w' and w'' continuous at the joins except w'' at
/// the ends of the fade, so velocity never steps). `fade_s = 0` gives w = 1.
pub fn cosine_fade(t: f64, duration: f64, fade_s: f64) -> (f64, f64, f64) {
    if fade_s <= 0.0 {
        return (1.0, 0.0, 0.0);
    }
    let k = std::f64::consts::PI / fade_s;
    let rising = |tau: f64| {
        let (s, c) = (k * tau).sin_cos();
        (0.5 * (1.0 - c), 0.5 * k * s, 0.5 * k * k * c)
    };
    if t < 0.0 || t > duration {
        (0.0, 0.0, 0.0)
    } else if t < fade_s {
        rising(t)
    } else if t > duration - fade_s {
        let (w, dw, ddw) = rising(duration - t);
        (w, -dw, ddw)
    } else {
        (1.0, 0.0, 0.0)
    }
}

/// Multiply `x` (step `dt`) in place by the [`cosine_fade`] envelope with `fade_s` at both ends.
pub fn apply_cosine_taper(x: &mut [f64], dt: f64, fade_s: f64) {
    let duration = (x.len().saturating_sub(1)) as f64 * dt;
    for (i, v) in x.iter_mut().enumerate() {
        *v *= cosine_fade(i as f64 * dt, duration, fade_s).0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_differences_are_exact_on_a_parabola() {
        // Closed form: p = 3 t^2 -> v = 6 t, a = 6 (exact for central differences).
        let dt = 0.01;
        let p: Vec<f64> = (0..50).map(|i| 3.0 * (i as f64 * dt).powi(2)).collect();
        let tr = Trajectory::from_position(p, dt);
        for i in 1..49 {
            assert!((tr.vel[i] - 6.0 * i as f64 * dt).abs() < 1e-10);
            assert!((tr.acc[i] - 6.0).abs() < 1e-8);
        }
    }

    #[test]
    fn fade_derivatives_match_finite_differences() {
        // Independent check: central differences of w against the analytic w' and w''.
        let (d, f, h) = (2.0, 0.5, 1e-5);
        for &t in &[0.1, 0.3, 1.7, 1.9] {
            let (_, dw, ddw) = cosine_fade(t, d, f);
            let w = |t| cosine_fade(t, d, f).0;
            assert!((dw - (w(t + h) - w(t - h)) / (2.0 * h)).abs() < 1e-6);
            assert!((ddw - (w(t + h) - 2.0 * w(t) + w(t - h)) / (h * h)).abs() < 1e-3);
        }
        assert_eq!(cosine_fade(0.0, d, f).0, 0.0);
        assert_eq!(cosine_fade(1.0, d, f).0, 1.0);
    }
}
