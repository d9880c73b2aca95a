//! Validation of the assembled plant against closed forms (run with `cargo test -p shaketable --lib plant::`).

use super::*;
use crate::Plant;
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
