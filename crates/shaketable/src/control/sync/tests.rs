//! Unit tests of the synchronization law.

use super::*;
use crate::paper::table4::{PAPER_ASMC, PAPER_SMC};
use approx::assert_relative_eq;

/// The reaching terms of a row of gains at σ.
fn terms(g: &SyncGains, switching: Switching, sigma: f64) -> ReachingTerms {
    let v = |x: Option<f64>| x.unwrap_or(0.0);
    reaching_terms(v(g.k), v(g.beta), v(g.eps), v(g.tau), switching, sigma)
}

/// The static map of eq 19 with sign switching (no surface filter), all DOFs active.
fn sign_law(mut p: SyncParams) -> SyncParams {
    p.switching = Switching::Sign;
    p.filter = None;
    p.active = [true; N_DOF];
    p
}

fn pos_state(v: f64) -> DofState {
    DofState::at_rest(DofVec::repeat(v))
}

/// The integral action alone (k = beta = 0) on two tables whose x differs by `e`.
fn integral_only(integral_hz: f64, tables: usize) -> SyncController {
    let mut p = sign_law(SyncParams::from_reaching(0.0, 0.0, 0.0, 0.0));
    p.integral_hz = DofVec::repeat(integral_hz);
    SyncController::try_new(p, tables).unwrap()
}

#[test]
fn integral_action_is_the_running_sum_of_the_sync_error_with_the_crossover_gain() {
    // Closed form: a constant sync error e held for n periods T gives table 2 (q_2se = e)
    // u_2 = -k_I e n T with k_I = 2 pi f_I (N - 1)/N = pi f_I for two tables, u_1 = -u_2.
    let (f_i, e, n) = (2.0, 1e-5, 250);
    let mut law = integral_only(f_i, 2);
    let states = [pos_state(0.0), pos_state(e)];
    let mut out = [DofVec::zeros(); 2];
    for _ in 0..n {
        law.step(&states, &mut out).unwrap();
    }
    let expected = -std::f64::consts::PI * f_i * e * n as f64 * DEFAULT_PERIOD;
    assert_relative_eq!(out[1][0], expected, max_relative = 1e-12);
    assert_relative_eq!(out[0][0], -expected, max_relative = 1e-12);
    assert_relative_eq!(law.status()[1].integral[0], expected, max_relative = 1e-12);
    // Three tables coupled to the mean of the others: k_I = 2 pi f_I 2/3. Table 3 is e
    // above the other two, q_3se = e.
    let mut law = integral_only(f_i, 3);
    let states = [pos_state(0.0), pos_state(0.0), pos_state(e)];
    let mut out = [DofVec::zeros(); 3];
    for _ in 0..n {
        law.step(&states, &mut out).unwrap();
    }
    let expected = -std::f64::consts::TAU * f_i * 2.0 / 3.0 * e * n as f64 * DEFAULT_PERIOD;
    assert_relative_eq!(out[2][0], expected, max_relative = 1e-12);
}

#[test]
fn integral_action_stops_at_the_output_limit_and_leaves_it_at_once() {
    // Anti-windup: a 1 mm sync error held for 10 s would integrate to 31 mm of correction;
    // the correction stays at the 2 mm limit and, when the error changes sign, moves off
    // the limit on the very next period instead of unwinding a 29 mm surplus.
    let mut law = integral_only(1.0, 2);
    let mut out = [DofVec::zeros(); 2];
    for _ in 0..10_000 {
        law.step(&[pos_state(0.0), pos_state(1e-3)], &mut out).unwrap();
    }
    assert_relative_eq!(out[1][0], -DEFAULT_OUTPUT_LIMIT, max_relative = 1e-12);
    law.step(&[pos_state(0.0), pos_state(-1e-3)], &mut out).unwrap();
    let step = std::f64::consts::PI * 1e-3 * DEFAULT_PERIOD;
    assert_relative_eq!(out[1][0], -DEFAULT_OUTPUT_LIMIT + step, max_relative = 1e-9);
}

#[test]
fn a_negative_or_super_nyquist_integral_is_refused() {
    let mut p = SyncParams::paper_smc();
    p.integral_hz[2] = -1.0;
    assert_eq!(p.validate().unwrap_err().field, "integral_hz");
    p.integral_hz[2] = 600.0;
    assert_eq!(p.validate().unwrap_err().field, "integral_hz");
}

