//! Batch least squares for the ARX model of eq (20): minimise `sum (y(t) - phi(t)^T theta)^2`
//! over `t = start .. N-1`, solved by SVD (no normal equations, so no squared condition number).

use nalgebra::{DMatrix, DVector};

use super::arx::{ArxError, ArxModel, ArxOrders, check_record};

/// Least-squares ARX estimate from input `u` and output `y`.
///
/// Rows use only samples inside the record (`t >= orders.start()`). Errors if the records differ in
/// length, contain non-finite values, are too short, or do not excite every parameter (smallest
/// singular value below 1e-12 of the largest).
pub fn batch_least_squares(orders: ArxOrders, u: &[f64], y: &[f64]) -> Result<ArxModel, ArxError> {
    check_record(&orders, u, y)?;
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
    let svd = phi_mat.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin.is_nan() || smin <= 1e-12 * smax {
        return Err(ArxError::RankDeficient(n));
    }
    let theta = svd.solve(&rhs, 0.0).map_err(|_| ArxError::RankDeficient(n))?;
    ArxModel::from_theta(orders, theta.as_slice())
}
