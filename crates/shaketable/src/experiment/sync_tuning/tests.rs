//! Unit tests of the tuning helpers.

use super::knobs::{get, knobs};
use super::optimize::{from_coords, to_coords};
use super::*;

#[test]
fn asmc_start_equals_the_classical_law_at_the_matching_point() {
    use crate::control::sync::{ReachingTerms, Switching, reaching_terms};
    let smc = SyncGains {
        law: SyncLaw::None,
        k: Some(0.0056),
        beta: Some(0.0128),
        eps: Some(0.0),
        tau: Some(0.0),
        lambda: Some(0.67),
        boundary_layer: Some(0.1),
        filter_hz: Some(5.4),
        integral_hz: None,
    };
    let a = asmc_start_from_smc(&smc, 100.0, 0.9).unwrap();
    let terms = |g: &SyncGains, law: Switching, sigma: f64| -> ReachingTerms {
        reaching_terms(
            g.k.unwrap(),
            g.beta.unwrap(),
            g.eps.unwrap(),
            g.tau.unwrap(),
            law,
            sigma,
        )
    };
    let law = Switching::BoundaryLayer { width: 0.1 };
    // Eq 17 by hand at σ = 100: k σ + beta sat(σ / 0.1) = 0.56 + 0.0128.
    let classical = 0.0056 * 100.0 + 0.0128;
    for sigma in [100.0, -100.0] {
        let t = terms(&a, law, sigma);
        assert!((t.exponential + t.switching - classical * f64::signum(sigma)).abs() < 1e-12);
    }
    // eps = 100^(-1/0.9) (closed form); below the matching point eq 19 is gentler, above stronger.
    assert!((a.eps.unwrap() - 100f64.powf(-1.0 / 0.9)).abs() < 1e-15);
    let at = |g: &SyncGains, s: f64| {
        let t = terms(g, law, s);
        t.exponential + t.switching
    };
    assert!(at(&a, 10.0) < at(&smc, 10.0));
    assert!(at(&a, 1000.0) > at(&smc, 1000.0));
    assert_eq!((a.lambda, a.filter_hz), (smc.lambda, smc.filter_hz));
}

#[test]
fn coordinates_round_trip() {
    let g = SyncGains {
        law: SyncLaw::None,
        k: Some(8.6),
        beta: Some(1.2),
        eps: Some(4.0),
        tau: Some(0.6),
        lambda: Some(125.0),
        boundary_layer: Some(0.1),
        filter_hz: Some(7.0),
        integral_hz: None,
    };
    let back = from_coords(SyncLaw::Asmc, &g, &to_coords(SyncLaw::Asmc, &g));
    for knob in knobs(SyncLaw::Asmc) {
        assert!((get(&back, *knob) - get(&g, *knob)).abs() < 1e-12);
    }
}
