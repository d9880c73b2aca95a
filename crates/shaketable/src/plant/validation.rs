//! Validation of the assembled plant against closed forms (run with `cargo test -p shaketable --lib plant::`).

use super::*;
use crate::Plant;
use crate::io::{TableCommand, TableMeasurement};
use crate::types::{ActVec, N_ACT};

/// A plain per-actuator proportional displacement loop: `u_i = k (r_i - lvdt_i)`.
fn p_loop(
    plant: &mut MultiTablePlant,
    reference: &ActVec,
    gain: f64,
    periods: usize,
) -> Vec<TableMeasurement> {
    let n = plant.num_tables();
    let mut meas = vec![TableMeasurement::default(); n];
    let mut cmds = vec![TableCommand::default(); n];
    for _ in 0..periods {
        for t in 0..n {
            for i in 0..N_ACT {
                cmds[t].valve[i] = gain * (reference[i] - meas[t].lvdt[i]);
            }
        }
        plant.step(&cmds, &mut meas).unwrap();
    }
    meas
}

#[test]
fn smoke_dual_table_holds_still_under_a_position_loop() {
    let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
    let m = p_loop(&mut plant, &ActVec::zeros(), 20.0, 2000);
    for (t, mt) in m.iter().enumerate() {
        let tr = plant.truth(t);
        eprintln!(
            "table {t}: pose {:?}\n force {:?}\n bal {:?} acc {}",
            tr.pose, tr.piston_force, tr.balance_force, tr.accumulator_pressure
        );
        assert!(tr.pose.norm() < 1e-3);
        assert!(mt.is_finite());
    }
}

/// Frequency (Hz) of a free oscillation from the mean spacing of the zero crossings of `v`.
fn crossing_frequency(v: &[f64], dt: f64) -> f64 {
    let crossings: Vec<f64> = v
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] <= 0.0 && w[1] > 0.0 || w[0] >= 0.0 && w[1] < 0.0)
        .map(|(k, w)| (k as f64 + w[0] / (w[0] - w[1])) * dt)
        .collect();
    assert!(crossings.len() >= 4, "too few crossings");
    let span = crossings[crossings.len() - 1] - crossings[0];
    (crossings.len() - 1) as f64 / (2.0 * span)
}

#[test]
fn single_actuator_oil_column_matches_the_closed_form() {
    // Closed form: f = sqrt(β A² (1/V_a + 1/V_b) / m) / 2π (Merritt 1967, eq. 6-39), vertical
    // symmetric actuator at mid stroke on a 2 t mass, valve at null; Coulomb friction off (its
    // smooth sign is a stiff nonlinear damper at rest).
    use crate::hydraulics::{ActuatorOnMass, ActuatorParams, OilParams, SupplyParams};
    let mut a = ActuatorParams::vertical();
    a.cylinder.coulomb_friction = 0.0;
    let oil = OilParams::default();
    let mass = 2000.0;
    let mut rig = ActuatorOnMass::try_new(a, SupplyParams::default(), oil, mass, 2.5e-4).unwrap();
    rig.set_motion(0.0, 1e-3);
    let dt = 1e-4;
    let v: Vec<f64> = (0..2000)
        .map(|_| {
            rig.step(0.0, dt);
            rig.velocity()
        })
        .collect();
    let measured = crossing_frequency(&v, dt);
    let k = a.cylinder.oil_column_stiffness(oil.bulk_modulus, 0.0);
    let expected = (k / mass).sqrt() / (2.0 * std::f64::consts::PI);
    eprintln!("actuator oil column: measured {measured:.2} Hz, closed form {expected:.2} Hz");
    assert!((measured / expected - 1.0).abs() < 0.05);
}

