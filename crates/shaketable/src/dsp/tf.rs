//! Discrete transfer functions in z: expanded and factored forms, frequency response, filtering.
//!
//! `G(z) = num(z) / den(z)`, both polynomials in descending powers of z, sample period `dt`.

use nalgebra::Complex;

use super::poly::Poly;
use crate::Block;

/// Errors building a transfer function or a filter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// The sample period is not positive and finite.
    #[error("dt must be positive and finite, got {0}")]
    BadPeriod(f64),
    /// The denominator is identically zero.
    #[error("den is zero")]
    ZeroDenominator,
    /// A coefficient is NaN or infinite.
    #[error("{0} has a coefficient that is not finite")]
    NonFinite(&'static str),
    /// The numerator has a higher degree than the denominator (needs future input).
    #[error("not causal: num has degree {num}, den has degree {den}")]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// Two transfer functions with different sample periods were combined.
    #[error("sample periods differ: {0} s vs {1} s")]
    PeriodMismatch(f64, f64),
    /// The eigenvalue iteration for the roots did not converge.
    #[error("the roots of {0} could not be computed")]
    Roots(&'static str),
}

/// A discrete-time transfer function `num(z)/den(z)` at sample period `dt` (s).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteTf {
    /// Numerator, descending powers of z.
    pub num: Poly,
    /// Denominator, descending powers of z.
    pub den: Poly,
    /// Sample period in seconds.
    pub dt: f64,
}

/// Factored (zero-pole-gain) form `gain * prod(z - zeros) / prod(z - poles)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Zpk {
    /// Ratio of the leading coefficients num/den.
    pub gain: f64,
    /// Zeros (complex ones in conjugate pairs).
    pub zeros: Vec<Complex<f64>>,
    /// Poles (complex ones in conjugate pairs).
    pub poles: Vec<Complex<f64>>,
    /// Sample period in seconds.
    pub dt: f64,
}

impl DiscreteTf {
    /// Validated transfer function: finite coefficients, nonzero den, positive finite dt.
    pub fn try_new(num: Poly, den: Poly, dt: f64) -> Result<Self, TfError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(TfError::BadPeriod(dt));
        }
        if !num.is_finite() {
            return Err(TfError::NonFinite("num"));
        }
        if !den.is_finite() {
            return Err(TfError::NonFinite("den"));
        }
        if den.is_zero() {
            return Err(TfError::ZeroDenominator);
        }
        Ok(Self { num, den, dt })
    }

    /// Convenience: from coefficient vectors (descending powers of z).
    pub fn from_coeffs(num: Vec<f64>, den: Vec<f64>, dt: f64) -> Result<Self, TfError> {
        Self::try_new(Poly::new(num), Poly::new(den), dt)
    }

    /// Value at a complex `z`.
    pub fn eval(&self, z: Complex<f64>) -> Complex<f64> {
        self.num.eval_complex(z) / self.den.eval_complex(z)
    }

    /// Frequency response `G(e^{j 2 pi f dt})` at `f_hz`.
    pub fn freq_response(&self, f_hz: f64) -> Complex<f64> {
        let w = 2.0 * std::f64::consts::PI * f_hz * self.dt;
        self.eval(Complex::from_polar(1.0, w))
    }

    /// DC gain `G(1)` (infinite if there is a pole at z = 1).
    pub fn dc_gain(&self) -> f64 {
        self.num.eval(1.0) / self.den.eval(1.0)
    }

    /// Zeros (roots of num).
    pub fn zeros(&self) -> Vec<Complex<f64>> {
        self.num.roots()
    }

    /// Poles (roots of den).
    pub fn poles(&self) -> Vec<Complex<f64>> {
        self.den.roots()
    }

    /// Relative degree `deg den - deg num` (negative when not causal).
    pub fn relative_degree(&self) -> isize {
        self.den.degree() as isize - self.num.degree() as isize
    }

    /// True when every pole is strictly inside the unit circle.
    pub fn is_stable(&self) -> bool {
        self.poles().iter().all(|p| p.norm() < 1.0)
    }

    /// The pure delay `z^-n` of `n` samples.
    pub fn delay(n: usize, dt: f64) -> Result<Self, TfError> {
        Self::try_new(Poly::constant(1.0), Poly::monomial(n), dt)
    }

    /// Series connection `self * other` (same dt).
    pub fn series(&self, other: &DiscreteTf) -> Result<DiscreteTf, TfError> {
        if (self.dt - other.dt).abs() > 1e-12 * self.dt {
            return Err(TfError::PeriodMismatch(self.dt, other.dt));
        }
        Ok(DiscreteTf {
            num: self.num.mul(&other.num),
            den: self.den.mul(&other.den),
            dt: self.dt,
        })
    }

    /// Factored form. Fails only if the root iteration does not converge.
    pub fn to_zpk(&self) -> Result<Zpk, TfError> {
        let zeros = self.zeros();
        if zeros.len() != self.num.degree() {
            return Err(TfError::Roots("num"));
        }
        let poles = self.poles();
        if poles.len() != self.den.degree() {
            return Err(TfError::Roots("den"));
        }
        Ok(Zpk {
            gain: self.num.leading() / self.den.leading(),
            zeros,
            poles,
            dt: self.dt,
        })
    }
}

