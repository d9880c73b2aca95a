//! Nelder-Mead simplex minimisation (Nelder & Mead 1965; standard coefficients: reflection 1,
//! expansion 2, contraction 0.5, shrink 0.5), the one optimizer of the tuning routines
//! (`experiment::valve_tuning`, `experiment::sync_tuning`). Derivative-free, so it works on costs
//! measured by simulation, including a large constant for rejected (unstable) points.

/// Minimise `f` from `x0` with an initial simplex of `x0` plus `step[i]` along each axis, for at
/// most `max_evaluations` calls of `f` (at least the n + 1 of the initial simplex), stopping
/// early when the simplex's worst and best costs differ by less than `rel_tolerance` times the
/// best. Returns the best point and the number of evaluations used.
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: &[f64],
    max_evaluations: usize,
    rel_tolerance: f64,
) -> (Vec<f64>, usize) {
    let n = x0.len();
    let mut evals = 0;
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let mut eval = |x: Vec<f64>, evals: &mut usize| {
        *evals += 1;
        let c = f(&x);
        (x, c)
    };
    simplex.push(eval(x0.to_vec(), &mut evals));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step.get(i).copied().unwrap_or(0.0);
        simplex.push(eval(x, &mut evals));
    }
    let lin = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
    };
    while evals < max_evaluations && n > 0 {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if (simplex[n].1 - simplex[0].1).abs() <= rel_tolerance * simplex[0].1.abs().max(1e-300) {
            break;
        }
        let mut c = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for k in 0..n {
                c[k] += x[k] / n as f64;
            }
        }
        let worst = simplex[n].clone();
        let reflected = eval(lin(&c, &worst.0, -1.0), &mut evals);
        if reflected.1 < simplex[0].1 {
            let expanded = eval(lin(&c, &worst.0, -2.0), &mut evals);
            simplex[n] = if expanded.1 < reflected.1 {
                expanded
            } else {
                reflected
            };
        } else if reflected.1 < simplex[n - 1].1 {
            simplex[n] = reflected;
        } else {
            let contracted = if reflected.1 < worst.1 {
                eval(lin(&c, &reflected.0, 0.5), &mut evals)
            } else {
                eval(lin(&c, &worst.0, 0.5), &mut evals)
            };
            if contracted.1 < worst.1.min(reflected.1) {
                simplex[n] = contracted;
            } else {
                let best = simplex[0].0.clone();
                for item in simplex.iter_mut().skip(1) {
                    let x = lin(&best, &item.0, 0.5);
                    *item = eval(x, &mut evals);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    (simplex.swap_remove(0).0, evals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_shifted_weighted_quadratic() {
        // Closed form: the minimum of sum (x_i - i)^2 (1 + i) is at x_i = i.
        let mut f = |x: &[f64]| {
            x.iter()
                .enumerate()
                .map(|(i, v)| (v - i as f64).powi(2) * (1.0 + i as f64))
                .sum()
        };
        let (x, evals) = minimize(&mut f, &[3.0, -2.0, 0.5, 1.0], &[0.5; 4], 2000, 1e-12);
        // The loop checks the budget per iteration; a shrink may add up to n evaluations.
        assert!(evals <= 2000 + 4);
        for (i, v) in x.iter().enumerate() {
            assert!((v - i as f64).abs() < 1e-2, "{x:?}");
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum() {
        // Closed form: (1 - a)^2 + 100 (b - a^2)^2 is minimal (0) at (1, 1).
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let (x, _) = minimize(&mut f, &[-1.2, 1.0], &[0.5, 0.5], 5000, 1e-15);
        assert!((x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3, "{x:?}");
    }

    #[test]
    fn respects_the_evaluation_budget() {
        let mut calls = 0;
        let mut f = |x: &[f64]| {
            calls += 1;
            x[0] * x[0] + x[1] * x[1]
        };
        let (_, evals) = minimize(&mut f, &[5.0, 5.0], &[1.0, 1.0], 10, 0.0);
        assert!((10..=12).contains(&evals), "{evals}");
        assert_eq!(calls, evals);
    }
}
