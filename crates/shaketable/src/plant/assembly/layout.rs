//! The state layout of the assembly: per table the DOF pose and rate, the actuators in
//! structure-of-arrays order (one lane per actuator), the balance chambers and the accumulator
//! group; the specimens after the tables.

use crate::hydraulics::ACTUATOR_STATES;
use crate::types::{N_ACT, N_BALANCE};

/// Number of states of one table.
pub const TABLE_STATES: usize = 61;
pub(super) const Q: usize = 0;
pub(super) const QD: usize = 6;
pub(super) const ACT: usize = 12;
pub(super) const BAL_P: usize = ACT + N_ACT * ACTUATOR_STATES;
pub(super) const BAL_X: usize = BAL_P + N_BALANCE;
pub(super) const ACC: usize = BAL_X + N_BALANCE;
pub(super) const SPECIMEN_STATES: usize = 12;

/// Index in a table's states of actuator state `s` (`[x_p, x_m, c_f, p_a, p_b]`) of actuator `i`.
#[inline(always)]
pub(super) const fn act(s: usize, i: usize) -> usize {
    ACT + s * N_ACT + i
}

/// Actuator `i`'s states `[x_p, x_m, c_f, p_a, p_b]` from a table's states.
#[inline]
pub(super) fn actuator_state(ys: &[f64], i: usize) -> [f64; ACTUATOR_STATES] {
    std::array::from_fn(|s| ys[act(s, i)])
}