#[test]
fn table_x_oil_column_matches_the_closed_form() {
    // Closed form: two horizontal actuators (X1, X2) in parallel on the 5 t table,
    // k = Σ β (A_a²/V_a + A_b²/V_b), f = sqrt(k/m)/2π. CoM put at the DOF origin so x does not
    // couple into rocking; ideal sensors, no spreads, no specimen. Excited by a 1 ms pulse.
    let mut p = PlantParams::single_table().ideal();
    p.table.platform.com = nalgebra::Vector3::zeros();
    p.horizontal.cylinder.coulomb_friction = 0.0;
    p.vertical.cylinder.coulomb_friction = 0.0;
    let mut plant = MultiTablePlant::try_new(p.clone()).unwrap();
    let mut cmd = [TableCommand::default()];
    let mut meas = [TableMeasurement::default()];
    cmd[0].valve[0] = 0.05;
    cmd[0].valve[2] = -0.05;
    plant.step(&cmd, &mut meas).unwrap();
    cmd[0] = TableCommand::default();
    let mut v = Vec::new();
    for _ in 0..300 {
        plant.step(&cmd, &mut meas).unwrap();
        v.push(plant.truth(0).velocity[0]);
    }
    // drop the first 5 ms while the spool recentres
    let measured = crossing_frequency(&v[5..], p.period);
    let k = 2.0
        * p.horizontal
            .cylinder
            .oil_column_stiffness(p.oil.bulk_modulus, 0.0);
    let expected = (k / p.table.platform.mass).sqrt() / (2.0 * std::f64::consts::PI);
    eprintln!("table x oil column: measured {measured:.2} Hz, closed form {expected:.2} Hz");
    assert!((measured / expected - 1.0).abs() < 0.05);
}

#[test]
fn static_equilibrium_balance_carries_the_weight() {
    // Source: statics. After settling under a position loop, the vertical forces on each table
    // (4 balance forces + 4 piston forces + the specimen share) balance its weight, and the balance
    // chambers, started charged to the static load, carry that weight to within the
    // accumulator's small pressure change.
    let mut params = PlantParams::default().ideal();
    params.balance.initial_charge = crate::plant::InitialBalanceCharge::StaticLoad;
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    p_loop(&mut plant, &ActVec::zeros(), 20.0, 3000);
    for t in 0..2 {
        let tr = *plant.truth(t);
        let vertical: f64 = tr.balance_force.sum() + (4..8).map(|i| tr.piston_force[i]).sum::<f64>();
        let load = plant.static_vertical_load(t);
        eprintln!(
            "table {t}: vertical {vertical:.0} N vs load {load:.0} N, balance {:.0} N",
            tr.balance_force.sum()
        );
        assert!((vertical / load - 1.0).abs() < 0.01, "table {t}");
        assert!((tr.balance_force.sum() / load - 1.0).abs() < 0.02, "table {t}");
        eprintln!("velocity {:.2e}", tr.velocity.norm());
        assert!(tr.velocity.norm() < 2e-3 && tr.pose.norm() < 1e-3);
    }
}

#[test]
fn static_equilibrium_at_precharge_the_vertical_cylinders_carry_the_rest() {
    // Source: statics + eq 8. Started at the accumulator pre-charge p_10 with the balance valves
    // closed, the four chambers carry 4 p_10 A_b and the vertical pistons the rest of the load.
    let params = PlantParams::default().ideal();
    let p10 = params.balance.accumulators.first.precharge;
    let chambers = 4.0 * p10 * params.balance.area;
    let mut plant = MultiTablePlant::try_new(params).unwrap();
    p_loop(&mut plant, &ActVec::zeros(), 20.0, 2000);
    // The specimen passes load between the tables as their sag differs, so the total is checked
    // on the sum over both tables (the specimen's internal forces cancel).
    let (mut carried, mut load) = (0.0, 0.0);
    for t in 0..2 {
        let tr = *plant.truth(t);
        let pistons: f64 = (4..8).map(|i| tr.piston_force[i]).sum();
        eprintln!(
            "table {t}: balance {:.0} N (4 p10 A_b = {chambers:.0}), pistons {pistons:.0} N, load {:.0} N",
            tr.balance_force.sum(),
            plant.static_vertical_load(t)
        );
        assert!(
            (tr.balance_force.sum() / chambers - 1.0).abs() < 0.02,
            "table {t}"
        );
        carried += pistons + tr.balance_force.sum();
        load += plant.static_vertical_load(t);
    }
    assert!((carried / load - 1.0).abs() < 0.01, "{carried} vs {load}");
}

