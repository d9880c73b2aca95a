//! A bank of `N` actuators in structure-of-arrays form: the constants of each
//! [`ActuatorKernel`] transposed so that lane `i` of every field array belongs to actuator `i`.
//!
//! [`ActuatorBank::rates`] evaluates [`ActuatorKernel::rates`] (the one implementation of the
//! actuator right-hand side) for all lanes in one loop whose body has no branch, so the compiler
//! vectorises it (2 lanes with the baseline SSE2, 4 in the plant's AVX2 path). IEEE `+ - * / sqrt`
//! are exact per lane, and no operation is fused or reordered, so every lane's result is bitwise
//! the scalar kernel's.

use super::actuator::{ACTUATOR_STATES, ActuatorKernel};
use super::oil::SupplyParams;

/// `N` actuator kernels, structure of arrays, with their stuck-valve faults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorBank<const N: usize> {
    /// `fields[f][i]`: field `f` ([`ActuatorKernel::fields`]) of actuator `i`.
    fields: [[f64; N]; ActuatorKernel::FIELDS],
    /// Lane `i` has its valve stuck at `stuck_opening[i]` (already clamped to [-1, 1]).
    stuck: [bool; N],
    stuck_opening: [f64; N],
}

/// Per-lane right-hand side of a bank ([`ActuatorBank::rates`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankRates<const N: usize> {
    /// `d_state[s][i]`: d/dt of state `s` of `[x_p, x_m, c_f, p_a, p_b]` of actuator `i`.
    pub d_state: [[f64; N]; ACTUATOR_STATES],
    /// Pressure force `p_a A_a - p_b A_b`, N.
    pub pressure_force: [f64; N],
    /// Force delivered along the actuator line: pressure force - friction + end stop, N.
    pub output_force: [f64; N],
}

impl<const N: usize> Default for BankRates<N> {
    fn default() -> Self {
        Self {
            d_state: [[0.0; N]; ACTUATOR_STATES],
            pressure_force: [0.0; N],
            output_force: [0.0; N],
        }
    }
}

impl<const N: usize> ActuatorBank<N> {
    /// Transpose `kernels`; no valve stuck.
    pub fn new(kernels: &[ActuatorKernel; N]) -> Self {
        let mut bank = Self {
            fields: [[0.0; N]; ActuatorKernel::FIELDS],
            stuck: [false; N],
            stuck_opening: [0.0; N],
        };
        for (i, k) in kernels.iter().enumerate() {
            bank.set_kernel(i, k);
        }
        bank
    }

    /// Replace lane `i`'s kernel (after a tuning change). Panics if `i >= N`.
    pub fn set_kernel(&mut self, i: usize, kernel: &ActuatorKernel) {
        for (f, v) in kernel.fields().into_iter().enumerate() {
            self.fields[f][i] = v;
        }
    }

    /// Lane `i`'s kernel.
    #[inline(always)]
    pub fn kernel(&self, i: usize) -> ActuatorKernel {
        ActuatorKernel::from_fields(|f| self.fields[f][i])
    }

    /// Fault: lane `i`'s valve stuck at `opening` (clamped to [-1, 1]) or free (`None`).
    pub fn set_stuck(&mut self, i: usize, opening: Option<f64>) {
        self.stuck[i] = opening.is_some();
        self.stuck_opening[i] = opening.map_or(0.0, |o| o.clamp(-1.0, 1.0));
    }

    /// The command-dependent rates of every lane, `ẋ_p` and `ċ_f` (`d_state[0]` and
    /// `d_state[2]` of [`Self::rates`], bitwise: [`ActuatorKernel::valve_derivatives`] is the
    /// valve part of [`ActuatorKernel::rates`]). The other rates of [`Self::rates`] do not depend
    /// on the command, so a caller that has them for the same state under an older command
    /// completes them with this.
    #[inline(always)]
    pub fn command_rates(
        &self,
        state: [&[f64; N]; ACTUATOR_STATES],
        command: &[f64; N],
        d_pilot: &mut [f64; N],
        d_filter: &mut [f64; N],
    ) {
        for i in 0..N {
            let d = self
                .kernel(i)
                .valve_derivatives(&[state[0][i], state[1][i], state[2][i]], command[i]);
            d_pilot[i] = d[0];
            d_filter[i] = d[2];
        }
    }

