//! A reference known in advance (waveform replication), stored by DOF column.
//!
//! A test's reference is one [`DofState`] (position, velocity, acceleration of six DOFs, 144
//! bytes) per controller period, but a test drives few DOFs: the paper's tests move one or three.
//! [`ReferenceSamples`] keeps only the columns of the DOFs that move (every component of the
//! others is zero at every sample), 24 bytes per driven DOF and sample, shared between the
//! variants of a run (cloning shares the columns). An hour at 1 kHz on one DOF is 86 MB instead
//! of 518 MB. [`ReferenceSamples::state`] gives back exactly the state it was built from, bit
//! for bit (a column of negative zeros is kept: only `+0.0` everywhere is left out).

use std::sync::Arc;

use crate::control::dof_state::DofState;
use crate::types::{DofVec, N_DOF};

/// One driven DOF: position, velocity and acceleration per sample.
#[derive(Debug, Clone, PartialEq)]
struct Column {
    dof: usize,
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
}

/// A reference of `len` samples, stored by DOF column (module doc). Cheap to clone.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSamples {
    len: usize,
    columns: Arc<[Column]>,
}

/// Why columns do not make a reference.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceSamplesError {
    #[error("DOF index {0} is not one of the six")]
    NoSuchDof(usize),
    #[error("DOF {dof}: a column of {got} samples in a reference of {expected}")]
    Length { dof: usize, got: usize, expected: usize },
    #[error("DOF {0} is given twice")]
    Duplicate(usize),
}

