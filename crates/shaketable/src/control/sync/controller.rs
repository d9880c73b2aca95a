//! The cross-coupled synchronization controller: sync errors, surfaces, filter, reaching law,
//! integral action and output limit, one step per controller period.

use crate::control::dof_state::DofState;
use crate::control::param_error::ControlParamError;
use crate::dsp::filter::Sos;
use crate::types::{DofVec, N_DOF};

use super::{Coupling, SyncParams, normalised_surface, reaching_terms};

/// Errors of [`SyncController::step`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SyncError {
    /// The slices passed do not match the number of tables the controller was built for.
    #[error("sync controller built for {expected} tables, got {states} states and {outputs} outputs")]
    TableCount {
        expected: usize,
        states: usize,
        outputs: usize,
    },
}

/// What the sync law did for one table on the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SyncTableStatus {
    /// q_ise, q'_ise, q''_ise (eq 15 and its generalisation).
    pub sync_error: DofState,
    /// Normalised surface s / lambda^2, m (rad).
    pub surface: DofVec,
    /// The surface after the filter (what the reaching law sees), m (rad).
    pub filtered: DofVec,
    /// -output_unit * exponential term, m (rad).
    pub exponential: DofVec,
    /// -output_unit * switching term, m (rad).
    pub switching: DofVec,
    /// -k_I times the integral of the sync position error, m (rad).
    pub integral: DofVec,
    /// Correction after the output limit, m (rad).
    pub correction: DofVec,
    /// DOFs whose correction hit the limit.
    pub limited: [bool; N_DOF],
}

/// Cross-coupled SMC/ASMC for N >= 2 tables. `step` is allocation-free; its state is the surface
/// filter's and the integral action's.
#[derive(Debug, Clone)]
pub struct SyncController {
    params: SyncParams,
    status: Vec<SyncTableStatus>,
    /// The filter's discrete section (None: unfiltered).
    section: Option<Sos>,
    /// Transposed-direct-form-II state of the filter, per table and DOF.
    filter_state: Vec<[[f64; 2]; N_DOF]>,
    /// k_I per DOF, 1/s (from `integral_hz` and the number of tables).
    integral_gain: DofVec,
    /// Integral of the sync position error, per table and DOF, m s (rad s).
    integral_state: Vec<DofVec>,
}

