//! Batch least squares for the ARX model of eq (20): minimise `sum (y(t) - phi(t)^T theta)^2`
//! over `t = start .. N-1`, solved by SVD (no normal equations, so no squared condition number).
//!
//! [`batch_least_squares_dc`] can fix the DC gain of the model: with `A(1) = 1 + sum a_i` and
//! `B(1) = sum b_j` (the delay is 1 at z = 1), `B(1) / A(1) = g` is the linear constraint
//! `c^T theta = g`, `c = [-g, ..., -g (na times), 1, ..., 1 (nb times)]`, i.e.
//! `sum b_j - g sum a_i = g`. It is solved exactly by eliminating the constraint direction:
//! `theta = theta_p + N zeta` with `theta_p = g c / |c|^2` (on the constraint) and the columns of
//! `N` an orthonormal basis of the plane `c^T theta = 0` (the last `n - 1` columns of the
//! Householder reflection that maps `c` to the first axis); the reduced problem
//! `min |y - Phi theta_p - Phi N zeta|` is solved by SVD as the free one.

use nalgebra::{DMatrix, DVector};

use super::arx::{ArxError, ArxModel, ArxOrders, check_record};

/// Largest |g| accepted as a fixed DC gain.
pub const MAX_DC_GAIN: f64 = 1e6;

/// Least-squares ARX estimate from input `u` and output `y`.
///
/// Rows use only samples inside the record (`t >= orders.start()`). Errors if the records differ in
/// length, contain non-finite values, are too short, or do not excite every parameter (smallest
/// singular value below 1e-12 of the largest).
pub fn batch_least_squares(orders: ArxOrders, u: &[f64], y: &[f64]) -> Result<ArxModel, ArxError> {
    batch_least_squares_dc(orders, u, y, None)
}

/// Least-squares ARX estimate with the DC gain `B(1) / A(1)` fixed to `dc_gain` (None: the free
/// fit of [`batch_least_squares`]). The constraint holds to rounding; the rank check applies to
/// the reduced problem (the `n - 1` free directions). Errors as [`batch_least_squares`], and for a
/// `dc_gain` that is not finite or above [`MAX_DC_GAIN`] in magnitude.
pub fn batch_least_squares_dc(
    orders: ArxOrders,
    u: &[f64],
    y: &[f64],
    dc_gain: Option<f64>,
) -> Result<ArxModel, ArxError> {
    check_record(&orders, u, y)?;
    if let Some(g) = dc_gain {
        check_dc_gain(g)?;
    }
    let start = orders.start();
    let rows = y.len() - start;
    let n = orders.n_params();
    let mut phi_mat = DMatrix::<f64>::zeros(rows, n);
    let mut phi = vec![0.0; n];
    for t in start..y.len() {
        orders.regressor(y, u, t, &mut phi);
        for (j, p) in phi.iter().enumerate() {
            phi_mat[(t - start, j)] = *p;
        }
    }
    let rhs = DVector::from_column_slice(&y[start..]);
    let theta = match dc_gain {
        None => svd_solve(phi_mat, &rhs, n)?,
        Some(g) => {
            let (theta_p, null) = constraint_split(&orders, g);
            if null.ncols() == 0 {
                // na = 0, nb = 1: b_0 = g is the whole model.
                theta_p
            } else {
                let reduced_rhs = &rhs - &phi_mat * &theta_p;
                let reduced = &phi_mat * &null;
                let zeta = svd_solve(reduced, &reduced_rhs, n)?;
                theta_p + null * zeta
            }
        }
    };
    ArxModel::from_theta(orders, theta.as_slice())
}

/// A fixed DC gain must be finite and at most [`MAX_DC_GAIN`] in magnitude.
pub(crate) fn check_dc_gain(g: f64) -> Result<(), ArxError> {
    if !(g.is_finite() && g.abs() <= MAX_DC_GAIN) {
        return Err(ArxError::Range {
            field: "dc_gain",
            value: g,
            reason: "a fixed DC gain must be finite, at most 1e6 in magnitude",
        });
    }
    Ok(())
}

/// The row `c` of the DC-gain constraint `c^T theta = g`: `-g` for each a, 1 for each b.
pub fn dc_gain_constraint(orders: &ArxOrders, g: f64) -> DVector<f64> {
    DVector::from_iterator(
        orders.n_params(),
        (0..orders.n_params()).map(|i| if i < orders.na { -g } else { 1.0 }),
    )
}

