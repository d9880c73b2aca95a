//! Discrete first-order sections (Tustin / bilinear transform), vectorised over fixed-size
//! vectors so one section filters all DOFs or all actuators without allocation.
//!
//! With `c = 2/T` and corner `w = 2 pi f_c`, the bilinear transform `s -> c (1 - z^-1)/(1 + z^-1)`
//! turns
//!
//! ```text
//!   low pass      w / (s + w)   ->  y_k = b (x_k + x_{k-1}) - a1 y_{k-1},   b  = w/(c + w)
//!   high pass     s / (s + w)   ->  y_k = h (x_k - x_{k-1}) - a1 y_{k-1},   h  = c/(c + w)
//!   derivative  w s / (s + w)   ->  y_k = w h (x_k - x_{k-1}) - a1 y_{k-1}
//!                                   with a1 = (w - c)/(c + w) for all three.
//! ```
//!
//! No pre-warping: the corners used here are far below Nyquist, where the warp is small.

use nalgebra::SVector;

/// One first-order section `y_k = b0 x_k + b1 x_{k-1} - a1 y_{k-1}` applied element-wise.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstOrderSection<const N: usize> {
    b0: f64,
    b1: f64,
    a1: f64,
    x_prev: SVector<f64, N>,
    y_prev: SVector<f64, N>,
    primed: bool,
}

impl<const N: usize> FirstOrderSection<N> {
    fn new(b0: f64, b1: f64, a1: f64) -> Self {
        Self {
            b0,
            b1,
            a1,
            x_prev: SVector::zeros(),
            y_prev: SVector::zeros(),
            primed: false,
        }
    }

    /// Low pass `w/(s + w)`, corner `corner_hz`, sample period `ts` (s).
    pub fn low_pass(corner_hz: f64, ts: f64) -> Self {
        let (c, w) = (2.0 / ts, std::f64::consts::TAU * corner_hz);
        let b = w / (c + w);
        Self::new(b, b, (w - c) / (c + w))
    }

    /// High pass `s/(s + w)`.
    pub fn high_pass(corner_hz: f64, ts: f64) -> Self {
        let (c, w) = (2.0 / ts, std::f64::consts::TAU * corner_hz);
        let h = c / (c + w);
        Self::new(h, -h, (w - c) / (c + w))
    }

    /// Band-limited derivative `w s/(s + w)` (unity-slope derivative below the corner).
    pub fn filtered_derivative(corner_hz: f64, ts: f64) -> Self {
        let (c, w) = (2.0 / ts, std::f64::consts::TAU * corner_hz);
        let h = w * c / (c + w);
        Self::new(h, -h, (w - c) / (c + w))
    }

    /// Advance one sample. On the first call after construction or `reset` the section starts
    /// from its steady state for the current input (no start-up transient from a non-zero
    /// initial value, e.g. a static pressure into a high pass).
    pub fn step(&mut self, x: &SVector<f64, N>) -> SVector<f64, N> {
        if !self.primed {
            self.x_prev = *x;
            // Steady state for constant x: y = (b0 + b1)/(1 + a1) x.
            self.y_prev = x * ((self.b0 + self.b1) / (1.0 + self.a1));
            self.primed = true;
        }
        let y = x * self.b0 + self.x_prev * self.b1 - self.y_prev * self.a1;
        self.x_prev = *x;
        self.y_prev = y;
        y
    }

    /// State back to initial (next `step` re-primes), coefficients kept.
    pub fn reset(&mut self) {
        self.x_prev = SVector::zeros();
        self.y_prev = SVector::zeros();
        self.primed = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    const TS: f64 = 1e-3;

    /// Closed-form gain of the continuous prototype evaluated at the *warped* frequency that the
    /// bilinear transform maps `f` to: `w_a = (2/T) tan(w T / 2)`.
    fn steady_amplitude(section: &mut FirstOrderSection<1>, f: f64) -> f64 {
        let n = 4000;
        let mut peak: f64 = 0.0;
        for k in 0..n {
            let x = (std::f64::consts::TAU * f * k as f64 * TS).sin();
            let y = section.step(&Vector1::new(x))[0];
            if k > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn low_and_high_pass_have_the_prototype_gain_at_the_warped_frequency() {
        let (fc, f) = (10.0, 20.0);
        let wc = std::f64::consts::TAU * fc;
        let wa = 2.0 / TS * (std::f64::consts::PI * f * TS).tan();
        // Closed forms |w/(jw_a + w)| and |jw_a/(jw_a + w)|.
        let lp_expected = wc / (wa * wa + wc * wc).sqrt();
        let hp_expected = wa / (wa * wa + wc * wc).sqrt();
        let lp = steady_amplitude(&mut FirstOrderSection::low_pass(fc, TS), f);
        let hp = steady_amplitude(&mut FirstOrderSection::high_pass(fc, TS), f);
        assert!((lp - lp_expected).abs() < 2e-3, "{lp} vs {lp_expected}");
        assert!((hp - hp_expected).abs() < 2e-3, "{hp} vs {hp_expected}");
    }

    #[test]
    fn filtered_derivative_of_a_ramp_is_its_slope() {
        // Closed form: w s/(s + w) applied to 3 t settles at 3.
        let mut d = FirstOrderSection::<1>::filtered_derivative(50.0, TS);
        let mut y = 0.0;
        for k in 0..1000 {
            y = d.step(&Vector1::new(3.0 * k as f64 * TS))[0];
        }
        assert!((y - 3.0).abs() < 1e-9);
    }

    #[test]
    fn high_pass_of_a_constant_is_zero_from_the_first_sample() {
        let mut hp = FirstOrderSection::<1>::high_pass(2.0, TS);
        for _ in 0..10 {
            assert_eq!(hp.step(&Vector1::new(4.2e6))[0], 0.0);
        }
    }
}