impl SyncController {
    /// Build for `n_tables` (>= 2) tables.
    pub fn try_new(params: SyncParams, n_tables: usize) -> Result<Self, ControlParamError> {
        params.validate()?;
        if n_tables < 2 {
            return Err(ControlParamError::scalar(
                "n_tables",
                n_tables as f64,
                "synchronization needs at least two tables",
            ));
        }
        let share = (n_tables - 1) as f64 / n_tables as f64;
        Ok(Self {
            section: params.filter.map(|f| f.section(params.period_s)),
            integral_gain: params.integral_hz.map(|f| std::f64::consts::TAU * f * share),
            params,
            status: vec![SyncTableStatus::default(); n_tables],
            filter_state: vec![[[0.0; 2]; N_DOF]; n_tables],
            integral_state: vec![DofVec::zeros(); n_tables],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &SyncParams {
        &self.params
    }

    /// Number of tables.
    pub fn num_tables(&self) -> usize {
        self.status.len()
    }

    /// The sync error of table `i` against the array (eq 15 for two tables).
    fn sync_error(&self, states: &[DofState], i: usize) -> DofState {
        let n = states.len();
        let (sum, count) = match self.params.coupling {
            Coupling::MeanOfOthers => {
                let mut sum = DofState::default();
                for (j, s) in states.iter().enumerate() {
                    if j != i {
                        sum = add(&sum, s);
                    }
                }
                (sum, n - 1)
            }
            Coupling::Neighbours => {
                let mut sum = DofState::default();
                let mut count = 0;
                if i > 0 {
                    sum = add(&sum, &states[i - 1]);
                    count += 1;
                }
                if i + 1 < n {
                    sum = add(&sum, &states[i + 1]);
                    count += 1;
                }
                (sum, count)
            }
        };
        let c = count as f64;
        let own = &states[i];
        DofState::new(
            own.pos - sum.pos / c,
            own.vel - sum.vel / c,
            own.acc - sum.acc / c,
        )
    }

    /// One step: table states (from each base loop's `dof_state()`) in, one reference correction
    /// per table out (added to that table's reference position).
    pub fn step(&mut self, states: &[DofState], corrections: &mut [DofVec]) -> Result<(), SyncError> {
        let n = self.status.len();
        if states.len() != n || corrections.len() != n {
            return Err(SyncError::TableCount {
                expected: n,
                states: states.len(),
                outputs: corrections.len(),
            });
        }
        let p = self.params;
        for (i, correction) in corrections.iter_mut().enumerate() {
            let sync_error = self.sync_error(states, i);
            let surface = normalised_surface(&sync_error, &p.lambda);
            let mut st = SyncTableStatus {
                sync_error,
                surface,
                ..SyncTableStatus::default()
            };
            for j in 0..N_DOF {
                if !p.active[j] {
                    continue;
                }
                let raw_sigma = surface[j] / p.surface_unit[j];
                let sigma = match &self.section {
                    Some(sos) => filter_step(sos, &mut self.filter_state[i][j], raw_sigma),
                    None => raw_sigma,
                };
                st.filtered[j] = sigma * p.surface_unit[j];
                let terms = reaching_terms(p.k[j], p.beta[j], p.eps[j], p.tau[j], p.switching, sigma);
                st.exponential[j] = -p.output_unit[j] * terms.exponential;
                st.switching[j] = -p.output_unit[j] * terms.switching;
                let limit = p.output_limit[j];
                let k_i = self.integral_gain[j];
                if k_i > 0.0 && sync_error.pos[j].is_finite() {
                    // Integrate unless the correction already sits at the limit in the direction
                    // the integral would push it (conditional integration), then clamp.
                    let state = &mut self.integral_state[i][j];
                    let previous = self.status[i].correction[j];
                    let pushing_out = previous.abs() >= limit && previous * sync_error.pos[j] < 0.0;
                    if !pushing_out {
                        *state += sync_error.pos[j] * p.period_s;
                    }
                    let bound = limit / k_i;
                    *state = state.clamp(-bound, bound);
                    st.integral[j] = -k_i * *state;
                }
                let raw = st.exponential[j] + st.switching[j] + st.integral[j];
                st.limited[j] = raw.abs() > limit;
                // A NaN state gives no correction rather than a NaN reference.
                st.correction[j] = if raw.is_nan() {
                    0.0
                } else {
                    raw.clamp(-limit, limit)
                };
            }
            *correction = st.correction;
            self.status[i] = st;
        }
        Ok(())
    }

    /// What the law did for each table on the last step.
    pub fn status(&self) -> &[SyncTableStatus] {
        &self.status
    }
}

/// One sample of the surface filter ([`Sos::step`], transposed direct form II). A non-finite
/// input leaves the state untouched and returns NaN (the caller then gives no correction).
fn filter_step(sos: &Sos, state: &mut [f64; 2], x: f64) -> f64 {
    if !x.is_finite() {
        return f64::NAN;
    }
    sos.step(state, x)
}

fn add(a: &DofState, b: &DofState) -> DofState {
    DofState::new(a.pos + b.pos, a.vel + b.vel, a.acc + b.acc)
}

/// Tracking errors of eq 14: `q_ie = q_r - q_i` (and derivatives).
pub fn tracking_error(reference: &DofState, state: &DofState) -> DofState {
    DofState::new(
        reference.pos - state.pos,
        reference.vel - state.vel,
        reference.acc - state.acc,
    )
}
