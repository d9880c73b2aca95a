//! The assembly: N tables, M specimens, fixed-step RK4 sub-stepped inside the controller period.
//!
//! ```text
//!  TableCommand[t] ─► D/A (offset, 16 bit) ─► 8 valves ─► chambers ─► forces along the actual
//!  hinge lines ─► 6-DOF table t ◄─► spring-damper links ◄─► specimen body(s) ◄─► other tables
//!                  ▲ balance chambers (accumulator group + balance valves) on Z1..Z4
//!  sensors (LVDT, accel, pressures; offset, noise, 16 bit) ─► TableMeasurement[t]
//! ```
//!
//! State layout per table (61 values): pose q (6), velocity q̇ (6), the actuator states by kind
//! (structure of arrays: 8 `x_p`, 8 `x_m`, 8 `c_f`, 8 `p_a`, 8 `p_b`, so the right-hand side
//! evaluates the 8 actuators in SIMD lanes, [`ActuatorBank`]), 4 balance pressures, 4
//! balance-valve spools, accumulator pressure; then 12 per specimen (position, rotation,
//! velocity, angular velocity).
//!
//! Speed (docs/plant.md, "Speed"): on x86-64 CPUs with AVX2 (detected at run time) the
//! right-hand side is compiled a second time with AVX2 enabled; no operation is fused or
//! reordered, so both versions give bitwise the same results (tested).
//!
//! Geometry is evaluated exactly at the start of every sub-step (rotation, hinge positions,
//! line directions and leg lengths) and held for the four RK4 stages, in which leg extensions
//! are advanced to first order `l = l_0 + J (q - q_0)`: the error is `O(|Δq|²/L)` ≈ 1e-8 m per
//! sub-step at 1 m/s, and it saves three rotation evaluations per sub-step.

use nalgebra::{Matrix6, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::balance::BalanceParams;
use super::body::RigidMass;
use super::params::PlantParams;
use super::spreads::SpreadSampler;
use crate::hydraulics::cylinder::clamp_select;
use crate::hydraulics::orifice::{land_gain, regularised_sqrt};
use crate::hydraulics::{
    ACTUATOR_STATES, AccumulatorCurve, ActuatorBank, ActuatorKernel, ActuatorParams, BankRates, GasPoint,
    ParamError, SimulatedValveBench, SupplyParams, ValveTuning,
};
use crate::io::{TableCommand, TableMeasurement};
use crate::kinematics::{DofMatrices, TableGeometry, pose_rotation};
use crate::types::{ActVec, BalanceVec, DofVec, N_ACT, N_BALANCE};
use crate::units::G;

mod integrator;
mod layout;
mod rhs;

use crate::cpu::avx2_detected;
use integrator::fixed_pole;
pub use layout::TABLE_STATES;
use layout::*;
use rhs::{BALANCE_LAMINAR_TRANSITION, eval};

/// Errors of the simulated plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Parameters rejected.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// `commands` / `measurements` slices do not have one entry per table.
    #[error("expected {expected} per-table entries, got {got}")]
    WrongTableCount {
        /// Number of tables.
        expected: usize,
        /// Length passed in.
        got: usize,
    },
    /// A command contained NaN or infinity.
    #[error("non-finite command for table {table}")]
    NonFiniteCommand {
        /// Table index.
        table: usize,
    },
    /// The state became non-finite (should not happen with valid parameters).
    #[error("simulation diverged on table {table} at t = {time} s")]
    Diverged {
        /// Table index.
        table: usize,
        /// Simulated time.
        time: f64,
    },
    /// A table index past the plant's tables.
    #[error("table {table} does not exist (the plant has {tables})")]
    NoSuchTable {
        /// Table index asked for.
        table: usize,
        /// Number of tables.
        tables: usize,
    },
    /// Index out of range in a fault/tuning call.
    #[error("no table {table} / actuator {actuator}")]
    BadIndex {
        /// Table index.
        table: usize,
        /// Actuator index.
        actuator: usize,
    },
}

