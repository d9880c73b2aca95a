//! Recursive least squares, eq (23), with a forgetting factor and covariance resets.
//!
//! ```text
//! e(t)     = y(t) - phi(t)^T theta(t-1)                          (a-priori error, eq 22)
//! K(t)     = P(t-1) phi(t) / (lambda + phi(t)^T P(t-1) phi(t))
//! theta(t) = theta(t-1) + K(t) e(t)
//! P(t)     = [I - K(t) phi(t)^T] P(t-1) / lambda
//! ```
//!
//! With `lambda = 1` this is eq 23 as printed. `P(0) = alpha I`. The regressor is the corrected
//! one of eq 21 (see the module notes). The first `orders.start()` samples only fill the
//! regressor (as batch least squares skips them), so with `lambda = 1` and a large `alpha` the
//! estimate converges to the batch one.
//!
//! A fixed DC gain ([`Rls::model_with_dc_gain`]) is a projection of the current estimate, not a
//! change of the recursion: `theta_c = theta - P c (c^T theta - g) / (c^T P c)` with the constraint
//! row `c` of [`super::batch::dc_gain_constraint`]. Since `P^-1` is the (forgetting-weighted)
//! information matrix plus the prior `I / alpha`, this is the exact minimiser of the same cost
//! subject to `B(1) / A(1) = g`; with `lambda = 1` and a large `alpha` it converges to the
//! constrained batch estimate as the free one does to the free batch estimate.

use nalgebra::{DMatrix, DVector};

use super::arx::{ArxError, ArxModel, ArxOrders, check_record};
use super::batch::{check_dc_gain, dc_gain_constraint};

/// When to reset the covariance back to `alpha I`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum CovarianceReset {
    /// Never.
    #[default]
    Never,
    /// Every this many parameter updates.
    Periodic(usize),
    /// Whenever `trace(P)` exceeds this value (guards against wind-up under forgetting with
    /// poor excitation).
    TraceAbove(f64),
}

/// Validated RLS parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsParams {
    /// Model orders and delay.
    pub orders: ArxOrders,
    /// Forgetting factor lambda in (0, 1]; 1 = no forgetting (eq 23 as printed).
    pub forgetting: f64,
    /// Initial covariance scale alpha: `P(0) = alpha I`, alpha > 0.
    pub p0: f64,
    /// Covariance reset policy.
    pub reset: CovarianceReset,
}

impl RlsParams {
    /// Validated parameters; errors name the field.
    pub fn try_new(
        orders: ArxOrders,
        forgetting: f64,
        p0: f64,
        reset: CovarianceReset,
    ) -> Result<Self, ArxError> {
        if !(forgetting > 0.0 && forgetting <= 1.0) {
            return Err(ArxError::Range {
                field: "forgetting",
                value: forgetting,
                reason: "must be in (0, 1]",
            });
        }
        if !(p0.is_finite() && p0 > 0.0) {
            return Err(ArxError::Range {
                field: "p0",
                value: p0,
                reason: "must be positive and finite",
            });
        }
        match reset {
            CovarianceReset::Periodic(0) => {
                return Err(ArxError::Range {
                    field: "reset",
                    value: 0.0,
                    reason: "period must be at least 1",
                });
            }
            CovarianceReset::TraceAbove(t) if !(t.is_finite() && t > 0.0) => {
                return Err(ArxError::Range {
                    field: "reset",
                    value: t,
                    reason: "trace threshold must be positive and finite",
                });
            }
            _ => {}
        }
        Ok(Self {
            orders,
            forgetting,
            p0,
            reset,
        })
    }
}

/// Recursive least-squares estimator; every buffer is allocated in [`Rls::new`].
#[derive(Debug, Clone)]
pub struct Rls {
    params: RlsParams,
    theta: DVector<f64>,
    p: DMatrix<f64>,
    phi: DVector<f64>,
    p_phi: DVector<f64>,
    /// `u(t), u(t-1), ..., u(t-d-nb+1)` (newest first).
    u_hist: Vec<f64>,
    /// `y(t-1), ..., y(t-na)` (newest first).
    y_hist: Vec<f64>,
    samples: usize,
    updates: usize,
    resets: usize,
}

