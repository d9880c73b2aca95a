//! Real polynomials in descending powers: multiply, evaluate, roots (companion matrix).
//!
//! A polynomial `c[0] x^n + c[1] x^(n-1) + ... + c[n]` is stored as `[c0, c1, ..., cn]`, the
//! order the paper (and MATLAB/numpy) print. Leading zeros are stripped, so `c[0] != 0` unless
//! the polynomial is identically zero, which is stored as `[0.0]`.

use nalgebra::{Complex, DMatrix};

/// A real polynomial, coefficients in descending powers.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    coeffs: Vec<f64>,
}

impl Poly {
    /// A polynomial from coefficients in descending powers; leading zeros are stripped and an
    /// empty vector gives the zero polynomial.
    pub fn new(mut coeffs: Vec<f64>) -> Self {
        let first = coeffs.iter().position(|&c| c != 0.0).unwrap_or(coeffs.len());
        coeffs.drain(..first);
        if coeffs.is_empty() {
            coeffs.push(0.0);
        }
        Self { coeffs }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Self::new(vec![c])
    }

    /// The monomial `x^n`.
    pub fn monomial(n: usize) -> Self {
        let mut c = vec![0.0; n + 1];
        c[0] = 1.0;
        Self { coeffs: c }
    }

    /// The monic polynomial with these roots, `prod (x - r_i)`.
    ///
    /// Roots that are not real should come in conjugate pairs; the product is then real and the
    /// (rounding-level) imaginary parts of the expansion are dropped.
    pub fn from_roots(roots: &[Complex<f64>]) -> Self {
        let mut c = vec![Complex::new(1.0, 0.0)];
        for &r in roots {
            c.push(Complex::new(0.0, 0.0));
            for k in (1..c.len()).rev() {
                let prev = c[k - 1];
                c[k] -= r * prev;
            }
        }
        Self::new(c.into_iter().map(|z| z.re).collect())
    }

