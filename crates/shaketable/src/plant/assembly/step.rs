//! One controller period: the commands through the D/A, the RK4 sub-steps, the true state and
//! the sensors.

use super::*;

impl MultiTablePlant {
    pub(super) fn freeze_geometry(&mut self) {
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            let q = DofVec::from_column_slice(&self.state[base + Q..base + Q + 6]);
            let rot = pose_rotation(&q);
            let p = Vector3::new(q[0], q[1], q[2]);
            let f = &mut self.frozen[t];
            for i in 0..N_ACT {
                let r = rot * table.geometry.table_hinge[i];
                let line = r + p - table.geometry.base_hinge[i];
                let len = line.norm();
                let dir = line / len;
                let arm = r.cross(&dir);
                for k in 0..3 {
                    f.jac[k][i] = dir[k];
                    f.jac[3 + k][i] = arm[k];
                }
                f.ext0[i] = len - table.rest_length[i];
            }
            f.q0 = q;
            f.gravity_arm = rot * table.body.com;
            let p_acc = self.state[base + ACC].max(1.0);
            f.gas = self.model.accumulator.gas_point(p_acc);
            f.accumulator_capacitance = self.model.accumulator.capacitance_near(p_acc, &f.gas);
        }
    }

    #[inline(always)]
    pub(super) fn refresh_outputs(&mut self) {
        self.freeze_geometry();
        eval(
            &self.model,
            &self.frozen,
            &self.state,
            &mut self.k[0],
            &mut self.outputs,
            &mut self.link_wrench,
        );
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            let s = &self.state[base..base + TABLE_STATES];
            let out = &self.outputs[t];
            let tr = &mut self.truth[t];
            tr.pose = DofVec::from_column_slice(&s[Q..Q + 6]);
            tr.velocity = DofVec::from_column_slice(&s[QD..QD + 6]);
            tr.acceleration = out.acceleration;
            tr.extension = out.extension;
            tr.piston_force = out.piston_force;
            tr.balance_force = out.balance_force;
            for i in 0..N_ACT {
                tr.spool[i] = s[act(1, i)];
                tr.pressure_a[i] = s[act(3, i)];
                tr.pressure_b[i] = s[act(4, i)];
            }
            for j in 0..N_BALANCE {
                tr.balance_pressure[j] = s[BAL_P + j];
            }
            tr.accumulator_pressure = s[ACC];
            let _ = table;
        }
        self.k1_current = true;
    }

    /// Complete `k[0]` (the right-hand side at `state`, [`Self::k1_current`]) for the current
    /// commands: the only rates that depend on them are each valve's `ẋ_p` and `ċ_f`
    /// ([`ActuatorBank::command_rates`]) and each balance valve's `ẋ_b = (sat(c_b) - x_b)/τ_b`,
    /// recomputed here with the operations of [`eval`], so `k[0]` is bitwise what [`eval`] would
    /// give at this state.
    #[inline(always)]
    pub(super) fn update_command_rates(&mut self) {
        let k1 = &mut self.k[0];
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            let cmd = &self.model.commands[t];
            let ys: &[f64; TABLE_STATES] = self.state[base..base + TABLE_STATES]
                .try_into()
                .expect("TABLE_STATES-long slice");
            let state: [&[f64; N_ACT]; ACTUATOR_STATES] = std::array::from_fn(|s| {
                ys[act(s, 0)..act(s, 0) + N_ACT]
                    .try_into()
                    .expect("N_ACT-long slice")
            });
            let command: [f64; N_ACT] = std::array::from_fn(|i| cmd.valve[i]);
            let (mut d_pilot, mut d_filter) = ([0.0; N_ACT], [0.0; N_ACT]);
            table
                .bank
                .command_rates(state, &command, &mut d_pilot, &mut d_filter);
            let dys = &mut k1[base..base + TABLE_STATES];
            dys[act(0, 0)..act(0, 0) + N_ACT].copy_from_slice(&d_pilot);
            dys[act(2, 0)..act(2, 0) + N_ACT].copy_from_slice(&d_filter);
            for b in 0..N_BALANCE {
                dys[BAL_X + b] = (cmd.balance_valve[b].clamp(-1.0, 1.0) - ys[BAL_X + b])
                    * self.model.inv_balance_valve_time_constant;
            }
        }
    }

    #[inline(always)]
    fn measure(&mut self, t: usize, m: &mut TableMeasurement) {
        let sensors = &self.params.sensors;
        let (lvdt, accel, pressure, balance) = (
            sensors.lvdt,
            sensors.accel,
            sensors.pressure,
            sensors.balance_pressure,
        );
        let (q_lvdt, q_accel, q_pressure, q_balance) = (
            lvdt.quantum(),
            accel.quantum(),
            pressure.quantum(),
            balance.quantum(),
        );
        let table = &self.model.tables[t];
        let tr = &self.truth[t];
        let f = &self.frozen[t];
        let rng = &mut self.noise;
        for i in 0..N_ACT {
            let a_line: f64 = (0..6).map(|k| f.jac[k][i] * tr.acceleration[k]).sum();
            m.lvdt[i] = lvdt.sample_with_quantum(tr.extension[i], table.lvdt_offset[i], q_lvdt, rng);
            m.accel[i] = accel.sample_with_quantum(a_line, table.accel_offset[i], q_accel, rng);
            m.pressure_a[i] =
                pressure.sample_with_quantum(tr.pressure_a[i], table.pa_offset[i], q_pressure, rng);
            m.pressure_b[i] =
                pressure.sample_with_quantum(tr.pressure_b[i], table.pb_offset[i], q_pressure, rng);
        }
        for j in 0..N_BALANCE {
            m.balance_pressure[j] =
                balance.sample_with_quantum(tr.balance_pressure[j], table.balance_offset[j], q_balance, rng);
        }
    }
}

