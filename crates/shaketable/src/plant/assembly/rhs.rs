//! The right-hand side of the whole assembly: specimens and their links, legs, actuators,
//! balance chambers, accumulator group and rigid-body accelerations (baseline and AVX2 builds).

use super::*;

/// Laminar transition of the balance valve's lands, Pa (as the main valves' default).
pub(super) const BALANCE_LAMINAR_TRANSITION: f64 = 0.3e6;

/// Right-hand side of the whole assembly ([`eval_body`]), in its AVX2 build when the CPU has it.
pub(super) fn eval(
    model: &Model,
    frozen: &[Frozen],
    y: &[f64],
    dy: &mut [f64],
    outputs: &mut [TableOutputs],
    link_wrench: &mut [[f64; 6]],
) {
    #[cfg(target_arch = "x86_64")]
    if model.avx2 {
        // SAFETY: `model.avx2` is true only if `is_x86_feature_detected!("avx2")` said so.
        unsafe { eval_avx2(model, frozen, y, dy, outputs, link_wrench) };
        return;
    }
    eval_body(model, frozen, y, dy, outputs, link_wrench);
}

/// [`eval_body`] compiled with AVX2 (4 actuator lanes per instruction). No FMA: the
/// operations are those of the baseline build, so the results are bitwise equal.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn eval_avx2(
    model: &Model,
    frozen: &[Frozen],
    y: &[f64],
    dy: &mut [f64],
    outputs: &mut [TableOutputs],
    link_wrench: &mut [[f64; 6]],
) {
    eval_body(model, frozen, y, dy, outputs, link_wrench);
}