    /// Coefficients in descending powers (`coeffs()[0]` is the leading one).
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Degree (0 for constants, including the zero polynomial).
    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }

    /// Leading coefficient.
    pub fn leading(&self) -> f64 {
        self.coeffs[0]
    }

    /// True for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.len() == 1 && self.coeffs[0] == 0.0
    }

    /// True when every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.coeffs.iter().all(|c| c.is_finite())
    }

    /// Product `self * other` (convolution of the coefficients).
    pub fn mul(&self, other: &Poly) -> Poly {
        let mut c = vec![0.0; self.coeffs.len() + other.coeffs.len() - 1];
        for (i, &a) in self.coeffs.iter().enumerate() {
            for (j, &b) in other.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(c)
    }

    /// Sum `self + other` (aligned at the constant term).
    pub fn add(&self, other: &Poly) -> Poly {
        let n = self.coeffs.len().max(other.coeffs.len());
        let mut c = vec![0.0; n];
        for (k, &a) in self.coeffs.iter().rev().enumerate() {
            c[n - 1 - k] += a;
        }
        for (k, &b) in other.coeffs.iter().rev().enumerate() {
            c[n - 1 - k] += b;
        }
        Poly::new(c)
    }

    /// Difference `self - other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.scale(-1.0))
    }

    /// Every coefficient multiplied by `k`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly::new(self.coeffs.iter().map(|c| c * k).collect())
    }

    /// Value at a real `x` (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.coeffs.iter().fold(0.0, |acc, &c| acc * x + c)
    }

    /// Value at a complex `z` (Horner).
    pub fn eval_complex(&self, z: Complex<f64>) -> Complex<f64> {
        self.coeffs
            .iter()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
    }

    /// The derivative.
    pub fn derivative(&self) -> Poly {
        let n = self.degree();
        if n == 0 {
            return Poly::constant(0.0);
        }
        Poly::new(
            self.coeffs[..n]
                .iter()
                .enumerate()
                .map(|(i, &c)| c * (n - i) as f64)
                .collect(),
        )
    }

    /// The reflection `x^n P(1/x)` (coefficients reversed), n = degree.
    ///
    /// Its roots are the reciprocals of the nonzero roots of `P`. In ZPETC (eq 25),
    /// `N-(z^-1) z^p` is `N-.reversed()` when `N-` has degree p.
    pub fn reversed(&self) -> Poly {
        Poly::new(self.coeffs.iter().rev().copied().collect())
    }

    /// All complex roots, via the eigenvalues of the companion matrix, each polished by Newton
    /// steps on the polynomial (kept only when they reduce the residual).
    ///
    /// Exact zero roots (trailing zero coefficients) are returned exactly. Roots whose imaginary
    /// part is below 1e-12 of their modulus are returned as real. A constant has no roots.
    /// Returns an empty vector also if the eigenvalue iteration fails to converge (never seen on
    /// finite input; the caller checks the count against [`Poly::degree`]).
    pub fn roots(&self) -> Vec<Complex<f64>> {
        let n = self.degree();
        let mut out = Vec::with_capacity(n);
        if n == 0 || !self.is_finite() {
            return out;
        }
        let trailing = self.coeffs.iter().rev().take_while(|&&c| c == 0.0).count();
        out.extend(std::iter::repeat_n(Complex::new(0.0, 0.0), trailing));
        let core = &self.coeffs[..self.coeffs.len() - trailing];
        let m = core.len() - 1;
        if m == 0 {
            return out;
        }
        // Companion matrix: first row -c[1..]/c[0], ones on the sub-diagonal.
        let mut comp = DMatrix::<f64>::zeros(m, m);
        for j in 0..m {
            comp[(0, j)] = -core[j + 1] / core[0];
        }
        for i in 1..m {
            comp[(i, i - 1)] = 1.0;
        }
        let Some(schur) = comp.try_schur(f64::EPSILON, 10_000) else {
            return Vec::new();
        };
        let core_poly = Poly::new(core.to_vec());
        let deriv = core_poly.derivative();
        for z0 in schur.complex_eigenvalues().iter() {
            let mut z = *z0;
            let mut res = core_poly.eval_complex(z).norm();
            for _ in 0..3 {
                let d = deriv.eval_complex(z);
                if d.norm() == 0.0 {
                    break;
                }
                let cand = z - core_poly.eval_complex(z) / d;
                let cand_res = core_poly.eval_complex(cand).norm();
                if cand_res < res {
                    z = cand;
                    res = cand_res;
                } else {
                    break;
                }
            }
            if z.im.abs() <= 1e-12 * z.norm() {
                z.im = 0.0;
            }
            out.push(z);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(re: f64, im: f64) -> Complex<f64> {
        Complex::new(re, im)
    }

    /// Sort roots by (re, im) so two root sets can be compared.
    fn sorted(mut r: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
        r.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        r
    }

    #[test]
    fn leading_zeros_are_stripped_and_degree_follows() {
        let p = Poly::new(vec![0.0, 0.0, 2.0, 3.0]);
        assert_eq!(p.coeffs(), &[2.0, 3.0]);
        assert_eq!(p.degree(), 1);
        assert!(Poly::new(vec![]).is_zero());
    }

    #[test]
    fn multiplication_matches_hand_expansion() {
        // (x + 1)(x^2 - 2x + 3) = x^3 - x^2 + x + 3, by hand.
        let p = Poly::new(vec![1.0, 1.0]).mul(&Poly::new(vec![1.0, -2.0, 3.0]));
        assert_eq!(p.coeffs(), &[1.0, -1.0, 1.0, 3.0]);
    }

    #[test]
    fn addition_aligns_constant_terms_and_cancels_leading() {
        let p = Poly::new(vec![1.0, 2.0, 3.0]).add(&Poly::new(vec![-1.0, 0.0, 1.0]));
        assert_eq!(p.coeffs(), &[2.0, 4.0]);
        let q = Poly::new(vec![1.0, 2.0]).add(&Poly::new(vec![5.0]));
        assert_eq!(q.coeffs(), &[1.0, 7.0]);
    }

    #[test]
    fn evaluation_real_and_complex() {
        let p = Poly::new(vec![1.0, 0.0, 1.0]); // x^2 + 1
        assert_eq!(p.eval(2.0), 5.0);
        let v = p.eval_complex(c(0.0, 1.0)); // i^2 + 1 = 0
        assert!(v.norm() < 1e-15);
    }

    #[test]
    fn roots_of_known_polynomial_to_1e9_relative() {
        // Roots chosen first (closed form), polynomial expanded from them.
        let want = vec![c(-3.0, 0.0), c(0.5, 0.0), c(2.0, 1.5), c(2.0, -1.5), c(1e-3, 0.0)];
        let p = Poly::from_roots(&want);
        let got = sorted(p.roots());
        let want = sorted(want);
        assert_eq!(got.len(), 5);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() <= 1e-9 * w.norm(), "{g} vs {w}");
        }
    }

    #[test]
    fn roots_of_paper_numerator_factors() {
        // z^2 - 3.972 z + 7.417 (eq 43): roots 1.986 +- j sqrt(7.417 - 1.986^2), quadratic formula.
        let p = Poly::new(vec![1.0, -3.972, 7.417]);
        let im = (7.417f64 - 1.986 * 1.986).sqrt();
        for r in p.roots() {
            assert!(
                (r.re - 1.986).abs() < 1e-12 && (r.im.abs() - im).abs() < 1e-12,
                "{r}"
            );
        }
    }

    #[test]
    fn zero_roots_are_exact() {
        let p = Poly::new(vec![1.0, -1.0, 0.0, 0.0]); // x^2 (x - 1)
        let r = sorted(p.roots());
        assert_eq!(r[0], c(0.0, 0.0));
        assert_eq!(r[1], c(0.0, 0.0));
        assert!((r[2].re - 1.0).abs() < 1e-15);
    }

    #[test]
    fn constant_has_no_roots() {
        assert!(Poly::constant(3.0).roots().is_empty());
    }

    #[test]
    fn reversed_has_reciprocal_roots() {
        // (x - 2)(x - 4) reversed = 8x^2 - 6x + 1 = 8 (x - 1/2)(x - 1/4).
        let p = Poly::from_roots(&[c(2.0, 0.0), c(4.0, 0.0)]);
        assert_eq!(p.reversed().coeffs(), &[8.0, -6.0, 1.0]);
    }

    #[test]
    fn derivative_by_power_rule() {
        let p = Poly::new(vec![3.0, 2.0, 1.0, 5.0]);
        assert_eq!(p.derivative().coeffs(), &[9.0, 4.0, 1.0]);
    }
}