#[test]
fn chamber_flow_continuity_integrated_flow_equals_volume_change_plus_compression() {
    // Source: mass conservation, ∫Q_a dt = A_a Δx + ∫ V_a/β ṗ_a dt + leakage; leakage is set to
    // zero so the balance is exact up to integration error.
    use crate::hydraulics::{ActuatorOnMass, ActuatorParams, OilParams, SupplyParams};
    let mut a = ActuatorParams::horizontal();
    a.cylinder.internal_leakage = 0.0;
    a.cylinder.external_leakage = 0.0;
    a.valve.null_leakage = 0.0;
    let mut rig =
        ActuatorOnMass::try_new(a, SupplyParams::default(), OilParams::default(), 4000.0, 1e-4).unwrap();
    for k in 0..500 {
        let c = 0.3 * (2.0 * std::f64::consts::PI * 4.0 * k as f64 * 1e-3).sin();
        rig.step(c, 1e-3);
    }
    let (q, compression) = rig.chamber_a_balance();
    let dv = a.cylinder.area_a * rig.position();
    eprintln!("∫Q {q:.6e}, A Δx {dv:.6e}, compression {compression:.6e}");
    assert!(q.abs() > 1e-4, "test must move oil");
    assert!((q - dv - compression).abs() < 1e-4 * q.abs());
}

/// Diagonal similarity balancing (Parlett-Reinsch): equalises row and column norms so the
/// eigenvalues of the badly scaled Jacobian (Pa next to m) are computed accurately; unbalanced,
/// the QR iteration reports spurious growing modes.
fn balanced(mut a: nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let n = a.nrows();
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut col, mut row) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                col += a[(j, i)].abs();
                row += a[(i, j)].abs();
            }
            if col == 0.0 || row == 0.0 {
                continue;
            }
            let f = (row / col).sqrt();
            if !(0.95..=1.05).contains(&f) {
                converged = false;
            }
            for j in 0..n {
                a[(i, j)] /= f;
                a[(j, i)] *= f;
            }
        }
        if converged {
            break;
        }
    }
    a
}

/// RK4 amplification factor `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`.
fn rk4_amplification(z: nalgebra::Complex<f64>) -> f64 {
    (1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0).norm()
}

#[test]
fn default_substep_is_inside_the_rk4_stability_region_of_the_linearised_plant() {
    // Source: eigenvalues of the finite-difference Jacobian of the whole right-hand side (dual
    // table + specimen, 134 states) at rest and in motion; RK4 is stable for |R(λh)| <= 1. The
    // guard's pole estimate must bound the spectrum, so that the refined step is stable too.
    // The balance chambers start charged to the static load, so that "at rest" is an
    // equilibrium (from the pre-charge start the table is still settling onto its cylinders).
    let mut p = PlantParams::default().ideal();
    p.balance.initial_charge = crate::plant::balance::InitialBalanceCharge::StaticLoad;
    let h = p.substep();
    let mut plant = MultiTablePlant::try_new(p).unwrap();
    let mut cmds = vec![TableCommand::default(); 2];
    let mut meas = vec![TableMeasurement::default(); 2];
    for k in 0..150 {
        if k % 75 == 0 {
            let jac = balanced(plant.state_jacobian());
            let eig = nalgebra::linalg::Schur::try_new(jac, 1e-12, 10_000)
                .expect("Schur converges")
                .complex_eigenvalues();
            let fastest = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
            let worst = eig.iter().map(|l| rk4_amplification(l * h)).fold(0.0, f64::max);
            let unstable_real = eig.iter().map(|l| l.re).fold(f64::MIN, f64::max);
            let bound = plant.stiffest_pole();
            eprintln!(
                "t {:.3}: fastest |λ| {fastest:.0} 1/s, guard {bound:.0} 1/s, max |R(λh)| {worst:.4}, max Re λ {unstable_real:.2}",
                plant.time()
            );
            assert!(unstable_real < 0.01, "open-loop plant at rest is stable");
            // (the rigid-body integrators sit at λ ≈ 0, |R| = 1 + O(1e-6) from the differences)
            assert!(worst <= 1.0 + 1e-5, "RK4 unstable at h = {h}");
            assert!(
                fastest <= 1.02 * bound,
                "guard {bound} below the spectrum {fastest}"
            );
        }
        let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
        for (c, m) in cmds.iter_mut().zip(meas.iter()) {
            for i in 0..N_ACT {
                c.valve[i] = 20.0 * (r - m.lvdt[i]);
            }
        }
        plant.step(&cmds, &mut meas).unwrap();
    }
    assert_eq!(plant.refinements(), 0, "normal operation needs no refinement");
}

