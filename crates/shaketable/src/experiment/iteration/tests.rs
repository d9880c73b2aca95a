//! Unit tests of the drive iteration: the FRF, the regularised inverse, the update's rate and the drive split.

use super::*;
use std::f64::consts::TAU;

use realfft::num_complex::Complex64;

use crate::analysis::metrics::rms;
use crate::types::DofVec;

/// First-order discrete low-pass `y_k = a y_{k-1} + (1 - a) u_{k-1}`, with its FRF in
/// closed form `H(f) = (1 - a) z^-1 / (1 - a z^-1)`, `z = exp(j 2 pi f T)`.
fn lowpass(u: &[f64], a: f64) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
    for k in 1..u.len() {
        y[k] = a * y[k - 1] + (1.0 - a) * u[k - 1];
    }
    y
}

fn lowpass_frf(f: f64, a: f64, dt: f64) -> Complex64 {
    let zi = Complex64::from_polar(1.0, -TAU * f * dt);
    zi * (1.0 - a) / (Complex64::new(1.0, 0.0) - zi * a)
}

#[test]
fn a_periodic_multisine_measures_a_known_frf_without_leakage() {
    let dt = 1e-3;
    let p = MultisineParams {
        period_samples: 1024,
        periods: 3,
        f_min_hz: 1.0,
        f_max_hz: 100.0,
        level: 1.0,
    };
    let ms = Multisine::design(&p, dt).unwrap();
    let u = ms.signal(p.periods, 100);
    let a = 0.9;
    let y = lowpass(&u, a);
    let (h, g) = periodic_frf(&ms.period(), &y, ms.first_measured(100), &ms, p.periods);
    let df = 1.0 / (1024.0 * dt);
    for (k, &l) in ms.lines.iter().enumerate() {
        let exact = lowpass_frf(l as f64 * df, a, dt);
        assert!((h[k] - exact).norm() < 1e-9 * exact.norm().max(1e-3), "line {l}");
        assert!((g[k] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn the_regularised_inverse_is_bounded_and_exact_where_the_gain_is_large() {
    let h = [
        [Complex64::new(0.0, 1.0), Complex64::new(0.0, 0.0)],
        [Complex64::new(0.0, 0.0), Complex64::new(1e-4, 0.0)],
    ];
    let g = regularised_inverse(&h, 1.0 / 64.0, 2);
    // Along the strong direction: 1/j within mu.
    assert!((g[0][0] - Complex64::new(0.0, -1.0) / (1.0 + 1.0 / 64.0)).norm() < 1e-12);
    // Along the weak one: at most g_max = 4.
    assert!(g[1][1].norm() <= 4.0);
}

#[test]
fn the_update_converges_at_the_predicted_rate_on_a_linear_plant() {
    // One table, the low-pass as its closed loop, the FRF in closed form at the lines; the
    // target a sum of sines in a window (zero at both ends). Per bin the error falls by
    // |1 - alpha s^2 / (s^2 + mu)|, s = |H|; with the sines well inside the band that is
    // (1 - alpha) to within 2 %.
    let dt = 1e-3;
    let a = 0.95;
    let n = 8192;
    let target: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let w = (std::f64::consts::PI * k as f64 / n as f64).sin().powi(2);
            w * ((TAU * 2.0 * t).sin() + 0.5 * (TAU * 5.0 * t + 1.0).sin())
        })
        .collect();
    let freq: Vec<f64> = (1..=200).map(|k| k as f64 * 0.25).collect();
    let zero = Complex64::new(0.0, 0.0);
    let frf = AxisFrf {
        dof: 0,
        h: freq
            .iter()
            .map(|&f| [[lowpass_frf(f, a, dt), zero], [zero, Complex64::new(1.0, 0.0)]])
            .collect(),
        coherence: vec![[1.0, 1.0]; freq.len()],
        freq_hz: freq,
        excitation_peak: [1.0, 0.0],
        coordinates: 1,
    };
    let p = UpdateParams {
        relaxation: 0.5,
        max_gain: 100.0,
        min_coherence: 0.5,
    };
    let mut drive = target.clone();
    let mut errors = Vec::new();
    for _ in 0..4 {
        let y = lowpass(&drive, a);
        let e: Vec<f64> = target.iter().zip(&y).map(|(r, q)| r - q).collect();
        errors.push(rms(&e[1000..n - 1000]));
        let c = drive_update(&frf, &[e], dt, &p).unwrap();
        drive.iter_mut().zip(&c[0]).for_each(|(d, v)| *d += v);
    }
    for w in errors.windows(2) {
        let ratio = w[1] / w[0];
        assert!(
            (ratio - 0.5).abs() < 0.02,
            "error ratio {ratio} (errors {errors:?})"
        );
    }
}

#[test]
fn differential_drive_is_split_into_a_common_reference_and_offsets() {
    let mut d = TableDrives::common(&[DofVec::repeat(1.0); 3], 2, 0.5, 1e-3);
    d.tables[1][1][0] = 1.5;
    let (r, o) = d.split();
    let o = o.unwrap();
    assert_eq!(r.state(1).pos[0], 1.0);
    assert_eq!(o[0][1][0], -0.5);
    assert_eq!(o[1][1][0], 0.5);
    assert_eq!(r.state(0).pos[2] + o[1][0][2], 0.5);
}