/// True (noise-free) state of one table at the end of the last period, for metrics and logs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TableTruth {
    /// DOF pose `[x, y, z, rx, ry, rz]`, m / rad.
    pub pose: DofVec,
    /// DOF velocity.
    pub velocity: DofVec,
    /// DOF acceleration.
    pub acceleration: DofVec,
    /// Exact leg extension of each actuator from mid stroke, m.
    pub extension: ActVec,
    /// Piston force from the chamber pressures `p_a A_a - p_b A_b`, N (the paper's "output force").
    pub piston_force: ActVec,
    /// Gravity-balance force on Z1..Z4, N.
    pub balance_force: BalanceVec,
    /// Main-spool position of each valve, normalised.
    pub spool: ActVec,
    /// Chamber A pressures, Pa.
    pub pressure_a: ActVec,
    /// Chamber B pressures, Pa.
    pub pressure_b: ActVec,
    /// Balance-chamber pressures, Pa.
    pub balance_pressure: BalanceVec,
    /// Accumulator-group pressure, Pa.
    pub accumulator_pressure: f64,
}

/// Realised (spread-applied) model of one table.
#[derive(Debug, Clone)]
struct TableModel {
    actuators: [ActuatorParams; N_ACT],
    /// `actuators` precomputed for the right-hand side (rebuilt when a tuning changes).
    kernels: [ActuatorKernel; N_ACT],
    /// `kernels` as structure of arrays, with the stuck-valve faults, for [`eval`].
    bank: ActuatorBank<N_ACT>,
    geometry: TableGeometry,
    rest_length: [f64; N_ACT],
    body: RigidMass,
    mass_inv: Matrix6<f64>,
    supply: SupplyParams,
    balance_valve_gain: f64,
    initial_balance_pressure: f64,
    dac_offset: [f64; N_ACT + N_BALANCE],
    lvdt_offset: [f64; N_ACT],
    accel_offset: [f64; N_ACT],
    pa_offset: [f64; N_ACT],
    pb_offset: [f64; N_ACT],
    balance_offset: [f64; N_BALANCE],
}

/// Geometry frozen over one sub-step.
#[derive(Debug, Clone, Copy, Default)]
struct Frozen {
    /// Rows of the leg Jacobian by DOF (structure of arrays): `jac[k][i]` is component k of
    /// `[u, r x u]` (line direction, moment arm) of actuator i, so `l̇_i = Σ_k jac[k][i] q̇_k`.
    jac: [[f64; N_ACT]; 6],
    ext0: [f64; N_ACT],
    q0: DofVec,
    gravity_arm: Vector3<f64>,
    /// The accumulator group's gas term at the frozen state's pressure.
    gas: GasPoint,
    /// The accumulator group's capacitance there, m^3/Pa (for the stiffness guard).
    accumulator_capacitance: f64,
}

#[derive(Debug, Clone, Copy)]
struct Link {
    table: usize,
    r_t: Vector3<f64>,
    r_s: Vector3<f64>,
    f0: Vector3<f64>,
    tau0: Vector3<f64>,
}

#[derive(Debug, Clone)]
struct SpecimenModel {
    mass: f64,
    inertia_inv: Vector3<f64>,
    links: [Link; 2],
    k_t: f64,
    c_t: f64,
    k_r: f64,
    c_r: f64,
}

/// Per-table quantities computed with the derivatives (read after the last evaluation).
#[derive(Debug, Clone, Copy, Default)]
struct TableOutputs {
    acceleration: DofVec,
    extension: ActVec,
    piston_force: ActVec,
    balance_force: BalanceVec,
}

/// Everything the right-hand side reads.
#[derive(Debug, Clone)]
struct Model {
    tables: Vec<TableModel>,
    specimens: Vec<SpecimenModel>,
    bulk_modulus: f64,
    balance: BalanceParams,
    accumulator: AccumulatorCurve,
    /// `1 / balance.line_resistance`, m^3/(s·Pa).
    balance_line_conductance: f64,
    /// `1 / balance.valve_time_constant`, 1/s.
    inv_balance_valve_time_constant: f64,
    /// Largest state-independent pole magnitude (valves, balance valves), 1/s.
    fixed_pole: f64,
    commands: Vec<TableCommand>,
    stuck: Vec<[Option<f64>; N_ACT]>,
    /// Evaluate the right-hand side with the AVX2 build of [`eval`] (set only if the CPU has it).
    avx2: bool,
}