#[test]
fn stiffness_guard_keeps_a_stuck_open_valve_against_its_stop_stable_and_accurate() {
    // The stiff corner (docs/plant.md): X1's valve stuck fully closed-side (-1) and X2's fully
    // open drive the table to -x until X1 sits on its retracted stop, its chamber A at the dead
    // volume drained to return with the land drop → 0, where the chamber pole reaches
    // β K/(sqrt(p_t) V) ≈ 9e3 1/s (|λh| = 4.6 at h = 500 µs, outside RK4's region). Source: the
    // same run at 16 sub-steps (h = 62.5 µs, |λh| < 0.6), which must agree within 1 %.
    let run = |substeps: usize| {
        let mut p = PlantParams::single_table().ideal();
        p.substeps = substeps;
        let mut plant = MultiTablePlant::try_new(p).unwrap();
        plant.set_valve_stuck(0, 0, Some(-1.0)).unwrap();
        plant.set_valve_stuck(0, 2, Some(1.0)).unwrap();
        let mut meas = [TableMeasurement::default()];
        let cmd = [TableCommand::default()];
        for _ in 0..400 {
            plant.step(&cmd, &mut meas).unwrap();
        }
        (*plant.truth(0), plant.refinements())
    };
    let (fast, refined) = run(2);
    let (reference, _) = run(16);
    eprintln!(
        "x1 extension {:.5} vs {:.5} m, p_a {:.4e} vs {:.4e} Pa, {refined} refinements",
        fast.extension[0], reference.extension[0], fast.pressure_a[0], reference.pressure_a[0]
    );
    assert!(refined > 0, "the guard must have refined the step");
    assert!(reference.extension[0] < -0.125, "X1 must be on its end stop");
    assert!((fast.extension[0] / reference.extension[0] - 1.0).abs() < 0.01);
    assert!((fast.pressure_a[0] / reference.pressure_a[0] - 1.0).abs() < 0.01);
    assert!((fast.pressure_b[0] - reference.pressure_b[0]).abs() < 0.01 * 25e6);
}