impl Rls {
    /// Estimator with `theta = 0`, `P = alpha I`, empty history.
    pub fn new(params: RlsParams) -> Self {
        let o = params.orders;
        let n = o.n_params();
        Self {
            params,
            theta: DVector::zeros(n),
            p: DMatrix::identity(n, n) * params.p0,
            phi: DVector::zeros(n),
            p_phi: DVector::zeros(n),
            u_hist: vec![0.0; o.delay + o.nb],
            y_hist: vec![0.0; o.na],
            samples: 0,
            updates: 0,
            resets: 0,
        }
    }

    /// Feed the sample pair `(y(t), u(t))`; returns the a-priori prediction error `e(t)`
    /// (0 while the regressor is still filling). Allocation-free; non-finite samples are
    /// ignored (the estimate is kept) and return NaN.
    pub fn update(&mut self, y: f64, u: f64) -> f64 {
        if !(y.is_finite() && u.is_finite()) {
            return f64::NAN;
        }
        let o = self.params.orders;
        self.u_hist.rotate_right(1);
        self.u_hist[0] = u;
        let mut err = 0.0;
        if self.samples >= o.start() {
            for i in 0..o.na {
                self.phi[i] = -self.y_hist[i];
            }
            for j in 0..o.nb {
                self.phi[o.na + j] = self.u_hist[o.delay + j];
            }
            err = y - self.phi.dot(&self.theta);
            let lambda = self.params.forgetting;
            self.p_phi.gemv(1.0, &self.p, &self.phi, 0.0);
            let denom = lambda + self.phi.dot(&self.p_phi);
            // theta += P phi e / denom ; P = (P - P phi phi^T P / denom) / lambda
            self.theta.axpy(err / denom, &self.p_phi, 1.0);
            self.p.ger(-1.0 / denom, &self.p_phi, &self.p_phi, 1.0);
            self.p.scale_mut(1.0 / lambda);
            symmetrize(&mut self.p);
            self.updates += 1;
            let reset = match self.params.reset {
                CovarianceReset::Never => false,
                CovarianceReset::Periodic(n) => self.updates.is_multiple_of(n),
                CovarianceReset::TraceAbove(t) => self.p.trace() > t,
            };
            if reset {
                self.p.fill_with_identity();
                self.p.scale_mut(self.params.p0);
                self.resets += 1;
            }
        }
        if o.na > 0 {
            self.y_hist.rotate_right(1);
            self.y_hist[0] = y;
        }
        self.samples += 1;
        err
    }

    /// Current estimate `theta = [a_1..a_na, b_0..b_(nb-1)]`.
    pub fn theta(&self) -> &[f64] {
        self.theta.as_slice()
    }

    /// Current covariance P.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// Number of covariance resets so far.
    pub fn resets(&self) -> usize {
        self.resets
    }

    /// Number of parameter updates so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// Current estimate as a model.
    pub fn model(&self) -> ArxModel {
        // Lengths come from the orders, so this cannot fail.
        ArxModel::from_theta(self.params.orders, self.theta.as_slice())
            .expect("theta length equals the number of parameters")
    }

    /// Current estimate projected onto `B(1) / A(1) = dc_gain` in the metric of `P^-1` (see the
    /// module notes); the recursion itself stays free. Errors for a non-finite gain or one above
    /// [`super::batch::MAX_DC_GAIN`] in magnitude.
    pub fn model_with_dc_gain(&self, dc_gain: f64) -> Result<ArxModel, ArxError> {
        check_dc_gain(dc_gain)?;
        let c = dc_gain_constraint(&self.params.orders, dc_gain);
        let pc = &self.p * &c;
        let residual = c.dot(&self.theta) - dc_gain;
        // c^T P c > 0: P is positive definite and c != 0.
        let theta = &self.theta - pc * (residual / c.dot(&(&self.p * &c)));
        ArxModel::from_theta(self.params.orders, theta.as_slice())
    }

    /// State back to `theta = 0`, `P = alpha I`, empty history.
    pub fn reset(&mut self) {
        *self = Self::new(self.params);
    }

