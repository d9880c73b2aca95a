//! The realised model of the assembly (tables, specimens, links, what the right-hand side
//! reads) and the plant's state: the integrator's vectors and the true state of each table.

use nalgebra::{Matrix6, Vector3};
use rand_chacha::ChaCha8Rng;

use crate::hydraulics::{
    AccumulatorCurve, ActuatorBank, ActuatorKernel, ActuatorParams, GasPoint, SupplyParams,
};
use crate::io::TableCommand;
use crate::kinematics::{DofMatrices, TableGeometry};
use crate::plant::balance::BalanceParams;
use crate::plant::body::RigidMass;
use crate::plant::params::PlantParams;
use crate::types::{ActVec, BalanceVec, DofVec, N_ACT, N_BALANCE};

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
pub(super) struct TableModel {
    pub(super) actuators: [ActuatorParams; N_ACT],
    /// `actuators` precomputed for the right-hand side (rebuilt when a tuning changes).
    pub(super) kernels: [ActuatorKernel; N_ACT],
    /// `kernels` as structure of arrays, with the stuck-valve faults, for [`eval`](super::rhs::eval).
    pub(super) bank: ActuatorBank<N_ACT>,
    pub(super) geometry: TableGeometry,
    pub(super) rest_length: [f64; N_ACT],
    pub(super) body: RigidMass,
    pub(super) mass_inv: Matrix6<f64>,
    pub(super) supply: SupplyParams,
    pub(super) balance_valve_gain: f64,
    pub(super) initial_balance_pressure: f64,
    pub(super) dac_offset: [f64; N_ACT + N_BALANCE],
    pub(super) lvdt_offset: [f64; N_ACT],
    pub(super) accel_offset: [f64; N_ACT],
    pub(super) pa_offset: [f64; N_ACT],
    pub(super) pb_offset: [f64; N_ACT],
    pub(super) balance_offset: [f64; N_BALANCE],
}

/// Geometry frozen over one sub-step.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Frozen {
    /// Rows of the leg Jacobian by DOF (structure of arrays): `jac[k][i]` is component k of
    /// `[u, r x u]` (line direction, moment arm) of actuator i, so `l̇_i = Σ_k jac[k][i] q̇_k`.
    pub(super) jac: [[f64; N_ACT]; 6],
    pub(super) ext0: [f64; N_ACT],
    pub(super) q0: DofVec,
    pub(super) gravity_arm: Vector3<f64>,
    /// The accumulator group's gas term at the frozen state's pressure.
    pub(super) gas: GasPoint,
    /// The accumulator group's capacitance there, m^3/Pa (for the stiffness guard).
    pub(super) accumulator_capacitance: f64,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Link {
    pub(super) table: usize,
    pub(super) r_t: Vector3<f64>,
    pub(super) r_s: Vector3<f64>,
    pub(super) f0: Vector3<f64>,
    pub(super) tau0: Vector3<f64>,
}

#[derive(Debug, Clone)]
pub(super) struct SpecimenModel {
    pub(super) mass: f64,
    pub(super) inertia_inv: Vector3<f64>,
    pub(super) links: [Link; 2],
    pub(super) k_t: f64,
    pub(super) c_t: f64,
    pub(super) k_r: f64,
    pub(super) c_r: f64,
}

/// Per-table quantities computed with the derivatives (read after the last evaluation).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TableOutputs {
    pub(super) acceleration: DofVec,
    pub(super) extension: ActVec,
    pub(super) piston_force: ActVec,
    pub(super) balance_force: BalanceVec,
}

/// Everything the right-hand side reads.
#[derive(Debug, Clone)]
pub(super) struct Model {
    pub(super) tables: Vec<TableModel>,
    pub(super) specimens: Vec<SpecimenModel>,
    pub(super) bulk_modulus: f64,
    pub(super) balance: BalanceParams,
    pub(super) accumulator: AccumulatorCurve,
    /// `1 / balance.line_resistance`, m^3/(s·Pa).
    pub(super) balance_line_conductance: f64,
    /// `1 / balance.valve_time_constant`, 1/s.
    pub(super) inv_balance_valve_time_constant: f64,
    /// Largest state-independent pole magnitude (valves, balance valves), 1/s.
    pub(super) fixed_pole: f64,
    pub(super) commands: Vec<TableCommand>,
    pub(super) stuck: Vec<[Option<f64>; N_ACT]>,
    /// Evaluate the right-hand side with the AVX2 build of [`eval`](super::rhs::eval) (set only if the CPU has it).
    pub(super) avx2: bool,
}

/// The simulated multi-table electro-hydraulic plant.
#[derive(Debug, Clone)]
pub struct MultiTablePlant {
    pub(super) params: PlantParams,
    pub(super) model: Model,
    pub(super) dof: DofMatrices,
    pub(super) state: Vec<f64>,
    pub(super) initial_state: Vec<f64>,
    pub(super) k: [Vec<f64>; 4],
    pub(super) stage: Vec<f64>,
    pub(super) frozen: Vec<Frozen>,
    pub(super) outputs: Vec<TableOutputs>,
    pub(super) link_wrench: Vec<[f64; 6]>,
    pub(super) truth: Vec<TableTruth>,
    pub(super) noise: ChaCha8Rng,
    pub(super) time: f64,
    pub(super) refinements: usize,
    /// `k[0]` holds the right-hand side at `state` with the geometry frozen there (`frozen`),
    /// evaluated by [`Self::refresh_outputs`] under the commands of that time. The next
    /// sub-step's first RK4 stage is the right-hand side at that same state: it keeps `k[0]`
    /// and recomputes only the command-dependent rates ([`Self::update_command_rates`]).
    /// Cleared whenever the state or the model changes.
    pub(super) k1_current: bool,
}
