//! The fixed-step integrator: RK4 sub-steps with the stiffness guard that splits a sub-step
//! when the fastest pole demands it.

use super::*;

impl MultiTablePlant {
    /// One sub-step of `h`, split into `m = ceil(λ_max h / RK4_STEP_LIMIT)` RK4 steps, where
    /// `λ_max` is the largest pole magnitude from [`Self::stiffest_pole`] at the sub-step's start:
    /// every step then has `|λ h| <= 2.5`, inside RK4's stability region (its boundary is at least
    /// 2.615 from the origin over the whole left half plane). In normal operation `m = 1`.
    #[inline(always)]
    pub(super) fn substep(&mut self, h: f64) {
        // After `refresh_outputs` the geometry is already frozen at this state.
        if !self.k1_current {
            self.freeze_geometry();
        }
        let m = if self.one_step_is_stable(h) {
            1
        } else {
            ((self.stiffest_pole() * h / RK4_STEP_LIMIT).ceil() as usize).clamp(1, MAX_REFINEMENT)
        };
        self.refinements += m - 1;
        let hm = h / m as f64;
        for j in 0..m {
            if j > 0 {
                self.freeze_geometry();
            }
            self.rk4_step(hm);
        }
    }

    /// Largest pole magnitude (1/s) of the fast, nearly decoupled dynamics at the current state
    /// (geometry frozen): the valve constants ([`valve_pole`]), each chamber's pressure pole
    /// ([`crate::hydraulics::ActuatorKernel::chamber_pole`]), each balance chamber's
    /// `β/V_b (1/R + K_b |x_b| slope + C_e)` (line to the accumulator group and its valve) and
    /// each accumulator node's (`accumulator_pole`, with its chambers).
    /// These dominate the spectrum of the linearised plant; `stiffest_pole_bounds_the_jacobian`
    /// checks that against the eigenvalues of the finite-difference Jacobian.
    pub fn stiffest_pole(&self) -> f64 {
        let bal = &self.model.balance;
        let beta = self.model.bulk_modulus;
        let mut worst = self.model.fixed_pole;
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            let ys = &self.state[base..base + TABLE_STATES];
            let f = &self.frozen[t];
            for i in 0..N_ACT {
                let st = actuator_state(ys, i);
                let pole = table.kernels[i].chamber_pole(
                    &st,
                    f.ext0[i],
                    &table.supply,
                    beta,
                    self.model.stuck[t][i],
                );
                worst = worst.max(pole);
            }
            for j in 0..N_BALANCE {
                let (pb, xb) = (ys[BAL_P + j], ys[BAL_X + j]);
                let vol = self.balance_volume(t, j);
                let land = if xb >= 0.0 {
                    table.supply.supply_pressure - pb
                } else {
                    pb - table.supply.return_pressure
                };
                let d = land.abs() + BALANCE_LAMINAR_TRANSITION;
                let slope = (0.5 * land.abs() + BALANCE_LAMINAR_TRANSITION) / (d * d.sqrt());
                let dq = self.model.balance_line_conductance
                    + table.balance_valve_gain * xb.abs() * slope
                    + bal.external_leakage;
                worst = worst.max(beta / vol * dq);
            }
            worst = worst.max(self.accumulator_pole(t));
        }
        worst
    }

    /// Cheap sufficient condition for [`Self::substep`] taking one RK4 step of `h`:
    /// `stiffest_pole() * h <= RK4_STEP_LIMIT`, shown from upper bounds of every pole that need
    /// no square root or division ([`crate::hydraulics::ActuatorKernel::chamber_pole_within`]; a
    /// balance chamber's land slope is at most `1/sqrt(p_t)` and its volume at least the one at
    /// the frozen extension). `false` means only that the exact poles must be computed.
    #[inline(always)]
    pub(super) fn one_step_is_stable(&self, h: f64) -> bool {
        let limit = RK4_STEP_LIMIT / h;
        let valves_within = self.model.fixed_pole <= limit;
        if !valves_within {
            return false;
        }
        let bal = &self.model.balance;
        let beta = self.model.bulk_modulus;
        let balance_peak_slope = 1.0 / BALANCE_LAMINAR_TRANSITION.sqrt();
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            let ys = &self.state[base..base + TABLE_STATES];
            let f = &self.frozen[t];
            let state: [&[f64; N_ACT]; ACTUATOR_STATES] = std::array::from_fn(|s| {
                ys[act(s, 0)..act(s, 0) + N_ACT]
                    .try_into()
                    .expect("N_ACT-long slice")
            });
            if !table.bank.chamber_poles_within(state, &f.ext0, beta, limit) {
                return false;
            }
            let mut balance_within = true;
            let mut smallest = f64::INFINITY;
            for j in 0..N_BALANCE {
                let xb = ys[BAL_X + j];
                let vol = self.balance_volume(t, j);
                smallest = smallest.min(vol);
                let dq = self.model.balance_line_conductance
                    + table.balance_valve_gain * xb.abs() * balance_peak_slope
                    + bal.external_leakage;
                balance_within &= beta * dq * (1.0 + 1e-9) <= limit * vol;
            }
            // `accumulator_pole(t) <= limit` without its divisions.
            let (g, c) = (self.model.balance_line_conductance, f.accumulator_capacitance);
            let node_within =
                (N_BALANCE as f64 * g * smallest + beta * g * c) * (1.0 + 1e-9) <= limit * c * smallest;
            if !(balance_within & node_within) {
                return false;
            }
        }
        true
    }

    /// Fast pole of table `t`'s accumulator node with its balance chambers, 1/s: the node
    /// `ṗ_acc = Σ_b G (p_b - p_acc)/C(p_acc)` and the chambers `ṗ_b = a_b (p_acc - p_b) + ...`
    /// (`a_b = β G/V_b`) equalise at `g + max_b a_b` at most, `g = N_b G/C` (Gershgorin). Slow
    /// above the pre-charge, where the gas holds oil (C ~ 1e-9 m^3/Pa: g ~ 10 1/s); stiff below
    /// it, where only the line's oil is compressed (C = V_line/β: g = 1.4e4 1/s).
    #[inline(always)]
    fn accumulator_pole(&self, t: usize) -> f64 {
        let m = &self.model;
        let f = &self.frozen[t];
        let g = N_BALANCE as f64 * m.balance_line_conductance / f.accumulator_capacitance;
        let smallest = (0..N_BALANCE)
            .map(|b| self.balance_volume(t, b))
            .fold(f64::INFINITY, f64::min);
        g + m.bulk_modulus * m.balance_line_conductance / smallest
    }

    /// Oil volume of balance chamber `b` of table `t` at the frozen extension of its vertical
    /// actuator (dead volume plus the stroke's share, the extension held to the stroke), m^3.
    #[inline(always)]
    fn balance_volume(&self, t: usize, b: usize) -> f64 {
        let bal = &self.model.balance;
        let i = N_ACT - N_BALANCE + b;
        let s = self.model.tables[t].actuators[i].cylinder.half_stroke;
        bal.dead_volume + bal.area * (s + self.frozen[t].ext0[i].clamp(-s, s))
    }

    /// Number of extra RK4 steps the stiffness guard of [`Self::substep`] has taken since the
    /// plant was built (0 in normal operation; diagnostics and tests).
    pub fn refinements(&self) -> usize {
        self.refinements
    }

    /// Finite-difference Jacobian `∂ẏ/∂y` of the right-hand side at the current state, geometry
    /// frozen at it (central differences, step `1e-6 max(|y_i|, 1e-3)`). For stability analysis.
    /// Rows and columns are in the per-actuator order (`[x_p, x_m, c_f, p_a, p_b]` of actuator
    /// 0, then of actuator 1, ...), whatever the internal state layout.
    pub fn state_jacobian(&mut self) -> nalgebra::DMatrix<f64> {
        self.freeze_geometry();
        let n = self.state.len();
        // `index[c]`: state index of Jacobian row/column c.
        let index: Vec<usize> = (0..n)
            .map(|c| {
                let (t, l) = (c / TABLE_STATES, c % TABLE_STATES);
                if c < self.model.tables.len() * TABLE_STATES && (ACT..BAL_P).contains(&l) {
                    let (i, s) = ((l - ACT) / ACTUATOR_STATES, (l - ACT) % ACTUATOR_STATES);
                    t * TABLE_STATES + act(s, i)
                } else {
                    c
                }
            })
            .collect();
        let mut jac = nalgebra::DMatrix::zeros(n, n);
        let mut y = self.state.clone();
        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
        for (col, &i) in index.iter().enumerate() {
            let d = 1e-6 * y[i].abs().max(1e-3);
            let y0 = y[i];
            y[i] = y0 + d;
            eval(
                &self.model,
                &self.frozen,
                &y,
                &mut plus,
                &mut self.outputs,
                &mut self.link_wrench,
            );
            y[i] = y0 - d;
            eval(
                &self.model,
                &self.frozen,
                &y,
                &mut minus,
                &mut self.outputs,
                &mut self.link_wrench,
            );
            y[i] = y0;
            for (row, &r) in index.iter().enumerate() {
                jac[(row, col)] = (plus[r] - minus[r]) / (2.0 * d);
            }
        }
        self.refresh_outputs();
        jac
    }

    #[inline(always)]
    pub(super) fn rk4_step(&mut self, h: f64) {
        // Stage 1 at the state `refresh_outputs` evaluated: only the command rates are new.
        let k1_current = std::mem::replace(&mut self.k1_current, false);
        if k1_current {
            self.update_command_rates();
        }
        let [k1, k2, k3, k4] = &mut self.k;
        let y = &self.state;
        let stage = &mut self.stage;
        if !k1_current {
            eval(
                &self.model,
                &self.frozen,
                y,
                k1,
                &mut self.outputs,
                &mut self.link_wrench,
            );
        }
        axpy(stage, y, 0.5 * h, k1);
        eval(
            &self.model,
            &self.frozen,
            stage,
            k2,
            &mut self.outputs,
            &mut self.link_wrench,
        );
        axpy(stage, y, 0.5 * h, k2);
        eval(
            &self.model,
            &self.frozen,
            stage,
            k3,
            &mut self.outputs,
            &mut self.link_wrench,
        );
        axpy(stage, y, h, k3);
        eval(
            &self.model,
            &self.frozen,
            stage,
            k4,
            &mut self.outputs,
            &mut self.link_wrench,
        );
        let y = &mut self.state;
        let w = h / 6.0;
        for ((((yi, a), b), c), d) in y
            .iter_mut()
            .zip(k1.iter())
            .zip(k2.iter())
            .zip(k3.iter())
            .zip(k4.iter())
        {
            *yi += w * (a + 2.0 * b + 2.0 * c + d);
        }
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            // As `ActuatorParams::clamp_state`, on the structure-of-arrays layout.
            let (cav, relief) = (table.supply.cavitation_pressure, table.supply.relief_pressure);
            for i in 0..N_ACT {
                let xm = &mut y[base + act(1, i)];
                *xm = xm.clamp(-1.0, 1.0);
                for s in [3, 4] {
                    let p = &mut y[base + act(s, i)];
                    *p = p.clamp(cav, relief);
                }
            }
            for j in 0..N_BALANCE {
                let p = &mut y[base + BAL_P + j];
                *p = p.clamp(table.supply.cavitation_pressure, table.supply.relief_pressure);
                let x = &mut y[base + BAL_X + j];
                *x = x.clamp(-1.0, 1.0);
            }
        }
    }
}