impl Zpk {
    /// Expanded form `gain * prod(z - zeros) / prod(z - poles)` with a monic denominator.
    pub fn to_tf(&self) -> Result<DiscreteTf, TfError> {
        DiscreteTf::try_new(
            Poly::from_roots(&self.zeros).scale(self.gain),
            Poly::from_roots(&self.poles),
            self.dt,
        )
    }
}

/// Runtime filter for a causal [`DiscreteTf`], transposed direct form II.
///
/// With `a = den / den[0]` and `b = num / den[0]` padded to the order n of den:
///
/// ```text
/// y_k     = b_0 x_k + s_0
/// s_i    <- b_{i+1} x_k - a_{i+1} y_k + s_{i+1}     (i = 0 .. n-2)
/// s_{n-1} <- b_n x_k - a_n y_k
/// ```
///
/// Coefficients and state are allocated in [`TfFilter::new`]; `step` does not allocate.
#[derive(Debug, Clone)]
pub struct TfFilter {
    b: Vec<f64>,
    a: Vec<f64>,
    state: Vec<f64>,
}

impl TfFilter {
    /// Filter for `tf`; errors if `num` has a higher degree than `den`.
    pub fn new(tf: &DiscreteTf) -> Result<Self, TfError> {
        let n = tf.den.degree();
        let m = tf.num.degree();
        if m > n {
            return Err(TfError::Improper { num: m, den: n });
        }
        let a0 = tf.den.leading();
        let a: Vec<f64> = tf.den.coeffs().iter().map(|c| c / a0).collect();
        let mut b = vec![0.0; n + 1];
        for (k, c) in tf.num.coeffs().iter().enumerate() {
            b[n - m + k] = c / a0;
        }
        Ok(Self {
            b,
            a,
            state: vec![0.0; n],
        })
    }

    /// Order (degree of the denominator).
    pub fn order(&self) -> usize {
        self.state.len()
    }

    /// Direct feed-through `b_0`: the part of this sample's output proportional to this input.
    pub fn feedthrough(&self) -> f64 {
        self.b[0]
    }

    /// The output the next `step` would give for a zero input (`s_0`): with
    /// [`TfFilter::feedthrough`] it lets a caller solve an algebraic loop through this filter
    /// exactly (`y = b_0 x + s_0`).
    pub fn pending_output(&self) -> f64 {
        self.state.first().copied().unwrap_or(0.0)
    }

    /// Offline helper: filter a whole signal from zero state (allocates the output).
    pub fn filter_slice(&mut self, x: &[f64]) -> Vec<f64> {
        x.iter().map(|&v| self.step(v)).collect()
    }
}

impl Block for TfFilter {
    type Input = f64;
    type Output = f64;

    fn step(&mut self, x: f64) -> f64 {
        let n = self.state.len();
        let y = self.b[0] * x + self.pending_output();
        for i in 0..n {
            let next = if i + 1 < n { self.state[i + 1] } else { 0.0 };
            self.state[i] = self.b[i + 1] * x - self.a[i + 1] * y + next;
        }
        y
    }

    fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_delay_of_n_samples_passes_an_impulse_n_samples_later() {
        for n in [0usize, 1, 4] {
            let mut f = TfFilter::new(&DiscreteTf::delay(n, 1e-3).unwrap()).unwrap();
            let out: Vec<f64> = (0..8).map(|k| f.step(if k == 0 { 1.0 } else { 0.0 })).collect();
            let expected: Vec<f64> = (0..8).map(|k| if k == n { 1.0 } else { 0.0 }).collect();
            assert_eq!(out, expected, "n = {n}");
        }
    }