impl ReferenceSamples {
    /// A reference of `len` samples from the columns `(dof index, pos, vel, acc)` of the driven
    /// DOFs (moved in, not copied); the other DOFs are at rest.
    pub fn from_columns(
        len: usize,
        columns: impl IntoIterator<Item = (usize, Vec<f64>, Vec<f64>, Vec<f64>)>,
    ) -> Result<Self, ReferenceSamplesError> {
        let mut out: Vec<Column> = Vec::new();
        for (dof, pos, vel, acc) in columns {
            if dof >= N_DOF {
                return Err(ReferenceSamplesError::NoSuchDof(dof));
            }
            if out.iter().any(|c| c.dof == dof) {
                return Err(ReferenceSamplesError::Duplicate(dof));
            }
            for got in [pos.len(), vel.len(), acc.len()] {
                if got != len {
                    return Err(ReferenceSamplesError::Length {
                        dof,
                        got,
                        expected: len,
                    });
                }
            }
            out.push(Column { dof, pos, vel, acc });
        }
        out.sort_by_key(|c| c.dof);
        Ok(Self {
            len,
            columns: out.into(),
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The state at sample `k` (`k < len`).
    #[inline]
    pub fn state(&self, k: usize) -> DofState {
        let mut s = DofState::default();
        for c in self.columns.iter() {
            s.pos[c.dof] = c.pos[k];
            s.vel[c.dof] = c.vel[k];
            s.acc[c.dof] = c.acc[k];
        }
        s
    }

    /// The position at sample `k` (`k < len`).
    #[inline]
    pub fn pos(&self, k: usize) -> DofVec {
        let mut p = DofVec::zeros();
        for c in self.columns.iter() {
            p[c.dof] = c.pos[k];
        }
        p
    }

    /// The position column of DOF `dof` (None when the DOF is at rest throughout).
    pub fn pos_column(&self, dof: usize) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.dof == dof).map(|c| &c.pos[..])
    }

    /// The acceleration column of DOF `dof` (None when the DOF is at rest throughout).
    pub fn acc_column(&self, dof: usize) -> Option<&[f64]> {
        self.columns.iter().find(|c| c.dof == dof).map(|c| &c.acc[..])
    }

    /// DOFs that move (have a column).
    pub fn driven(&self) -> [bool; N_DOF] {
        let mut d = [false; N_DOF];
        for c in self.columns.iter() {
            d[c.dof] = true;
        }
        d
    }

    /// Every state, in order (allocates `len` states: for tests and small references).
    pub fn to_states(&self) -> Vec<DofState> {
        (0..self.len).map(|k| self.state(k)).collect()
    }

    /// Bytes the samples take.
    pub fn bytes(&self) -> usize {
        self.columns.len() * self.len * 3 * std::mem::size_of::<f64>()
    }
}

impl From<&[DofState]> for ReferenceSamples {
    /// Keep the DOFs with any component that is not `+0.0` at some sample.
    fn from(states: &[DofState]) -> Self {
        let moves = |j: usize| {
            states
                .iter()
                .any(|s| s.pos[j].to_bits() != 0 || s.vel[j].to_bits() != 0 || s.acc[j].to_bits() != 0)
        };
        let columns: Vec<Column> = (0..N_DOF)
            .filter(|&j| moves(j))
            .map(|j| Column {
                dof: j,
                pos: states.iter().map(|s| s.pos[j]).collect(),
                vel: states.iter().map(|s| s.vel[j]).collect(),
                acc: states.iter().map(|s| s.acc[j]).collect(),
            })
            .collect();
        Self {
            len: states.len(),
            columns: columns.into(),
        }
    }
}

impl From<Vec<DofState>> for ReferenceSamples {
    fn from(states: Vec<DofState>) -> Self {
        Self::from(&states[..])
    }
}

impl From<&Vec<DofState>> for ReferenceSamples {
    fn from(states: &Vec<DofState>) -> Self {
        Self::from(&states[..])
    }
}

impl From<Arc<[DofState]>> for ReferenceSamples {
    fn from(states: Arc<[DofState]>) -> Self {
        Self::from(&states[..])
    }
}

impl FromIterator<DofState> for ReferenceSamples {
    fn from_iter<I: IntoIterator<Item = DofState>>(states: I) -> Self {
        Self::from(states.into_iter().collect::<Vec<_>>())
    }
}

impl From<&ReferenceSamples> for ReferenceSamples {
    fn from(r: &ReferenceSamples) -> Self {
        r.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn states() -> Vec<DofState> {
        (0..50)
            .map(|k| {
                let mut s = DofState::default();
                s.pos[2] = (k as f64 * 0.1).sin();
                s.vel[2] = (k as f64 * 0.1).cos();
                s.acc[4] = -0.0; // a column of negative zeros is kept
                s.pos[0] = if k == 7 { 1e-300 } else { 0.0 };
                s
            })
            .collect()
    }

    #[test]
    fn the_states_come_back_bit_for_bit_and_only_moving_dofs_are_kept() {
        let s = states();
        let r = ReferenceSamples::from(&s[..]);
        assert_eq!(r.len(), 50);
        assert_eq!(r.driven(), [true, false, true, false, true, false]);
        for (k, expected) in s.iter().enumerate() {
            let got = r.state(k);
            for j in 0..N_DOF {
                assert_eq!(got.pos[j].to_bits(), expected.pos[j].to_bits());
                assert_eq!(got.vel[j].to_bits(), expected.vel[j].to_bits());
                assert_eq!(got.acc[j].to_bits(), expected.acc[j].to_bits());
            }
            assert_eq!(r.pos(k), expected.pos);
        }
        assert_eq!(r.bytes(), 3 * 50 * 24);
        assert_eq!(r.pos_column(2).unwrap()[3], (3.0f64 * 0.1).sin());
        assert!(r.pos_column(1).is_none());
    }

    #[test]
    fn columns_are_checked() {
        let col = || vec![0.0; 4];
        assert!(ReferenceSamples::from_columns(4, [(2, col(), col(), col())]).is_ok());
        assert_eq!(
            ReferenceSamples::from_columns(4, [(6, col(), col(), col())]),
            Err(ReferenceSamplesError::NoSuchDof(6))
        );
        assert_eq!(
            ReferenceSamples::from_columns(5, [(1, col(), col(), col())]),
            Err(ReferenceSamplesError::Length {
                dof: 1,
                got: 4,
                expected: 5
            })
        );
        assert_eq!(
            ReferenceSamples::from_columns(4, [(1, col(), col(), col()), (1, col(), col(), col())]),
            Err(ReferenceSamplesError::Duplicate(1))
        );
    }
}