/// Step-size limit `|λ h|` of the stiffness guard (RK4's region reaches 2.615 in every
/// left-half-plane direction).
pub(super) const RK4_STEP_LIMIT: f64 = 2.5;
/// At most this many RK4 steps per sub-step.
pub(super) const MAX_REFINEMENT: usize = 64;

/// Largest state-independent pole magnitude of the plant: every valve ([`valve_pole`]) and the
/// balance-valve spools `1/τ_b`, 1/s.
pub(super) fn fixed_pole(tables: &[TableModel], balance: &BalanceParams) -> f64 {
    tables
        .iter()
        .flat_map(|t| t.actuators.iter())
        .map(|a| valve_pole(&a.valve))
        .fold(1.0 / balance.valve_time_constant, f64::max)
}

/// Largest pole magnitude of a valve's own linear dynamics, 1/s: the command-rate filter
/// `1/τ_f`, the pilot `1/τ_p` (the loop is open while the pilot saturates) and the roots of the
/// spool loop `τ_p s² + (1 + ω_i K_v) s + ω_i K_d` (module documentation of `valve`).
pub(super) fn valve_pole(v: &crate::hydraulics::ValveParams) -> f64 {
    let t = &v.tuning;
    let (a, b, c) = (
        v.pilot_time_constant,
        1.0 + v.main_spool_rate * t.velocity_gain,
        v.main_spool_rate * t.displacement_gain,
    );
    let disc = b * b - 4.0 * a * c;
    let spool_loop = if disc < 0.0 {
        (c / a).sqrt()
    } else {
        (b + disc.sqrt()) / (2.0 * a)
    };
    spool_loop
        .max(1.0 / v.pilot_time_constant)
        .max(1.0 / v.command_filter_time_constant)
}

/// `out = y + a k` elementwise (an RK4 stage), as one vectorisable loop.
#[inline]
pub(super) fn axpy(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) {
    for ((o, yi), ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + a * ki;
    }
}