/// `(theta_p, N)`: the point of the constraint plane nearest the origin and an orthonormal basis
/// of the plane's directions (n x (n - 1)), from the Householder reflection of `c`.
fn constraint_split(orders: &ArxOrders, g: f64) -> (DVector<f64>, DMatrix<f64>) {
    let n = orders.n_params();
    let c = dc_gain_constraint(orders, g);
    let norm = c.norm(); // >= 1: every b entry is 1
    let v = &c / norm;
    // H = I - 2 w w^T / (w^T w), w = v + s e_0: H v = -s e_0, so H's first column is along v and
    // the others span v's orthogonal complement.
    let s = if v[0] >= 0.0 { 1.0 } else { -1.0 };
    let mut w = v.clone();
    w[0] += s;
    let ww = w.dot(&w);
    let mut h = DMatrix::<f64>::identity(n, n);
    h.ger(-2.0 / ww, &w, &w, 1.0);
    let null = h.columns(1, n - 1).into_owned();
    (c * (g / (norm * norm)), null)
}

/// SVD solve with the rank test of [`batch_least_squares`] (`n` names the full parameter count).
fn svd_solve(m: DMatrix<f64>, rhs: &DVector<f64>, n: usize) -> Result<DVector<f64>, ArxError> {
    let svd = m.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin.is_nan() || smin <= 1e-12 * smax {
        return Err(ArxError::RankDeficient(n));
    }
    svd.solve(rhs, 0.0).map_err(|_| ArxError::RankDeficient(n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal, Uniform};

    /// A second-order ARX with a one-sample delay and DC gain exactly 1:
    /// A(1) = 1 - 1.5 + 0.7 = 0.2, B(1) = 0.12 + 0.08 = 0.2.
    const A_TRUE: [f64; 2] = [-1.5, 0.7];
    const B_TRUE: [f64; 2] = [0.12, 0.08];

    fn orders() -> ArxOrders {
        ArxOrders::try_new(2, 2, 1).unwrap()
    }

    fn record(n: usize, noise_std: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let ud = Uniform::new(-1.0, 1.0).unwrap();
        let nd = Normal::new(0.0, noise_std).unwrap();
        let u: Vec<f64> = (0..n).map(|_| ud.sample(&mut rng)).collect();
        let mut y = vec![0.0; n];
        for t in 0..n {
            let mut v = nd.sample(&mut rng);
            for i in 0..2 {
                if t > i {
                    v += -A_TRUE[i] * y[t - 1 - i] + B_TRUE[i] * u[t - 1 - i];
                }
            }
            y[t] = v;
        }
        (u, y)
    }

    fn dc(m: &ArxModel) -> f64 {
        m.b.iter().sum::<f64>() / (1.0 + m.a.iter().sum::<f64>())
    }

    /// Brute-force reference, independent of the elimination: the KKT system of
    /// `min |y - Phi theta|^2` subject to `c^T theta = g`,
    /// `[Phi^T Phi, c; c^T, 0] [theta; lambda] = [Phi^T y; g]`, by full-pivot LU.
    fn kkt_reference(orders: ArxOrders, u: &[f64], y: &[f64], g: f64) -> Vec<f64> {
        let n = orders.na + orders.nb;
        let start = orders.na.max(orders.delay + orders.nb - 1);
        let mut ata = DMatrix::<f64>::zeros(n + 1, n + 1);
        let mut rhs = DVector::<f64>::zeros(n + 1);
        for t in start..y.len() {
            let row: Vec<f64> = (0..orders.na)
                .map(|i| -y[t - 1 - i])
                .chain((0..orders.nb).map(|j| u[t - orders.delay - j]))
                .collect();
            for i in 0..n {
                rhs[i] += row[i] * y[t];
                for j in 0..n {
                    ata[(i, j)] += row[i] * row[j];
                }
            }
        }
        for i in 0..n {
            let ci = if i < orders.na { -g } else { 1.0 };
            ata[(i, n)] = ci;
            ata[(n, i)] = ci;
        }
        rhs[n] = g;
        let sol = ata.full_piv_lu().solve(&rhs).expect("KKT matrix is regular");
        sol.as_slice()[..n].to_vec()
    }

    #[test]
    fn fixed_dc_gain_is_exact_and_as_accurate_as_the_free_fit() {
        let (u, y) = record(5000, 0.02, 5);
        let free = batch_least_squares(orders(), &u, &y).unwrap();
        let fixed = batch_least_squares_dc(orders(), &u, &y, Some(1.0)).unwrap();
        assert!((dc(&fixed) - 1.0).abs() < 1e-12, "DC gain {}", dc(&fixed));
        assert!((fixed.to_tf(1e-3).unwrap().dc_gain() - 1.0).abs() < 1e-12);
        let truth: Vec<f64> = A_TRUE.iter().chain(&B_TRUE).copied().collect();
        let err = |m: &ArxModel| -> Vec<f64> { m.theta().iter().zip(&truth).map(|(a, b)| a - b).collect() };
        let (ef, ec) = (err(&free), err(&fixed));
        let worst_free = ef.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
        for (e, t) in ec.iter().zip(&truth) {
            assert!(e.abs() <= 0.02 * t.abs(), "error {e} of {t}");
            assert!(e.abs() <= 2.0 * worst_free, "error {e} vs free {worst_free}");
        }
        // The truth satisfies the constraint, and the constrained estimate is the projection of
        // the free one onto the constraint in the Phi^T Phi metric: never farther from the truth
        // in that metric (Pythagoras).
        let o = orders();
        let mut m = DMatrix::<f64>::zeros(4, 4);
        let mut phi = vec![0.0; 4];
        for t in o.start()..y.len() {
            o.regressor(&y, &u, t, &mut phi);
            let p = DVector::from_column_slice(&phi);
            m += &p * p.transpose();
        }
        let norm_m = |e: &[f64]| {
            let v = DVector::from_column_slice(e);
            (v.transpose() * &m * &v)[(0, 0)].sqrt()
        };
        assert!(
            norm_m(&ec) <= norm_m(&ef) * (1.0 + 1e-9),
            "{} vs {}",
            norm_m(&ec),
            norm_m(&ef)
        );
    }

    #[test]
    fn constrained_solution_equals_the_kkt_reference() {
        // An active constraint (g away from the data's gain) and a model with direct feed-through.
        let (u, y) = record(3000, 0.05, 9);
        for (orders, g) in [
            (orders(), 1.0),
            (orders(), 0.7),
            (orders(), -2.5),
            (ArxOrders::try_new(3, 4, 0).unwrap(), 1.0),
            (ArxOrders::try_new(0, 3, 1).unwrap(), 1.3),
        ] {
            let fixed = batch_least_squares_dc(orders, &u, &y, Some(g)).unwrap();
            let reference = kkt_reference(orders, &u, &y, g);
            for (a, b) in fixed.theta().iter().zip(&reference) {
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    "{orders:?} g {g}: {a} vs {b}"
                );
            }
            assert!((dc(&fixed) - g).abs() <= 1e-12 * g.abs().max(1.0));
        }
    }

    #[test]
    fn free_gain_is_the_ordinary_least_squares() {
        let (u, y) = record(3000, 0.05, 13);
        let free = batch_least_squares(orders(), &u, &y).unwrap();
        assert_eq!(batch_least_squares_dc(orders(), &u, &y, None).unwrap(), free);
        // Fixing the gain at the free fit's own gain leaves the free fit.
        let same = batch_least_squares_dc(orders(), &u, &y, Some(dc(&free))).unwrap();
        for (a, b) in same.theta().iter().zip(free.theta()) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn single_b_coefficient_is_the_gain_and_bad_gains_are_refused() {
        let (u, y) = record(200, 0.05, 1);
        let o = ArxOrders::try_new(0, 1, 1).unwrap();
        assert_eq!(batch_least_squares_dc(o, &u, &y, Some(0.4)).unwrap().b, vec![0.4]);
        for g in [f64::NAN, f64::INFINITY, 2e6] {
            let err = batch_least_squares_dc(orders(), &u, &y, Some(g)).unwrap_err();
            assert!(err.to_string().starts_with("dc_gain"), "{err}");
        }
        // An unexciting record stays rank deficient under the constraint.
        assert!(matches!(
            batch_least_squares_dc(orders(), &[0.0; 30], &[0.0; 30], Some(1.0)),
            Err(ArxError::RankDeficient(4))
        ));
    }
}
