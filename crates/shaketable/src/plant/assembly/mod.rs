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

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::balance::BalanceParams;
use super::params::PlantParams;
use super::spreads::SpreadSampler;
use crate::hydraulics::cylinder::clamp_select;
use crate::hydraulics::orifice::{land_gain, regularised_sqrt};
use crate::hydraulics::{
    ACTUATOR_STATES, AccumulatorCurve, ActuatorBank, ActuatorKernel, ActuatorParams, BankRates, ParamError,
    SimulatedValveBench, ValveTuning,
};
use crate::io::{TableCommand, TableMeasurement};
use crate::kinematics::{DofMatrices, TableGeometry, pose_rotation};
use crate::types::{DofVec, N_ACT, N_BALANCE};
use crate::units::G;

mod build;
mod error;
mod integrator;
mod layout;
mod model;
mod rhs;
mod step;

#[cfg(test)]
mod tests;

use crate::cpu::avx2_detected;
pub use error::PlantError;
use integrator::fixed_pole;
pub use layout::TABLE_STATES;
use layout::*;
use model::{Frozen, Link, Model, SpecimenModel, TableModel, TableOutputs};
pub use model::{MultiTablePlant, TableTruth};
use rhs::{BALANCE_LAMINAR_TRANSITION, eval};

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
