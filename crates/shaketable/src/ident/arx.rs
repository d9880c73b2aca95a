//! ARX model of eq (20): `A(z^-1) y(t) = B(z^-1) u(t-d) + xi(t)`.
//!
//! `A = 1 + a_1 z^-1 + ... + a_na z^-na`, `B = b_0 + b_1 z^-1 + ... + b_(nb-1) z^-(nb-1)`.

use crate::dsp::poly::Poly;
use crate::dsp::tf::{DiscreteTf, TfError};

/// Errors of the identification module; each names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArxError {
    /// `nb` must be at least 1.
    #[error("nb must be at least 1 (number of b coefficients)")]
    NoInput,
    /// A coefficient vector has the wrong length.
    #[error("{field} has {got} coefficients, expected {want}")]
    Length {
        /// Field name.
        field: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        want: usize,
    },
    /// A parameter is out of range.
    #[error("{field} = {value}: {reason}")]
    Range {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// An order or delay above its bound.
    #[error("{field} = {value} is above {max}")]
    TooLarge {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: usize,
        /// Largest accepted.
        max: usize,
    },
    /// Not enough samples for the requested orders.
    #[error("need more than {need} samples for these orders, got {got}")]
    TooShort {
        /// Samples needed.
        need: usize,
        /// Samples given.
        got: usize,
    },
    /// The input and output records differ in length.
    #[error("u has {u} samples but y has {y}")]
    LengthMismatch {
        /// Input length.
        u: usize,
        /// Output length.
        y: usize,
    },
    /// A sample is NaN or infinite.
    #[error("{field}[{index}] is not finite")]
    NonFinite {
        /// `u` or `y`.
        field: &'static str,
        /// Sample index.
        index: usize,
    },
    /// The least-squares problem is rank deficient (input not exciting enough).
    #[error("the regression is rank deficient: the input does not excite all {0} parameters")]
    RankDeficient(usize),
    /// Conversion to a transfer function failed.
    #[error(transparent)]
    Tf(#[from] TfError),
}

/// Orders and delay of an ARX model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArxOrders {
    /// Number of a coefficients (poles), n in eq 20.
    pub na: usize,
    /// Number of b coefficients, m + 1 in eq 20.
    pub nb: usize,
    /// Input delay d in samples (0 allows direct feed-through).
    pub delay: usize,
}

/// Most a or b coefficients of a model (`na`, `nb`).
pub const MAX_ORDER: usize = 100;
/// Longest input delay, samples.
pub const MAX_DELAY: usize = 10_000;

impl ArxOrders {
    /// Validated orders: `na` in 0..=[`MAX_ORDER`], `nb` in 1..=[`MAX_ORDER`], `delay` in
    /// 0..=[`MAX_DELAY`].
    pub fn try_new(na: usize, nb: usize, delay: usize) -> Result<Self, ArxError> {
        if nb == 0 {
            return Err(ArxError::NoInput);
        }
        for (field, value, max) in [
            ("na", na, MAX_ORDER),
            ("nb", nb, MAX_ORDER),
            ("delay", delay, MAX_DELAY),
        ] {
            if value > max {
                return Err(ArxError::TooLarge { field, value, max });
            }
        }
        Ok(Self { na, nb, delay })
    }

    /// Number of parameters `na + nb`.
    pub fn n_params(&self) -> usize {
        self.na + self.nb
    }

    /// First sample index whose regressor uses no sample before the record:
    /// `max(na, delay + nb - 1)`.
    pub fn start(&self) -> usize {
        self.na.max(self.delay + self.nb - 1)
    }

    /// Regressor of eq 21 at sample `t >= start()`:
    /// `[-y(t-1), ..., -y(t-na), u(t-d), ..., u(t-d-nb+1)]`, written into `out`.
    pub fn regressor(&self, y: &[f64], u: &[f64], t: usize, out: &mut [f64]) {
        for i in 0..self.na {
            out[i] = -y[t - 1 - i];
        }
        for j in 0..self.nb {
            out[self.na + j] = u[t - self.delay - j];
        }
    }
}

/// Check a record pair: equal lengths, finite, long enough.
pub(crate) fn check_record(orders: &ArxOrders, u: &[f64], y: &[f64]) -> Result<(), ArxError> {
    if u.len() != y.len() {
        return Err(ArxError::LengthMismatch {
            u: u.len(),
            y: y.len(),
        });
    }
    for (field, data) in [("u", u), ("y", y)] {
        if let Some(index) = data.iter().position(|v| !v.is_finite()) {
            return Err(ArxError::NonFinite { field, index });
        }
    }
    let need = orders.start() + orders.n_params();
    if u.len() <= need {
        return Err(ArxError::TooShort { need, got: u.len() });
    }
    Ok(())
}

/// An ARX model (eq 20) with its coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxModel {
    /// Number of a coefficients.
    pub na: usize,
    /// Number of b coefficients.
    pub nb: usize,
    /// Input delay in samples.
    pub delay: usize,
    /// `[a_1, ..., a_na]`.
    pub a: Vec<f64>,
    /// `[b_0, ..., b_(nb-1)]`.
    pub b: Vec<f64>,
}