#[test]
fn asmc_reaching_law_matches_hand_values() {
    // Eq 19 with Table 4's ASMC (k, beta, eps, tau) = (8.6, 1.2, 4, 0.6), sign switching,
    // evaluated by hand (python as a calculator):
    //   σ = 10:   -(8.6 (1 + 4 10^(1/0.6)) 10 + 1.2 (1 + 10^0.6/4)) = -16055.4599
    //   σ = 0.01: -(8.6 (1 + 4 0.01^(1/0.6)) 0.01 + 1.2 (1 + 0.01^0.6/4)) = -1.305088
    //   σ = 0.5:  -11.115587
    for (sigma, expected) in [(10.0, -16055.459909), (0.01, -1.305088391), (0.5, -11.115586701)] {
        let t = terms(&PAPER_ASMC, Switching::Sign, sigma);
        assert_relative_eq!(-(t.exponential + t.switching), expected, epsilon = 1e-6);
        let t = terms(&PAPER_ASMC, Switching::Sign, -sigma);
        assert_relative_eq!(-(t.exponential + t.switching), -expected, epsilon = 1e-6);
    }
}

#[test]
fn reaching_laws_are_zero_on_the_surface() {
    for gains in [PAPER_SMC, PAPER_ASMC] {
        for sw in [Switching::Sign, Switching::BoundaryLayer { width: 0.1 }] {
            let t = terms(&gains, sw, 0.0);
            assert_eq!(t.exponential + t.switching, 0.0);
        }
    }
}

#[test]
fn classical_law_is_k_sigma_plus_beta_sign() {
    // Eq 17 form with Table 4's SMC (6.4, 0.95): σ = 0.3 -> -(1.92 + 0.95) = -2.87.
    let t = terms(&PAPER_SMC, Switching::Sign, 0.3);
    assert_relative_eq!(-(t.exponential + t.switching), -2.87, epsilon = 1e-12);
    // eps = 0 with a non-zero tau is still the classical law.
    let g = SyncGains {
        tau: Some(0.5),
        ..PAPER_SMC
    };
    let t = terms(&g, Switching::Sign, 0.3);
    assert_relative_eq!(-(t.exponential + t.switching), -2.87, epsilon = 1e-12);
}

#[test]
fn boundary_layer_is_linear_inside_and_sign_outside() {
    // σ = 0.05 in a 0.1 layer: -(8.6 (1 + 4 0.05^(1/0.6)) 0.05 + 1.2 (1 + 0.05^0.6/4) 0.5)
    // = -1.0665304 (hand value).
    let bl = Switching::BoundaryLayer { width: 0.1 };
    let t = terms(&PAPER_ASMC, bl, 0.05);
    assert_relative_eq!(-(t.exponential + t.switching), -1.066530401, epsilon = 1e-8);
    let outside = terms(&PAPER_ASMC, bl, 0.5);
    let sign = terms(&PAPER_ASMC, Switching::Sign, 0.5);
    assert_eq!(outside, sign);
}

#[test]
fn surface_normalisation_is_in_reference_units() {
    let lambda = DofVec::repeat(100.0);
    // Position error 1 mm -> 1 mm; velocity error 0.1 m/s -> 2 * 0.1 / 100 = 2 mm;
    // acceleration 10 m/s^2 -> 10 / 1e4 = 1 mm.
    let e = DofState::new(DofVec::repeat(1e-3), DofVec::zeros(), DofVec::zeros());
    assert_relative_eq!(normalised_surface(&e, &lambda)[0], 1e-3);
    let e = DofState::new(DofVec::zeros(), DofVec::repeat(0.1), DofVec::zeros());
    assert_relative_eq!(normalised_surface(&e, &lambda)[1], 2e-3);
    let e = DofState::new(DofVec::zeros(), DofVec::zeros(), DofVec::repeat(10.0));
    assert_relative_eq!(normalised_surface(&e, &lambda)[2], 1e-3);
}

#[test]
fn identical_motion_gives_no_correction() {
    let mut c = SyncController::try_new(SyncParams::paper_asmc(), 2).unwrap();
    let s = DofState::new(DofVec::repeat(1.3e-3), DofVec::repeat(0.05), DofVec::repeat(4.0));
    let mut out = [DofVec::repeat(9.0); 2];
    c.step(&[s, s], &mut out).unwrap();
    assert_eq!(out, [DofVec::zeros(); 2]);
}