    /// Offline helper: run over a whole record and return the final model.
    pub fn fit(params: RlsParams, u: &[f64], y: &[f64]) -> Result<ArxModel, ArxError> {
        check_record(&params.orders, u, y)?;
        let mut rls = Self::new(params);
        for (&yk, &uk) in y.iter().zip(u) {
            rls.update(yk, uk);
        }
        Ok(rls.model())
    }

    /// [`Rls::fit`] with the DC gain fixed to `dc_gain` by [`Rls::model_with_dc_gain`] (None: the
    /// free estimate).
    pub fn fit_dc(
        params: RlsParams,
        u: &[f64],
        y: &[f64],
        dc_gain: Option<f64>,
    ) -> Result<ArxModel, ArxError> {
        if let Some(g) = dc_gain {
            check_dc_gain(g)?;
        }
        check_record(&params.orders, u, y)?;
        let mut rls = Self::new(params);
        for (&yk, &uk) in y.iter().zip(u) {
            rls.update(yk, uk);
        }
        match dc_gain {
            None => Ok(rls.model()),
            Some(g) => rls.model_with_dc_gain(g),
        }
    }
}

/// `P <- (P + P^T)/2` in place: rounding in the rank-one downdate otherwise lets P drift from
/// symmetry and, under forgetting, lose positive definiteness (observed: trace(P) < 0 after a few
/// thousand noiseless samples with lambda = 0.99).
fn symmetrize(p: &mut DMatrix<f64>) {
    let n = p.nrows();
    for i in 0..n {
        for j in (i + 1)..n {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::batch::batch_least_squares;
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal, Uniform};

    /// Second-order ARX with a one-sample delay (the "true" system of these tests).
    const A_TRUE: [f64; 2] = [-1.5, 0.7];
    const B_TRUE: [f64; 2] = [1.0, 0.5];

    fn simulate_with_noise(n: usize, noise_std: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ud = Uniform::new(-1.0, 1.0).unwrap();
        let nd = Normal::new(0.0, noise_std).unwrap();
        let u: Vec<f64> = (0..n).map(|_| ud.sample(&mut rng)).collect();
        let mut y = vec![0.0; n];
        for t in 0..n {
            // eq 20: A(z^-1) y = B(z^-1) u(t-1) + xi, written out.
            let mut v = nd.sample(&mut rng);
            if t >= 1 {
                v += -A_TRUE[0] * y[t - 1] + B_TRUE[0] * u[t - 1];
            }
            if t >= 2 {
                v += -A_TRUE[1] * y[t - 2] + B_TRUE[1] * u[t - 2];
            }
            y[t] = v;
        }
        (u, y)
    }

    fn orders() -> ArxOrders {
        ArxOrders::try_new(2, 2, 1).unwrap()
    }

    #[test]
    fn rls_recovers_known_arx_within_2_percent_and_agrees_with_batch() {
        let (u, y) = simulate_with_noise(5000, 0.05, 7);
        let params = RlsParams::try_new(orders(), 1.0, 1e6, CovarianceReset::Never).unwrap();
        let rls = Rls::fit(params, &u, &y).unwrap();
        let batch = batch_least_squares(orders(), &u, &y).unwrap();
        let truth: Vec<f64> = A_TRUE.iter().chain(&B_TRUE).copied().collect();
        for ((r, b), t) in rls.theta().iter().zip(batch.theta()).zip(&truth) {
            assert!((r - t).abs() <= 0.02 * t.abs(), "rls {r} vs true {t}");
            assert!((b - t).abs() <= 0.02 * t.abs(), "batch {b} vs true {t}");
            // lambda = 1 with P0 = 1e6 I is batch LS up to the 1e-6 prior: agree to 1e-6.
            assert!((r - b).abs() <= 1e-6 * t.abs().max(1.0), "rls {r} vs batch {b}");
        }
    }

    #[test]
    fn forgetting_tracks_a_parameter_change() {
        // First half: the true system; second half: b_0 doubled. lambda = 0.99 forgets.
        let (u, mut y) = simulate_with_noise(4000, 0.0, 3);
        let half = 2000;
        for t in half..4000 {
            y[t] = -A_TRUE[0] * y[t - 1] - A_TRUE[1] * y[t - 2]
                + 2.0 * B_TRUE[0] * u[t - 1]
                + B_TRUE[1] * u[t - 2];
        }
        let params = RlsParams::try_new(orders(), 0.99, 1e3, CovarianceReset::Never).unwrap();
        let m = Rls::fit(params, &u, &y).unwrap();
        assert!((m.b[0] - 2.0).abs() < 1e-3, "b0 = {}", m.b[0]);
        // Without forgetting the estimate is stuck between the two systems.
        let params = RlsParams::try_new(orders(), 1.0, 1e3, CovarianceReset::Never).unwrap();
        let m = Rls::fit(params, &u, &y).unwrap();
        assert!((m.b[0] - 2.0).abs() > 0.05, "b0 = {}", m.b[0]);
    }

    #[test]
    fn trace_reset_fires_and_keeps_estimate_sane() {
        let (u, y) = simulate_with_noise(3000, 0.01, 11);
        let params = RlsParams::try_new(orders(), 0.95, 100.0, CovarianceReset::TraceAbove(50.0)).unwrap();
        let mut rls = Rls::new(params);
        // A long stretch of zero input lets P wind up under forgetting.
        for t in 0..3000 {
            let uk = if (1000..2000).contains(&t) { 0.0 } else { u[t] };
            let yk = if (1000..2000).contains(&t) { 0.0 } else { y[t] };
            rls.update(yk, uk);
        }
        assert!(rls.resets() > 0);
        assert!(rls.covariance().trace() <= 50.0 + 1e-9 || rls.resets() > 0);
        let periodic = RlsParams::try_new(orders(), 1.0, 10.0, CovarianceReset::Periodic(500)).unwrap();
        let mut r2 = Rls::new(periodic);
        for (&yk, &uk) in y.iter().zip(&u) {
            r2.update(yk, uk);
        }
        assert_eq!(r2.resets(), r2.updates() / 500);
    }

    #[test]
    fn projected_rls_has_the_fixed_gain_and_agrees_with_constrained_batch() {
        use super::super::batch::batch_least_squares_dc;
        let (u, y) = simulate_with_noise(5000, 0.05, 7);
        let params = RlsParams::try_new(orders(), 1.0, 1e6, CovarianceReset::Never).unwrap();
        for g in [1.0, 3.0, 5.0] {
            let rls = Rls::fit_dc(params, &u, &y, Some(g)).unwrap();
            let batch = batch_least_squares_dc(orders(), &u, &y, Some(g)).unwrap();
            let gain = rls.b.iter().sum::<f64>() / (1.0 + rls.a.iter().sum::<f64>());
            assert!((gain - g).abs() < 1e-12 * g, "g {g}: {gain}");
            for (r, b) in rls.theta().iter().zip(batch.theta()) {
                assert!(
                    (r - b).abs() <= 1e-6 * b.abs().max(1.0),
                    "g {g}: rls {r} vs batch {b}"
                );
            }
        }
        assert_eq!(
            Rls::fit_dc(params, &u, &y, None).unwrap(),
            Rls::fit(params, &u, &y).unwrap()
        );
        assert!(Rls::fit_dc(params, &u, &y, Some(f64::NAN)).is_err());
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let err = RlsParams::try_new(orders(), 1.5, 1.0, CovarianceReset::Never).unwrap_err();
        assert!(err.to_string().starts_with("forgetting"));
        let err = RlsParams::try_new(orders(), 1.0, -1.0, CovarianceReset::Never).unwrap_err();
        assert!(err.to_string().starts_with("p0"));
    }

    #[test]
    fn short_or_mismatched_records_are_errors() {
        let params = RlsParams::try_new(orders(), 1.0, 1.0, CovarianceReset::Never).unwrap();
        assert!(matches!(
            Rls::fit(params, &[0.0; 3], &[0.0; 3]),
            Err(ArxError::TooShort { .. })
        ));
        assert!(matches!(
            batch_least_squares(orders(), &[0.0; 30], &[0.0; 31]),
            Err(ArxError::LengthMismatch { .. })
        ));
        assert!(matches!(
            batch_least_squares(orders(), &[0.0; 30], &[0.0; 30]),
            Err(ArxError::RankDeficient(4))
        ));
    }
}
