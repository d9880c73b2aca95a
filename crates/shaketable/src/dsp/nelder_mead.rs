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
    let mut batch = |xs: &[Vec<f64>]| xs.iter().map(|x| f(x)).collect();
    minimize_batched(&mut batch, x0, step, max_evaluations, rel_tolerance)
}

/// As [`minimize`], with the cost function given a batch of mutually independent points at a
/// time: `f(xs)` returns the cost of every point of `xs`, in order. The initial simplex (n + 1
/// points) and each shrink step (n points) are one batch each; reflection, expansion and
/// contraction, which depend on the cost before them, are batches of one. The points, the order
/// in which they are asked for and the result are those of [`minimize`], so a caller that
/// evaluates a batch in parallel gets the sequential result exactly.
pub fn minimize_batched(
    f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>,
    x0: &[f64],
    step: &[f64],
    max_evaluations: usize,
    rel_tolerance: f64,
) -> (Vec<f64>, usize) {
    let n = x0.len();
    let mut evals = 0;
    let mut initial = Vec::with_capacity(n + 1);
    initial.push(x0.to_vec());
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step.get(i).copied().unwrap_or(0.0);
        initial.push(x);
    }
    let mut simplex: Vec<(Vec<f64>, f64)> = eval_batch(f, initial, &mut evals);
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
        let reflected = eval_one(f, lin(&c, &worst.0, -1.0), &mut evals);
        if reflected.1 < simplex[0].1 {
            let expanded = eval_one(f, lin(&c, &worst.0, -2.0), &mut evals);
            simplex[n] = if expanded.1 < reflected.1 {
                expanded
            } else {
                reflected
            };
        } else if reflected.1 < simplex[n - 1].1 {
            simplex[n] = reflected;
        } else {
            let contracted = if reflected.1 < worst.1 {
                eval_one(f, lin(&c, &reflected.0, 0.5), &mut evals)
            } else {
                eval_one(f, lin(&c, &worst.0, 0.5), &mut evals)
            };
            if contracted.1 < worst.1.min(reflected.1) {
                simplex[n] = contracted;
            } else {
                let best = simplex[0].0.clone();
                let shrunk: Vec<Vec<f64>> =
                    simplex[1..].iter().map(|item| lin(&best, &item.0, 0.5)).collect();
                let shrunk = eval_batch(f, shrunk, &mut evals);
                for (item, s) in simplex[1..].iter_mut().zip(shrunk) {
                    *item = s;
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    (simplex.swap_remove(0).0, evals)
}

/// Every point of `xs` with its cost (a cost function that returns fewer costs than points
/// leaves the missing ones at +infinity: never accepted).
fn eval_batch(
    f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>,
    xs: Vec<Vec<f64>>,
    evals: &mut usize,
) -> Vec<(Vec<f64>, f64)> {
    *evals += xs.len();
    let mut costs = f(&xs).into_iter();
    xs.into_iter()
        .map(|x| (x, costs.next().unwrap_or(f64::INFINITY)))
        .collect()
}

/// One point with its cost, a batch of one.
fn eval_one(f: &mut dyn FnMut(&[Vec<f64>]) -> Vec<f64>, x: Vec<f64>, evals: &mut usize) -> (Vec<f64>, f64) {
    *evals += 1;
    let cost = f(std::slice::from_ref(&x))
        .first()
        .copied()
        .unwrap_or(f64::INFINITY);
    (x, cost)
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

    #[test]
    fn batches_ask_for_the_sequential_points_in_the_sequential_order() {
        // A step in x[0] makes reflection and contraction fail from the first iteration (the
        // reflected and contracted points tie with the best), so the simplex shrinks; the batched
        // run must ask for exactly the points of the sequential one, in the same order, and end
        // at the same point.
        let cost = |x: &[f64]| if x[0] < 1.2 { 0.0 } else { 1.0 };
        let mut seen = Vec::new();
        let mut f = |x: &[f64]| {
            seen.push(x.to_vec());
            cost(x)
        };
        let (seq, seq_evals) = minimize(&mut f, &[1.0, 1.0, 1.0], &[0.5; 3], 200, 0.0);
        let mut batched_seen = Vec::new();
        let mut sizes = Vec::new();
        let mut g = |xs: &[Vec<f64>]| {
            sizes.push(xs.len());
            batched_seen.extend(xs.iter().cloned());
            xs.iter().map(|x| cost(x)).collect()
        };
        let (bat, bat_evals) = minimize_batched(&mut g, &[1.0, 1.0, 1.0], &[0.5; 3], 200, 0.0);
        assert_eq!(seen, batched_seen);
        assert_eq!((seq, seq_evals), (bat, bat_evals));
        assert_eq!(sizes[0], 4, "the initial simplex is one batch");
        assert!(sizes[1..].contains(&3), "a shrink step is one batch: {sizes:?}");
    }
}