#[test]
fn the_leading_table_is_pulled_back_and_u2_is_minus_u1() {
    // Table 1 is 0.3 mm ahead: q_1se = -(q2 - q1) = +0.3 mm, so u_1 < 0 and u_2 = -u_1.
    // SMC, sign switching, at rest so s~ = q_se, σ = 0.3 (surface unit 1 mm):
    // u_1 = -0.1 mm (6.4 * 0.3 + 0.95) = -0.287 mm (output unit 0.1 mm).
    let mut c = SyncController::try_new(sign_law(SyncParams::paper_smc()), 2).unwrap();
    let mut out = [DofVec::zeros(); 2];
    c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
    assert_relative_eq!(out[0][0], -0.287e-3, epsilon = 1e-15);
    assert_eq!(out[1], -out[0]);
    assert!(c.status()[0].sync_error.pos[0] > 0.0);
    assert!(!c.status()[0].limited[0]);

    // 5 mm ahead: -0.1 mm (6.4 * 5 + 0.95) = -3.295 mm, limited to -2 mm.
    c.step(&[pos_state(5e-3), pos_state(0.0)], &mut out).unwrap();
    assert_eq!(out[0][3], -DEFAULT_OUTPUT_LIMIT);
    assert!(c.status()[0].limited[3]);
}

#[test]
fn two_tables_reduce_exactly_to_eq_15_for_both_couplings() {
    let a = DofState::new(DofVec::repeat(1e-4), DofVec::repeat(-2e-3), DofVec::repeat(0.7));
    let b = DofState::new(DofVec::repeat(-3e-4), DofVec::repeat(1e-3), DofVec::repeat(-0.2));
    let mut results = vec![];
    for coupling in [Coupling::MeanOfOthers, Coupling::Neighbours] {
        let mut p = SyncParams::paper_asmc();
        p.coupling = coupling;
        p.filter = None;
        let mut c = SyncController::try_new(p, 2).unwrap();
        let mut out = [DofVec::zeros(); 2];
        c.step(&[a, b], &mut out).unwrap();
        // Eq 15: q_1se = -(q2 - q1), q_2se = +(q2 - q1).
        assert_eq!(c.status()[0].sync_error.pos, -(b.pos - a.pos));
        assert_eq!(c.status()[1].sync_error.acc, b.acc - a.acc);
        // The direct eq 16/19 value for table 1.
        let e = DofState::new(a.pos - b.pos, a.vel - b.vel, a.acc - b.acc);
        let sigma = normalised_surface(&e, &p.lambda)[0] / p.surface_unit[0];
        let t = terms(&PAPER_ASMC, p.switching, sigma);
        let direct = (-(t.exponential + t.switching) * p.output_unit[0]).clamp(-2e-3, 2e-3);
        assert_relative_eq!(out[0][0], direct, epsilon = 1e-18);
        assert_eq!(out[1], -out[0]);
        results.push(out);
    }
    assert_eq!(results[0], results[1]);
}

#[test]
fn three_tables_couple_to_the_mean_of_the_others_or_to_neighbours() {
    // q = (1, 0, -2) mm. Mean of others: table 0: 1 - (0 - 2)/2 = 2 mm; table 1: 0 - (-1/2)
    // = 0.5 mm. Neighbours: table 0: 1 - 0 = 1 mm; table 1: 0 - (1 - 2)/2 = 0.5 mm;
    // table 2: -2 - 0 = -2 mm.
    let states = [pos_state(1e-3), pos_state(0.0), pos_state(-2e-3)];
    let mut out = [DofVec::zeros(); 3];
    let mut c = SyncController::try_new(SyncParams::paper_smc(), 3).unwrap();
    c.step(&states, &mut out).unwrap();
    let e: Vec<f64> = c.status().iter().map(|s| s.sync_error.pos[0]).collect();
    assert_relative_eq!(e[0], 2e-3, epsilon = 1e-18);
    assert_relative_eq!(e[1], 0.5e-3, epsilon = 1e-18);
    assert_relative_eq!(e[2], -2.5e-3, epsilon = 1e-18);
    let mut p = SyncParams::paper_smc();
    p.coupling = Coupling::Neighbours;
    let mut c = SyncController::try_new(p, 3).unwrap();
    c.step(&states, &mut out).unwrap();
    let e: Vec<f64> = c.status().iter().map(|s| s.sync_error.pos[0]).collect();
    assert_relative_eq!(e[0], 1e-3, epsilon = 1e-18);
    assert_relative_eq!(e[1], 0.5e-3, epsilon = 1e-18);
    assert_relative_eq!(e[2], -2e-3, epsilon = 1e-18);
}

