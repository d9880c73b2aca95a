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

mod build;
mod integrator;
mod layout;
mod rhs;
mod step;

#[cfg(test)]
mod tests;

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
}
