//! Test fixtures (not product): a small plant and controller for the link and interlock tests.
#![allow(dead_code)]

use std::convert::Infallible;

use shaketable::Plant;
use shaketable::control::interlock::{DofState, InterlockParams};
use shaketable::io::{TableCommand, TableMeasurement};
use shaketable::kinematics::DofMatrices;
use shaketable::types::{ActVec, BalanceVec, DofVec};

/// Controller period of the fixtures, s.
pub const T: f64 = 1e-3;
/// Supply pressure of the fixture, Pa.
pub const SUPPLY_PA: f64 = 20e6;
/// Static gain of the fixture: full valve opening = this piston displacement, m.
pub const GAIN_M: f64 = 0.1;

/// Saturation of the fixture accelerometer, m/s^2 (4 g).
pub const ACCEL_CLIP: f64 = 4.0 * 9.8;

/// Faults the fixture plant can be told to show from a given step on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantFaults {
    /// (table, actuator): the valve is stuck fully open (+1) whatever the command.
    pub valve_stuck_open: Option<(usize, usize)>,
    /// (table, actuator): the LVDT signal drops out (DAQ reads NaN).
    pub lvdt_dropout: Option<(usize, usize)>,
    /// Table whose supply pressure is lost (chamber pressures fall to 0).
    pub supply_loss: Option<usize>,
    /// Step from which the faults act.
    pub from_step: u64,
}

/// Per-actuator first-order lag from valve command to LVDT:
/// `x_{k+1} = a x_k + (1 - a) GAIN_M u_k`, `a = exp(-T / tau)`; accelerometer = second
/// difference of x (saturating at 4 g); chamber pressures `SUPPLY/2 +- SUPPLY/4 u` (a load-pressure stand-in).
pub struct LagPlant {
    a: Vec<f64>,
    x: Vec<ActVec>,
    v: Vec<ActVec>,
    pub faults: PlantFaults,
    pub steps: u64,
    /// True piston positions after each step (the fixture's ground truth, for sync checks).
    pub history: Vec<Vec<ActVec>>,
}

impl LagPlant {
    /// One lag time constant per table (s).
    pub fn new(taus: &[f64]) -> Self {
        Self {
            a: taus.iter().map(|tau| (-T / tau).exp()).collect(),
            x: vec![ActVec::zeros(); taus.len()],
            v: vec![ActVec::zeros(); taus.len()],
            faults: PlantFaults::default(),
            steps: 0,
            history: Vec::with_capacity(4096),
        }
    }

    /// Two slightly different tables (10 ms and 10.5 ms): a small natural sync error.
    pub fn dual() -> Self {
        Self::new(&[0.010, 0.0105])
    }
}

/// The fixture's truth is its `history`; it sends no truth frames.
impl shaketable::io::GroundTruth for LagPlant {}
impl shaketable::io::LinkHealth for LagPlant {}

impl Plant for LagPlant {
    type Command = TableCommand;
    type Measurement = TableMeasurement;
    type Error = Infallible;

    fn num_tables(&self) -> usize {
        self.a.len()
    }
    fn period(&self) -> f64 {
        T
    }
    fn step(&mut self, commands: &[TableCommand], out: &mut [TableMeasurement]) -> Result<(), Infallible> {
        let faulty = self.steps >= self.faults.from_step;
        for j in 0..self.a.len() {
            let mut u = commands[j].valve.map(|c| c.clamp(-1.0, 1.0));
            let mut supply = SUPPLY_PA;
            if faulty {
                if let Some((t, i)) = self.faults.valve_stuck_open
                    && t == j
                {
                    u[i] = 1.0;
                }
                if self.faults.supply_loss == Some(j) {
                    supply = 0.0;
                    u = ActVec::zeros(); // no pressure, no motion: the pistons hold
                }
            }
            let a = self.a[j];
            let x_new = if supply > 0.0 {
                self.x[j] * a + u * ((1.0 - a) * GAIN_M)
            } else {
                self.x[j]
            };
            let v_new = (x_new - self.x[j]) / T;
            // The fixture's accelerometer saturates at 4 g (inside the 5 g transducer range).
            let acc = ((v_new - self.v[j]) / T).map(|a| a.clamp(-ACCEL_CLIP, ACCEL_CLIP));
            self.x[j] = x_new;
            self.v[j] = v_new;
            let mut lvdt = x_new;
            if faulty
                && let Some((t, i)) = self.faults.lvdt_dropout
                && t == j
            {
                lvdt[i] = f64::NAN;
            }
            out[j] = TableMeasurement {
                lvdt,
                accel: acc,
                pressure_a: u.map(|c| supply / 2.0 + supply / 4.0 * c),
                pressure_b: u.map(|c| supply / 2.0 - supply / 4.0 * c),
                balance_pressure: BalanceVec::repeat(1.56e6),
            };
        }
        self.steps += 1;
        self.history.push(self.x.clone());
        Ok(())
    }
}

/// Fixture controller per actuator: feed-forward `r / GAIN_M` plus proportional feedback
/// `KP (r - x) / GAIN_M`; a non-finite reading falls back to feed-forward only (so the
/// ramp-down still runs with a dead sensor).
pub fn control(reference: &[ActVec], measurements: &[TableMeasurement], commands: &mut [TableCommand]) {
    const KP: f64 = 2.0;
    for ((r, m), c) in reference.iter().zip(measurements).zip(commands.iter_mut()) {
        for i in 0..8 {
            let x = m.lvdt[i];
            let feedback = if x.is_finite() { KP * (r[i] - x) } else { 0.0 };
            c.valve[i] = ((r[i] + feedback) / GAIN_M).clamp(-1.0, 1.0);
        }
        c.balance_valve = BalanceVec::zeros();
    }
}

/// Reference of the fixture tests: every actuator of every table follows `amplitude sin(2 pi f t)`
/// in the pattern `[s, 0, -s, 0, s, s, s, s]` (X1 and X2 opposite: a pure x translation of `s`;
/// the four verticals together: a pure z translation of `s`).
pub fn reference(t: f64, amplitude: f64, out: &mut [ActVec]) {
    let s = amplitude * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
    for r in out {
        *r = ActVec::from_column_slice(&[s, 0.0, -s, 0.0, s, s, s, s]);
    }
}

/// DOF estimates from the sensors through H_h (eq. 40): position from LVDTs, velocity from the
/// LVDT difference, acceleration from the accelerometers; non-finite readings count as 0 (the
/// interlock has already flagged the sensor).
pub fn dof_estimate(h: &DofMatrices, now: &TableMeasurement, before: &TableMeasurement) -> DofState {
    let clean = |v: &ActVec| v.map(|x| if x.is_finite() { x } else { 0.0 });
    let x = clean(&now.lvdt);
    DofState {
        pos: h.to_dof(&x),
        vel: h.to_dof(&((x - clean(&before.lvdt)) / T)),
        acc: h.to_dof(&clean(&now.accel)),
    }
}

/// Interlock limits for the fixtures: the paper's, with the fixture's pressure range.
pub fn params() -> InterlockParams {
    let mut p = InterlockParams::paper_defaults(T);
    p.chamber_pressure_min_pa = 1e6;
    p.stuck_samples = 8;
    p
}

/// Actuator reference from a DOF reference (the ramp-down acts in DOF space).
pub fn act_from_dof(h: &DofMatrices, q: &DofVec) -> ActVec {
    h.to_actuators(q)
}
