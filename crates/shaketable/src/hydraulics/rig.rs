//! A single actuator driving a point mass along its line: the standalone validation rig
//! (oil-column frequency, linearised frequency response, flow continuity) and a valve-tuning bench.

use super::actuator::{ACTUATOR_STATES, ActuatorKernel, ActuatorParams};
use super::oil::{OilParams, SupplyParams};
use crate::validate::param::{ParamError, non_negative, positive};

/// Number of states: actuator states + position + velocity.
const RIG_STATES: usize = ACTUATOR_STATES + 2;

/// One actuator pushing a mass `m` (no gravity along the line), fixed-step RK4.
#[derive(Debug, Clone)]
pub struct ActuatorOnMass {
    actuator: ActuatorParams,
    kernel: ActuatorKernel,
    supply: SupplyParams,
    oil: OilParams,
    mass: f64,
    substep: f64,
    state: [f64; RIG_STATES],
    /// Accumulated valve inflow to chamber A (trapezoid over sub-steps), m^3.
    flow_a_integral: f64,
    /// Accumulated `∫ V_a/β ṗ_a dt`, m^3 (oil stored by compression).
    compression_a_integral: f64,
}

impl ActuatorOnMass {
    /// Build the rig; `substep` is the RK4 step in seconds.
    pub fn try_new(
        actuator: ActuatorParams,
        supply: SupplyParams,
        oil: OilParams,
        mass: f64,
        substep: f64,
    ) -> Result<Self, ParamError> {
        actuator.validate()?;
        supply.validate().map_err(|e| e.within("supply"))?;
        oil.validate().map_err(|e| e.within("oil"))?;
        positive("mass", mass)?;
        positive("substep", substep)?;
        non_negative("substep", substep)?;
        let mut rig = Self {
            actuator,
            kernel: ActuatorKernel::new(&actuator),
            supply,
            oil,
            mass,
            substep,
            state: [0.0; RIG_STATES],
            flow_a_integral: 0.0,
            compression_a_integral: 0.0,
        };
        rig.reset();
        Ok(rig)
    }

    /// Rest at mid stroke, null pressures.
    pub fn reset(&mut self) {
        let rest = self.actuator.rest_state(&self.supply);
        self.state = [0.0; RIG_STATES];
        self.state[..ACTUATOR_STATES].copy_from_slice(&rest);
        self.flow_a_integral = 0.0;
        self.compression_a_integral = 0.0;
    }

    /// Set position and velocity (e.g. an initial condition for a free response).
    pub fn set_motion(&mut self, x: f64, v: f64) {
        self.state[ACTUATOR_STATES] = x;
        self.state[ACTUATOR_STATES + 1] = v;
    }

    /// Piston position, m.
    pub fn position(&self) -> f64 {
        self.state[ACTUATOR_STATES]
    }
    /// Piston velocity, m/s.
    pub fn velocity(&self) -> f64 {
        self.state[ACTUATOR_STATES + 1]
    }
    /// Chamber pressures `(p_a, p_b)`, Pa.
    pub fn pressures(&self) -> (f64, f64) {
        (self.state[3], self.state[4])
    }
    /// Main-spool position, normalised.
    pub fn spool(&self) -> f64 {
        self.state[1]
    }
    /// The actuator parameters.
    pub fn actuator(&self) -> &ActuatorParams {
        &self.actuator
    }
    /// `(∫ Q_a dt, ∫ V_a/β ṗ_a dt)` since reset, m^3 (flow-continuity bookkeeping).
    pub fn chamber_a_balance(&self) -> (f64, f64) {
        (self.flow_a_integral, self.compression_a_integral)
    }

    fn rhs(&self, y: &[f64; RIG_STATES], command: f64) -> ([f64; RIG_STATES], f64, f64) {
        let mut act = [0.0; ACTUATOR_STATES];
        act.copy_from_slice(&y[..ACTUATOR_STATES]);
        let (x, v) = (y[ACTUATOR_STATES], y[ACTUATOR_STATES + 1]);
        let r = self
            .kernel
            .rates(&act, command, [x, v], &self.supply, self.oil.bulk_modulus, None);
        let mut dy = [0.0; RIG_STATES];
        dy[..ACTUATOR_STATES].copy_from_slice(&r.d_state);
        dy[ACTUATOR_STATES] = v;
        dy[ACTUATOR_STATES + 1] = r.output_force / self.mass;
        let (va, _) = self.actuator.cylinder.volumes(x);
        (dy, r.flow_a, va / self.oil.bulk_modulus * r.d_state[3])
    }

    /// Hold `command` for `dt` seconds (RK4 sub-steps of at most `substep`).
    pub fn step(&mut self, command: f64, dt: f64) {
        let n = (dt / self.substep).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let y = self.state;
            let (k1, q1, c1) = self.rhs(&y, command);
            let (k2, q2, c2) = self.rhs(&axpy(&y, &k1, 0.5 * h), command);
            let (k3, q3, c3) = self.rhs(&axpy(&y, &k2, 0.5 * h), command);
            let (k4, q4, c4) = self.rhs(&axpy(&y, &k3, h), command);
            for i in 0..RIG_STATES {
                self.state[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            // Simpson-weighted (RK4 quadrature) integrals of the same stage values.
            self.flow_a_integral += h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
            self.compression_a_integral += h / 6.0 * (c1 + 2.0 * c2 + 2.0 * c3 + c4);
            self.actuator
                .clamp_state(&mut self.state[..ACTUATOR_STATES], &self.supply);
        }
    }
}

fn axpy(y: &[f64; RIG_STATES], k: &[f64; RIG_STATES], s: f64) -> [f64; RIG_STATES] {
    let mut out = *y;
    for i in 0..RIG_STATES {
        out[i] += s * k[i];
    }
    out
}