#[test]
fn surface_filter_has_unit_dc_gain_and_the_designed_corner() {
    // Bilinear transform pre-warped at w_c maps s = j w_c to z = e^{j w_c T} exactly, so the
    // discrete filter's gain there is the analog one, 1 / (2 zeta) (closed form of
    // w_c^2 / (s^2 + 2 zeta w_c s + w_c^2) at s = j w_c), phase -90 deg; DC gain 1.
    for (fc, zeta) in [(10.0, std::f64::consts::FRAC_1_SQRT_2), (3.0, 0.5), (150.0, 1.0)] {
        let f = SurfaceFilter::new(fc, zeta);
        let ts = 1e-3;
        let at_corner = f.response(std::f64::consts::TAU * fc, ts);
        assert_relative_eq!(at_corner.norm(), 1.0 / (2.0 * zeta), epsilon = 1e-9);
        assert_relative_eq!(at_corner.arg(), -std::f64::consts::FRAC_PI_2, epsilon = 1e-9);
        assert_relative_eq!(f.response(0.0, ts).re, 1.0, epsilon = 1e-12);
    }
    let e = SurfaceFilter::new(600.0, 0.7).validate(1e-3).unwrap_err();
    assert_eq!(e.field, "filter.corner_hz");
}

#[test]
fn filtered_law_settles_to_the_static_map_and_keeps_u2_minus_u1() {
    // A constant 0.3 mm lead of table 1: the filtered surface tends to the raw one (DC gain
    // 1), so the correction tends to eq 17's -0.287 mm (hand value above); every step
    // u_2 = -u_1 (the filter is linear and sees -σ on table 2).
    let mut p = SyncParams::paper_smc();
    p.switching = Switching::Sign;
    let mut c = SyncController::try_new(p, 2).unwrap();
    let mut out = [DofVec::zeros(); 2];
    let first = {
        c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
        out[0][2]
    };
    // First sample of a TDF-II section from rest: b0 σ (sign(b0 σ) = 1 for the switching).
    let b0 = p.filter.unwrap().section(p.period_s).b[0];
    assert_relative_eq!(first, -1e-4 * (6.4 * b0 * 0.3 + 0.95), epsilon = 1e-15);
    for _ in 0..2000 {
        c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
        assert_eq!(out[1], -out[0]);
    }
    assert_relative_eq!(out[0][2], -0.287e-3, epsilon = 1e-12);
    // Rotations are not synchronized by default.
    assert_eq!(out[0][3], 0.0);
    assert_eq!(c.status()[0].filtered[3], 0.0);
}

#[test]
fn inactive_dofs_get_no_correction() {
    let mut p = sign_law(SyncParams::paper_smc());
    p.active = [false, false, true, false, false, false];
    let mut c = SyncController::try_new(p, 2).unwrap();
    let mut out = [DofVec::zeros(); 2];
    c.step(&[pos_state(0.3e-3), pos_state(0.0)], &mut out).unwrap();
    for (j, u) in out[0].iter().enumerate() {
        assert_eq!(*u != 0.0, j == 2, "dof {j}");
    }
}

#[test]
fn wrong_table_count_is_an_error_not_a_panic() {
    let mut c = SyncController::try_new(SyncParams::paper_asmc(), 2).unwrap();
    let mut out = [DofVec::zeros(); 3];
    assert!(c.step(&[DofState::default(); 3], &mut out).is_err());
    assert!(SyncController::try_new(SyncParams::paper_asmc(), 1).is_err());
}

#[test]
fn tau_outside_0_1_is_rejected_for_the_adaptive_law() {
    let mut p = SyncParams::paper_asmc();
    p.tau[2] = 1.0;
    let e = p.validate().unwrap_err();
    assert_eq!((e.field, e.index), ("tau", Some(2)));
    assert!(SyncParams::paper_smc().validate().is_ok());
}

#[test]
fn tracking_error_is_reference_minus_state() {
    let r = pos_state(2e-3);
    let x = pos_state(0.5e-3);
    assert_relative_eq!(tracking_error(&r, &x).pos[0], 1.5e-3);
}