    #[test]
    fn first_order_frequency_response_matches_closed_form() {
        // G = (1 - a)/(z - a); |G(e^jw)| = (1-a)/sqrt(1 - 2a cos w + a^2), closed form.
        let a = 0.9;
        let tf = DiscreteTf::from_coeffs(vec![1.0 - a], vec![1.0, -a], 0.001).unwrap();
        for f in [0.1, 10.0, 100.0, 400.0] {
            let w = 2.0 * PI * f * 0.001;
            let want = (1.0 - a) / (1.0 - 2.0 * a * w.cos() + a * a).sqrt();
            let got = tf.freq_response(f).norm();
            assert!((got - want).abs() < 1e-14, "{f} Hz: {got} vs {want}");
        }
        assert!((tf.dc_gain() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn filter_impulse_response_is_the_geometric_series() {
        // (1-a)/(z-a): h_0 = 0, h_k = (1-a) a^(k-1), closed form.
        let a = 0.8;
        let tf = DiscreteTf::from_coeffs(vec![1.0 - a], vec![1.0, -a], 0.01).unwrap();
        let mut f = TfFilter::new(&tf).unwrap();
        let mut x = vec![0.0; 20];
        x[0] = 1.0;
        let h = f.filter_slice(&x);
        assert_eq!(h[0], 0.0);
        for (k, hk) in h.iter().enumerate().skip(1) {
            assert!((hk - (1.0 - a) * a.powi(k as i32 - 1)).abs() < 1e-15);
        }
    }

    #[test]
    fn filter_matches_naive_difference_equation_for_second_order() {
        // y_k = (b0 x_k + b1 x_{k-1} + b2 x_{k-2} - a1 y_{k-1} - a2 y_{k-2}) / a0, written out.
        let (b, a) = ([0.2, 0.3, -0.1], [2.0, -1.0, 0.4]);
        let tf = DiscreteTf::from_coeffs(b.to_vec(), a.to_vec(), 0.001).unwrap();
        let mut f = TfFilter::new(&tf).unwrap();
        let x: Vec<f64> = (0..50).map(|k| ((k * 7) % 11) as f64 - 5.0).collect();
        let y = f.filter_slice(&x);
        let mut yn = vec![0.0; x.len()];
        for k in 0..x.len() {
            let xm = |j: usize| if k >= j { x[k - j] } else { 0.0 };
            let ym = |j: usize, yn: &[f64]| if k >= j { yn[k - j] } else { 0.0 };
            yn[k] =
                (b[0] * xm(0) + b[1] * xm(1) + b[2] * xm(2) - a[1] * ym(1, &yn) - a[2] * ym(2, &yn)) / a[0];
        }
        for k in 0..x.len() {
            assert!((y[k] - yn[k]).abs() < 1e-12);
        }
        f.reset();
        assert_eq!(f.pending_output(), 0.0);
    }

    #[test]
    fn zpk_round_trip() {
        let tf = DiscreteTf::from_coeffs(vec![2.0, -1.0, 0.5], vec![1.0, -1.2, 0.52], 0.001).unwrap();
        let back = tf.to_zpk().unwrap().to_tf().unwrap();
        for (g, w) in back.num.coeffs().iter().zip(tf.num.coeffs()) {
            assert!((g - w).abs() < 1e-12);
        }
        for (g, w) in back.den.coeffs().iter().zip(tf.den.coeffs()) {
            assert!((g - w).abs() < 1e-12);
        }
    }

    #[test]
    fn series_multiplies_responses() {
        let g1 = DiscreteTf::from_coeffs(vec![1.0], vec![1.0, -0.5], 0.001).unwrap();
        let g2 = DiscreteTf::from_coeffs(vec![1.0, 0.3], vec![1.0, 0.2], 0.001).unwrap();
        let g = g1.series(&g2).unwrap();
        let f = 37.0;
        let want = g1.freq_response(f) * g2.freq_response(f);
        assert!((g.freq_response(f) - want).norm() < 1e-14);
        let g3 = DiscreteTf::from_coeffs(vec![1.0], vec![1.0], 0.002).unwrap();
        assert!(matches!(g1.series(&g3), Err(TfError::PeriodMismatch(..))));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert_eq!(
            DiscreteTf::from_coeffs(vec![1.0], vec![0.0], 0.001),
            Err(TfError::ZeroDenominator)
        );
        assert_eq!(
            DiscreteTf::from_coeffs(vec![1.0], vec![1.0], -1.0),
            Err(TfError::BadPeriod(-1.0))
        );
        assert!(matches!(
            DiscreteTf::from_coeffs(vec![f64::NAN], vec![1.0], 0.001),
            Err(TfError::NonFinite("num"))
        ));
        let improper = DiscreteTf::from_coeffs(vec![1.0, 0.0], vec![1.0], 0.001).unwrap();
        assert!(matches!(
            TfFilter::new(&improper),
            Err(TfError::Improper { num: 1, den: 0 })
        ));
    }
}
