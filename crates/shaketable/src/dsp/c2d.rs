//! Continuous-to-discrete conversion: Tustin (optional pre-warp) and zero-order hold.
//!
//! - Tustin: `s = c (z - 1)/(z + 1)` with `c = 2/T`, or `c = w_p / tan(w_p T / 2)` when
//!   pre-warped at `w_p` (the discrete response then equals the continuous one exactly at `w_p`).
//! - ZOH: controllable canonical state space `(A, B, C, D)`, then
//!   `exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]]`, and back to a transfer function with the
//!   matrix determinant lemma: `num(z) = det(zI - Ad + Bd C) - det(zI - Ad) + D det(zI - Ad)`.
//!   Characteristic polynomials by Faddeev-LeVerrier (exact recursion, fine for low orders).

use std::f64::consts::PI;

use nalgebra::DMatrix;

use super::poly::Poly;
use super::tf::{DiscreteTf, TfError};

/// A continuous transfer function `num(s)/den(s)`, descending powers of s, proper.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousTf {
    /// Numerator, descending powers of s.
    pub num: Poly,
    /// Denominator, descending powers of s.
    pub den: Poly,
}

impl ContinuousTf {
    /// Validated: finite coefficients, nonzero den, deg num <= deg den.
    pub fn try_new(num: Poly, den: Poly) -> Result<Self, TfError> {
        if !num.is_finite() {
            return Err(TfError::NonFinite("num"));
        }
        if !den.is_finite() {
            return Err(TfError::NonFinite("den"));
        }
        if den.is_zero() {
            return Err(TfError::ZeroDenominator);
        }
        if num.degree() > den.degree() {
            return Err(TfError::Improper {
                num: num.degree(),
                den: den.degree(),
            });
        }
        Ok(Self { num, den })
    }

    /// Convenience: from coefficient vectors (descending powers of s).
    pub fn from_coeffs(num: Vec<f64>, den: Vec<f64>) -> Result<Self, TfError> {
        Self::try_new(Poly::new(num), Poly::new(den))
    }

    /// Frequency response at `f_hz`.
    pub fn freq_response(&self, f_hz: f64) -> nalgebra::Complex<f64> {
        let s = nalgebra::Complex::new(0.0, 2.0 * PI * f_hz);
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// Tustin (bilinear) discretization at period `dt`, optionally pre-warped at `prewarp_hz`
    /// (which must lie below the Nyquist frequency).
    pub fn tustin(&self, dt: f64, prewarp_hz: Option<f64>) -> Result<DiscreteTf, TfError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(TfError::BadPeriod(dt));
        }
        let c = match prewarp_hz {
            None => 2.0 / dt,
            Some(f) => {
                let w = 2.0 * PI * f;
                if !(w > 0.0 && w * dt < PI) {
                    return Err(TfError::BadPeriod(dt));
                }
                w / (w * dt / 2.0).tan()
            }
        };
        let n = self.den.degree();
        let zm1 = Poly::new(vec![1.0, -1.0]);
        let zp1 = Poly::new(vec![1.0, 1.0]);
        // sum_i p_i s^i -> sum_i p_i c^i (z-1)^i (z+1)^(n-i), with i the power of s.
        let map = |p: &Poly| -> Poly {
            let deg = p.degree();
            let mut acc = Poly::constant(0.0);
            for (k, &coef) in p.coeffs().iter().enumerate() {
                let i = deg - k;
                let mut term = Poly::constant(coef * c.powi(i as i32));
                for _ in 0..i {
                    term = term.mul(&zm1);
                }
                for _ in 0..(n - i) {
                    term = term.mul(&zp1);
                }
                acc = acc.add(&term);
            }
            acc
        };
        let num = map(&self.num);
        let den = map(&self.den);
        let k = den.leading();
        DiscreteTf::try_new(num.scale(1.0 / k), den.scale(1.0 / k), dt)
    }

    /// Zero-order-hold discretization at period `dt`.
    pub fn zoh(&self, dt: f64) -> Result<DiscreteTf, TfError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(TfError::BadPeriod(dt));
        }
        let n = self.den.degree();
        let a0 = self.den.leading();
        let den: Vec<f64> = self.den.coeffs().iter().map(|c| c / a0).collect();
        let mut num = vec![0.0; n + 1];
        let m = self.num.degree();
        for (k, c) in self.num.coeffs().iter().enumerate() {
            num[n - m + k] = c / a0;
        }
        if n == 0 {
            return DiscreteTf::try_new(Poly::constant(num[0]), Poly::constant(1.0), dt);
        }
        // Controllable canonical form: x' = A x + B u, y = C x + D u,
        // A first row -den[1..], sub-diagonal ones, B = e1, C_j = num[j+1] - num[0] den[j+1].
        let d = num[0];
        let mut aug = DMatrix::<f64>::zeros(n + 1, n + 1);
        for j in 0..n {
            aug[(0, j)] = -den[j + 1];
        }
        for i in 1..n {
            aug[(i, i - 1)] = 1.0;
        }
        aug[(0, n)] = 1.0;
        let c_row: Vec<f64> = (0..n).map(|j| num[j + 1] - d * den[j + 1]).collect();
        let e = (aug * dt).exp();
        let ad = e.view((0, 0), (n, n)).into_owned();
        let bd = e.view((0, n), (n, 1)).into_owned();
        let mut bc = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                bc[(i, j)] = bd[(i, 0)] * c_row[j];
            }
        }
        let char_ad = char_poly(&ad);
        let char_cl = char_poly(&(&ad - &bc));
        let num_z = char_cl.sub(&char_ad).add(&char_ad.scale(d));
        DiscreteTf::try_new(num_z, char_ad, dt)
    }
}