impl ArxModel {
    /// Model from its coefficients; lengths must match the orders.
    pub fn try_new(orders: ArxOrders, a: Vec<f64>, b: Vec<f64>) -> Result<Self, ArxError> {
        if a.len() != orders.na {
            return Err(ArxError::Length {
                field: "a",
                got: a.len(),
                want: orders.na,
            });
        }
        if b.len() != orders.nb {
            return Err(ArxError::Length {
                field: "b",
                got: b.len(),
                want: orders.nb,
            });
        }
        Ok(Self {
            na: orders.na,
            nb: orders.nb,
            delay: orders.delay,
            a,
            b,
        })
    }

    /// Model from a parameter vector `theta = [a_1..a_na, b_0..b_(nb-1)]` (eq 21).
    pub fn from_theta(orders: ArxOrders, theta: &[f64]) -> Result<Self, ArxError> {
        if theta.len() != orders.n_params() {
            return Err(ArxError::Length {
                field: "theta",
                got: theta.len(),
                want: orders.n_params(),
            });
        }
        Self::try_new(orders, theta[..orders.na].to_vec(), theta[orders.na..].to_vec())
    }

    /// Orders of this model.
    pub fn orders(&self) -> ArxOrders {
        ArxOrders {
            na: self.na,
            nb: self.nb,
            delay: self.delay,
        }
    }

    /// Parameter vector `[a..., b...]`.
    pub fn theta(&self) -> Vec<f64> {
        self.a.iter().chain(&self.b).copied().collect()
    }

    /// `G(z) = z^-d B(z^-1) / A(z^-1)` as a transfer function in descending powers of z
    /// (both sides multiplied by `z^N`, `N = max(na, d + nb - 1)`).
    pub fn to_tf(&self, dt: f64) -> Result<DiscreteTf, ArxError> {
        let n = self.na.max(self.delay + self.nb - 1);
        let mut num = vec![0.0; n + 1];
        num[self.delay..self.delay + self.nb].copy_from_slice(&self.b);
        let mut den = vec![0.0; n + 1];
        den[0] = 1.0;
        den[1..=self.na].copy_from_slice(&self.a);
        Ok(DiscreteTf::try_new(Poly::new(num), Poly::new(den), dt)?)
    }

    /// Simulated output from zero initial conditions:
    /// `y(t) = -sum a_i y(t-i) + sum b_j u(t-d-j)`.
    pub fn simulate(&self, u: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; u.len()];
        for t in 0..u.len() {
            let mut acc = 0.0;
            for (i, a) in self.a.iter().enumerate() {
                if t > i {
                    acc -= a * y[t - 1 - i];
                }
            }
            for (j, b) in self.b.iter().enumerate() {
                if t >= self.delay + j {
                    acc += b * u[t - self.delay - j];
                }
            }
            y[t] = acc;
        }
        y
    }

    /// One-step-ahead prediction `phi(t)^T theta` from measured data, for `t >= start()`
    /// (earlier samples are copied from `y`, so their residual is zero).
    pub fn predict(&self, u: &[f64], y: &[f64]) -> Vec<f64> {
        let orders = self.orders();
        let theta = self.theta();
        let mut phi = vec![0.0; orders.n_params()];
        let mut out = y.to_vec();
        for (t, o) in out.iter_mut().enumerate().skip(orders.start()) {
            orders.regressor(y, u, t, &mut phi);
            *o = phi.iter().zip(&theta).map(|(p, th)| p * th).sum();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_and_delay_are_bounded() {
        assert!(ArxOrders::try_new(6, 7, 0).is_ok());
        assert!(matches!(
            ArxOrders::try_new(usize::MAX, 2, 0),
            Err(ArxError::TooLarge { field: "na", .. })
        ));
        assert!(matches!(
            ArxOrders::try_new(2, 2, usize::MAX),
            Err(ArxError::TooLarge { field: "delay", .. })
        ));
    }

    #[test]
    fn transfer_function_of_delayed_first_order() {
        // y(t) = 0.9 y(t-1) + 0.5 u(t-2)  ->  G = 0.5 z^-2/(1 - 0.9 z^-1) = 0.5/(z^2 - 0.9 z).
        let m = ArxModel::try_new(ArxOrders::try_new(1, 1, 2).unwrap(), vec![-0.9], vec![0.5]).unwrap();
        let tf = m.to_tf(0.001).unwrap();
        assert_eq!(tf.num.coeffs(), &[0.5]);
        assert_eq!(tf.den.coeffs(), &[1.0, -0.9, 0.0]);
        assert!((tf.dc_gain() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn simulation_equals_transfer_function_filtering() {
        use crate::Block;
        let m = ArxModel::try_new(
            ArxOrders::try_new(2, 2, 1).unwrap(),
            vec![-1.5, 0.7],
            vec![1.0, 0.5],
        )
        .unwrap();
        let u: Vec<f64> = (0..100).map(|k| ((k * 13) % 7) as f64 - 3.0).collect();
        let y = m.simulate(&u);
        let mut f = crate::dsp::tf::TfFilter::new(&m.to_tf(0.001).unwrap()).unwrap();
        for (k, &uk) in u.iter().enumerate() {
            assert!((f.step(uk) - y[k]).abs() < 1e-9 * y[k].abs().max(1.0));
        }
    }

    #[test]
    fn wrong_lengths_are_named() {
        let o = ArxOrders::try_new(2, 1, 0).unwrap();
        let err = ArxModel::try_new(o, vec![1.0], vec![1.0]).unwrap_err();
        assert_eq!(err.to_string(), "a has 1 coefficients, expected 2");
        assert_eq!(ArxOrders::try_new(1, 0, 0), Err(ArxError::NoInput));
    }
}