/// Right-hand side of the whole assembly: specimens and their links, then per table the leg
/// motions, the actuators ([`ActuatorBank::rates`]), the balance chambers, the accumulator
/// group and the rigid-body accelerations.
#[inline(always)]
pub(super) fn eval_body(
    model: &Model,
    frozen: &[Frozen],
    y: &[f64],
    dy: &mut [f64],
    outputs: &mut [TableOutputs],
    link_wrench: &mut [[f64; 6]],
) {
    let n_tables = model.tables.len();
    for w in link_wrench.iter_mut() {
        *w = [0.0; 6];
    }
    // Specimens and their links.
    for (k, s) in model.specimens.iter().enumerate() {
        let o = n_tables * TABLE_STATES + k * SPECIMEN_STATES;
        let ps = Vector3::new(y[o], y[o + 1], y[o + 2]);
        let ths = Vector3::new(y[o + 3], y[o + 4], y[o + 5]);
        let vs = Vector3::new(y[o + 6], y[o + 7], y[o + 8]);
        let ws = Vector3::new(y[o + 9], y[o + 10], y[o + 11]);
        let mut force = Vector3::new(0.0, 0.0, -s.mass * G);
        let mut moment = Vector3::zeros();
        for l in &s.links {
            let b = l.table * TABLE_STATES;
            let pt = Vector3::new(y[b], y[b + 1], y[b + 2]);
            let tht = Vector3::new(y[b + 3], y[b + 4], y[b + 5]);
            let vt = Vector3::new(y[b + 6], y[b + 7], y[b + 8]);
            let wt = Vector3::new(y[b + 9], y[b + 10], y[b + 11]);
            let d = (ps + ths.cross(&l.r_s)) - (pt + tht.cross(&l.r_t));
            let dd = (vs + ws.cross(&l.r_s)) - (vt + wt.cross(&l.r_t));
            let f = l.f0 - d * s.k_t - dd * s.c_t;
            let tau = l.tau0 - (ths - tht) * s.k_r - (ws - wt) * s.c_r;
            force += f;
            moment += l.r_s.cross(&f) + tau;
            let mt = l.r_t.cross(&(-f)) - tau;
            let w = &mut link_wrench[l.table];
            for a in 0..3 {
                w[a] -= f[a];
                w[3 + a] += mt[a];
            }
        }
        dy[o..o + 6].copy_from_slice(&y[o + 6..o + 12]);
        for a in 0..3 {
            dy[o + 6 + a] = force[a] / s.mass;
            dy[o + 9 + a] = moment[a] * s.inertia_inv[a];
        }
    }
    let bal = &model.balance;
    let beta = model.bulk_modulus;
    for (t, table) in model.tables.iter().enumerate() {
        let base = t * TABLE_STATES;
        let ys: &[f64; TABLE_STATES] = y[base..base + TABLE_STATES]
            .try_into()
            .expect("TABLE_STATES-long slice");
        let dys: &mut [f64; TABLE_STATES] = (&mut dy[base..base + TABLE_STATES])
            .try_into()
            .expect("TABLE_STATES-long slice");
        let f = &frozen[t];
        let mut dq = [0.0; 6];
        let mut qd = [0.0; 6];
        for k in 0..6 {
            dq[k] = ys[Q + k] - f.q0[k];
            qd[k] = ys[QD + k];
        }
        let mut wrench = link_wrench[t];
        let weight = Vector3::new(0.0, 0.0, -table.body.mass * G);
        let gm = f.gravity_arm.cross(&weight);
        wrench[2] += weight.z;
        for a in 0..3 {
            wrench[3 + a] += gm[a];
        }
        let cmd = &model.commands[t];
        let out = &mut outputs[t];
        // Leg extensions (first order in the pose change, module documentation) and velocities.
        let j = &f.jac;
        let mut ext = [0.0; N_ACT];
        let mut vel = [0.0; N_ACT];
        for i in 0..N_ACT {
            ext[i] = f.ext0[i]
                + j[0][i] * dq[0]
                + j[1][i] * dq[1]
                + j[2][i] * dq[2]
                + j[3][i] * dq[3]
                + j[4][i] * dq[4]
                + j[5][i] * dq[5];
            vel[i] = j[0][i] * qd[0]
                + j[1][i] * qd[1]
                + j[2][i] * qd[2]
                + j[3][i] * qd[3]
                + j[4][i] * qd[4]
                + j[5][i] * qd[5];
        }
        let state: [&[f64; N_ACT]; ACTUATOR_STATES] = std::array::from_fn(|s| {
            ys[act(s, 0)..act(s, 0) + N_ACT]
                .try_into()
                .expect("N_ACT-long slice")
        });
        let command: [f64; N_ACT] = std::array::from_fn(|i| cmd.valve[i]);
        let mut rates = BankRates::default();
        table
            .bank
            .rates(state, &command, [&ext, &vel], &table.supply, beta, &mut rates);
        for (s, d) in rates.d_state.iter().enumerate() {
            dys[act(s, 0)..act(s, 0) + N_ACT].copy_from_slice(d);
        }
        let mut line_force = rates.output_force;
        // Balance chambers under Z1..Z4 (actuators 4..8): line to the accumulator group and a
        // 3-way valve (opening > 0 connects supply, < 0 return; only one land is open).
        let p_acc = ys[ACC];
        let (sp, sr) = (table.supply.supply_pressure, table.supply.return_pressure);
        let pt = BALANCE_LAMINAR_TRANSITION;
        let mut q_line = [0.0; N_BALANCE];
        for b in 0..N_BALANCE {
            let i = N_ACT - N_BALANCE + b;
            let pb = ys[BAL_P + b];
            let xb = ys[BAL_X + b];
            let hs = table.actuators[i].cylinder.half_stroke;
            let vol = bal.dead_volume + bal.area * (hs + clamp_select(ext[i], -hs, hs));
            q_line[b] = (p_acc - pb) * model.balance_line_conductance;
            let land = if xb > 0.0 { sp - pb } else { pb - sr };
            let q_open = table.balance_valve_gain * xb * regularised_sqrt(land, pt);
            let q_valve = if xb != 0.0 { q_open } else { 0.0 };
            let mut dpb = beta / vol * (q_line[b] + q_valve - bal.area * vel[i] - bal.external_leakage * pb);
            if (pb <= table.supply.cavitation_pressure) & (dpb < 0.0) {
                dpb = 0.0;
            }
            dys[BAL_P + b] = dpb;
            dys[BAL_X + b] =
                (cmd.balance_valve[b].clamp(-1.0, 1.0) - xb) * model.inv_balance_valve_time_constant;
            let fb = pb * bal.area;
            out.balance_force[b] = fb;
            line_force[i] += fb;
        }
        let mut q_line_total = 0.0;
        for q in q_line {
            q_line_total += q;
        }
        for i in 0..N_ACT {
            out.extension[i] = ext[i];
            out.piston_force[i] = rates.pressure_force[i];
            for (k, w) in wrench.iter_mut().enumerate() {
                *w += line_force[i] * j[k][i];
            }
        }
        dys[ACC] = -q_line_total / model.accumulator.capacitance_near(p_acc.max(1.0), &f.gas);
        let w = nalgebra::Vector6::from_column_slice(&wrench);
        let acc = table.mass_inv * w;
        for k in 0..6 {
            dys[Q + k] = qd[k];
            dys[QD + k] = acc[k];
        }
        out.acceleration = acc;
    }
}