/// Characteristic polynomial `det(zI - A)` (monic, descending powers) by Faddeev-LeVerrier.
fn char_poly(a: &DMatrix<f64>) -> Poly {
    let n = a.nrows();
    let mut c = vec![0.0; n + 1];
    c[0] = 1.0;
    let ident = DMatrix::<f64>::identity(n, n);
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + &ident * c[k - 1];
        c[k] = -(a * &m).trace() / k as f64;
    }
    Poly::new(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_coeffs(got: &Poly, want: &[f64], tol: f64) {
        assert_eq!(got.coeffs().len(), want.len(), "{got:?} vs {want:?}");
        for (g, w) in got.coeffs().iter().zip(want) {
            assert!((g - w).abs() <= tol * w.abs().max(1.0), "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn zoh_of_first_order_lag_is_the_closed_form() {
        // a/(s + a) ZOH = (1 - e^{-aT})/(z - e^{-aT}) (standard pair).
        let (a, t) = (50.0, 0.001);
        let d = ContinuousTf::from_coeffs(vec![a], vec![1.0, a])
            .unwrap()
            .zoh(t)
            .unwrap();
        let p = (-a * t).exp();
        let k = d.den.leading();
        assert_coeffs(&d.den.scale(1.0 / k), &[1.0, -p], 1e-12);
        assert_coeffs(&d.num.scale(1.0 / k), &[1.0 - p], 1e-12);
    }

    #[test]
    fn zoh_of_double_integrator_is_the_closed_form() {
        // 1/s^2 ZOH = T^2 (z + 1) / (2 (z - 1)^2) (standard pair).
        let t = 0.01;
        let d = ContinuousTf::from_coeffs(vec![1.0], vec![1.0, 0.0, 0.0])
            .unwrap()
            .zoh(t)
            .unwrap();
        assert_coeffs(&d.den, &[1.0, -2.0, 1.0], 1e-12);
        assert_coeffs(&d.num, &[t * t / 2.0, t * t / 2.0], 1e-12);
    }

    #[test]
    fn zoh_step_response_equals_continuous_at_samples() {
        // w^2/(s^2 + 2 z w s + w^2): ZOH is exact for a step input at the sampling instants;
        // continuous step response in closed form (underdamped).
        let (w, zeta, t) = (2.0 * PI * 10.0, 0.2, 0.002);
        let d = ContinuousTf::from_coeffs(vec![w * w], vec![1.0, 2.0 * zeta * w, w * w])
            .unwrap()
            .zoh(t)
            .unwrap();
        let mut f = crate::dsp::tf::TfFilter::new(&d).unwrap();
        let y = f.filter_slice(&[1.0; 200]);
        let wd = w * (1.0 - zeta * zeta).sqrt();
        for (k, yk) in y.iter().enumerate() {
            let tk = k as f64 * t;
            let want = 1.0
                - (-zeta * w * tk).exp()
                    * ((wd * tk).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * tk).sin());
            assert!((yk - want).abs() < 1e-10, "k={k}: {yk} vs {want}");
        }
    }

    #[test]
    fn tustin_of_first_order_lag_is_the_closed_form() {
        // a/(s+a), s = (2/T)(z-1)/(z+1): (aT (z+1)) / ((2 + aT) z + (aT - 2)), by hand.
        let (a, t) = (100.0, 0.001);
        let d = ContinuousTf::from_coeffs(vec![a], vec![1.0, a])
            .unwrap()
            .tustin(t, None)
            .unwrap();
        let k = 2.0 + a * t;
        assert_coeffs(&d.num, &[a * t / k, a * t / k], 1e-12);
        assert_coeffs(&d.den, &[1.0, (a * t - 2.0) / k], 1e-12);
    }

    #[test]
    fn tustin_of_second_order_matches_hand_substitution() {
        // w^2/(s^2 + 2 zeta w s + w^2) with c = 2/T:
        // num = w^2 (z+1)^2, den = c^2 (z-1)^2 + 2 zeta w c (z-1)(z+1) + w^2 (z+1)^2.
        let (w, zeta, t) = (2.0 * PI * 30.0, 0.5, 0.001);
        let c = 2.0 / t;
        let d0 = c * c + 2.0 * zeta * w * c + w * w;
        let d1 = -2.0 * c * c + 2.0 * w * w;
        let d2 = c * c - 2.0 * zeta * w * c + w * w;
        let d = ContinuousTf::from_coeffs(vec![w * w], vec![1.0, 2.0 * zeta * w, w * w])
            .unwrap()
            .tustin(t, None)
            .unwrap();
        assert_coeffs(&d.den, &[1.0, d1 / d0, d2 / d0], 1e-12);
        assert_coeffs(&d.num, &[w * w / d0, 2.0 * w * w / d0, w * w / d0], 1e-12);
    }

    #[test]
    fn prewarped_tustin_matches_continuous_at_the_warp_frequency() {
        let g = ContinuousTf::from_coeffs(vec![1.0], vec![1.0 / (2.0 * PI * 50.0), 1.0]).unwrap();
        let (t, fw) = (0.001, 200.0);
        let d = g.tustin(t, Some(fw)).unwrap();
        let err = (d.freq_response(fw) - g.freq_response(fw)).norm();
        assert!(err < 1e-12, "{err}");
        // without pre-warp there is a visible difference at 200 Hz
        let d0 = g.tustin(t, None).unwrap();
        assert!((d0.freq_response(fw) - g.freq_response(fw)).norm() > 1e-3);
    }

    #[test]
    fn improper_continuous_model_is_rejected() {
        assert!(matches!(
            ContinuousTf::from_coeffs(vec![1.0, 0.0], vec![1.0]),
            Err(TfError::Improper { .. })
        ));
    }
}