impl crate::Plant for MultiTablePlant {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = PlantError;

    fn num_tables(&self) -> usize {
        self.model.tables.len()
    }

    fn period(&self) -> f64 {
        self.params.period
    }

    fn step(
        &mut self,
        commands: &[TableCommand],
        measurements: &mut [TableMeasurement],
    ) -> Result<(), PlantError> {
        #[cfg(target_arch = "x86_64")]
        if self.model.avx2 {
            // SAFETY: `model.avx2` is true only if `is_x86_feature_detected!("avx2")` said so.
            return unsafe { self.step_avx2(commands, measurements) };
        }
        self.step_body(commands, measurements)
    }
}

impl MultiTablePlant {
    /// [`Self::step_body`] compiled with AVX2 (the RK4 stage updates, geometry and sensors
    /// vectorise 4-wide; no FMA, so bitwise the baseline results).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(
        &mut self,
        commands: &[TableCommand],
        measurements: &mut [TableMeasurement],
    ) -> Result<(), PlantError> {
        self.step_body(commands, measurements)
    }

    /// One controller period ([`crate::Plant::step`]).
    #[inline(always)]
    fn step_body(
        &mut self,
        commands: &[TableCommand],
        measurements: &mut [TableMeasurement],
    ) -> Result<(), PlantError> {
        let n = self.model.tables.len();
        if commands.len() != n {
            return Err(PlantError::WrongTableCount {
                expected: n,
                got: commands.len(),
            });
        }
        if measurements.len() != n {
            return Err(PlantError::WrongTableCount {
                expected: n,
                got: measurements.len(),
            });
        }
        let dac = self.params.sensors.dac;
        let q_dac = dac.quantum();
        for (t, c) in commands.iter().enumerate() {
            if !c.is_finite() {
                return Err(PlantError::NonFiniteCommand { table: t });
            }
            let table = &self.model.tables[t];
            let eff = &mut self.model.commands[t];
            for i in 0..N_ACT {
                eff.valve[i] =
                    dac.sample_with_quantum(c.valve[i], table.dac_offset[i], q_dac, &mut self.noise);
            }
            for j in 0..N_BALANCE {
                eff.balance_valve[j] = dac.sample_with_quantum(
                    c.balance_valve[j],
                    table.dac_offset[N_ACT + j],
                    q_dac,
                    &mut self.noise,
                );
            }
        }
        let h = self.params.substep();
        for _ in 0..self.params.substeps {
            self.substep(h);
        }
        self.time += self.params.period;
        for t in 0..n {
            let base = t * TABLE_STATES;
            // Without early exit (vectorises); the same answer as `any(!is_finite)`.
            let finite = self.state[base..base + TABLE_STATES]
                .iter()
                .fold(true, |all, v| all & v.is_finite());
            if !finite {
                return Err(PlantError::Diverged {
                    table: t,
                    time: self.time,
                });
            }
        }
        self.refresh_outputs();
        for (t, m) in measurements.iter_mut().enumerate() {
            self.measure(t, m);
        }
        Ok(())
    }
}