#[test]
fn linearised_actuator_frequency_response_matches_the_analytic_transfer_function() {
    // Source: the analytic small-signal transfer function of a symmetric cylinder (A, V per
    // chamber at mid stroke) on a mass m with viscous friction b, derived from the chamber
    // continuity and Newton's law linearised at valve null (p_a = p_b = (p_s + p_r)/2):
    //   ṗ_L = β/V (2 K_q x_v - (2 C_n + C_e + 2 C_i) p_L - 2 A ẋ),  m ẍ = A p_L - b ẋ
    //   X/X_v = 2 K_q β A/V / (s [(m s + b)(s + β/V (2 C_n + C_e + 2 C_i)) + 2 A² β/V]),
    // K_q = K Δp/sqrt(Δp + p_t) with Δp = (p_s - p_r)/2 (the regularised orifice), C_n the null
    // leakage per land (∂Q/∂p = -2 C_n with r_a = 1). Times the valve's analytic x_m/c (validated
    // in `hydraulics::valve`). Simulated by stepped sines of 0.1 % command, fitted by least
    // squares (sin, cos, offset, drift) over whole periods after the transient.
    use crate::hydraulics::{ActuatorOnMass, ActuatorParams, OilParams, SupplyParams};
    use nalgebra::{Complex, DMatrix, DVector};
    use std::f64::consts::PI;
    let mut a = ActuatorParams::vertical();
    a.cylinder.coulomb_friction = 0.0;
    a.cylinder.viscous_friction = 2e5; // ζ ≈ 0.2 so the transient dies in 0.1 s
    let (oil, supply, mass) = (OilParams::default(), SupplyParams::default(), 2000.0);
    let c = a.cylinder;
    let (beta, area) = (oil.bulk_modulus, c.area_a);
    let vol = c.volumes(0.0).0;
    let dp = (supply.supply_pressure - supply.return_pressure) / 2.0;
    let kq = a.valve.gain_a() * dp / (dp + a.valve.laminar_transition).sqrt();
    let leak = 2.0 * a.valve.null_leakage + c.external_leakage + 2.0 * c.internal_leakage;
    let analytic = |w: f64| {
        let s = Complex::new(0.0, w);
        let x_xv = 2.0 * kq * beta * area
            / vol
            / (s * ((s * mass + c.viscous_friction) * (s + beta / vol * leak)
                + 2.0 * area * area * beta / vol));
        x_xv * a.valve.frequency_response(w)
    };
    let amp = 1e-3;
    let dt = 5e-5;
    for f in [1.0, 10.0, 30.0, 50.0, 100.0, 200.0] {
        let w = 2.0 * PI * f;
        let mut rig = ActuatorOnMass::try_new(a, supply, oil, mass, 2.5e-5).unwrap();
        let settle = (0.15 / dt) as usize;
        let n = ((2.0f64.max(4.0 * f * 0.05) / f) / dt).round() as usize;
        let mut rows = Vec::with_capacity(4 * n);
        let mut x = Vec::with_capacity(n);
        for k in 0..settle + n {
            let t = k as f64 * dt;
            rig.step(amp * (w * (t + 0.5 * dt)).sin(), dt);
            if k >= settle {
                let te = t + dt;
                rows.extend_from_slice(&[(w * te).sin(), (w * te).cos(), 1.0, te]);
                x.push(rig.position());
            }
        }
        let m = DMatrix::from_row_slice(x.len(), 4, &rows);
        let coef = m.svd(true, true).solve(&DVector::from_vec(x), 1e-14).unwrap();
        let measured = Complex::new(coef[0], coef[1]) / amp;
        let expected = analytic(w);
        let gain_err = measured.norm() / expected.norm() - 1.0;
        let phase_err = (measured / expected).arg().to_degrees();
        eprintln!(
            "{f:5.0} Hz: |X/C| {:.4e} vs {:.4e} ({:+.2} %), phase {:+.2} deg vs analytic",
            measured.norm(),
            expected.norm(),
            100.0 * gain_err,
            phase_err
        );
        assert!(gain_err.abs() < 0.01, "{f} Hz gain");
        assert!(phase_err.abs() < 1.0, "{f} Hz phase");
    }
}

#[test]
fn stiffness_guard_keeps_the_start_at_the_precharge_accurate() {
    // The stiff corner of the gravity balance (docs/plant.md): at the gas pre-charge p_10 (the
    // default start) the first stage's poppet is shut, so the accumulator node holds only its
    // line's oil, C = V_line/β, and equalises with the balance chambers at N_b G/C + β G/V_b
    // ≈ 1.8e4 1/s (|λh| = 9 at h = 500 µs). Source: the same run at 64 sub-steps (h = 15.6 µs,
    // |λh| < 0.3). Without the guard's accumulator term the default step settles 0.7 % high
    // (36932 N against 36682 N after 2 s), the rectified error of an unstable step at the kink.
    let run = |substeps: usize| {
        let mut params = PlantParams::default().ideal();
        params.substeps = substeps;
        let mut plant = MultiTablePlant::try_new(params).unwrap();
        p_loop(&mut plant, &ActVec::zeros(), 20.0, 2000);
        (*plant.truth(0), plant.refinements())
    };
    let ((fast, refined), (reference, _)) = (run(2), run(64));
    let (f, r) = (fast.balance_force.sum(), reference.balance_force.sum());
    eprintln!(
        "balance force {f:.1} vs {r:.1} N, accumulator {:.6e} vs {:.6e} Pa, {refined} refinements",
        fast.accumulator_pressure, reference.accumulator_pressure
    );
    assert!(refined > 0, "the guard must have refined the start");
    assert!((f / r - 1.0).abs() < 1e-3, "{f} vs {r}");
    assert!((fast.accumulator_pressure / reference.accumulator_pressure - 1.0).abs() < 1e-3);
}