    /// [`ActuatorKernel::chamber_pole_within`] of every lane (with its stuck valve), and-ed
    /// without early exit so the lanes vectorise: `true` iff every lane's test holds.
    /// `x` are the piston positions from mid stroke.
    #[inline(always)]
    pub fn chamber_poles_within(
        &self,
        state: [&[f64; N]; ACTUATOR_STATES],
        x: &[f64; N],
        bulk_modulus: f64,
        limit: f64,
    ) -> bool {
        let mut within = true;
        for i in 0..N {
            let st = [state[0][i], state[1][i], state[2][i], state[3][i], state[4][i]];
            let stuck = if self.stuck[i] {
                Some(self.stuck_opening[i])
            } else {
                None
            };
            within &= self
                .kernel(i)
                .chamber_pole_within(&st, x[i], bulk_modulus, stuck, limit);
        }
        within
    }

    /// [`ActuatorKernel::rates`] of every lane: `state[s][i]` is state `s` of actuator `i`,
    /// `motion = [x, v]` the piston positions from mid stroke and velocities.
    #[inline(always)]
    pub fn rates(
        &self,
        state: [&[f64; N]; ACTUATOR_STATES],
        command: &[f64; N],
        motion: [&[f64; N]; 2],
        supply: &SupplyParams,
        bulk_modulus: f64,
        out: &mut BankRates<N>,
    ) {
        let [x, v] = motion;
        for i in 0..N {
            let st = [state[0][i], state[1][i], state[2][i], state[3][i], state[4][i]];
            // The kernel's `o.clamp(-1, 1)` of a stuck opening is idempotent on the pre-clamped value.
            let stuck = if self.stuck[i] {
                Some(self.stuck_opening[i])
            } else {
                None
            };
            let r = self
                .kernel(i)
                .rates(&st, command[i], [x[i], v[i]], supply, bulk_modulus, stuck);
            for s in 0..ACTUATOR_STATES {
                out.d_state[s][i] = r.d_state[s];
            }
            out.pressure_force[i] = r.pressure_force;
            out.output_force[i] = r.output_force;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::ActuatorParams;

    #[test]
    fn every_lane_is_bitwise_the_scalar_kernel() {
        // Independent source: ActuatorKernel::rates called on each actuator alone. States span
        // both valve directions, null, saturation, the pressure bounds and both end stops.
        let supply = SupplyParams::default();
        let beta = 1.4e9;
        let mut params = [ActuatorParams::horizontal(); 4];
        params[2] = ActuatorParams::vertical();
        params[3] = ActuatorParams::vertical();
        params[1].valve.main_null_bias = 0.01;
        params[3].cylinder.coulomb_friction = 350.0;
        let kernels = params.map(|p| ActuatorKernel::new(&p));
        let mut bank = ActuatorBank::new(&kernels);
        let stuck = [None, Some(0.3), None, Some(-2.0)];
        for (i, s) in stuck.iter().enumerate() {
            bank.set_stuck(i, *s);
        }
        let (ps, pr) = (supply.supply_pressure, supply.return_pressure);
        let cases: [([f64; 5], f64, f64, f64); 6] = [
            ([0.1, 0.2, 0.0, 0.6 * ps, 0.4 * ps], 0.3, 0.01, 0.2),
            ([-0.5, -0.7, 0.1, 0.3 * ps, 0.7 * ps], -0.8, -0.02, -0.4),
            ([0.0, 0.0, 0.0, 0.5 * ps, 0.5 * ps], 0.0, 0.0, 0.0),
            (
                [1.0, 1.0, 0.5, supply.relief_pressure, supply.cavitation_pressure],
                1.2,
                0.13,
                0.5,
            ),
            (
                [
                    -1.0,
                    -1.0,
                    -0.5,
                    supply.cavitation_pressure,
                    supply.relief_pressure,
                ],
                -1.5,
                -0.14,
                -0.5,
            ),
            ([0.2, 0.05, 0.0, pr, ps], 0.1, 0.0, 1e-4),
        ];
        for (st, cmd, x, v) in cases {
            let states: [[f64; 4]; 5] =
                std::array::from_fn(|s| std::array::from_fn(|i| st[s] * (1.0 + 0.1 * i as f64)));
            let command = std::array::from_fn(|i| cmd * (1.0 - 0.2 * i as f64));
            let xs = std::array::from_fn(|i| x * (1.0 + 0.05 * i as f64));
            let vs = std::array::from_fn(|i| v * (1.0 - 0.1 * i as f64));
            let mut out = BankRates::default();
            bank.rates(states.each_ref(), &command, [&xs, &vs], &supply, beta, &mut out);
            for i in 0..4 {
                let s = std::array::from_fn(|k| states[k][i]);
                let r = kernels[i].rates(&s, command[i], [xs[i], vs[i]], &supply, beta, stuck[i]);
                for k in 0..ACTUATOR_STATES {
                    assert_eq!(
                        out.d_state[k][i].to_bits(),
                        r.d_state[k].to_bits(),
                        "lane {i} state {k}"
                    );
                }
                assert_eq!(out.pressure_force[i].to_bits(), r.pressure_force.to_bits());
                assert_eq!(out.output_force[i].to_bits(), r.output_force.to_bits());
            }
        }
    }

    #[test]
    fn the_bank_stability_test_is_the_and_of_the_lane_tests() {
        // Independent source: ActuatorKernel::chamber_pole_within on each actuator alone, over
        // limits from where no lane passes to where every lane does.
        let beta = 1.4e9;
        let mut params = [ActuatorParams::horizontal(); 4];
        params[2] = ActuatorParams::vertical();
        params[3] = ActuatorParams::vertical();
        let kernels = params.map(|p| ActuatorKernel::new(&p));
        let mut bank = ActuatorBank::new(&kernels);
        let stuck = [None, Some(0.9), None, None];
        bank.set_stuck(1, stuck[1]);
        let states: [[f64; 4]; 5] = [
            [0.0; 4],
            [0.05, -0.3, 0.6, 1.0],
            [0.0; 4],
            [10e6, 12e6, 14e6, 16e6],
            [10e6, 8e6, 6e6, 4e6],
        ];
        let x = [0.0, -0.1, 0.12, 0.05];
        let (mut seen_true, mut seen_false) = (false, false);
        for e in 0..60 {
            let limit = 10f64.powf(2.0 + 0.1 * e as f64);
            let lanes = (0..4).all(|i| {
                let st = std::array::from_fn(|s| states[s][i]);
                kernels[i].chamber_pole_within(&st, x[i], beta, stuck[i], limit)
            });
            assert_eq!(
                bank.chamber_poles_within(states.each_ref(), &x, beta, limit),
                lanes,
                "{limit}"
            );
            seen_true |= lanes;
            seen_false |= !lanes;
        }
        assert!(seen_true && seen_false);
    }

    #[test]
    fn command_rates_complete_the_rates_of_an_older_command_bitwise() {
        // Independent source: `rates` under the new command. The plant keeps the rates it
        // evaluated at the end of a period under the old command and recomputes only these.
        let supply = SupplyParams::default();
        let beta = 1.4e9;
        let mut params = [ActuatorParams::horizontal(); 4];
        params[2] = ActuatorParams::vertical();
        params[3] = ActuatorParams::vertical();
        params[0].valve.tuning.feedforward_gain = 0.3;
        let kernels = params.map(|p| ActuatorKernel::new(&p));
        let mut bank = ActuatorBank::new(&kernels);
        bank.set_stuck(1, Some(0.4));
        let ps = supply.supply_pressure;
        let states: [[f64; 4]; 5] = [
            [0.1, -0.9, 1.0, 0.0],
            [0.2, -0.3, 1.0, -1.0],
            [0.05, 0.0, -0.2, 0.7],
            [0.6 * ps, 0.3 * ps, 0.5 * ps, 0.45 * ps],
            [0.4 * ps, 0.7 * ps, 0.5 * ps, 0.55 * ps],
        ];
        let (xs, vs) = ([0.01, -0.02, 0.0, 0.1], [0.2, -0.1, 0.0, 0.05]);
        let (old, new) = ([0.3, -0.5, 0.0, 1.4], [-0.2, 0.9, 0.01, -3.0]);
        let (mut before, mut after) = (BankRates::default(), BankRates::default());
        bank.rates(states.each_ref(), &old, [&xs, &vs], &supply, beta, &mut before);
        bank.rates(states.each_ref(), &new, [&xs, &vs], &supply, beta, &mut after);
        let (mut d_pilot, mut d_filter) = ([0.0; 4], [0.0; 4]);
        bank.command_rates(states.each_ref(), &new, &mut d_pilot, &mut d_filter);
        let bits = |v: &[f64; 4]| v.map(f64::to_bits);
        assert_eq!(bits(&d_pilot), bits(&after.d_state[0]));
        assert_eq!(bits(&d_filter), bits(&after.d_state[2]));
        for s in [1, 3, 4] {
            assert_eq!(bits(&before.d_state[s]), bits(&after.d_state[s]), "state {s}");
        }
        assert_eq!(bits(&before.pressure_force), bits(&after.pressure_force));
        assert_eq!(bits(&before.output_force), bits(&after.output_force));
        assert_ne!(bits(&before.d_state[0]), bits(&after.d_state[0]));
    }
}