/// The simulated multi-table electro-hydraulic plant.
#[derive(Debug, Clone)]
pub struct MultiTablePlant {
    params: PlantParams,
    model: Model,
    dof: DofMatrices,
    state: Vec<f64>,
    initial_state: Vec<f64>,
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
    frozen: Vec<Frozen>,
    outputs: Vec<TableOutputs>,
    link_wrench: Vec<[f64; 6]>,
    truth: Vec<TableTruth>,
    noise: ChaCha8Rng,
    time: f64,
    refinements: usize,
    /// `k[0]` holds the right-hand side at `state` with the geometry frozen there (`frozen`),
    /// evaluated by [`Self::refresh_outputs`] under the commands of that time. The next
    /// sub-step's first RK4 stage is the right-hand side at that same state: it keeps `k[0]`
    /// and recomputes only the command-dependent rates ([`Self::update_command_rates`]).
    /// Cleared whenever the state or the model changes.
    k1_current: bool,
}

impl MultiTablePlant {
    /// Build and validate.
    pub fn try_new(params: PlantParams) -> Result<Self, PlantError> {
        params.validate()?;
        let n = params.num_tables;
        let mut sampler = SpreadSampler::new(params.seed);
        let spreads = params.spreads;
        let sensors = params.sensors;
        let geometry = TableGeometry::from_layout(&params.table.layout);
        let rest_length: [f64; N_ACT] =
            std::array::from_fn(|i| (geometry.table_hinge[i] - geometry.base_hinge[i]).norm());
        let mut tables = Vec::with_capacity(n);
        for _ in 0..n {
            let factors = sampler.table_factors(&spreads);
            let actuators: [ActuatorParams; N_ACT] = std::array::from_fn(|i| {
                let mut a = if i < 4 { params.horizontal } else { params.vertical };
                sampler.perturb_actuator(&mut a, &spreads, factors);
                a
            });
            let mut table = params.table;
            if table.payload.mass > 0.0 {
                table.payload.com += sampler.planar_offset(spreads.payload_eccentricity);
            }
            let body = table.body();
            let mass_inv = body.mass_matrix().try_inverse().ok_or_else(|| ParamError {
                field: "table.platform.inertia".into(),
                value: 0.0,
                reason: "mass matrix is singular",
            })?;
            let dac_offset = std::array::from_fn(|_| sampler.offset(spreads.da_offset));
            let lvdt_offset = std::array::from_fn(|_| sampler.offset(sensors.lvdt.offset_rms));
            let accel_offset = std::array::from_fn(|_| sampler.offset(sensors.accel.offset_rms));
            let pa_offset = std::array::from_fn(|_| sampler.offset(sensors.pressure.offset_rms));
            let pb_offset = std::array::from_fn(|_| sampler.offset(sensors.pressure.offset_rms));
            let balance_offset = std::array::from_fn(|_| sampler.offset(sensors.balance_pressure.offset_rms));
            tables.push(TableModel {
                actuators,
                kernels: actuators.map(|a| ActuatorKernel::new(&a)),
                bank: ActuatorBank::new(&actuators.map(|a| ActuatorKernel::new(&a))),
                geometry: geometry.clone(),
                rest_length,
                body,
                mass_inv,
                supply: params.supply,
                balance_valve_gain: land_gain(params.balance.valve_rated_flow, 7e6),
                initial_balance_pressure: 0.0,
                dac_offset,
                lvdt_offset,
                accel_offset,
                pa_offset,
                pb_offset,
                balance_offset,
            });
        }
        // Specimens and their static preloads.
        let origin = |t: usize| {
            Vector3::new(
                (t as f64 - (n as f64 - 1.0) / 2.0) * params.table_spacing,
                0.0,
                0.0,
            )
        };
        let top = Vector3::new(0.0, 0.0, params.table.top_height);
        let mut table_load = vec![0.0; n];
        let mut specimens = Vec::with_capacity(params.specimens.len());
        for s in &params.specimens {
            let body = s.body_about_plate_base();
            let centre = (origin(s.table_a) + origin(s.table_b)) / 2.0 + top;
            let com_world = centre + body.com;
            let r_sa = origin(s.table_a) + top - com_world;
            let r_sb = origin(s.table_b) + top - com_world;
            let w = body.mass * G;
            // Lever rule along the line joining the attachments: f_a + f_b = W, f_a r_a + f_b r_b = 0.
            let axis = (r_sb - r_sa).normalize();
            let (la, lb) = (r_sa.dot(&axis), r_sb.dot(&axis));
            let f_a = w * lb / (lb - la);
            let f_b = w - f_a;
            let f0a = Vector3::new(0.0, 0.0, f_a);
            let f0b = Vector3::new(0.0, 0.0, f_b);
            let residual = r_sa.cross(&f0a) + r_sb.cross(&f0b);
            let tau0 = -residual / 2.0;
            table_load[s.table_a] += f_a;
            table_load[s.table_b] += f_b;
            specimens.push(SpecimenModel {
                mass: body.mass,
                inertia_inv: body.inertia.map(|i| 1.0 / i.max(1e-9)),
                links: [
                    Link {
                        table: s.table_a,
                        r_t: top,
                        r_s: r_sa,
                        f0: f0a,
                        tau0,
                    },
                    Link {
                        table: s.table_b,
                        r_t: top,
                        r_s: r_sb,
                        f0: f0b,
                        tau0,
                    },
                ],
                k_t: s.link_stiffness,
                c_t: s.link_damping,
                k_r: s.link_rotational_stiffness,
                c_r: s.link_rotational_damping,
            });
        }
        for (t, table) in tables.iter_mut().enumerate() {
            let weight = table.body.mass * G + table_load[t];
            table.initial_balance_pressure = weight / (N_BALANCE as f64 * params.balance.area);
        }
        let total = n * TABLE_STATES + specimens.len() * SPECIMEN_STATES;
        let model = Model {
            specimens,
            bulk_modulus: params.oil.bulk_modulus,
            balance: params.balance,
            accumulator: AccumulatorCurve::new(&params.balance.accumulators, params.oil.bulk_modulus),
            balance_line_conductance: 1.0 / params.balance.line_resistance,
            inv_balance_valve_time_constant: 1.0 / params.balance.valve_time_constant,
            fixed_pole: fixed_pole(&tables, &params.balance),
            commands: vec![TableCommand::default(); n],
            stuck: vec![[None; N_ACT]; n],
            avx2: avx2_detected(),
            tables,
        };
        let mut plant = Self {
            dof: DofMatrices::from_geometry(&geometry),
            model,
            state: vec![0.0; total],
            initial_state: vec![0.0; total],
            k: std::array::from_fn(|_| vec![0.0; total]),
            stage: vec![0.0; total],
            frozen: vec![Frozen::default(); n],
            outputs: vec![TableOutputs::default(); n],
            link_wrench: vec![[0.0; 6]; n],
            truth: vec![TableTruth::default(); n],
            noise: ChaCha8Rng::seed_from_u64(params.seed ^ 0x5eed_5eed),
            time: 0.0,
            refinements: 0,
            k1_current: false,
            params,
        };
        plant.build_initial_state();
        plant.reset();
        Ok(plant)
    }

