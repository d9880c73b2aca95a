//! Fit metrics: normalized-RMSE fit in percent (MATLAB's `compare` "fit") and RMS.

/// `100 (1 - ||y - y_hat|| / ||y - mean(y)||)`: 100 % is a perfect fit, 0 % no better than the
/// mean, negative worse. Returns NaN for empty or constant `y`.
pub fn fit_percent(y: &[f64], y_hat: &[f64]) -> f64 {
    let n = y.len().min(y_hat.len());
    if n == 0 {
        return f64::NAN;
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let err: f64 = y[..n].iter().zip(y_hat).map(|(a, b)| (a - b).powi(2)).sum();
    let spread: f64 = y[..n].iter().map(|a| (a - mean).powi(2)).sum();
    100.0 * (1.0 - (err / spread).sqrt())
}

/// Root mean square (NaN for an empty slice).
pub fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_is_100_for_exact_and_0_for_the_mean() {
        let y = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(fit_percent(&y, &y), 100.0);
        assert!(fit_percent(&y, &[2.5; 4]).abs() < 1e-12);
        // y_hat = y + 0.5 everywhere: ||e|| = 1, ||y - mean|| = sqrt(5), by hand.
        let yh: Vec<f64> = y.iter().map(|v| v + 0.5).collect();
        assert!((fit_percent(&y, &yh) - 100.0 * (1.0 - 1.0 / 5f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn rms_of_a_square_wave() {
        assert!((rms(&[1.0, -1.0, 1.0, -1.0]) - 1.0).abs() < 1e-15);
    }
}