    fn build_initial_state(&mut self) {
        let y = &mut self.initial_state;
        y.fill(0.0);
        for (t, table) in self.model.tables.iter().enumerate() {
            let base = t * TABLE_STATES;
            for (i, a) in table.actuators.iter().enumerate() {
                let rest = a.rest_state(&table.supply);
                for (s, v) in rest.into_iter().enumerate() {
                    y[base + act(s, i)] = v;
                }
            }
            let p0 = self
                .params
                .balance
                .initial_pressure(table.initial_balance_pressure);
            for j in 0..N_BALANCE {
                y[base + BAL_P + j] = p0;
            }
            y[base + ACC] = p0;
        }
    }

    /// Back to the initial state (home pose, valves at null, balance at `balance.initial_charge`); parameters,
    /// faults and tunings are kept; the noise generator restarts from the seed.
    pub fn reset(&mut self) {
        self.state.copy_from_slice(&self.initial_state);
        self.time = 0.0;
        self.noise = ChaCha8Rng::seed_from_u64(self.params.seed ^ 0x5eed_5eed);
        for c in self.model.commands.iter_mut() {
            *c = TableCommand::default();
        }
        self.refresh_outputs();
    }

    /// The parameters the plant was built from.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }
    /// DOF matrices of the (common) table geometry.
    pub fn dof_matrices(&self) -> &DofMatrices {
        &self.dof
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// True state of table `t` at the end of the last period.
    pub fn truth(&self, t: usize) -> &TableTruth {
        &self.truth[t]
    }
    /// Realised actuator parameters (spreads applied) of table `t`, actuator `i`.
    pub fn actuator(&self, t: usize, i: usize) -> Option<&ActuatorParams> {
        self.model.tables.get(t).and_then(|tb| tb.actuators.get(i))
    }
    /// A valve bench of the realised valves (spreads and null biases applied, tunings as
    /// installed), integrated with RK4 steps of at most `substep` s.
    pub fn valve_bench(&self, substep: f64) -> Result<SimulatedValveBench, ParamError> {
        let valves = self
            .model
            .tables
            .iter()
            .map(|tb| tb.actuators.iter().map(|a| a.valve).collect())
            .collect();
        SimulatedValveBench::try_new(valves, substep)
    }
    /// Valve tuning of table `t`, actuator `i`.
    pub fn valve_tuning(&self, t: usize, i: usize) -> Option<ValveTuning> {
        self.actuator(t, i).map(|a| a.valve.tuning)
    }
    /// Replace the valve tuning of table `t`, actuator `i`.
    pub fn set_valve_tuning(&mut self, t: usize, i: usize, tuning: ValveTuning) -> Result<(), PlantError> {
        tuning.validate().map_err(|e| e.within("tuning"))?;
        self.actuator_mut(t, i)?.valve.tuning = tuning;
        let table = &mut self.model.tables[t];
        table.kernels[i] = ActuatorKernel::new(&table.actuators[i]);
        table.bank.set_kernel(i, &table.kernels[i]);
        self.model.fixed_pole = fixed_pole(&self.model.tables, &self.model.balance);
        self.k1_current = false;
        Ok(())
    }
    fn actuator_mut(&mut self, t: usize, i: usize) -> Result<&mut ActuatorParams, PlantError> {
        self.model
            .tables
            .get_mut(t)
            .and_then(|tb| tb.actuators.get_mut(i))
            .ok_or(PlantError::BadIndex {
                table: t,
                actuator: i,
            })
    }
    /// Fault: valve of table `t`, actuator `i` stuck at `opening` (normalised), or freed with `None`.
    pub fn set_valve_stuck(&mut self, t: usize, i: usize, opening: Option<f64>) -> Result<(), PlantError> {
        self.actuator_mut(t, i)?;
        self.model.stuck[t][i] = opening;
        self.model.tables[t].bank.set_stuck(i, opening);
        self.k1_current = false;
        Ok(())
    }
    /// Fault: change the supply pressure of table `t`, Pa.
    pub fn set_supply_pressure(&mut self, t: usize, pressure: f64) -> Result<(), PlantError> {
        let table = self.model.tables.get_mut(t).ok_or(PlantError::BadIndex {
            table: t,
            actuator: 0,
        })?;
        let mut s = table.supply;
        s.supply_pressure = pressure;
        s.relief_pressure = s.relief_pressure.max(pressure);
        s.validate().map_err(|e| e.within("supply"))?;
        table.supply = s;
        self.k1_current = false;
        Ok(())
    }
    /// Pose of specimen `k` (position of its centre of mass from rest, rotation vector).
    pub fn specimen_pose(&self, k: usize) -> Option<DofVec> {
        if k >= self.model.specimens.len() {
            return None;
        }
        let o = self.model.tables.len() * TABLE_STATES + k * SPECIMEN_STATES;
        Some(DofVec::from_column_slice(&self.state[o..o + 6]))
    }
    /// Sum over tables of the vertical static load carried at rest (table + specimen share), N.
    pub fn static_vertical_load(&self, t: usize) -> f64 {
        self.model.tables[t].initial_balance_pressure * N_BALANCE as f64 * self.params.balance.area
    }

    #[inline(always)]
    fn freeze_geometry(&mut self) {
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
    fn refresh_outputs(&mut self) {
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
    fn update_command_rates(&mut self) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Plant;

    /// 0.2 s of the default dual plant under a per-actuator P loop, with the AVX2 build of the
    /// right-hand side on or off.
    fn run(avx2: bool) -> Vec<TableTruth> {
        let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
        plant.model.avx2 = avx2;
        let mut cmds = vec![TableCommand::default(); 2];
        let mut meas = vec![TableMeasurement::default(); 2];
        for k in 0..200 {
            let r = 0.002 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * 1e-3).sin();
            for (c, m) in cmds.iter_mut().zip(meas.iter()) {
                for i in 0..N_ACT {
                    c.valve[i] = 20.0 * (r - m.lvdt[i]) * if i % 2 == 0 { 1.0 } else { -1.0 };
                }
                c.balance_valve[0] = 0.05 * r / 0.002;
            }
            plant.step(&cmds, &mut meas).unwrap();
        }
        (0..2).map(|t| *plant.truth(t)).collect()
    }

    #[test]
    fn reusing_the_end_of_period_rates_is_bitwise_a_full_first_stage() {
        // Independent source: the same run with the first RK4 stage always evaluated in full
        // (`k1_current` cleared before every period). Balance valves driven, a valve stuck and
        // the supply changed mid-run (both must drop the kept rates).
        let run = |reuse: bool| {
            let mut plant = MultiTablePlant::try_new(PlantParams::default()).unwrap();
            let mut cmds = vec![TableCommand::default(); 2];
            let mut meas = vec![TableMeasurement::default(); 2];
            let mut bits = Vec::new();
            for k in 0..300 {
                if k == 100 {
                    plant.set_valve_stuck(1, 2, Some(0.05)).unwrap();
                }
                if k == 200 {
                    plant.set_supply_pressure(0, 18e6).unwrap();
                }
                let r = 0.002 * (2.0 * std::f64::consts::PI * 7.0 * k as f64 * 1e-3).sin();
                for (c, m) in cmds.iter_mut().zip(meas.iter()) {
                    for i in 0..N_ACT {
                        c.valve[i] = 10.0 * (r - m.lvdt[i]);
                    }
                    c.balance_valve = BalanceVec::from_element(0.3 * r / 0.002);
                }
                if !reuse {
                    plant.k1_current = false;
                }
                plant.step(&cmds, &mut meas).unwrap();
                bits.extend(plant.state.iter().map(|v| v.to_bits()));
                for m in &meas {
                    bits.extend(m.lvdt.iter().chain(m.accel.iter()).map(|v| v.to_bits()));
                }
            }
            bits
        };
        assert!(run(true) == run(false));
    }

    #[test]
    fn avx2_and_baseline_builds_give_bitwise_equal_results() {
        // Independent source: the baseline (SSE2) build of the same right-hand side. On a CPU
        // without AVX2 both runs use the baseline build and the test is vacuous.
        let avx2 = avx2_detected();
        eprintln!("AVX2 detected: {avx2}");
        let (fast, base) = (run(avx2), run(false));
        for (a, b) in fast.iter().zip(&base) {
            let bits = |t: &TableTruth| {
                let mut v: Vec<u64> = Vec::new();
                for x in t
                    .pose
                    .iter()
                    .chain(t.velocity.iter())
                    .chain(t.acceleration.iter())
                {
                    v.push(x.to_bits());
                }
                for x in t
                    .pressure_a
                    .iter()
                    .chain(t.pressure_b.iter())
                    .chain(t.spool.iter())
                {
                    v.push(x.to_bits());
                }
                for x in t.balance_pressure.iter() {
                    v.push(x.to_bits());
                }
                v.push(t.accumulator_pressure.to_bits());
                v
            };
            assert_eq!(bits(a), bits(b));
        }
    }
}
